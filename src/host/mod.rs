//! The ROS host: what carries one gearbox's monitor ([`crate::node`]) or many of them over DDS
//! (ros2-client + tokio). Every import points down the table or along a row (`plain` → `managed`,
//! `container` → `plain`, `event` → `params`, `trigger`), never in a circle, and nothing in
//! [`crate::node`] imports any of it (docs/design.md §Layers):
//!
//! | layer | modules | what |
//! |---|---|---|
//! | 5 carriers | [`plain`], [`managed`], [`container`] | one plain node per process ([`run`], [`NodeThread`]); one managed (lifecycle) node; a container of many gearboxes on one participant |
//! | 4 loop | [`event_loop`] (with its handlers `alert.rs`, `calibration.rs`) | one gearbox's events handled in order: the monitor, commissioning and the publications never race |
//! | 3 assembly | [`setup`], [`start`] | the core, the node on the network and its topics and services, put together; what a gearbox starts with; the [`Host`] gearboxes share |
//! | 2 interfaces | [`event`], [`params`], [`lifecycle`], [`tracking`], [`trigger`], [`calibration_file`] | one gearbox's inputs as events, its parameter and lifecycle services, tracked channels, Trigger services, calibration file |
//! | 1 DDS | [`dds`] over [`type_description`] over [`service`] over [`qos`]; [`logger`] under [`dds_log`] | the Context and type names; type hashes and descriptions; services forwarded to an event loop; the QoS; `/rosout`; RustDDS's log |

pub mod calibration_file;
pub mod container;
pub mod dds;
pub mod dds_log;
pub mod event;
pub mod event_loop;
pub mod lifecycle;
pub mod logger;
pub mod managed;
pub mod params;
pub mod plain;
pub mod qos;
pub mod service;
pub mod setup;
pub mod start;
pub mod tracking;
pub mod trigger;
pub mod type_description;

pub use dds::{
    context, context_for, context_with_types, from_ros, latched_qos, reliable_qos, stamp_now,
    static_peer_addresses, telemetry_qos, types, waveform_qos, NodeError,
};
pub use plain::{run, NodeThread};
pub use start::{Host, NODE_WORKERS};
