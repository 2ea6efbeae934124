//! The forward models of the likelihood: ln |X| of the monitored DOF at each analysis bin.
//!
//! - [`RotorForward`]: the exact low-rank rotor solve at each bin's mean speed (one sparse
//!   factorization per bin, then a ~10 × 10 reduced solve per evaluation, equal to the full solve
//!   to rounding — `tests/it/response.rs`);
//! - [`PceForward`]: a degree-6 PCE of ln |X| per bin over the prior box, fitted on that exact
//!   model by the uncertainty engine. ln |X| is smooth in the scales over a ±10–15 % box, so the
//!   fit is accurate to far below the noise; its error is measured against the exact model at
//!   the posterior draws after every calibration ([`surrogate_error`]), and the calibration falls
//!   back to the exact model where it is not small enough.

use std::sync::Arc;

use faer::{Mat, MatRef};
use rand::rngs::StdRng;
use rand::SeedableRng;
use rayon::prelude::*;

use super::likelihood::{Forward, Priors};
use super::posterior::Draw;
use crate::response::LowRankPoint;
use crate::uq::{
    build_pce, DegreeChoice, Family, Input, Law, Model, ModelError, PceOptions, UqError,
};

/// ln |X| of output 0 of factorized points, one point per analysis bin, solved exactly.
pub struct RotorForward {
    points: Vec<Arc<LowRankPoint>>,
}

impl RotorForward {
    /// The model at `points` (one per bin, in bin order), each factorized for the monitored DOF.
    pub fn new(points: Vec<Arc<LowRankPoint>>) -> Self {
        Self { points }
    }
}

impl Forward for RotorForward {
    fn n_bins(&self) -> usize {
        self.points.len()
    }

    fn log_amplitudes(&self, s: [f64; 3], out: &mut [f64]) {
        for (o, p) in out.iter_mut().zip(&self.points) {
            *o = p.solve_uniform(s[0], s[1], s[2], 0).norm().ln();
        }
    }
}

/// The exact forward model as a [`Model`] of the uncertainty engine (rows: scale triples).
impl Model for RotorForward {
    fn n_inputs(&self) -> usize {
        3
    }

    fn n_outputs(&self) -> usize {
        self.points.len()
    }

    fn evaluate(&self, inputs: MatRef<'_, f64>) -> Result<Mat<f64>, ModelError> {
        let rows: Vec<Vec<f64>> = (0..inputs.nrows())
            .into_par_iter()
            .map(|i| {
                let mut out = vec![0.0; self.points.len()];
                self.log_amplitudes([inputs[(i, 0)], inputs[(i, 1)], inputs[(i, 2)]], &mut out);
                out
            })
            .collect();
        Ok(Mat::from_fn(inputs.nrows(), self.points.len(), |i, j| {
            rows[i][j]
        }))
    }
}

/// Highest degree of the PCE forward model.
pub const PCE_DEGREE: usize = 6;

/// A total-degree Legendre PCE of ln |X| per bin over the prior box, evaluated without allocating.
pub struct PceForward {
    /// Box of each scale [lo, hi].
    boxes: [(f64, f64); 3],
    /// Multi-index of each term.
    terms: Vec<[u8; 3]>,
    /// Coefficients, bin-major: `coef[b * terms + t]`.
    coef: Vec<f64>,
    bins: usize,
    /// Corrected leave-one-out error of each bin's fit (relative to the variance) [-].
    pub loo: Vec<f64>,
}

impl PceForward {
    /// Fits the PCE on `exact` over the scale boxes of `priors` (3 × terms samples, seeded).
    pub fn fit(exact: &RotorForward, priors: &Priors, seed: u64) -> Result<Self, UqError> {
        let names = ["mesh_stiffness", "bearing_stiffness", "bearing_damping"];
        let inputs = priors
            .scales
            .iter()
            .zip(names)
            .map(|(&(lo, hi), n)| Input::new(n, Law::Uniform { lo, hi }))
            .collect::<Result<Vec<_>, _>>()?;
        let opts = PceOptions {
            degree: DegreeChoice::Fixed(PCE_DEGREE),
            oversampling: 3.0,
            ..PceOptions::default()
        };
        let pce = build_pce(exact, &inputs, &opts, &mut StdRng::seed_from_u64(seed))?;
        for f in pce.basis().families() {
            assert_eq!(
                *f,
                Family::Legendre,
                "uniform inputs take Legendre polynomials"
            );
        }
        let terms: Vec<[u8; 3]> = pce
            .basis()
            .indices()
            .iter()
            .map(|a| [a[0] as u8, a[1] as u8, a[2] as u8])
            .collect();
        let c = pce.coefficients();
        let bins = c.ncols();
        let coef = (0..bins)
            .flat_map(|b| (0..terms.len()).map(move |t| (b, t)))
            .map(|(b, t)| c[(t, b)])
            .collect();
        Ok(Self {
            boxes: priors.scales,
            terms,
            coef,
            bins,
            loo: pce.corrected_loo().to_vec(),
        })
    }
}

impl Forward for PceForward {
    fn n_bins(&self) -> usize {
        self.bins
    }

    fn log_amplitudes(&self, s: [f64; 3], out: &mut [f64]) {
        // Orthonormal Legendre ψ_k(z) = √(2k+1)·P_k(z) of each coordinate in [−1, 1].
        let mut table = [[0.0f64; PCE_DEGREE + 1]; 3];
        for d in 0..3 {
            let (lo, hi) = self.boxes[d];
            let z = (2.0 * s[d] - lo - hi) / (hi - lo);
            Family::Legendre.eval_into(z, &mut table[d]);
        }
        let n = self.terms.len();
        let mut psi = [0.0f64; 128];
        for (t, a) in self.terms.iter().enumerate() {
            psi[t] = table[0][a[0] as usize] * table[1][a[1] as usize] * table[2][a[2] as usize];
        }
        for (b, o) in out.iter_mut().enumerate() {
            let c = &self.coef[b * n..(b + 1) * n];
            *o = c.iter().zip(&psi[..n]).map(|(c, p)| c * p).sum();
        }
    }
}

/// Largest |ln |X|_surrogate − ln |X|_exact| over `draws` (at most `max_draws` of them, evenly
/// spread) and every bin [-].
pub fn surrogate_error(
    surrogate: &dyn Forward,
    exact: &dyn Forward,
    draws: &[Draw],
    max_draws: usize,
) -> f64 {
    let stride = (draws.len() / max_draws.max(1)).max(1);
    draws
        .par_iter()
        .step_by(stride)
        .map(|d| {
            let s = [d[1], d[2], d[3]];
            let mut a = vec![0.0; exact.n_bins()];
            let mut b = vec![0.0; exact.n_bins()];
            surrogate.log_amplitudes(s, &mut a);
            exact.log_amplitudes(s, &mut b);
            a.iter()
                .zip(&b)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max)
        })
        .reduce(|| 0.0, f64::max)
}
