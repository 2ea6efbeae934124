//! The calibration's side of the event loop: the Trigger services, the rebuild worker's results
//! (new bands, calibrations and their refusals), their publications on `~/calibration` and the
//! uncertain-parameter topics, and the calibration's `/diagnostics` status.

use std::path::Path;

use ros2_client::ParameterValue;

use super::{Changes, EventLoop};
use crate::host::calibration_file::write_store;
use crate::host::trigger::TriggerCommand;
use crate::msgs::TriggerResponse;
use crate::msgs::UncertainParameter as UncertainParameterMsg;
use crate::node::commissioning::Commissioner;
use crate::node::worker::WorkerEvent;
use crate::ros_args::LogLevel;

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

/// The calibration's `/diagnostics` status: OK when calibrated or learning, WARN after a refusal
/// or a file error.
pub(crate) fn calibration_status(
    c: &Commissioner,
    fqn: &str,
    hardware_id: &str,
    file_error: Option<&str>,
) -> crate::msgs::DiagnosticStatus {
    use crate::msgs::{DiagnosticStatus, KeyValue};
    let kv = |k: &str, v: String| KeyValue {
        key: k.into(),
        value: v,
    };
    let cov = c.bins().coverage();
    let (attempts, refused, seconds) = c.attempts();
    let refused_last =
        c.message().starts_with("calibration refused") || c.message().contains("failed");
    DiagnosticStatus {
        level: if file_error.is_some() || refused_last {
            DiagnosticStatus::WARN
        } else {
            DiagnosticStatus::OK
        },
        name: format!("{fqn}: calibration"),
        message: match file_error {
            Some(e) => format!("{}; {e}", c.message()),
            None => c.message().to_string(),
        },
        hardware_id: hardware_id.into(),
        values: vec![
            kv("state", format!("{:?}", c.phase())),
            kv("calibration_id", c.in_force().to_string()),
            kv("samples_gathered", cov.samples.to_string()),
            kv("samples_needed", c.requirements().min_samples.to_string()),
            kv(
                "span_gathered [r/min]",
                format!("{:.0}", crate::units::to_rpm((cov.high - cov.low).max(0.0))),
            ),
            kv(
                "span_needed [r/min]",
                format!("{:.0}", crate::units::to_rpm(c.requirements().min_span)),
            ),
            kv("attempts", attempts.to_string()),
            kv("refused", refused.to_string()),
            kv("last_calibration [s]", format!("{seconds:.2}")),
        ],
    }
}
