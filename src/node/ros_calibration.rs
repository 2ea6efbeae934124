//! The calibration's side of the node over DDS: the `std_srvs/Trigger` services that start a new
//! calibration and restore the previous one, the calibration file (read at start-up, written
//! atomically at every change), and the publications of a calibration on `~/calibration` and on
//! the uncertain-parameter topics (with the node's own echoes recognised).

use std::collections::HashMap;
use std::path::Path;

use ros2_client::{Message, Node, ServiceTypeName};
use tokio::sync::{mpsc, oneshot};

use crate::calibration::CalibrationStore;
use crate::msgs::UncertainParameter as UncertainParameterMsg;
use crate::msgs::{TriggerRequest, TriggerResponse};
use crate::node::band::UncertainParameter;
use crate::node::ros_loop::{Changes, EventLoop};
use crate::node::ros_service::forward_service;
use crate::node::worker::WorkerEvent;
use crate::ros_args::LogLevel;
use ros2_client::ParameterValue;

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

/// The calibration's side of the event loop: the Trigger services, and the rebuild worker's
/// results (new bands, calibrations and their refusals).
impl EventLoop {
    pub(crate) async fn on_command(
        &mut self,
        command: TriggerCommand,
        ch: &mut Changes,
    ) -> TriggerResponse {
        let prior = self.monitor.settings().uncertain_params();
        let ok = |message: String| TriggerResponse {
            success: true,
            message,
        };
        match command {
            TriggerCommand::CalibrationStart => {
                // Asking for a calibration is learn mode: `ros2 param get … calibration.
                // commissioning` says `learn` while the node learns, and after.
                let learn = crate::config::node::Commissioning::Learn;
                if self.monitor.settings().calibration.commissioning != learn {
                    let v = crate::ros_args::ParamValue::String(learn.name().into());
                    if self
                        .monitor
                        .on_param("calibration.commissioning", &v)
                        .is_ok()
                    {
                        self.commissioner.set_mode(learn);
                        let _ = self.node.set_parameter(
                            "calibration.commissioning",
                            ParameterValue::String(learn.name().into()),
                        );
                    }
                }
                self.rebuilder.submit(self.commissioner.start(&prior));
                if let Some(tr) = &mut self.tracking {
                    tr.uncalibrated();
                }
                self.requested = prior;
                ch.calibration = true;
                self.info("calibration/start: learning again; the prior band serves meanwhile");
                ok("learning: the prior band serves until the new calibration is ready".into())
            }
            TriggerCommand::CalibrationRestore => match self.commissioner.restore() {
                Ok((job, _)) => {
                    self.rebuilder.submit(job);
                    self.save();
                    ch.calibration = true;
                    self.info("calibration/restore: the previous calibration serves again");
                    ok("restoring the previous calibration".into())
                }
                Err(e) => TriggerResponse {
                    success: false,
                    message: e,
                },
            },
            TriggerCommand::Acknowledge => {
                let before = self.monitor.verdict();
                self.acknowledge(ch).await;
                let after = self.monitor.verdict();
                ok(if before.latched && !after.latched {
                    format!("acknowledged: alarm {:?} → {:?}", before.state, after.state)
                } else {
                    format!(
                        "nothing latched to acknowledge (alarm {:?}; a latch clears only once the condition has)",
                        after.state
                    )
                })
            }
        }
    }

    pub(crate) async fn on_worker(&mut self, ev: WorkerEvent, ch: &mut Changes) {
        match &ev {
            WorkerEvent::PriorBuilt { id, .. } => {
                self.info(&format!("surrogate {id} in force (prior band)"))
            }
            WorkerEvent::Calibrated {
                id, calibration_id, ..
            } => self.info(&format!(
                "calibration {calibration_id} in force (surrogate {id}): {}",
                self.commissioner.message()
            )),
            WorkerEvent::CalibrationRefused { .. } => self.warn(&format!(
                "calibration refused: {}",
                self.commissioner.message()
            )),
            WorkerEvent::Failed { job, reason, .. } => self.log.log(
                LogLevel::Error,
                self.stamp(),
                &format!("{job} failed, the band in force stays: {reason}"),
            ),
        }
        // A failed prior band: its change is taken back, so that a later valid update is not
        // built with the value that failed, and `ros2 param get` shows the settings in force.
        if let (
            WorkerEvent::Failed {
                prior: Some(failed),
                ..
            },
            Some(in_force),
        ) = (&ev, self.rebuilder.status().params)
        {
            for k in self.monitor.revert_failed(failed, &in_force) {
                let p = in_force.get(k);
                let _ = self.node.set_parameter(
                    &format!("{}.scale", k.name()),
                    ParameterValue::Double(p.scale),
                );
                let _ = self.node.set_parameter(
                    &format!("{}.deviation", k.name()),
                    ParameterValue::Double(p.deviation),
                );
            }
            self.requested = in_force;
        }
        let changes = self.commissioner.on_event(&ev);
        if changes.store {
            self.save();
        }
        if changes.calibrated {
            if let Some(tr) = &mut self.tracking {
                tr.calibrated(
                    &self.commissioner.posterior_parameters(),
                    self.commissioner.in_force(),
                );
            }
            for (k, scale, deviation) in self.commissioner.posterior_parameters() {
                self.echoes.published(k, scale, deviation);
                if let Some(p) = self.pubs.uncertain.get(&k) {
                    let _ = p
                        .async_publish(UncertainParameterMsg {
                            header: self.header(),
                            scale,
                            deviation,
                        })
                        .await;
                }
            }
        }
        ch.calibration = true;
    }

    /// Writes the calibration store to the calibration file (if set), recording a failure for
    /// the diagnostics.
    pub(crate) fn save(&mut self) {
        let file = &self.monitor.settings().calibration.file;
        if file.is_empty() {
            return;
        }
        self.calibration_error = write_store(Path::new(file), self.commissioner.store()).err();
        if let Some(e) = &self.calibration_error {
            self.log.log(LogLevel::Error, self.stamp(), e);
        }
    }
}
