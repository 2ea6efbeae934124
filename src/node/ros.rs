//! The node over DDS (ros2-client + tokio): a Context honouring the environment, subscriptions,
//! publishers, `/diagnostics`, declared parameters served by ros2-client's parameter services, and
//! the event loop that drives the [`Monitor`].
//!
//! Topics (relative names resolve in the node's namespace, `~/` under the node; all remappable):
//!
//! | topic | type | QoS |
//! |---|---|---|
//! | `shaft_speed` (in) | std_msgs/Float64 [rad/s or r/min] | best-effort |
//! | `vibration/measured` (in) | std_msgs/Float64 or gearbox_monitor_msgs/Measurement [m] | best-effort |
//! | `uncertain/{mesh_stiffness,bearing_stiffness,bearing_damping}` (in) | gearbox_monitor_msgs/UncertainParameter | reliable, transient-local |
//! | `vibration/waveform` (in, with tracked channels) | gearbox_monitor_msgs/Waveform [m, m/s or m/s²] | reliable |
//! | `keyphasor` (in, with tracked channels) | gearbox_monitor_msgs/Keyphasor | reliable |
//! | `~/acknowledge` (in) | std_msgs/Empty | reliable |
//! | `~/prediction` (out) | gearbox_monitor_msgs/Prediction | reliable |
//! | `~/alarm` (out) | gearbox_monitor_msgs/AlarmState | reliable, transient-local |
//! | `~/calibration` (out) | gearbox_monitor_msgs/Calibration | reliable, transient-local |
//! | `~/<channel>/tracked`, `~/<channel>/prediction` (out) | gearbox_monitor_msgs/OrderTrack, Prediction | reliable |
//! | `~/<channel>/alarm` (out) | gearbox_monitor_msgs/AlarmState | reliable, transient-local |
//! | `uncertain/*` (out, after a calibration) | gearbox_monitor_msgs/UncertainParameter | reliable, transient-local |
//! | `~/calibration/start`, `~/calibration/restore` (services) | std_srvs/Trigger | reliable |
//! | `/diagnostics` (out) | diagnostic_msgs/DiagnosticArray, every `diagnostics_period` | reliable |

use std::collections::HashMap;
use std::future::Future;
use std::net::Ipv4Addr;
use std::path::Path;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use futures::StreamExt;
use ros2_client::dds::rustdds::DomainParticipantBuilder;
use ros2_client::qos::{Durability, History, WhenFull};
use ros2_client::{
    Context, MessageTypeName, Name, NodeName, NodeOptions, ParameterValue, Publisher, QosProfile,
    Subscription,
};
use serde::{de::DeserializeOwned, Serialize};
use tokio::sync::mpsc;

use crate::config::node::{Effect, MeasurementType};
use crate::msgs::{
    AlarmState, Calibration as CalibrationMsg, DiagnosticArray, Empty, Float64, Header,
    Measurement, Prediction, Time, TriggerResponse, UncertainParameter as UncertainParameterMsg,
};
use crate::node::band::{BandModelBuilder, UncertainParams};
use crate::node::commissioning::{Commissioner, Phase};
use crate::node::launch::Launch;
use crate::node::monitor::Monitor;
use crate::node::ros_calibration::{
    read_store, serve_trigger, write_store, CalibrationCommand, CommandRequest, Echoes,
};
use crate::node::ros_tracking::TrackingIo;
use crate::node::worker::{Rebuilder, WorkerEvent};
use crate::ros_args::{ParamValue, RosEnv};
use crate::surrogate::UncertainParameter;

/// Why the node could not start or had to stop.
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    #[error("DDS: {0}")]
    Dds(String),
    #[error("topic or node name `{name}`: {reason}")]
    Name { name: String, reason: String },
    #[error("initial surrogate: {0}")]
    Surrogate(String),
}

pub(crate) fn dds<E: std::fmt::Debug>(what: &str) -> impl FnOnce(E) -> NodeError + '_ {
    move |e| NodeError::Dds(format!("{what}: {e:?}"))
}

/// A Context for the environment: domain id, and loopback only when `ROS_LOCALHOST_ONLY=1` or
/// `ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST|OFF`.
pub fn context(env: &RosEnv) -> Result<Context, NodeError> {
    let mut b = DomainParticipantBuilder::new(env.domain_id);
    if env.localhost_only() {
        b = b.with_only_networks([Ipv4Addr::LOCALHOST]);
    }
    let dp = b.build().map_err(dds("domain participant"))?;
    Context::from_domain_participant(dp).map_err(dds("context"))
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
    pub fn diagnostic_array() -> MessageTypeName {
        MessageTypeName::new("diagnostic_msgs", "DiagnosticArray")
    }
    pub fn ours(name: &str) -> MessageTypeName {
        MessageTypeName::new("gearbox_monitor_msgs", name)
    }
}

fn to_ros(v: &ParamValue) -> ParameterValue {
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

fn from_ros(v: &ParameterValue) -> Option<ParamValue> {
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
        sec: d.as_secs() as i32,
        nanosec: d.subsec_nanos(),
    }
}

enum Event {
    Speed(f64),
    Measured(f64),
    /// A raw waveform block (tracked channels).
    Waveform(Box<crate::msgs::Waveform>),
    /// Keyphasor pulse times [s].
    Pulses(Vec<f64>),
    Uncertain(UncertainParameter, UncertainParameterMsg),
    Acknowledge,
    Param(String, ParamValue),
    /// A call of a calibration service.
    Command(CommandRequest),
    /// The rebuild worker finished a job.
    Worker(Box<WorkerEvent>),
    /// A sample that did not deserialize, on this topic.
    Undecodable(&'static str),
}

pub(crate) fn topic_name(full: &str) -> Result<Name, NodeError> {
    Name::parse(full).map_err(|e| NodeError::Name {
        name: full.into(),
        reason: format!("{e:?}"),
    })
}

/// Forwards every sample of `sub` into the event loop as `f(sample)`.
fn forward<M, F>(sub: Subscription<M>, tx: mpsc::UnboundedSender<Event>, what: &'static str, f: F)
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
    });
}

/// Runs the node until `shutdown` resolves. The initial surrogate is built before the node
/// appears on the network (a failure there is an error); later rebuilds run on their own thread.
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
    let Launch {
        settings,
        names,
        env,
        calibration,
        tracking: tracking_cfg,
        ..
    } = launch;
    let t0 = Instant::now();
    let now = move || t0.elapsed().as_secs_f64();
    let (tx, mut rx) = mpsc::unbounded_channel::<Event>();
    let txw = tx.clone();
    let rebuilder = Rebuilder::start_with(
        builder.clone(),
        settings.uncertain_params(),
        Some(Box::new(move |ev| {
            let _ = txw.send(Event::Worker(Box::new(ev)));
        })),
    )
    .map_err(NodeError::Surrogate)?;
    let slot = rebuilder.slot();
    // The prior the node was started with, and the parameters of the prior band in force.
    let mut requested: UncertainParams = settings.uncertain_params();
    let range = builder
        .speed_range()
        .unwrap_or((1e-3, settings.max_speed.max(1.0)));
    let mut commissioner =
        Commissioner::new(settings.calibration.commissioning, &calibration, range)
            .map_err(NodeError::Surrogate)?;
    // A calibration kept from an earlier run (or made by `calibrate`) serves before the node
    // appears on the network.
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

    let ctx = context(&env)?;

    // Declared parameters: the validator checks against the settings in force; the set action
    // records the new value and tells the event loop.
    let shared = Arc::new(Mutex::new(settings.clone()));
    let mut opts = NodeOptions::new()
        .enable_rosout(true)
        .start_parameter_services(true);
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
    let fqn = names.fqn();

    // Publishers.
    let mk_pub =
        |node: &mut ros2_client::Node, name: &str, ty: MessageTypeName, qos: QosProfile| {
            let t = node
                .create_topic(&topic_name(&names.resolve(name))?, ty, &qos)
                .map_err(dds("topic"))?;
            Ok::<_, NodeError>((t, qos))
        };
    let (t, q) = mk_pub(
        &mut node,
        "~/prediction",
        types::ours("Prediction"),
        reliable_qos(100),
    )?;
    let pred_pub: Publisher<Prediction> = node.create_publisher(&t, Some(q)).map_err(dds("pub"))?;
    let (t, q) = mk_pub(
        &mut node,
        "~/alarm",
        types::ours("AlarmState"),
        latched_qos(),
    )?;
    let alarm_pub: Publisher<AlarmState> =
        node.create_publisher(&t, Some(q)).map_err(dds("pub"))?;
    let (t, q) = mk_pub(
        &mut node,
        "~/calibration",
        types::ours("Calibration"),
        latched_qos(),
    )?;
    let cal_pub: Publisher<CalibrationMsg> =
        node.create_publisher(&t, Some(q)).map_err(dds("pub"))?;
    let (t, q) = mk_pub(
        &mut node,
        "/diagnostics",
        types::diagnostic_array(),
        reliable_qos(10),
    )?;
    let diag_pub: Publisher<DiagnosticArray> =
        node.create_publisher(&t, Some(q)).map_err(dds("pub"))?;
    let mut param_pubs: HashMap<UncertainParameter, Publisher<UncertainParameterMsg>> =
        HashMap::new();
    for k in UncertainParameter::NODE {
        let (t, q) = mk_pub(
            &mut node,
            &format!("uncertain/{}", k.name()),
            types::ours("UncertainParameter"),
            latched_qos(),
        )?;
        param_pubs.insert(k, node.create_publisher(&t, Some(q)).map_err(dds("pub"))?);
    }

    // The tracked channels: their surrogates are built before the node is discovered.
    let mut tracking = TrackingIo::create(
        &mut node,
        &names,
        &tracking_cfg,
        builder.channels(),
        &settings,
        now(),
    )?;

    // Subscriptions, each forwarded into the event loop.
    fn sub<M: DeserializeOwned + Serialize + 'static>(
        node: &mut ros2_client::Node,
        full: &str,
        ty: MessageTypeName,
        qos: QosProfile,
    ) -> Result<Subscription<M>, NodeError> {
        let t = node
            .create_topic(&topic_name(full)?, ty, &qos)
            .map_err(dds("topic"))?;
        node.create_subscription(&t, Some(qos)).map_err(dds("sub"))
    }
    let s: Subscription<Float64> = sub(
        &mut node,
        &names.resolve("shaft_speed"),
        types::float64(),
        telemetry_qos(),
    )?;
    forward(s, tx.clone(), "shaft_speed", |m| Event::Speed(m.data));
    let measured = names.resolve("vibration/measured");
    match settings.measurement_type {
        MeasurementType::Float64 => {
            let s: Subscription<Float64> =
                sub(&mut node, &measured, types::float64(), telemetry_qos())?;
            forward(s, tx.clone(), "vibration/measured", |m| {
                Event::Measured(m.data)
            });
        }
        MeasurementType::Stamped => {
            let s: Subscription<Measurement> = sub(
                &mut node,
                &measured,
                types::ours("Measurement"),
                telemetry_qos(),
            )?;
            forward(s, tx.clone(), "vibration/measured", |m| {
                Event::Measured(m.amplitude)
            });
        }
    }
    for k in UncertainParameter::NODE {
        let name = names.resolve(&format!("uncertain/{}", k.name()));
        let s: Subscription<UncertainParameterMsg> = sub(
            &mut node,
            &name,
            types::ours("UncertainParameter"),
            latched_qos(),
        )?;
        forward(s, tx.clone(), "uncertain", move |m| Event::Uncertain(k, m));
    }
    if tracking.is_some() {
        let s: Subscription<crate::msgs::Waveform> = sub(
            &mut node,
            &names.resolve("vibration/waveform"),
            types::ours("Waveform"),
            waveform_qos(),
        )?;
        forward(s, tx.clone(), "vibration/waveform", |m| {
            Event::Waveform(Box::new(m))
        });
        let s: Subscription<crate::msgs::Keyphasor> = sub(
            &mut node,
            &names.resolve("keyphasor"),
            types::ours("Keyphasor"),
            waveform_qos(),
        )?;
        forward(s, tx.clone(), "keyphasor", |m| {
            Event::Pulses(m.pulses.iter().map(Time::as_secs_f64).collect())
        });
    }
    let s: Subscription<Empty> = sub(
        &mut node,
        &names.resolve("~/acknowledge"),
        types::empty(),
        reliable_qos(10),
    )?;
    forward(s, tx.clone(), "~/acknowledge", |_| Event::Acknowledge);
    for (name, command) in [
        ("~/calibration/start", CalibrationCommand::Start),
        ("~/calibration/restore", CalibrationCommand::Restore),
    ] {
        serve_trigger(
            &mut node,
            &names.resolve(name),
            command,
            tx.clone(),
            Event::Command,
        )
        .map_err(NodeError::Dds)?;
    }
    drop(tx);

    let spinner = node.spinner().map_err(dds("spinner"))?;
    let spin = tokio::spawn(spinner.spin());

    let header = || Header {
        stamp: stamp_now(),
        frame_id: String::new(),
    };
    let mut monitor = Monitor::new(settings.clone(), now());
    let _ = alarm_pub.async_publish(monitor.alarm_msg(header())).await;
    let _ = cal_pub
        .async_publish(commissioner.to_msg(header(), slot.snapshot().id()))
        .await;
    let mut undecodable = 0u64;
    let mut undecodable_topic = "";
    let mut echoes = Echoes::default();
    let period = Duration::from_secs_f64(settings.diagnostics_period);
    let mut tick = tokio::time::interval(period);
    tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    let mut shutdown = std::pin::pin!(shutdown);
    let source = format!("node {fqn} commissioning");
    let unix_now = || {
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0.0, |d| d.as_secs_f64())
    };

    loop {
        tokio::select! {
            _ = &mut shutdown => break,
            _ = tick.tick() => {
                let model = slot.snapshot();
                let mut d = monitor.diagnostics(now(), &fqn, &rebuilder.status(), model.id(), header());
                if let Some(s) = d.status.first_mut() {
                    s.values.push(crate::msgs::KeyValue {
                        key: "undecodable".into(),
                        value: undecodable.to_string(),
                    });
                    s.values.push(crate::msgs::KeyValue {
                        key: "last_undecodable_topic".into(),
                        value: undecodable_topic.into(),
                    });
                }
                d.status.push(calibration_status(&commissioner, &fqn, &settings.hardware_id, calibration_error.as_deref()));
                if let Some(tr) = &tracking {
                    d.status.extend(tr.statuses(now(), &fqn));
                }
                let _ = diag_pub.async_publish(d).await;
                let _ = alarm_pub.async_publish(monitor.alarm_msg(header())).await;
                if let Some(tr) = &tracking {
                    tr.publish_alarms().await;
                }
                if commissioner.phase() == Phase::Learning {
                    let _ = cal_pub.async_publish(commissioner.to_msg(header(), model.id())).await;
                }
            }
            ev = rx.recv() => {
                let Some(ev) = ev else { break };
                let mut alarm_changed = false;
                let mut publish_calibration = false;
                match ev {
                    Event::Speed(raw) => {
                        let model = slot.snapshot();
                        let t = now();
                        if let Ok((p, changed)) = monitor.on_speed(t, raw, &*model, header()) {
                            commissioner.on_speed(t, p.shaft_speed);
                            if let Some(tr) = &mut tracking {
                                tr.on_speed(unix_now(), p.shaft_speed);
                            }
                            let _ = pred_pub.async_publish(p).await;
                            alarm_changed = changed;
                        }
                    }
                    Event::Measured(m) => {
                        let t = now();
                        if let Ok(changed) = monitor.on_measurement(t, m) {
                            alarm_changed = changed;
                            let model = slot.snapshot();
                            let prior = monitor.settings().uncertain_params();
                            if let Some(job) = commissioner.on_measurement(t, m, &model, &prior, &source, unix_now()) {
                                rebuilder.submit(job);
                                publish_calibration = true;
                            }
                        }
                    }
                    Event::Waveform(w) => {
                        if let Some(tr) = &mut tracking {
                            tr.on_waveform(now(), &w).await;
                        }
                    }
                    Event::Pulses(p) => {
                        if let Some(tr) = &mut tracking {
                            tr.on_pulses(&p);
                        }
                    }
                    Event::Acknowledge => {
                        alarm_changed = monitor.acknowledge();
                        if let Some(tr) = &mut tracking {
                            tr.acknowledge().await;
                        }
                    }
                    Event::Uncertain(k, u) => {
                        if echoes.is_echo(k, u.scale, u.deviation) {
                            // Our own publication of a calibration: not a new prior.
                        } else if monitor.on_uncertain(k, u.scale, u.deviation).is_ok() {
                            // Mirror into the declared parameters so `ros2 param get` agrees;
                            // the set actions come back as Param events (deduplicated below).
                            let _ = node.set_parameter(&format!("{}.scale", k.name()), ParameterValue::Double(u.scale));
                            let _ = node.set_parameter(&format!("{}.deviation", k.name()), ParameterValue::Double(u.deviation));
                        }
                    }
                    Event::Param(name, v) => {
                        // Already validated by the parameter service; a refusal is counted.
                        // Only a change acts (a set action may repeat the value in force).
                        let before = monitor.settings().calibration.clone();
                        if let (Ok(Effect::Calibration), true) = (
                            monitor.on_param(&name, &v),
                            before != monitor.settings().calibration,
                        ) {
                            let prior = monitor.settings().uncertain_params();
                            match name.as_str() {
                                "calibration.commissioning" => {
                                    commissioner.set_mode(monitor.settings().calibration.commissioning);
                                }
                                _ => {
                                    let file = monitor.settings().calibration.file.clone();
                                    if file.is_empty() {
                                        rebuilder.submit(commissioner.clear(&prior));
                                        if let Some(tr) = &mut tracking {
                                            tr.uncalibrated();
                                        }
                                        requested = prior;
                                    } else {
                                        match read_store(Path::new(&file)) {
                                            Ok(Some(store)) => {
                                                if let Some(job) = commissioner.load(store) {
                                                    rebuilder.submit(job);
                                                }
                                                calibration_error = None;
                                            }
                                            Ok(None) => calibration_error = Some(format!("calibration file {file} does not exist (it is written at the next calibration)")),
                                            Err(e) => calibration_error = Some(e),
                                        }
                                    }
                                }
                            }
                            publish_calibration = true;
                        }
                    }
                    Event::Command(CommandRequest { command, reply }) => {
                        let prior = monitor.settings().uncertain_params();
                        let resp = match command {
                            CalibrationCommand::Start => {
                                rebuilder.submit(commissioner.start(&prior));
                                if let Some(tr) = &mut tracking {
                                    tr.uncalibrated();
                                }
                                requested = prior;
                                TriggerResponse { success: true, message: "learning: the prior band serves until the new calibration is ready".into() }
                            }
                            CalibrationCommand::Restore => match commissioner.restore() {
                                Ok((job, _)) => {
                                    rebuilder.submit(job);
                                    save(&monitor.settings().calibration.file, &commissioner, &mut calibration_error);
                                    TriggerResponse { success: true, message: "restoring the previous calibration".into() }
                                }
                                Err(e) => TriggerResponse { success: false, message: e },
                            },
                        };
                        let _ = reply.send(resp);
                        publish_calibration = true;
                    }
                    Event::Worker(ev) => {
                        // A failed prior band: its change is taken back, so that a later valid
                        // update is not built with the value that failed, and `ros2 param get`
                        // shows the settings in force.
                        if let (WorkerEvent::Failed { prior: Some(failed), .. }, Some(in_force)) = (&*ev, rebuilder.status().params) {
                            for k in monitor.revert_failed(failed, &in_force) {
                                let p = in_force.get(k);
                                let _ = node.set_parameter(&format!("{}.scale", k.name()), ParameterValue::Double(p.scale));
                                let _ = node.set_parameter(&format!("{}.deviation", k.name()), ParameterValue::Double(p.deviation));
                            }
                            requested = in_force;
                        }
                        let changes = commissioner.on_event(&ev);
                        if changes.store {
                            save(&monitor.settings().calibration.file, &commissioner, &mut calibration_error);
                        }
                        if changes.calibrated {
                            if let Some(tr) = &mut tracking {
                                tr.calibrated(&commissioner.posterior_parameters(), commissioner.in_force());
                            }
                            for (k, scale, deviation) in commissioner.posterior_parameters() {
                                echoes.published(k, scale, deviation);
                                if let Some(p) = param_pubs.get(&k) {
                                    let _ = p.async_publish(UncertainParameterMsg { header: header(), scale, deviation }).await;
                                }
                            }
                        }
                        publish_calibration = true;
                    }
                    Event::Undecodable(topic) => {
                        undecodable += 1;
                        undecodable_topic = topic;
                    }
                }
                let want = monitor.settings().uncertain_params();
                if want != requested && commissioner.serves_prior() {
                    requested = want;
                    rebuilder.request(want);
                }
                if let Some(tr) = &mut tracking {
                    tr.request(want);
                }
                if publish_calibration {
                    let _ = cal_pub.async_publish(commissioner.to_msg(header(), slot.snapshot().id())).await;
                }
                if alarm_changed {
                    let _ = alarm_pub.async_publish(monitor.alarm_msg(header())).await;
                }
            }
        }
    }
    node.stop_spinner();
    spin.abort();
    Ok(())
}

/// Writes the store to `file` (if set), recording a failure for the diagnostics.
fn save(file: &str, c: &Commissioner, error: &mut Option<String>) {
    if file.is_empty() {
        return;
    }
    *error = write_store(Path::new(file), c.store()).err();
}

/// The calibration's `/diagnostics` status: OK when calibrated or learning, WARN after a refusal
/// or a file error.
fn calibration_status(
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
