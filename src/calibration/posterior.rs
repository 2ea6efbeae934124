//! The posterior as draws, and what an engineer reads off it: per unknown the mean, spread and
//! 5/50/95 % points, how much narrower than the prior it is (what the data identified), whether
//! it presses against a side of its prior box, and the correlations between unknowns.

use serde::{Deserialize, Serialize};

use super::likelihood::Priors;
use crate::uq::stats::quantile_sorted;

/// The unknowns of the calibration, in the order of a [`Draw`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Unknown {
    /// Factor on the configured load (transmission error or unbalance) [-].
    Excitation,
    /// Factor on the configured mesh stiffness [-].
    MeshStiffness,
    /// Factor on every configured bearing stiffness coefficient [-].
    BearingStiffness,
    /// Factor on every configured bearing damping coefficient [-].
    BearingDamping,
    /// Relative measurement noise σ (of ln amplitude) [-].
    Noise,
}

impl Unknown {
    /// Every unknown, in draw order.
    pub const ALL: [Unknown; 5] = [
        Unknown::Excitation,
        Unknown::MeshStiffness,
        Unknown::BearingStiffness,
        Unknown::BearingDamping,
        Unknown::Noise,
    ];

    /// Snake-case name, as in the node's parameters and `summary.json`.
    pub fn name(self) -> &'static str {
        match self {
            Unknown::Excitation => "excitation",
            Unknown::MeshStiffness => "mesh_stiffness",
            Unknown::BearingStiffness => "bearing_stiffness",
            Unknown::BearingDamping => "bearing_damping",
            Unknown::Noise => "noise",
        }
    }

    /// Index in a [`Draw`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// The prior of this unknown: uniform on a box, or log-uniform on a range.
    pub fn prior(self, p: &Priors) -> Prior {
        match self {
            Unknown::Excitation => Prior::LogUniform(p.excitation.0, p.excitation.1),
            Unknown::MeshStiffness => Prior::Uniform(p.scales[0].0, p.scales[0].1),
            Unknown::BearingStiffness => Prior::Uniform(p.scales[1].0, p.scales[1].1),
            Unknown::BearingDamping => Prior::Uniform(p.scales[2].0, p.scales[2].1),
            Unknown::Noise => Prior::LogUniform(p.noise.0, p.noise.1),
        }
    }
}

/// A prior law on a bounded range.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Prior {
    /// Uniform on [lo, hi].
    Uniform(f64, f64),
    /// ln of the value uniform on [ln lo, ln hi].
    LogUniform(f64, f64),
}

impl Prior {
    /// The `p`-quantile.
    pub fn quantile(self, p: f64) -> f64 {
        match self {
            Prior::Uniform(lo, hi) => lo + p * (hi - lo),
            Prior::LogUniform(lo, hi) => (lo.ln() + p * (hi.ln() - lo.ln())).exp(),
        }
    }

    /// The support.
    pub fn range(self) -> (f64, f64) {
        match self {
            Prior::Uniform(lo, hi) | Prior::LogUniform(lo, hi) => (lo, hi),
        }
    }
}

fn nan() -> f64 {
    f64::NAN
}

/// The label of a ratio of posterior to prior widths.
pub fn identification_of(ratio: f64) -> Identification {
    if ratio < 0.5 {
        Identification::Identified
    } else if ratio < 0.9 {
        Identification::Partly
    } else {
        Identification::NotIdentified
    }
}

/// One posterior draw: excitation, mesh stiffness, bearing stiffness, bearing damping, noise.
pub type Draw = [f64; 5];

/// How much the data told about an unknown, from the ratio of its 90 % widths.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Identification {
    /// Posterior under half as wide as the prior.
    Identified,
    /// Narrower than the prior, but not by half.
    Partly,
    /// The posterior is (almost) the prior: the data do not inform this unknown.
    NotIdentified,
}

/// Which side of its box a posterior presses against.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Edge {
    Lower,
    Upper,
}

/// What the posterior says about one unknown.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct UnknownSummary {
    pub unknown: Unknown,
    pub mean: f64,
    pub std: f64,
    pub q05: f64,
    pub q50: f64,
    pub q95: f64,
    pub prior: Prior,
    /// (q95 − q05) of the posterior over that of the prior [-].
    pub width_ratio: f64,
    /// What the data say by themselves: the Laplace posterior σ over the prior's (see
    /// [`super::information`]; for the noise, the width ratio; NaN in files written before it)
    /// [-].
    #[serde(default = "nan")]
    pub information_ratio: f64,
    /// The data's standardized pull at the posterior median, positive upward (0 for the noise)
    /// [-].
    #[serde(default)]
    pub pull: f64,
    /// From the information ratio (the noise: from the width ratio), not from the box.
    pub identification: Identification,
    /// The posterior crowds a side of the prior box (over twice the mass a uniform law has in
    /// the outer 5 % there) and the data pull that way by over
    /// [`super::information::PULL_LIMIT`] σ.
    pub edge: Option<Edge>,
    /// Split R̂ of the chains of this unknown (1 = converged) [-].
    pub rhat: f64,
    /// Effective sample size of the chains [-].
    pub ess: f64,
}

/// Summaries of every unknown and the correlation matrix of the draws.
pub fn summarize(
    draws: &[Draw],
    priors: &Priors,
    rhat: &[f64; 5],
    ess: &[f64; 5],
) -> (Vec<UnknownSummary>, [[f64; 5]; 5]) {
    let n = draws.len() as f64;
    let mut means = [0.0; 5];
    for d in draws {
        for k in 0..5 {
            means[k] += d[k] / n;
        }
    }
    let mut cov = [[0.0; 5]; 5];
    for d in draws {
        for i in 0..5 {
            for j in 0..5 {
                cov[i][j] += (d[i] - means[i]) * (d[j] - means[j]) / (n - 1.0).max(1.0);
            }
        }
    }
    let mut corr = [[0.0; 5]; 5];
    for i in 0..5 {
        for j in 0..5 {
            let s = (cov[i][i] * cov[j][j]).sqrt();
            corr[i][j] = if s > 0.0 {
                cov[i][j] / s
            } else {
                f64::from(u8::from(i == j))
            };
        }
    }
    let summaries = Unknown::ALL
        .iter()
        .map(|&u| {
            let k = u.index();
            let mut col: Vec<f64> = draws.iter().map(|d| d[k]).collect();
            col.sort_by(f64::total_cmp);
            let prior = u.prior(priors);
            let (q05, q50, q95) = (
                quantile_sorted(&col, 0.05),
                quantile_sorted(&col, 0.5),
                quantile_sorted(&col, 0.95),
            );
            let width_ratio = (q95 - q05) / (prior.quantile(0.95) - prior.quantile(0.05));
            let identification = identification_of(width_ratio);
            let (lo5, hi5) = (prior.quantile(0.05), prior.quantile(0.95));
            let below = col.iter().filter(|&&v| v <= lo5).count() as f64 / n;
            let above = col.iter().filter(|&&v| v >= hi5).count() as f64 / n;
            let edge = if below > 0.10 && below >= above {
                Some(Edge::Lower)
            } else if above > 0.10 {
                Some(Edge::Upper)
            } else {
                None
            };
            UnknownSummary {
                unknown: u,
                mean: means[k],
                std: cov[k][k].sqrt(),
                q05,
                q50,
                q95,
                prior,
                width_ratio,
                information_ratio: width_ratio,
                pull: 0.0,
                identification,
                edge,
                rhat: rhat[k],
                ess: ess[k],
            }
        })
        .collect();
    (summaries, corr)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn priors() -> Priors {
        crate::calibration::likelihood::test_priors()
    }

    #[test]
    fn identification_edges_and_correlations_of_hand_made_draws() {
        // Excitation: a narrow law at 1.3; mesh stiffness: the prior itself (uniform on the box);
        // bearing stiffness piled at the top of its box; damping perfectly anti-correlated with
        // the excitation.
        let n = 10_000;
        let draws: Vec<Draw> = (0..n)
            .map(|i| {
                let u = (i as f64 + 0.5) / n as f64;
                let e = 1.3 + 0.01 * (u - 0.5);
                [e, 0.9 + 0.2 * u, 1.1 - 0.01 * u, 2.0 - e, 0.02]
            })
            .collect();
        let (s, corr) = summarize(&draws, &priors(), &[1.0; 5], &[1000.0; 5]);
        assert_eq!(s[0].identification, Identification::Identified);
        assert!((s[0].q50 - 1.3).abs() < 1e-6);
        assert_eq!(s[1].identification, Identification::NotIdentified);
        assert!(
            (s[1].width_ratio - 1.0).abs() < 1e-3,
            "{}",
            s[1].width_ratio
        );
        assert_eq!(s[1].edge, None);
        assert_eq!(s[2].edge, Some(Edge::Upper));
        assert!((corr[0][3] + 1.0).abs() < 1e-9);
        assert!((corr[0][0] - 1.0).abs() < 1e-12);
        // Log-uniform prior quantiles: the 50 % point of [0.25, 4] is 1.
        assert!((Prior::LogUniform(0.25, 4.0).quantile(0.5) - 1.0).abs() < 1e-12);
    }
}
