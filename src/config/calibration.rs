//! The `calibration` section: what healthy data must cover, the priors of the excitation level and
//! the noise (the scale factors take the node's `uncertain` boxes), the sampler, when a result is
//! accepted, and the quantiles of the calibrated band (docs/calibration.md).

use serde::Deserialize;

use super::ConfigError;
use crate::units;

/// Which forward model the likelihood evaluates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ForwardKind {
    /// A PCE of ln |X| per bin over the prior box, checked against the exact model at the
    /// posterior draws; the exact model is used instead where the check fails.
    Pce,
    /// The exact low-rank solve at every evaluation.
    Exact,
}

/// Settings of the calibration.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrationConfig {
    pub data: DataConfig,
    pub priors: PriorsConfig,
    pub sampler: SamplerConfig,
    pub acceptance: AcceptanceConfig,
    pub band: BandLevels,
}

/// What healthy data must cover.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DataConfig {
    /// Width of the fine speed bins the data are gathered in [r/min].
    pub bin_width_rpm: f64,
    /// Most bins of the likelihood (fine bins are pooled into them) [-].
    pub max_bins: usize,
    /// Fewest paired samples.
    pub min_samples: u64,
    /// Narrowest span of speeds [r/min].
    pub min_span_rpm: f64,
    /// Fewest fine bins holding data.
    pub min_bins: usize,
    /// A measurement pairs with the latest speed sample at most this old [s].
    pub pair_max_age_s: f64,
    /// A longer silence between measurements makes a recording unusable [s].
    pub max_gap_s: f64,
}

/// A log-uniform prior range.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LogRange {
    pub low: f64,
    pub high: f64,
}

/// Priors of the unknowns that are not scale factors.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PriorsConfig {
    /// Factor on the configured load (transmission error or unbalance) [-].
    pub excitation: LogRange,
    /// Relative measurement noise [-].
    pub noise: LogRange,
}

/// The ensemble sampler.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SamplerConfig {
    pub walkers: usize,
    pub steps: usize,
    pub burn_in: usize,
    /// Posterior draws kept (they make the calibrated band).
    pub draws: usize,
    pub seed: u64,
    /// The forward model of the likelihood: `pce` (checked against the exact one) or `exact`.
    pub forward: ForwardKind,
}

/// When a calibration is applied.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AcceptanceConfig {
    /// Largest posterior-noise / model-free-noise ratio [-].
    pub max_misfit: f64,
    /// Largest split R̂ [-].
    pub max_rhat: f64,
    /// Smallest effective sample size.
    pub min_ess: f64,
    /// Level of the per-bin χ² test of the fit: refused when noise explains the binned residuals
    /// with a probability below 1 − this [-] (docs/calibration.md, "Acceptance").
    #[serde(default = "default_bin_test_level")]
    pub bin_test_level: f64,
}

fn default_bin_test_level() -> f64 {
    0.999
}

/// Quantile levels of the calibrated band's bounds.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BandLevels {
    pub lo: f64,
    pub hi: f64,
}

// Bounds on the work one calibration may ask for: in the budget, with the others.
use super::budget::{
    check_duration, MAX_BINS, MAX_EVALUATIONS, MAX_POSTERIOR_DRAWS as MAX_DRAWS, MAX_STEPS,
    MAX_WALKERS,
};

impl CalibrationConfig {
    /// Checks every value; the error names the field, the value and the limit.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let pos = |field: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(ConfigError::invalid(
                    format!("calibration.{field}"),
                    v,
                    "must be finite and > 0",
                ))
            }
        };
        let d = &self.data;
        pos("data.bin_width_rpm", d.bin_width_rpm)?;
        pos("data.min_span_rpm", d.min_span_rpm)?;
        check_duration("calibration.data.pair_max_age_s", d.pair_max_age_s, false)?;
        check_duration("calibration.data.max_gap_s", d.max_gap_s, false)?;
        if !(2..=MAX_BINS).contains(&d.max_bins) {
            return Err(ConfigError::invalid(
                "calibration.data.max_bins",
                d.max_bins,
                format!("must be in 2..={MAX_BINS}"),
            ));
        }
        if d.min_samples < 10 {
            return Err(ConfigError::invalid(
                "calibration.data.min_samples",
                d.min_samples,
                "must be ≥ 10",
            ));
        }
        if d.min_bins < 2 {
            return Err(ConfigError::invalid(
                "calibration.data.min_bins",
                d.min_bins,
                "must be ≥ 2",
            ));
        }
        for (name, r) in [
            ("priors.excitation", self.priors.excitation),
            ("priors.noise", self.priors.noise),
        ] {
            if !(r.low.is_finite() && r.high.is_finite() && r.low > 0.0 && r.high > r.low) {
                return Err(ConfigError::invalid(
                    format!("calibration.{name}"),
                    format!("[{}, {}]", r.low, r.high),
                    "needs 0 < low < high, both finite",
                ));
            }
        }
        let s = &self.sampler;
        if s.walkers < 8 || !s.walkers.is_multiple_of(2) || s.walkers > MAX_WALKERS {
            return Err(ConfigError::invalid(
                "calibration.sampler.walkers",
                s.walkers,
                format!("must be even, ≥ 8 (2 × (4 + 1) rounded up) and ≤ {MAX_WALKERS}"),
            ));
        }
        if s.steps > MAX_STEPS || s.walkers * s.steps > MAX_EVALUATIONS {
            return Err(ConfigError::invalid(
                "calibration.sampler.steps",
                s.steps,
                format!("walkers × steps must stay ≤ {MAX_EVALUATIONS} (and steps ≤ {MAX_STEPS})"),
            ));
        }
        if s.burn_in >= s.steps {
            return Err(ConfigError::invalid(
                "calibration.sampler.burn_in",
                s.burn_in,
                format!("must be below steps = {}", s.steps),
            ));
        }
        if !(10..=MAX_DRAWS).contains(&s.draws) {
            return Err(ConfigError::invalid(
                "calibration.sampler.draws",
                s.draws,
                format!("must be in 10..={MAX_DRAWS}"),
            ));
        }
        let a = &self.acceptance;
        if !(a.max_misfit.is_finite() && a.max_misfit >= 1.0) {
            return Err(ConfigError::invalid(
                "calibration.acceptance.max_misfit",
                a.max_misfit,
                "must be finite and ≥ 1",
            ));
        }
        if !(a.max_rhat.is_finite() && a.max_rhat > 1.0) {
            return Err(ConfigError::invalid(
                "calibration.acceptance.max_rhat",
                a.max_rhat,
                "must be finite and > 1",
            ));
        }
        if !(a.bin_test_level > 0.5 && a.bin_test_level < 1.0) {
            return Err(ConfigError::invalid(
                "calibration.acceptance.bin_test_level",
                a.bin_test_level,
                "must be in (0.5, 1)",
            ));
        }
        if !(a.min_ess.is_finite() && a.min_ess >= 0.0) {
            return Err(ConfigError::invalid(
                "calibration.acceptance.min_ess",
                a.min_ess,
                "must be finite and ≥ 0",
            ));
        }
        let b = &self.band;
        if !(b.lo > 0.0 && b.lo < 0.5 && b.hi > 0.5 && b.hi < 1.0) {
            return Err(ConfigError::invalid(
                "calibration.band",
                format!("lo = {}, hi = {}", b.lo, b.hi),
                "needs 0 < lo < 0.5 < hi < 1",
            ));
        }
        Ok(())
    }

    /// Width of the fine bins [rad/s].
    pub fn bin_width(&self) -> f64 {
        units::rpm(self.data.bin_width_rpm)
    }
}
