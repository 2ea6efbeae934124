//! Surrogates of the rotor response under uncertain parameters: the adapter that shows the rotor to
//! the uncertainty engine, and the speed-indexed band model the node serves.
//!
//! - [`rotor_model`]: the rotor's amplitude over a sweep as a model of the PCE engine;
//! - [`table`]: the band at sorted speeds, interpolated (monotone cubic in log-amplitude);
//! - [`grid`]: adaptive bisection of the speed grid where interpolation would err;
//! - [`bands`]: the PCE band at a batch of speeds, with the LOO-triggered remedy;
//! - [`builder`]: [`RotorBandBuilder`], per-speed PCE bands of the configured rotor;
//! - [`prepared`]: builds made once and shared, and their snapshot for the surrogate cache;
//! - [`shape`]: the complex response along speed and its spread over the box, for the vector test.

pub mod bands;
pub mod builder;
pub mod grid;
pub mod prepared;
pub mod rotor_model;
pub mod shape;
pub mod table;

pub use bands::{FitReport, PointsModel, RemedyOptions};
pub use builder::{
    intervals, BandBounds, RotorBandBuilder, SpeedSurrogate, SurrogateError, SurrogateOptions,
};
pub use grid::{RefineOptions, Refined};
pub use prepared::{BuildSnapshot, BuilderSnapshot, Prepared};
pub use rotor_model::{ParameterInterval, RotorResponseModel, UncertainParameter};
pub use table::{BandPoint, BandTable};
