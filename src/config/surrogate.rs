//! The `surrogate` section: the speed grid of the per-speed PCE bands the node serves, its adaptive
//! refinement and the PCE settings.

use serde::Deserialize;

use super::ConfigError;

/// Settings of the speed-indexed surrogate.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SurrogateConfig {
    /// The speeds the surrogate covers; a query outside is flagged [r/min].
    pub speed_range_rpm: SpeedSpanRpm,
    /// Evenly spaced speeds the grid starts from, both ends included.
    pub initial_count: usize,
    /// An interval is bisected while the interpolated band at its midpoint differs from a fresh
    /// PCE there by more than this fraction (of mean, lower or upper) [-].
    pub tolerance: f64,
    /// Refinement stops at this many speeds.
    pub max_count: usize,
    /// Total degree of each per-speed PCE.
    pub degree: usize,
    /// PCE samples = ceil(oversampling × number of terms) [-].
    pub oversampling: f64,
    /// What is fitted at each speed.
    pub fit: FitConfig,
    /// Which bounds the band carries.
    pub bounds: BoundsConfig,
    /// Seed of the experimental design (the same design at every speed).
    pub seed: u64,
    /// The second fit of the speeds whose first fit is poor. Optional.
    #[serde(default)]
    pub remedy: RemedyConfig,
}

/// What is done at a speed whose corrected LOO error says the fit is poor (docs/design.md
/// §Uncertainty).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum RemedyConfig {
    /// Keep the first fit everywhere.
    None,
    /// Fit 1/|X|² there, with ≥ 3× oversampling and the degree chosen by corrected LOO.
    ReciprocalSquare {
        /// Corrected relative LOO error above which a speed is fitted again [-].
        loo_tolerance: f64,
        /// RMS LOO error over the band's lower bound above which a speed is fitted again [-].
        bound_tolerance: f64,
        /// Highest degree tried.
        max_degree: usize,
    },
}

impl Default for RemedyConfig {
    fn default() -> Self {
        RemedyConfig::ReciprocalSquare {
            loo_tolerance: 1e-4,
            bound_tolerance: 1e-3,
            max_degree: 12,
        }
    }
}

/// A speed span [r/min].
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpeedSpanRpm {
    /// Lowest speed [r/min].
    pub start: f64,
    /// Highest speed [r/min].
    pub stop: f64,
}

/// The fitted quantity of the per-speed PCE.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FitConfig {
    /// The amplitude itself.
    Amplitude,
    /// 1/|X|², nearly polynomial near a resonance (statistics then come from surrogate sampling).
    ReciprocalSquare,
}

/// The bounds of the band.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum BoundsConfig {
    /// Min/max of the PCE over the parameter box (the paper's bounds).
    Interval,
    /// Quantiles of the PCE under the input laws.
    Quantile {
        /// Lower level, in (0, 1) [-].
        lo: f64,
        /// Upper level, in (lo, 1) [-].
        hi: f64,
        /// Latin-hypercube draws of the PCE per speed.
        draws: usize,
    },
}

impl SurrogateConfig {
    /// Checks every value.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let r = &self.speed_range_rpm;
        if !(r.start.is_finite() && r.start > 0.0) {
            return Err(ConfigError::invalid(
                "surrogate.speed_range_rpm.start",
                r.start,
                "must be finite and > 0",
            ));
        }
        if !(r.stop.is_finite() && r.stop > r.start) {
            return Err(ConfigError::invalid(
                "surrogate.speed_range_rpm.stop",
                r.stop,
                format!("must be finite and above start = {}", r.start),
            ));
        }
        if self.initial_count < 2 {
            return Err(ConfigError::invalid(
                "surrogate.initial_count",
                self.initial_count,
                "a grid needs at least 2 speeds",
            ));
        }
        if self.max_count < self.initial_count {
            return Err(ConfigError::invalid(
                "surrogate.max_count",
                self.max_count,
                format!("is below initial_count = {}", self.initial_count),
            ));
        }
        if !(self.tolerance.is_finite() && self.tolerance > 0.0) {
            return Err(ConfigError::invalid(
                "surrogate.tolerance",
                self.tolerance,
                "must be finite and > 0",
            ));
        }
        if self.degree == 0 {
            return Err(ConfigError::invalid(
                "surrogate.degree",
                self.degree,
                "must be ≥ 1",
            ));
        }
        if !(self.oversampling.is_finite() && self.oversampling > 1.0) {
            return Err(ConfigError::invalid(
                "surrogate.oversampling",
                self.oversampling,
                "must be finite and > 1 (more samples than terms)",
            ));
        }
        if let RemedyConfig::ReciprocalSquare {
            loo_tolerance,
            bound_tolerance,
            max_degree,
        } = self.remedy
        {
            for (k, v) in [
                ("loo_tolerance", loo_tolerance),
                ("bound_tolerance", bound_tolerance),
            ] {
                if !(v.is_finite() && v > 0.0) {
                    return Err(ConfigError::invalid(
                        format!("surrogate.remedy.reciprocal_square.{k}"),
                        v,
                        "must be finite and > 0",
                    ));
                }
            }
            if !(1..=16).contains(&max_degree) {
                return Err(ConfigError::invalid(
                    "surrogate.remedy.reciprocal_square.max_degree",
                    max_degree,
                    "must be in 1..=16",
                ));
            }
        }
        if let BoundsConfig::Quantile { lo, hi, draws } = self.bounds {
            if !(lo > 0.0 && lo < hi && hi < 1.0) {
                return Err(ConfigError::invalid(
                    "surrogate.bounds.quantile",
                    format!("lo = {lo}, hi = {hi}"),
                    "needs 0 < lo < hi < 1",
                ));
            }
            if draws < 100 {
                return Err(ConfigError::invalid(
                    "surrogate.bounds.quantile.draws",
                    draws,
                    "must be ≥ 100",
                ));
            }
        }
        super::budget::check_surrogate(self)
    }
}
