//! PCE against Monte Carlo: the largest relative differences over the speeds, and the Monte Carlo
//! noise they should be read against.
//!
//! The bounds compared are of different kinds: the PCE's are the min/max of the surrogate over the
//! parameter box, the Monte Carlo's the extremes of its samples. With 20,000 uniform draws in one to
//! three dimensions the sample extremes sit close to the box's, so the two agree to about the bound
//! noise (≈ 1 %), and the PCE's interval is never expected to be narrower than the sample range by
//! more than that.

use super::run::PceSummary;
use crate::uq::SampleStats;

/// The largest relative difference |a − b| / |b| over the speeds, with its speed index.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct MaxRelativeDifference {
    /// The difference (dimensionless).
    pub value: f64,
    /// Index of the speed where it occurs.
    pub speed_index: usize,
}

/// max_k |a_k − b_k| / |b_k| over the speeds k (b is the reference); 0 for empty lists.
pub fn max_relative_difference(a: &[f64], reference: &[f64]) -> MaxRelativeDifference {
    a.iter().zip(reference).enumerate().fold(
        MaxRelativeDifference {
            value: 0.0,
            speed_index: 0,
        },
        |acc, (k, (&x, &r))| {
            let d = (x - r).abs() / r.abs();
            if d > acc.value {
                MaxRelativeDifference {
                    value: d,
                    speed_index: k,
                }
            } else {
                acc
            }
        },
    )
}

/// PCE against Monte Carlo for one case.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Comparison {
    /// Mean.
    pub mean: MaxRelativeDifference,
    /// Standard deviation.
    pub std: MaxRelativeDifference,
    /// PCE interval lower bound against the Monte Carlo minimum.
    pub lower: MaxRelativeDifference,
    /// PCE interval upper bound against the Monte Carlo maximum.
    pub upper: MaxRelativeDifference,
}

/// The four comparisons of `pce` against `mc`.
pub fn compare(pce: &PceSummary, mc: &SampleStats) -> Comparison {
    Comparison {
        mean: max_relative_difference(&pce.mean, &mc.mean),
        std: max_relative_difference(&pce.std, &mc.std),
        lower: max_relative_difference(&pce.lower, &mc.min),
        upper: max_relative_difference(&pce.upper, &mc.max),
    }
}

/// Relative noise of the Monte Carlo estimates (three standard errors; dimensionless).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct NoiseLevels {
    /// Largest 3·σ/(√n·|mean|) over the speeds.
    pub mean: f64,
    /// 3/√(2(n − 1)): the relative standard error of a sample std for a near-normal output.
    pub std: f64,
    /// Stated noise of sample extremes as bounds (≈ 0.01 at 20,000 samples in 1–3 D).
    pub bounds: f64,
}

impl NoiseLevels {
    /// The noise of `mc`, with `bounds` for the extremes.
    pub fn of_monte_carlo(mc: &SampleStats, bounds: f64) -> Self {
        let n = mc.n as f64;
        let mean = mc
            .mean
            .iter()
            .zip(&mc.std)
            .map(|(m, s)| 3.0 * s / (n.sqrt() * m.abs()))
            .fold(0.0, f64::max);
        Self {
            mean,
            std: 3.0 / (2.0 * (n - 1.0)).sqrt(),
            bounds,
        }
    }
}

impl Comparison {
    /// Whether every difference lies within the noise.
    pub fn within(&self, noise: &NoiseLevels) -> bool {
        self.mean.value <= noise.mean
            && self.std.value <= noise.std
            && self.lower.value <= noise.bounds
            && self.upper.value <= noise.bounds
    }
}
