//! Telemetry as a rosbag2 MCAP file (profile `ros2`): `std_msgs/msg/Float64` in CDR on a speed
//! topic [rad/s] and a measured topic [m], written with the `mcap` crate and read by the bounded
//! walker of [`super::mcap_walk`]. The time of a sample is the message's log time, relative to the
//! first message.

use std::collections::BTreeMap;
use std::io::Cursor;
use std::ops::ControlFlow;

use super::cdr::{decode_float64, encode_float64};
use super::mcap_walk::McapFile;
use super::{Recording, Row, Sample, Signal, TelemetryError};

/// The ROS 2 type both topics carry.
pub const FLOAT64: &str = "std_msgs/msg/Float64";

/// Topic names of the two signals (as recorded, fully qualified).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Topics {
    pub speed: String,
    pub measured: String,
}

impl Default for Topics {
    fn default() -> Self {
        Topics {
            speed: "/shaft_speed".into(),
            measured: "/vibration/measured".into(),
        }
    }
}

fn mcap_err(e: mcap::McapError) -> TelemetryError {
    TelemetryError::Mcap(e.to_string())
}

/// Reads a rosbag2 MCAP file. Messages on other topics are skipped and counted; a speed or measured
/// message that is not a CDR `Float64` is an error naming the message number (1-based, file order).
/// A damaged file is an error naming the record's offset; a truncated one (no footer: the recorder
/// died) gives every complete message before the cut, and says so in
/// [`Recording::truncated`].
pub fn read(bytes: &[u8], topics: &Topics) -> Result<Recording, TelemetryError> {
    let file = McapFile::open(bytes)?;
    if file.profile != "ros2" {
        return Err(TelemetryError::Profile {
            profile: file.profile,
        });
    }
    let mut rec = Recording::default();
    let mut stamped: Vec<(u64, Sample)> = Vec::new();
    let mut last_log_time = 0u64;
    let walk = file.walk(|m| {
        rec.records += 1;
        let topic = &m.channel.topic;
        let signal = if *topic == topics.speed {
            Signal::Speed
        } else if *topic == topics.measured {
            Signal::Measured
        } else {
            *rec.unknown_topics.entry(topic.clone()).or_default() += 1;
            return Ok(ControlFlow::Continue(()));
        };
        let bad = |reason: String| TelemetryError::Message {
            message: m.number,
            topic: topic.clone(),
            reason,
        };
        let schema = m.channel.schema.as_ref().map(|s| s.name.as_str());
        if schema != Some(FLOAT64) {
            return Err(bad(format!("type {schema:?}, expected {FLOAT64}")));
        }
        if m.channel.message_encoding != "cdr" {
            return Err(bad(format!(
                "message encoding `{}`, expected `cdr`",
                m.channel.message_encoding
            )));
        }
        let value = decode_float64(m.data).map_err(|e| bad(e.to_string()))?;
        if m.log_time < last_log_time {
            rec.reordered += 1;
        }
        last_log_time = last_log_time.max(m.log_time);
        stamped.push((
            m.log_time,
            Sample {
                time: 0.0,
                signal,
                value,
            },
        ));
        Ok(ControlFlow::Continue(()))
    })?;
    rec.truncated = walk.truncated;
    // Replay in log-time order (stable: equal stamps keep their file order).
    stamped.sort_by_key(|(t, _)| *t);
    let t0 = stamped.first().map_or(0, |(t, _)| *t);
    rec.samples = stamped
        .into_iter()
        .map(|(t, s)| Sample {
            // Division (not × 1e-9) gives the nearest double: 6_640_000_000 ns → 6.64 s exactly.
            time: (t - t0) as f64 / 1e9,
            ..s
        })
        .collect();
    Ok(rec)
}

/// Writes rows as a rosbag2 MCAP file: per row a speed message then a measured message, both
/// logged at `start + time` [ns since the epoch]; zstd-compressed chunks as rosbag2 writes them.
pub fn write(rows: &[Row], topics: &Topics, start_ns: u64) -> Result<Vec<u8>, TelemetryError> {
    let mut w = mcap::WriteOptions::new()
        .profile("ros2")
        .library("gearbox_monitor")
        .create(Cursor::new(Vec::new()))
        .map_err(mcap_err)?;
    let schema = w
        .add_schema(FLOAT64, "ros2msg", b"float64 data\n")
        .map_err(mcap_err)?;
    let qos = BTreeMap::from([("offered_qos_profiles".to_string(), String::new())]);
    let speed = w
        .add_channel(schema, &topics.speed, "cdr", &qos)
        .map_err(mcap_err)?;
    let measured = w
        .add_channel(schema, &topics.measured, "cdr", &qos)
        .map_err(mcap_err)?;
    for (i, r) in rows.iter().enumerate() {
        let t = start_ns + (r.time * 1e9).round() as u64;
        for (channel, value) in [(speed, r.speed), (measured, r.measured)] {
            let header = mcap::records::MessageHeader {
                channel_id: channel,
                sequence: i as u32,
                log_time: t,
                publish_time: t,
            };
            w.write_to_known_channel(&header, &encode_float64(value))
                .map_err(mcap_err)?;
        }
    }
    w.finish().map_err(mcap_err)?;
    Ok(w.into_inner().into_inner())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_counts_unknown_topics() {
        let rows: Vec<Row> = (0..50)
            .map(|i| Row {
                time: i as f64 * 0.02,
                speed: 600.0 + i as f64,
                measured: 1e-6 * (1.0 + i as f64),
            })
            .collect();
        let topics = Topics::default();
        let bytes = write(&rows, &topics, 1_700_000_000_000_000_000).unwrap();
        let rec = read(&bytes, &topics).unwrap();
        assert_eq!(rec.records, 100);
        let back = crate::telemetry::rows_to_samples(&rows);
        assert_eq!(rec.samples.len(), back.len());
        for (a, b) in rec.samples.iter().zip(&back) {
            assert_eq!((a.signal, a.value), (b.signal, b.value));
            assert!((a.time - b.time).abs() < 1e-9);
        }
        // Read with another speed topic: those messages are skipped and counted, not lost.
        let other = Topics {
            speed: "/other".into(),
            ..Topics::default()
        };
        let rec = read(&bytes, &other).unwrap();
        assert_eq!(rec.unknown_topics.get("/shaft_speed"), Some(&50));
        assert_eq!(rec.samples.len(), 50);
        assert!(
            rec.summary().contains("/shaft_speed (50)"),
            "{}",
            rec.summary()
        );
    }
}
