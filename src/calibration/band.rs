//! The calibrated band: the posterior predictive band of the true amplitude of this machine.
//!
//! At every grid speed the amplitude is evaluated for each posterior draw (a · |X(Ω; θ)|, exact
//! low-rank solves); the band's mean and standard deviation are those of the draws, its bounds
//! their `lo` and `hi` quantiles, widened by the model's own error: the misfit the noise does not
//! explain (the discrepancy δ, at the same quantile: × exp(z_hi·δ)) and the interpolation
//! tolerance of the speed grid. The same draws serve every speed (common random numbers), so the
//! quantile curves are smooth in speed and the grid refinement of [`crate::surrogate::grid`]
//! works on them as on the PCE bands.

use std::sync::Arc;

use rayon::prelude::*;

use super::posterior::Draw;
use crate::response::LowRankPoint;
use crate::surrogate::grid::{refine, RefineOptions};
use crate::surrogate::table::{BandPoint, BandTable};
use crate::surrogate::SurrogateError;
use crate::uq::law::inverse_normal_cdf;
use crate::uq::stats::quantile_sorted;
use crate::uq::BoundKind;

/// Which quantiles the band carries and how much it is widened.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PredictiveOptions {
    /// Lower quantile level, in (0, 0.5) [-].
    pub lo: f64,
    /// Upper quantile level, in (0.5, 1) [-].
    pub hi: f64,
    /// Relative standard deviation of the model's own error (the fit's discrepancy) [-].
    pub model_error: f64,
    /// Relative interpolation tolerance of the speed grid [-].
    pub tolerance: f64,
}

impl PredictiveOptions {
    /// The factor on the upper bound (its inverse on the lower): exp(z_hi·δ)·(1 + tolerance) [-].
    pub fn widening(&self) -> f64 {
        (inverse_normal_cdf(self.hi) * self.model_error).exp() * (1.0 + self.tolerance)
    }

    /// The kind of the bounds, as the node reports it.
    pub fn kind(&self) -> BoundKind {
        BoundKind::Quantile {
            lo: self.lo,
            hi: self.hi,
        }
    }
}

/// The predictive band at each of `points` (factorized for the monitored DOF) for `draws`.
pub fn band_at(
    points: &[Arc<LowRankPoint>],
    draws: &[Draw],
    opts: &PredictiveOptions,
) -> Vec<BandPoint> {
    let w = opts.widening();
    points
        .par_iter()
        .map(|p| {
            let mut v: Vec<f64> = draws
                .iter()
                .map(|d| d[0] * p.solve_uniform(d[1], d[2], d[3], 0).norm())
                .collect();
            let n = v.len() as f64;
            let mean = v.iter().sum::<f64>() / n;
            let var = v.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (n - 1.0).max(1.0);
            v.sort_by(f64::total_cmp);
            BandPoint {
                mean,
                std: var.sqrt(),
                lower: quantile_sorted(&v, opts.lo) / w,
                upper: quantile_sorted(&v, opts.hi) * w,
            }
        })
        .collect()
}

/// The calibrated band on a refined speed grid.
#[derive(Debug, Clone)]
pub struct PredictiveTable {
    pub table: BandTable,
    /// Every midpoint met the tolerance.
    pub converged: bool,
    /// Largest midpoint error left [-].
    pub worst_error: f64,
}

/// The calibrated band over the grid `initial` [rad/s], refined as the PCE bands are; `points_at`
/// factorizes (or fetches) the points at a batch of speeds.
pub fn predictive_table(
    initial: &[f64],
    refine_opts: RefineOptions,
    draws: &[Draw],
    opts: &PredictiveOptions,
    points_at: impl Fn(&[f64]) -> Result<Vec<Arc<LowRankPoint>>, SurrogateError>,
) -> Result<PredictiveTable, SurrogateError> {
    let r = refine(initial, opts.kind(), refine_opts, |speeds| {
        Ok::<_, SurrogateError>(band_at(&points_at(speeds)?, draws, opts))
    })?;
    Ok(PredictiveTable {
        table: r.table,
        converged: r.converged,
        worst_error: r.worst_error,
    })
}
