//! A gearbox on a host of its own: [`run`] puts a plain node together (`setup.rs`) and drives
//! its event loop (`event_loop/`), or hands a managed one to `managed.rs`; [`serve_plain`] serves
//! a plain node whose core is built on a given [`Host`] (one process alone, or one gearbox of a
//! container, `container.rs`); [`NodeThread`] runs [`run`] on a thread of its own.

use std::future::Future;
use std::sync::Arc;

use tokio::sync::mpsc;

use super::dds::{context_with_types, NodeError};
use super::event::Event;
use super::event_loop::EventLoop;
use super::setup::{build_core, make_node, wire, Core};
use super::start::{prepare, Host, Start, NODE_WORKERS};
use crate::node::band::BandModelBuilder;
use crate::node::launch::Launch;
use crate::node::pool::WorkerPool;

/// Runs the node until `shutdown` resolves (or, managed, until its `shutdown` transition). A
/// plain node builds its first surrogate before it appears on the network (a failure there is
/// an error); a managed one appears Unconfigured and builds at `configure`. Later rebuilds run
/// on a worker pool of its own ([`NODE_WORKERS`] threads).
///
/// The future is not `Send` (ros2-client's subscription streams are not): drive it with
/// `Runtime::block_on` (or inside a `LocalSet`); it runs its own tasks on a `LocalSet`.
pub async fn run(
    launch: Launch,
    builder: Arc<dyn BandModelBuilder>,
    shutdown: impl Future<Output = ()>,
) -> Result<(), NodeError> {
    tokio::task::LocalSet::new()
        .run_until(run_local(launch, builder, shutdown))
        .await
}

async fn run_local(
    launch: Launch,
    builder: Arc<dyn BandModelBuilder>,
    shutdown: impl Future<Output = ()>,
) -> Result<(), NodeError> {
    let pool = WorkerPool::new(NODE_WORKERS).map_err(NodeError::Surrogate)?;
    let start = prepare(launch, builder, pool)?;
    if start.launch.managed {
        return crate::host::managed::run_managed(start, shutdown).await;
    }
    let (tx, rx) = mpsc::unbounded_channel::<Event>();
    let l = &start.launch;
    let core = build_core(
        &start.pool,
        &start.builder,
        &l.settings,
        &l.calibration,
        &tx,
    )?;
    let (ctx, types) = context_with_types(&l.env, &start.security)?;
    let qos_watch = crate::host::setup::watch_qos(ctx.domain_participant(), tx.clone());
    let host = Host {
        ctx,
        types,
        pool: start.pool.clone(),
    };
    let r = serve_plain(&host, start, core, tx, rx, shutdown, None).await;
    qos_watch.abort();
    r
}

/// A plain node on `host` whose core is built: creates it on the participant, wires its topics
/// and services, and serves until `shutdown` resolves. `ready` is told (with the node's full
/// name) once it serves.
pub(crate) async fn serve_plain(
    host: &Host,
    start: Start,
    core: Core,
    tx: mpsc::UnboundedSender<Event>,
    mut rx: mpsc::UnboundedReceiver<Event>,
    shutdown: impl Future<Output = ()>,
    ready: Option<tokio::sync::oneshot::Sender<String>>,
) -> Result<(), NodeError> {
    let l = &start.launch;
    let (mut node, _shared) = make_node(&host.ctx, &host.types, &l.names, &l.settings, l.log, &tx)?;
    let wiring = wire(&start, &mut node, &tx)?;
    drop(tx);
    let fqn = l.names.fqn();
    let mut el = EventLoop::assemble(node, core, wiring, start, false);
    el.start().await;
    if let Some(r) = ready {
        let _ = r.send(fqn);
    }
    let mut shutdown = std::pin::pin!(shutdown);
    el.serve(&mut rx, &mut shutdown, None).await;
    el.info("shutting down");
    Ok(())
}

/// The node on a thread and tokio runtime of its own, stopped by [`NodeThread::stop`] or on drop.
/// (ros2-client subscriptions are not `Sync`, so [`run`] is driven by `block_on` on this thread.)
pub struct NodeThread {
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    thread: Option<std::thread::JoinHandle<Result<(), NodeError>>>,
}

impl NodeThread {
    /// Starts [`run`] for `launch` on a new thread named `node`.
    pub fn spawn(launch: Launch, builder: Arc<dyn BandModelBuilder>) -> std::io::Result<Self> {
        let (stop, stop_rx) = tokio::sync::oneshot::channel::<()>();
        let thread = std::thread::Builder::new()
            .name("node".into())
            .spawn(move || {
                let rt = tokio::runtime::Builder::new_multi_thread()
                    .worker_threads(2)
                    .enable_all()
                    .build()
                    .map_err(|e| NodeError::Dds(format!("tokio runtime: {e}")))?;
                rt.block_on(run(launch, builder, async {
                    let _ = stop_rx.await;
                }))
            })?;
        Ok(Self {
            stop: Some(stop),
            thread: Some(thread),
        })
    }

    /// Stops the node and waits for it; the node's own error if it failed.
    pub fn stop(mut self) -> Result<(), NodeError> {
        self.shutdown()
    }

    fn shutdown(&mut self) -> Result<(), NodeError> {
        if let Some(s) = self.stop.take() {
            let _ = s.send(());
        }
        match self.thread.take().map(|t| t.join()) {
            Some(Ok(r)) => r,
            Some(Err(_)) => Err(NodeError::Dds("the node thread panicked".into())),
            None => Ok(()),
        }
    }
}

impl Drop for NodeThread {
    fn drop(&mut self) {
        let _ = self.shutdown();
    }
}
