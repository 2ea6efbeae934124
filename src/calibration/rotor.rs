//! The calibration of the configured rotor: data check, exact forward model at the analysis
//! bins, posterior, the stored result, and the calibrated band over the surrogate's speed grid.

use rand::rngs::StdRng;
use rand::SeedableRng;

use super::band::{predictive_table, PredictiveOptions, PredictiveTable};
use super::data::{AnalysisBin, Requirements, SpeedBins};
use super::ensemble::EnsembleOptions;
use super::forward::{surrogate_error, PceForward, RotorForward};
use super::inference::{infer, Acceptance, Inference, InferenceOptions, Refusal};
use super::likelihood::{Forward, Priors};
use super::stored::{StoredCalibration, FORMAT};
use super::CalibrationError;
use crate::config::calibration::CalibrationConfig;
pub use crate::config::calibration::ForwardKind;
use crate::surrogate::grid::linspace;
use crate::surrogate::{ParameterInterval, RotorBandBuilder};
use crate::units;

/// Largest accepted surrogate error, as a fraction of the model-free noise [-].
pub const SURROGATE_TOLERANCE: f64 = 0.05;

/// Every setting of a calibration (SI units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CalibrationOptions {
    /// What the data must cover.
    pub requirements: Requirements,
    /// Width of the fine speed bins [rad/s].
    pub bin_width: f64,
    /// A measurement pairs with the latest speed sample at most this old [s].
    pub pair_max_age: f64,
    /// A longer silence between measurements makes a recording unusable [s].
    pub max_gap: f64,
    /// Most analysis bins of the likelihood (each one low-rank solve per evaluation).
    pub max_bins: usize,
    /// Log-uniform prior range of the excitation factor [-].
    pub excitation_prior: (f64, f64),
    /// Log-uniform prior range of the relative noise [-].
    pub noise_prior: (f64, f64),
    /// The sampler and the draws kept.
    pub inference: InferenceOptions,
    /// The forward model of the likelihood.
    pub forward: ForwardKind,
    /// Seed of the sampler and of the level draws.
    pub seed: u64,
    /// When a result is applied.
    pub acceptance: Acceptance,
    /// Quantile levels of the calibrated band's bounds [-].
    pub band: (f64, f64),
}

impl CalibrationOptions {
    /// The options of a (validated) `calibration` config section, in SI.
    pub fn from_config(c: &CalibrationConfig) -> Self {
        CalibrationOptions {
            requirements: Requirements {
                min_samples: c.data.min_samples,
                min_span: units::rpm(c.data.min_span_rpm),
                min_bins: c.data.min_bins,
            },
            bin_width: c.bin_width(),
            pair_max_age: c.data.pair_max_age_s,
            max_gap: c.data.max_gap_s,
            max_bins: c.data.max_bins,
            excitation_prior: (c.priors.excitation.low, c.priors.excitation.high),
            noise_prior: (c.priors.noise.low, c.priors.noise.high),
            inference: InferenceOptions {
                sampler: EnsembleOptions {
                    walkers: c.sampler.walkers,
                    steps: c.sampler.steps,
                    burn_in: c.sampler.burn_in,
                    stretch: 2.0,
                },
                draws: c.sampler.draws,
            },
            forward: c.sampler.forward,
            seed: c.sampler.seed,
            acceptance: Acceptance {
                max_misfit: c.acceptance.max_misfit,
                max_rhat: c.acceptance.max_rhat,
                min_ess: c.acceptance.min_ess,
                bin_test_level: c.acceptance.bin_test_level,
            },
            band: (c.band.lo, c.band.hi),
        }
    }
}

/// A calibration that ran: the posterior, the bins it saw, what would be stored, and the reasons
/// (if any) not to apply it.
#[derive(Debug, Clone)]
pub struct Outcome {
    pub inference: Inference,
    pub bins: Vec<AnalysisBin>,
    pub stored: StoredCalibration,
    /// Empty: apply it.
    pub refusals: Vec<Refusal>,
}

impl Outcome {
    /// Whether the result may be applied.
    pub fn accepted(&self) -> bool {
        self.refusals.is_empty()
    }
}

/// Calibrates the rotor of a [`RotorBandBuilder`] (its model, load, monitored DOF and grid).
pub struct RotorCalibrator<'a> {
    builder: &'a RotorBandBuilder,
}

/// Speeds of the fingerprint.
const FINGERPRINT_SPEEDS: usize = 5;

impl<'a> RotorCalibrator<'a> {
    pub fn new(builder: &'a RotorBandBuilder) -> Self {
        Self { builder }
    }

    /// Nominal amplitudes |X| [m] at `speeds` [rad/s] (all scales 1, the configured load).
    pub fn nominal(&self, speeds: &[f64]) -> Result<Vec<f64>, CalibrationError> {
        let points = self
            .builder
            .points_at(speeds)
            .map_err(|e| CalibrationError::Model(e.to_string()))?;
        Ok(points
            .iter()
            .map(|p| p.solve_uniform(1.0, 1.0, 1.0, 0).norm())
            .collect())
    }

    /// The model's fingerprint: nominal amplitudes at a few speeds over the surrogate range.
    pub fn fingerprint(&self) -> Result<Vec<[f64; 2]>, CalibrationError> {
        let (lo, hi) = self.builder.options().speed_range;
        let speeds = linspace(lo, hi, FINGERPRINT_SPEEDS);
        let amps = self.nominal(&speeds)?;
        Ok(speeds.iter().zip(amps).map(|(&s, a)| [s, a]).collect())
    }

    /// Calibrates on `bins`, filled with `reference` (amplitude [m] against speed [rad/s]) as the
    /// detrending curve, under the prior boxes `prior` of the three scales. `source` and
    /// `created_unix_s` [s] are recorded in the result.
    pub fn calibrate(
        &self,
        bins: &SpeedBins,
        reference: &dyn Fn(f64) -> f64,
        prior: &[ParameterInterval; 3],
        source: &str,
        created_unix_s: f64,
        opts: &CalibrationOptions,
    ) -> Result<Outcome, CalibrationError> {
        let coverage = bins.check(&opts.requirements)?;
        let analysis = bins.analysis_bins(opts.max_bins, reference);
        let speeds: Vec<f64> = analysis.iter().map(|b| b.speed).collect();
        let points = self
            .builder
            .points_at(&speeds)
            .map_err(|e| CalibrationError::Model(e.to_string()))?;
        let exact = RotorForward::new(points);
        let box_of = |p: &ParameterInterval| {
            (
                p.nominal * (1.0 - p.deviation),
                p.nominal * (1.0 + p.deviation),
            )
        };
        let priors = Priors {
            scales: [box_of(&prior[0]), box_of(&prior[1]), box_of(&prior[2])],
            excitation: opts.excitation_prior,
            noise: opts.noise_prior,
        };
        let run = |forward: &dyn Forward| {
            infer(
                &analysis,
                forward,
                priors,
                coverage.noise,
                &opts.inference,
                &mut StdRng::seed_from_u64(opts.seed),
            )
        };
        let mut inference = match opts.forward {
            ForwardKind::Exact => run(&exact)?,
            ForwardKind::Pce => {
                let pce = PceForward::fit(&exact, &priors, opts.seed)
                    .map_err(|e| CalibrationError::Model(format!("forward PCE: {e}")))?;
                let mut inf = run(&pce)?;
                inf.fit.surrogate_error = surrogate_error(&pce, &exact, &inf.draws, 200);
                inf.fit.forward = ForwardKind::Pce;
                if inf.fit.surrogate_error > SURROGATE_TOLERANCE * inf.fit.noise_reference {
                    let err = inf.fit.surrogate_error;
                    inf = run(&exact)?;
                    inf.fit.surrogate_error = err;
                }
                inf
            }
        };
        if inference.fit.forward == ForwardKind::Exact {
            inference.fit.surrogate_error = 0.0;
        }
        let refusals = inference.refusals(&opts.acceptance);
        let stored = StoredCalibration {
            format: FORMAT,
            source: source.to_string(),
            created_unix_s,
            fingerprint: self.fingerprint()?,
            band_lo: opts.band.0,
            band_hi: opts.band.1,
            model_error: inference.fit.discrepancy,
            coverage,
            fit: inference.fit.clone(),
            regime: inference.regime,
            sampler: inference.sampler,
            summary: inference.summary.clone(),
            draws: inference.draws.clone(),
        };
        Ok(Outcome {
            inference,
            bins: analysis,
            stored,
            refusals,
        })
    }

    /// The calibrated band of `stored` over the surrogate's grid, after checking that it belongs
    /// to this model.
    pub fn table(&self, stored: &StoredCalibration) -> Result<PredictiveTable, CalibrationError> {
        stored.validate()?;
        let speeds: Vec<f64> = stored.fingerprint.iter().map(|f| f[0]).collect();
        let nominal = self.nominal(&speeds)?;
        stored.check_model(|s| {
            speeds
                .iter()
                .position(|&x| x == s)
                .map_or(f64::NAN, |k| nominal[k])
        })?;
        let opts = PredictiveOptions {
            lo: stored.band_lo,
            hi: stored.band_hi,
            model_error: stored.model_error,
            tolerance: self.builder.options().refine.tolerance,
        };
        predictive_table(
            self.builder.base_grid(),
            self.builder.options().refine,
            &stored.draws,
            &opts,
            |s| self.builder.points_at(s),
        )
        .map_err(|e| CalibrationError::Model(e.to_string()))
    }
}
