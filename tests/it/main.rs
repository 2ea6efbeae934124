//! The one integration-test binary: each concept has its own module.

mod budget;
mod calibration;
mod channels;
mod cli;
mod config;
mod detection;
mod diagnosis;
mod fuzz_mutation;
mod identification;
#[cfg(feature = "ros")]
mod install;
mod layering;
mod mcap_damage;
mod model;
mod msgs_cdr;
#[cfg(feature = "ros")]
mod node;
mod outliers;
mod output;
mod pce;
mod plot;
mod raw_replay;
mod replay;
mod report;
mod response;
mod signal;
mod study;
mod surrogate;
mod surrogate_cache;
mod tracking;
mod vector;
