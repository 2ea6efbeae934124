//! The QoS of the node's topics and services (the topic table is in [`super::dds`]).

use ros2_client::qos::{Durability, History, WhenFull};
use ros2_client::QosProfile;

/// QoS for telemetry subscriptions: best-effort matches reliable and best-effort publishers.
pub fn telemetry_qos() -> QosProfile {
    QosProfile::subscription_default()
        .reliability_best_effort()
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 100 })
}

/// QoS for waveform and keyphasor subscriptions: reliable, since a lost block is a gap that
/// restarts the tracker; a deep history for bursts.
pub fn waveform_qos() -> QosProfile {
    QosProfile::subscription_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 64 })
}

/// QoS of the latched topics (alarm, parameter topics): late joiners get the last value.
pub fn latched_qos() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::TransientLocal)
        .history(History::KeepLast { depth: 1 })
}

/// QoS of predictions and diagnostics.
pub fn reliable_qos(depth: usize) -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth })
}
