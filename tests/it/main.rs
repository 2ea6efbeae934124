//! The one integration-test binary: each concept has its own module.

mod calibration;
mod channels;
mod cli;
mod config;
mod layering;
mod model;
mod msgs_cdr;
#[cfg(feature = "ros")]
mod node;
mod pce;
mod replay;
mod response;
mod signal;
mod study;
mod surrogate;
mod tracking;
