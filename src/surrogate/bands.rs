//! The PCE band at a batch of factorized speeds: one shared design, every speed a right-hand side;
//! the LOO-triggered remedy at the speeds whose fit is poor; the sensor's quantity.
//!
//! The remedy (docs/design.md §Uncertainty): where a speed's corrected leave-one-out error exceeds
//! the tolerance — near a resonance that the parameter box sweeps, typically the mesh order's —
//! that speed is fitted again as 1/|X|², nearly polynomial there, with the degree chosen by
//! corrected LOO. Each speed's fit depends only on the seed and that speed, never on the batch.

use std::sync::Arc;

use faer::{Mat, MatRef};
use rand::rngs::StdRng;
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rayon::prelude::*;

use super::builder::{BandBounds, SurrogateError, SurrogateOptions};
use super::rotor_model::{ParameterInterval, UncertainParameter};
use super::table::BandPoint;
use crate::response::{LowRankPoint, Scales};
use crate::uq::design::{open_unit, standard_design};
use crate::uq::stats::quantile_sorted;
use crate::uq::{
    build_pce, BoundKind, Bounds, DesignKind, Input, IntervalShape, Model, ModelError, Pce,
    PceOptions,
};

/// The second fit of a speed whose first one is poor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RemedyOptions {
    /// Corrected relative LOO error (mean-square error over variance) above which a speed is
    /// fitted again [-].
    pub loo_tolerance: f64,
    /// Root-mean-square LOO error over the band's lower bound above which a speed is fitted again:
    /// a bound is about as wrong as the fit, and near an antiresonance the lower bound is small
    /// beside the spread, so a fit good on average can still misplace it [-].
    pub bound_tolerance: f64,
    /// The fit applied there (1/|X|², degree by corrected LOO).
    pub pce: PceOptions,
}

/// How the band at one speed was fitted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitReport {
    /// Corrected relative LOO error of the first fit [-].
    pub loo: f64,
    /// Its root-mean-square LOO error over the band's lower bound (∞ for a lower bound ≤ 0) [-].
    pub bound_error: f64,
    /// The remedy replaced the first fit.
    pub remedied: bool,
    /// Corrected relative LOO error of the fit in force [-].
    pub final_loo: f64,
}

/// Amplitudes |X| [m] of the monitored DOF at factorized speeds, as a [`Model`] of the three scale
/// factors (mesh stiffness, bearing stiffness, bearing damping — in that order). With a second
/// load at the same frequency (`extra`, the same speeds), X is the sum of both responses.
pub struct PointsModel<'a> {
    points: &'a [Arc<LowRankPoint>],
    extra: Option<&'a [Arc<LowRankPoint>]>,
    bearings: usize,
}

impl<'a> PointsModel<'a> {
    /// The model over `points` (output 0 of each) of a system with `bearings` bearings.
    pub fn new(points: &'a [Arc<LowRankPoint>], bearings: usize) -> Self {
        Self {
            points,
            extra: None,
            bearings,
        }
    }

    /// With the responses to a second load, `extra[k]` at the speed of `points[k]`, added.
    pub fn with_extra(mut self, extra: Option<&'a [Arc<LowRankPoint>]>) -> Self {
        self.extra = extra;
        self
    }
}

impl Model for PointsModel<'_> {
    fn n_inputs(&self) -> usize {
        3
    }

    fn n_outputs(&self) -> usize {
        self.points.len()
    }

    fn evaluate(&self, inputs: MatRef<'_, f64>) -> Result<Mat<f64>, ModelError> {
        let samples: Vec<Scales> = (0..inputs.nrows())
            .map(|i| {
                Scales::uniform(
                    inputs[(i, 0)],
                    inputs[(i, 1)],
                    inputs[(i, 2)],
                    self.bearings,
                )
            })
            .collect();
        for s in &samples {
            s.validate(self.bearings).map_err(ModelError::new)?;
        }
        let columns: Vec<Vec<f64>> = (0..self.points.len())
            .into_par_iter()
            .map(|k| {
                let p = &self.points[k];
                let e = self.extra.and_then(|e| e.get(k));
                let mut out = vec![faer::c64::ZERO; p.n_outputs()];
                let mut more = vec![faer::c64::ZERO; e.map_or(0, |e| e.n_outputs())];
                samples
                    .iter()
                    .map(|s| {
                        p.solve_into(s, &mut out);
                        if let Some(e) = e {
                            e.solve_into(s, &mut more);
                            out[0] += more[0];
                        }
                        out[0].norm()
                    })
                    .collect()
            })
            .collect();
        Ok(Mat::from_fn(samples.len(), self.points.len(), |i, j| {
            columns[j][i]
        }))
    }
}

/// The excitation as configured and known: factor 1, no spread.
pub fn known_excitation() -> ParameterInterval {
    ParameterInterval {
        parameter: UncertainParameter::Excitation,
        nominal: 1.0,
        deviation: 0.0,
    }
}

/// The PCE band at every one of `points` for `parameters` (one PCE build, all speeds at once),
/// times an excitation factor a uniform on [s(1 − ξ), s(1 + ξ)] and independent of the scales,
/// and times `factors[k]` (the sensor's ωᵏ at point k, ≥ 0). The response is linear in the load,
/// so a enters in closed form: interval bounds scale by the box ends, the mean by s, and
/// Var(aX) = s²[(1 + ξ²/3)·Var X + (ξ²/3)·(E X)²]; quantile bounds are those of the product over
/// the same Latin-hypercube draws, each with its own a. Speeds whose corrected LOO exceeds the
/// remedy's tolerance are fitted again with the remedy.
pub fn bands_at(
    points: &[Arc<LowRankPoint>],
    extra: Option<&[Arc<LowRankPoint>]>,
    bearings: usize,
    parameters: &[ParameterInterval; 3],
    excitation: &ParameterInterval,
    factors: &[f64],
    opts: &SurrogateOptions,
) -> Result<(Vec<BandPoint>, Vec<FitReport>), SurrogateError> {
    let inputs = parameters
        .iter()
        .map(|p| p.input(IntervalShape::Uniform))
        .collect::<Result<Vec<_>, _>>()?;
    let model = PointsModel::new(points, bearings).with_extra(extra);
    let mut rng = StdRng::seed_from_u64(opts.seed);
    let pce = build_pce(&model, &inputs, &opts.pce, &mut rng)?;
    let mut bands = band_points(&pce, &inputs, excitation, opts.bounds, &mut rng)?;
    // The band's lower bound without the excitation factor's low end (exact for interval bounds).
    let low_end = excitation.nominal * (1.0 - excitation.deviation);
    let mut reports: Vec<FitReport> = pce
        .corrected_loo()
        .iter()
        .zip(pce.std())
        .zip(&bands)
        .map(|((&loo, std), band)| {
            let lower = band.lower / low_end;
            FitReport {
                loo,
                bound_error: if lower > 0.0 {
                    loo.sqrt() * std / lower
                } else {
                    f64::INFINITY
                },
                remedied: false,
                final_loo: loo,
            }
        })
        .collect();
    if let Some(remedy) = &opts.remedy {
        // NaN counts as poor.
        let poor: Vec<usize> = (0..points.len())
            .filter(|&k| {
                let r = &reports[k];
                !(r.loo <= remedy.loo_tolerance && r.bound_error <= remedy.bound_tolerance)
            })
            .collect();
        if !poor.is_empty() {
            let sub: Vec<Arc<LowRankPoint>> = poor.iter().map(|&k| points[k].clone()).collect();
            let sub_extra: Option<Vec<Arc<LowRankPoint>>> =
                extra.map(|e| poor.iter().map(|&k| e[k].clone()).collect());
            let model = PointsModel::new(&sub, bearings).with_extra(sub_extra.as_deref());
            let mut rng = StdRng::seed_from_u64(opts.seed);
            let again = build_pce(&model, &inputs, &remedy.pce, &mut rng)?;
            let better = band_points(&again, &inputs, excitation, opts.bounds, &mut rng)?;
            for (j, &k) in poor.iter().enumerate() {
                bands[k] = better[j];
                reports[k].remedied = true;
                reports[k].final_loo = again.corrected_loo()[j];
            }
        }
    }
    for (b, &f) in bands.iter_mut().zip(factors) {
        b.mean *= f;
        b.std *= f;
        b.lower *= f;
        b.upper *= f;
    }
    Ok((bands, reports))
}

/// The band of every output of `pce`, times the excitation factor (see [`bands_at`]).
fn band_points(
    pce: &Pce,
    inputs: &[Input],
    excitation: &ParameterInterval,
    bounds: BandBounds,
    rng: &mut StdRng,
) -> Result<Vec<BandPoint>, SurrogateError> {
    let (s, xi) = (excitation.nominal, excitation.deviation);
    let bounds = match bounds {
        BandBounds::Interval => {
            let b = pce.interval_bounds();
            Bounds {
                kind: b.kind,
                lower: b.lower.iter().map(|v| v * s * (1.0 - xi)).collect(),
                upper: b.upper.iter().map(|v| v * s * (1.0 + xi)).collect(),
            }
        }
        BandBounds::Quantile { lo, hi, draws } if xi == 0.0 => {
            let b = pce.quantile_bounds(lo, hi, draws, rng)?;
            Bounds {
                kind: b.kind,
                lower: b.lower.iter().map(|v| v * s).collect(),
                upper: b.upper.iter().map(|v| v * s).collect(),
            }
        }
        BandBounds::Quantile { lo, hi, draws } => {
            let z = standard_design(inputs, draws, DesignKind::LatinHypercube, rng);
            let y = pce.evaluate_standard(z.as_ref());
            let mut strata: Vec<usize> = (0..draws).collect();
            strata.shuffle(rng);
            let a: Vec<f64> = strata
                .iter()
                .map(|&k| s * (1.0 + xi * (2.0 * (k as f64 + open_unit(rng)) / draws as f64 - 1.0)))
                .collect();
            let (mut lower, mut upper) = (Vec::new(), Vec::new());
            for k in 0..y.ncols() {
                let mut col: Vec<f64> = (0..draws).map(|i| a[i] * y[(i, k)]).collect();
                col.sort_by(f64::total_cmp);
                lower.push(quantile_sorted(&col, lo));
                upper.push(quantile_sorted(&col, hi));
            }
            Bounds {
                kind: BoundKind::Quantile { lo, hi },
                lower,
                upper,
            }
        }
    };
    let std = pce.std();
    let x3 = xi * xi / 3.0;
    Ok((0..pce.mean().len())
        .map(|k| {
            let m = pce.mean()[k];
            BandPoint {
                mean: s * m,
                std: s * ((1.0 + x3) * std[k] * std[k] + x3 * m * m).sqrt(),
                lower: bounds.lower[k],
                upper: bounds.upper[k],
            }
        })
        .collect())
}
