//! The calibration's side of the node over DDS: the `std_srvs/Trigger` services that start a new
//! calibration and restore the previous one, the calibration file (read at start-up, written
//! atomically at every change), and the publications of a calibration on `~/calibration` and on
//! the uncertain-parameter topics (with the node's own echoes recognised).

use std::collections::HashMap;
use std::path::Path;

use futures::StreamExt;
use ros2_client::{Message, Name, Node, ServiceMapping, ServiceTypeName};
use tokio::sync::{mpsc, oneshot};

use crate::calibration::CalibrationStore;
use crate::msgs::{TriggerRequest, TriggerResponse};
use crate::node::band::UncertainParameter;

impl Message for TriggerRequest {}
impl Message for TriggerResponse {}

/// What a `std_srvs/Trigger` service of the node asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CalibrationCommand {
    /// `~/calibration/start`: gather fresh healthy data and calibrate again (after maintenance).
    Start,
    /// `~/calibration/restore`: serve the previous calibration again.
    Restore,
}

/// A service call on its way to the event loop, with the way back for the answer.
pub struct CommandRequest {
    pub command: CalibrationCommand,
    pub reply: oneshot::Sender<TriggerResponse>,
}

/// Serves `name` (a `std_srvs/srv/Trigger`) on `node`: each request goes to the event loop
/// through `tx` as `wrap(command, reply)`, and its answer back to the caller.
pub fn serve_trigger<E: Send + 'static>(
    node: &mut Node,
    name: &str,
    command: CalibrationCommand,
    tx: mpsc::UnboundedSender<E>,
    wrap: fn(CommandRequest) -> E,
) -> Result<(), String> {
    let qos = super::ros::reliable_qos(10);
    let n = Name::parse(name).map_err(|e| format!("service name {name}: {e:?}"))?;
    let server = node
        .create_server::<TriggerRequest, TriggerResponse>(
            ServiceMapping::Enhanced,
            &n,
            &ServiceTypeName::new("std_srvs", "Trigger"),
            qos.clone(),
            qos,
        )
        .map_err(|e| format!("service {name}: {e:?}"))?;
    tokio::task::spawn_local(async move {
        let mut requests = std::pin::pin!(server.receive_request_stream());
        while let Some(r) = requests.next().await {
            let Ok((id, _req)) = r else { continue };
            let (reply, answer) = oneshot::channel();
            if tx.send(wrap(CommandRequest { command, reply })).is_err() {
                break;
            }
            let resp = answer.await.unwrap_or(TriggerResponse {
                success: false,
                message: "the node is stopping".into(),
            });
            let _ = server.async_send_response(id, resp).await;
        }
    });
    Ok(())
}

/// Reads the calibration file; `Ok(None)` when it does not exist.
pub fn read_store(path: &Path) -> Result<Option<CalibrationStore>, String> {
    match std::fs::read_to_string(path) {
        Ok(text) => CalibrationStore::from_json(&text)
            .map(Some)
            .map_err(|e| format!("calibration file {}: {e}", path.display())),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(format!(
            "cannot read calibration file {}: {e}",
            path.display()
        )),
    }
}

/// Writes the calibration file atomically (a temporary file beside it, synced, then renamed), so
/// that a crash leaves the old file or the new one, never half of one.
pub fn write_store(path: &Path, store: &CalibrationStore) -> Result<(), String> {
    use std::io::Write as _;
    let tmp = path.with_extension("json.tmp");
    let write = || -> std::io::Result<()> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)?;
        }
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(store.to_json().as_bytes())?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    };
    write().map_err(|e| format!("cannot write calibration file {}: {e}", path.display()))
}

/// What the node last published on each uncertain-parameter topic, to recognise its own echoes
/// (a node's subscription may receive its own publication).
#[derive(Debug, Default)]
pub struct Echoes {
    published: HashMap<UncertainParameter, (f64, f64)>,
}

impl Echoes {
    /// Remembers a publication of (scale, deviation) on the topic of `p`.
    pub fn published(&mut self, p: UncertainParameter, scale: f64, deviation: f64) {
        self.published.insert(p, (scale, deviation));
    }

    /// Whether an update received on the topic of `p` is the node's own publication (and forgets
    /// it: the same values sent later by someone else count).
    pub fn is_echo(&mut self, p: UncertainParameter, scale: f64, deviation: f64) -> bool {
        if self.published.get(&p) == Some(&(scale, deviation)) {
            self.published.remove(&p);
            true
        } else {
            false
        }
    }
}
