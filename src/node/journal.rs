//! The alarm journal: an append-only file of JSON lines, one per alarm transition,
//! acknowledgement or restored latch (and, for the record, each early warning raised or cleared
//! and each diagnosis), each written and synced to disk *before* the state is
//! published — so that every alarm event anybody saw is on disk, even after `kill -9` or a power
//! cut. At start-up the node reads it back: a latch that was held when the node stopped is held
//! again until acknowledged (docs/design.md §Surrogate and node, journal).
//!
//! A line torn by a crash in the middle of a write is skipped (and counted); the next entry starts
//! on a fresh line. The file is opened in append mode, so `logrotate` with `copytruncate` works.

use std::collections::HashMap;
use std::fs::{File, OpenOptions};
use std::io::{Read as _, Write as _};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// What a journal entry records.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EntryKind {
    /// The alarm state or its latch changed.
    Transition,
    /// An acknowledgement (by topic or service), whether it changed anything or not.
    Acknowledged,
    /// A latch held again at start-up, from the journal.
    Restored,
    /// The early warning raised or cleared a change (`from`/`to`: none, up, down; `text` says
    /// what). Not an alarm state: read back for the record only.
    Alert,
    /// A diagnosis of a change (`text`: its summary). Not an alarm state.
    Diagnosis,
}

impl EntryKind {
    /// An entry of the alarm's own state (what start-up reads back to hold a latch).
    pub fn is_alarm(self) -> bool {
        matches!(
            self,
            EntryKind::Transition | EntryKind::Acknowledged | EntryKind::Restored
        )
    }
}

/// One line of the journal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Entry {
    pub kind: EntryKind,
    /// System time when written [s since the Unix epoch].
    pub unix_time: f64,
    /// ROS time of the alarm message (sim time with `use_sim_time`) [s].
    pub stamp: f64,
    /// The node's fully qualified name.
    pub node: String,
    /// `measured`, or a tracked channel's name.
    pub channel: String,
    /// Alarm state before and after (`Normal`, `Pending`, `Active`, `Clearing`, `Latched`).
    pub from: String,
    pub to: String,
    pub asserted: bool,
    pub latched: bool,
    /// Latest measurement [m].
    pub measured: Option<f64>,
    /// Threshold in force [m].
    pub threshold: Option<f64>,
    /// Latest shaft speed [rad/s].
    pub shaft_speed: Option<f64>,
    pub surrogate_id: u64,
    pub calibration_id: u64,
    /// What an alert or a diagnosis said (absent on alarm entries).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub text: Option<String>,
}

/// A finite number, or none (JSON has no NaN).
pub fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// What reading a journal found.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Recovered {
    /// Entries read.
    pub entries: usize,
    /// Lines that were not entries (a line torn by a crash; anything else damaged).
    pub damaged: usize,
    /// The last alarm entry of each channel.
    pub last: HashMap<String, Entry>,
}

impl Recovered {
    /// Whether `channel` ended with its latch held (so a restart holds it again).
    pub fn latched(&self, channel: &str) -> bool {
        self.last.get(channel).is_some_and(|e| e.latched)
    }
}

/// The open journal.
pub struct Journal {
    path: PathBuf,
    file: File,
    /// Entries appended by this process.
    appended: u64,
    /// The last write failure, cleared by the next success.
    error: Option<String>,
}

/// Reads the journal text: entries and damaged lines.
pub fn parse(text: &str) -> Recovered {
    let mut r = Recovered::default();
    for line in text.lines().filter(|l| !l.trim().is_empty()) {
        match serde_json::from_str::<Entry>(line) {
            Ok(e) => {
                r.entries += 1;
                if e.kind.is_alarm() {
                    r.last.insert(e.channel.clone(), e);
                }
            }
            Err(_) => r.damaged += 1,
        }
    }
    r
}

impl Journal {
    /// Opens (or creates) the journal at `path` for appending, and reads what it holds.
    pub fn open(path: &Path) -> Result<(Journal, Recovered), String> {
        let ctx = |what: &str, e: std::io::Error| {
            format!("alarm journal {}: {what}: {e}", path.display())
        };
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| ctx("cannot create its directory", e))?;
        }
        let mut file = OpenOptions::new()
            .create(true)
            .append(true)
            .read(true)
            .open(path)
            .map_err(|e| ctx("cannot open", e))?;
        let mut bytes = Vec::new();
        File::open(path)
            .and_then(|mut f| f.read_to_end(&mut bytes))
            .map_err(|e| ctx("cannot read", e))?;
        let text = String::from_utf8_lossy(&bytes);
        let recovered = parse(&text);
        // A torn last line: the next entry starts on a line of its own.
        if !bytes.is_empty() && !bytes.ends_with(b"\n") {
            file.write_all(b"\n").map_err(|e| ctx("cannot write", e))?;
        }
        Ok((
            Journal {
                path: path.to_path_buf(),
                file,
                appended: 0,
                error: None,
            },
            recovered,
        ))
    }

    /// Appends `entry` and syncs it to disk; the error names the file.
    pub fn append(&mut self, entry: &Entry) -> Result<(), String> {
        let mut line = serde_json::to_string(entry)
            .map_err(|e| format!("alarm journal {}: {e}", self.path.display()))?;
        line.push('\n');
        let r = self
            .file
            .write_all(line.as_bytes())
            .and_then(|_| self.file.sync_data())
            .map_err(|e| format!("alarm journal {}: cannot write: {e}", self.path.display()));
        match &r {
            Ok(()) => {
                self.appended += 1;
                self.error = None;
            }
            Err(e) => self.error = Some(e.clone()),
        }
        r
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Entries appended by this process.
    pub fn appended(&self) -> u64 {
        self.appended
    }

    /// The last write failure, if the last write failed.
    pub fn error(&self) -> Option<&str> {
        self.error.as_deref()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn entry(channel: &str, to: &str, latched: bool) -> Entry {
        Entry {
            kind: EntryKind::Transition,
            unix_time: 1.0,
            stamp: 2.0,
            node: "/gearbox_monitor".into(),
            channel: channel.into(),
            from: "Normal".into(),
            to: to.into(),
            asserted: latched,
            latched,
            measured: finite(f64::NAN),
            threshold: Some(1e-5),
            shaft_speed: Some(600.0),
            surrogate_id: 1,
            calibration_id: 0,
            text: None,
        }
    }

    /// An alert or a diagnosis after a latch does not release it at the next start-up.
    #[test]
    fn alerts_and_diagnoses_are_recorded_but_do_not_hide_a_latch() {
        let mut alert = entry("measured", "up", false);
        alert.kind = EntryKind::Alert;
        alert.text = Some("the measurements moved up".into());
        let mut diag = entry("measured", "none", false);
        diag.kind = EntryKind::Diagnosis;
        let lines: Vec<String> = [entry("measured", "Latched", true), alert, diag]
            .iter()
            .map(|e| serde_json::to_string(e).unwrap())
            .collect();
        let r = parse(&lines.join("\n"));
        assert_eq!(r.entries, 3);
        assert!(r.latched("measured"), "{r:?}");
        assert!(lines[1].contains("\"kind\":\"alert\"") && lines[1].contains("moved up"));
        assert!(
            !lines[0].contains("\"text\""),
            "alarm entries carry no text: {}",
            lines[0]
        );
    }

    #[test]
    fn appends_survive_reopening_and_a_torn_line_is_skipped() {
        let dir = std::env::temp_dir().join(format!("gm_journal_{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let path = dir.join("alarms.jsonl");
        let (mut j, r) = Journal::open(&path).unwrap();
        assert_eq!(r, Recovered::default());
        j.append(&entry("measured", "Active", true)).unwrap();
        j.append(&entry("order1_x", "Pending", false)).unwrap();
        drop(j);
        // A crash in the middle of a write.
        let mut f = OpenOptions::new().append(true).open(&path).unwrap();
        f.write_all(b"{\"kind\":\"transition\",\"unix_ti").unwrap();
        drop(f);
        let (mut j, r) = Journal::open(&path).unwrap();
        assert_eq!((r.entries, r.damaged), (2, 1));
        assert!(r.latched("measured") && !r.latched("order1_x") && !r.latched("other"));
        assert_eq!(r.last["measured"].measured, None, "NaN is written as null");
        j.append(&entry("measured", "Normal", false)).unwrap();
        let r = parse(&std::fs::read_to_string(&path).unwrap());
        assert_eq!((r.entries, r.damaged), (3, 1), "the torn line stays alone");
        assert!(!r.latched("measured"));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn an_unwritable_journal_is_an_error_naming_the_file() {
        let e = Journal::open(Path::new("/proc/no/such/journal.jsonl"))
            .err()
            .unwrap();
        assert!(e.contains("/proc/no/such/journal.jsonl"), "{e}");
    }
}
