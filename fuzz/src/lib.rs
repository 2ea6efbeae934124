//! The fuzzed entry points: one function per parser of outside input, each taking raw bytes and
//! feeding them through the same public functions the binary uses (docs/fuzzing.md). A refusal is
//! `Err(message)`; [`check`] asserts that the message is not empty. The coverage-guided targets
//! (`fuzz/fuzz_targets/*.rs`) and the seeded mutation test (`tests/it/fuzz_mutation.rs`, which
//! includes this file as a module) share this code.
//!
//! | function | what the binary does with the bytes |
//! |---|---|
//! | [`mcap`] | `replay --input X.mcap`: `waveform_bag::has_waveforms`, then `waveform_bag::read` (raw signals) and `bag::read` (amplitudes) |
//! | [`csv`] | `replay --input X.csv`: UTF-8 check, `telemetry::csv::read` |
//! | [`config`] | `--config`: `Config::from_yaml_str`, then the node's start-up (`node::launch::launch`) with its settings |
//! | [`params_file`] | `--params-file`: `ros_args::parse_params_file` and `node::launch::launch` |
//! | [`ros_args`] | a command line or a `--ros-args` block (one argument a line): `split_ros_args`, `parse_ros_args`, `launch` |
//! | [`cdr`] | a DDS sample of a subscribed topic or a service request: RustDDS's CDR decoding, then the node's validation |

use std::collections::HashMap;

use gearbox_monitor::config::node::NodeSettings;
use gearbox_monitor::config::Config;
use gearbox_monitor::node::launch::launch;
use gearbox_monitor::ros_args::{parse_params_file, parse_ros_args, split_ros_args};
use gearbox_monitor::telemetry::bag::{self, Topics};
use gearbox_monitor::telemetry::{csv as csv_rec, waveform_bag};

/// The result of one input: `Ok` with a short account, or the refusal's message.
pub type Outcome = Result<String, String>;

/// Whether `outcome` is `Ok`; panics when it is a refusal with an empty message (what a fuzz
/// target and the mutation test require of every parser besides not panicking). `target` names
/// the parser in the panic message.
pub fn check(target: &str, outcome: Outcome) -> bool {
    match outcome {
        Ok(_) => true,
        Err(e) => {
            assert!(
                !e.trim().is_empty(),
                "{target}: a refusal without a message"
            );
            false
        }
    }
}

/// UTF-8 text, as the CLI's `read_to_string`/`String::from_utf8` demands before parsing.
fn text(data: &[u8]) -> Result<&str, String> {
    std::str::from_utf8(data).map_err(|e| format!("not UTF-8 text ({e})"))
}

/// The node's start-up settings without a config file (the built-in paper system's).
fn builtin_settings() -> NodeSettings {
    static BUILTIN: std::sync::OnceLock<NodeSettings> = std::sync::OnceLock::new();
    BUILTIN
        .get_or_init(|| Config::default_builtin().node)
        .clone()
}

/// An MCAP recording, as `replay` reads it: raw-signal reader when it holds waveforms, the
/// amplitude reader otherwise; both readers are run on every input.
pub fn mcap(data: &[u8]) -> Outcome {
    let raw = waveform_bag::has_waveforms(data);
    let waveforms = waveform_bag::read(data).map_err(|e| e.to_string());
    let amplitudes = bag::read(data, &Topics::default()).map_err(|e| e.to_string());
    if let Ok(r) = &amplitudes {
        let _ = r.summary();
    }
    if let Ok(r) = &waveforms {
        let _ = r.notes();
    }
    match (raw, waveforms, amplitudes) {
        (true, Ok(r), _) => Ok(format!("raw recording: {:?} messages", r.counts())),
        (true, Err(e), _) | (false, _, Err(e)) => Err(e),
        (false, _, Ok(r)) => Ok(r.summary()),
    }
}

/// A CSV recording (`time_s,speed_rad_s,measured_m`, units named otherwise).
pub fn csv(data: &[u8]) -> Outcome {
    let rec = csv_rec::read(text(data)?).map_err(|e| e.to_string())?;
    Ok(rec.summary())
}

/// A configuration file (`--config`), then the node's start-up with its settings.
pub fn config(data: &[u8]) -> Outcome {
    let cfg = Config::from_yaml_str(text(data)?).map_err(|e| e.to_string())?;
    let ros = parse_ros_args(&[]).map_err(|e| e.to_string())?;
    let l = launch(cfg.node, &ros, &[], &HashMap::new()).map_err(|e| e.to_string())?;
    Ok(l.names.fqn())
}

/// A ROS 2 parameter file (`--params-file`), for the node `/gearbox_monitor`.
pub fn params_file(data: &[u8]) -> Outcome {
    let t = text(data)?;
    let fqn = "/gearbox_monitor";
    let direct = parse_params_file("fuzz.yaml", t, fqn).map_err(|e| e.to_string());
    let ros = parse_ros_args(&[]).map_err(|e| e.to_string())?;
    let files = [("fuzz.yaml".to_string(), t.to_string())];
    let l = launch(builtin_settings(), &ros, &files, &HashMap::new());
    let n = direct?.len();
    let l = l.map_err(|e| e.to_string())?;
    Ok(format!(
        "{n} parameters, {} not applied",
        l.not_applied.len()
    ))
}

/// A `--ros-args` block: the input's lines are the arguments.
pub fn ros_args(data: &[u8]) -> Outcome {
    let args: Vec<String> = text(data)?.split('\n').map(str::to_string).collect();
    // A whole command line (`run --ros-args … -- …`) is split as `main` splits it; a bare list
    // is the contents of a block.
    let block = if args.iter().any(|a| a == "--ros-args") {
        split_ros_args(&args).1
    } else {
        args
    };
    let ros = parse_ros_args(&block).map_err(|e| e.to_string())?;
    let l = launch(builtin_settings(), &ros, &[], &HashMap::new()).map_err(|e| e.to_string())?;
    Ok(l.names.fqn())
}

#[cfg(feature = "ros")]
pub use dds::{cdr, cdr_seeds};

#[cfg(feature = "ros")]
mod dds {
    use super::*;
    use std::sync::Arc;

    use gearbox_monitor::config::node_params;
    use gearbox_monitor::host::from_ros;
    use gearbox_monitor::host::lifecycle::{ChangeStateRequest, EmptyRequest};
    use gearbox_monitor::msgs::{
        Clock, Empty, Float64, Header, Keyphasor, Measurement, ShaftSpeed, Time, TriggerRequest,
        UncertainParameter as UncertainMsg, Waveform,
    };
    use gearbox_monitor::node::band::{Band, BandModel, BoundKind, UncertainParameter};
    use gearbox_monitor::node::clock::{NodeClock, TimeSource};
    use gearbox_monitor::node::lifecycle::Lifecycle;
    use gearbox_monitor::node::monitor::Monitor;
    use gearbox_monitor::node::tracked::{channel_info, Tracking};
    use ros2_client::dds::rustdds::no_key::DeserializerAdapter;
    use ros2_client::dds::rustdds::serialization::deserialize_from_cdr_with_rep_id;
    use ros2_client::dds::rustdds::{CDRDeserializerAdapter, RepresentationIdentifier};
    use ros2_client::parameters::{Parameter, ParameterValue};
    use ros2_client::rcl_interfaces::{
        DescribeParametersRequest, GetParameterTypesRequest, GetParametersRequest,
        ListParametersRequest, SetParametersRequest,
    };
    use serde::de::DeserializeOwned;

    /// Which message a CDR input is (its first byte, modulo the number of kinds).
    #[derive(Debug, Clone, Copy, PartialEq, Eq)]
    pub enum CdrKind {
        /// `std_msgs/Float64` on the speed topic.
        SpeedFloat64,
        /// `gearbox_monitor_msgs/ShaftSpeed`.
        ShaftSpeed,
        /// `std_msgs/Float64` on the measured topic.
        MeasuredFloat64,
        /// `gearbox_monitor_msgs/Measurement`.
        Measurement,
        /// `gearbox_monitor_msgs/UncertainParameter` (every `uncertain/*` topic).
        Uncertain,
        /// `std_msgs/Empty` on the acknowledge topic.
        Empty,
        /// `rosgraph_msgs/Clock`.
        Clock,
        /// `gearbox_monitor_msgs/Waveform`.
        Waveform,
        /// `gearbox_monitor_msgs/Keyphasor`.
        Keyphasor,
        /// `std_srvs/Trigger` request (acknowledge and calibration services).
        Trigger,
        /// `rcl_interfaces/ListParameters` request.
        ListParameters,
        /// `rcl_interfaces/GetParameters` request.
        GetParameters,
        /// `rcl_interfaces/GetParameterTypes` request.
        GetParameterTypes,
        /// `rcl_interfaces/SetParameters` (and `SetParametersAtomically`) request.
        SetParameters,
        /// `rcl_interfaces/DescribeParameters` request.
        DescribeParameters,
        /// `lifecycle_msgs/ChangeState` request (`run --managed`).
        ChangeState,
        /// `lifecycle_msgs/GetState` (and the other empty lifecycle requests).
        LifecycleEmpty,
    }

    impl CdrKind {
        /// Every kind, in the order of the selector byte.
        pub const ALL: [CdrKind; 17] = [
            CdrKind::SpeedFloat64,
            CdrKind::ShaftSpeed,
            CdrKind::MeasuredFloat64,
            CdrKind::Measurement,
            CdrKind::Uncertain,
            CdrKind::Empty,
            CdrKind::Clock,
            CdrKind::Waveform,
            CdrKind::Keyphasor,
            CdrKind::Trigger,
            CdrKind::ListParameters,
            CdrKind::GetParameters,
            CdrKind::GetParameterTypes,
            CdrKind::SetParameters,
            CdrKind::DescribeParameters,
            CdrKind::ChangeState,
            CdrKind::LifecycleEmpty,
        ];

        /// The selector byte of this kind.
        pub fn code(self) -> u8 {
            Self::ALL.iter().position(|k| *k == self).unwrap_or(0) as u8
        }
    }

    /// A fuzz input for `kind`: its selector byte, then the serialized payload (the 4-byte
    /// encapsulation header and the CDR body).
    pub fn cdr_input(kind: CdrKind, payload: &[u8]) -> Vec<u8> {
        let mut v = vec![kind.code()];
        v.extend_from_slice(payload);
        v
    }

    /// The 4-byte encapsulation header's representation identifier and the body after it.
    fn split(payload: &[u8]) -> Result<(RepresentationIdentifier, &[u8]), String> {
        if payload.len() < 4 {
            return Err(format!("{} bytes: no encapsulation header", payload.len()));
        }
        let rep = RepresentationIdentifier::from_bytes(&payload[..2])
            .map_err(|e| format!("representation identifier: {e}"))?;
        Ok((rep, &payload[4..]))
    }

    /// A topic sample, as a ros2-client `Subscription` decodes it (RustDDS's
    /// `CDRDeserializerAdapter` after the reader's check of the representation identifier).
    fn topic<T: DeserializeOwned + 'static>(payload: &[u8]) -> Result<T, String> {
        let (rep, body) = split(payload)?;
        if !<CDRDeserializerAdapter<T> as DeserializerAdapter<T>>::supported_encodings()
            .contains(&rep)
        {
            return Err(format!(
                "representation identifier {rep:?} is not supported"
            ));
        }
        <CDRDeserializerAdapter<T> as DeserializerAdapter<T>>::from_bytes(body, rep)
            .map_err(|e| format!("CDR: {e}"))
    }

    /// A service request, as a ros2-client `Server` decodes it (`ServiceMapping::Enhanced`: no
    /// header in the payload).
    fn request<T: DeserializeOwned>(payload: &[u8]) -> Result<T, String> {
        let (rep, body) = split(payload)?;
        deserialize_from_cdr_with_rep_id::<T>(body, rep)
            .map(|(m, _)| m)
            .map_err(|e| format!("CDR: {e}"))
    }

    /// A band that is the same at every speed, in range: the validation runs to the alarm.
    struct Flat;
    impl BandModel for Flat {
        fn id(&self) -> u64 {
            1
        }
        fn predict(&self, _speed: f64) -> Band {
            Band {
                mean: 1e-6,
                std: 1e-7,
                lower: 0.8e-6,
                upper: 1.2e-6,
                kind: BoundKind::Interval,
                in_range: true,
            }
        }
    }

    /// The node's monitor at start-up (built-in settings).
    fn monitor() -> Monitor {
        Monitor::new(builtin_settings(), 0.0)
    }

    /// A simulated-time clock that has had one `/clock` sample.
    fn sim_clock() -> NodeClock {
        let mut c = NodeClock::new(TimeSource::Simulated, 0.0);
        c.on_clock(1.0, 0.0);
        c
    }

    /// The tracked channels of the built-in configuration (probe_x, accel_x).
    fn tracking() -> Result<Tracking, String> {
        static CFG: std::sync::OnceLock<Config> = std::sync::OnceLock::new();
        let cfg = CFG.get_or_init(Config::default_builtin);
        let infos = cfg
            .tracking
            .channels
            .iter()
            .filter_map(|c| {
                let s = cfg.tracking.sensor(&c.sensor)?;
                Some(channel_info(
                    &c.name,
                    c.order,
                    s.quantity,
                    11,
                    s.direction,
                    cfg.tracking.tracker.reference,
                ))
            })
            .collect();
        Tracking::new(&cfg.tracking, infos, &builtin_settings(), 0.0).map_err(|e| e.to_string())
    }

    /// Names asked of the parameter services: each looked up as `answer` does.
    fn names(names: &[String]) -> Outcome {
        let known = names
            .iter()
            .filter(|n| {
                let _ = node_params::is_read_only(n);
                node_params::describe(n).is_some()
            })
            .count();
        Ok(format!("{known} of {} names described", names.len()))
    }

    /// A CDR input: the selector byte ([`CdrKind`]), then the serialized payload. Decoded as
    /// RustDDS decodes it for the node, then through the node's validation of that message.
    pub fn cdr(data: &[u8]) -> Outcome {
        let Some((&sel, payload)) = data.split_first() else {
            return Err("empty input: no message selector".into());
        };
        let kind = CdrKind::ALL[sel as usize % CdrKind::ALL.len()];
        let refused = |e: String| format!("{kind:?}: {e}");
        match kind {
            CdrKind::SpeedFloat64 => {
                let m: Float64 = topic(payload)?;
                let (p, _) = monitor()
                    .on_speed(1.0, m.data, &Flat, Header::default())
                    .map_err(|e| refused(e.to_string()))?;
                Ok(format!("band upper {}", p.upper))
            }
            CdrKind::ShaftSpeed => {
                let m: ShaftSpeed = topic(payload)?;
                let t = sim_clock().sample_time(Some(&m.header.stamp), 0.0);
                let (p, _) = monitor()
                    .on_speed(t, m.speed, &Flat, m.header)
                    .map_err(|e| refused(e.to_string()))?;
                Ok(format!("band upper {}", p.upper))
            }
            CdrKind::MeasuredFloat64 => {
                let m: Float64 = topic(payload)?;
                let c = monitor()
                    .on_measurement(1.0, m.data)
                    .map_err(|e| refused(e.to_string()))?;
                Ok(format!("changed {c}"))
            }
            CdrKind::Measurement => {
                let m: Measurement = topic(payload)?;
                let t = sim_clock().sample_time(Some(&m.header.stamp), 0.0);
                let mut mon = monitor();
                mon.on_speed(t, 600.0, &Flat, Header::default())
                    .map_err(|e| refused(e.to_string()))?;
                let c = mon
                    .on_measurement(t, m.amplitude)
                    .map_err(|e| refused(e.to_string()))?;
                Ok(format!("changed {c}"))
            }
            CdrKind::Uncertain => {
                let m: UncertainMsg = topic(payload)?;
                let mut mon = monitor();
                for k in UncertainParameter::NODE {
                    mon.on_uncertain(k, m.scale, m.deviation)
                        .map_err(|e| refused(e.to_string()))?;
                }
                Ok("accepted".into())
            }
            CdrKind::Empty => {
                let _: Empty = topic(payload)?;
                Ok(format!("acknowledged {}", monitor().acknowledge()))
            }
            CdrKind::Clock => {
                let m: Clock = topic(payload)?;
                let mut c = sim_clock();
                c.on_clock(m.clock.as_secs_f64(), 0.5);
                Ok(format!(
                    "sample time {}",
                    c.sample_time(Some(&m.clock), 0.5)
                ))
            }
            CdrKind::Waveform => {
                let w: Waveform = topic(payload)?;
                let mut tr = tracking()?;
                let models: Vec<Arc<dyn BandModel>> = (0..tr.monitors().len())
                    .map(|_| Arc::new(Flat) as Arc<dyn BandModel>)
                    .collect();
                tr.on_pulses(&[Time::from_nanos(0), Time::from_nanos(10_000_000)]);
                let outs = tr
                    .on_waveform(1.0, &w, &models)
                    .map_err(|e| refused(e.to_string()))?;
                Ok(format!("{} blocks", outs.len()))
            }
            CdrKind::Keyphasor => {
                let k: Keyphasor = topic(payload)?;
                let pulses = k.pulses;
                let mut tr = tracking()?;
                tr.on_pulses(&pulses);
                match tr.last_rejection() {
                    Some(r) => Err(refused(r.to_string())),
                    None => Ok(format!("{} pulses", pulses.len())),
                }
            }
            CdrKind::Trigger => {
                let _: TriggerRequest = request(payload)?;
                Ok("trigger".into())
            }
            CdrKind::ListParameters => {
                let r: ListParametersRequest = request(payload)?;
                let (n, p) = node_params::list(node_params::names(), &r.prefixes, r.depth);
                Ok(format!("{} names, {} prefixes", n.len(), p.len()))
            }
            CdrKind::GetParameters => names(&request::<GetParametersRequest>(payload)?.names),
            CdrKind::GetParameterTypes => {
                names(&request::<GetParameterTypesRequest>(payload)?.names)
            }
            CdrKind::DescribeParameters => {
                names(&request::<DescribeParametersRequest>(payload)?.names)
            }
            CdrKind::SetParameters => {
                let r: SetParametersRequest = request(payload)?;
                let mut settings = builtin_settings();
                for p in r.parameter.into_iter().map(Parameter::from) {
                    let v = from_ros(&p.value)
                        .ok_or_else(|| refused(format!("parameter {}: {:?}", p.name, p.value)))?;
                    node_params::check_range(&p.name, &v).map_err(|e| refused(e.to_string()))?;
                    settings
                        .apply_param(&p.name, &v)
                        .map_err(|e| refused(e.to_string()))?;
                }
                settings.validate().map_err(|e| refused(e.to_string()))?;
                Ok("parameters set".into())
            }
            CdrKind::ChangeState => {
                let r: ChangeStateRequest = request(payload)?;
                let cb = Lifecycle::new()
                    .begin(r.transition.request())
                    .map_err(|e| refused(e.to_string()))?;
                Ok(format!("{cb:?}"))
            }
            CdrKind::LifecycleEmpty => {
                let _: EmptyRequest = request(payload)?;
                Ok("lifecycle request".into())
            }
        }
    }

    /// The CDR seeds (name, fuzz input): every subscribed message and service request,
    /// little-endian (and a few big-endian), each behind its selector byte.
    pub fn cdr_seeds() -> Vec<(&'static str, Vec<u8>)> {
        use gearbox_monitor::host::lifecycle::Transition;
        use gearbox_monitor::telemetry::cdr::encode;
        use ros2_client::parameters::raw;
        use CdrKind as K;

        let stamp = Time {
            sec: 1_767_225_600,
            nanosec: 250_000_000,
        };
        let header = Header {
            stamp,
            frame_id: "gearbox".into(),
        };
        let be = |body: Vec<u8>| [vec![0, 0, 0, 0], body].concat();
        let wave = Waveform {
            header: header.clone(),
            sensor: "probe_x".into(),
            node: 11,
            direction: Waveform::DIRECTION_X,
            quantity: Waveform::QUANTITY_DISPLACEMENT,
            sample_rate: 25_600.0,
            samples: (0..48).map(|i| 1e-6 * (i as f64 * 0.4).sin()).collect(),
        };
        let param = |name: &str, value| {
            raw::Parameter::from(Parameter {
                name: name.into(),
                value,
            })
        };
        let seeds: Vec<(&str, K, Vec<u8>)> = vec![
            ("speed", K::SpeedFloat64, encode(&Float64 { data: 600.0 })),
            (
                "speed_be",
                K::SpeedFloat64,
                be(
                    ros2_client::dds::rustdds::cdr_encoding::to_vec::<_, byteorder::BigEndian>(
                        &Float64 { data: 600.0 },
                    )
                    .unwrap(),
                ),
            ),
            (
                "shaft_speed",
                K::ShaftSpeed,
                encode(&ShaftSpeed {
                    header: header.clone(),
                    speed: 612.5,
                }),
            ),
            (
                "measured",
                K::MeasuredFloat64,
                encode(&Float64 { data: 1.1e-6 }),
            ),
            (
                "measurement",
                K::Measurement,
                encode(&Measurement {
                    header: header.clone(),
                    amplitude: 1.3e-6,
                }),
            ),
            (
                "uncertain",
                K::Uncertain,
                encode(&UncertainMsg {
                    header: header.clone(),
                    scale: 1.1,
                    deviation: 0.1,
                }),
            ),
            (
                "empty",
                K::Empty,
                encode(&Empty {
                    structure_needs_at_least_one_member: 0,
                }),
            ),
            ("clock", K::Clock, encode(&Clock { clock: stamp })),
            ("waveform", K::Waveform, encode(&wave)),
            (
                "waveform_be",
                K::Waveform,
                be(
                    ros2_client::dds::rustdds::cdr_encoding::to_vec::<_, byteorder::BigEndian>(
                        &wave,
                    )
                    .unwrap(),
                ),
            ),
            (
                "keyphasor",
                K::Keyphasor,
                encode(&Keyphasor {
                    header: header.clone(),
                    pulses: vec![
                        stamp,
                        Time {
                            sec: stamp.sec,
                            nanosec: 260_000_000,
                        },
                    ],
                }),
            ),
            (
                "trigger",
                K::Trigger,
                encode(&TriggerRequest {
                    structure_needs_at_least_one_member: 0,
                }),
            ),
            (
                "list",
                K::ListParameters,
                encode(&ListParametersRequest {
                    prefixes: vec!["alarm".into()],
                    depth: 2,
                }),
            ),
            (
                "get",
                K::GetParameters,
                encode(&GetParametersRequest {
                    names: vec!["alarm.margin".into(), "max_speed".into(), "nope".into()],
                }),
            ),
            (
                "types",
                K::GetParameterTypes,
                encode(&GetParameterTypesRequest {
                    names: vec!["speed_unit".into()],
                }),
            ),
            (
                "describe",
                K::DescribeParameters,
                encode(&DescribeParametersRequest {
                    names: vec!["alarm.on_delay".into(), "excitation.scale".into()],
                }),
            ),
            (
                "set",
                K::SetParameters,
                encode(&SetParametersRequest {
                    parameter: vec![
                        param("alarm.margin", ParameterValue::Double(0.3)),
                        param("alarm.latching", ParameterValue::Boolean(true)),
                        param("hardware_id", ParameterValue::String("gb-7".into())),
                        param("mesh_stiffness.deviation", ParameterValue::Double(0.05)),
                        param("max_speed", ParameterValue::Double(1500.0)),
                    ],
                }),
            ),
            (
                "change_state",
                K::ChangeState,
                encode(&ChangeStateRequest {
                    transition: Transition {
                        id: 1,
                        label: String::new(),
                    },
                }),
            ),
            (
                "change_state_label",
                K::ChangeState,
                encode(&ChangeStateRequest {
                    transition: Transition {
                        id: 0,
                        label: "configure".into(),
                    },
                }),
            ),
            (
                "get_state",
                K::LifecycleEmpty,
                encode(&EmptyRequest {
                    structure_needs_at_least_one_member: 0,
                }),
            ),
        ];
        seeds
            .into_iter()
            .map(|(name, kind, payload)| (name, cdr_input(kind, &payload)))
            .collect()
    }
}
