//! The posterior density of the calibration (docs/calibration.md §3).
//!
//! With relative measurement noise, every healthy sample i reads
//! ln yᵢ = ln a + ln m(Ωᵢ; θ) + εᵢ, εᵢ ~ N(0, σ²),
//! where a is the excitation level (a factor on the configured load), θ the three scale factors
//! (mesh stiffness, bearing stiffness, bearing damping) and m the model's amplitude at the
//! monitored DOF for the configured load. Binned by speed (see [`super::data`]), the sum of
//! squares over the samples is Σ_b [SS_b + n_b (ȳ_b − ln a − μ_b(θ))²] with μ_b = ln m(Ω̄_b; θ).
//!
//! The response is linear in the load, so ln a enters additively: under its log-uniform prior on
//! [a_lo, a_hi] it integrates out in closed form (a truncated Gaussian integral), leaving a density
//! of θ and ln σ only. The sampler moves in those four coordinates; a is drawn afterwards, exactly,
//! from its conditional N(d̄, σ²/N) truncated to the prior, d̄ = Σ n_b (ȳ_b − μ_b)/N.
//!
//! Priors: each scale uniform on its configured box [s(1 − ξ), s(1 + ξ)] (a hard box: the
//! density is zero outside, so a posterior pressing on a side is reported as such, not allowed to
//! leave it); ln a and ln σ uniform on their ranges (scale-invariant, Jeffreys-like for σ).
//!
//! The sampler sees each scale through the logit of its place in the box,
//! s = lo + (hi − lo)·σ(u), u ∈ ℝ, with the Jacobian σ(u)(1 − σ(u)) in the density (as Stan does
//! for bounded parameters): the box has no walls to bounce off, and a scale the data do not
//! inform is a smooth logistic bump that the stretch move crosses in a few steps.

use super::data::AnalysisBin;
use crate::uq::law::inverse_normal_cdf;

/// The model's ln-amplitude at each analysis bin.
pub trait Forward: Sync {
    /// Number of bins.
    fn n_bins(&self) -> usize;
    /// ln |X| (X in m) at every bin, into `out` (one per bin), for the scales (mesh stiffness,
    /// bearing stiffness, bearing damping), all > 0 [-].
    fn log_amplitudes(&self, scales: [f64; 3], out: &mut [f64]);
}

/// Bounds of the priors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Priors {
    /// Uniform boxes of the scales (mesh stiffness, bearing stiffness, bearing damping) [-].
    pub scales: [(f64, f64); 3],
    /// Log-uniform range of the excitation level, a factor on the configured load [-].
    pub excitation: (f64, f64),
    /// Log-uniform range of the relative noise σ [-].
    pub noise: (f64, f64),
}

impl Priors {
    /// Scale `k` at logit `u` of its place in its box [-].
    pub fn scale(&self, k: usize, u: f64) -> f64 {
        let (lo, hi) = self.scales[k];
        lo + (hi - lo) * logistic(u)
    }

    /// Checks that every range is finite, positive and increasing; names the first bad one.
    pub fn validate(&self) -> Result<(), String> {
        let names = ["mesh_stiffness", "bearing_stiffness", "bearing_damping"];
        let ranges = self
            .scales
            .iter()
            .zip(names)
            .map(|(r, n)| (*r, n))
            .chain([(self.excitation, "excitation"), (self.noise, "noise")]);
        for ((lo, hi), name) in ranges {
            if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && hi > lo) {
                return Err(format!(
                    "prior of {name}: [{lo}, {hi}] must be finite, > 0 and increasing"
                ));
            }
        }
        Ok(())
    }
}

/// Boxes of ±10 % on every scale, excitation 0.25–4, noise 0.001–0.5: for tests.
#[cfg(test)]
pub(crate) fn test_priors() -> Priors {
    Priors {
        scales: [(0.9, 1.1), (0.9, 1.1), (0.9, 1.1)],
        excitation: (0.25, 4.0),
        noise: (1e-3, 0.5),
    }
}

/// What the density computes beside its value: the conditional law of ln a.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Level {
    /// Conditional mean of ln a (before truncation) [-].
    pub mean: f64,
    /// Its standard deviation σ/√N [-].
    pub sd: f64,
}

/// The collapsed log posterior over x = (s_m, s_kb, s_cb, ln σ).
pub struct Target<'a, F: Forward + ?Sized> {
    bins: &'a [AnalysisBin],
    forward: &'a F,
    priors: Priors,
    n: f64,
    ss: f64,
    log_a: (f64, f64),
    log_sigma: (f64, f64),
}

/// Index of ln σ in the sampled coordinates.
pub const LOG_NOISE: usize = 3;

impl<'a, F: Forward + ?Sized> Target<'a, F> {
    /// The density of `bins` (non-empty) under `forward` (one ln-amplitude per bin).
    pub fn new(bins: &'a [AnalysisBin], forward: &'a F, priors: Priors) -> Self {
        assert_eq!(bins.len(), forward.n_bins(), "one model value per bin");
        Self {
            bins,
            forward,
            priors,
            n: bins.iter().map(|b| b.n).sum(),
            ss: bins.iter().map(|b| b.ss).sum(),
            log_a: (priors.excitation.0.ln(), priors.excitation.1.ln()),
            log_sigma: (priors.noise.0.ln(), priors.noise.1.ln()),
        }
    }

    /// Samples in the bins.
    pub fn samples(&self) -> f64 {
        self.n
    }

    /// The priors.
    pub fn priors(&self) -> &Priors {
        &self.priors
    }

    /// The scales at sampler coordinates `x` (logits of their places in the boxes).
    pub fn scales(&self, x: &[f64]) -> [f64; 3] {
        [0, 1, 2].map(|k| self.priors.scale(k, x[k]))
    }

    /// Sampler coordinates of scales `s` (each strictly inside its box) and noise `sigma`.
    pub fn coordinates(&self, s: [f64; 3], sigma: f64) -> Vec<f64> {
        let mut x: Vec<f64> = (0..3)
            .map(|k| {
                let (lo, hi) = self.priors.scales[k];
                let p = ((s[k] - lo) / (hi - lo)).clamp(1e-9, 1.0 - 1e-9);
                (p / (1.0 - p)).ln()
            })
            .collect();
        x.push(sigma.ln());
        x
    }

    /// d_b = ȳ_b − μ_b(θ) at every bin, for scales `s`.
    pub fn level_residuals(&self, s: [f64; 3]) -> Vec<f64> {
        let mut m = vec![0.0; self.bins.len()];
        self.forward.log_amplitudes(s, &mut m);
        self.bins.iter().zip(&m).map(|(b, m)| b.mean - m).collect()
    }

    /// The noise σ that maximizes the collapsed density at scales `s` (the level's truncation
    /// aside): √((SS + Σ n_b (d_b − d̄)²)/(N − 1)) [-].
    pub fn noise_optimum(&self, s: [f64; 3]) -> f64 {
        let d = self.level_residuals(s);
        let mean = d.iter().zip(self.bins).map(|(d, b)| d * b.n).sum::<f64>() / self.n;
        let q: f64 = d
            .iter()
            .zip(self.bins)
            .map(|(d, b)| b.n * (d - mean) * (d - mean))
            .sum();
        ((self.ss + q) / (self.n - 1.0).max(1.0)).sqrt()
    }

    /// ln p(u, ln σ | data) up to a constant (−∞ outside the noise prior) at sampler
    /// coordinates `x` = (logits of the three scales, ln σ), and the conditional law of ln a.
    pub fn log_density(&self, x: &[f64]) -> (f64, Level) {
        let log_sigma = x[LOG_NOISE];
        if x.iter().any(|v| !v.is_finite())
            || log_sigma < self.log_sigma.0
            || log_sigma > self.log_sigma.1
        {
            return (f64::NEG_INFINITY, Level::default());
        }
        let s = self.scales(x);
        // The logit's Jacobian: ln σ(u) + ln(1 − σ(u)) = −ln(1 + e^−u) − ln(1 + e^u).
        let jacobian: f64 = x[..3].iter().map(|&u| -softplus(-u) - softplus(u)).sum();
        // Shifted sums keep Σn(d − d̄)² free of cancellation (d ≈ ln 1e-6 ≈ −14).
        let mut shift = None;
        let (mut s1, mut s2) = (0.0, 0.0);
        let mut m = vec![0.0; self.bins.len()];
        self.forward.log_amplitudes(s, &mut m);
        for (bin, m) in self.bins.iter().zip(&m) {
            let d = bin.mean - m;
            if !d.is_finite() {
                return (f64::NEG_INFINITY, Level::default());
            }
            let c = *shift.get_or_insert(d);
            s1 += bin.n * (d - c);
            s2 += bin.n * (d - c) * (d - c);
        }
        let c = shift.unwrap_or(0.0);
        let mean = c + s1 / self.n;
        let q = (s2 - s1 * s1 / self.n).max(0.0);
        let sigma2 = (2.0 * log_sigma).exp();
        let sd = log_sigma.exp() / self.n.sqrt();
        let alpha = (self.log_a.0 - mean) / sd;
        let beta = (self.log_a.1 - mean) / sd;
        // ∫ exp(−N(d̄ − ln a)²/2σ²) d ln a over the prior = √(2π)·sd·[Φ(β) − Φ(α)]: the σ of sd
        // takes one power off the likelihood's σ^−N.
        let lp = -(self.n - 1.0) * log_sigma - (self.ss + q) / (2.0 * sigma2)
            + log_phi_diff(alpha, beta)
            + jacobian;
        (lp, Level { mean, sd })
    }

    /// A draw of ln a from its conditional law `level`, truncated to the prior; `u` in (0, 1).
    pub fn draw_log_level(&self, level: Level, u: f64) -> f64 {
        truncated_normal(level.mean, level.sd, self.log_a, u)
    }
}

/// 1/(1 + e^−u).
fn logistic(u: f64) -> f64 {
    1.0 / (1.0 + (-u).exp())
}

/// ln(1 + e^u), without overflow.
fn softplus(u: f64) -> f64 {
    if u > 30.0 {
        u
    } else {
        u.exp().ln_1p()
    }
}

/// ln Q(x) = ln P(Z > x) for a standard normal Z, accurate in the far upper tail.
fn log_q(x: f64) -> f64 {
    // erfc is accurate to its underflow near x = 38; the series is to ~1e-12 from x = 25 on.
    if x < 25.0 {
        (0.5 * libm::erfc(x / std::f64::consts::SQRT_2)).ln()
    } else {
        // Asymptotic series of the Mills ratio: Q(x) = φ(x)/x · (1 − 1/x² + 3/x⁴ − 15/x⁶ …).
        let x2 = x * x;
        -0.5 * x2 - x.ln() - 0.5 * (2.0 * std::f64::consts::PI).ln()
            + (1.0 - 1.0 / x2 + 3.0 / (x2 * x2) - 15.0 / (x2 * x2 * x2)).ln()
    }
}

/// ln(Φ(β) − Φ(α)) for α < β, stable in both tails.
pub fn log_phi_diff(alpha: f64, beta: f64) -> f64 {
    if alpha >= 0.0 {
        // Both in the upper tail: Q(α) − Q(β).
        let (la, lb) = (log_q(alpha), log_q(beta));
        la + (-(lb - la).exp()).ln_1p()
    } else if beta <= 0.0 {
        // Both in the lower tail: Φ(β) − Φ(α) = Q(−β) − Q(−α).
        let (la, lb) = (log_q(-beta), log_q(-alpha));
        la + (-(lb - la).exp()).ln_1p()
    } else {
        (1.0 - (0.5 * libm::erfc(beta / std::f64::consts::SQRT_2))
            - 0.5 * libm::erfc(-alpha / std::f64::consts::SQRT_2))
        .ln()
    }
}

/// The `u`-quantile of N(mean, sd²) truncated to [lo, hi].
fn truncated_normal(mean: f64, sd: f64, (lo, hi): (f64, f64), u: f64) -> f64 {
    let (alpha, beta) = ((lo - mean) / sd, (hi - mean) / sd);
    let q = |x: f64| 0.5 * libm::erfc(x / std::f64::consts::SQRT_2);
    let z = if alpha >= 0.0 {
        // Upper tail: work with Q to keep precision; Q⁻¹(p) = −Φ⁻¹(p).
        let (qa, qb) = (q(alpha), q(beta));
        let p = qa - u * (qa - qb);
        if p > 0.0 {
            -inverse_normal_cdf(p)
        } else {
            alpha
        }
    } else if beta <= 0.0 {
        let (pa, pb) = (q(-alpha), q(-beta));
        let p = pa + u * (pb - pa);
        if p > 0.0 {
            inverse_normal_cdf(p)
        } else {
            beta
        }
    } else {
        let (pa, pb) = (1.0 - q(alpha), 1.0 - q(beta));
        inverse_normal_cdf(pa + u * (pb - pa))
    };
    (mean + sd * z).clamp(lo, hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ln m = ln(1e-6) + 0.5·ln(s_kb) − 0.2·(speed/100)·ln(s_cb): a toy forward model.
    struct Toy(Vec<f64>);
    impl Toy {
        fn log_amplitude(&self, b: usize, s: [f64; 3]) -> f64 {
            (1e-6f64).ln() + 0.5 * s[1].ln() - 0.2 * (self.0[b] / 100.0) * s[2].ln()
        }
    }
    impl Forward for Toy {
        fn n_bins(&self) -> usize {
            self.0.len()
        }
        fn log_amplitudes(&self, s: [f64; 3], out: &mut [f64]) {
            for (b, o) in out.iter_mut().enumerate() {
                *o = self.log_amplitude(b, s);
            }
        }
    }

    fn priors() -> Priors {
        test_priors()
    }

    #[test]
    fn the_collapsed_density_equals_the_numerical_integral_over_the_level() {
        let speeds: Vec<f64> = (0..6).map(|i| 100.0 + 50.0 * i as f64).collect();
        let toy = Toy(speeds.clone());
        let s = [1.0, 1.03, 0.97];
        let bins: Vec<AnalysisBin> = speeds
            .iter()
            .enumerate()
            .map(|(b, &w)| AnalysisBin {
                speed: w,
                n: 10.0 + b as f64,
                mean: toy.log_amplitude(b, s) + 1.3f64.ln() + 0.01 * (b as f64 - 2.5),
                ss: 0.004 * (b + 1) as f64,
            })
            .collect();
        let t = Target::new(&bins, &toy, priors());
        let sigma: f64 = 0.03;
        let x = t.coordinates([1.0, 1.02, 0.99], sigma);
        let (lp, level) = t.log_density(&x);
        // Brute force: ∫ Π_i N(y_i | ln a + μ, σ²) · 1/(ln 4 − ln 0.25) d ln a, by the trapezoid rule,
        // compared up to the constant the collapsed form drops (−N/2 ln 2π + ½ ln 2π − ½ ln N
        // − ln(prior width)); differences between two x values must agree exactly.
        // The logit Jacobian: the density in u is the density in s times ds/du.
        let jac = |x: &[f64]| {
            let s = t.scales(x);
            (0..3)
                .map(|k| ((s[k] - 0.9) * (1.1 - s[k]) / 0.2).ln())
                .sum::<f64>()
        };
        let brute = |x: &[f64]| {
            let s = t.scales(x);
            let m: Vec<f64> = (0..bins.len()).map(|b| toy.log_amplitude(b, s)).collect();
            let sg = x[3].exp();
            let (lo, hi) = (0.25f64.ln(), 4.0f64.ln());
            let k = 200_000;
            let h = (hi - lo) / k as f64;
            let mut acc = 0.0;
            // Integrate exp(f − f_max) for stability.
            let f = |la: f64| {
                -bins
                    .iter()
                    .zip(&m)
                    .map(|(bn, mu)| bn.ss + bn.n * (bn.mean - la - mu).powi(2))
                    .sum::<f64>()
                    / (2.0 * sg * sg)
                    - t.samples() * sg.ln()
            };
            let fmax = (0..=k)
                .map(|i| f(lo + h * i as f64))
                .fold(f64::MIN, f64::max);
            for i in 0..=k {
                let w = if i == 0 || i == k { 0.5 } else { 1.0 };
                acc += w * (f(lo + h * i as f64) - fmax).exp();
            }
            fmax + (acc * h).ln()
        };
        let x2 = t.coordinates([1.05, 0.95, 1.08], 0.025);
        let (lp2, _) = t.log_density(&x2);
        let d_collapsed = lp2 - lp;
        let d_brute = brute(&x2) + jac(&x2) - brute(&x) - jac(&x);
        assert!(
            (d_collapsed - d_brute).abs() < 1e-6,
            "{d_collapsed} vs {d_brute}"
        );
        // The conditional mean of ln a is the n-weighted mean of the level residuals.
        let d = t.level_residuals(t.scales(&x));
        let want = d.iter().zip(&bins).map(|(d, b)| d * b.n).sum::<f64>() / t.samples();
        assert!((level.mean - want).abs() < 1e-12);
        assert!((level.sd - sigma / t.samples().sqrt()).abs() < 1e-15);
        // The coordinates round-trip; outside the noise prior: zero density.
        let back = t.scales(&x2);
        assert!((back[2] - 1.08).abs() < 1e-12, "{back:?}");
        assert_eq!(t.log_density(&[0.0, 0.0, 0.0, 1.0]).0, f64::NEG_INFINITY);
    }

    #[test]
    fn tails_are_stable_and_the_truncated_draw_has_the_right_quantiles() {
        // Φ(β) − Φ(α) deep in a tail: ln Q(30) ≈ −454.3 (by the series), no underflow to −∞.
        let v = log_phi_diff(30.0, 40.0);
        assert!(
            (v - log_q(30.0)).abs() < 1e-12 && v > -460.0 && v < -450.0,
            "{v}"
        );
        assert!((log_phi_diff(-40.0, -30.0) - v).abs() < 1e-12);
        // Whole line: ln 1 = 0.
        assert!(log_phi_diff(-40.0, 40.0).abs() < 1e-15);
        // Continuity of ln Q at the switch, and the exact value ln Q(3) = ln 1.349898e-3.
        assert!((log_q(25.0 - 1e-9) - log_q(25.0)).abs() < 1e-7);
        assert!((log_q(3.0) - 1.349_898_031_630_094_6e-3f64.ln()).abs() < 1e-12);
        // Median of N(0, 1) on [0, ∞) is Φ⁻¹(0.75) = 0.6745.
        let m = truncated_normal(0.0, 1.0, (0.0, 50.0), 0.5);
        assert!((m - 0.674_489_75).abs() < 1e-6, "{m}");
        // A law far outside the box piles at the near edge, never outside it.
        let e = truncated_normal(10.0, 0.1, (-1.0, 1.0), 0.5);
        assert!((0.99..=1.0).contains(&e), "{e}");
    }
}
