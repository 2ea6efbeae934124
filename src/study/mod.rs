//! The paper's uncertainty study (§4, Figs. 10–16): for each case — one parameter at one deviation
//! coefficient ξ, or the hybrid cases of Fig. 16 — a polynomial chaos expansion of the amplitude at
//! every speed of a sweep, a Monte Carlo reference on the same low-rank model, and the comparison of
//! the two.
//!
//! ```text
//! Case (intervals) ──► RotorResponseModel ──► build_pce ──► PceSummary ─┐
//!                                        └──► monte_carlo ──► SampleStats ┴─► Comparison
//! ```
//!
//! Pure like the rest of the core: seeds are arguments, nothing is timed or written here (the CLI
//! times each step and writes the files).

pub mod case;
pub mod compare;
pub mod run;

pub use case::{paper_cases, Case, CaseFamily};
pub use compare::{compare, Comparison, MaxRelativeDifference, NoiseLevels};
pub use run::{
    deterministic_amplitudes, fit_pce, run_monte_carlo, run_pce, PceOutcome, PceSummary, Remedy,
    StudyOptions,
};

use crate::response::ResponseError;
use crate::uq::UqError;

/// What can go wrong in a study; each variant names the offending input.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    #[error("no uncertain parameter was chosen")]
    NoParameters,
    #[error("no deviation coefficient ξ was given")]
    NoDeviations,
    #[error("deviation coefficient {symbol} = {value} must satisfy 0 < ξ < 1")]
    BadDeviation { symbol: &'static str, value: f64 },
    #[error("parameter `{0}` is listed twice")]
    DuplicateParameter(&'static str),
    #[error("Monte Carlo needs at least 2 samples, got {0}")]
    TooFewMonteCarloSamples(usize),
    #[error("LOO tolerance {0} must be finite and > 0")]
    BadLooTolerance(f64),
    #[error("output index {index} does not exist (the sweep has {outputs} outputs)")]
    NoSuchOutput { index: usize, outputs: usize },
    #[error("case `{case}`: {source}")]
    Uq {
        case: String,
        #[source]
        source: UqError,
    },
    #[error(transparent)]
    Response(#[from] ResponseError),
}
