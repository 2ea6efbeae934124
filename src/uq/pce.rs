//! A polynomial chaos expansion and its queries (paper §3, docs/design.md §Uncertainty).
//!
//! Built by [`super::build::build_pce`] (drawn design), [`super::build::fit_pce`] (given design) or
//! [`Pce::from_fit`] (a fit made with [`super::fit`]). Query: evaluation at new points (basis
//! matrix × coefficients, in blocks), analytic statistics, LOO errors, interval and quantile
//! bounds, and the diagnostics of the fit ([`super::diagnostics`]).

use faer::linalg::matmul::matmul;
use faer::reborrow::{Reborrow, ReborrowMut};
use faer::{Accum, Mat, MatRef};
use rand::Rng;

use super::basis::Basis;
use super::bounds::{polynomial_extremes, BoundKind, Bounds};
use super::design::{standard_design, DesignKind};
use super::diagnostics::{fit_warnings, BoundWarning, FitDiagnostics, FitWarning};
use super::error::UqError;
use super::fit::SelectedFit;
use super::law::{to_standard, Input};
use super::multi_index::Truncation;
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
    /// stiffness and damping while 1/|X|² is nearly polynomial (docs/design.md §Uncertainty).
    /// Outputs must be > 0. Predictions clamp g at a quarter of the smallest fitted sample of g (so
    /// y never exceeds twice the largest sampled y), which keeps a surrogate whose g dips below
    /// zero finite. Moments and Sobol indices then come from surrogate sampling
    /// ([`StatsSource::SurrogateSampling`]), and the LOO errors are those of the fit of g.
    ReciprocalSquare,
}

/// The values an output can take, so that a bound outside them is reported.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputDomain {
    /// Any real value: nothing is checked.
    Real,
    /// y ≥ 0 (an amplitude). A fitting sample < 0 is refused ([`UqError::NegativeOutput`]); a bound
    /// whose lower end is < 0 is reported by [`Pce::bound_warnings`], not clamped (a polynomial fit
    /// of y can dip below zero between the samples; the reciprocal-square transform cannot).
    NonNegative,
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
    /// The outputs' domain (checks of the samples and of the bounds).
    pub domain: OutputDomain,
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
            domain: OutputDomain::Real,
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
    domain: OutputDomain,
    /// Diagnostics of the fit each output comes from.
    diagnostics: Vec<FitDiagnostics>,
}

/// Points evaluated per block in [`Pce::evaluate`] (bounds the basis matrix to a few MB).
const EVAL_BLOCK: usize = 4096;

impl Pce {
    /// The expansion of a fit made with [`super::fit::least_squares`] (a [`super::fit::LeastSquaresFit`]
    /// converts) or [`super::fit::select_by_corrected_loo`] in `basis`, over `inputs` (the laws
    /// whose standard variables the basis matrix was built on, one per dimension, same families).
    /// The fitted quantity is y itself ([`OutputTransform::Identity`]): moments and Sobol indices are
    /// analytic, LOO errors and diagnostics those of the fit. `domain` is not checked against
    /// samples (the fit has none); it governs [`Pce::bound_warnings`].
    pub fn from_fit(
        inputs: &[Input],
        basis: Basis,
        fit: impl Into<SelectedFit>,
        domain: OutputDomain,
    ) -> Result<Self, UqError> {
        let fit = fit.into();
        if inputs.is_empty() {
            return Err(UqError::NoParameters);
        }
        if basis.dim() != inputs.len() {
            return Err(UqError::BasisDimension {
                basis: basis.dim(),
                inputs: inputs.len(),
            });
        }
        for (dim, (input, &got)) in inputs.iter().zip(basis.families()).enumerate() {
            if input.family() != got {
                return Err(UqError::FamilyMismatch {
                    name: input.name.clone(),
                    dim,
                    expected: input.family(),
                    got,
                });
            }
        }
        let (rows, m) = fit.coefficients.shape();
        let shape = |field, expected, got| match got == expected {
            true => Ok(()),
            false => Err(UqError::FitShape {
                field,
                expected,
                got,
            }),
        };
        shape("coefficients (rows = terms)", basis.len(), rows)?;
        if m == 0 {
            return Err(UqError::NoOutputs(0));
        }
        shape("loo", m, fit.loo.len())?;
        shape("corrected_loo", m, fit.corrected_loo.len())?;
        shape("degrees", m, fit.degrees.len())?;
        shape("diagnostics", m, fit.diagnostics.len())?;
        for k in 0..m {
            if let Some(t) = (0..rows).find(|&t| !fit.coefficients[(t, k)].is_finite()) {
                return Err(UqError::NonFiniteCoefficient {
                    term: t,
                    output: k,
                    value: fit.coefficients[(t, k)],
                });
            }
        }
        Ok(Self::assemble(
            inputs,
            basis,
            fit,
            OutputTransform::Identity,
            domain,
            Vec::new(),
        ))
    }

    /// The expansion of a checked fit, with analytic moments (replaced by sampled ones for
    /// transformed outputs by the builder).
    pub(super) fn assemble(
        inputs: &[Input],
        basis: Basis,
        fit: SelectedFit,
        transform: OutputTransform,
        domain: OutputDomain,
        g_floor: Vec<f64>,
    ) -> Self {
        Self {
            inputs: inputs.to_vec(),
            moments: analytic_moments(basis.indices(), fit.coefficients.as_ref()),
            basis,
            coefficients: fit.coefficients,
            transform,
            g_floor,
            degrees: fit.degrees,
            loo: fit.loo,
            corrected_loo: fit.corrected_loo,
            n_samples: fit.samples,
            domain,
            diagnostics: fit.diagnostics,
        }
    }

    /// Replace the moments by pick-freeze estimates over two blocks of `samples` draws.
    pub(super) fn sample_moments(&mut self, samples: usize, rng: &mut (impl Rng + ?Sized)) {
        let ns = samples.max(2);
        let a = standard_design(&self.inputs, ns, DesignKind::MonteCarlo, rng);
        let b = standard_design(&self.inputs, ns, DesignKind::MonteCarlo, rng);
        self.moments = pick_freeze_moments(|z| self.evaluate_standard(z), a.as_ref(), b.as_ref());
    }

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

    /// Number of model evaluations (design points) the fit used.
    pub fn n_samples(&self) -> usize {
        self.n_samples
    }

    /// The outputs' declared domain.
    pub fn domain(&self) -> OutputDomain {
        self.domain
    }

    /// Per output, the diagnostics (T, κ) of the fit it comes from (its chosen degree's under
    /// degree selection; that of the fit of g for `ReciprocalSquare`, the design being the same).
    pub fn diagnostics(&self) -> &[FitDiagnostics] {
        &self.diagnostics
    }

    /// The fits whose T or κ exceeds its threshold ([`super::diagnostics`]), one warning per fit and
    /// criterion with the outputs concerned; empty for a well-conditioned design.
    pub fn warnings(&self) -> Vec<FitWarning> {
        fit_warnings(&self.diagnostics)
    }

    /// For outputs declared [`OutputDomain::NonNegative`], one warning per output of `bounds` (from
    /// [`Pce::interval_bounds`] or [`Pce::quantile_bounds`]) whose lower bound is below zero; empty
    /// for [`OutputDomain::Real`]. The bounds themselves are never clamped.
    pub fn bound_warnings(&self, bounds: &Bounds) -> Vec<BoundWarning> {
        if self.domain != OutputDomain::NonNegative {
            return Vec::new();
        }
        bounds
            .lower
            .iter()
            .enumerate()
            .filter(|(_, &lower)| lower < 0.0)
            .map(|(output, &lower)| BoundWarning::NegativeLowerBound {
                output,
                kind: bounds.kind,
                lower,
            })
            .collect()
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

    /// Minimum and maximum of the surrogate over the parameter box, per output. Not clamped to the
    /// output's domain: see [`Pce::bound_warnings`].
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

    /// Quantiles at levels `lo` < `hi` of the surrogate over `n` Latin-hypercube draws from the laws
    /// (not clamped: see [`Pce::bound_warnings`]).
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
