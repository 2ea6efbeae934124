//! The early warning of one channel: the predictive band of the measurement, the standardized
//! residual, and the detector on it (crate::detection), on the band in force. A new band (another
//! surrogate or calibration) starts the detector afresh: its residuals are another law.

use crate::detection::{Cusum, DetectionConfig, Direction, Event, Predictive, Statistic};
use crate::node::band::{Band, BandModel};

/// A change in force: raised and not yet over.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Change {
    pub direction: Direction,
    /// When it was alerted [s].
    pub raised_at: f64,
    /// Its estimated start [s].
    pub onset: f64,
    /// Mean residual since the onset, in measurement-noise σ [-].
    pub shift: f64,
    /// The relative change of the amplitude it is [-].
    pub relative: f64,
}

/// What happened to the early warning, in the order it happened.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Warning {
    Raised(Change),
    /// The change of this direction is over at this time [s].
    Cleared(Direction, f64),
}

/// The early warning of a channel.
#[derive(Debug, Clone)]
pub struct EarlyWarning {
    config: DetectionConfig,
    /// `config.coverage_z()` and `config.nuisance_z()`, computed once [-].
    coverage_z: f64,
    nuisance_z: f64,
    /// The band the detector is on: (surrogate id, calibration id).
    key: (u64, u64),
    cusum: Cusum,
    predictive: Option<Predictive>,
    /// Standardized residual of the last measurement [-].
    last_z: f64,
    change: Option<Change>,
}

impl EarlyWarning {
    pub fn new(config: DetectionConfig) -> Self {
        EarlyWarning {
            cusum: Self::cusum(&config),
            coverage_z: config.coverage_z(),
            nuisance_z: config.nuisance_z(),
            config,
            key: (0, 0),
            predictive: None,
            last_z: f64::NAN,
            change: None,
        }
    }

    fn cusum(c: &DetectionConfig) -> Cusum {
        c.cusum()
    }

    /// New settings: the detector starts afresh.
    pub fn set_config(&mut self, config: DetectionConfig) {
        if config != self.config {
            *self = EarlyWarning {
                key: self.key,
                ..EarlyWarning::new(config)
            };
        }
    }

    /// The band `band` of `model` at the current speed, at time `t` [s]: the law of the next
    /// measurement. A different band than before restarts the detector (a change in force ends
    /// with it, at `t`).
    pub fn on_band(&mut self, t: f64, band: &Band, model: &dyn BandModel) -> Option<Warning> {
        let key = (model.id(), model.calibration_id());
        let mut ended = None;
        if key != self.key {
            ended = self.change.map(|c| Warning::Cleared(c.direction, t));
            *self = EarlyWarning {
                key,
                ..EarlyWarning::new(self.config)
            };
        }
        let (noise, model_error) = model
            .measurement_error()
            .map_or((self.config.prior_noise, 0.0), |e| (e.noise, e.model_error));
        self.predictive = band
            .in_range
            .then(|| Predictive::new(band.mean, band.std, model_error, noise))
            .flatten();
        ended
    }

    /// The band where the next measurement should fall, at the configured coverage, (lower,
    /// upper) [m]; NaN without a law.
    pub fn measurement_band(&self) -> (f64, f64) {
        self.predictive
            .map_or((f64::NAN, f64::NAN), |p| p.band(self.coverage_z))
    }

    /// A measurement `m` [m] at `t` [s], on the current band, when the node decides on it
    /// (armed, speed fresh). Returns what it raised or cleared.
    pub fn on_measurement(&mut self, t: f64, m: f64) -> Option<Warning> {
        let p = self.predictive?;
        self.last_z = p.standardized(m);
        if !self.config.enabled {
            return None;
        }
        let allowance = p.allowance(self.nuisance_z);
        match self.cusum.update(t, p.in_noise_units(m), allowance) {
            Event::None => None,
            Event::Raised(a) => {
                let c = Change {
                    direction: a.direction,
                    raised_at: a.time,
                    onset: a.onset,
                    shift: a.shift,
                    relative: p.relative_change(a.shift),
                };
                self.change = Some(c);
                Some(Warning::Raised(c))
            }
            Event::Cleared(d) => {
                self.change = None;
                Some(Warning::Cleared(d, t))
            }
        }
    }

    /// The law of the next measurement at the current speed, if there is one.
    pub fn predictive(&self) -> Option<Predictive> {
        self.predictive
    }

    /// The change in force, if any.
    pub fn change(&self) -> Option<Change> {
        self.change
    }

    /// The standardized residual of the last measurement [-] (NaN before one).
    pub fn last_residual(&self) -> f64 {
        self.last_z
    }

    /// The detector's statistics.
    pub fn statistic(&self) -> Statistic {
        self.cusum.statistic()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::node::band::{BoundKind, MeasurementError};

    struct Calibrated(u64);
    impl BandModel for Calibrated {
        fn id(&self) -> u64 {
            self.0
        }
        fn predict(&self, _: f64) -> Band {
            Band {
                mean: 1e-6,
                std: 1e-9,
                lower: 0.99e-6,
                upper: 1.01e-6,
                kind: BoundKind::Interval,
                in_range: true,
            }
        }
        fn calibration_id(&self) -> u64 {
            1
        }
        fn measurement_error(&self) -> Option<MeasurementError> {
            Some(MeasurementError {
                noise: 0.02,
                model_error: 0.0,
            })
        }
    }

    /// A +6 % step (3 noise σ at 2 %, the mean change of a 10 % bearing-damping loss on the
    /// paper's run-up) is alerted within a second at 25 Hz with its size; a new band clears it.
    #[test]
    fn a_step_of_three_noise_sigma_is_alerted_and_a_new_band_ends_it() {
        let config = DetectionConfig {
            learn_samples: 0,
            ..Default::default()
        };
        let mut w = EarlyWarning::new(config);
        let model = Calibrated(3);
        let band = model.predict(0.0);
        let mut raised = None;
        for i in 0..1000 {
            let t = i as f64 / 25.0;
            w.on_band(t, &band, &model);
            // deterministic "noise": ±1 σ alternating, mean zero
            let e: f64 = if i % 2 == 0 { 0.02 } else { -0.02 };
            let m = 1e-6 * (e + if t >= 20.0 { 0.06 } else { 0.0 }).exp();
            if let Some(Warning::Raised(c)) = w.on_measurement(t, m) {
                raised = Some(c);
                break;
            }
        }
        let c = raised.expect("not alerted");
        assert_eq!(c.direction, Direction::Up);
        assert!(c.raised_at >= 20.0 && c.raised_at < 21.0, "{c:?}");
        assert!((c.onset - 20.0).abs() < 0.2, "{c:?}");
        assert!((c.relative - 0.06f64.exp_m1()).abs() < 0.01, "{c:?}");
        let (lo, hi) = w.measurement_band();
        assert!(
            (hi / 1e-6 - (1.96 * 0.02f64).exp()).abs() < 1e-3,
            "{lo} {hi}"
        );
        let ended = w.on_band(50.0, &band, &Calibrated(4));
        assert_eq!(ended, Some(Warning::Cleared(Direction::Up, 50.0)));
        assert_eq!(w.change(), None);
    }
}
