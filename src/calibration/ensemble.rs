//! The affine-invariant ensemble sampler of Goodman & Weare (2010), the "stretch move" that emcee
//! made the workhorse of Bayesian model updating. An ensemble of walkers moves together: walker k
//! proposes y = x_j + z·(x_k − x_j) along the line to a walker j of the other half, with
//! z ~ g(z) ∝ 1/√z on [1/a, a], and accepts with probability min(1, z^(d−1)·p(y)/p(x_k)).
//! The move is invariant under affine maps of the parameter space, so a posterior that is a
//! narrow, tilted ridge (the excitation level against the bearing scales) samples as well as a
//! round one, with no step size to tune.
//!
//! Walkers are split in two halves that update in turn (the "red-blue" scheme of emcee's
//! `StretchMove`): the proposals of one half depend only on the other, so their log densities are
//! evaluated in parallel. Every random number is drawn, in a fixed order, from the RNG the caller
//! passes, before the parallel evaluation: a seed gives the same chain on any number of threads.

use rand::{Rng, RngExt};
use rayon::prelude::*;

/// Settings of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnsembleOptions {
    /// Number of walkers: even, at least 2 × (dimension + 1).
    pub walkers: usize,
    /// Steps of every walker, burn-in included.
    pub steps: usize,
    /// Steps discarded at the start.
    pub burn_in: usize,
    /// Stretch scale a > 1 of the proposal (2 is Goodman & Weare's and emcee's choice) [-].
    pub stretch: f64,
}

impl Default for EnsembleOptions {
    fn default() -> Self {
        Self {
            walkers: 32,
            steps: 1500,
            burn_in: 500,
            stretch: 2.0,
        }
    }
}

/// A run that cannot start.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EnsembleError {
    #[error("walkers = {walkers}: needs an even number ≥ 2 × (dimension + 1) = {min}")]
    Walkers { walkers: usize, min: usize },
    #[error("burn_in = {burn_in} leaves no steps of {steps}")]
    BurnIn { burn_in: usize, steps: usize },
    #[error("stretch = {0}: must be finite and > 1")]
    Stretch(f64),
    #[error("start position of walker {walker} has {got} coordinates, expected {expected}")]
    StartDimension {
        walker: usize,
        got: usize,
        expected: usize,
    },
    #[error("walker {walker} starts where the density is zero (log density {value})")]
    StartOutside { walker: usize, value: f64 },
    #[error("expected {expected} start positions (one per walker), got {got}")]
    StartCount { expected: usize, got: usize },
}

/// The kept part of a run: positions, log densities and the density's auxiliary values after
/// burn-in.
#[derive(Debug, Clone, PartialEq)]
pub struct Chain<A = ()> {
    /// Dimension of the parameter space.
    pub dim: usize,
    /// Number of walkers.
    pub walkers: usize,
    /// Kept steps per walker.
    pub steps: usize,
    /// Positions, `[step][walker][coordinate]` flattened.
    positions: Vec<f64>,
    /// Log densities, `[step][walker]` flattened.
    log_density: Vec<f64>,
    /// What the density computed beside its value, `[step][walker]` flattened.
    aux: Vec<A>,
    /// Proposals accepted over the whole run, burn-in included.
    pub accepted: u64,
    /// Proposals made over the whole run.
    pub proposed: u64,
}

impl<A: Copy> Chain<A> {
    /// Coordinate `c` of walker `w` at kept step `s`.
    #[inline]
    pub fn at(&self, s: usize, w: usize, c: usize) -> f64 {
        self.positions[(s * self.walkers + w) * self.dim + c]
    }

    /// The position of walker `w` at kept step `s`.
    pub fn position(&self, s: usize, w: usize) -> &[f64] {
        let k = (s * self.walkers + w) * self.dim;
        &self.positions[k..k + self.dim]
    }

    /// Log density of walker `w` at kept step `s`.
    pub fn log_density(&self, s: usize, w: usize) -> f64 {
        self.log_density[s * self.walkers + w]
    }

    /// The auxiliary value of walker `w` at kept step `s`.
    pub fn aux(&self, s: usize, w: usize) -> A {
        self.aux[s * self.walkers + w]
    }

    /// Coordinate `c` of every walker, one series per walker (the chains of the diagnostics).
    pub fn series(&self, c: usize) -> Vec<Vec<f64>> {
        (0..self.walkers)
            .map(|w| (0..self.steps).map(|s| self.at(s, w, c)).collect())
            .collect()
    }

    /// Accepted fraction of the proposals [-].
    pub fn acceptance(&self) -> f64 {
        self.accepted as f64 / self.proposed.max(1) as f64
    }
}

/// A draw of g(z) ∝ 1/√z on [1/a, a] by inversion: z = ((a − 1)u + 1)²/a.
fn stretch_factor(a: f64, u: f64) -> f64 {
    let t = (a - 1.0) * u + 1.0;
    t * t / a
}

/// Runs the sampler from `start` (one position per walker, each with a finite log density).
/// `log_density` returns ln p up to a constant, −∞ outside the support.
pub fn sample<F>(
    log_density: F,
    start: &[Vec<f64>],
    opts: &EnsembleOptions,
    rng: &mut (impl Rng + ?Sized),
) -> Result<Chain, EnsembleError>
where
    F: Fn(&[f64]) -> f64 + Sync,
{
    sample_with(|x| (log_density(x), ()), start, opts, rng)
}

/// As [`sample`], for a density that also returns a value worth keeping with each state (for
/// the calibration: the conditional mean of the integrated-out excitation level).
pub fn sample_with<F, A>(
    log_density: F,
    start: &[Vec<f64>],
    opts: &EnsembleOptions,
    rng: &mut (impl Rng + ?Sized),
) -> Result<Chain<A>, EnsembleError>
where
    F: Fn(&[f64]) -> (f64, A) + Sync,
    A: Copy + Send + Sync,
{
    let dim = start.first().map_or(0, Vec::len);
    let min = 2 * (dim + 1);
    if opts.walkers < min || !opts.walkers.is_multiple_of(2) {
        return Err(EnsembleError::Walkers {
            walkers: opts.walkers,
            min,
        });
    }
    if start.len() != opts.walkers {
        return Err(EnsembleError::StartCount {
            expected: opts.walkers,
            got: start.len(),
        });
    }
    if opts.burn_in >= opts.steps {
        return Err(EnsembleError::BurnIn {
            burn_in: opts.burn_in,
            steps: opts.steps,
        });
    }
    if !(opts.stretch.is_finite() && opts.stretch > 1.0) {
        return Err(EnsembleError::Stretch(opts.stretch));
    }
    let n = opts.walkers;
    let mut x: Vec<f64> = Vec::with_capacity(n * dim);
    for (w, p) in start.iter().enumerate() {
        if p.len() != dim {
            return Err(EnsembleError::StartDimension {
                walker: w,
                got: p.len(),
                expected: dim,
            });
        }
        x.extend_from_slice(p);
    }
    let (mut lp, mut aux): (Vec<f64>, Vec<A>) = (0..n)
        .into_par_iter()
        .map(|w| log_density(&x[w * dim..(w + 1) * dim]))
        .unzip();
    if let Some(w) = lp.iter().position(|v| !v.is_finite()) {
        return Err(EnsembleError::StartOutside {
            walker: w,
            value: lp[w],
        });
    }
    let kept = opts.steps - opts.burn_in;
    let mut chain = Chain {
        dim,
        walkers: n,
        steps: kept,
        positions: Vec::with_capacity(kept * n * dim),
        log_density: Vec::with_capacity(kept * n),
        aux: Vec::with_capacity(kept * n),
        accepted: 0,
        proposed: 0,
    };
    let half = n / 2;
    let a = opts.stretch;
    // Per proposal: (walker, z, log u).
    let mut moves: Vec<(usize, f64, f64)> = Vec::with_capacity(half);
    let mut proposals: Vec<f64> = vec![0.0; half * dim];
    for step in 0..opts.steps {
        for part in 0..2 {
            let (mine, other) = if part == 0 { (0, half) } else { (half, 0) };
            moves.clear();
            for i in 0..half {
                let k = mine + i;
                let j = other + rng.random_range(0..half);
                let z = stretch_factor(a, rng.random::<f64>());
                let log_u = rng.random::<f64>().ln();
                for c in 0..dim {
                    let (xk, xj) = (x[k * dim + c], x[j * dim + c]);
                    proposals[i * dim + c] = xj + z * (xk - xj);
                }
                moves.push((k, z, log_u));
            }
            let new: Vec<(f64, A)> = (0..half)
                .into_par_iter()
                .map(|i| log_density(&proposals[i * dim..(i + 1) * dim]))
                .collect();
            for (i, &(k, z, log_u)) in moves.iter().enumerate() {
                chain.proposed += 1;
                let (new_lp, new_aux) = new[i];
                let log_ratio = (dim as f64 - 1.0) * z.ln() + new_lp - lp[k];
                if new_lp.is_finite() && log_u < log_ratio {
                    chain.accepted += 1;
                    x[k * dim..(k + 1) * dim].copy_from_slice(&proposals[i * dim..(i + 1) * dim]);
                    lp[k] = new_lp;
                    aux[k] = new_aux;
                }
            }
        }
        if step >= opts.burn_in {
            chain.positions.extend_from_slice(&x);
            chain.log_density.extend_from_slice(&lp);
            chain.aux.extend_from_slice(&aux);
        }
    }
    Ok(chain)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::rngs::StdRng;
    use rand::SeedableRng;

    fn start(n: usize, dim: usize, rng: &mut StdRng) -> Vec<Vec<f64>> {
        (0..n)
            .map(|_| (0..dim).map(|_| rng.random::<f64>() * 0.1).collect())
            .collect()
    }

    #[test]
    fn the_stretch_factor_has_the_density_of_goodman_and_weare() {
        // g(z) ∝ 1/√z on [1/2, 2]: E[z] = (a^{3/2} − a^{−3/2}) / (3(√a − 1/√a)) = 7/6 for a = 2.
        let mut rng = StdRng::seed_from_u64(1);
        let n = 200_000;
        let m: f64 = (0..n)
            .map(|_| stretch_factor(2.0, rng.random::<f64>()))
            .sum::<f64>()
            / n as f64;
        assert!((m - 7.0 / 6.0).abs() < 3e-3, "{m}");
        assert_eq!(stretch_factor(2.0, 0.0), 0.5);
        assert_eq!(stretch_factor(2.0, 1.0), 2.0);
    }

    #[test]
    fn samples_a_correlated_gaussian_with_the_right_moments() {
        // ρ = 0.95, σ = (1, 100): a narrow tilted ridge, which the affine invariance handles.
        let (s1, s2, rho) = (1.0, 100.0, 0.95);
        let det = 1.0 - rho * rho;
        let lp = |p: &[f64]| {
            let (u, v) = (p[0] / s1, (p[1] - 3.0) / s2);
            -(u * u - 2.0 * rho * u * v + v * v) / (2.0 * det)
        };
        let mut rng = StdRng::seed_from_u64(7);
        let s = start(20, 2, &mut rng);
        let opts = EnsembleOptions {
            walkers: 20,
            steps: 6000,
            burn_in: 1000,
            stretch: 2.0,
        };
        let c = sample(lp, &s, &opts, &mut rng).unwrap();
        let n = (c.steps * c.walkers) as f64;
        let mean = |k: usize| {
            (0..c.steps)
                .flat_map(|s| (0..c.walkers).map(move |w| (s, w)))
                .map(|(s, w)| c.at(s, w, k))
                .sum::<f64>()
                / n
        };
        let (m0, m1) = (mean(0), mean(1));
        let mut cov = [[0.0; 2]; 2];
        for s in 0..c.steps {
            for w in 0..c.walkers {
                let d = [c.at(s, w, 0) - m0, c.at(s, w, 1) - m1];
                for i in 0..2 {
                    for j in 0..2 {
                        cov[i][j] += d[i] * d[j] / n;
                    }
                }
            }
        }
        // Effective samples are a few thousand: tolerances of several standard errors.
        assert!(m0.abs() < 0.1, "mean 0: {m0}");
        assert!((m1 - 3.0).abs() < 10.0, "mean 1: {m1}");
        assert!((cov[0][0].sqrt() - s1).abs() < 0.08 * s1, "{cov:?}");
        assert!((cov[1][1].sqrt() - s2).abs() < 0.08 * s2, "{cov:?}");
        let r = cov[0][1] / (cov[0][0] * cov[1][1]).sqrt();
        assert!((r - rho).abs() < 0.02, "ρ {r}");
        let acc = c.acceptance();
        assert!((0.2..0.9).contains(&acc), "acceptance {acc}");
    }

    #[test]
    fn a_uniform_box_is_sampled_uniformly_and_never_left() {
        let lp = |p: &[f64]| {
            if p.iter().all(|v| (0.0..=1.0).contains(v)) {
                0.0
            } else {
                f64::NEG_INFINITY
            }
        };
        let mut rng = StdRng::seed_from_u64(3);
        let s: Vec<Vec<f64>> = (0..16)
            .map(|_| (0..3).map(|_| 0.4 + 0.2 * rng.random::<f64>()).collect())
            .collect();
        let opts = EnsembleOptions {
            walkers: 16,
            steps: 4000,
            burn_in: 500,
            stretch: 2.0,
        };
        let c = sample(lp, &s, &opts, &mut rng).unwrap();
        let mut below = 0usize;
        let total = c.steps * c.walkers * 3;
        for st in 0..c.steps {
            for w in 0..c.walkers {
                for k in 0..3 {
                    let v = c.at(st, w, k);
                    assert!((0.0..=1.0).contains(&v));
                    below += usize::from(v < 0.25);
                }
            }
        }
        let frac = below as f64 / total as f64;
        assert!((frac - 0.25).abs() < 0.03, "{frac}");
    }

    #[test]
    fn the_same_seed_gives_the_same_chain_and_bad_settings_are_named() {
        let lp = |p: &[f64]| -0.5 * p.iter().map(|v| v * v).sum::<f64>();
        let opts = EnsembleOptions {
            walkers: 8,
            steps: 50,
            burn_in: 10,
            stretch: 2.0,
        };
        let s = start(8, 2, &mut StdRng::seed_from_u64(1));
        let a = sample(lp, &s, &opts, &mut StdRng::seed_from_u64(5)).unwrap();
        let b = sample(lp, &s, &opts, &mut StdRng::seed_from_u64(5)).unwrap();
        assert_eq!(a, b);
        assert_eq!(a.series(0).len(), 8);
        assert_eq!(a.series(0)[0].len(), 40);
        let bad = EnsembleOptions { walkers: 5, ..opts };
        let e = sample(lp, &s[..5], &bad, &mut StdRng::seed_from_u64(5)).unwrap_err();
        assert!(e.to_string().contains("walkers = 5"), "{e}");
        let bad = EnsembleOptions {
            burn_in: 50,
            ..opts
        };
        assert!(matches!(
            sample(lp, &s, &bad, &mut StdRng::seed_from_u64(5)),
            Err(EnsembleError::BurnIn { .. })
        ));
        let mut s2 = s.clone();
        s2[3] = vec![f64::NAN, 0.0];
        let lp_nan = |p: &[f64]| if p[0].is_nan() { f64::NAN } else { 0.0 };
        assert!(matches!(
            sample(lp_nan, &s2, &opts, &mut StdRng::seed_from_u64(5)),
            Err(EnsembleError::StartOutside { walker: 3, .. })
        ));
    }
}
