//! Errors of the uncertainty engine. Each variant carries the facts: which field, which value.

use thiserror::Error;

use super::poly::Family;

/// A failure reported by a [`crate::uq::Model`] while evaluating a batch of samples.
///
/// The engine does not know what went wrong inside the model; it keeps the model's own error as the
/// source so that the caller sees the full chain.
#[derive(Debug, Error)]
#[error("model evaluation failed: {0}")]
pub struct ModelError(#[source] pub Box<dyn std::error::Error + Send + Sync + 'static>);

impl ModelError {
    /// Wrap any error (or a message: `ModelError::new("singular system")`).
    pub fn new(e: impl Into<Box<dyn std::error::Error + Send + Sync + 'static>>) -> Self {
        Self(e.into())
    }
}

/// Everything that can go wrong when building, querying or sampling a polynomial chaos expansion.
#[derive(Debug, Error)]
pub enum UqError {
    #[error("no uncertain parameters: at least one input is required")]
    NoParameters,

    #[error("parameter `{name}`: deviation coefficient ξ = {xi} must satisfy 0 < ξ < 1 so that the interval stays positive")]
    DeviationOutOfRange { name: String, xi: f64 },

    #[error(
        "parameter `{name}`: nominal value {value} must be finite and > 0 for an interval k(1 ± ξ)"
    )]
    NonPositiveNominal { name: String, value: f64 },

    #[error("parameter `{name}`: uniform law needs finite lo < hi, got lo = {lo}, hi = {hi}")]
    InvalidUniformBounds { name: String, lo: f64, hi: f64 },

    #[error("parameter `{name}`: normal law needs a finite mean and a finite sd > 0, got mean = {mean}, sd = {sd}")]
    InvalidNormal { name: String, mean: f64, sd: f64 },

    #[error("parameter `{name}`: half width in sigmas must be finite and > 0, got {value}")]
    InvalidHalfWidth { name: String, value: f64 },

    #[error("model has {model} inputs but {given} input laws were given")]
    InputCountMismatch { model: usize, given: usize },

    #[error("model declares {0} outputs: at least one is required")]
    NoOutputs(usize),

    #[error("points matrix has {got} columns, the expansion has {expected} inputs")]
    PointDimension { expected: usize, got: usize },

    #[error("model returned a {got_rows}×{got_cols} matrix for {expected_rows} samples × {expected_cols} outputs")]
    OutputShape {
        expected_rows: usize,
        expected_cols: usize,
        got_rows: usize,
        got_cols: usize,
    },

    #[error("model output {output} is {value} at sample {sample} (inputs {inputs:?})")]
    NonFiniteOutput {
        sample: usize,
        output: usize,
        value: f64,
        inputs: Vec<f64>,
    },

    #[error("the reciprocal-square transform needs outputs > 0, output {output} is {value} at sample {sample} (inputs {inputs:?})")]
    NonPositiveForTransform {
        sample: usize,
        output: usize,
        value: f64,
        inputs: Vec<f64>,
    },

    #[error("output {output} is declared non-negative but is {value} at sample {sample} (inputs {inputs:?})")]
    NegativeOutput {
        sample: usize,
        output: usize,
        value: f64,
        inputs: Vec<f64>,
    },

    #[error("the design has {points} points but the outputs have {outputs} rows")]
    DesignRows { points: usize, outputs: usize },

    #[error("parameter `{name}`: design point {sample} has the non-finite value {value}")]
    NonFinitePoint {
        name: String,
        sample: usize,
        value: f64,
    },

    #[error("parameter `{name}`: design point {sample} has value {value}, outside the support [{lo}, {hi}] of its uniform law")]
    PointOutsideSupport {
        name: String,
        sample: usize,
        value: f64,
        lo: f64,
        hi: f64,
    },

    #[error("the basis has {basis} dimensions but {inputs} input laws were given")]
    BasisDimension { basis: usize, inputs: usize },

    #[error("parameter `{name}`: its law needs the {expected:?} family, the basis has {got:?} in dimension {dim}")]
    FamilyMismatch {
        name: String,
        dim: usize,
        expected: Family,
        got: Family,
    },

    #[error("fit field `{field}` has {got} entries, expected {expected}")]
    FitShape {
        field: &'static str,
        expected: usize,
        got: usize,
    },

    #[error("fit coefficient of term {term}, output {output} is {value}")]
    NonFiniteCoefficient {
        term: usize,
        output: usize,
        value: f64,
    },

    #[error("least squares needs more samples than terms: {samples} samples for {terms} terms (raise the oversampling factor or lower the degree)")]
    TooFewSamples { samples: usize, terms: usize },

    #[error("oversampling factor must be finite and ≥ 1, got {0}")]
    InvalidOversampling(f64),

    #[error("hyperbolic truncation needs 0 < q ≤ 1, got q = {0}")]
    InvalidQNorm(f64),

    #[error("degree selection needs a maximum degree ≥ 1, got {0}")]
    InvalidMaxDegree(usize),

    #[error("design matrix is numerically rank deficient at degree {degree}: reciprocal condition estimate {rcond:e}")]
    RankDeficient { degree: usize, rcond: f64 },

    #[error("quantile level {0} must lie in [0, 1]")]
    InvalidQuantileLevel(f64),

    #[error("quantile bounds need lo < hi, got lo = {lo}, hi = {hi}")]
    QuantileOrder { lo: f64, hi: f64 },

    #[error("{what} needs at least {min} samples, got {got}")]
    TooFewDraws {
        what: &'static str,
        min: usize,
        got: usize,
    },

    #[error(transparent)]
    Model(#[from] ModelError),
}
