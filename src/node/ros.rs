//! The node over DDS (ros2-client + tokio): a Context honouring the environment, the QoS of its
//! topics, and [`run`], which puts a plain node together (`src/node/ros_setup.rs`) and drives
//! its event loop (`src/node/ros_loop.rs`), or hands a managed one to `src/node/ros_managed.rs`.
//! The parameter services are ours (`src/node/ros_params.rs`: descriptions, ranges, read-only),
//! the lifecycle services too (`src/node/ros_lifecycle.rs`).
//!
//! Topics (relative names resolve in the node's namespace, `~/` under the node; all remappable):
//!
//! | topic | type | QoS |
//! |---|---|---|
//! | `shaft_speed` (in) | std_msgs/Float64 or gearbox_monitor_msgs/ShaftSpeed (`speed_type`) [rad/s or r/min] | best-effort |
//! | `/clock` (in) | rosgraph_msgs/Clock, the node's time with `use_sim_time` | best-effort |
//! | `vibration/measured` (in) | std_msgs/Float64 or gearbox_monitor_msgs/Measurement [m] | best-effort |
//! | `uncertain/{mesh_stiffness,bearing_stiffness,bearing_damping}` (in) | gearbox_monitor_msgs/UncertainParameter | reliable, transient-local |
//! | `vibration/waveform` (in, with tracked channels) | gearbox_monitor_msgs/Waveform [m, m/s or m/s²] | reliable |
//! | `keyphasor` (in, with tracked channels) | gearbox_monitor_msgs/Keyphasor | reliable |
//! | `~/acknowledge` (in) | std_msgs/Empty | reliable |
//! | `~/acknowledge` (service) | std_srvs/Trigger: acknowledges, and says what it did | reliable |
//! | `~/prediction` (out) | gearbox_monitor_msgs/Prediction | reliable |
//! | `~/alarm` (out) | gearbox_monitor_msgs/AlarmState, at every change; a late joiner gets the state in force only (one writer) | reliable, transient-local, keep-last 1 |
//! | `~/alert` (out) | gearbox_monitor_msgs/Alert: the early warning ([`super::ros_alert`]), at every change and every diagnostics period | reliable, transient-local, keep-last 1 |
//! | `~/calibration` (out) | gearbox_monitor_msgs/Calibration | reliable, transient-local |
//! | `~/<channel>/tracked`, `~/<channel>/prediction` (out) | gearbox_monitor_msgs/OrderTrack, Prediction | reliable |
//! | `~/<channel>/alarm` (out) | gearbox_monitor_msgs/AlarmState | reliable, transient-local |
//! | `uncertain/*` (out, after a calibration) | gearbox_monitor_msgs/UncertainParameter | reliable, transient-local |
//! | `~/calibration/start`, `~/calibration/restore` (services) | std_srvs/Trigger | reliable |
//! | `/diagnostics` (out) | diagnostic_msgs/DiagnosticArray, every `diagnostics_period` | reliable |
//! | `/rosout` (out) | rcl_interfaces/Log at `--log-level` and above ([`super::logger`]) | rcl's (keep-last 1000, lifespan 10 s) |
//! | `~/get_type_description` (service) | type_description_interfaces/GetTypeDescription ([`super::ros_types`]) | reliable |

use std::future::Future;
use std::net::Ipv4Addr;
use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use ros2_client::dds::rustdds::DomainParticipantBuilder;
use ros2_client::qos::{Durability, History, WhenFull};
use ros2_client::{Context, Name, ParameterValue, QosProfile};
use tokio::sync::mpsc;

use crate::msgs::Time;
use crate::node::band::BandModelBuilder;
use crate::node::clock::{NodeClock, TimeSource};
use crate::node::commissioning::Commissioner;
use crate::node::journal::{Journal, Recovered};
use crate::node::launch::Launch;
use crate::node::pool::WorkerPool;
use crate::node::ros_loop::{Event, EventLoop};
use crate::node::ros_setup::{build_core, make_node, wire, Core};
use crate::node::ros_types::TypesInUse;
use crate::ros_args::{ParamValue, RosEnv};
use crate::security::Resolved;

/// Why the node could not start or had to stop.
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    #[error("DDS: {0}")]
    Dds(String),
    #[error("topic or node name `{name}`: {reason}")]
    Name { name: String, reason: String },
    #[error("initial surrogate: {0}")]
    Surrogate(String),
    #[error("{0}")]
    Journal(String),
    /// DDS Security refused: enforced without a usable enclave, or an enclave RustDDS rejects.
    #[error("{0}")]
    Security(String),
}

pub(crate) fn dds<E: std::fmt::Debug>(what: &str) -> impl FnOnce(E) -> NodeError + '_ {
    move |e| NodeError::Dds(format!("{what}: {e:?}"))
}

/// The addresses of the `ROS_STATIC_PEERS` entries (`peers`), host names resolved; an entry
/// that does not resolve is refused with its name.
pub fn static_peer_addresses(peers: &[String]) -> Result<Vec<std::net::IpAddr>, NodeError> {
    use std::net::ToSocketAddrs;
    let mut out = Vec::new();
    for p in peers {
        let resolved: Vec<std::net::IpAddr> = match p.parse::<std::net::IpAddr>() {
            Ok(ip) => vec![ip],
            Err(_) => (p.as_str(), 0)
                .to_socket_addrs()
                .map_err(|e| NodeError::Dds(format!("ROS_STATIC_PEERS entry `{p}`: {e}")))?
                .map(|a| a.ip())
                .filter(std::net::IpAddr::is_ipv4)
                .collect(),
        };
        if resolved.is_empty() {
            return Err(NodeError::Dds(format!(
                "ROS_STATIC_PEERS entry `{p}`: no IPv4 address"
            )));
        }
        out.extend(resolved);
    }
    out.sort();
    out.dedup();
    Ok(out)
}

/// The local address this host sends to `peer` from (the route's source; no packet is sent),
/// unless that is loopback.
fn source_towards(peer: std::net::IpAddr) -> Option<std::net::IpAddr> {
    let any: std::net::IpAddr = Ipv4Addr::UNSPECIFIED.into();
    let s = std::net::UdpSocket::bind((any, 0)).ok()?;
    s.connect((peer, 7400)).ok()?;
    let ip = s.local_addr().ok()?.ip();
    (!ip.is_loopback()).then_some(ip)
}

/// A Context for the environment: domain id, and loopback only when `ROS_LOCALHOST_ONLY=1` or
/// `ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST|OFF`; `ROS_STATIC_PEERS` announced to (and, on
/// LOCALHOST, reachable from) unless OFF. No DDS Security.
pub fn context(env: &RosEnv) -> Result<Context, NodeError> {
    context_for(env, &Resolved::Off)
}

/// A Context for the environment, secured with the enclave of `security` when it is
/// [`Resolved::Secure`]: RustDDS's builtin plugins validate our identity and permissions here,
/// so an enclave they reject (a certificate of another CA, a tampered document) stops the node
/// before it joins the domain.
pub fn context_for(env: &RosEnv, security: &Resolved) -> Result<Context, NodeError> {
    context_with_types(env, security).map(|(ctx, _)| ctx)
}

/// [`context_for`], with the types its endpoints use: each endpoint carries its type's hash
/// (`ros2 topic info -v`), and the node describes those types on `~/get_type_description`
/// ([`super::ros_types`]).
pub fn context_with_types(
    env: &RosEnv,
    security: &Resolved,
) -> Result<(Context, TypesInUse), NodeError> {
    let mut b = DomainParticipantBuilder::new(env.domain_id);
    // ROS_STATIC_PEERS: announced to by unicast unless discovery is OFF; on LOCALHOST the
    // participant then also shows the address it reaches each peer from (else the peer would
    // answer to its own loopback).
    let peers = if env.discovery_range == crate::ros_args::DiscoveryRange::Off {
        Vec::new()
    } else {
        static_peer_addresses(&env.static_peers)?
    };
    if env.localhost_only() {
        let mut nets: Vec<std::net::IpAddr> = vec![Ipv4Addr::LOCALHOST.into()];
        nets.extend(peers.iter().filter_map(|&p| source_towards(p)));
        nets.sort();
        nets.dedup();
        b = b.with_only_networks(nets);
    }
    if !peers.is_empty() {
        b = b.with_static_peers(peers);
    }
    #[cfg(feature = "security")]
    if let Resolved::Secure(e) = security {
        use ros2_client::dds::rustdds::DomainParticipantSecurityConfigFiles as Files;
        // sros2 writes keys unencrypted (PKCS#8): no password.
        b = b.builtin_security(Files::with_ros_default_names(&e.dir, String::new()));
    }
    let dp = b.build().map_err(|err| match security {
        Resolved::Secure(e) => NodeError::Security(format!(
            "DDS Security: enclave `{}` ({}) refused: {err}",
            e.name,
            e.dir.display()
        )),
        _ => dds("domain participant")(err),
    })?;
    let types = TypesInUse::default();
    let ctx = Context::from_domain_participant_with_type_hashes(dp, Some(types.lookup()))
        .map_err(dds("context"))?;
    Ok((ctx, types))
}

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

/// Type names on the wire.
pub mod types {
    use ros2_client::MessageTypeName;
    pub fn float64() -> MessageTypeName {
        MessageTypeName::new("std_msgs", "Float64")
    }
    pub fn empty() -> MessageTypeName {
        MessageTypeName::new("std_msgs", "Empty")
    }
    pub fn clock() -> MessageTypeName {
        MessageTypeName::new("rosgraph_msgs", "Clock")
    }
    pub fn diagnostic_array() -> MessageTypeName {
        MessageTypeName::new("diagnostic_msgs", "DiagnosticArray")
    }
    pub fn ours(name: &str) -> MessageTypeName {
        MessageTypeName::new("gearbox_monitor_msgs", name)
    }
}

pub(crate) fn to_ros(v: &ParamValue) -> ParameterValue {
    match v.clone() {
        ParamValue::Bool(b) => ParameterValue::Boolean(b),
        ParamValue::Integer(i) => ParameterValue::Integer(i),
        ParamValue::Double(d) => ParameterValue::Double(d),
        ParamValue::String(s) => ParameterValue::String(s),
        ParamValue::BoolArray(a) => ParameterValue::BooleanArray(a),
        ParamValue::IntegerArray(a) => ParameterValue::IntegerArray(a),
        ParamValue::DoubleArray(a) => ParameterValue::DoubleArray(a),
        ParamValue::StringArray(a) => ParameterValue::StringArray(a),
    }
}

/// A parameter value as the node takes it from ros2-client (`None`: not set, or a byte array,
/// which no node parameter is). Public for the fuzz harness (fuzz/src/lib.rs).
pub fn from_ros(v: &ParameterValue) -> Option<ParamValue> {
    Some(match v.clone() {
        ParameterValue::Boolean(b) => ParamValue::Bool(b),
        ParameterValue::Integer(i) => ParamValue::Integer(i),
        ParameterValue::Double(d) => ParamValue::Double(d),
        ParameterValue::String(s) => ParamValue::String(s),
        ParameterValue::BooleanArray(a) => ParamValue::BoolArray(a),
        ParameterValue::IntegerArray(a) => ParamValue::IntegerArray(a),
        ParameterValue::DoubleArray(a) => ParamValue::DoubleArray(a),
        ParameterValue::StringArray(a) => ParamValue::StringArray(a),
        ParameterValue::NotSet | ParameterValue::ByteArray(_) => return None,
    })
}

/// Wall-clock stamp for a header.
pub fn stamp_now() -> Time {
    let d = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap_or_default();
    Time {
        sec: d.as_secs().min(i32::MAX as u64) as i32,
        nanosec: d.subsec_nanos(),
    }
}

pub(crate) fn topic_name(full: &str) -> Result<Name, NodeError> {
    Name::parse(full).map_err(|e| NodeError::Name {
        name: full.into(),
        reason: format!("{e:?}"),
    })
}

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

/// The worker threads of one node run on its own (rebuilds, calibrations, diagnoses of every
/// channel) [-].
pub const NODE_WORKERS: usize = 2;

/// What every node of a process shares: one DDS participant, the types its endpoints use, and
/// the worker pool (docs/design.md §Fleet).
#[derive(Clone)]
pub struct Host {
    pub ctx: Context,
    pub types: TypesInUse,
    pub pool: Arc<WorkerPool>,
}

/// What the node starts with, beside the surrogate.
pub(crate) struct Start {
    pub launch: Launch,
    pub builder: Arc<dyn BandModelBuilder>,
    pub started: Instant,
    pub t0: Instant,
    pub clock: NodeClock,
    pub journal: Option<Journal>,
    pub recovered: Option<Recovered>,
    /// DDS Security as resolved before anything was built.
    pub security: Resolved,
    /// Where its rebuilds, calibrations and diagnoses run.
    pub pool: Arc<WorkerPool>,
}

/// Everything a node needs before its surrogate is built: DDS Security resolved first (an
/// enforced enclave that is missing stops the node before the build, naming what is missing),
/// its clock, and its alarm journal, opened first (a journal that cannot be written is an
/// error before anything is built; a latch held when the node last stopped is held again from
/// the first message on).
pub(crate) fn prepare(
    launch: Launch,
    builder: Arc<dyn BandModelBuilder>,
    pool: Arc<WorkerPool>,
) -> Result<Start, NodeError> {
    let security = crate::security::resolve(&launch.security, cfg!(feature = "security"))
        .map_err(|e| NodeError::Security(e.to_string()))?;
    let settings = &launch.settings;
    let clock = NodeClock::new(
        if settings.use_sim_time {
            TimeSource::Simulated
        } else {
            TimeSource::System
        },
        0.0,
    );
    let (journal, recovered) = if settings.journal_file.is_empty() {
        (None, None)
    } else {
        let (j, r) =
            Journal::open(Path::new(&settings.journal_file)).map_err(NodeError::Journal)?;
        (Some(j), Some(r))
    };
    Ok(Start {
        launch,
        builder,
        started: Instant::now(),
        t0: Instant::now(),
        clock,
        journal,
        recovered,
        security,
        pool,
    })
}

async fn run_local(
    launch: Launch,
    builder: Arc<dyn BandModelBuilder>,
    shutdown: impl Future<Output = ()>,
) -> Result<(), NodeError> {
    let pool = WorkerPool::new(NODE_WORKERS).map_err(NodeError::Surrogate)?;
    let start = prepare(launch, builder, pool)?;
    if start.launch.managed {
        return super::ros_managed::run_managed(start, shutdown).await;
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
    let qos_watch = super::ros_setup::watch_qos(ctx.domain_participant(), tx.clone());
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
    let now = start.clock.clone().now(start.t0.elapsed().as_secs_f64());
    let wiring = wire(
        &start.pool,
        &mut node,
        &l.names,
        &l.settings,
        &l.tracking,
        &start.builder,
        &tx,
        now,
    )?;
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
