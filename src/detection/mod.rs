//! Sequential change detection on the calibrated residual (docs/design.md, "Detection").
//!
//! The threshold alarm ([`crate::alarm`]) is the protection level: it rises when the measurement
//! leaves the band of the true amplitude. The detector is the early warning: it watches where the
//! *measurement* should fall ([`Predictive`]: the band's own spread, the model's error and the
//! measurement noise together) and raises an [`Alert`] when the residuals shift, up or down, long
//! before a shift of a few noise σ could carry the measurement out of the band.
//!
//! Per channel a two-sided CUSUM ([`Cusum`]) on the residual in units of the measurement noise,
//! with
//! - a threshold from a mean time between false alerts ([`DetectionConfig::false_alarm_interval`]
//!   at [`DetectionConfig::sample_rate`]), by Siegmund's approximation of the CUSUM's run length
//!   ([`threshold_for_run_length`]), not from a margin;
//! - an allowance for the calibration's own error: the band's mean is off the truth by a static
//!   bias that the posterior spread and the model error bound. A CUSUM on white residuals would
//!   integrate that bias for hours into a false alert; here every increment gives up the bias
//!   bound at the configured coverage (the least favourable bias of the nuisance), so a bias within
//!   it drifts the statistic down, not up;
//! - residuals that are correlated from one measurement to the next (order tracking, a wandering
//!   load): the lag-1 autocorrelation is learned over the first measurements on each band and the
//!   residuals are whitened (AR(1) innovations) before they are summed.
//!
//! With a keyphasor, a tracked order is also tested as a vector, amplitude and phase together,
//! against a baseline learned on the model's shape ([`vector`]).
//!
//! Pure: no clock, files or randomness; the caller passes the time of each measurement.

mod cusum;
mod predictive;
pub mod shape;
pub mod vector;

pub use cusum::{
    siegmund_run_length, threshold_for_run_length, Alert, Cusum, Direction, Event, Statistic,
};
pub use predictive::Predictive;
pub use shape::{ShapeAt, VectorShape};
pub use vector::{Baseline, Component, VectorChange, VectorEvent, VectorResidual, VectorTest};

use crate::uq::law::inverse_normal_cdf;

/// Settings of the detector (the `node.detection` config section; absent keys take the defaults).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DetectionConfig {
    /// Run the detector (alerts) at all.
    pub enabled: bool,
    /// Mean operating time between false alerts of one channel [s] (default: one year).
    pub false_alarm_interval: f64,
    /// Measurement rate the interval is counted at [Hz].
    pub sample_rate: f64,
    /// The change the CUSUM is tuned for, in measurement-noise σ; its reference is half of it [-].
    pub design_shift: f64,
    /// Coverage of the published band of the measurement [-].
    pub coverage: f64,
    /// Coverage of the band's own error (posterior spread and model error) the detector allows
    /// for without an alert [-].
    pub nuisance_coverage: f64,
    /// Relative noise σ of ln(measurement) on a prior (uncalibrated) band, which has no estimate
    /// of its own [-].
    pub prior_noise: f64,
    /// Measurements over which the residuals' lag-1 autocorrelation is learned on a new band [-].
    pub learn_samples: u32,
    /// One measurement adds at most this less the reference to a statistic, in noise σ (Huber's
    /// clipping of the increment): a lone spike then cannot raise an alert, and any change takes
    /// at least ⌈h / (limit − k)⌉ measurements [-].
    pub innovation_limit: f64,
}

/// One year of 365.25 days [s].
pub const YEAR: f64 = 365.25 * 86_400.0;

impl Default for DetectionConfig {
    fn default() -> Self {
        DetectionConfig {
            enabled: true,
            false_alarm_interval: YEAR,
            sample_rate: 25.0,
            design_shift: 1.0,
            coverage: 0.95,
            nuisance_coverage: 0.999,
            prior_noise: 0.02,
            learn_samples: 250,
            innovation_limit: 6.0,
        }
    }
}

/// A setting of [`DetectionConfig`] that is out of its domain.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("detection setting `{field}` = {value}: {reason}")]
pub struct DetectionConfigError {
    pub field: &'static str,
    pub value: f64,
    pub reason: &'static str,
}

impl DetectionConfig {
    /// Checks every field; the error names the first bad one and its value.
    pub fn validate(&self) -> Result<(), DetectionConfigError> {
        let check = |field, value: f64, ok: bool, reason| {
            if ok && value.is_finite() {
                Ok(())
            } else {
                Err(DetectionConfigError {
                    field,
                    value,
                    reason,
                })
            }
        };
        let i = self.false_alarm_interval;
        check("false_alarm_interval", i, i > 0.0, "must be > 0 [s]")?;
        let r = self.sample_rate;
        check("sample_rate", r, r > 0.0, "must be > 0 [Hz]")?;
        let d = self.design_shift;
        check("design_shift", d, d > 0.0, "must be > 0 [noise σ]")?;
        let c = self.coverage;
        check("coverage", c, c > 0.0 && c < 1.0, "must be in (0, 1)")?;
        let c = self.nuisance_coverage;
        check(
            "nuisance_coverage",
            c,
            c > 0.0 && c < 1.0,
            "must be in (0, 1)",
        )?;
        let n = self.prior_noise;
        check("prior_noise", n, n > 0.0, "must be > 0 [-]")?;
        let l = self.innovation_limit;
        check(
            "innovation_limit",
            l,
            l > 2.0 * self.reference(),
            "must exceed the design shift [noise σ]",
        )?;
        let samples = self.false_alarm_interval * self.sample_rate;
        check(
            "false_alarm_interval",
            i,
            samples >= 10.0,
            "must cover at least 10 measurements at sample_rate",
        )
    }

    /// The CUSUM reference: half the design shift [noise σ].
    pub fn reference(&self) -> f64 {
        0.5 * self.design_shift
    }

    /// The CUSUM threshold for the configured mean time between false alerts [-].
    pub fn threshold(&self) -> f64 {
        threshold_for_run_length(
            self.false_alarm_interval * self.sample_rate,
            self.reference(),
        )
    }

    /// A fresh detector with these settings.
    pub fn cusum(&self) -> Cusum {
        Cusum::new(
            self.reference(),
            self.threshold(),
            self.learn_samples as usize,
        )
        .limited(self.innovation_limit)
    }

    /// The two-sided standard-normal quantile of the nuisance coverage [-].
    pub fn nuisance_z(&self) -> f64 {
        inverse_normal_cdf(0.5 + 0.5 * self.nuisance_coverage)
    }

    /// The two-sided standard-normal quantile of the published coverage [-].
    pub fn coverage_z(&self) -> f64 {
        inverse_normal_cdf(0.5 + 0.5 * self.coverage)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bad_setting_is_named_with_its_value() {
        let c = DetectionConfig {
            coverage: 1.5,
            ..Default::default()
        };
        let e = c.validate().unwrap_err();
        assert_eq!((e.field, e.value), ("coverage", 1.5));
        let c = DetectionConfig {
            false_alarm_interval: 0.1,
            ..Default::default()
        };
        assert_eq!(c.validate().unwrap_err().field, "false_alarm_interval");
        assert!(DetectionConfig::default().validate().is_ok());
    }

    #[test]
    fn the_quantiles_are_those_of_the_normal_law() {
        let c = DetectionConfig::default();
        assert!((c.coverage_z() - 1.959_964).abs() < 1e-5);
        assert!((c.nuisance_z() - 3.290_527).abs() < 1e-5);
    }
}
