//! What the data say about each unknown by themselves, apart from the prior box
//! (docs/calibration.md §4).
//!
//! The posterior's own width cannot tell a parameter the data pin down from one the box squeezes:
//! over the paper's narrow run-up every scale acts as a level shift, and a posterior that wants a
//! level the box cannot reach piles against a side, narrow because the box is. Two numbers read
//! off the binned likelihood at the posterior median θ̂ (ln a at its optimum there) decide it:
//!
//! - **Identification** from the Fisher information. With J_bk = ∂μ_b/∂ln θ_k (the level's
//!   column all ones), I = Σ_b n_b J_b J_bᵀ / σ², and P the precisions of the priors matched to
//!   Gaussians (a uniform box of ln-width w has variance w²/12), the Laplace posterior variance
//!   of ln θ_k is [(I + P)⁻¹]_kk; its square root over the prior's is the information ratio.
//!   It is a property of the curvature, not of where the box cuts: a scale that only shifts the
//!   level shares that one direction with the excitation and keeps a ratio near 1.
//! - **Pressure on a side** from the score. The data's pull on ln θ_k at θ̂ is
//!   g_k = Σ_b n_b r_b J̃_bk / σ², r the residual and J̃ the column less its weighted mean (the
//!   level is at its optimum, so only the shape pulls); under a correct model it is N(0, Ĩ_kk)
//!   with Ĩ the information of the centred columns, and the standardized pull g_k/√Ĩ_kk is a
//!   z-score. A posterior that crowds a side of its box is said to press on it only when the
//!   data pull that way by more than [`PULL_LIMIT`]: a ridge of equally good values crossing the
//!   box crowds its corners without any pull.

use nalgebra::{Matrix4, Vector4};

use super::data::AnalysisBin;
use super::likelihood::{Forward, Priors};

/// The pull on a parameter, in its own standard deviations, beyond which a crowded side of its
/// box is reported as pressed on [-].
pub const PULL_LIMIT: f64 = 3.0;

/// Step of the central differences in ln θ [-].
const STEP: f64 = 1e-4;

/// What the data alone say about excitation, mesh stiffness, bearing stiffness and bearing
/// damping (in that order).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Information {
    /// Laplace posterior σ of ln θ_k over the prior's (1: the data add nothing) [-].
    pub ratio: [f64; 4],
    /// The data's standardized pull on ln θ_k at the posterior median (positive: upward) [-].
    pub pull: [f64; 4],
}

/// The information at the median `level` (excitation) and `scales` of the posterior, with the
/// likelihood's noise `sigma` (relative) [-].
pub fn information<F: Forward + ?Sized>(
    bins: &[AnalysisBin],
    forward: &F,
    priors: &Priors,
    level: f64,
    scales: [f64; 3],
    sigma: f64,
) -> Information {
    let nb = bins.len();
    let mut base = vec![0.0; nb];
    forward.log_amplitudes(scales, &mut base);
    // Columns of the Jacobian in ln θ: the level's is 1, each scale's by central differences.
    let mut jac = vec![[1.0; 4]; nb];
    let (mut up, mut down) = (vec![0.0; nb], vec![0.0; nb]);
    for k in 0..3 {
        let mut s = scales;
        s[k] = scales[k] * STEP.exp();
        forward.log_amplitudes(s, &mut up);
        s[k] = scales[k] * (-STEP).exp();
        forward.log_amplitudes(s, &mut down);
        for b in 0..nb {
            jac[b][k + 1] = (up[b] - down[b]) / (2.0 * STEP);
        }
    }
    let n: f64 = bins.iter().map(|b| b.n).sum();
    let w = 1.0 / (sigma * sigma);
    let mut info = Matrix4::<f64>::zeros();
    let mut centred = Matrix4::<f64>::zeros();
    let mut score = Vector4::<f64>::zeros();
    let mean_j: Vec<f64> = (0..4)
        .map(|k| bins.iter().zip(&jac).map(|(b, j)| b.n * j[k]).sum::<f64>() / n)
        .collect();
    for (b, (j, m)) in bins.iter().zip(jac.iter().zip(&base)) {
        let r = b.mean - level.ln() - m;
        let jc: Vector4<f64> = Vector4::from_fn(|k, _| j[k] - mean_j[k]);
        let jv = Vector4::from_row_slice(j);
        info += b.n * w * jv * jv.transpose();
        centred += b.n * w * jc * jc.transpose();
        score += b.n * w * r * jc;
    }
    let widths = [
        (priors.excitation.1 / priors.excitation.0).ln(),
        (priors.scales[0].1 / priors.scales[0].0).ln(),
        (priors.scales[1].1 / priors.scales[1].0).ln(),
        (priors.scales[2].1 / priors.scales[2].0).ln(),
    ];
    let prior_var = widths.map(|w| w * w / 12.0);
    let precision = Matrix4::from_diagonal(&Vector4::from_row_slice(&prior_var.map(|v| 1.0 / v)));
    let post = (info + precision).try_inverse();
    let ratio =
        std::array::from_fn(|k| post.map_or(f64::NAN, |p| (p[(k, k)] / prior_var[k]).sqrt()));
    let pull = std::array::from_fn(|k| {
        let i = centred[(k, k)];
        if i > 0.0 {
            score[k] / i.sqrt()
        } else {
            0.0
        }
    });
    Information { ratio, pull }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// μ_b = Σ_k c_bk ln s_k: a linear model, where the Laplace law is exact.
    struct Linear(Vec<[f64; 3]>);

    impl Forward for Linear {
        fn n_bins(&self) -> usize {
            self.0.len()
        }
        fn log_amplitudes(&self, s: [f64; 3], out: &mut [f64]) {
            for (o, c) in out.iter_mut().zip(&self.0) {
                *o = (0..3).map(|k| c[k] * s[k].ln()).sum();
            }
        }
    }

    fn priors() -> Priors {
        Priors {
            scales: [(0.9, 1.1); 3],
            excitation: (0.25, 4.0),
            noise: (1e-3, 0.5),
        }
    }

    fn bins(f: &Linear, truth: [f64; 3], n: f64) -> Vec<AnalysisBin> {
        let mut m = vec![0.0; f.0.len()];
        f.log_amplitudes(truth, &mut m);
        m.iter()
            .enumerate()
            .map(|(i, &m)| AnalysisBin {
                speed: i as f64,
                n,
                mean: m,
                ss: 0.0,
            })
            .collect()
    }

    #[test]
    fn a_level_shift_is_not_identified_and_a_shape_is() {
        // Scale 0 moves every bin alike (a level shift); scale 1 tilts the bins; scale 2 is
        // absent. 10 bins of 100 samples at 2 % noise.
        let f = Linear(
            (0..10)
                .map(|i| [0.5, (i as f64 - 4.5) / 4.5, 0.0])
                .collect(),
        );
        let b = bins(&f, [1.0; 3], 100.0);
        let i = information(&b, &f, &priors(), 1.0, [1.0; 3], 0.02);
        // The level (excitation) is pinned, to the spread the level-like scale leaves it.
        assert!(i.ratio[0] < 0.1, "{:?}", i.ratio);
        assert!(i.ratio[1] > 0.95, "a level shift: {:?}", i.ratio);
        assert!(i.ratio[2] < 0.05, "a shape: {:?}", i.ratio);
        assert!((i.ratio[3] - 1.0).abs() < 1e-9, "absent: {:?}", i.ratio);
        // The closed form of the tilt's variance: σ² / Σ n (J − J̄)², against the prior's.
        let sxx: f64 = (0..10)
            .map(|k| 100.0 * ((k as f64 - 4.5) / 4.5).powi(2))
            .sum();
        let v = 1.0 / (sxx / 0.0004 + 12.0 / (1.1f64 / 0.9).ln().powi(2));
        let want = (v / ((1.1f64 / 0.9).ln().powi(2) / 12.0)).sqrt();
        assert!(
            (i.ratio[2] / want - 1.0).abs() < 0.02,
            "{} {want}",
            i.ratio[2]
        );
        // At the truth nothing pulls.
        assert!(i.pull.iter().all(|p| p.abs() < 1e-6), "{:?}", i.pull);
    }

    #[test]
    fn data_that_want_a_value_outside_the_box_pull_towards_it() {
        let f = Linear(
            (0..10)
                .map(|i| [0.0, (i as f64 - 4.5) / 4.5, 0.0])
                .collect(),
        );
        // The truth has scale 1 at 0.7; the posterior's median sits at the side, 0.9.
        let b = bins(&f, [1.0, 0.7, 1.0], 100.0);
        let i = information(&b, &f, &priors(), 1.0, [1.0, 0.9, 1.0], 0.02);
        assert!(i.pull[2] < -PULL_LIMIT, "{:?}", i.pull);
        // The score of a scale the data do not see stays 0.
        assert_eq!(i.pull[1], 0.0);
    }
}
