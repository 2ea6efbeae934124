//! gearbox_monitor: vibration bands of a herringbone gear-shaft-bearing system from a finite-element
//! rotordynamic model and polynomial chaos, served by a ROS 2 condition-monitoring node.
//!
//! Dependencies point one way: `cli` → `node` → `surrogate` → {`uq`, `model`/`response`}.
//! Everything below `node` is pure: no files, clocks, environment, network or global RNG.

pub mod alarm;
pub mod calibration;
pub mod cli;
pub mod config;
pub mod detection;
pub mod diagnosis;
#[cfg(feature = "ros")]
pub mod host;
pub mod interfaces;
pub mod model;
pub mod msgs;
pub mod node;
pub mod plot;
pub mod report;
pub mod response;
pub mod ros_args;
pub mod sample;
pub mod security;
pub mod signal;
pub mod study;
pub mod surrogate;
pub mod telemetry;
pub mod units;
pub mod uplink;
pub mod uq;
pub mod validation;
