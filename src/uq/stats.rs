//! Output statistics: analytic moments and Sobol indices from PCE coefficients, and sample
//! statistics shared by surrogate sampling and the Monte Carlo reference.
//!
//! For an orthonormal basis, Y = Σ c_α ψ_α gives mean = c_0, variance D = Σ_{α≠0} c_α²,
//! first-order index S_i = Σ_{α ∈ A_i} c_α²/D with A_i the terms that depend on z_i only, and total
//! index S_Ti = Σ_{α_i > 0} c_α²/D (Sudret 2008). An output with zero variance gets indices 0.

use faer::{Mat, MatRef};

use super::error::UqError;
use super::multi_index::MultiIndexSet;

/// Where a set of moments and Sobol indices comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StatsSource {
    /// Exact functions of the PCE coefficients.
    Analytic,
    /// Estimated by sampling the surrogate (transformed outputs): mean and variance from `samples`
    /// draws, Sobol indices by pick-freeze (Saltelli 2010 first order, Jansen total) on two
    /// independent blocks of `samples` draws each.
    SurrogateSampling { samples: usize },
}

/// Mean, variance and Sobol indices of every output.
#[derive(Debug, Clone)]
pub struct Moments {
    /// How these numbers were obtained.
    pub source: StatsSource,
    /// Mean per output.
    pub mean: Vec<f64>,
    /// Variance per output.
    pub variance: Vec<f64>,
    /// First-order Sobol indices, outputs × inputs.
    pub sobol_first: Mat<f64>,
    /// Total Sobol indices, outputs × inputs.
    pub sobol_total: Mat<f64>,
}

/// Moments and Sobol indices from the coefficients (terms × outputs) of an orthonormal expansion.
pub fn analytic_moments(indices: &MultiIndexSet, coefficients: MatRef<'_, f64>) -> Moments {
    let (p, m) = coefficients.shape();
    let d = indices.dim();
    assert_eq!(p, indices.len(), "one coefficient row per term");
    let mut mean = vec![0.0; m];
    let mut variance = vec![0.0; m];
    let mut first = Mat::<f64>::zeros(m, d);
    let mut total = Mat::<f64>::zeros(m, d);
    for (t, alpha) in indices.iter().enumerate() {
        let active: Vec<usize> = (0..d).filter(|&j| alpha[j] > 0).collect();
        for k in 0..m {
            let c = coefficients[(t, k)];
            if active.is_empty() {
                mean[k] = c;
                continue;
            }
            let c2 = c * c;
            variance[k] += c2;
            for &j in &active {
                total[(k, j)] += c2;
            }
            if let [j] = active[..] {
                first[(k, j)] += c2;
            }
        }
    }
    normalise(&variance, &mut first);
    normalise(&variance, &mut total);
    Moments {
        source: StatsSource::Analytic,
        mean,
        variance,
        sobol_first: first,
        sobol_total: total,
    }
}

fn normalise(variance: &[f64], partial: &mut Mat<f64>) {
    for (k, &v) in variance.iter().enumerate() {
        for j in 0..partial.ncols() {
            partial[(k, j)] = if v > 0.0 { partial[(k, j)] / v } else { 0.0 };
        }
    }
}

/// Moments and Sobol indices by pick-freeze sampling of a function `f` (standard points n × d →
/// outputs n × m). `a` and `b` are two independent n × d designs from the input laws.
///
/// Estimators: mean and variance from `f(A)`; V_i = mean(f(B)·(f(A_B^i) − f(A))) (Saltelli et al.
/// 2010), V_Ti = mean((f(A) − f(A_B^i))²)/2 (Jansen 1999), A_B^i = A with column i taken from B;
/// indices are divided by the variance of f over A and B together.
pub fn pick_freeze_moments(
    f: impl Fn(MatRef<'_, f64>) -> Mat<f64>,
    a: MatRef<'_, f64>,
    b: MatRef<'_, f64>,
) -> Moments {
    let (n, d) = a.shape();
    let fa = f(a);
    let fb = f(b);
    let m = fa.ncols();
    let mut mean = vec![0.0; m];
    let mut variance = vec![0.0; m];
    let mut var_ab = vec![0.0; m];
    let mut centre = vec![0.0; m];
    for k in 0..m {
        let (sa, sb) = (fa.col_as_slice(k), fb.col_as_slice(k));
        mean[k] = sa.iter().sum::<f64>() / n as f64;
        variance[k] = sa.iter().map(|v| (v - mean[k]).powi(2)).sum::<f64>() / (n - 1) as f64;
        let mab = (sa.iter().sum::<f64>() + sb.iter().sum::<f64>()) / (2 * n) as f64;
        centre[k] = mab;
        var_ab[k] =
            sa.iter().chain(sb).map(|v| (v - mab).powi(2)).sum::<f64>() / (2 * n - 1) as f64;
    }
    let mut first = Mat::<f64>::zeros(m, d);
    let mut total = Mat::<f64>::zeros(m, d);
    for i in 0..d {
        let abi = Mat::from_fn(n, d, |r, c| if c == i { b[(r, c)] } else { a[(r, c)] });
        let fabi = f(abi.as_ref());
        for k in 0..m {
            let (sa, sb, si) = (fa.col_as_slice(k), fb.col_as_slice(k), fabi.col_as_slice(k));
            let mut vi = 0.0;
            let mut vti = 0.0;
            // Centring f(B) makes the first-order estimator shift invariant (its variance would
            // otherwise grow with the mean², e.g. for amplitudes far from zero).
            for r in 0..n {
                vi += (sb[r] - centre[k]) * (si[r] - sa[r]);
                vti += (sa[r] - si[r]).powi(2);
            }
            first[(k, i)] = vi / n as f64;
            total[(k, i)] = vti / (2 * n) as f64;
        }
    }
    normalise(&var_ab, &mut first);
    normalise(&var_ab, &mut total);
    Moments {
        source: StatsSource::SurrogateSampling { samples: n },
        mean,
        variance,
        sobol_first: first,
        sobol_total: total,
    }
}

/// Sample statistics of every output: the common currency of PCE sampling and Monte Carlo, so that
/// the two can be compared line by line.
#[derive(Debug, Clone, PartialEq)]
pub struct SampleStats {
    /// Number of samples.
    pub n: usize,
    /// Sample mean per output.
    pub mean: Vec<f64>,
    /// Sample standard deviation (divisor n − 1) per output.
    pub std: Vec<f64>,
    /// Smallest sample per output.
    pub min: Vec<f64>,
    /// Largest sample per output.
    pub max: Vec<f64>,
    /// Quantile levels in [0, 1].
    pub levels: Vec<f64>,
    /// `quantiles[l][k]`: quantile at `levels[l]` of output k (linear interpolation between order
    /// statistics, Hyndman & Fan type 7).
    pub quantiles: Vec<Vec<f64>>,
}

impl SampleStats {
    /// Statistics of samples `y` (n × m) at the given quantile levels.
    pub fn from_samples(y: MatRef<'_, f64>, levels: &[f64]) -> Result<Self, UqError> {
        check_levels(levels)?;
        let (n, m) = y.shape();
        if n < 2 {
            return Err(UqError::TooFewDraws {
                what: "sample statistics",
                min: 2,
                got: n,
            });
        }
        let mut s = SampleStats {
            n,
            mean: Vec::with_capacity(m),
            std: Vec::with_capacity(m),
            min: Vec::with_capacity(m),
            max: Vec::with_capacity(m),
            levels: levels.to_vec(),
            quantiles: vec![Vec::with_capacity(m); levels.len()],
        };
        let mut col = vec![0.0; n];
        for k in 0..m {
            for (i, c) in col.iter_mut().enumerate() {
                *c = y[(i, k)];
            }
            let mean = col.iter().sum::<f64>() / n as f64;
            let var = col.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
            col.sort_by(f64::total_cmp);
            s.mean.push(mean);
            s.std.push(var.sqrt());
            s.min.push(col[0]);
            s.max.push(col[n - 1]);
            for (l, &level) in levels.iter().enumerate() {
                s.quantiles[l].push(quantile_sorted(&col, level));
            }
        }
        Ok(s)
    }
}

/// Every level must lie in [0, 1].
pub fn check_levels(levels: &[f64]) -> Result<(), UqError> {
    match levels.iter().find(|l| !(0.0..=1.0).contains(*l)) {
        Some(&bad) => Err(UqError::InvalidQuantileLevel(bad)),
        None => Ok(()),
    }
}

/// Quantile of sorted data at `level` ∈ [0, 1], linear between order statistics (type 7).
pub fn quantile_sorted(sorted: &[f64], level: f64) -> f64 {
    let h = (sorted.len() - 1) as f64 * level;
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(sorted.len() - 1);
    sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn type7_quantiles_match_numpy_default() {
        // numpy.quantile([1, 2, 3, 4, 10], [0.1, 0.5, 0.9]) = [1.4, 3.0, 7.6]
        let s = [1.0, 2.0, 3.0, 4.0, 10.0];
        assert!((quantile_sorted(&s, 0.1) - 1.4).abs() < 1e-12);
        assert_eq!(quantile_sorted(&s, 0.5), 3.0);
        assert!((quantile_sorted(&s, 0.9) - 7.6).abs() < 1e-12);
        assert_eq!(quantile_sorted(&s, 1.0), 10.0);
    }
}
