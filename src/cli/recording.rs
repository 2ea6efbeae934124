//! Recorded telemetry at the command line: file formats, topic names, reading (a rosbag2 bag
//! folder stands for its `.mcap`) and writing. Shared by `simulate`, `replay`, `calibrate` and
//! `demo`.

use super::out::say;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use clap::{Args, ValueEnum};

use crate::telemetry::bag::{self, Topics};
use crate::telemetry::{csv, Recording, Row};

/// A recording's file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Format {
    Csv,
    Mcap,
}

impl Format {
    /// From the file name's extension (`.csv`, `.mcap`).
    pub fn from_path(path: &Path) -> anyhow::Result<Self> {
        match path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref()
        {
            Some("csv") => Ok(Format::Csv),
            Some("mcap") => Ok(Format::Mcap),
            _ => bail!(
                "{}: cannot tell the format from the extension (use .csv or .mcap, or --format)",
                path.display()
            ),
        }
    }
}

/// Topic names of a recording.
#[derive(Debug, Clone, Args)]
pub struct TopicArgs {
    /// Topic of the shaft speed (std_msgs/msg/Float64 [rad/s]) in MCAP files.
    #[arg(long, default_value = "/shaft_speed")]
    pub speed_topic: String,
    /// Topic of the measured amplitude (std_msgs/msg/Float64 [m]) in MCAP files.
    #[arg(long, default_value = "/vibration/measured")]
    pub measured_topic: String,
}

impl TopicArgs {
    pub fn topics(&self) -> Topics {
        Topics {
            speed: self.speed_topic.clone(),
            measured: self.measured_topic.clone(),
        }
    }
}

/// Writes `rows` to `path` in `format`.
pub fn write_recording(
    path: &Path,
    format: Format,
    rows: &[Row],
    topics: &Topics,
) -> anyhow::Result<()> {
    let bytes = match format {
        Format::Csv => csv::write(rows).into_bytes(),
        // A fixed start stamp keeps the file reproducible (2026-01-01T00:00:00Z).
        Format::Mcap => bag::write(rows, topics, 1_767_225_600_000_000_000)?,
    };
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    std::fs::write(path, bytes).with_context(|| format!("cannot write {}", path.display()))
}

/// Resolves `input` (a bag folder stands for its `.mcap`), reads it in `format` (from the
/// extension without one) and prints what was read: the file and its recording.
pub fn open_recording(
    input: &Path,
    format: Option<Format>,
    topics: &TopicArgs,
) -> anyhow::Result<(PathBuf, Recording)> {
    let input = resolve_input(input)?;
    let format = match format {
        Some(f) => f,
        None => Format::from_path(&input)?,
    };
    let rec = read_recording(&input, format, topics)?;
    say!("{}: {}", input.display(), rec.summary());
    Ok((input, rec))
}

/// Reads a recording; errors name the file and the line or message.
pub fn read_recording(
    path: &Path,
    format: Format,
    topics: &TopicArgs,
) -> anyhow::Result<Recording> {
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {}", path.display()))?;
    let rec = match format {
        Format::Csv => {
            let text = String::from_utf8(bytes)
                .map_err(|e| anyhow::anyhow!("{}: not UTF-8 text ({e})", path.display()))?;
            csv::read(&text)
        }
        Format::Mcap => bag::read(&bytes, &topics.topics()),
    };
    rec.with_context(|| format!("{}", path.display()))
}

/// A rosbag2 bag folder stands for its one `.mcap` file.
pub fn resolve_input(path: &Path) -> anyhow::Result<PathBuf> {
    if !path.is_dir() {
        return Ok(path.to_path_buf());
    }
    let mut mcaps: Vec<PathBuf> = std::fs::read_dir(path)
        .with_context(|| format!("cannot list {}", path.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "mcap"))
        .collect();
    mcaps.sort();
    match mcaps.as_slice() {
        [one] => Ok(one.clone()),
        [] => bail!("{}: a folder without an .mcap file", path.display()),
        many => bail!(
            "{}: {} .mcap files (split bags are not supported; pass one file)",
            path.display(),
            many.len()
        ),
    }
}
