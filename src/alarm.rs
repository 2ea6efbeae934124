//! The alarm logic of the condition monitor, as a pure state machine.
//!
//! Each evaluation takes the time, the latest measured amplitude and the surrogate's band at the
//! current speed. The threshold is the band's upper bound × (1 + margin), optionally capped by an
//! absolute limit. An exceedance must last `on_delay` before the alarm raises; the alarm clears
//! once the measurement has stayed below threshold × (1 − hysteresis) for `off_delay`. With
//! latching, a raised alarm stays asserted after its condition clears until it is acknowledged.
//! A speed outside the surrogate's range gives no decision: timers restart, an active alarm holds.
//! Staleness of the inputs is tracked separately by [`Freshness`].

/// Settings of the alarm logic (also the `node.alarm` config section; absent keys take the defaults).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AlarmConfig {
    /// Threshold above the band's upper bound, as a fraction of it [-].
    pub margin: f64,
    /// Absolute cap on the threshold, if any [m].
    pub absolute_limit: Option<f64>,
    /// How long an exceedance must last before the alarm raises [s].
    pub on_delay: f64,
    /// How long the measurement must stay below the clear level before the alarm clears [s].
    pub off_delay: f64,
    /// Clear level = threshold × (1 − hysteresis) [-].
    pub hysteresis: f64,
    /// Keep a raised alarm asserted until acknowledged.
    pub latching: bool,
}

impl Default for AlarmConfig {
    fn default() -> Self {
        AlarmConfig {
            margin: 0.1,
            absolute_limit: None,
            on_delay: 0.5,
            off_delay: 2.0,
            hysteresis: 0.05,
            latching: false,
        }
    }
}

/// A setting of [`AlarmConfig`] that is out of its domain.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("alarm setting `{field}` = {value}: {reason}")]
pub struct AlarmConfigError {
    pub field: &'static str,
    pub value: f64,
    pub reason: &'static str,
}

impl AlarmConfig {
    /// Checks every field; the error names the first bad one and its value.
    pub fn validate(&self) -> Result<(), AlarmConfigError> {
        let check = |field, value: f64, ok: bool, reason| {
            if ok && value.is_finite() {
                Ok(())
            } else {
                Err(AlarmConfigError {
                    field,
                    value,
                    reason,
                })
            }
        };
        check(
            "margin",
            self.margin,
            self.margin >= 0.0,
            "must be finite and ≥ 0",
        )?;
        if let Some(l) = self.absolute_limit {
            check("absolute_limit", l, l > 0.0, "must be finite and > 0 [m]")?;
        }
        check(
            "on_delay",
            self.on_delay,
            self.on_delay >= 0.0,
            "must be ≥ 0 [s]",
        )?;
        check(
            "off_delay",
            self.off_delay,
            self.off_delay >= 0.0,
            "must be ≥ 0 [s]",
        )?;
        check(
            "hysteresis",
            self.hysteresis,
            (0.0..1.0).contains(&self.hysteresis),
            "must be in [0, 1)",
        )
    }

    /// The alarm threshold for a band whose upper bound is `upper` [m].
    pub fn threshold(&self, upper: f64) -> f64 {
        let t = upper * (1.0 + self.margin);
        self.absolute_limit.map_or(t, |l| t.min(l))
    }

    /// The level below which an exceedance counts as cleared [m].
    pub fn clear_level(&self, threshold: f64) -> f64 {
        threshold * (1.0 - self.hysteresis)
    }
}

/// The published state, also the `state` field of `AlarmState.msg` (same numbering).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum State {
    /// No exceedance.
    Normal = 0,
    /// Exceeding, waiting for the on-delay.
    Pending = 1,
    /// Alarm raised, condition present.
    Active = 2,
    /// Below the clear level, waiting for the off-delay (still asserted).
    Clearing = 3,
    /// Condition cleared but the latch holds until acknowledged (still asserted).
    Latched = 4,
}

/// Whether the last evaluation could decide, and if not why.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum Decision {
    Evaluated = 0,
    /// The speed is outside the surrogate's range.
    OutOfRange = 1,
    /// No measurement (yet, or not usable).
    NoMeasurement = 2,
    /// The alarm is not armed: the node serves the uncalibrated prior band and is configured
    /// (`calibration.uncalibrated_alarm: disarmed`) not to alarm on it.
    NotArmed = 3,
    /// The speed input is stale (no message for longer than the stale timeout): the band is
    /// not known, so neither is the threshold.
    Stale = 4,
}

/// One evaluation's inputs from the band at the current speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BandInput {
    /// Upper bound of the predicted band [m].
    pub upper: f64,
    /// Inside the surrogate's speed range.
    pub in_range: bool,
}

/// What one evaluation concluded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Verdict {
    pub state: State,
    /// The alarm output: raised and not (yet) cleared or acknowledged.
    pub asserted: bool,
    /// A latch is held (only with latching).
    pub latched: bool,
    pub decision: Decision,
    /// Alarm threshold, NaN without a decision [m].
    pub threshold: f64,
    /// Measured − threshold, NaN without a decision [m].
    pub residual: f64,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Cond {
    Normal,
    Pending { since: f64 },
    Active,
    Clearing { since: f64 },
}

/// The alarm state machine. Feed it with [`Alarm::evaluate`]; acknowledge with [`Alarm::acknowledge`].
#[derive(Debug, Clone)]
pub struct Alarm {
    cfg: AlarmConfig,
    cond: Cond,
    latch: bool,
    last: Verdict,
}

impl Alarm {
    pub fn new(cfg: AlarmConfig) -> Self {
        Alarm {
            cfg,
            cond: Cond::Normal,
            latch: false,
            last: Verdict {
                state: State::Normal,
                asserted: false,
                latched: false,
                decision: Decision::NoMeasurement,
                threshold: f64::NAN,
                residual: f64::NAN,
            },
        }
    }

    pub fn config(&self) -> &AlarmConfig {
        &self.cfg
    }

    /// New settings; the state (and a held latch) carries over.
    pub fn set_config(&mut self, cfg: AlarmConfig) {
        self.cfg = cfg;
    }

    /// The last verdict.
    pub fn verdict(&self) -> Verdict {
        self.last
    }

    /// One evaluation at time `t` [s] with the measured amplitude `measured` [m] (None: none usable)
    /// and the band at the current speed.
    pub fn evaluate(&mut self, t: f64, measured: Option<f64>, band: BandInput) -> Verdict {
        let (decision, threshold) = match measured {
            _ if !band.in_range || !band.upper.is_finite() => (Decision::OutOfRange, f64::NAN),
            None => (Decision::NoMeasurement, f64::NAN),
            Some(_) => (Decision::Evaluated, self.cfg.threshold(band.upper)),
        };
        match (decision, measured) {
            (Decision::Evaluated, Some(m)) => {
                let was_raised = matches!(self.cond, Cond::Active | Cond::Clearing { .. });
                let exceeds = m > threshold;
                let cleared = m < self.cfg.clear_level(threshold);
                self.cond = match self.cond {
                    Cond::Normal if exceeds => Cond::Pending { since: t },
                    Cond::Normal => Cond::Normal,
                    Cond::Pending { .. } if !exceeds => Cond::Normal,
                    Cond::Pending { since } => Cond::Pending { since },
                    Cond::Active if cleared => Cond::Clearing { since: t },
                    Cond::Active => Cond::Active,
                    Cond::Clearing { .. } if !cleared => Cond::Active,
                    Cond::Clearing { since } => Cond::Clearing { since },
                };
                // Delays are checked after the transition so a zero delay acts at once.
                if let Cond::Pending { since } = self.cond {
                    if t - since >= self.cfg.on_delay {
                        self.cond = Cond::Active;
                    }
                }
                if let Cond::Clearing { since } = self.cond {
                    if t - since >= self.cfg.off_delay {
                        self.cond = Cond::Normal;
                    }
                }
                // The latch is set when the alarm raises, not while it stays raised, so an
                // acknowledgement during the alarm is remembered.
                if self.cond == Cond::Active && !was_raised && self.cfg.latching {
                    self.latch = true;
                }
            }
            // No decision: restart the timers, hold what is raised.
            _ => {
                self.cond = match self.cond {
                    Cond::Pending { .. } => Cond::Normal,
                    Cond::Clearing { .. } => Cond::Active,
                    c => c,
                };
            }
        }
        let residual = measured.map_or(f64::NAN, |m| m - threshold);
        self.last = self.verdict_for(decision, threshold, residual);
        self.last
    }

    /// No decision because the speed input is stale: as for any missing decision, an on-delay or
    /// off-delay under way restarts (Pending is Normal again, Clearing Active again) and what is
    /// raised stays raised, so a silent plant neither raises nor clears an alarm on a timer.
    pub fn stale(&mut self) -> Verdict {
        self.cond = match self.cond {
            Cond::Pending { .. } => Cond::Normal,
            Cond::Clearing { .. } => Cond::Active,
            c => c,
        };
        self.last = self.verdict_for(Decision::Stale, f64::NAN, f64::NAN);
        self.last
    }

    /// No decision because the alarm is not armed: the condition returns to normal (a held latch
    /// stays until acknowledged).
    pub fn disarm(&mut self) -> Verdict {
        self.cond = Cond::Normal;
        self.last = self.verdict_for(Decision::NotArmed, f64::NAN, f64::NAN);
        self.last
    }

    /// Acknowledges a latched alarm: the latch is released. If the condition is still present the
    /// alarm stays asserted until it clears; otherwise it returns to normal at once.
    pub fn acknowledge(&mut self) -> Verdict {
        self.latch = false;
        let v = self.last;
        self.last = self.verdict_for(v.decision, v.threshold, v.residual);
        self.last
    }

    /// Holds the latch again, as it was before a restart (the journal said it was held): the
    /// alarm is asserted, in [`State::Latched`] until acknowledged, whatever comes next.
    pub fn restore_latch(&mut self) -> Verdict {
        self.latch = true;
        let v = self.last;
        self.last = self.verdict_for(v.decision, v.threshold, v.residual);
        self.last
    }

    fn verdict_for(&self, decision: Decision, threshold: f64, residual: f64) -> Verdict {
        let state = match self.cond {
            Cond::Normal if self.latch => State::Latched,
            Cond::Normal => State::Normal,
            Cond::Pending { .. } if self.latch => State::Latched,
            Cond::Pending { .. } => State::Pending,
            Cond::Active => State::Active,
            Cond::Clearing { .. } => State::Clearing,
        };
        Verdict {
            state,
            asserted: matches!(state, State::Active | State::Clearing | State::Latched),
            latched: self.latch,
            decision,
            threshold,
            residual,
        }
    }
}

/// Staleness of the two telemetry inputs: no message for longer than `timeout` makes it stale.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Freshness {
    /// Longest allowed silence [s].
    pub timeout: f64,
    last_speed: Option<f64>,
    last_measurement: Option<f64>,
    start: f64,
}

/// Staleness verdict at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Staleness {
    pub speed_stale: bool,
    pub measurement_stale: bool,
}

impl Freshness {
    /// Tracking starts at `start` [s]: an input never seen is stale once `timeout` has passed.
    pub fn new(timeout: f64, start: f64) -> Self {
        Freshness {
            timeout,
            last_speed: None,
            last_measurement: None,
            start,
        }
    }

    /// A speed sample arrived at `t` [s].
    pub fn speed(&mut self, t: f64) {
        self.last_speed = Some(t);
    }

    /// A measurement arrived at `t` [s].
    pub fn measurement(&mut self, t: f64) {
        self.last_measurement = Some(t);
    }

    /// Which inputs are stale at `now` [s].
    pub fn at(&self, now: f64) -> Staleness {
        let stale = |last: Option<f64>| now - last.unwrap_or(self.start) > self.timeout;
        Staleness {
            speed_stale: stale(self.last_speed),
            measurement_stale: stale(self.last_measurement),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const UPPER: f64 = 10e-6;

    fn band() -> BandInput {
        BandInput {
            upper: UPPER,
            in_range: true,
        }
    }

    fn cfg() -> AlarmConfig {
        AlarmConfig {
            margin: 0.2,
            absolute_limit: None,
            on_delay: 1.0,
            off_delay: 2.0,
            hysteresis: 0.1,
            latching: false,
        }
    }

    /// Runs a timeline of (t, measured) at a constant band; returns the states.
    fn run(a: &mut Alarm, steps: &[(f64, f64)]) -> Vec<State> {
        steps
            .iter()
            .map(|&(t, m)| a.evaluate(t, Some(m), band()).state)
            .collect()
    }

    // Threshold 12 µm, clear level 10.8 µm.
    const HI: f64 = 13e-6;
    const MID: f64 = 11.5e-6; // below threshold, above the clear level
    const LO: f64 = 9e-6;

    #[test]
    fn threshold_margin_and_cap() {
        let c = cfg();
        assert!((c.threshold(UPPER) - 12e-6).abs() < 1e-18);
        let capped = AlarmConfig {
            absolute_limit: Some(11e-6),
            ..c
        };
        assert_eq!(capped.threshold(UPPER), 11e-6);
        assert!((c.clear_level(12e-6) - 10.8e-6).abs() < 1e-18);
    }

    #[test]
    fn on_delay_filters_short_exceedances() {
        let mut a = Alarm::new(cfg());
        use State::*;
        let s = run(
            &mut a,
            &[
                (0.0, LO),
                (1.0, HI),
                (1.5, HI),
                (1.9, LO),
                (2.0, HI),
                (2.9, HI),
                (3.0, HI),
            ],
        );
        assert_eq!(
            s,
            [Normal, Pending, Pending, Normal, Pending, Pending, Active]
        );
        let v = a.verdict();
        assert!(v.asserted && !v.latched);
        assert!((v.residual - (HI - 12e-6)).abs() < 1e-18);
    }

    #[test]
    fn clears_with_hysteresis_and_off_delay() {
        let mut a = Alarm::new(cfg());
        use State::*;
        let s = run(
            &mut a,
            &[
                (0.0, HI),
                (1.0, HI),  // active
                (2.0, MID), // under the threshold but not the clear level: stays active
                (3.0, LO),  // clearing starts
                (4.0, MID), // back above the clear level: active again
                (5.0, LO),
                (6.9, LO),
                (7.0, LO), // 2 s below the clear level
            ],
        );
        assert_eq!(
            s,
            [Pending, Active, Active, Clearing, Active, Clearing, Clearing, Normal]
        );
        assert!(!a.verdict().asserted);
    }

    #[test]
    fn latch_holds_until_acknowledged() {
        let mut a = Alarm::new(AlarmConfig {
            latching: true,
            off_delay: 0.0,
            on_delay: 0.0,
            ..cfg()
        });
        use State::*;
        assert_eq!(
            run(&mut a, &[(0.0, HI), (1.0, LO), (2.0, LO)]),
            [Active, Latched, Latched]
        );
        assert!(a.verdict().asserted && a.verdict().latched);
        let v = a.acknowledge();
        assert_eq!(v.state, Normal);
        assert!(!v.asserted && !v.latched);
        // Acknowledging while the condition is present releases the latch but not the alarm.
        assert_eq!(run(&mut a, &[(3.0, HI)]), [Active]);
        let v = a.acknowledge();
        assert_eq!(v.state, Active);
        assert!(v.asserted && !v.latched);
        // The acknowledgement is remembered: when the condition clears the alarm returns to
        // normal; the next raise latches again.
        assert_eq!(run(&mut a, &[(4.0, HI), (5.0, LO)]), [Active, Normal]);
        assert_eq!(run(&mut a, &[(6.0, HI), (7.0, LO)]), [Active, Latched]);
    }

    #[test]
    fn without_latching_acknowledge_changes_nothing() {
        let mut a = Alarm::new(AlarmConfig {
            on_delay: 0.0,
            ..cfg()
        });
        run(&mut a, &[(0.0, HI)]);
        assert_eq!(a.acknowledge().state, State::Active);
    }

    #[test]
    fn out_of_range_gives_no_decision_and_restarts_timers() {
        let mut a = Alarm::new(cfg());
        let out = BandInput {
            upper: UPPER,
            in_range: false,
        };
        a.evaluate(0.0, Some(HI), band());
        assert_eq!(a.verdict().state, State::Pending);
        let v = a.evaluate(0.9, Some(HI), out);
        assert_eq!(v.decision, Decision::OutOfRange);
        assert!(v.threshold.is_nan() && v.residual.is_nan());
        assert_eq!(v.state, State::Normal);
        // The on-delay restarts from the next in-range exceedance.
        assert_eq!(a.evaluate(1.5, Some(HI), band()).state, State::Pending);
        assert_eq!(a.evaluate(2.4, Some(HI), band()).state, State::Pending);
        assert_eq!(a.evaluate(2.5, Some(HI), band()).state, State::Active);
        // An active alarm holds through no-decision periods, even with a low measurement.
        let v = a.evaluate(3.0, Some(LO), out);
        assert_eq!(v.state, State::Active);
        assert!(v.asserted);
        // A non-finite band is no decision too.
        let nan = BandInput {
            upper: f64::NAN,
            in_range: true,
        };
        assert_eq!(
            a.evaluate(3.1, Some(LO), nan).decision,
            Decision::OutOfRange
        );
        assert_eq!(
            a.evaluate(3.2, None, band()).decision,
            Decision::NoMeasurement
        );
        assert_eq!(a.verdict().state, State::Active);
    }

    #[test]
    fn validation_names_field_and_value() {
        let bad = [
            AlarmConfig {
                margin: -0.1,
                ..cfg()
            },
            AlarmConfig {
                hysteresis: 1.0,
                ..cfg()
            },
            AlarmConfig {
                on_delay: f64::NAN,
                ..cfg()
            },
            AlarmConfig {
                off_delay: -1.0,
                ..cfg()
            },
            AlarmConfig {
                absolute_limit: Some(0.0),
                ..cfg()
            },
        ];
        let fields = [
            "margin",
            "hysteresis",
            "on_delay",
            "off_delay",
            "absolute_limit",
        ];
        for (c, f) in bad.iter().zip(fields) {
            let e = c.validate().unwrap_err();
            assert_eq!(e.field, f);
            assert!(e.to_string().contains(f));
        }
        assert!(cfg().validate().is_ok());
    }

    #[test]
    fn a_stale_speed_restarts_the_delays_and_holds_what_is_raised() {
        let cfg = AlarmConfig {
            on_delay: 1.0,
            off_delay: 1.0,
            ..AlarmConfig::default()
        };
        let band = || BandInput {
            upper: 1.0,
            in_range: true,
        };
        let hi = 2.0 * cfg.threshold(1.0);
        let mut a = Alarm::new(cfg);
        assert_eq!(a.evaluate(0.0, Some(hi), band()).state, State::Pending);
        let v = a.stale();
        assert_eq!((v.state, v.decision), (State::Normal, Decision::Stale));
        assert!(v.threshold.is_nan() && v.residual.is_nan() && !v.asserted);
        // The on-delay counts again from the first sample after the silence.
        assert_eq!(a.evaluate(5.0, Some(hi), band()).state, State::Pending);
        assert_eq!(a.evaluate(5.5, Some(hi), band()).state, State::Pending);
        assert_eq!(a.evaluate(6.0, Some(hi), band()).state, State::Active);
        // Raised, then clearing, then silent: raised it stays.
        assert_eq!(a.evaluate(6.1, Some(0.0), band()).state, State::Clearing);
        let v = a.stale();
        assert_eq!((v.state, v.asserted), (State::Active, true));
        assert_eq!(a.evaluate(9.0, Some(0.0), band()).state, State::Clearing);
        assert_eq!(a.evaluate(10.0, Some(0.0), band()).state, State::Normal);
    }

    #[test]
    fn staleness() {
        let mut f = Freshness::new(1.0, 0.0);
        assert_eq!(
            f.at(0.5),
            Staleness {
                speed_stale: false,
                measurement_stale: false
            }
        );
        assert!(f.at(1.5).speed_stale && f.at(1.5).measurement_stale);
        f.speed(1.2);
        f.measurement(0.1);
        let s = f.at(2.0);
        assert!(!s.speed_stale && s.measurement_stale);
        assert!(f.at(2.3).speed_stale);
    }
}
