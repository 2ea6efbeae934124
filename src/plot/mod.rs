//! Plots.
pub mod amplitude;
