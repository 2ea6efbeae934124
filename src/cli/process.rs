//! What a node or container process sets up first: RustDDS's log records into the node's log,
//! and the signals that stop it (SIGINT, SIGTERM, SIGHUP).

use std::collections::HashMap;

use anyhow::Context;

use crate::host::dds_log;
use crate::ros_args::RosArgs;

/// RustDDS's own records into the node's log: curated unless `--log-level rustdds:=L`;
/// `GEARBOX_DDS_DEBUG_LOG` gives a developer all of them.
pub fn install_dds_log(ros: &RosArgs, env: &HashMap<String, String>) {
    dds_log::install(
        ros.own_level_of(dds_log::LOGGER)
            .map_or(dds_log::Pass::Curated, dds_log::Pass::AtLeast),
        ros.stdout_logs,
        env.get("GEARBOX_DDS_DEBUG_LOG").map(String::as_str),
    );
}

/// Resolves with the signal's name at the first SIGINT, SIGTERM or SIGHUP. The handlers are
/// installed when this is called, so a signal that arrives before the future is polled is kept.
pub fn stop_signal() -> anyhow::Result<impl std::future::Future<Output = &'static str>> {
    use tokio::signal::unix::{signal, SignalKind};
    let handler = |kind: SignalKind, name: &str| {
        signal(kind).with_context(|| format!("installing the {name} handler"))
    };
    let mut int = handler(SignalKind::interrupt(), "SIGINT")?;
    let mut term = handler(SignalKind::terminate(), "SIGTERM")?;
    let mut hup = handler(SignalKind::hangup(), "SIGHUP")?;
    Ok(async move {
        tokio::select! {
            _ = int.recv() => "SIGINT",
            _ = term.recv() => "SIGTERM",
            _ = hup.recv() => "SIGHUP",
        }
    })
}
