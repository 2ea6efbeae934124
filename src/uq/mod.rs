//! The uncertainty engine: polynomial chaos expansions (PCE) of a model that maps a parameter vector
//! to a vector of outputs, and a Monte Carlo reference (paper §3, docs/design.md §Uncertainty). It
//! knows nothing of rotors; the [`Model`] trait is all it sees.
//!
//! ```text
//! Input (law) ──► design (LHS / MC, seeded RNG) ──► Model::evaluate ──► QR least squares
//!      │          or a given design + outputs (fit_pce) ─────────────────────┘  │  (or Pce::from_fit)
//!      └────────── Basis (Legendre / Hermite × multi-indices) ──────────────────┘
//!                   Pce: evaluate, mean, variance, Sobol, LOO, bounds, diagnostics (T, κ), warnings
//! ```

pub mod basis;
pub mod bounds;
pub mod build;
pub mod design;
pub mod diagnostics;
pub mod error;
pub mod fit;
pub mod law;
pub mod model;
pub mod montecarlo;
pub mod multi_index;
pub mod pce;
pub mod poly;
pub mod stats;

pub use bounds::{BoundKind, Bounds};
pub use build::{build_pce, fit_pce};
pub use design::DesignKind;
pub use diagnostics::{BoundWarning, FitDiagnostics, FitWarning, CONDITION_WARN, CORRECTION_WARN};
pub use error::{ModelError, UqError};
pub use law::{Input, IntervalShape, Law};
pub use model::{FnModel, Model};
pub use montecarlo::monte_carlo;
pub use multi_index::Truncation;
pub use pce::{DegreeChoice, OutputDomain, OutputTransform, Pce, PceOptions};
pub use poly::Family;
pub use stats::{Moments, SampleStats, StatsSource};
