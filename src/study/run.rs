//! Running one case: the PCE (with its LOO check and remedy) and the Monte Carlo reference.

use rand::Rng;

use super::case::Case;
use super::StudyError;
use crate::response::{LowRankSweep, Scales};
use crate::surrogate::RotorResponseModel;
use crate::uq::{
    build_pce, monte_carlo, BoundWarning, DegreeChoice, FitWarning, Input, IntervalShape,
    OutputDomain, OutputTransform, PceOptions, SampleStats, StatsSource,
};

/// What to do when the LOO error says the expansion is not good enough.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Remedy {
    /// Keep the baseline fit.
    None,
    /// Choose the degree per speed by corrected LOO, up to `max`.
    HigherDegree { max: usize },
    /// More design points: `factor` × the number of terms.
    Oversampling { factor: f64 },
    /// Fit 1/|X|², nearly polynomial near a resonance (docs/design.md §Uncertainty), with ≥ 3×
    /// oversampling and the degree chosen per speed by corrected LOO up to `max_degree`.
    ReciprocalSquare { max_degree: usize },
}

impl Remedy {
    /// The options of the remedied fit, derived from the baseline `base` (`None` for [`Remedy::None`]).
    pub fn options(self, base: &PceOptions) -> Option<PceOptions> {
        match self {
            Self::None => None,
            Self::HigherDegree { max } => Some(PceOptions {
                degree: DegreeChoice::ByCorrectedLoo { max },
                ..*base
            }),
            Self::Oversampling { factor } => Some(PceOptions {
                oversampling: factor,
                ..*base
            }),
            Self::ReciprocalSquare { max_degree } => Some(PceOptions {
                transform: OutputTransform::ReciprocalSquare,
                oversampling: base.oversampling.max(3.0),
                degree: DegreeChoice::ByCorrectedLoo { max: max_degree },
                ..*base
            }),
        }
    }
}

/// Settings of a study.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyOptions {
    /// The baseline expansion (the paper's: degree 6).
    pub fit: PceOptions,
    /// Applied when the largest corrected LOO error over the speeds exceeds `loo_tolerance`.
    pub remedy: Remedy,
    /// Corrected relative LOO error above which the remedy is applied (dimensionless).
    pub loo_tolerance: f64,
    /// How an interval [s(1 − ξ), s(1 + ξ)] is read as a law.
    pub shape: IntervalShape,
    /// Monte Carlo samples per case.
    pub mc_samples: usize,
    /// Quantile levels reported by Monte Carlo, in [0, 1].
    pub levels: Vec<f64>,
}

impl Default for StudyOptions {
    /// The paper's setting: degree 6 on uniform intervals, 20,000 Monte Carlo samples; the
    /// reciprocal-square fit with LOO-chosen degree ≤ 12 when the corrected LOO exceeds 1e-4.
    fn default() -> Self {
        Self {
            fit: PceOptions {
                degree: DegreeChoice::Fixed(6),
                oversampling: 2.0,
                ..PceOptions::default()
            },
            remedy: Remedy::ReciprocalSquare { max_degree: 12 },
            loo_tolerance: 1e-4,
            shape: IntervalShape::Uniform,
            mc_samples: 20_000,
            levels: vec![0.01, 0.05, 0.5, 0.95, 0.99],
        }
    }
}

impl StudyOptions {
    /// Checks the settings that the engine would otherwise only reject deep inside a run.
    pub fn validate(&self) -> Result<(), StudyError> {
        if self.mc_samples < 2 {
            return Err(StudyError::TooFewMonteCarloSamples(self.mc_samples));
        }
        if !(self.loo_tolerance.is_finite() && self.loo_tolerance > 0.0) {
            return Err(StudyError::BadLooTolerance(self.loo_tolerance));
        }
        Ok(())
    }
}

/// What one expansion says at every speed of the sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct PceSummary {
    /// The options it was built with.
    pub options: PceOptions,
    /// Model evaluations of the design.
    pub n_samples: usize,
    /// Degree per speed.
    pub degrees: Vec<usize>,
    /// Mean amplitude per speed [m].
    pub mean: Vec<f64>,
    /// Standard deviation per speed [m].
    pub std: Vec<f64>,
    /// Interval bounds (min/max of the surrogate over the box) per speed [m].
    pub lower: Vec<f64>,
    /// See `lower` [m].
    pub upper: Vec<f64>,
    /// Corrected relative LOO error of the fitted quantity per speed (dimensionless).
    pub loo: Vec<f64>,
    /// First-order Sobol indices, `[speed][input]`.
    pub sobol_first: Vec<Vec<f64>>,
    /// Total Sobol indices, `[speed][input]`.
    pub sobol_total: Vec<Vec<f64>>,
    /// Whether moments and Sobol indices are analytic or from surrogate sampling.
    pub stats_source: StatsSource,
    /// Designs that barely support the basis (LOO correction factor, conditioning).
    pub fit_warnings: Vec<FitWarning>,
    /// Speeds (outputs) whose lower bound of the amplitude is below zero.
    pub bound_warnings: Vec<BoundWarning>,
}

impl PceSummary {
    /// Largest corrected LOO error over the speeds, and the index of its speed.
    pub fn worst_loo(&self) -> (f64, usize) {
        self.loo
            .iter()
            .copied()
            .enumerate()
            .fold((0.0, 0), |acc, (k, e)| if e > acc.0 { (e, k) } else { acc })
    }
}

/// The baseline fit and, when its LOO error asked for it, the remedied one.
#[derive(Debug, Clone, PartialEq)]
pub struct PceOutcome {
    /// The fit with [`StudyOptions::fit`].
    pub baseline: PceSummary,
    /// The fit with the remedy, if the baseline's worst corrected LOO exceeded the tolerance.
    pub remedied: Option<PceSummary>,
}

impl PceOutcome {
    /// The fit to use: the remedied one if there is one.
    pub fn best(&self) -> &PceSummary {
        self.remedied.as_ref().unwrap_or(&self.baseline)
    }
}

fn inputs_of(case: &Case, shape: IntervalShape) -> Result<Vec<Input>, StudyError> {
    case.intervals
        .iter()
        .map(|i| i.input(shape))
        .collect::<Result<_, _>>()
        .map_err(|source| StudyError::Uq {
            case: case.name.clone(),
            source,
        })
}

fn check_output(sweep: &LowRankSweep, output: usize) -> Result<(), StudyError> {
    if output < sweep.outputs().len() {
        Ok(())
    } else {
        Err(StudyError::NoSuchOutput {
            index: output,
            outputs: sweep.outputs().len(),
        })
    }
}

/// One expansion of the amplitude of `output` (an index into [`LowRankSweep::outputs`]) over the
/// sweep for `case`, built with `fit`.
pub fn fit_pce(
    sweep: &LowRankSweep,
    output: usize,
    case: &Case,
    fit: &PceOptions,
    shape: IntervalShape,
    rng: &mut (impl Rng + ?Sized),
) -> Result<PceSummary, StudyError> {
    check_output(sweep, output)?;
    let inputs = inputs_of(case, shape)?;
    let model = RotorResponseModel::new(sweep, output, &case.parameters());
    let uq = |source| StudyError::Uq {
        case: case.name.clone(),
        source,
    };
    // An amplitude is never negative: a bound below zero is reported (never clamped).
    let declared = PceOptions {
        domain: OutputDomain::NonNegative,
        ..*fit
    };
    let pce = build_pce(&model, &inputs, &declared, rng).map_err(uq)?;
    let bounds = pce.interval_bounds();
    let bound_warnings = pce.bound_warnings(&bounds);
    let rows = |m: faer::MatRef<'_, f64>| -> Vec<Vec<f64>> {
        (0..m.nrows())
            .map(|k| (0..m.ncols()).map(|j| m[(k, j)]).collect())
            .collect()
    };
    Ok(PceSummary {
        options: *fit,
        n_samples: pce.n_samples(),
        degrees: pce.degrees().to_vec(),
        mean: pce.mean().to_vec(),
        std: pce.std(),
        lower: bounds.lower,
        upper: bounds.upper,
        loo: pce.corrected_loo().to_vec(),
        sobol_first: rows(pce.sobol_first()),
        sobol_total: rows(pce.sobol_total()),
        stats_source: pce.stats_source(),
        fit_warnings: pce.warnings(),
        bound_warnings,
    })
}

/// The baseline expansion of `case` and, when its worst corrected LOO error exceeds the tolerance,
/// the remedied one (docs/design.md §Uncertainty).
pub fn run_pce(
    sweep: &LowRankSweep,
    output: usize,
    case: &Case,
    opts: &StudyOptions,
    rng: &mut (impl Rng + ?Sized),
) -> Result<PceOutcome, StudyError> {
    opts.validate()?;
    let baseline = fit_pce(sweep, output, case, &opts.fit, opts.shape, rng)?;
    let remedied = match opts.remedy.options(&opts.fit) {
        Some(fit) if baseline.worst_loo().0 > opts.loo_tolerance => {
            Some(fit_pce(sweep, output, case, &fit, opts.shape, rng)?)
        }
        _ => None,
    };
    Ok(PceOutcome { baseline, remedied })
}

/// Monte Carlo on the low-rank model itself: `opts.mc_samples` independent draws of `case`.
pub fn run_monte_carlo(
    sweep: &LowRankSweep,
    output: usize,
    case: &Case,
    opts: &StudyOptions,
    rng: &mut (impl Rng + ?Sized),
) -> Result<SampleStats, StudyError> {
    opts.validate()?;
    check_output(sweep, output)?;
    let inputs = inputs_of(case, opts.shape)?;
    let model = RotorResponseModel::new(sweep, output, &case.parameters());
    monte_carlo(&model, &inputs, opts.mc_samples, &opts.levels, rng).map_err(|source| {
        StudyError::Uq {
            case: case.name.clone(),
            source,
        }
    })
}

/// The amplitude of `output` at every speed with every factor at 1 [m].
pub fn deterministic_amplitudes(
    sweep: &LowRankSweep,
    output: usize,
) -> Result<Vec<f64>, StudyError> {
    check_output(sweep, output)?;
    let y = sweep.amplitudes(&[Scales::nominal(sweep.bearings())], output)?;
    Ok((0..y.ncols()).map(|k| y[(0, k)]).collect())
}
