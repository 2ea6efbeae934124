//! Building and querying a polynomial chaos expansion (paper §3, docs/design.md §Uncertainty).
//!
//! Build: draw a design in standard space (Latin hypercube by default), map it to physical space,
//! evaluate the model once for all samples, and fit every output at once by QR least squares.
//! Query: evaluation at new points (basis matrix × coefficients, in blocks), analytic statistics,
//! LOO errors, interval and quantile bounds.

use faer::linalg::matmul::matmul;
use faer::reborrow::{Reborrow, ReborrowMut};
use faer::{Accum, Mat, MatRef};
use rand::Rng;

use super::basis::Basis;
use super::bounds::{polynomial_extremes, BoundKind, Bounds};
use super::design::{standard_design, DesignKind};
use super::error::UqError;
use super::fit::{least_squares, select_by_corrected_loo, Candidate};
use super::law::{to_physical, to_standard, Input};
use super::model::{check_model, evaluate_checked, Model};
use super::multi_index::{MultiIndexSet, Truncation};
use super::stats::{
    analytic_moments, check_levels, pick_freeze_moments, quantile_sorted, Moments, SampleStats,
    StatsSource,
};

/// Degree of the expansion.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DegreeChoice {
    /// This degree for every output.
    Fixed(usize),
    /// Per output, the degree 1..=max with the smallest corrected LOO. The design is sized for
    /// `max` (oversampling × terms(max)) and every degree is fitted on the same samples, so the model
    /// is evaluated once.
    ByCorrectedLoo { max: usize },
}

/// What is fitted.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputTransform {
    /// Fit y itself.
    Identity,
    /// Fit g = 1/y² and predict y = 1/√g: near a resonance an amplitude is a rational function of
    /// stiffness and damping while 1/|X|² is nearly polynomial (docs/design.md §Uncertainty). Outputs must be > 0.
    /// Predictions clamp g at a quarter of the smallest fitted sample of g (so y never exceeds twice
    /// the largest sampled y), which keeps a surrogate whose g dips below zero finite. Moments and
    /// Sobol indices then come from surrogate sampling ([`StatsSource::SurrogateSampling`]), and
    /// the LOO errors are those of the fit of g.
    ReciprocalSquare,
}

/// How to build an expansion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PceOptions {
    /// Fixed degree or degree selection.
    pub degree: DegreeChoice,
    /// Truncation of the multi-index set.
    pub truncation: Truncation,
    /// Samples = ceil(oversampling × number of terms); at least 2 is advisable, 3 near resonances.
    pub oversampling: f64,
    /// Design of the experiment.
    pub design: DesignKind,
    /// Fitted quantity.
    pub transform: OutputTransform,
    /// Surrogate draws per block for sampled statistics (only used by `ReciprocalSquare`).
    pub stats_samples: usize,
}

impl Default for PceOptions {
    /// The paper's setting made safer: degree 6, total degree, Latin hypercube, 3× oversampling.
    fn default() -> Self {
        Self {
            degree: DegreeChoice::Fixed(6),
            truncation: Truncation::TotalDegree,
            oversampling: 3.0,
            design: DesignKind::LatinHypercube,
            transform: OutputTransform::Identity,
            stats_samples: 20_000,
        }
    }
}

/// A fitted polynomial chaos expansion of every output of a model.
#[derive(Debug, Clone)]
pub struct Pce {
    inputs: Vec<Input>,
    basis: Basis,
    /// Coefficients of the fitted quantity (y or 1/y²), terms × outputs.
    coefficients: Mat<f64>,
    transform: OutputTransform,
    /// Lower clamp of g per output (ReciprocalSquare only).
    g_floor: Vec<f64>,
    degrees: Vec<usize>,
    loo: Vec<f64>,
    corrected_loo: Vec<f64>,
    moments: Moments,
    n_samples: usize,
}

/// Points evaluated per block in [`Pce::evaluate`] (bounds the basis matrix to a few MB).
const EVAL_BLOCK: usize = 4096;

/// Build an expansion of `model` over `inputs` with the options `opts`; `rng` draws the design
/// (and, for `ReciprocalSquare`, the statistics samples).
pub fn build_pce(
    model: &dyn Model,
    inputs: &[Input],
    opts: &PceOptions,
    rng: &mut (impl Rng + ?Sized),
) -> Result<Pce, UqError> {
    check_model(model, inputs.len())?;
    if !(opts.oversampling.is_finite() && opts.oversampling > 0.0) {
        return Err(UqError::InvalidOversampling(opts.oversampling));
    }
    let d = inputs.len();
    let max_degree = match opts.degree {
        DegreeChoice::Fixed(p) => p,
        DegreeChoice::ByCorrectedLoo { max } if max >= 1 => max,
        DegreeChoice::ByCorrectedLoo { max } => return Err(UqError::InvalidMaxDegree(max)),
    };
    let indices = MultiIndexSet::new(d, max_degree, opts.truncation)?;
    let basis = Basis::new(inputs.iter().map(Input::family).collect(), indices);
    let terms = basis.len();
    let n = (opts.oversampling * terms as f64).ceil() as usize;
    if n <= terms {
        return Err(UqError::TooFewSamples { samples: n, terms });
    }

    let z = standard_design(inputs, n, opts.design, rng);
    let x = to_physical(inputs, z.as_ref());
    let mut y = evaluate_checked(model, x.as_ref(), 0)?;
    let mut g_floor = Vec::new();
    if opts.transform == OutputTransform::ReciprocalSquare {
        for k in 0..y.ncols() {
            let mut gmin = f64::INFINITY;
            for i in 0..n {
                let v = y[(i, k)];
                if v <= 0.0 {
                    return Err(UqError::NonPositiveForTransform {
                        sample: i,
                        output: k,
                        value: v,
                        inputs: (0..d).map(|j| x[(i, j)]).collect(),
                    });
                }
                y[(i, k)] = 1.0 / (v * v);
                gmin = gmin.min(y[(i, k)]);
            }
            g_floor.push(0.25 * gmin);
        }
    }

    let psi = basis.matrix(z.as_ref());
    let (coefficients, loo, corrected_loo, degrees) = match opts.degree {
        DegreeChoice::Fixed(p) => {
            let fit = least_squares(psi.as_ref(), y.as_ref(), p)?;
            (
                fit.coefficients,
                fit.loo,
                fit.corrected_loo,
                vec![p; y.ncols()],
            )
        }
        DegreeChoice::ByCorrectedLoo { max } => {
            let candidates = (1..=max)
                .map(|p| {
                    let sub = MultiIndexSet::new(d, p, opts.truncation)?;
                    let columns = sub
                        .iter()
                        .map(|a| basis.indices().position(a).expect("nested truncation"))
                        .collect();
                    Ok(Candidate { degree: p, columns })
                })
                .collect::<Result<Vec<_>, UqError>>()?;
            let sel = select_by_corrected_loo(psi.as_ref(), y.as_ref(), &candidates)?;
            (sel.coefficients, sel.loo, sel.corrected_loo, sel.degrees)
        }
    };

    let mut pce = Pce {
        inputs: inputs.to_vec(),
        moments: analytic_moments(basis.indices(), coefficients.as_ref()),
        basis,
        coefficients,
        transform: opts.transform,
        g_floor,
        degrees,
        loo,
        corrected_loo,
        n_samples: n,
    };
    if opts.transform != OutputTransform::Identity {
        let ns = opts.stats_samples.max(2);
        let a = standard_design(inputs, ns, DesignKind::MonteCarlo, rng);
        let b = standard_design(inputs, ns, DesignKind::MonteCarlo, rng);
        pce.moments = pick_freeze_moments(|z| pce.evaluate_standard(z), a.as_ref(), b.as_ref());
    }
    Ok(pce)
}

impl Pce {
    /// The inputs, in model order.
    pub fn inputs(&self) -> &[Input] {
        &self.inputs
    }

    /// The basis (families and multi-indices).
    pub fn basis(&self) -> &Basis {
        &self.basis
    }

    /// Coefficients of the fitted quantity (y for Identity, 1/y² for ReciprocalSquare), terms × outputs.
    pub fn coefficients(&self) -> MatRef<'_, f64> {
        self.coefficients.as_ref()
    }

    /// The output transform the expansion was fitted with.
    pub fn transform(&self) -> OutputTransform {
        self.transform
    }

    /// Number of outputs.
    pub fn n_outputs(&self) -> usize {
        self.coefficients.ncols()
    }

    /// Number of model evaluations the fit used.
    pub fn n_samples(&self) -> usize {
        self.n_samples
    }

    /// Degree of each output's expansion (all equal unless chosen by corrected LOO).
    pub fn degrees(&self) -> &[usize] {
        &self.degrees
    }

    /// Surrogate at physical points (n_points × n_inputs) → n_points × n_outputs.
    pub fn evaluate(&self, points: MatRef<'_, f64>) -> Mat<f64> {
        assert_eq!(points.ncols(), self.inputs.len(), "one column per input");
        self.evaluate_standard(to_standard(&self.inputs, points).as_ref())
    }

    /// Surrogate at standard-space points (n_points × n_inputs) → n_points × n_outputs.
    pub fn evaluate_standard(&self, z: MatRef<'_, f64>) -> Mat<f64> {
        let (n, m) = (z.nrows(), self.n_outputs());
        let mut out = Mat::<f64>::zeros(n, m);
        let par = faer::get_global_parallelism();
        let mut psi = Mat::<f64>::zeros(EVAL_BLOCK.min(n), self.basis.len());
        let mut scratch = Vec::new();
        for start in (0..n).step_by(EVAL_BLOCK) {
            let len = EVAL_BLOCK.min(n - start);
            let mut block = psi.as_mut().subrows_mut(0, len);
            self.basis
                .matrix_into(z.subrows(start, len), block.rb_mut(), &mut scratch);
            matmul(
                out.as_mut().subrows_mut(start, len),
                Accum::Replace,
                block.rb(),
                self.coefficients.as_ref(),
                1.0,
                par,
            );
        }
        if self.transform == OutputTransform::ReciprocalSquare {
            for k in 0..m {
                let floor = self.g_floor[k];
                for v in out.col_as_slice_mut(k) {
                    *v = 1.0 / v.max(floor).sqrt();
                }
            }
        }
        out
    }

    /// Where the moments and Sobol indices come from: analytic (Identity) or surrogate sampling
    /// (ReciprocalSquare).
    pub fn stats_source(&self) -> StatsSource {
        self.moments.source
    }

    /// All moments and Sobol indices at once.
    pub fn moments(&self) -> &Moments {
        &self.moments
    }

    /// Mean per output (see [`Pce::stats_source`]).
    pub fn mean(&self) -> &[f64] {
        &self.moments.mean
    }

    /// Variance per output (see [`Pce::stats_source`]).
    pub fn variance(&self) -> &[f64] {
        &self.moments.variance
    }

    /// Standard deviation per output.
    pub fn std(&self) -> Vec<f64> {
        self.moments.variance.iter().map(|v| v.sqrt()).collect()
    }

    /// First-order Sobol indices, outputs × inputs.
    pub fn sobol_first(&self) -> MatRef<'_, f64> {
        self.moments.sobol_first.as_ref()
    }

    /// Total Sobol indices, outputs × inputs.
    pub fn sobol_total(&self) -> MatRef<'_, f64> {
        self.moments.sobol_total.as_ref()
    }

    /// Relative leave-one-out error per output (mean squared LOO residual / sample variance).
    pub fn loo(&self) -> &[f64] {
        &self.loo
    }

    /// Corrected relative leave-one-out error per output (Blatman & Sudret 2011).
    pub fn corrected_loo(&self) -> &[f64] {
        &self.corrected_loo
    }

    /// Half widths of the parameter box in standard space, one per input.
    pub fn box_half_widths(&self) -> Vec<f64> {
        self.inputs.iter().map(|i| i.box_half_width).collect()
    }

    /// Minimum and maximum of the surrogate over the parameter box, per output.
    pub fn interval_bounds(&self) -> Bounds {
        let ext = polynomial_extremes(
            &self.basis,
            self.coefficients.as_ref(),
            &self.box_half_widths(),
        );
        let (lower, upper) = match self.transform {
            OutputTransform::Identity => (ext.min, ext.max),
            // y = 1/√max(g, floor) decreases with g.
            OutputTransform::ReciprocalSquare => {
                let y = |g: f64, k: usize| 1.0 / g.max(self.g_floor[k]).sqrt();
                (
                    ext.max.iter().enumerate().map(|(k, &g)| y(g, k)).collect(),
                    ext.min.iter().enumerate().map(|(k, &g)| y(g, k)).collect(),
                )
            }
        };
        Bounds {
            kind: BoundKind::Interval,
            lower,
            upper,
        }
    }

    /// Quantiles at levels `lo` < `hi` of the surrogate over `n` Latin-hypercube draws from the laws.
    pub fn quantile_bounds(
        &self,
        lo: f64,
        hi: f64,
        n: usize,
        rng: &mut (impl Rng + ?Sized),
    ) -> Result<Bounds, UqError> {
        check_levels(&[lo, hi])?;
        if lo >= hi {
            return Err(UqError::QuantileOrder { lo, hi });
        }
        if n < 2 {
            return Err(UqError::TooFewDraws {
                what: "quantile bounds",
                min: 2,
                got: n,
            });
        }
        let z = standard_design(&self.inputs, n, DesignKind::LatinHypercube, rng);
        let mut y = self.evaluate_standard(z.as_ref());
        let (mut lower, mut upper) = (Vec::new(), Vec::new());
        for k in 0..y.ncols() {
            let col = y.col_as_slice_mut(k);
            col.sort_by(f64::total_cmp);
            lower.push(quantile_sorted(col, lo));
            upper.push(quantile_sorted(col, hi));
        }
        Ok(Bounds {
            kind: BoundKind::Quantile { lo, hi },
            lower,
            upper,
        })
    }

    /// The statistics of [`crate::uq::monte_carlo`], computed on the surrogate with `n` independent
    /// draws, for a line-by-line comparison with the Monte Carlo reference.
    pub fn sample_stats(
        &self,
        n: usize,
        levels: &[f64],
        rng: &mut (impl Rng + ?Sized),
    ) -> Result<SampleStats, UqError> {
        let z = standard_design(&self.inputs, n, DesignKind::MonteCarlo, rng);
        SampleStats::from_samples(self.evaluate_standard(z.as_ref()).as_ref(), levels)
    }
}
