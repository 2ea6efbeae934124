//! The DDS side every gearbox of a host shares: a Context honouring the environment (domain,
//! discovery range, static peers, DDS Security), the wire type names, the
//! conversion of parameter values, and [`NodeError`], why a node could not start or had to stop.
//!
//! Topics of one gearbox (relative names resolve in the node's namespace, `~/` under the node; all
//! remappable):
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
//! | `~/alert` (out) | gearbox_monitor_msgs/Alert: the early warning ([`super::event_loop`], `alert.rs`), at every change and every diagnostics period | reliable, transient-local, keep-last 1 |
//! | `~/calibration` (out) | gearbox_monitor_msgs/Calibration | reliable, transient-local |
//! | `~/<channel>/tracked`, `~/<channel>/prediction` (out) | gearbox_monitor_msgs/OrderTrack, Prediction | reliable |
//! | `~/<channel>/alarm` (out) | gearbox_monitor_msgs/AlarmState | reliable, transient-local |
//! | `uncertain/*` (out, after a calibration) | gearbox_monitor_msgs/UncertainParameter | reliable, transient-local |
//! | `~/calibration/start`, `~/calibration/restore` (services) | std_srvs/Trigger | reliable |
//! | `/diagnostics` (out) | diagnostic_msgs/DiagnosticArray, every `diagnostics_period` | reliable |
//! | `/rosout` (out) | rcl_interfaces/Log at `--log-level` and above ([`crate::host::logger`]) | rcl's (keep-last 1000, lifespan 10 s) |
//! | `~/get_type_description` (service) | type_description_interfaces/GetTypeDescription ([`super::type_description`]) | reliable |

use std::net::Ipv4Addr;

use ros2_client::dds::rustdds::DomainParticipantBuilder;
use ros2_client::{Context, Name, ParameterValue};

pub use super::qos::{latched_qos, reliable_qos, telemetry_qos, waveform_qos};
use super::type_description::TypesInUse;
use crate::msgs::Time;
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
/// ([`super::type_description`]).
pub fn context_with_types(
    env: &RosEnv,
    security: &Resolved,
) -> Result<(Context, TypesInUse), NodeError> {
    // No DCPSTopic samples: peers match on the endpoint announcements, which name the topic, and
    // a container's DCPSTopic was half of its SEDP samples (docs/fleet.md, "The restart, looked
    // at again"; RustDDS patch 33).
    let mut b = DomainParticipantBuilder::new(env.domain_id).announce_topics(false);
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
