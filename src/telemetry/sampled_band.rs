//! A band model sampled from the rotor response: on every speed of a low-rank sweep, the amplitude
//! is evaluated on a grid over the parameter box; the bounds are the grid's min/max (an inner
//! approximation of the interval bounds, exact where the amplitude is monotone in each factor),
//! the mean and standard deviation come from 3-point Gauss–Legendre quadrature (exact for
//! polynomials up to degree 5 in each factor). Between speeds the band is interpolated linearly.
//!
//! It stands in for the PCE surrogate where that is not wired in, and serves as an independent
//! check of it: it shares the physics (the low-rank solver) but none of the PCE machinery.

use std::sync::Arc;

use super::plant::interpolate;
use crate::node::band::{
    Band, BandModel, BandModelBuilder, BoundKind, ParamSetting, UncertainParams,
};
use crate::response::{LowRankSweep, Scales};

/// Levels per factor of the bounds grid (ends, quarter points and centre).
const GRID: [f64; 5] = [-1.0, -0.5, 0.0, 0.5, 1.0];

/// Gauss–Legendre nodes and weights on [−1, 1] (weights summing to 1: a uniform law).
const GAUSS: [(f64, f64); 3] = [
    (-0.774_596_669_241_483_4, 5.0 / 18.0),
    (0.0, 8.0 / 18.0),
    (0.774_596_669_241_483_4, 5.0 / 18.0),
];

/// Builds [`SampledBand`]s from one factorized sweep.
pub struct SampledBandBuilder {
    sweep: Arc<LowRankSweep>,
    output: usize,
}

impl SampledBandBuilder {
    /// Bands of output `output` (index into the sweep's outputs) over the sweep's speeds.
    pub fn new(sweep: Arc<LowRankSweep>, output: usize) -> Self {
        Self { sweep, output }
    }
}

/// The band at each speed of a sweep, interpolated in between.
#[derive(Debug, Clone)]
pub struct SampledBand {
    id: u64,
    /// [rad/s]
    speeds: Vec<f64>,
    /// [m]
    mean: Vec<f64>,
    /// [m]
    std: Vec<f64>,
    /// [m]
    lower: Vec<f64>,
    /// [m]
    upper: Vec<f64>,
}

fn factor(p: ParamSetting, u: f64) -> f64 {
    p.scale * (1.0 + p.deviation * u)
}

impl BandModelBuilder for SampledBandBuilder {
    fn build(&self, p: &UncertainParams, id: u64) -> Result<Arc<dyn BandModel>, String> {
        let nb = self.sweep.bearings();
        let scales = |a: f64, b: f64, c: f64| {
            Scales::uniform(
                factor(p.mesh_stiffness, a),
                factor(p.bearing_stiffness, b),
                factor(p.bearing_damping, c),
                nb,
            )
        };
        let mut grid = Vec::new();
        for &a in &GRID {
            for &b in &GRID {
                for &c in &GRID {
                    grid.push(scales(a, b, c));
                }
            }
        }
        let mut quad = Vec::new();
        let mut weights = Vec::new();
        for &(a, wa) in &GAUSS {
            for &(b, wb) in &GAUSS {
                for &(c, wc) in &GAUSS {
                    quad.push(scales(a, b, c));
                    weights.push(wa * wb * wc);
                }
            }
        }
        let g = self
            .sweep
            .amplitudes(&grid, self.output)
            .map_err(|e| e.to_string())?;
        let q = self
            .sweep
            .amplitudes(&quad, self.output)
            .map_err(|e| e.to_string())?;
        let n = g.ncols();
        let mut band = SampledBand {
            id,
            speeds: self.sweep.speeds(),
            mean: Vec::with_capacity(n),
            std: Vec::with_capacity(n),
            lower: Vec::with_capacity(n),
            upper: Vec::with_capacity(n),
        };
        for j in 0..n {
            let col = (0..g.nrows()).map(|i| g[(i, j)]);
            let (lo, hi) = col.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(v), b.max(v))
            });
            let m: f64 = (0..q.nrows()).map(|i| weights[i] * q[(i, j)]).sum();
            let m2: f64 = (0..q.nrows()).map(|i| weights[i] * q[(i, j)].powi(2)).sum();
            band.mean.push(m);
            band.std.push((m2 - m * m).max(0.0).sqrt());
            band.lower.push(lo);
            band.upper.push(hi);
        }
        Ok(Arc::new(band))
    }
}

impl BandModel for SampledBand {
    fn id(&self) -> u64 {
        self.id
    }

    fn predict(&self, speed: f64) -> Band {
        let at = |v: &[f64]| interpolate(&self.speeds, v, speed);
        let (first, last) = (self.speeds[0], self.speeds[self.speeds.len() - 1]);
        Band {
            mean: at(&self.mean),
            std: at(&self.std),
            lower: at(&self.lower),
            upper: at(&self.upper),
            kind: BoundKind::Interval,
            in_range: speed.is_finite() && (first..=last).contains(&speed),
        }
    }
}
