//! Our CDR bytes vs `rosbags` reading the same `.msg` files (driven by `tests/interop/cdr.sh`).
//!
//! Writes every case as NAME.cdr (our bytes, CDR little-endian with the 4-byte encapsulation
//! header) plus NAME.json (the values), runs the Python checker, which demands that rosbags read
//! exactly those values and serialise them to the same bytes, then reads rosbags' bytes back.

use std::path::Path;

use gearbox_monitor::msgs::*;
use gearbox_monitor::telemetry::cdr;
use serde::{de::DeserializeOwned, Serialize};

const CDR_LE: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// Our bytes: the codec the recordings use.
fn to_cdr<T: Serialize>(v: &T) -> Vec<u8> {
    cdr::encode(v)
}

/// Bytes read back, demanding the little-endian header rosbags writes.
fn from_cdr<T: DeserializeOwned>(b: &[u8]) -> T {
    assert_eq!(b[..4], CDR_LE, "encapsulation header");
    cdr::decode(b).unwrap()
}

fn header(frame: &str) -> Header {
    Header {
        stamp: Time {
            sec: 1_700_000_123,
            nanosec: 456_789_012,
        },
        frame_id: frame.into(),
    }
}

/// Reads rosbags' bytes back and compares with the value we wrote.
type CheckBack = Box<dyn Fn(&[u8])>;

struct Case {
    name: &'static str,
    typename: &'static str,
    bytes: Vec<u8>,
    json: serde_json::Value,
    check_back: CheckBack,
}

fn case<T>(name: &'static str, typename: &'static str, v: T) -> Case
where
    T: Serialize + DeserializeOwned + PartialEq + std::fmt::Debug + 'static,
{
    let bytes = to_cdr(&v);
    let json = serde_json::to_value(&v).unwrap();
    Case {
        name,
        typename,
        bytes,
        json,
        check_back: Box::new(move |b| assert_eq!(from_cdr::<T>(b), v, "{name} read back")),
    }
}

fn cases() -> Vec<Case> {
    vec![
        case(
            "prediction",
            "gearbox_monitor_msgs/msg/Prediction",
            Prediction {
                header: header("gearbox"),
                shaft_speed: 620.5,
                monitored_node: 11,
                direction: Prediction::DIRECTION_Y,
                mean: 1.25e-6,
                std: 3.5e-8,
                lower: 1.1e-6,
                upper: 1.4e-6,
                alarm_threshold: 1.54e-6,
                bounds_kind: Prediction::BOUNDS_QUANTILE,
                in_range: true,
                surrogate_id: 0x0102_0304_0506_0708,
                band_source: Prediction::BAND_CALIBRATED,
                calibration_id: 3,
                alarm_armed: true,
                channel: "mesh_46x".into(),
                order: 46.0,
                quantity: Waveform::QUANTITY_ACCELERATION,
                measurement_lower: 1.05e-6,
                measurement_upper: 1.45e-6,
                measurement_coverage: 0.95,
            },
        ),
        case(
            "alarm",
            "gearbox_monitor_msgs/msg/AlarmState",
            AlarmState {
                header: header(""),
                state: 4,
                asserted: true,
                latched: true,
                decision: 0,
                measured: 2.0e-6,
                lower: 1.1e-6,
                upper: 1.4e-6,
                threshold: 1.54e-6,
                residual: 0.46e-6,
                shaft_speed: 600.0,
                surrogate_id: 7,
                calibration_id: 0,
                channel: "measured".into(),
                order: 1.0,
            },
        ),
        case(
            "waveform",
            "gearbox_monitor_msgs/msg/Waveform",
            Waveform {
                header: header("probe_x"),
                sensor: "probe_x".into(),
                node: 11,
                direction: Waveform::DIRECTION_Y,
                quantity: Waveform::QUANTITY_VELOCITY,
                sample_rate: 25_600.0,
                samples: vec![1.5e-6, -2.25e-6, 0.0, 3.0e-7, -1e-12],
            },
        ),
        case(
            "order_track",
            "gearbox_monitor_msgs/msg/OrderTrack",
            OrderTrack {
                header: header("gb"),
                channel: "mesh_x".into(),
                sensor: "accel_x".into(),
                order: 46.0,
                quantity: Waveform::QUANTITY_ACCELERATION,
                shaft_speed: 620.0,
                amplitude: 12.5,
                has_phase: true,
                phase: -1.25,
                block_start: 1_700_000_000.5,
                block_end: 1_700_000_000.66,
            },
        ),
        case(
            "keyphasor",
            "gearbox_monitor_msgs/msg/Keyphasor",
            Keyphasor {
                header: header(""),
                pulses: vec![
                    Time {
                        sec: 1_700_000_000,
                        nanosec: 1,
                    },
                    Time {
                        sec: 1_700_000_000,
                        nanosec: 10_000_000,
                    },
                ],
            },
        ),
        case(
            "calibration",
            "gearbox_monitor_msgs/msg/Calibration",
            Calibration {
                header: header("gb"),
                state: Calibration::STATE_CALIBRATED,
                calibration_id: 5,
                surrogate_id: 5,
                message: "calibrated on 750 samples in 0.7 s (misfit 0.99)".into(),
                attempts: 2,
                refused: 1,
                samples: 750,
                samples_needed: 400,
                speed_low: 586.4,
                speed_high: 638.8,
                span_needed: 41.9,
                noise: 0.0203,
                misfit: 0.994,
                model_error: 0.0,
                max_rhat: 1.03,
                min_ess: 605.0,
                regime: "level_and_shape".into(),
                source: "node commissioning".into(),
                unknowns: vec![
                    PosteriorSummary {
                        name: "excitation".into(),
                        mean: 1.358,
                        std: 0.025,
                        q05: 1.312,
                        q50: 1.3596,
                        q95: 1.398,
                        prior_low: 0.25,
                        prior_high: 4.0,
                        width_ratio: 0.027,
                        identification: "identified".into(),
                        edge: String::new(),
                        rhat: 1.026,
                        ess: 1326.0,
                    },
                    PosteriorSummary::default(),
                ],
            },
        ),
        case(
            "uncertain",
            "gearbox_monitor_msgs/msg/UncertainParameter",
            UncertainParameter {
                header: header("plant"),
                scale: 0.95,
                deviation: 0.15,
            },
        ),
        case(
            "measurement",
            "gearbox_monitor_msgs/msg/Measurement",
            Measurement {
                header: header("accelerometer_3"),
                amplitude: 4.2e-6,
            },
        ),
        case(
            "shaft_speed",
            "gearbox_monitor_msgs/msg/ShaftSpeed",
            ShaftSpeed {
                header: header("tacho_1"),
                speed: 612.5,
            },
        ),
        case(
            "clock",
            "rosgraph_msgs/msg/Clock",
            Clock {
                clock: Time {
                    sec: 7000,
                    nanosec: 250_000_000,
                },
            },
        ),
        case(
            "float64",
            "std_msgs/msg/Float64",
            Float64 { data: -1.0e300 },
        ),
        case("empty", "std_msgs/msg/Empty", Empty::default()),
        case(
            "diagnostics",
            "diagnostic_msgs/msg/DiagnosticArray",
            DiagnosticArray {
                header: header("x"),
                status: vec![
                    DiagnosticStatus {
                        level: DiagnosticStatus::WARN,
                        name: "gearbox_monitor: inputs".into(),
                        message: "shaft_speed stale".into(),
                        hardware_id: "gearbox-7".into(),
                        values: vec![
                            KeyValue {
                                key: "bad_speed".into(),
                                value: "3".into(),
                            },
                            KeyValue {
                                key: "λ µm".into(),
                                value: "ünïcode".into(),
                            },
                        ],
                    },
                    DiagnosticStatus::default(),
                ],
            },
        ),
    ]
}

#[test]
#[ignore = "needs python3 + rosbags: run tests/interop/cdr.sh"]
fn rosbags_reads_and_writes_the_same_bytes() {
    let cmd = std::env::var("GEARBOX_CDR_CHECK")
        .unwrap_or_else(|_| "python3 tests/interop/cdr_check.py".into());
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = std::env::temp_dir().join(format!("gearbox_cdr_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cases = cases();
    for c in &cases {
        std::fs::write(dir.join(format!("{}.cdr", c.name)), &c.bytes).unwrap();
        let spec = serde_json::json!({"type": c.typename, "value": c.json});
        std::fs::write(dir.join(format!("{}.json", c.name)), spec.to_string()).unwrap();
    }
    let mut parts = cmd.split_whitespace();
    let status = std::process::Command::new(parts.next().unwrap())
        .args(parts)
        .arg(root.join("msg/msg"))
        .arg(&dir)
        .current_dir(root)
        .status()
        .expect("start the rosbags checker");
    assert!(status.success(), "rosbags checker failed: {status}");
    for c in &cases {
        let theirs = std::fs::read(dir.join(format!("{}.rosbags.cdr", c.name))).unwrap();
        (c.check_back)(&theirs);
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// Layout facts that hold without rosbags: CDR alignment of a Float64 after the header, and
/// the size of a header-only prefix.
#[test]
fn cdr_layout_by_hand() {
    let b = to_cdr(&Float64 { data: 1.0 });
    assert_eq!(b.len(), 4 + 8);
    assert_eq!(&b[4..], &1.0f64.to_le_bytes());
    // Measurement: sec(4) nanosec(4) len(4) "ab\0"(3) pad to 8 → 16, then f64 at 16.
    let m = Measurement {
        header: Header {
            stamp: Time { sec: 1, nanosec: 2 },
            frame_id: "ab".into(),
        },
        amplitude: 3.0,
    };
    let b = to_cdr(&m);
    assert_eq!(&b[4..8], &1i32.to_le_bytes());
    assert_eq!(&b[8..12], &2u32.to_le_bytes());
    assert_eq!(&b[12..16], &3u32.to_le_bytes());
    assert_eq!(&b[16..19], b"ab\0");
    assert_eq!(&b[4 + 16..4 + 24], &3.0f64.to_le_bytes());
    assert_eq!(from_cdr::<Measurement>(&b), m);
}
