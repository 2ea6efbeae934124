//! A latched topic that gives a late joiner exactly the state in force, as a keep-last-1
//! transient-local writer should (rclcpp's "latched" publishers).
//!
//! RustDDS keeps a writer's samples until its cache cleaning, every 6 s, and even then keeps every
//! sample some reader has not acknowledged; a transient-local reader that joins meanwhile receives
//! all of them, oldest first (an HMI would show NORMAL, PENDING, … before ACTIVE). Its public API
//! cannot drop a writer's history, so this layer holds the state in a writer of its own: every new
//! state is written on the writer in force (readers already matched get it at once), then a fresh
//! writer takes over holding that one sample, and the old writer goes away. A late joiner can only
//! match the fresh writer, whose history is the current state alone. States change rarely (alarm
//! transitions, calibrations), so the rediscovery this costs is small; the node's entity list
//! keeps one 16-byte id per replaced writer (ros2-client has no way to remove one).
//! docs/design.md §Surrogate and node (latched state).

use ros2_client::{Node, Publisher, QosProfile};
use serde::Serialize;

use super::ros::{dds, NodeError};

/// A latched (reliable, transient-local, keep-last 1) topic whose writer holds only the latest
/// state.
pub struct Latched<M: Serialize> {
    topic: ros2_client::dds::rustdds::Topic,
    qos: QosProfile,
    writer: Publisher<M>,
    /// States published.
    published: u64,
}

impl<M: Serialize + Clone> Latched<M> {
    /// A latched topic on `topic` with `qos` (keep-last 1, transient local).
    pub fn new(
        node: &mut Node,
        topic: ros2_client::dds::rustdds::Topic,
        qos: QosProfile,
    ) -> Result<Self, NodeError> {
        let writer = node
            .create_publisher(&topic, Some(qos.clone()))
            .map_err(dds("latched publisher"))?;
        Ok(Latched {
            topic,
            qos,
            writer,
            published: 0,
        })
    }

    /// Publishes `state`; after it a late joiner receives `state` only. A failure to make the
    /// fresh writer keeps the old one (the state was published on it).
    pub async fn publish(&mut self, node: &mut Node, state: M) {
        let _ = self.writer.async_publish(state.clone()).await;
        self.published += 1;
        if self.published == 1 {
            return; // the first writer holds the first state alone
        }
        if let Ok(fresh) = node.create_publisher::<M>(&self.topic, Some(self.qos.clone())) {
            let _ = fresh.async_publish(state).await;
            self.writer = fresh;
        }
    }

    /// States published so far.
    pub fn published(&self) -> u64 {
        self.published
    }
}
