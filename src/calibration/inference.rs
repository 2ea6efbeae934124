//! The posterior by MCMC: start, sample, diagnose, draw the excitation level, summarize, and
//! judge the fit against the noise.

use rand::Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::data::AnalysisBin;
use super::ensemble::{sample_with, Chain, EnsembleOptions};
use super::information::{information, PULL_LIMIT};
use super::likelihood::{Forward, Level, Priors, Target, LOG_NOISE};
use super::posterior::{
    identification_of, summarize, Draw, Edge, Identification, Unknown, UnknownSummary,
};
use super::rotor::ForwardKind;
use super::CalibrationError;
use crate::uq::design::open_unit;

/// How the posterior is sampled and what is kept.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InferenceOptions {
    /// The ensemble sampler.
    pub sampler: EnsembleOptions,
    /// Posterior draws kept (thinned evenly from the chains).
    pub draws: usize,
}

/// How the model fits the data, against a noise level estimated without the model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Fit {
    /// Noise from successive differences of the residuals, model-free (relative) [-].
    pub noise_reference: f64,
    /// Posterior median of the noise σ of the likelihood, which absorbs any misfit [-].
    pub noise_posterior: f64,
    /// noise_posterior / noise_reference: ≈ 1 when the model describes the plant; above the
    /// limit, the plant shows behaviour the model cannot produce (or a fault) [-].
    pub misfit: f64,
    /// The part of the residual the noise does not explain, √max(0, σ_post² − σ_ref²) (relative);
    /// the model's own error, added to the calibrated band [-].
    pub discrepancy: f64,
    /// The forward model the posterior was sampled with.
    pub forward: ForwardKind,
    /// Largest difference of ln |X| between the PCE forward model and the exact one at the
    /// posterior draws (0 for the exact model; if the PCE's exceeded the tolerance, the exact
    /// model was used and this is the PCE's error that sent it back) [-].
    pub surrogate_error: f64,
    /// Bin by bin: mean speed [rad/s], samples, mean residual at the posterior median (relative),
    /// and that residual in units of its noise standard error σ/√n [-].
    pub bins: Vec<BinFit>,
    /// Σ of the squared standardized bin residuals: χ² with `bin_dof` degrees of freedom when
    /// the model describes the plant and the noise is white [-] (NaN in files written before it).
    #[serde(default = "nan")]
    pub bin_chi2: f64,
    /// Its degrees of freedom: the bins less the parameters the data identified [-].
    #[serde(default = "nan")]
    pub bin_dof: f64,
}

fn nan() -> f64 {
    f64::NAN
}

pub use crate::uq::law::chi2_quantile;

/// The fit at one analysis bin.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BinFit {
    /// [rad/s]
    pub speed: f64,
    pub samples: f64,
    /// Measured mean ln-amplitude minus the posterior-median model's [-].
    pub residual: f64,
    /// residual / (σ_ref/√n) [-].
    pub standardized: f64,
}

/// How the sampler did.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SamplerReport {
    pub walkers: usize,
    pub steps: usize,
    pub burn_in: usize,
    /// Accepted fraction of the proposals [-].
    pub acceptance: f64,
    /// Largest split R̂ over the unknowns [-].
    pub max_rhat: f64,
    /// Smallest effective sample size over the unknowns [-].
    pub min_ess: f64,
    /// Log-density evaluations (each one low-rank solve per bin).
    pub evaluations: u64,
}

/// What the data identify, in words an engineer acts on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Regime {
    /// Only the level: every scale acts as a level shift over the recorded speeds and stays near
    /// its prior, strongly correlated with the excitation.
    LevelOnly,
    /// The level and some of the scales.
    LevelAndShape,
    /// Not even the level (the data are too few or too noisy).
    Nothing,
}

/// The posterior and everything read off it.
#[derive(Debug, Clone)]
pub struct Inference {
    /// The kept chains (for traces), with the conditional law of ln a at each state.
    pub chain: Chain<Level>,
    /// Thinned draws of (excitation, mesh stiffness, bearing stiffness, bearing damping, noise).
    pub draws: Vec<Draw>,
    pub summary: Vec<UnknownSummary>,
    pub correlations: [[f64; 5]; 5],
    pub fit: Fit,
    pub sampler: SamplerReport,
    pub regime: Regime,
    pub priors: Priors,
}

/// Longest walker series the diagnostics see: the `mcmc` crate's autocovariances are O(n²).
const DIAGNOSTIC_LENGTH: usize = 400;

/// Split R̂ and ESS of one coordinate over the walkers (NaN where undefined, e.g. a constant).
/// Long series are thinned evenly to [`DIAGNOSTIC_LENGTH`] first; thinning never raises the
/// ESS, so the reported one is a conservative estimate of the whole chain's.
fn diagnostics(series: &[Vec<f64>]) -> (f64, f64) {
    let stride = series
        .first()
        .map_or(1, |s| s.len().div_ceil(DIAGNOSTIC_LENGTH))
        .max(1);
    let series: Vec<Vec<f64>> = series
        .iter()
        .map(|s| s.iter().step_by(stride).copied().collect())
        .collect();
    let rhat = mcmc::rhat::split_potential_scale_reduction_factor(&series).unwrap_or(f64::NAN);
    let ess = mcmc::ess::compute_split_effective_sample_size(&series).unwrap_or(f64::NAN);
    (rhat, ess)
}

/// Start positions: the best `walkers` of 16 × `walkers` Latin-hypercube points of the scale
/// boxes, each with ln σ at its conditional optimum (jittered by its posterior spread).
fn start<F: Forward + ?Sized>(
    target: &Target<'_, F>,
    walkers: usize,
    rng: &mut (impl Rng + ?Sized),
) -> Vec<Vec<f64>> {
    let m = 16 * walkers;
    let p = target.priors();
    let mut cols: Vec<Vec<f64>> = Vec::new();
    for &(lo, hi) in &p.scales {
        let mut strata: Vec<usize> = (0..m).collect();
        for i in (1..m).rev() {
            strata.swap(i, (open_unit(rng) * (i + 1) as f64) as usize % (i + 1));
        }
        cols.push(
            strata
                .iter()
                .map(|&k| lo + (hi - lo) * (k as f64 + open_unit(rng)) / m as f64)
                .collect(),
        );
    }
    let jitter: Vec<f64> = (0..m).map(|_| open_unit(rng) - 0.5).collect();
    let n = target.samples();
    let (ln_lo, ln_hi) = (p.noise.0.ln(), p.noise.1.ln());
    let mut cand: Vec<(f64, Vec<f64>)> = (0..m)
        .into_par_iter()
        .map(|i| {
            let s = [cols[0][i], cols[1][i], cols[2][i]];
            let ln_sigma = target.noise_optimum(s).ln() + jitter[i] / n.sqrt();
            let x = target.coordinates(s, ln_sigma.clamp(ln_lo, ln_hi).exp());
            (target.log_density(&x).0, x)
        })
        .collect();
    cand.retain(|c| c.0.is_finite());
    cand.sort_by(|a, b| b.0.total_cmp(&a.0));
    cand.into_iter().take(walkers).map(|c| c.1).collect()
}

/// Labels the excitation and the scales by what the data say of them at the posterior median
/// (docs/calibration.md §4), not by how narrow the box leaves them; a crowded side counts as
/// pressed on only where the data pull that way.
fn judge_by_information<F: Forward + ?Sized>(
    summary: &mut [UnknownSummary],
    bins: &[AnalysisBin],
    forward: &F,
    priors: &Priors,
) {
    let med = |u: Unknown| summary[u.index()].q50;
    let info = information(
        bins,
        forward,
        priors,
        med(Unknown::Excitation),
        [
            med(Unknown::MeshStiffness),
            med(Unknown::BearingStiffness),
            med(Unknown::BearingDamping),
        ],
        med(Unknown::Noise),
    );
    for (k, s) in summary.iter_mut().take(4).enumerate() {
        s.pull = info.pull[k];
        if info.ratio[k].is_finite() {
            s.information_ratio = info.ratio[k];
            s.identification = identification_of(info.ratio[k]);
        }
        s.edge = match s.edge {
            Some(Edge::Lower) if s.pull < -PULL_LIMIT => Some(Edge::Lower),
            Some(Edge::Upper) if s.pull > PULL_LIMIT => Some(Edge::Upper),
            _ => None,
        };
    }
}

/// Samples the posterior of `bins` under `forward` and `priors`.
pub fn infer<F: Forward + ?Sized>(
    bins: &[AnalysisBin],
    forward: &F,
    priors: Priors,
    noise_reference: f64,
    opts: &InferenceOptions,
    rng: &mut (impl Rng + ?Sized),
) -> Result<Inference, CalibrationError> {
    priors.validate().map_err(CalibrationError::Settings)?;
    if bins.len() < 2 {
        return Err(CalibrationError::Settings(format!(
            "{} analysis bins: the likelihood needs at least 2",
            bins.len()
        )));
    }
    if opts.draws < 10 {
        return Err(CalibrationError::Settings(format!(
            "draws = {}: keep at least 10",
            opts.draws
        )));
    }
    let target = Target::new(bins, forward, priors);
    let walkers = opts.sampler.walkers;
    let x0 = start(&target, walkers, rng);
    if x0.len() < walkers {
        return Err(CalibrationError::NoSupport {
            found: x0.len(),
            walkers,
        });
    }
    let chain = sample_with(|x| target.log_density(x), &x0, &opts.sampler, rng)?;

    // Diagnostics per unknown: E[ln a | state] for the excitation, the coordinates otherwise.
    let level_series: Vec<Vec<f64>> = (0..chain.walkers)
        .map(|w| (0..chain.steps).map(|s| chain.aux(s, w).mean).collect())
        .collect();
    let mut rhat = [f64::NAN; 5];
    let mut ess = [f64::NAN; 5];
    let per_unknown: Vec<(f64, f64)> = (0..5)
        .into_par_iter()
        .map(|k| {
            if k == 0 {
                return diagnostics(&level_series);
            }
            let c = k - 1;
            let series: Vec<Vec<f64>> = (0..chain.walkers)
                .map(|w| {
                    (0..chain.steps)
                        .map(|s| {
                            let x = chain.position(s, w);
                            if c < 3 {
                                target.scales(x)[c]
                            } else {
                                x[LOG_NOISE]
                            }
                        })
                        .collect()
                })
                .collect();
            diagnostics(&series)
        })
        .collect();
    for (k, (r, e)) in per_unknown.into_iter().enumerate() {
        rhat[k] = r;
        ess[k] = e;
    }

    // Thinned draws, each with ln a from its exact conditional law.
    let total = chain.steps * chain.walkers;
    let keep = opts.draws.min(total);
    let draws: Vec<Draw> = (0..keep)
        .map(|i| {
            let k = ((i as f64 + 0.5) * total as f64 / keep as f64) as usize;
            let (s, w) = (k / chain.walkers, k % chain.walkers);
            let x = chain.position(s, w);
            let la = target.draw_log_level(chain.aux(s, w), open_unit(rng));
            let sc = target.scales(x);
            [la.exp(), sc[0], sc[1], sc[2], x[LOG_NOISE].exp()]
        })
        .collect();
    let (mut summary, correlations) = summarize(&draws, &priors, &rhat, &ess);
    judge_by_information(&mut summary, bins, forward, &priors);

    // The fit at the posterior median of the scales, with the median level for them.
    let med = |u: Unknown| summary[u.index()].q50;
    let s_med = [
        med(Unknown::MeshStiffness),
        med(Unknown::BearingStiffness),
        med(Unknown::BearingDamping),
    ];
    let d = target.level_residuals(s_med);
    let level = d.iter().zip(bins).map(|(d, b)| d * b.n).sum::<f64>() / target.samples();
    let noise_posterior = med(Unknown::Noise);
    let reference = if noise_reference.is_finite() && noise_reference > 0.0 {
        noise_reference
    } else {
        noise_posterior
    };
    let bin_fits: Vec<BinFit> = bins
        .iter()
        .zip(&d)
        .map(|(b, d)| BinFit {
            speed: b.speed,
            samples: b.n,
            residual: d - level,
            standardized: (d - level) / (reference / b.n.sqrt()),
        })
        .collect();
    // The level is fitted; each scale the data identified takes one more degree of freedom.
    let fitted = 1 + summary[1..4]
        .iter()
        .filter(|s| s.identification == Identification::Identified)
        .count();
    let fit = Fit {
        noise_reference: reference,
        noise_posterior,
        misfit: noise_posterior / reference,
        discrepancy: (noise_posterior.powi(2) - reference.powi(2))
            .max(0.0)
            .sqrt(),
        forward: ForwardKind::Exact,
        surrogate_error: 0.0,
        bin_chi2: bin_fits.iter().map(|b| b.standardized.powi(2)).sum(),
        bin_dof: bin_fits.len() as f64 - fitted as f64,
        bins: bin_fits,
    };
    let scales_identified = summary[1..4]
        .iter()
        .any(|s| s.identification == Identification::Identified);
    let level_identified = summary[0].identification == Identification::Identified;
    let regime = match (level_identified, scales_identified) {
        (_, true) => Regime::LevelAndShape,
        (true, false) => Regime::LevelOnly,
        (false, false) => Regime::Nothing,
    };
    let finite_max = |v: &[f64; 5]| {
        v.iter()
            .copied()
            .filter(|x| x.is_finite())
            .fold(1.0, f64::max)
    };
    let finite_min = |v: &[f64; 5]| {
        v.iter()
            .copied()
            .filter(|x| x.is_finite())
            .fold(f64::INFINITY, f64::min)
    };
    let sampler = SamplerReport {
        walkers,
        steps: opts.sampler.steps,
        burn_in: opts.sampler.burn_in,
        acceptance: chain.acceptance(),
        max_rhat: finite_max(&rhat),
        min_ess: finite_min(&ess),
        evaluations: chain.proposed + 17 * walkers as u64,
    };
    Ok(Inference {
        chain,
        draws,
        summary,
        correlations,
        fit,
        sampler,
        regime,
        priors,
    })
}

/// When a calibration is applied.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Acceptance {
    /// Largest accepted misfit (posterior noise over model-free noise) [-].
    pub max_misfit: f64,
    /// Largest accepted split R̂ [-].
    pub max_rhat: f64,
    /// Smallest accepted effective sample size.
    pub min_ess: f64,
    /// Level of the per-bin χ² test [-].
    pub bin_test_level: f64,
}

/// Why a calibration is not applied.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Refusal {
    #[error("misfit {misfit:.2} > {limit}: the residual (σ = {posterior:.2} %) is far above the measurement noise ({reference:.2} %) — the plant shows behaviour the model cannot describe, or a fault is already present")]
    Misfit {
        misfit: f64,
        limit: f64,
        posterior: f64,
        reference: f64,
    },
    #[error("the binned residuals are not noise: χ² {chi2:.1} over {dof:.0} bins' degrees of freedom > {limit:.1} (the {level} quantile) — the plant's response has a shape the model cannot produce (a model-form error: a bearing elsewhere, other cross-coupling), or a fault is already present")]
    BinMisfit {
        chi2: f64,
        dof: f64,
        limit: f64,
        level: f64,
    },
    #[error("not converged: split R̂ of {unknown} = {rhat:.3} > {limit} (run longer: more steps)")]
    NotConverged {
        unknown: &'static str,
        rhat: f64,
        limit: f64,
    },
    #[error("too few effective samples: ESS of {unknown} = {ess:.0} < {limit}")]
    FewEffective {
        unknown: &'static str,
        ess: f64,
        limit: f64,
    },
}

impl Inference {
    /// The chains of `unknown` in its own units, for the first `walkers` walkers (the excitation
    /// as the conditional mean of ln a, the noise as ln σ).
    pub fn trace(&self, unknown: Unknown, walkers: usize) -> Vec<Vec<f64>> {
        let c = &self.chain;
        (0..c.walkers.min(walkers))
            .map(|w| {
                (0..c.steps)
                    .map(|s| match unknown {
                        Unknown::Excitation => c.aux(s, w).mean,
                        Unknown::Noise => c.at(s, w, LOG_NOISE),
                        other => {
                            let k = other.index() - 1;
                            self.priors.scale(k, c.at(s, w, k))
                        }
                    })
                    .collect()
            })
            .collect()
    }

    /// Every reason not to apply this calibration (empty: apply it).
    pub fn refusals(&self, a: &Acceptance) -> Vec<Refusal> {
        let mut out = Vec::new();
        if !self.fit.misfit.is_finite() || self.fit.misfit > a.max_misfit {
            out.push(Refusal::Misfit {
                misfit: self.fit.misfit,
                limit: a.max_misfit,
                posterior: 100.0 * self.fit.noise_posterior,
                reference: 100.0 * self.fit.noise_reference,
            });
        }
        let (chi2, dof) = (self.fit.bin_chi2, self.fit.bin_dof);
        if dof >= 1.0 {
            let limit = chi2_quantile(dof, a.bin_test_level);
            if chi2.is_nan() || chi2 > limit {
                out.push(Refusal::BinMisfit {
                    chi2,
                    dof,
                    limit,
                    level: a.bin_test_level,
                });
            }
        }
        for s in &self.summary {
            if s.rhat.is_finite() && s.rhat > a.max_rhat {
                out.push(Refusal::NotConverged {
                    unknown: s.unknown.name(),
                    rhat: s.rhat,
                    limit: a.max_rhat,
                });
            }
            if s.ess.is_finite() && s.ess < a.min_ess {
                out.push(Refusal::FewEffective {
                    unknown: s.unknown.name(),
                    ess: s.ess,
                    limit: a.min_ess,
                });
            }
        }
        out
    }
}
