//! Plant telemetry away from DDS: the simulated plant, readers and writers of recorded telemetry
//! (CSV and rosbag2 MCAP), and the replay engine that runs the node's monitor over a recording.
//!
//! - [`plant`]: speed profile, "true" parameters drawn inside the bands, measured amplitude with
//!   noise, a fault injected at a time;
//! - [`csv`], [`bag`]: recordings as CSV (`time_s,speed_rad_s,measured_m`) and as rosbag2 MCAP
//!   (ros2 profile, CDR `std_msgs/msg/Float64` on the speed and measured topics);
//! - [`mcap_walk`]: the bounded MCAP reader under [`bag`] and [`waveform_bag`]: every length
//!   checked before it is used, chunks decompressed within a stated budget, a truncated file
//!   recovered;
//! - [`replay`]: the node's [`Monitor`](crate::node::monitor::Monitor) driven by a recording,
//!   deterministically and as fast as the band model answers;
//! - [`waveform_bag`], [`waveforms`]: raw-signal recordings (Waveform, Keyphasor, speed) as
//!   rosbag2 MCAP, the simulated plant's waveforms, and their replay through the tracked channels;
//! - [`sampled_band`]: a band model sampled from the low-rank rotor response, a stand-in for (and
//!   an independent check of) the PCE surrogate.
//!
//! Everything here is pure: readers take bytes or text, writers return them; the CLI does the I/O.

pub mod bag;
pub mod cdr;
pub mod csv;
pub mod mcap_walk;
pub mod plant;
pub mod replay;
pub mod sampled_band;
pub mod waveform_bag;
pub mod waveforms;

use std::collections::BTreeMap;

pub use crate::sample::{rows_to_samples, Row, Sample, Signal};

/// A recording read from a file, with what the reader skipped (never silently).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Recording {
    /// The samples in time order.
    pub samples: Vec<Sample>,
    /// Records (CSV data lines, MCAP messages) read.
    pub records: usize,
    /// Messages skipped because their topic is neither the speed nor the measured topic, by topic.
    pub unknown_topics: BTreeMap<String, u64>,
    /// Messages whose log time was earlier than the one before; replayed in time order.
    pub reordered: u64,
    /// CSV columns that were not used.
    pub ignored_columns: Vec<String>,
    /// Set when the file ends early (an MCAP file whose recorder died before the summary and
    /// footer): the samples are those of every complete message before the cut.
    pub truncated: Option<Truncation>,
}

/// Where a recording that ends early stops, and what was kept of it: every complete message
/// (inside complete chunks) before the first incomplete record, as `mcap recover` and
/// `ros2 bag reindex` keep them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Truncation {
    /// Length of the file: the byte at which it ends.
    pub at_byte: u64,
    /// Start of the first incomplete record (a byte offset): nothing from it on is read.
    pub record_offset: u64,
    /// Complete messages read before it (on every topic).
    pub messages_recovered: usize,
}

impl Truncation {
    /// One sentence for the reader of a report: where the file ends and what was recovered.
    pub fn note(&self) -> String {
        let inside = if self.record_offset < self.at_byte {
            format!(
                " inside a record that starts at byte {}",
                self.record_offset
            )
        } else {
            String::new()
        };
        format!(
            "the file is truncated: it ends at byte {}{inside} (no summary or footer); {} \
             complete messages before it were recovered",
            self.at_byte, self.messages_recovered
        )
    }
}

impl Recording {
    /// A one-paragraph account of what was read and what was skipped.
    pub fn summary(&self) -> String {
        let speeds = self
            .samples
            .iter()
            .filter(|s| s.signal == Signal::Speed)
            .count();
        let mut s = format!(
            "{} records: {} speed and {} measured samples",
            self.records,
            speeds,
            self.samples.len() - speeds
        );
        if let (Some(a), Some(b)) = (self.samples.first(), self.samples.last()) {
            s += &format!(", {:.3}–{:.3} s", a.time, b.time);
        }
        if let Some(note) = unknown_topics_note(&self.unknown_topics) {
            s += &format!("; {note}");
        }
        if self.reordered > 0 {
            s += &format!(
                "; {} messages were out of log-time order and are replayed in time order",
                self.reordered
            );
        }
        if !self.ignored_columns.is_empty() {
            s += &format!("; ignored columns: {}", self.ignored_columns.join(", "));
        }
        if let Some(t) = &self.truncated {
            s += &format!("; {}", t.note());
        }
        s
    }
}

/// Why a recording cannot be read. Every variant names the line or message and the value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TelemetryError {
    #[error("line 1: no header (expected e.g. `time_s,speed_rad_s,measured_m`)")]
    NoHeader,
    #[error("line 1: no column for {quantity} (accepted: {accepted}); header: `{header}`")]
    MissingColumn {
        quantity: &'static str,
        accepted: &'static str,
        header: String,
    },
    #[error("line 1: column `{column}` names no unit (use one of {accepted})")]
    NoUnit {
        column: String,
        accepted: &'static str,
    },
    #[error("line 1: two columns for {quantity}: `{first}` and `{second}`")]
    DuplicateColumn {
        quantity: &'static str,
        first: String,
        second: String,
    },
    #[error("line {line}: {found} fields, the header has {expected}")]
    FieldCount {
        line: usize,
        found: usize,
        expected: usize,
    },
    #[error("line {line}, column `{column}`: `{value}` is not a number")]
    NotANumber {
        line: usize,
        column: String,
        value: String,
    },
    #[error("line {line}: time {time} s is not finite")]
    BadTime { line: usize, time: f64 },
    #[error("line {line}: time {time} s goes backwards (the line before has {previous} s)")]
    TimeBackwards {
        line: usize,
        time: f64,
        previous: f64,
    },
    #[error("MCAP: {0}")]
    Mcap(String),
    /// A damaged MCAP file: the record (byte offset from the start of the file) and what is wrong.
    #[error("MCAP record at byte {offset}: {reason}")]
    McapRecord { offset: u64, reason: String },
    #[error("MCAP profile `{profile}`: expected `ros2` (a rosbag2 file)")]
    Profile { profile: String },
    #[error("MCAP message {message} on `{topic}`: {reason}")]
    Message {
        message: usize,
        topic: String,
        reason: String,
    },
    #[error("the recording has no {0} samples")]
    Empty(&'static str),
}

/// "skipped N messages on unknown topics: /a (2), /b (1)", or `None` when there were none.
pub fn unknown_topics_note(unknown_topics: &BTreeMap<String, u64>) -> Option<String> {
    let unknown: u64 = unknown_topics.values().sum();
    (unknown > 0).then(|| {
        let list: Vec<String> = unknown_topics
            .iter()
            .map(|(t, n)| format!("{t} ({n})"))
            .collect();
        format!(
            "skipped {unknown} messages on unknown topics: {}",
            list.join(", ")
        )
    })
}
