//! Calibration: Bayesian updating of the model to the machine it watches, from healthy telemetry
//! (docs/calibration.md). The unknowns are the excitation level (a factor on the configured load),
//! the scales of mesh stiffness, bearing stiffness and bearing damping, and the measurement noise.
//!
//! ```text
//! (speed, measured) pairs ──► SpeedBins (fine, bounded) ──► analysis bins ──► Target (ln a integrated out)
//!                                   │ noise from successive differences          │
//!                                   ▼                                            ▼
//!                             Fit: misfit = σ_post / σ_ref   ◄──── ensemble sampler (stretch move)
//!                                                                                │
//!               StoredCalibration (draws, summary, fingerprint) ◄── draws, R̂, ESS, summaries
//!                                   │
//!                                   ▼
//!               PredictiveTable: posterior predictive band over the speed grid (what the node serves)
//! ```
//!
//! Pure like the rest of the numerical core: the RNG is an argument, files are the caller's.

pub mod band;
pub mod data;
pub mod ensemble;
pub mod forward;
pub mod inference;
pub mod information;
pub mod likelihood;
pub mod posterior;
pub mod rotor;
pub mod stored;

pub use data::{Coverage, DataError, Requirements, SpeedBins};
pub use inference::{Acceptance, Fit, Inference, InferenceOptions, Refusal, Regime};
pub use posterior::{Draw, Identification, Unknown, UnknownSummary};
pub use rotor::{CalibrationOptions, Outcome, RotorCalibrator};
pub use stored::{CalibrationStore, StoredCalibration, StoredError};

/// Why a calibration could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CalibrationError {
    #[error(transparent)]
    Data(#[from] DataError),
    #[error("calibration settings: {0}")]
    Settings(String),
    #[error("sampler: {0}")]
    Sampler(#[from] ensemble::EnsembleError),
    #[error("only {found} of {walkers} start points have a finite posterior density: the data and the priors do not overlap")]
    NoSupport { found: usize, walkers: usize },
    #[error("rotor model: {0}")]
    Model(String),
    #[error(transparent)]
    Stored(#[from] StoredError),
}
