//! The evidence of one hypothesis on a window: the marginal likelihood of the residuals with the
//! band's static error b integrated out in closed form, the AR(1) noise whitened, and the size u
//! integrated over its uniform prior on an adaptively refined grid.
//!
//! With x = e − Δ(u) whitened by Prais–Winsten (w₀ = √(1−ρ²)·x₀, wᵢ = xᵢ − ρ·xᵢ₋₁; l the same of
//! a vector of ones) the innovations are N(0, s²), s² = σ²(1 − ρ²), and w = b·l + η, so
//!
//! ```text
//! ln p(x | u) = −½·[Σw² − (Σwl)² / (Σl² + s²/τ²)] / s² − ½·ln(1 + τ²Σl²/s²) − (n/2)·ln(2πs²) + ½·ln(1−ρ²)
//! ```

use super::{DiagnosisConfig, Hypothesis, Observation, Sensitivity, Window};

/// Grid points of the first pass over the prior, and of each refinement.
const COARSE: usize = 121;
const FINE: usize = 201;
/// Refinements, each over where the likelihood is within e^-MASS of its maximum.
const REFINEMENTS: usize = 2;
const MASS: f64 = 40.0;

/// One hypothesis fitted to a window.
#[derive(Debug, Clone, PartialEq)]
pub struct Fit {
    pub hypothesis: Hypothesis,
    /// What it is of, where a diagnosis across channels weighs it for several (a sensor's name,
    /// an order's "46X").
    pub subject: Option<String>,
    /// ln of the marginal likelihood (evidence) [-].
    pub log_evidence: f64,
    /// ln of the likelihood at the best size (b integrated out) [-].
    pub max_log_likelihood: f64,
    /// The best size u = ln(factor) (for a flat line: ln(level / predicted)) [-].
    pub best: f64,
    /// The size's posterior quantiles (lower, median, upper) at the configured interval [-].
    pub quantiles: (f64, f64, f64),
    /// χ² of the whitened residuals after the onset at the best size [-].
    pub chi2: f64,
    /// Its degrees of freedom [-].
    pub dof: f64,
}

/// The whitened sums of a residual vector.
struct Sums {
    ww: f64,
    wl: f64,
    ll: f64,
    n: usize,
}

/// The noise model of the window: AR(1) whitening and the bias prior.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Noise {
    rho: f64,
    /// σ² of the innovations [-].
    s2: f64,
    /// τ² of the static bias [-].
    tau2: f64,
}

impl Noise {
    fn of(w: &Window) -> Self {
        Self::new(w.noise, w.rho, w.bias)
    }

    /// Noise σ `noise` with lag-1 correlation `rho` and a static bias of σ `bias` [-].
    pub(crate) fn new(noise: f64, rho: f64, bias: f64) -> Self {
        let rho = if rho.is_finite() {
            rho.clamp(-0.95, 0.95)
        } else {
            0.0
        };
        let sigma = noise.max(1e-12);
        Noise {
            rho,
            s2: sigma * sigma * (1.0 - rho * rho),
            tau2: bias.max(1e-9).powi(2),
        }
    }

    /// ln p of residuals `x`, b integrated out, and their whitened sum of squares over σ² (the χ²
    /// of the innovations) [-].
    pub(crate) fn evaluate(&self, x: impl Iterator<Item = f64>) -> (f64, f64) {
        let s = self.sums(x);
        (self.log_likelihood(&s), s.ww / self.s2)
    }

    fn sums(&self, x: impl Iterator<Item = f64>) -> Sums {
        let (mut ww, mut wl, mut ll, mut n) = (0.0, 0.0, 0.0, 0);
        let mut prev = 0.0;
        let first = (1.0 - self.rho * self.rho).sqrt();
        for (i, xi) in x.enumerate() {
            let (w, l) = if i == 0 {
                (first * xi, first)
            } else {
                (xi - self.rho * prev, 1.0 - self.rho)
            };
            prev = xi;
            ww += w * w;
            wl += w * l;
            ll += l * l;
            n += 1;
        }
        Sums { ww, wl, ll, n }
    }

    /// ln p(x) of residuals with the sums `s`, b integrated out.
    fn log_likelihood(&self, s: &Sums) -> f64 {
        if s.n == 0 {
            return 0.0;
        }
        let shrink = s.ll + self.s2 / self.tau2;
        let quad = (s.ww - s.wl * s.wl / shrink) / self.s2;
        -0.5 * quad
            - 0.5 * (1.0 + self.tau2 * s.ll / self.s2).ln()
            - 0.5 * s.n as f64 * (2.0 * std::f64::consts::PI * self.s2).ln()
            + 0.5 * (1.0 - self.rho * self.rho).ln()
    }

    /// b's posterior mean given the sums [-].
    fn bias(&self, s: &Sums) -> f64 {
        s.wl / (s.ll + self.s2 / self.tau2)
    }
}

/// Δ(u) at each observation of a hypothesis that shifts ln y.
struct Shift<'a> {
    hypothesis: Hypothesis,
    window: &'a Window,
    sensitivity: &'a dyn Sensitivity,
    base: Vec<f64>,
    scratch: Vec<f64>,
    /// Position of each observation between the profile speeds (index, weight of the next).
    at: Vec<(usize, f64)>,
    /// Time from the onset to the last observation [s].
    span: f64,
}

impl<'a> Shift<'a> {
    fn new(hypothesis: Hypothesis, window: &'a Window, sensitivity: &'a dyn Sensitivity) -> Self {
        let speeds = sensitivity.speeds();
        let mut base = vec![0.0; speeds.len()];
        if hypothesis.parameter().is_some() && !speeds.is_empty() {
            sensitivity.log_amplitudes(window.scales, &mut base);
        }
        let at = window
            .observations
            .iter()
            .map(|o| locate(speeds, o.speed))
            .collect();
        let last = window.observations.last().map_or(window.onset, |o| o.t);
        Shift {
            hypothesis,
            window,
            sensitivity,
            scratch: vec![0.0; speeds.len()],
            base,
            at,
            span: (last - window.onset).max(1e-9),
        }
    }

    /// Δᵢ(u) for every observation, into `out` (0 before the onset).
    fn profile(&mut self, u: f64, out: &mut Vec<f64>) {
        out.clear();
        let onset = self.window.onset;
        if let Some(p) = self.hypothesis.parameter() {
            let mut s = self.window.scales;
            s[p] *= u.exp();
            self.sensitivity.log_amplitudes(s, &mut self.scratch);
            for d in self.scratch.iter_mut().zip(&self.base) {
                *d.0 -= d.1;
            }
        }
        for (o, &(k, f)) in self.window.observations.iter().zip(&self.at) {
            let d = if o.t < onset {
                0.0
            } else {
                match self.hypothesis {
                    Hypothesis::Excitation | Hypothesis::SensorGain => u,
                    Hypothesis::SensorDrift => u * (o.t - onset) / self.span,
                    Hypothesis::SensorFlat => 0.0,
                    _ => {
                        let a = self.scratch[k];
                        let b = self.scratch.get(k + 1).copied().unwrap_or(a);
                        a + f * (b - a)
                    }
                }
            };
            out.push(d);
        }
    }
}

/// Where `speed` lies between the ascending `speeds`: (index, weight of the next) [-].
pub(crate) fn locate(speeds: &[f64], speed: f64) -> (usize, f64) {
    if speeds.len() < 2 {
        return (0, 0.0);
    }
    let k = speeds
        .partition_point(|&s| s <= speed)
        .clamp(1, speeds.len() - 1)
        - 1;
    let f = ((speed - speeds[k]) / (speeds[k + 1] - speeds[k])).clamp(0.0, 1.0);
    (k, f)
}

/// A one-parameter likelihood integrated over its uniform prior on ±`half`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Integrated {
    /// ln of the marginal likelihood [-].
    pub log_evidence: f64,
    /// The best u [-].
    pub best: f64,
    /// ln of the likelihood there [-].
    pub max_log_likelihood: f64,
    /// u's posterior quantiles (lower, median, upper) at `interval` [-].
    pub quantiles: (f64, f64, f64),
}

impl Integrated {
    /// The fit of `hypothesis` this integration is, with the χ² and degrees of freedom at its
    /// best size.
    pub(crate) fn fit(self, hypothesis: Hypothesis, chi2: f64, dof: f64) -> Fit {
        Fit {
            hypothesis,
            subject: None,
            log_evidence: self.log_evidence,
            max_log_likelihood: self.max_log_likelihood,
            best: self.best,
            quantiles: self.quantiles,
            chi2,
            dof,
        }
    }
}

/// Integrates the log-likelihood `ll(u)` over u uniform on ±`half` on an adaptively refined
/// grid, with u's posterior quantiles at `interval`.
pub(crate) fn integrate(half: f64, interval: f64, mut ll: impl FnMut(f64) -> f64) -> Integrated {
    // The grid: a coarse pass over the prior, then passes each uniform over where the
    // likelihood is within e^-MASS of its maximum (one step of the pass before either side);
    // the last one, which holds all but e^-MASS of the mass on a uniform grid, is integrated.
    let uniform = |lo: f64, hi: f64, k: usize| -> Vec<f64> {
        (0..k)
            .map(|j| lo + (hi - lo) * j as f64 / (k - 1) as f64)
            .collect()
    };
    let mut grid: Vec<(f64, f64)> = uniform(-half, half, COARSE)
        .into_iter()
        .map(|u| (u, ll(u)))
        .collect();
    let mut max_ll = grid.iter().map(|g| g.1).fold(f64::NEG_INFINITY, f64::max);
    let mut best = grid.iter().find(|g| g.1 == max_ll).map_or(0.0, |g| g.0);
    for _ in 0..REFINEMENTS {
        let step = grid[1].0 - grid[0].0;
        let (lo, hi) = grid
            .iter()
            .filter(|g| g.1 > max_ll - MASS)
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), g| {
                (lo.min(g.0), hi.max(g.0))
            });
        let (lo, hi) = if lo.is_finite() {
            ((lo - step).max(-half), (hi + step).min(half))
        } else {
            (-half, half)
        };
        grid = uniform(lo, hi, FINE)
            .into_iter()
            .map(|u| (u, ll(u)))
            .collect();
        for g in &grid {
            if g.1 > max_ll {
                (best, max_ll) = *g;
            }
        }
    }
    // Trapezoid weights in ln; the prior density is 1/(2·half).
    let n = grid.len();
    let h = grid[1].0 - grid[0].0;
    let log_w: Vec<f64> = (0..n)
        .map(|i| {
            let end = i == 0 || i + 1 == n;
            (if end { 0.5 * h } else { h }).ln() + grid[i].1
        })
        .collect();
    let log_z = log_sum_exp(log_w.iter().copied());
    let log_evidence = log_z - (2.0 * half).ln();
    let quantiles = posterior_quantiles(&grid, &log_w, log_z, interval);
    Integrated {
        log_evidence,
        best,
        max_log_likelihood: max_ll,
        quantiles,
    }
}

/// ln Σ exp(aᵢ) without overflow.
pub fn log_sum_exp(a: impl Iterator<Item = f64> + Clone) -> f64 {
    let m = a.clone().fold(f64::NEG_INFINITY, f64::max);
    if !m.is_finite() {
        return m;
    }
    m + a.map(|x| (x - m).exp()).sum::<f64>().ln()
}

/// Fits `hypothesis` to `window`.
pub fn fit(
    hypothesis: Hypothesis,
    window: &Window,
    sensitivity: &dyn Sensitivity,
    config: &DiagnosisConfig,
) -> Fit {
    let noise = Noise::of(window);
    if hypothesis == Hypothesis::SensorFlat {
        return flat(window, &noise, config);
    }
    let half = config.max_log_change();
    let e: Vec<f64> = window
        .observations
        .iter()
        .map(Observation::residual)
        .collect();
    let mut shift = Shift::new(hypothesis, window, sensitivity);
    let mut d = Vec::with_capacity(e.len());
    let mut eval = |u: f64| {
        shift.profile(u, &mut d);
        let sums = noise.sums(e.iter().zip(&d).map(|(e, d)| e - d));
        (noise.log_likelihood(&sums), sums)
    };
    let g = integrate(half, config.interval, |u| eval(u).0);
    let (best, max_ll, log_evidence, quantiles) =
        (g.best, g.max_log_likelihood, g.log_evidence, g.quantiles);
    // The fit after the onset at the best size.
    let (_, sums) = eval(best);
    let b = noise.bias(&sums);
    shift.profile(best, &mut d);
    let (chi2, dof) = after_onset_chi2(window, &e, &d, b, &noise);
    Fit {
        hypothesis,
        subject: None,
        log_evidence,
        max_log_likelihood: max_ll,
        best,
        quantiles,
        chi2,
        dof,
    }
}

/// The posterior's lower, median and upper quantiles on the grid (cumulative trapezoid mass).
fn posterior_quantiles(
    grid: &[(f64, f64)],
    log_w: &[f64],
    log_z: f64,
    interval: f64,
) -> (f64, f64, f64) {
    let mut cum = Vec::with_capacity(grid.len());
    let mut acc = 0.0;
    for lw in log_w {
        acc += (lw - log_z).exp();
        cum.push(acc);
    }
    let q = |p: f64| {
        let k = cum.partition_point(|&c| c < p).min(grid.len() - 1);
        if k == 0 {
            return grid[0].0;
        }
        let (c0, c1) = (cum[k - 1], cum[k]);
        let f = if c1 > c0 { (p - c0) / (c1 - c0) } else { 0.0 };
        grid[k - 1].0 + f * (grid[k].0 - grid[k - 1].0)
    };
    let tail = 0.5 * (1.0 - interval);
    (q(tail), q(0.5), q(1.0 - tail))
}

/// χ² of the whitened residuals after the onset, with the bias `b` taken out, and its dof.
fn after_onset_chi2(w: &Window, e: &[f64], d: &[f64], b: f64, noise: &Noise) -> (f64, f64) {
    let first = (1.0 - noise.rho * noise.rho).sqrt();
    let (mut chi2, mut n) = (0.0, 0usize);
    let mut prev = 0.0;
    for (i, (o, (e, d))) in w.observations.iter().zip(e.iter().zip(d)).enumerate() {
        let x = e - d - b;
        let r = if i == 0 {
            first * x
        } else {
            x - noise.rho * prev
        };
        prev = x;
        if o.t >= w.onset {
            chi2 += r * r / noise.s2;
            n += 1;
        }
    }
    (chi2, n.saturating_sub(1) as f64)
}

/// The flat line: after the onset ln y is a constant c (uniform from ln(1 + max_change) below
/// the lowest of the band's means since the onset to as far above the highest) plus a noise
/// `flat_noise`·σ; before it the healthy law.
fn flat(window: &Window, noise: &Noise, config: &DiagnosisConfig) -> Fit {
    let half = config.max_log_change();
    let (pre, post): (Vec<&Observation>, Vec<&Observation>) =
        window.observations.iter().partition(|o| o.t < window.onset);
    let pre_ll = noise.log_likelihood(&noise.sums(pre.iter().map(|o| o.residual())));
    let n = post.len();
    if n == 0 {
        return Fit {
            hypothesis: Hypothesis::SensorFlat,
            subject: None,
            log_evidence: pre_ll,
            max_log_likelihood: pre_ll,
            best: 0.0,
            quantiles: (0.0, 0.0, 0.0),
            chi2: 0.0,
            dof: 0.0,
        };
    }
    let nf = n as f64;
    let sf2 = (config.flat_noise * window.noise.max(1e-12)).powi(2);
    let mean = post.iter().map(|o| o.ln_value).sum::<f64>() / nf;
    let centre = post.iter().map(|o| o.ln_mean).sum::<f64>() / nf;
    let s: f64 = post.iter().map(|o| (o.ln_value - mean).powi(2)).sum();
    let ln2pi = (2.0 * std::f64::consts::PI * sf2).ln();
    let max_ll = pre_ll - 0.5 * nf * ln2pi - 0.5 * s / sf2;
    // c's prior: uniform over the band's means since the onset, widened by the largest change.
    let (lo, hi) = post
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), o| {
            (lo.min(o.ln_mean), hi.max(o.ln_mean))
        });
    let (lo, hi) = (lo - half, hi + half);
    let log_evidence = if (lo..=hi).contains(&mean) {
        pre_ll - 0.5 * (nf - 1.0) * ln2pi - 0.5 * nf.ln() - 0.5 * s / sf2 - (hi - lo).ln()
    } else {
        f64::NEG_INFINITY
    };
    let sd = (sf2 / nf).sqrt();
    let z = crate::uq::law::inverse_normal_cdf(0.5 + 0.5 * config.interval);
    let u = mean - centre;
    Fit {
        hypothesis: Hypothesis::SensorFlat,
        subject: None,
        log_evidence,
        max_log_likelihood: max_ll,
        best: u,
        quantiles: (u - z * sd, u, u + z * sd),
        chi2: s / sf2,
        dof: nf - 1.0,
    }
}
