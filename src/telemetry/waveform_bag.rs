//! Raw-signal recordings as rosbag2 MCAP (profile `ros2`): `gearbox_monitor_msgs/msg/Waveform` on
//! `/vibration/waveform`, `gearbox_monitor_msgs/msg/Keyphasor` on `/keyphasor` and
//! `std_msgs/msg/Float64` on `/shaft_speed`, in CDR through the library RustDDS uses
//! ([`super::cdr`]). The schemas are the `.msg` texts with their dependencies, as rosbag2 writes
//! them, so `rosbags` and `ros2 bag` read the files; we read theirs.

use std::collections::BTreeMap;
use std::io::Cursor;
use std::ops::ControlFlow;

use super::cdr::{decode, decode_float64, encode, encode_float64};
use super::mcap_walk::McapFile;
use super::{TelemetryError, Truncation};
use crate::msgs::{Keyphasor, Time, Waveform};

/// Topics of a raw-signal recording.
pub const WAVEFORM_TOPIC: &str = "/vibration/waveform";
pub const KEYPHASOR_TOPIC: &str = "/keyphasor";
pub const SPEED_TOPIC: &str = "/shaft_speed";

const RULE: &str =
    "================================================================================\n";
const HEADER_DEF: &str = "builtin_interfaces/Time stamp\nstring frame_id\n";
const TIME_DEF: &str = "int32 sec\nuint32 nanosec\n";

/// The rosbag2 `ros2msg` schema text of a message with `fields` that uses Header (and Time).
fn schema_text(fields: &str) -> String {
    format!(
        "{fields}\n{RULE}MSG: std_msgs/Header\n{HEADER_DEF}\n{RULE}MSG: builtin_interfaces/Time\n{TIME_DEF}"
    )
}

/// The `.msg` text of Waveform without comments (what rosbag2 stores is the text as written;
/// comments are allowed but not needed).
const WAVEFORM_FIELDS: &str = "uint8 QUANTITY_DISPLACEMENT=0\nuint8 QUANTITY_VELOCITY=1\nuint8 QUANTITY_ACCELERATION=2\nuint8 DIRECTION_X=0\nuint8 DIRECTION_Y=1\nstd_msgs/Header header\nstring sensor\nuint32 node\nuint8 direction\nuint8 quantity\nfloat64 sample_rate\nfloat64[] samples\n";
const KEYPHASOR_FIELDS: &str = "std_msgs/Header header\nbuiltin_interfaces/Time[] pulses\n";

/// One message of a raw-signal recording.
#[derive(Debug, Clone, PartialEq)]
pub enum RawMessage {
    Waveform(Waveform),
    /// Pulse times, as recorded.
    Pulses(Vec<Time>),
    /// Shaft speed [rad/s].
    Speed(f64),
}

/// A raw-signal recording: its messages in log-time order, with their log times (integer
/// nanoseconds since the epoch, as MCAP has them: subtract before converting to f64 seconds)
/// [ns], and what was skipped.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RawRecording {
    pub messages: Vec<(u64, RawMessage)>,
    /// Messages on other topics, by topic.
    pub unknown_topics: BTreeMap<String, u64>,
    /// Set when the file ends early (no footer): the messages are every complete one before the
    /// cut.
    pub truncated: Option<Truncation>,
}

impl RawRecording {
    /// What was skipped or lost, as sentences for a report: messages on unknown topics, and a
    /// truncated file's cut. Empty when everything was read.
    pub fn notes(&self) -> Vec<String> {
        let mut v: Vec<String> = super::unknown_topics_note(&self.unknown_topics)
            .into_iter()
            .collect();
        if let Some(t) = &self.truncated {
            v.push(t.note());
        }
        v
    }

    /// Counts of waveform, keyphasor and speed messages.
    pub fn counts(&self) -> (usize, usize, usize) {
        let mut c = (0, 0, 0);
        for (_, m) in &self.messages {
            match m {
                RawMessage::Waveform(_) => c.0 += 1,
                RawMessage::Pulses(_) => c.1 += 1,
                RawMessage::Speed(_) => c.2 += 1,
            }
        }
        c
    }
}

fn mcap_err(e: mcap::McapError) -> TelemetryError {
    TelemetryError::Mcap(e.to_string())
}

/// Whether an MCAP file carries raw waveforms (a message on [`WAVEFORM_TOPIC`] before any
/// damage; a file that cannot be read says no, and its reader then names the damage).
pub fn has_waveforms(bytes: &[u8]) -> bool {
    let mut found = false;
    let _ = McapFile::open(bytes).and_then(|f| {
        f.walk(|m| {
            found = m.channel.topic == WAVEFORM_TOPIC;
            Ok(if found {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            })
        })
    });
    found
}

/// Reads a raw-signal recording; a message of the wrong type is an error naming its number, a
/// damaged file one naming the record's offset. A truncated file (no footer: the recorder died)
/// gives every complete message before the cut and says so in [`RawRecording::truncated`].
pub fn read(bytes: &[u8]) -> Result<RawRecording, TelemetryError> {
    let mut rec = RawRecording::default();
    let mut stamped: Vec<(u64, RawMessage)> = Vec::new();
    let walk = McapFile::open(bytes)?.walk(|m| {
        let topic = m.channel.topic.as_str();
        let bad = |reason: String| TelemetryError::Message {
            message: m.number,
            topic: topic.to_string(),
            reason,
        };
        let schema = m.channel.schema.as_ref().map(|s| s.name.as_str());
        let expect = |name: &str| {
            if schema == Some(name) && m.channel.message_encoding == "cdr" {
                Ok(())
            } else {
                Err(bad(format!(
                    "type {schema:?} in `{}`, expected {name} in cdr",
                    m.channel.message_encoding
                )))
            }
        };
        let msg = match topic {
            WAVEFORM_TOPIC => {
                expect("gearbox_monitor_msgs/msg/Waveform")?;
                RawMessage::Waveform(decode(m.data).map_err(|e| bad(e.to_string()))?)
            }
            KEYPHASOR_TOPIC => {
                expect("gearbox_monitor_msgs/msg/Keyphasor")?;
                let k: Keyphasor = decode(m.data).map_err(|e| bad(e.to_string()))?;
                RawMessage::Pulses(k.pulses)
            }
            SPEED_TOPIC => {
                expect(super::bag::FLOAT64)?;
                RawMessage::Speed(decode_float64(m.data).map_err(|e| bad(e.to_string()))?)
            }
            other => {
                *rec.unknown_topics.entry(other.to_string()).or_default() += 1;
                return Ok(ControlFlow::Continue(()));
            }
        };
        stamped.push((m.log_time, msg));
        Ok(ControlFlow::Continue(()))
    })?;
    rec.truncated = walk.truncated;
    stamped.sort_by_key(|(t, _)| *t);
    rec.messages = stamped;
    Ok(rec)
}

/// Writes `messages` (log times in ns since the epoch, increasing) as a rosbag2 MCAP file with
/// zstd-compressed chunks; a keyphasor message is stamped with its log time.
pub fn write(messages: &[(u64, RawMessage)]) -> Result<Vec<u8>, TelemetryError> {
    let mut w = mcap::WriteOptions::new()
        .profile("ros2")
        .library("gearbox_monitor")
        .create(Cursor::new(Vec::new()))
        .map_err(mcap_err)?;
    let qos = BTreeMap::from([("offered_qos_profiles".to_string(), String::new())]);
    let wave_schema = w
        .add_schema(
            "gearbox_monitor_msgs/msg/Waveform",
            "ros2msg",
            schema_text(WAVEFORM_FIELDS).as_bytes(),
        )
        .map_err(mcap_err)?;
    let key_schema = w
        .add_schema(
            "gearbox_monitor_msgs/msg/Keyphasor",
            "ros2msg",
            schema_text(KEYPHASOR_FIELDS).as_bytes(),
        )
        .map_err(mcap_err)?;
    let speed_schema = w
        .add_schema(super::bag::FLOAT64, "ros2msg", b"float64 data\n")
        .map_err(mcap_err)?;
    let wave = w
        .add_channel(wave_schema, WAVEFORM_TOPIC, "cdr", &qos)
        .map_err(mcap_err)?;
    let key = w
        .add_channel(key_schema, KEYPHASOR_TOPIC, "cdr", &qos)
        .map_err(mcap_err)?;
    let speed = w
        .add_channel(speed_schema, SPEED_TOPIC, "cdr", &qos)
        .map_err(mcap_err)?;
    for (i, (t, m)) in messages.iter().enumerate() {
        let (channel, data) = match m {
            RawMessage::Waveform(wf) => (wave, encode(wf)),
            RawMessage::Pulses(p) => (
                key,
                encode(&Keyphasor {
                    header: crate::msgs::Header {
                        stamp: Time::from_nanos(i64::try_from(*t).unwrap_or(i64::MAX)),
                        frame_id: String::new(),
                    },
                    pulses: p.clone(),
                }),
            ),
            RawMessage::Speed(v) => (speed, encode_float64(*v)),
        };
        let ns = *t;
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence: i as u32,
            log_time: ns,
            publish_time: ns,
        };
        w.write_to_known_channel(&header, &data).map_err(mcap_err)?;
    }
    w.finish().map_err(mcap_err)?;
    Ok(w.into_inner().into_inner())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_of_every_message_kind() {
        let wf = Waveform {
            header: crate::msgs::Header {
                stamp: crate::msgs::Time::from_secs_f64(1_767_225_600.25),
                frame_id: String::new(),
            },
            sensor: "accel_x".into(),
            node: 11,
            direction: Waveform::DIRECTION_X,
            quantity: Waveform::QUANTITY_ACCELERATION,
            sample_rate: 25_600.0,
            samples: vec![0.5, -0.25, 1e-3],
        };
        let s = 1_767_225_600_000_000_000_u64;
        let pulses = vec![
            Time::from_nanos(s as i64 + 100_000_001),
            Time::from_nanos(s as i64 + 190_000_003),
        ];
        let msgs = vec![
            (s + 200_000_000, RawMessage::Pulses(pulses.clone())),
            (s + 300_000_007, RawMessage::Waveform(wf.clone())),
            (s + 350_000_000, RawMessage::Speed(620.0)),
        ];
        let bytes = write(&msgs).unwrap();
        assert!(has_waveforms(&bytes));
        let back = read(&bytes).unwrap();
        assert_eq!(back.counts(), (1, 1, 1));
        assert_eq!(back.messages[1].1, RawMessage::Waveform(wf));
        // Log times and pulse times come back to the nanosecond.
        assert_eq!(back.messages, msgs);
        let amplitude_only = super::super::bag::write(&[], &Default::default(), 0).unwrap();
        assert!(!has_waveforms(&amplitude_only));
    }
}
