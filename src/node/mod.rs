//! One gearbox's monitor, without DDS: [`band`] (the surrogate trait, the atomic slot),
//! [`worker`] (the coalescing rebuild worker) on a [`pool`], [`monitor`] (input checks, alarm,
//! staleness, the published messages), [`commissioning`], the tracked channels ([`tracked`],
//! [`tracked_vector`], [`vector_alert`]), the [`early_warning`] and its [`diagnosis`], the
//! [`lifecycle`] state machine, the alarm [`journal`], the node's [`clock`], and what a gearbox is
//! started with ([`launch`]). [`NodeSettings`] (its config section and declared parameters) lives
//! in [`crate::config::node`]. The ROS host that carries one or many of these over DDS is
//! [`crate::host`] (feature `ros`); nothing here knows of it.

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

pub use crate::config::node::NodeSettings;
pub use band::{
    Band, BandModel, BandModelBuilder, BoundKind, ParamSetting, UncertainParameter, UncertainParams,
};
