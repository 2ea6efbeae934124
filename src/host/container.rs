//! A container of gearboxes (docs/design.md §Fleet): one process, one DDS participant, one
//! runtime thread and one worker pool carrying many gearboxes, each a full node of its own (name,
//! namespace, parameters and their services, topics, alarm journal, calibration,
//! commissioning), as rclcpp_components' component container carries components.
//!
//! The container is itself a node (`/ComponentManager` unless named otherwise) serving
//! composition_interfaces' `~/_container/load_node`, `~/_container/unload_node` and
//! `~/_container/list_nodes`, which is what `ros2 component load/unload/list` call. A load
//! names the package `gearbox_monitor` and the plugin [`PLUGIN`]; its `node_name`,
//! `node_namespace`, `remap_rules`, `parameters` and `log_level` apply to the new gearbox as
//! they would to a component, and the extra argument `config` (`ros2 component load … -e
//! config:=gb07.yaml`) names its configuration file (the built-in one without it).
//!
//! What one gearbox does cannot stall the others: its configuration is read and its surrogate
//! built on a blocking thread (a failure answers that load, or is reported at start-up, and
//! nothing else changes); its event loop is a task of its own on the shared runtime thread,
//! which tokio's budget makes yield to the others; its rebuilds, calibrations and diagnoses queue
//! on the pool, one at a time per gearbox.

use std::cell::RefCell;
use std::collections::BTreeMap;
use std::future::Future;
use std::path::PathBuf;
use std::rc::Rc;
use std::sync::Arc;
use std::time::Instant;

use futures::StreamExt;
use ros2_client::parameters::raw::Parameter as RawParameter;
use ros2_client::{NodeName, NodeOptions, ServiceTypeName};
use serde::{Deserialize, Serialize};
use tokio::sync::{mpsc, oneshot};

use crate::host::dds::{context_with_types, dds, from_ros, NodeError};
use crate::host::event::Event;
use crate::host::plain::serve_plain;
use crate::host::service::forward_service;
use crate::host::setup::build_core;
use crate::host::start::{prepare, Host};
use crate::node::band::BandModelBuilder;
use crate::node::launch::Launch;
use crate::node::pool::WorkerPool;
use crate::ros_args::{LogLevel, LogSettings, NameResolver, ParamValue, RosEnv};
use crate::security::SecurityRequest;

/// The package a load must name.
pub const PACKAGE: &str = "gearbox_monitor";
/// The one plugin the container loads: a gearbox monitor.
pub const PLUGIN: &str = "gearbox_monitor::GearboxMonitor";

/// `composition_interfaces/srv/LoadNode` request.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct LoadNodeRequest {
    pub package_name: String,
    pub plugin_name: String,
    pub node_name: String,
    pub node_namespace: String,
    /// rcl_interfaces/Log level (0: the container's).
    pub log_level: u8,
    pub remap_rules: Vec<String>,
    pub parameters: Vec<RawParameter>,
    pub extra_arguments: Vec<RawParameter>,
}

/// `composition_interfaces/srv/LoadNode` response.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct LoadNodeResponse {
    pub success: bool,
    pub error_message: String,
    pub full_node_name: String,
    pub unique_id: u64,
}

/// `composition_interfaces/srv/UnloadNode` request.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct UnloadNodeRequest {
    pub unique_id: u64,
}

/// `composition_interfaces/srv/UnloadNode` response.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct UnloadNodeResponse {
    pub success: bool,
    pub error_message: String,
}

/// `composition_interfaces/srv/ListNodes` request (empty: CDR needs one member).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct ListNodesRequest {
    pub structure_needs_at_least_one_member: u8,
}

/// `composition_interfaces/srv/ListNodes` response.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct ListNodesResponse {
    pub full_node_names: Vec<String>,
    pub unique_ids: Vec<u64>,
}

impl ros2_client::Message for LoadNodeRequest {}
impl ros2_client::Message for LoadNodeResponse {}
impl ros2_client::Message for UnloadNodeRequest {}
impl ros2_client::Message for UnloadNodeResponse {}
impl ros2_client::Message for ListNodesRequest {}
impl ros2_client::Message for ListNodesResponse {}

/// One gearbox to load: what a fleet file entry or a `load_node` call says.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GearboxSpec {
    /// Its node name (None: its configuration's).
    pub name: Option<String>,
    /// Its namespace (None: its configuration's).
    pub namespace: Option<String>,
    /// Its configuration file (None: the built-in configuration).
    pub config: Option<PathBuf>,
    /// Parameter overrides, in order (as `-p`).
    pub params: Vec<(String, ParamValue)>,
    /// Remap rules (as `-r`).
    pub remaps: Vec<String>,
    /// Its log level (None: the container's).
    pub log_level: Option<LogLevel>,
}

/// A gearbox ready to serve: its launch and its (shared) builder, and a line on where the
/// builder came from.
pub struct Loaded {
    pub launch: Launch,
    pub builder: Arc<dyn BandModelBuilder>,
    pub note: String,
}

/// Turns a spec into a gearbox (reads its configuration, gets its builder): blocking, run on a
/// blocking thread.
pub type Loader = Arc<dyn Fn(&GearboxSpec) -> Result<Loaded, String> + Send + Sync>;

/// Everything the container starts with.
pub struct ContainerLaunch {
    pub names: NameResolver,
    pub env: RosEnv,
    pub security: SecurityRequest,
    pub log: LogSettings,
    /// Threads of the worker pool [-].
    pub workers: usize,
    /// Gearboxes loaded at start-up, in order.
    pub gearboxes: Vec<GearboxSpec>,
    /// How many of them are loaded at once [-].
    pub parallel_loads: usize,
    /// Called once, when every gearbox loaded at start-up serves (the `ready` line).
    pub on_ready: Option<Box<dyn FnOnce()>>,
}

/// A gearbox in the container.
struct Running {
    fqn: String,
    stop: oneshot::Sender<()>,
    done: tokio::task::JoinHandle<Result<(), NodeError>>,
}

#[derive(Default)]
struct Registry {
    next_id: u64,
    running: BTreeMap<u64, Running>,
    /// Names being loaded (a second load of one of them is refused).
    loading: Vec<String>,
}

type Shared = Rc<RefCell<Registry>>;

/// What the services ask of the container.
enum Ask {
    Load(LoadNodeRequest, oneshot::Sender<LoadNodeResponse>),
    Unload(UnloadNodeRequest, oneshot::Sender<UnloadNodeResponse>),
    List(oneshot::Sender<ListNodesResponse>),
}

/// The spec of a `load_node` call, or why it is refused.
pub fn spec_of(req: &LoadNodeRequest) -> Result<GearboxSpec, String> {
    if req.package_name != PACKAGE || req.plugin_name != PLUGIN {
        return Err(format!(
            "package `{}` plugin `{}`: this container loads only package `{PACKAGE}` plugin `{PLUGIN}`",
            req.package_name, req.plugin_name
        ));
    }
    let log_level = match req.log_level {
        0 => None,
        l => Some(
            LogLevel::ALL
                .into_iter()
                .find(|x| x.code() == l)
                .ok_or_else(|| format!("log_level = {l}: not an rcl_interfaces/Log level"))?,
        ),
    };
    let params = req
        .parameters
        .iter()
        .map(|p| {
            let v = from_ros(&ros2_client::parameters::Parameter::from(p.clone()).value)
                .ok_or_else(|| format!("parameter `{}`: no value, or a byte array", p.name))?;
            Ok((p.name.clone(), v))
        })
        .collect::<Result<Vec<_>, String>>()?;
    let mut config = None;
    for a in &req.extra_arguments {
        match (
            a.name.as_str(),
            from_ros(&ros2_client::parameters::Parameter::from(a.clone()).value),
        ) {
            ("config", Some(ParamValue::String(p))) if !p.is_empty() => {
                config = Some(PathBuf::from(p))
            }
            ("config", v) => {
                return Err(format!(
                    "extra argument `config` = {v:?}: needs a configuration file's path"
                ))
            }
            // Components in one process: ours never publish to each other.
            ("use_intra_process_comms", Some(ParamValue::Bool(_))) => {}
            (other, _) => {
                return Err(format!(
                    "extra argument `{other}`: not known (`config`, `use_intra_process_comms`)"
                ))
            }
        }
    }
    let opt = |s: &str| (!s.is_empty()).then(|| s.to_string());
    Ok(GearboxSpec {
        name: opt(&req.node_name),
        namespace: opt(&req.node_namespace),
        config,
        params,
        remaps: req.remap_rules.clone(),
        log_level,
    })
}

/// Runs the container until `shutdown` resolves: loads `c.gearboxes` (reporting each failure),
/// says `ready` on stderr once every one that loaded serves, then serves the composition
/// services. Drive it as [`crate::host::plain::run`] (not `Send`).
pub async fn run_container(
    c: ContainerLaunch,
    loader: Loader,
    shutdown: impl Future<Output = ()>,
) -> Result<(), NodeError> {
    tokio::task::LocalSet::new()
        .run_until(run_local(c, loader, shutdown))
        .await
}

async fn run_local(
    c: ContainerLaunch,
    loader: Loader,
    shutdown: impl Future<Output = ()>,
) -> Result<(), NodeError> {
    let t0 = Instant::now();
    let security = crate::security::resolve(&c.security, cfg!(feature = "security"))
        .map_err(|e| NodeError::Security(e.to_string()))?;
    let (ctx, types) = context_with_types(&c.env, &security)?;
    let pool = WorkerPool::new(c.workers).map_err(NodeError::Surrogate)?;
    let host = Host { ctx, types, pool };
    let fqn = c.names.fqn();
    let name =
        NodeName::new(&c.names.namespace, &c.names.node_name).map_err(|e| NodeError::Name {
            name: fqn.clone(),
            reason: format!("{e:?}"),
        })?;
    let mut node = host
        .ctx
        .new_node(name, NodeOptions::new().enable_rosout(c.log.rosout))
        .map_err(dds("container node"))?;
    let (atx, mut arx) = mpsc::unbounded_channel::<Ask>();
    let base = format!("{}/_container", fqn.trim_end_matches('/'));
    let ty = |n: &str| ServiceTypeName::new("composition_interfaces", n);
    forward_service(
        &mut node,
        &format!("{base}/load_node"),
        ty("LoadNode"),
        atx.clone(),
        Ask::Load,
        None,
    )
    .map_err(NodeError::Dds)?;
    forward_service(
        &mut node,
        &format!("{base}/unload_node"),
        ty("UnloadNode"),
        atx.clone(),
        Ask::Unload,
        None,
    )
    .map_err(NodeError::Dds)?;
    forward_service(
        &mut node,
        &format!("{base}/list_nodes"),
        ty("ListNodes"),
        atx,
        |_: ListNodesRequest, r| Ask::List(r),
        None,
    )
    .map_err(NodeError::Dds)?;
    crate::host::type_description::serve_type_description(&mut node, &fqn, host.types.clone())
        .map_err(NodeError::Dds)?;
    let registry: Shared = Rc::default();

    // The fleet: a few loads at a time, each failure said and skipped.
    let total = c.gearboxes.len();
    let mut loads = futures::stream::iter(c.gearboxes.into_iter().map(|spec| {
        let (host, registry, loader) = (host.clone(), registry.clone(), loader.clone());
        async move { (spec.clone(), load(&host, &registry, &loader, spec).await) }
    }))
    .buffer_unordered(c.parallel_loads.max(1));
    let mut failed = Vec::new();
    let mut shutdown = std::pin::pin!(shutdown);
    loop {
        tokio::select! {
            _ = &mut shutdown => return stop_all(&registry).await,
            next = loads.next() => match next {
                None => break,
                Some((_, Ok((_, fqn, note)))) => tell(&format!("{fqn}: serving ({note})")),
                Some((spec, Err(e))) => {
                    let who = spec_name(&spec);
                    tell(&format!("{who} ({}): not loaded: {e}", spec_where(&spec)));
                    failed.push(who);
                }
            },
        }
    }
    drop(loads);
    let serving = registry.borrow().running.len();
    tell(&format!(
        "container {fqn} on domain {}{}: ready: {serving} of {total} gearboxes serving in {:.2} s{}",
        c.env.domain_id,
        if c.env.localhost_only() {
            ", localhost only"
        } else {
            ""
        },
        t0.elapsed().as_secs_f64(),
        match failed.len() {
            0 => String::new(),
            n if n <= 8 => format!("; not loaded: {}", failed.join(", ")),
            n => format!("; not loaded: {} and {} more", failed[..8].join(", "), n - 8),
        }
    ));
    if let Some(on_ready) = c.on_ready {
        on_ready();
    }
    loop {
        tokio::select! {
            _ = &mut shutdown => break,
            ask = arx.recv() => match ask {
                None => break,
                Some(Ask::List(reply)) => {
                    let r = registry.borrow();
                    let _ = reply.send(ListNodesResponse {
                        full_node_names: r.running.values().map(|g| g.fqn.clone()).collect(),
                        unique_ids: r.running.keys().copied().collect(),
                    });
                }
                Some(Ask::Load(req, reply)) => {
                    let (host, registry, loader) = (host.clone(), registry.clone(), loader.clone());
                    tokio::task::spawn_local(async move {
                        let r = match spec_of(&req) {
                            Err(e) => Err(e),
                            Ok(spec) => load(&host, &registry, &loader, spec).await,
                        };
                        let resp = match r {
                            Ok((id, fqn, note)) => {
                                tell(&format!("{fqn}: loaded as {id} ({note})"));
                                LoadNodeResponse {
                                    success: true,
                                    error_message: String::new(),
                                    full_node_name: fqn,
                                    unique_id: id,
                                }
                            }
                            Err(e) => {
                                tell(&format!("load_node refused: {e}"));
                                LoadNodeResponse {
                                    success: false,
                                    error_message: e,
                                    ..Default::default()
                                }
                            }
                        };
                        let _ = reply.send(resp);
                    });
                }
                Some(Ask::Unload(req, reply)) => {
                    let gone = registry.borrow_mut().running.remove(&req.unique_id);
                    tokio::task::spawn_local(async move {
                        let resp = match gone {
                            None => UnloadNodeResponse {
                                success: false,
                                error_message: format!("No node found with unique_id: {}", req.unique_id),
                            },
                            Some(g) => {
                                let fqn = g.fqn.clone();
                                let r = finish(g).await;
                                tell(&format!("{fqn}: unloaded{}", r.as_ref().err().map(|e| format!(" (it had failed: {e})")).unwrap_or_default()));
                                UnloadNodeResponse { success: true, error_message: String::new() }
                            }
                        };
                        let _ = reply.send(resp);
                    });
                }
            },
        }
    }
    stop_all(&registry).await
}

fn tell(line: &str) {
    eprintln!("gearbox_monitor: {line}");
}

/// A gearbox as its spec names it (its namespace and name, as far as given).
fn spec_name(s: &GearboxSpec) -> String {
    match (&s.namespace, &s.name) {
        (Some(ns), Some(n)) => format!("{}/{n}", ns.trim_end_matches('/')),
        (Some(ns), None) => ns.clone(),
        (None, Some(n)) => n.clone(),
        (None, None) => "a gearbox".into(),
    }
}

fn spec_where(s: &GearboxSpec) -> String {
    match &s.config {
        Some(p) => p.display().to_string(),
        None => "built-in configuration".into(),
    }
}

/// Loads `spec`: its builder on a blocking thread, its core likewise, then its node on the
/// participant; answers once it serves, with its unique id, full name and the builder's origin.
async fn load(
    host: &Host,
    registry: &Shared,
    loader: &Loader,
    spec: GearboxSpec,
) -> Result<(u64, String, String), String> {
    let l = loader.clone();
    let loaded = tokio::task::spawn_blocking(move || l(&spec))
        .await
        .map_err(|e| format!("the loading thread: {e}"))??;
    let fqn = loaded.launch.names.fqn();
    {
        let mut r = registry.borrow_mut();
        if r.running.values().any(|g| g.fqn == fqn) || r.loading.contains(&fqn) {
            return Err(format!("a node named {fqn} is already in this container"));
        }
        r.loading.push(fqn.clone());
    }
    let result = start(host, loaded).await;
    let mut r = registry.borrow_mut();
    r.loading.retain(|n| *n != fqn);
    let (running, note) = result?;
    r.next_id += 1;
    let id = r.next_id;
    r.running.insert(id, running);
    Ok((id, fqn, note))
}

async fn start(host: &Host, loaded: Loaded) -> Result<(Running, String), String> {
    let Loaded {
        launch,
        builder,
        note,
    } = loaded;
    let fqn = launch.names.fqn();
    let start = prepare(launch, builder, host.pool.clone()).map_err(|e| e.to_string())?;
    let (tx, rx) = mpsc::unbounded_channel::<Event>();
    let (p, b, s, cal, txc) = (
        start.pool.clone(),
        start.builder.clone(),
        start.launch.settings.clone(),
        start.launch.calibration,
        tx.clone(),
    );
    let core = tokio::task::spawn_blocking(move || build_core(&p, &b, &s, &cal, &txc))
        .await
        .map_err(|e| format!("the build thread: {e}"))?
        .map_err(|e| e.to_string())?;
    let (ready, is_ready) = oneshot::channel();
    let (stop, stopped) = oneshot::channel::<()>();
    let h = host.clone();
    let done = tokio::task::spawn_local(async move {
        serve_plain(
            &h,
            start,
            core,
            tx,
            rx,
            async {
                let _ = stopped.await;
            },
            Some(ready),
        )
        .await
    });
    match is_ready.await {
        Ok(_) => Ok((Running { fqn, stop, done }, note)),
        Err(_) => Err(match done.await {
            Ok(Err(e)) => e.to_string(),
            Ok(Ok(())) => "it stopped before it served".into(),
            Err(e) => format!("it panicked: {e}"),
        }),
    }
}

/// Stops a gearbox and waits for it (its node leaves the graph).
async fn finish(g: Running) -> Result<(), String> {
    let _ = g.stop.send(());
    match g.done.await {
        Ok(r) => r.map_err(|e| e.to_string()),
        Err(e) => Err(format!("it panicked: {e}")),
    }
}

async fn stop_all(registry: &Shared) -> Result<(), NodeError> {
    let all: Vec<Running> = std::mem::take(&mut registry.borrow_mut().running)
        .into_values()
        .collect();
    for g in all {
        let fqn = g.fqn.clone();
        if let Err(e) = finish(g).await {
            tell(&format!("{fqn}: {e}"));
        }
    }
    Ok(())
}
