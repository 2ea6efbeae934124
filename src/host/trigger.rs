//! The node's `std_srvs/Trigger` services (`~/calibration/start`, `~/calibration/restore`,
//! `~/acknowledge`): each call goes to the event loop with the way back for its answer.

use ros2_client::{Message, Node, ServiceTypeName};
use tokio::sync::{mpsc, oneshot};

use super::service::forward_service;
use crate::msgs::{TriggerRequest, TriggerResponse};

impl Message for TriggerRequest {}
impl Message for TriggerResponse {}

/// What a `std_srvs/Trigger` service of the node asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TriggerCommand {
    /// `~/calibration/start`: gather fresh healthy data and calibrate again (after maintenance).
    CalibrationStart,
    /// `~/calibration/restore`: serve the previous calibration again.
    CalibrationRestore,
    /// `~/acknowledge` (the service beside the topic): acknowledge a latched alarm, with an
    /// answer saying what it did.
    Acknowledge,
}

/// A service call on its way to the event loop, with the way back for the answer.
pub struct CommandRequest {
    pub command: TriggerCommand,
    pub reply: oneshot::Sender<TriggerResponse>,
}

/// Serves `name` (a `std_srvs/srv/Trigger`) on `node`: each request goes to the event loop
/// through `tx` as `wrap(command, reply)`, and its answer back to the caller.
pub fn serve_trigger<E: Send + 'static>(
    node: &mut Node,
    name: &str,
    command: TriggerCommand,
    tx: mpsc::UnboundedSender<E>,
    wrap: fn(CommandRequest) -> E,
) -> Result<tokio::task::JoinHandle<()>, String> {
    forward_service(
        node,
        name,
        ServiceTypeName::new("std_srvs", "Trigger"),
        tx,
        move |_: TriggerRequest, reply| wrap(CommandRequest { command, reply }),
        Some(|| TriggerResponse {
            success: false,
            message: "the node is stopping".into(),
        }),
    )
}
