//! Surrogates of the rotor response under uncertain parameters: the adapter that shows the rotor to
//! the uncertainty engine, and the speed-indexed band model the node serves.

pub mod rotor_model;

pub use rotor_model::{ParameterInterval, RotorResponseModel, UncertainParameter};
