//! Bounds of the outputs: interval bounds (min and max of the surrogate over the parameter box) and
//! quantile bounds (quantiles of the surrogate under the input laws). Each result says which it is.
//!
//! Interval bounds are searched robustly, not read off a sample: the polynomial is evaluated on a
//! tensor grid of the box (corners, faces and interior) plus a Halton sequence, and the best few
//! candidates per output are polished by cyclic coordinate search. Along one coordinate the
//! expansion is a univariate polynomial whose coefficients cost one pass over the terms, so each
//! line search (a 33-point scan of the full side, then nested refinement around the best point) is
//! cheap and never leaves the box; extremes on faces and corners are found as readily as interior ones.

use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatRef};

use super::basis::Basis;
use super::poly::Recurrence;

/// Which kind of bound a [`Bounds`] holds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BoundKind {
    /// Minimum and maximum of the surrogate over the parameter box (uniform inputs: their support;
    /// normal inputs: ±`box_half_width` σ).
    Interval,
    /// Quantiles of the surrogate's output distribution at levels `lo` and `hi`.
    Quantile { lo: f64, hi: f64 },
}

/// Lower and upper bound of every output.
#[derive(Debug, Clone, PartialEq)]
pub struct Bounds {
    /// What the numbers mean.
    pub kind: BoundKind,
    /// Lower bound per output.
    pub lower: Vec<f64>,
    /// Upper bound per output.
    pub upper: Vec<f64>,
}

/// Number of candidates kept for polishing, per output and per direction.
const STARTS: usize = 3;
/// Points of the first scan along a coordinate.
const SCAN: usize = 33;
/// Points per refinement round and number of rounds (bracket shrinks ×4 per round).
const REFINE: usize = 9;
const ROUNDS: usize = 14;
/// Maximum sweeps over all coordinates.
const SWEEPS: usize = 50;
/// A sweep that improves by less than this fraction of the output's range over the candidates ends
/// the search.
const SWEEP_TOL: f64 = 1e-10;

/// Minimum and maximum over the box Π[−h_j, h_j] (standard space) of each output of the expansion
/// with `coefficients` (terms × outputs), together with the standard-space points where they occur.
pub fn polynomial_extremes(
    basis: &Basis,
    coefficients: MatRef<'_, f64>,
    half_widths: &[f64],
) -> Extremes {
    let d = basis.dim();
    let m = coefficients.ncols();
    let cand = candidates(half_widths);
    let mut values = Mat::<f64>::zeros(cand.nrows(), m);
    let psi = basis.matrix(cand.as_ref());
    matmul(
        values.as_mut(),
        Accum::Replace,
        psi.as_ref(),
        coefficients,
        1.0,
        faer::get_global_parallelism(),
    );
    let mut ext = Extremes {
        min: vec![0.0; m],
        max: vec![0.0; m],
        argmin: Mat::zeros(m, d),
        argmax: Mat::zeros(m, d),
    };
    let mut order: Vec<usize> = (0..cand.nrows()).collect();
    for k in 0..m {
        let coef: Vec<f64> = (0..basis.len()).map(|t| coefficients[(t, k)]).collect();
        let poly = Restrictable::new(basis, &coef);
        for sign in [1.0, -1.0] {
            // Minimise sign·f: sign = 1 gives the minimum, −1 the maximum.
            let v = values.col_as_slice(k);
            let starts = STARTS.min(order.len());
            order.select_nth_unstable_by(starts - 1, |&a, &b| {
                (sign * v[a]).total_cmp(&(sign * v[b]))
            });
            let (lo, hi) = v
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                    (a.min(x), b.max(x))
                });
            let tol = SWEEP_TOL * (hi - lo).max(f64::MIN_POSITIVE);
            let mut best = (f64::INFINITY, vec![0.0; d]);
            for &start in &order[..starts] {
                let z0: Vec<f64> = (0..d).map(|j| cand[(start, j)]).collect();
                let (fz, z) = coordinate_search(&poly, sign, z0, half_widths, tol);
                if fz < best.0 {
                    best = (fz, z);
                }
            }
            let (val, arg, z) = if sign > 0.0 {
                (&mut ext.min[k], &mut ext.argmin, best.1)
            } else {
                (&mut ext.max[k], &mut ext.argmax, best.1)
            };
            *val = sign * best.0;
            for (j, zj) in z.into_iter().enumerate() {
                arg[(k, j)] = zj;
            }
        }
    }
    ext
}

/// Extremes of each output and where they occur (standard space, outputs × inputs).
#[derive(Debug, Clone)]
pub struct Extremes {
    pub min: Vec<f64>,
    pub max: Vec<f64>,
    pub argmin: Mat<f64>,
    pub argmax: Mat<f64>,
}

/// Start points: a tensor grid (k points per side, ends included, k^d ≤ 2048) when d is small
/// enough, the centre, and 2048 Halton points.
fn candidates(h: &[f64]) -> Mat<f64> {
    let d = h.len();
    let mut rows: Vec<Vec<f64>> = vec![vec![0.0; d]];
    let k = ((2048f64).powf(1.0 / d as f64).floor() as usize).clamp(2, 33);
    if (k as f64).powi(d as i32) <= 4096.0 {
        let total = k.pow(d as u32);
        for mut idx in 0..total {
            let mut z = vec![0.0; d];
            for (j, zj) in z.iter_mut().enumerate() {
                let c = idx % k;
                idx /= k;
                *zj = h[j] * (2.0 * c as f64 / (k - 1) as f64 - 1.0);
            }
            rows.push(z);
        }
    }
    const PRIMES: [u64; 16] = [2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37, 41, 43, 47, 53];
    for i in 1..=2048u64 {
        rows.push(
            (0..d)
                .map(|j| {
                    let u = radical_inverse(i, PRIMES[j % PRIMES.len()]);
                    h[j] * (2.0 * u - 1.0)
                })
                .collect(),
        );
    }
    Mat::from_fn(rows.len(), d, |i, j| rows[i][j])
}

/// Van der Corput radical inverse of `i` in base `b`, in (0, 1).
fn radical_inverse(mut i: u64, b: u64) -> f64 {
    let (mut inv, mut f) = (0.0, 1.0 / b as f64);
    while i > 0 {
        inv += (i % b) as f64 * f;
        i /= b;
        f /= b as f64;
    }
    inv
}

/// One output of an expansion, able to restrict itself to a line along a coordinate.
struct Restrictable<'a> {
    basis: &'a Basis,
    coef: &'a [f64],
    recurrences: Vec<Recurrence>,
}

impl<'a> Restrictable<'a> {
    fn new(basis: &'a Basis, coef: &'a [f64]) -> Self {
        let recurrences = (0..basis.dim())
            .map(|j| basis.families()[j].recurrence(basis.max_degree(j)))
            .collect();
        Self {
            basis,
            coef,
            recurrences,
        }
    }

    /// Coefficients a_k of the univariate expansion f(s) = Σ_k a_k ψ_k(s) along coordinate `j`
    /// through the point `z`, written into `a` (length max_degree(j) + 1); `tables` is scratch.
    fn restrict(&self, z: &[f64], j: usize, a: &mut Vec<f64>, tables: &mut [Vec<f64>]) {
        let b = self.basis;
        for (i, t) in tables.iter_mut().enumerate() {
            t.resize(b.max_degree(i) + 1, 0.0);
            self.recurrences[i].eval_into(z[i], t);
        }
        a.clear();
        a.resize(b.max_degree(j) + 1, 0.0);
        for (t, alpha) in b.indices().iter().enumerate() {
            let mut w = self.coef[t];
            for (i, &k) in alpha.iter().enumerate() {
                if i != j {
                    w *= tables[i][k as usize];
                }
            }
            a[alpha[j] as usize] += w;
        }
    }

    /// Value of the restriction `a` along coordinate `j` at s.
    fn line_value(&self, a: &[f64], j: usize, s: f64) -> f64 {
        self.recurrences[j].series(a, s)
    }
}

/// Cyclic coordinate search for the minimum of sign·f inside the box, from `z`.
fn coordinate_search(
    poly: &Restrictable<'_>,
    sign: f64,
    mut z: Vec<f64>,
    h: &[f64],
    tol: f64,
) -> (f64, Vec<f64>) {
    let d = z.len();
    let mut f = f64::INFINITY;
    let mut a = Vec::new();
    let mut tables = vec![Vec::new(); d];
    for _ in 0..SWEEPS {
        let f_start = f;
        for j in 0..d {
            poly.restrict(&z, j, &mut a, &mut tables);
            let eval = |s: f64| sign * poly.line_value(&a, j, s);
            let (mut best_s, mut best_f) = (z[j], eval(z[j]));
            let scan = |lo: f64, hi: f64, n: usize, best_s: &mut f64, best_f: &mut f64| {
                for i in 0..n {
                    let s = lo + (hi - lo) * i as f64 / (n - 1) as f64;
                    let v = eval(s);
                    if v < *best_f {
                        (*best_s, *best_f) = (s, v);
                    }
                }
            };
            let mut step = 2.0 * h[j] / (SCAN - 1) as f64;
            scan(-h[j], h[j], SCAN, &mut best_s, &mut best_f);
            for _ in 0..ROUNDS {
                let lo = (best_s - step).max(-h[j]);
                let hi = (best_s + step).min(h[j]);
                scan(lo, hi, REFINE, &mut best_s, &mut best_f);
                step /= 4.0;
            }
            z[j] = best_s;
            f = best_f;
        }
        if f_start - f <= tol {
            break;
        }
    }
    (f, z)
}
