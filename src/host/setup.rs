//! Putting the node together over DDS, in the parts a managed node takes apart again: the
//! surrogate side ([`Core`]: rebuild worker, commissioning, a stored calibration), the node on the
//! network with its declared parameters ([`make_node`]), and its topics and services
//! ([`Wiring`]). A plain node builds them in that order before it appears; a managed one appears
//! first and builds the core and the wiring at `configure`, dropping both at `cleanup`
//! (`src/host/managed.rs`).

use std::collections::HashMap;
use std::path::Path;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use futures::StreamExt;
use ros2_client::qos::{Durability, History};
use ros2_client::{
    Context, MessageTypeName, Node, NodeName, NodeOptions, QosProfile, Subscription,
};
use serde::{de::DeserializeOwned, Serialize};
use tokio::sync::mpsc;
use tokio::task::JoinHandle;

use crate::config::node::{MeasurementType, NodeSettings, SpeedType};
use crate::config::CalibrationConfig;
use crate::host::calibration_file::read_store;
use crate::host::dds::{
    dds, from_ros, latched_qos, reliable_qos, telemetry_qos, to_ros, topic_name, types,
    waveform_qos, NodeError,
};
use crate::host::event::{Event, Publishers};
use crate::host::start::Start;
use crate::host::tracking::TrackingIo;
use crate::host::trigger::{serve_trigger, TriggerCommand};
use crate::host::type_description::{serve_type_description, TypesInUse};
use crate::msgs::{
    Clock as ClockMsg, Empty, Float64, Measurement, ShaftSpeed,
    UncertainParameter as UncertainParameterMsg,
};
use crate::node::band::{BandModelBuilder, SurrogateSlot};
use crate::node::commissioning::Commissioner;
use crate::node::diagnosis::DiagnosisWorker;
use crate::node::pool::WorkerPool;
use crate::node::worker::Rebuilder;
use crate::ros_args::{LogSettings, NameResolver};
use crate::surrogate::UncertainParameter;

/// Local tasks (subscription forwarders, service servers) that end with what owns them.
#[derive(Default)]
pub struct TaskSet(Vec<JoinHandle<()>>);

impl TaskSet {
    pub fn push(&mut self, t: JoinHandle<()>) {
        self.0.push(t);
    }
}

impl Drop for TaskSet {
    fn drop(&mut self) {
        for t in &self.0 {
            t.abort();
        }
    }
}

/// The surrogate side of the node.
pub(crate) struct Core {
    pub rebuilder: Rebuilder,
    pub slot: Arc<SurrogateSlot>,
    pub commissioner: Commissioner,
    /// Why the calibration file could not be read, if it could not.
    pub calibration_error: Option<String>,
    /// The diagnosis worker (crate::node::diagnosis), whose results come back as events.
    pub diagnoser: DiagnosisWorker,
    /// The measured channel's builder, which the diagnoses run on.
    pub builder: Arc<dyn BandModelBuilder>,
}

/// Builds the first surrogate for `settings` (blocking: about a second for the rotor), starts
/// the rebuild worker, whose results come back on `tx`, and loads a stored calibration.
pub(crate) fn build_core(
    pool: &Arc<WorkerPool>,
    builder: &Arc<dyn BandModelBuilder>,
    settings: &NodeSettings,
    calibration: &CalibrationConfig,
    tx: &mpsc::UnboundedSender<Event>,
) -> Result<Core, NodeError> {
    let txw = tx.clone();
    let rebuilder = Rebuilder::start_in(
        pool,
        builder.clone(),
        settings.uncertain_params(),
        Some(Box::new(move |ev| {
            let _ = txw.send(Event::Worker(Box::new(ev)));
        })),
    )
    .map_err(NodeError::Surrogate)?;
    let slot = rebuilder.slot();
    let range = builder
        .speed_range()
        .unwrap_or((1e-3, settings.max_speed.max(1.0)));
    let mut commissioner =
        Commissioner::new(settings.calibration.commissioning, calibration, range)
            .map_err(NodeError::Surrogate)?;
    // A calibration kept from an earlier run (or made by `calibrate`) serves from the start.
    let mut calibration_error: Option<String> = None;
    let file = settings.calibration.file.clone();
    if !file.is_empty() {
        match read_store(Path::new(&file)) {
            Ok(Some(store)) => {
                if let Some(job) = commissioner.load(store) {
                    rebuilder.submit(job);
                    rebuilder.wait_idle(Duration::from_secs(60));
                }
            }
            Ok(None) => {}
            Err(e) => calibration_error = Some(e),
        }
    }
    let txd = tx.clone();
    let diagnoser = DiagnosisWorker::start_in(
        pool,
        Box::new(move |d| {
            let _ = txd.send(Event::Diagnosed(Box::new(d)));
        }),
    );
    Ok(Core {
        rebuilder,
        slot,
        commissioner,
        calibration_error,
        diagnoser,
        builder: builder.clone(),
    })
}

/// The node on the network, with its declared parameters: the validator checks a change
/// against the settings in force, the set action records it (in the returned shared settings,
/// which a managed node configures from) and tells the event loop; the parameter services
/// are ours (`src/host/params.rs`).
pub(crate) fn make_node(
    ctx: &Context,
    types: &TypesInUse,
    names: &NameResolver,
    settings: &NodeSettings,
    log: LogSettings,
    tx: &mpsc::UnboundedSender<Event>,
) -> Result<(Node, Arc<Mutex<NodeSettings>>), NodeError> {
    let shared = Arc::new(Mutex::new(settings.clone()));
    let mut opts = NodeOptions::new()
        .enable_rosout(log.rosout)
        .start_parameter_services(false);
    for (n, v) in settings.to_params() {
        opts = opts.declare_parameter(&n, to_ros(&v));
    }
    let (sv, sa, txp) = (shared.clone(), shared.clone(), tx.clone());
    let opts = opts
        .parameter_validator(Box::new(move |name, value| {
            let v =
                from_ros(value).ok_or_else(|| format!("{name}: unsupported value {value:?}"))?;
            let mut s = sv.lock().unwrap_or_else(|e| e.into_inner()).clone();
            s.apply_param(name, &v)
                .map(|_| ())
                .map_err(|e| e.to_string())
        }))
        .parameter_set_action(Box::new(move |name, value| {
            let v =
                from_ros(value).ok_or_else(|| format!("{name}: unsupported value {value:?}"))?;
            let mut s = sa.lock().unwrap_or_else(|e| e.into_inner());
            s.apply_param(name, &v).map_err(|e| e.to_string())?;
            let _ = txp.send(Event::Param(name.to_string(), v));
            Ok(())
        }));
    let node_name =
        NodeName::new(&names.namespace, &names.node_name).map_err(|e| NodeError::Name {
            name: names.fqn(),
            reason: format!("{e:?}"),
        })?;
    let mut node = ctx.new_node(node_name, opts).map_err(dds("node"))?;
    crate::host::params::serve_parameters(&mut node, &names.fqn(), tx.clone(), Event::Params)
        .map_err(NodeError::Dds)?;
    // As rclcpp's node does from its construction, managed or not; the task lives with the
    // runtime, as the parameter services' do.
    serve_type_description(&mut node, &names.fqn(), types.clone()).map_err(NodeError::Dds)?;
    Ok((node, shared))
}

/// The topics and services of a configured node.
pub(crate) struct Wiring {
    pub pubs: Publishers,
    pub tracking: Option<TrackingIo>,
    pub tasks: TaskSet,
    /// The `/clock` subscription, while `use_sim_time` is on.
    pub clock: Option<ClockInput>,
    /// Into the event loop, for inputs made later (`/clock` when `use_sim_time` is turned on).
    pub events: mpsc::UnboundedSender<Event>,
}

/// The `/clock` subscription, as rclcpp's time source makes it while `use_sim_time` is on
/// (rosgraph_msgs/Clock, best effort, keep last 1), and drops it when it is turned off.
pub(crate) struct ClockInput {
    task: JoinHandle<()>,
    gid: ros2_client::Gid,
}

impl ClockInput {
    /// Subscribes to `/clock`; its samples go to the event loop on `tx`.
    pub fn subscribe(
        node: &mut Node,
        tx: &mpsc::UnboundedSender<Event>,
    ) -> Result<Self, NodeError> {
        let s: Subscription<ClockMsg> = sub(
            node,
            "/clock",
            types::clock(),
            QosProfile::subscription_default()
                .reliability_best_effort()
                .durability(Durability::Volatile)
                .history(History::KeepLast { depth: 1 }),
        )?;
        let gid = ros2_client::Gid::from(s.guid());
        let task = forward(s, tx.clone(), "/clock", |m| Event::Clock(m.clock));
        Ok(ClockInput { task, gid })
    }

    /// Unsubscribes: the reader is deleted and leaves the node's entity list.
    pub fn unsubscribe(self, node: &mut Node) {
        node.remove_reader(self.gid);
    }
}

impl Drop for ClockInput {
    fn drop(&mut self) {
        // The forwarder owns the subscription: ending it deletes the reader.
        self.task.abort();
    }
}

/// Watches the participant's matching: a remote endpoint whose QoS cannot match one of the
/// node's (a volatile writer on a transient-local topic, a best-effort writer for a reliable
/// reader) is warned about once, in the words of rclcpp's default incompatible-QoS callbacks.
/// Without it the endpoints simply never matched, and nothing said why.
pub(crate) fn watch_qos(
    dp: ros2_client::dds::rustdds::DomainParticipant,
    tx: mpsc::UnboundedSender<Event>,
) -> JoinHandle<()> {
    use ros2_client::dds::rustdds::{DomainParticipantStatusEvent as E, StatusEvented};
    tokio::task::spawn_local(async move {
        let listener = dp.status_listener();
        let mut events = std::pin::pin!(listener.as_async_status_stream());
        let mut told = std::collections::HashSet::new();
        while let Some(ev) = events.next().await {
            let text = match ev {
                E::RemoteWriterQosIncompatible {
                    remote_writer,
                    requested_qos,
                    offered_qos,
                    ..
                } if told.insert(remote_writer) => {
                    let topic = dp
                        .discovered_writers()
                        .into_iter()
                        .find(|w| w.writer_proxy.remote_writer_guid == remote_writer)
                        .map(|w| w.publication_topic_data.topic_name.clone());
                    format!(
                        "New publisher discovered on topic '{}', offering incompatible QoS. No \
                         messages will be received from it. Last incompatible policy: {}",
                        ros_topic(topic.as_deref()),
                        policy_name(offered_qos.compliance_failure_wrt(&requested_qos))
                    )
                }
                E::RemoteReaderQosIncompatible {
                    remote_reader,
                    requested_qos,
                    offered_qos,
                    ..
                } if told.insert(remote_reader) => {
                    let topic = dp
                        .discovered_readers()
                        .into_iter()
                        .find(|r| r.reader_proxy.remote_reader_guid == remote_reader)
                        .map(|r| r.subscription_topic_data.topic_name().clone());
                    format!(
                        "New subscription discovered on topic '{}', requesting incompatible QoS. \
                         No messages will be sent to it. Last incompatible policy: {}",
                        ros_topic(topic.as_deref()),
                        policy_name(offered_qos.compliance_failure_wrt(&requested_qos))
                    )
                }
                _ => continue,
            };
            if tx.send(Event::IncompatibleQos(text)).is_err() {
                break;
            }
        }
    })
}

/// A DDS topic name as ROS names it: `rt/uncertain/x` → `/uncertain/x`.
fn ros_topic(dds: Option<&str>) -> String {
    match dds {
        Some(t) => match t.strip_prefix("rt") {
            Some(rest) if rest.starts_with('/') => rest.to_string(),
            _ => t.to_string(),
        },
        None => "?".into(),
    }
}

/// A QoS policy's name as rclcpp's callbacks say it (`rmw_qos_policy_kind`).
fn policy_name(p: Option<ros2_client::dds::rustdds::qos::QosPolicyId>) -> &'static str {
    use ros2_client::dds::rustdds::qos::QosPolicyId as Q;
    match p {
        Some(Q::Durability) => "DURABILITY_QOS_POLICY",
        Some(Q::Deadline) => "DEADLINE_QOS_POLICY",
        Some(Q::Liveliness) => "LIVELINESS_QOS_POLICY",
        Some(Q::Reliability) => "RELIABILITY_QOS_POLICY",
        Some(Q::History) => "HISTORY_QOS_POLICY",
        Some(Q::Ownership) => "OWNERSHIP_QOS_POLICY",
        Some(Q::DestinationOrder) => "DESTINATION_ORDER_QOS_POLICY",
        Some(_) => "UNKNOWN_QOS_POLICY",
        None => "INVALID_QOS_POLICY",
    }
}

/// The readers and writers a node lists (its entity list on `ros_discovery_info`).
pub(crate) type Listed = (Vec<ros2_client::Gid>, Vec<ros2_client::Gid>);

/// Takes every reader and writer that `node` lists beyond `kept` out of its entity list: those
/// of a configured node at cleanup, whose DDS entities went with the event loop that owned them.
/// Without it, ROS 2 graph tools kept listing them (`ros2 service call` then waited for an answer
/// that never came, and a second configure showed two publishers per topic).
pub(crate) fn unlist_beyond(node: &mut Node, kept: &Listed) {
    let (readers, writers) = node.entity_gids();
    for g in readers.into_iter().filter(|g| !kept.0.contains(g)) {
        node.remove_reader(g);
    }
    for g in writers.into_iter().filter(|g| !kept.1.contains(g)) {
        node.remove_writer(g);
    }
}

/// Creates the publishers, the tracked channels (their surrogates are built here), the
/// subscriptions and the Trigger services of the gearbox `start` describes; samples and calls go
/// to the event loop on `tx`.
pub(crate) fn wire(
    start: &Start,
    node: &mut Node,
    tx: &mpsc::UnboundedSender<Event>,
) -> Result<Wiring, NodeError> {
    let (pool, builder, l) = (&start.pool, &start.builder, &start.launch);
    let (names, settings, tracking_cfg) = (&l.names, &l.settings, &l.tracking);
    let now = start.clock.clone().now(start.t0.elapsed().as_secs_f64());
    let mut tasks = TaskSet::default();
    // Publishers.
    let mk_topic = |node: &mut Node, name: &str, ty: MessageTypeName, qos: QosProfile| {
        let t = node
            .create_topic(&topic_name(&names.resolve(name))?, ty, &qos)
            .map_err(dds("topic"))?;
        Ok::<_, NodeError>((t, qos))
    };
    let (t, q) = mk_topic(
        node,
        "~/prediction",
        types::ours("Prediction"),
        reliable_qos(100),
    )?;
    let prediction = node.create_publisher(&t, Some(q)).map_err(dds("pub"))?;
    let (t, q) = mk_topic(node, "~/alarm", types::ours("AlarmState"), latched_qos())?;
    let alarm = node.create_publisher(&t, Some(q)).map_err(dds("pub"))?;
    let (t, q) = mk_topic(node, "~/alert", types::ours("Alert"), latched_qos())?;
    let alert = node.create_publisher(&t, Some(q)).map_err(dds("pub"))?;
    let (t, q) = mk_topic(node, "~/diagnosis", types::ours("Diagnosis"), latched_qos())?;
    let diagnosis = node.create_publisher(&t, Some(q)).map_err(dds("pub"))?;
    let (t, q) = mk_topic(
        node,
        "~/calibration",
        types::ours("Calibration"),
        latched_qos(),
    )?;
    let calibration_pub = node.create_publisher(&t, Some(q)).map_err(dds("pub"))?;
    let (t, q) = mk_topic(
        node,
        "/diagnostics",
        types::diagnostic_array(),
        reliable_qos(10),
    )?;
    let diagnostics = node.create_publisher(&t, Some(q)).map_err(dds("pub"))?;
    let mut uncertain = HashMap::new();
    for k in UncertainParameter::NODE {
        let (t, q) = mk_topic(
            node,
            &format!("uncertain/{}", k.name()),
            types::ours("UncertainParameter"),
            latched_qos(),
        )?;
        uncertain.insert(k, node.create_publisher(&t, Some(q)).map_err(dds("pub"))?);
    }

    // The tracked channels: their surrogates are built before the node is discovered.
    let tracking = TrackingIo::create(
        pool,
        node,
        names,
        tracking_cfg,
        builder.channels(),
        settings,
        now,
    )?;

    // Subscriptions, each forwarded into the event loop.
    let speed = names.resolve("shaft_speed");
    match settings.speed_type {
        SpeedType::Float64 => {
            let s: Subscription<Float64> = sub(node, &speed, types::float64(), telemetry_qos())?;
            tasks.push(forward(s, tx.clone(), "shaft_speed", |m| {
                Event::Speed(m.data, None)
            }));
        }
        SpeedType::Stamped => {
            let s: Subscription<ShaftSpeed> =
                sub(node, &speed, types::ours("ShaftSpeed"), telemetry_qos())?;
            tasks.push(forward(s, tx.clone(), "shaft_speed", |m| {
                Event::Speed(m.speed, Some(m.header))
            }));
        }
    }
    let measured = names.resolve("vibration/measured");
    match settings.measurement_type {
        MeasurementType::Float64 => {
            let s: Subscription<Float64> = sub(node, &measured, types::float64(), telemetry_qos())?;
            tasks.push(forward(s, tx.clone(), "vibration/measured", |m| {
                Event::Measured(m.data, None)
            }));
        }
        MeasurementType::Stamped => {
            let s: Subscription<Measurement> =
                sub(node, &measured, types::ours("Measurement"), telemetry_qos())?;
            tasks.push(forward(s, tx.clone(), "vibration/measured", |m| {
                Event::Measured(m.amplitude, Some(m.header.stamp))
            }));
        }
    }
    let clock = if settings.use_sim_time {
        Some(ClockInput::subscribe(node, tx)?)
    } else {
        None
    };
    for k in UncertainParameter::NODE {
        let name = names.resolve(&format!("uncertain/{}", k.name()));
        let s: Subscription<UncertainParameterMsg> = sub(
            node,
            &name,
            types::ours("UncertainParameter"),
            latched_qos(),
        )?;
        tasks.push(forward(s, tx.clone(), "uncertain", move |m| {
            Event::Uncertain(k, m)
        }));
    }
    if tracking.is_some() {
        let s: Subscription<crate::msgs::Waveform> = sub(
            node,
            &names.resolve("vibration/waveform"),
            types::ours("Waveform"),
            waveform_qos(),
        )?;
        tasks.push(forward(s, tx.clone(), "vibration/waveform", |m| {
            Event::Waveform(Box::new(m))
        }));
        let s: Subscription<crate::msgs::Keyphasor> = sub(
            node,
            &names.resolve("keyphasor"),
            types::ours("Keyphasor"),
            waveform_qos(),
        )?;
        tasks.push(forward(s, tx.clone(), "keyphasor", |m| {
            Event::Pulses(m.pulses)
        }));
    }
    let s: Subscription<Empty> = sub(
        node,
        &names.resolve("~/acknowledge"),
        types::empty(),
        reliable_qos(10),
    )?;
    tasks.push(forward(s, tx.clone(), "~/acknowledge", |_| {
        Event::Acknowledge
    }));
    for (name, command) in [
        ("~/acknowledge", TriggerCommand::Acknowledge),
        ("~/calibration/start", TriggerCommand::CalibrationStart),
        ("~/calibration/restore", TriggerCommand::CalibrationRestore),
    ] {
        tasks.push(
            serve_trigger(
                node,
                &names.resolve(name),
                command,
                tx.clone(),
                Event::Command,
            )
            .map_err(NodeError::Dds)?,
        );
    }
    Ok(Wiring {
        pubs: Publishers {
            prediction,
            alarm,
            alert,
            diagnosis,
            calibration: calibration_pub,
            diagnostics,
            uncertain,
        },
        tracking,
        tasks,
        clock,
        events: tx.clone(),
    })
}

/// Subscribes to `full` with `qos`.
fn sub<M: DeserializeOwned + Serialize + 'static>(
    node: &mut Node,
    full: &str,
    ty: MessageTypeName,
    qos: QosProfile,
) -> Result<Subscription<M>, NodeError> {
    let t = node
        .create_topic(&topic_name(full)?, ty, &qos)
        .map_err(dds("topic"))?;
    node.create_subscription(&t, Some(qos)).map_err(dds("sub"))
}

/// Forwards every sample of `sub` into the event loop as `f(sample)`.
fn forward<M, F>(
    sub: Subscription<M>,
    tx: mpsc::UnboundedSender<Event>,
    what: &'static str,
    f: F,
) -> JoinHandle<()>
where
    M: DeserializeOwned + Send + 'static,
    F: Fn(M) -> Event + Send + 'static,
{
    // `Subscription` is not `Sync`, so its stream is not `Send`: forwarders are local tasks.
    tokio::task::spawn_local(async move {
        let mut stream = std::pin::pin!(sub.async_stream());
        while let Some(r) = stream.next().await {
            let ev = match r {
                Ok((m, _info)) => f(m),
                Err(_) => Event::Undecodable(what),
            };
            if tx.send(ev).is_err() {
                break;
            }
        }
    })
}
