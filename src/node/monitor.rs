//! The node's logic without DDS: input checks and counters, the alarm, staleness, and the
//! messages it publishes. The DDS layer (`crate::host`) only moves messages in and out of this.

use crate::alarm::{Alarm, BandInput, Decision, Freshness, State, Verdict};
use crate::config::node::{Direction, Effect, NodeSettings, SettingsError, UncalibratedAlarm};
use crate::config::tracking::MEASURED_CHANNEL;
use crate::msgs::{
    AlarmState, Alert, DiagnosticArray, DiagnosticStatus, Header, KeyValue, Prediction, Time,
};
use crate::node::band::{Band, BandModel, BoundKind, ParamSetting, UncertainParameter};
use crate::node::diagnosis::{Diagnoser, DiagnosisRequest};
use crate::node::early_warning::{EarlyWarning, Warning};
use crate::node::worker::RebuildStatus;
use crate::ros_args::ParamValue;
use crate::sample::Quantity;

/// Counts of what came in and what was refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Counters {
    pub speed_samples: u64,
    pub predictions: u64,
    pub out_of_range: u64,
    pub measurements: u64,
    /// NaN, infinite, negative or above `max_speed`.
    pub bad_speed: u64,
    /// NaN, infinite or negative.
    pub bad_measurement: u64,
    /// Parameter-topic updates or parameter sets refused.
    pub bad_parameter: u64,
    pub acknowledgements: u64,
}

/// An input refused, with the reason (counted, reported in diagnostics).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Rejected {
    #[error("shaft_speed = {value:?} {unit}: {reason}")]
    Speed {
        value: f64,
        unit: &'static str,
        reason: &'static str,
    },
    #[error("measured amplitude = {value:?} m: {reason}")]
    Measurement { value: f64, reason: &'static str },
    #[error(transparent)]
    Parameter(#[from] SettingsError),
}

/// The channel a monitor watches: what its predictions and alarms say they are for.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelInfo {
    /// `measured` (fed on `vibration/measured`) or a `tracking.channels[].name`.
    pub name: String,
    /// Order of the pinion speed [-].
    pub order: f64,
    /// What the band is of.
    pub quantity: Quantity,
    /// Finite-element node of the monitored point.
    pub node: u32,
    /// Its direction.
    pub direction: Direction,
    /// The topics its speed and its measurement come from, as `/diagnostics` names them when they
    /// go stale (`shaft_speed`, `vibration/measured`; a tracked channel's come from its blocks:
    /// `keyphasor` or `shaft_speed`, and `vibration/waveform`).
    pub inputs: [&'static str; 2],
}

impl ChannelInfo {
    /// The measured-amplitude channel of `settings` (displacement at the configured point), at
    /// the configured load's `order`.
    pub fn measured(settings: &NodeSettings, order: f64) -> Self {
        ChannelInfo {
            name: MEASURED_CHANNEL.into(),
            order,
            quantity: Quantity::Displacement,
            node: settings.monitored_node,
            direction: settings.direction,
            inputs: ["shaft_speed", "vibration/measured"],
        }
    }
}

/// The condition monitor of one channel.
pub struct Monitor {
    settings: NodeSettings,
    channel: ChannelInfo,
    alarm: Alarm,
    fresh: Freshness,
    counters: Counters,
    measured: Option<f64>,
    /// Last good speed [rad/s], its band and the surrogate id.
    last: Option<(f64, Band, u64)>,
    /// Calibration of the band in force (0: the prior band).
    calibration_id: u64,
    last_rejection: Option<String>,
    /// The early warning on the residuals (crate::detection).
    warning: EarlyWarning,
    /// What it raised and cleared since [`Monitor::take_warnings`] was last called.
    warnings: Vec<Warning>,
    /// The diagnosis of what it raises (crate::diagnosis).
    diagnoser: Diagnoser,
    /// Diagnoses due since [`Monitor::take_diagnosis_requests`] was last called.
    diagnosis_requests: Vec<DiagnosisRequest>,
}

impl Monitor {
    /// Starts monitoring at time `now` [s] (inputs become stale `stale_timeout` after it).
    pub fn new(settings: NodeSettings, now: f64) -> Self {
        Monitor {
            warning: EarlyWarning::new(settings.detection),
            warnings: Vec::new(),
            diagnoser: Diagnoser::new(settings.diagnosis),
            diagnosis_requests: Vec::new(),
            channel: ChannelInfo::measured(&settings, 1.0),
            alarm: Alarm::new(settings.alarm),
            fresh: Freshness::new(settings.stale_timeout, now),
            settings,
            counters: Counters::default(),
            measured: None,
            last: None,
            calibration_id: 0,
            last_rejection: None,
        }
    }

    /// For channel `channel` (the default is the measured channel at order 1).
    pub fn with_channel(mut self, channel: ChannelInfo) -> Self {
        self.channel = channel;
        self
    }

    /// The channel watched.
    pub fn channel(&self) -> &ChannelInfo {
        &self.channel
    }

    /// Whether the alarm decides on the band in force: always on a calibrated band, on the prior
    /// band unless configured `disarmed`.
    pub fn armed(&self) -> bool {
        self.calibration_id > 0
            || self.settings.calibration.uncalibrated_alarm == UncalibratedAlarm::Prior
    }

    pub fn settings(&self) -> &NodeSettings {
        &self.settings
    }

    /// Takes back the uncertain-parameter change of a failed rebuild ([`NodeSettings::revert_failed`]),
    /// so that the settings, and what the node reports, are those of the band in force.
    pub fn revert_failed(
        &mut self,
        failed: &crate::node::band::UncertainParams,
        in_force: &crate::node::band::UncertainParams,
    ) -> Vec<UncertainParameter> {
        self.settings.revert_failed(failed, in_force)
    }

    pub fn counters(&self) -> Counters {
        self.counters
    }

    pub fn verdict(&self) -> Verdict {
        self.alarm.verdict()
    }

    fn reject<T>(&mut self, r: Rejected) -> Result<T, Rejected> {
        self.last_rejection = Some(r.to_string());
        Err(r)
    }

    /// A speed sample `raw` (in the configured unit) at time `t` [s]: the prediction to publish,
    /// and whether the alarm state changed.
    pub fn on_speed(
        &mut self,
        t: f64,
        raw: f64,
        model: &dyn BandModel,
        header: Header,
    ) -> Result<(Prediction, bool), Rejected> {
        self.counters.speed_samples += 1;
        let unit = self.settings.speed_unit;
        let omega = unit.to_rad_per_s(raw);
        let reason = if !raw.is_finite() {
            Some("not a finite number")
        } else if raw < 0.0 {
            Some("negative")
        } else if raw.is_sign_negative() {
            // −0.0: the sign bit of a reversed or mis-scaled sensor; refused like any negative.
            Some("negative zero (−0.0)")
        } else if omega > self.settings.max_speed {
            Some("above max_speed")
        } else {
            None
        };
        if let Some(reason) = reason {
            self.counters.bad_speed += 1;
            return self.reject(Rejected::Speed {
                value: raw,
                unit: unit.name(),
                reason,
            });
        }
        self.on_speed_si(t, omega, model, header)
    }

    /// A speed `omega` [rad/s] already checked and in SI (a tracked channel's block speed) at
    /// time `t` [s]: the prediction to publish, and whether the alarm state changed.
    pub fn on_speed_si(
        &mut self,
        t: f64,
        omega: f64,
        model: &dyn BandModel,
        header: Header,
    ) -> Result<(Prediction, bool), Rejected> {
        self.fresh.speed(t);
        let band = model.predict(omega);
        let id = model.id();
        self.last = Some((omega, band, id));
        self.calibration_id = model.calibration_id();
        self.warnings.extend(self.warning.on_band(t, &band, model));
        self.diagnoser.on_band(model);
        self.counters.predictions += 1;
        if !band.in_range {
            self.counters.out_of_range += 1;
        }
        let changed = self.evaluate(t);
        let v = self.alarm.verdict();
        let (measurement_lower, measurement_upper) = self.warning.measurement_band();
        let msg = Prediction {
            header,
            shaft_speed: omega,
            monitored_node: self.channel.node,
            direction: match self.channel.direction {
                Direction::X => Prediction::DIRECTION_X,
                Direction::Y => Prediction::DIRECTION_Y,
            },
            mean: band.mean,
            std: band.std,
            lower: band.lower,
            upper: band.upper,
            alarm_threshold: if band.in_range {
                self.settings.alarm.threshold(band.upper)
            } else {
                f64::NAN
            },
            bounds_kind: match band.kind {
                BoundKind::Interval => Prediction::BOUNDS_INTERVAL,
                BoundKind::Quantile { .. } => Prediction::BOUNDS_QUANTILE,
            },
            in_range: band.in_range && v.decision != Decision::OutOfRange,
            surrogate_id: id,
            band_source: if self.calibration_id > 0 {
                Prediction::BAND_CALIBRATED
            } else {
                Prediction::BAND_PRIOR
            },
            calibration_id: self.calibration_id,
            alarm_armed: self.armed(),
            channel: self.channel.name.clone(),
            order: self.channel.order,
            quantity: self.channel.quantity.code(),
            measurement_lower,
            measurement_upper,
            measurement_coverage: self.settings.detection.coverage,
        };
        Ok((msg, changed))
    }

    /// A measured amplitude `m` [m] at time `t` [s]; true if the alarm state changed.
    pub fn on_measurement(&mut self, t: f64, m: f64) -> Result<bool, Rejected> {
        if !m.is_finite() || m < 0.0 {
            self.counters.bad_measurement += 1;
            let reason = if m.is_finite() {
                "negative"
            } else {
                "not a finite number"
            };
            return self.reject(Rejected::Measurement { value: m, reason });
        }
        self.counters.measurements += 1;
        self.fresh.measurement(t);
        self.measured = Some(m);
        if self.armed() && !self.fresh.at(t).speed_stale {
            let w = self.warning.on_measurement(t, m);
            if let (Some(p), Some((speed, ..))) = (self.warning.predictive(), self.last) {
                let rho = self.warning.statistic().rho;
                let due = self
                    .diagnoser
                    .on_measurement(t, speed, m, &p, rho, w.as_ref());
                self.diagnosis_requests
                    .extend(due.map(|r| DiagnosisRequest {
                        channel: self.channel.name.clone(),
                        ..r
                    }));
            }
            self.warnings.extend(w);
        }
        Ok(self.evaluate(t))
    }

    /// The early warning of this channel: its measurement band, residual and change in force.
    pub fn early_warning(&self) -> &EarlyWarning {
        &self.warning
    }

    /// What the early warning raised and cleared since the last call, in order.
    pub fn take_warnings(&mut self) -> Vec<Warning> {
        std::mem::take(&mut self.warnings)
    }

    /// The diagnoses due since the last call, in order (crate::node::diagnosis).
    pub fn take_diagnosis_requests(&mut self) -> Vec<DiagnosisRequest> {
        std::mem::take(&mut self.diagnosis_requests)
    }

    /// Re-evaluates the alarm with the latest band and measurement; true if its state changed.
    fn evaluate(&mut self, t: f64) -> bool {
        let Some((_, band, _)) = self.last else {
            return false;
        };
        let before = self.alarm.verdict();
        let fresh = self.fresh.at(t);
        let measured = if fresh.measurement_stale {
            None
        } else {
            self.measured
        };
        let after = if !self.armed() {
            self.alarm.disarm()
        } else if fresh.speed_stale {
            self.alarm.stale()
        } else {
            self.alarm.evaluate(
                t,
                measured,
                BandInput {
                    upper: band.upper,
                    in_range: band.in_range,
                },
            )
        };
        (
            before.state,
            before.asserted,
            before.latched,
            before.decision,
        ) != (after.state, after.asserted, after.latched, after.decision)
    }

    /// The periodic check at `now` [s]: once the speed input is stale the alarm has no decision
    /// ([`Decision::Stale`], said so in its state and `/diagnostics`), instead of a Pending or
    /// Clearing timer frozen at the last sample. True if its state changed.
    pub fn on_tick(&mut self, now: f64) -> bool {
        if !self.fresh.at(now).speed_stale || self.alarm.verdict().decision == Decision::Stale {
            return false;
        }
        self.evaluate(now)
    }

    /// Holds the alarm latched again after a restart (its journal ended latched); true if its
    /// state changed.
    pub fn restore_latch(&mut self) -> bool {
        let before = self.alarm.verdict();
        let after = self.alarm.restore_latch();
        (before.state, before.latched) != (after.state, after.latched)
    }

    /// Acknowledges the alarm; true if its state changed.
    pub fn acknowledge(&mut self) -> bool {
        self.counters.acknowledgements += 1;
        let before = self.alarm.verdict();
        let after = self.alarm.acknowledge();
        (before.state, before.latched) != (after.state, after.latched)
    }

    /// A parameter-topic update. On success, the surrogate parameters to rebuild for.
    pub fn on_uncertain(
        &mut self,
        k: UncertainParameter,
        scale: f64,
        deviation: f64,
    ) -> Result<crate::node::band::UncertainParams, Rejected> {
        match self
            .settings
            .set_uncertain(k, ParamSetting { scale, deviation })
        {
            Ok(()) => Ok(self.settings.uncertain_params()),
            Err(e) => {
                self.counters.bad_parameter += 1;
                self.reject(e.into())
            }
        }
    }

    /// Checks a parameter set without applying it (the parameter-service validator).
    pub fn check_param(&self, name: &str, value: &ParamValue) -> Result<Effect, SettingsError> {
        self.settings.clone().apply_param(name, value)
    }

    /// Applies a parameter (already validated by the service, but checked again).
    pub fn on_param(&mut self, name: &str, value: &ParamValue) -> Result<Effect, Rejected> {
        match self.settings.apply_param(name, value) {
            Ok(e) => {
                self.alarm.set_config(self.settings.alarm);
                self.warning.set_config(self.settings.detection);
                self.diagnoser.set_config(self.settings.diagnosis);
                self.fresh.timeout = self.settings.stale_timeout;
                Ok(e)
            }
            Err(e) => {
                self.counters.bad_parameter += 1;
                self.reject(e.into())
            }
        }
    }

    /// The alarm message for the current state.
    pub fn alarm_msg(&self, header: Header) -> AlarmState {
        let v = self.alarm.verdict();
        let (speed, band, id) = self.last.unwrap_or((
            f64::NAN,
            Band {
                mean: f64::NAN,
                std: f64::NAN,
                lower: f64::NAN,
                upper: f64::NAN,
                kind: BoundKind::Interval,
                in_range: false,
            },
            0,
        ));
        AlarmState {
            header,
            state: v.state as u8,
            asserted: v.asserted,
            latched: v.latched,
            decision: v.decision as u8,
            measured: self.measured.unwrap_or(f64::NAN),
            lower: band.lower,
            upper: band.upper,
            threshold: v.threshold,
            residual: v.residual,
            shaft_speed: speed,
            surrogate_id: id,
            calibration_id: self.calibration_id,
            channel: self.channel.name.clone(),
            order: self.channel.order,
        }
    }

    /// The early-warning message for the current state; `stamp_of` turns a monitor time [s] into
    /// a ROS time.
    pub fn alert_msg(&self, header: Header, stamp_of: impl Fn(f64) -> Time) -> Alert {
        let w = &self.warning;
        let st = w.statistic();
        let (lower, upper) = w.measurement_band();
        let change = w.change();
        let d = &self.settings.detection;
        let decision = if !d.enabled {
            Alert::DECISION_DISABLED
        } else if !self.armed() || lower.is_nan() {
            Alert::DECISION_NO_BAND
        } else if st.learning {
            Alert::DECISION_LEARNING
        } else {
            Alert::DECISION_EVALUATED
        };
        let nan = f64::NAN;
        Alert {
            header,
            state: match change.map(|c| c.direction) {
                None => Alert::STATE_NONE,
                Some(crate::detection::Direction::Up) => Alert::STATE_UP,
                Some(crate::detection::Direction::Down) => Alert::STATE_DOWN,
            },
            decision,
            raised_at: change.map_or(Time::default(), |c| stamp_of(c.raised_at)),
            onset: change.map_or(Time::default(), |c| stamp_of(c.onset)),
            change: change.map_or(nan, |c| c.relative),
            shift: change.map_or(nan, |c| c.shift),
            residual: w.last_residual(),
            measured: self.measured.unwrap_or(nan),
            measurement_lower: lower,
            measurement_upper: upper,
            statistic_up: st.up,
            statistic_down: st.down,
            threshold: st.threshold,
            false_alarm_interval: d.false_alarm_interval,
            surrogate_id: self.last.map_or(0, |l| l.2),
            calibration_id: self.calibration_id,
            channel: self.channel.name.clone(),
            order: self.channel.order,
        }
    }

    /// The `/diagnostics` message at time `now` [s]: inputs (WARN when stale), surrogate (WARN when
    /// the last rebuild failed), alarm (WARN while asserted).
    pub fn diagnostics(
        &self,
        now: f64,
        node_fqn: &str,
        rebuild: &RebuildStatus,
        current_id: u64,
        header: Header,
    ) -> DiagnosticArray {
        let kv = |k: &str, v: String| KeyValue {
            key: k.into(),
            value: v,
        };
        let hw = self.settings.hardware_id.clone();
        let c = self.counters;
        let st = self.fresh.at(now);
        let mut stale = Vec::new();
        let [speed_input, measurement_input] = self.channel().inputs;
        if st.speed_stale {
            stale.push(speed_input);
        }
        if st.measurement_stale && measurement_input != speed_input {
            stale.push(measurement_input);
        }
        let inputs = DiagnosticStatus {
            level: if stale.is_empty() {
                DiagnosticStatus::OK
            } else {
                DiagnosticStatus::WARN
            },
            name: format!("{node_fqn}: inputs"),
            message: if stale.is_empty() {
                "inputs fresh".into()
            } else {
                format!(
                    "stale: {} (no message for > {} s)",
                    stale.join(", "),
                    self.settings.stale_timeout
                )
            },
            hardware_id: hw.clone(),
            values: vec![
                kv("speed_stale", st.speed_stale.to_string()),
                kv("measurement_stale", st.measurement_stale.to_string()),
                kv("speed_samples", c.speed_samples.to_string()),
                kv("predictions", c.predictions.to_string()),
                kv("out_of_range", c.out_of_range.to_string()),
                kv("measurements", c.measurements.to_string()),
                kv("bad_speed", c.bad_speed.to_string()),
                kv("bad_measurement", c.bad_measurement.to_string()),
                kv("bad_parameter", c.bad_parameter.to_string()),
                kv(
                    "last_rejection",
                    self.last_rejection.clone().unwrap_or_default(),
                ),
                kv(
                    "shaft_speed [rad/s]",
                    self.last.map_or(String::new(), |l| format!("{}", l.0)),
                ),
                kv(
                    "measured [m]",
                    self.measured.map_or(String::new(), |m| format!("{m:e}")),
                ),
            ],
        };
        let mut values = vec![
            kv("surrogate_id", current_id.to_string()),
            kv("builds", rebuild.builds.to_string()),
            kv("rebuild_failures", rebuild.failures.to_string()),
            kv("rebuilds_coalesced", rebuild.coalesced.to_string()),
            kv("rebuilding", rebuild.busy.to_string()),
            kv("last_rebuild [s]", format!("{:.3}", rebuild.last_duration)),
            kv(
                "last_rebuild_error",
                rebuild.last_error.clone().unwrap_or_default(),
            ),
        ];
        if let Some(p) = rebuild.params {
            for k in UncertainParameter::NODE {
                let s = p.get(k);
                values.push(kv(&format!("{}.scale", k.name()), s.scale.to_string()));
                values.push(kv(
                    &format!("{}.deviation", k.name()),
                    s.deviation.to_string(),
                ));
            }
        }
        let surrogate = DiagnosticStatus {
            level: if rebuild.last_error.is_some() {
                DiagnosticStatus::WARN
            } else {
                DiagnosticStatus::OK
            },
            name: format!("{node_fqn}: surrogate"),
            message: match &rebuild.last_error {
                Some(e) => format!("rebuild failed, keeping surrogate {current_id}: {e}"),
                None => format!("surrogate {current_id} in use"),
            },
            hardware_id: hw.clone(),
            values,
        };
        let v = self.alarm.verdict();
        let alarm = DiagnosticStatus {
            level: if v.asserted {
                DiagnosticStatus::WARN
            } else {
                DiagnosticStatus::OK
            },
            name: format!("{node_fqn}: alarm"),
            message: match (v.state, v.decision) {
                (_, Decision::OutOfRange) => "no decision: speed outside the surrogate's range",
                (_, Decision::NotArmed) => {
                    "not armed: uncalibrated (calibration.uncalibrated_alarm = disarmed)"
                }
                (State::Normal, Decision::NoMeasurement) => "no decision: no measurement",
                (State::Normal, Decision::Stale) => "no decision: the speed input is stale",
                (State::Active, Decision::Stale) => {
                    "ALARM held: the speed input is stale, no decision since"
                }
                (State::Normal, _) => "normal",
                (State::Pending, _) => "exceedance, waiting for the on-delay",
                (State::Active, _) => "ALARM: vibration above threshold",
                (State::Clearing, _) => "alarm clearing (off-delay)",
                (State::Latched, _) => "alarm latched, waiting for acknowledgement",
            }
            .into(),
            hardware_id: hw,
            values: vec![
                kv("state", format!("{:?}", v.state)),
                kv("asserted", v.asserted.to_string()),
                kv("latched", v.latched.to_string()),
                kv("decision", format!("{:?}", v.decision)),
                kv("threshold [m]", format!("{:e}", v.threshold)),
                kv("residual [m]", format!("{:e}", v.residual)),
                kv("acknowledgements", c.acknowledgements.to_string()),
            ],
        };
        let w = &self.warning;
        let st = w.statistic();
        let early = DiagnosticStatus {
            level: if w.change().is_some() {
                DiagnosticStatus::WARN
            } else {
                DiagnosticStatus::OK
            },
            name: format!("{node_fqn}: early warning"),
            message: match w.change() {
                Some(ch) => format!(
                    "CHANGE {}: {:+.1} % since {:.1} s ago",
                    ch.direction.name(),
                    100.0 * ch.relative,
                    now - ch.onset
                ),
                None if !self.settings.detection.enabled => "disabled".into(),
                None if st.learning => "learning the residuals' correlation".into(),
                None => "no change".into(),
            },
            hardware_id: self.settings.hardware_id.clone(),
            values: vec![
                kv("residual [sigma]", format!("{:.3}", w.last_residual())),
                kv("statistic up", format!("{:.3}", st.up)),
                kv("statistic down", format!("{:.3}", st.down)),
                kv("threshold", format!("{:.3}", st.threshold)),
                kv("lag-1 autocorrelation", format!("{:.3}", st.rho)),
                kv(
                    "false alarm interval [s]",
                    format!("{:e}", self.settings.detection.false_alarm_interval),
                ),
            ],
        };
        DiagnosticArray {
            header,
            status: vec![inputs, surrogate, alarm, early],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Const;
    impl BandModel for Const {
        fn id(&self) -> u64 {
            5
        }
        fn predict(&self, speed: f64) -> Band {
            Band {
                mean: 1e-6,
                std: 1e-7,
                lower: 0.8e-6,
                upper: 1.2e-6,
                kind: BoundKind::Interval,
                in_range: speed < 100.0,
            }
        }
    }

    fn settings() -> NodeSettings {
        let mut s = NodeSettings::default();
        s.alarm.on_delay = 0.0;
        s.alarm.off_delay = 0.0;
        s.alarm.margin = 0.5; // threshold 1.8 µm
        s
    }

    #[test]
    fn bad_inputs_are_counted_and_refused() {
        let mut m = Monitor::new(settings(), 0.0);
        for raw in [f64::NAN, -1.0, f64::INFINITY, 1e9, -0.0] {
            let e = m.on_speed(0.1, raw, &Const, Header::default()).unwrap_err();
            assert!(e.to_string().contains("shaft_speed"), "{e}");
        }
        assert!(m
            .on_speed(0.1, -0.0, &Const, Header::default())
            .unwrap_err()
            .to_string()
            .contains("−0.0"));
        for a in [f64::NAN, -1e-6] {
            m.on_measurement(0.1, a).unwrap_err();
        }
        m.on_uncertain(UncertainParameter::BearingDamping, 1.0, 1.0)
            .unwrap_err();
        m.on_uncertain(UncertainParameter::MeshStiffness, -1.0, 0.1)
            .unwrap_err();
        let c = m.counters();
        assert_eq!((c.bad_speed, c.bad_measurement, c.bad_parameter), (6, 2, 2));
        assert_eq!(c.predictions, 0);
        let d = m.diagnostics(0.2, "/n", &RebuildStatus::default(), 5, Header::default());
        let get = |k: &str| {
            d.status[0]
                .values
                .iter()
                .find(|kv| kv.key == k)
                .unwrap()
                .value
                .clone()
        };
        assert_eq!(get("bad_speed"), "6");
        // +0.0 is a machine at standstill: accepted.
        assert!(m.on_speed(0.3, 0.0, &Const, Header::default()).is_ok());
        assert!(get("last_rejection").contains("mesh_stiffness.scale"));
    }

    #[test]
    fn prediction_carries_the_band_and_threshold() {
        let mut m = Monitor::new(settings(), 0.0);
        let (p, _) = m.on_speed(0.0, 50.0, &Const, Header::default()).unwrap();
        assert_eq!(
            (p.mean, p.upper, p.surrogate_id, p.in_range),
            (1e-6, 1.2e-6, 5, true)
        );
        assert!((p.alarm_threshold - 1.8e-6).abs() < 1e-18);
        let (p, _) = m.on_speed(0.0, 150.0, &Const, Header::default()).unwrap();
        assert!(!p.in_range && p.alarm_threshold.is_nan());
        assert_eq!(m.counters().out_of_range, 1);
    }

    #[test]
    fn a_silent_speed_input_gives_a_stale_decision_not_a_frozen_timer() {
        let mut s = settings();
        s.alarm.on_delay = 5.0;
        let mut m = Monitor::new(s, 0.0);
        m.on_speed(0.0, 50.0, &Const, Header::default()).unwrap();
        m.on_measurement(0.1, 5e-6).unwrap();
        assert_eq!(m.verdict().state, State::Pending);
        // Nothing arrives: within the timeout no change, after it (2 s) no decision, said so.
        assert!(!m.on_tick(1.5));
        assert!(
            m.on_tick(2.5),
            "the state changes when the speed goes stale"
        );
        assert_eq!(
            (m.verdict().state, m.verdict().decision),
            (State::Normal, Decision::Stale)
        );
        assert!(!m.on_tick(3.5), "once");
        let d = m.diagnostics(3.5, "/n", &RebuildStatus::default(), 5, Header::default());
        assert_eq!(d.status[2].message, "no decision: the speed input is stale");
        // A measurement alone does not decide on a stale band either.
        m.on_measurement(4.0, 5e-6).unwrap();
        assert_eq!(m.verdict().decision, Decision::Stale);
        // The speed is back: the on-delay starts again from there.
        m.on_speed(10.0, 50.0, &Const, Header::default()).unwrap();
        m.on_measurement(10.1, 5e-6).unwrap();
        assert_eq!(
            (m.verdict().state, m.verdict().decision),
            (State::Pending, Decision::Evaluated)
        );
    }

    #[test]
    fn stale_measurement_is_no_decision_and_warns() {
        let mut m = Monitor::new(settings(), 0.0);
        m.on_speed(0.0, 50.0, &Const, Header::default()).unwrap();
        assert!(m.on_measurement(0.1, 5e-6).unwrap(), "raises at once");
        assert!(m.verdict().asserted);
        // 3 s later (timeout 2 s) the measurement is stale: no decision, the alarm holds.
        m.on_speed(3.1, 50.0, &Const, Header::default()).unwrap();
        assert_eq!(m.verdict().decision, Decision::NoMeasurement);
        assert!(m.verdict().asserted);
        let d = m.diagnostics(3.2, "/n", &RebuildStatus::default(), 5, Header::default());
        assert_eq!(d.status[0].level, DiagnosticStatus::WARN);
        assert!(d.status[0].message.contains("vibration/measured"));
        assert!(!d.status[0].message.contains("shaft_speed"));
    }
}
