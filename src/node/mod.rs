//! The condition-monitoring node. The logic is DDS-free and testable on its own:
//! [`band`] (the surrogate trait, the atomic slot and the coalescing rebuild worker),
//! [`NodeSettings`] (its config section and declared parameters, in [`crate::config::node`]), [`monitor`] (input checks, alarm,
//! staleness, the published messages). [`ros`] (feature `ros`) wires these to ros2-client.

pub mod band;
pub mod clock;
pub mod commissioning;
pub mod diagnosis;
pub mod early_warning;
pub mod journal;
pub mod launch;
pub mod lifecycle;
pub mod monitor;
pub mod pool;
pub mod rotor;
pub mod tracked;
pub mod tracked_vector;
pub mod vector_alert;
pub mod worker;

#[cfg(feature = "ros")]
pub mod dds_log;
#[cfg(feature = "ros")]
pub mod logger;
#[cfg(feature = "ros")]
pub mod ros;
#[cfg(feature = "ros")]
pub mod ros_alert;
#[cfg(feature = "ros")]
pub mod ros_calibration;
#[cfg(feature = "ros")]
pub mod ros_container;
#[cfg(feature = "ros")]
pub mod ros_lifecycle;
#[cfg(feature = "ros")]
pub mod ros_loop;
#[cfg(feature = "ros")]
pub mod ros_managed;
#[cfg(feature = "ros")]
pub mod ros_params;
#[cfg(feature = "ros")]
pub mod ros_service;
#[cfg(feature = "ros")]
pub mod ros_setup;
#[cfg(feature = "ros")]
pub mod ros_tracking;
#[cfg(feature = "ros")]
pub mod ros_types;

pub use crate::config::node::NodeSettings;
pub use band::{
    Band, BandModel, BandModelBuilder, BoundKind, ParamSetting, UncertainParameter, UncertainParams,
};
