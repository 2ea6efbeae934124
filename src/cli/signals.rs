//! The signals that stop a node or a container: SIGINT (Ctrl-C), SIGTERM, SIGHUP.

use anyhow::Context;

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
