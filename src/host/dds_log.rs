//! RustDDS's own log, routed into the node's: what the DDS stack says (a payload it cannot
//! decrypt, a handshake it refuses, a socket it cannot open) reaches the operator on stderr and
//! `/rosout` under the logger name `rustdds`, as rmw implementations log under theirs.
//!
//! RustDDS logs routine events at ERROR too (every shutdown says "leave_multicast_group: No such
//! device" and "Cannot remove Writer GUID … Disconnected"), and a fault it hits per packet would
//! flood the log. So by default the records pass a curated filter — errors except the routine ones,
//! and warnings of the security plugins — and a rate limit: one line per kind of message every
//! [`RATE_WINDOW`] seconds, the next one saying how many were held back. `--log-level
//! rustdds:=LEVEL` passes every record at LEVEL and above instead (still rate-limited), for a
//! developer; `GEARBOX_DDS_DEBUG_LOG=FILTER` (env_logger's syntax, e.g.
//! `rustdds::discovery=info`) prints RustDDS's records unfiltered instead of this bridge.
//! docs/design.md §Logging.

use std::collections::HashMap;
use std::io::Write as _;
use std::sync::{Mutex, OnceLock};
use std::time::Instant;

use ros2_client::dds::{NodeLoggingHandle, RosoutRaw};

use crate::ros_args::LogLevel;

/// The logger name RustDDS's records go out under.
pub const LOGGER: &str = "rustdds";

/// Least interval between two lines of one kind of RustDDS message [s].
pub const RATE_WINDOW: f64 = 10.0;

/// Records RustDDS logs at ERROR in normal operation (at every shutdown, or as a remote comes and
/// goes): dropped by the curated filter.
const ROUTINE: &[&str] = &[
    "leave_multicast_group",
    "Cannot remove Writer GUID",
    "Cannot remove Reader GUID",
    "Disconnected",
    "Participant alive update for unknown",
    "Cannot report participant status",
];

/// Which records pass.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pass {
    /// Errors other than the routine ones, and the security plugins' warnings.
    Curated,
    /// Every record at this severity or above (`--log-level rustdds:=LEVEL`).
    AtLeast(LogLevel),
}

/// The filter and rate limit, without the global logger around them (so that they can be tested).
#[derive(Debug)]
pub struct Filter {
    pass: Pass,
    /// Per kind of message: when a line of it last went out [s, from `origin`], and how many were
    /// held back since.
    kinds: HashMap<String, (f64, u64)>,
}

impl Filter {
    pub fn new(pass: Pass) -> Self {
        Filter {
            pass,
            kinds: HashMap::new(),
        }
    }

    /// Whether a record at `level` from `target` can pass at all (checked before formatting it).
    pub fn wants(&self, level: LogLevel, target: &str) -> bool {
        if !target.starts_with(LOGGER) {
            return false;
        }
        match self.pass {
            Pass::Curated => {
                level >= LogLevel::Error
                    || (level == LogLevel::Warn && target.starts_with("rustdds::security"))
            }
            Pass::AtLeast(l) => level >= l,
        }
    }

    /// The line to log for a record at `level` from `target` saying `msg`, at time `t` [s], or
    /// `None` when the filter drops it or the rate limit holds it back.
    pub fn admit(&mut self, level: LogLevel, target: &str, msg: &str, t: f64) -> Option<String> {
        if !self.wants(level, target) {
            return None;
        }
        if self.pass == Pass::Curated && ROUTINE.iter().any(|r| msg.contains(r)) {
            return None;
        }
        let (last, held) = self.kinds.entry(kind(target, msg)).or_insert((f64::MIN, 0));
        if t - *last < RATE_WINDOW {
            *held += 1;
            return None;
        }
        let n = std::mem::take(held);
        *last = t;
        let module = target.strip_prefix("rustdds::").unwrap_or(target);
        Some(if n > 0 {
            format!("{msg} [{module}; {n} more like it in the last {RATE_WINDOW} s]")
        } else {
            format!("{msg} [{module}]")
        })
    }
}

/// The kind of a message, for the rate limit: its target and its text with every word that holds a
/// digit (GUIDs, sequence numbers, addresses, counts) folded, so that one fault hit per packet is one
/// kind.
fn kind(target: &str, msg: &str) -> String {
    let mut k = String::with_capacity(target.len() + 64);
    k.push_str(target);
    k.push('|');
    for (i, word) in msg
        .split(|c: char| !c.is_alphanumeric())
        .enumerate()
        .take(24)
    {
        if i > 0 {
            k.push(' ');
        }
        if word.chars().any(|c| c.is_ascii_digit()) {
            k.push('#');
        } else {
            k.push_str(word);
        }
    }
    k
}

/// The process-wide bridge: RustDDS's records, filtered, to stderr and (once a node attached its
/// handle) `/rosout`.
struct Bridge {
    filter: Mutex<Filter>,
    stderr: bool,
    rosout: Mutex<Option<NodeLoggingHandle>>,
    origin: Instant,
}

static BRIDGE: OnceLock<&'static Bridge> = OnceLock::new();

impl log::Log for Bridge {
    fn enabled(&self, m: &log::Metadata) -> bool {
        self.filter
            .lock()
            .is_ok_and(|f| f.wants(level_of(m.level()), m.target()))
    }

    fn log(&self, r: &log::Record) {
        let level = level_of(r.level());
        if !self.enabled(r.metadata()) {
            return;
        }
        let t = self.origin.elapsed().as_secs_f64();
        let msg = r.args().to_string();
        let Some(line) = self
            .filter
            .lock()
            .ok()
            .and_then(|mut f| f.admit(level, r.target(), &msg, t))
        else {
            return;
        };
        let now = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap_or_default();
        if self.stderr {
            let _ = writeln!(
                std::io::stderr().lock(),
                "[{}] [{}.{:09}] [{LOGGER}]: {line}",
                level.name().to_ascii_uppercase(),
                now.as_secs(),
                now.subsec_nanos(),
            );
        }
        if let Ok(guard) = self.rosout.lock() {
            if let Some(h) = guard.as_ref() {
                h.rosout_raw(
                    ros2_client::builtin_interfaces::Time::from_nanos(now.as_nanos() as i64),
                    crate::host::logger::to_rosout(level),
                    LOGGER,
                    &line,
                    r.file().unwrap_or(""),
                    r.module_path().unwrap_or(""),
                    r.line().unwrap_or(0),
                );
            }
        }
    }

    fn flush(&self) {}
}

fn level_of(l: log::Level) -> LogLevel {
    match l {
        log::Level::Error => LogLevel::Error,
        log::Level::Warn => LogLevel::Warn,
        log::Level::Info => LogLevel::Info,
        log::Level::Debug | log::Level::Trace => LogLevel::Debug,
    }
}

/// Installs the bridge as the process's logger (once; later calls change nothing): records pass
/// `pass`, and go to stderr if `stderr`. With `GEARBOX_DDS_DEBUG_LOG` set in `env`, env_logger
/// with that filter is installed instead.
pub fn install(pass: Pass, stderr: bool, debug_filter: Option<&str>) {
    if let Some(filter) = debug_filter {
        let _ = env_logger::Builder::new().parse_filters(filter).try_init();
        return;
    }
    let bridge: &'static Bridge = BRIDGE.get_or_init(|| {
        Box::leak(Box::new(Bridge {
            filter: Mutex::new(Filter::new(pass)),
            stderr,
            rosout: Mutex::new(None),
            origin: Instant::now(),
        }))
    });
    if log::set_logger(bridge).is_ok() {
        log::set_max_level(match pass {
            Pass::Curated => log::LevelFilter::Warn,
            Pass::AtLeast(LogLevel::Debug) => log::LevelFilter::Trace,
            Pass::AtLeast(LogLevel::Info) => log::LevelFilter::Info,
            Pass::AtLeast(LogLevel::Warn) => log::LevelFilter::Warn,
            Pass::AtLeast(_) => log::LevelFilter::Error,
        });
    }
}

/// Sends the bridge's lines to `/rosout` through `handle` too (the first node to attach wins).
pub fn attach_rosout(handle: NodeLoggingHandle) {
    if let Some(b) = BRIDGE.get() {
        if let Ok(mut r) = b.rosout.lock() {
            r.get_or_insert(handle);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn routine_errors_are_dropped_and_faults_shown() {
        let mut f = Filter::new(Pass::Curated);
        let t = "rustdds::network::udp_listener";
        assert!(f
            .admit(
                LogLevel::Error,
                t,
                "leave_multicast_group: No such device",
                0.0
            )
            .is_none());
        let line = f
            .admit(
                LogLevel::Error,
                "rustdds::security::cryptographic",
                "The ring crypto library gives 'Unspecified' error",
                0.0,
            )
            .expect("a decode error is shown");
        assert!(line.contains("Unspecified") && line.contains("security::cryptographic"));
        // Warnings only from the security plugins, nothing from other crates.
        assert!(f.wants(LogLevel::Warn, "rustdds::security::authentication"));
        assert!(!f.wants(LogLevel::Warn, "rustdds::rtps::writer"));
        assert!(!f.wants(LogLevel::Error, "mio::poll"));
        assert!(!f.wants(LogLevel::Info, "rustdds::discovery"));
    }

    #[test]
    fn a_fault_hit_per_packet_is_one_line_per_window_with_the_count() {
        let mut f = Filter::new(Pass::Curated);
        let t = "rustdds::rtps::message_receiver";
        let msg = |i: u32| {
            format!(
                "Submessage decoding failed for GUID {:08x}{i}",
                0xdead_beef_u32
            )
        };
        assert!(f.admit(LogLevel::Error, t, &msg(1), 0.0).is_some());
        for i in 2..=100 {
            assert!(f
                .admit(LogLevel::Error, t, &msg(i), 0.01 * i as f64)
                .is_none());
        }
        let line = f.admit(LogLevel::Error, t, &msg(101), RATE_WINDOW).unwrap();
        assert!(line.contains("99 more like it"), "{line}");
        // Another kind of message is not held back by the first.
        assert!(f
            .admit(LogLevel::Error, t, "Socket error", RATE_WINDOW)
            .is_some());
    }

    #[test]
    fn an_explicit_level_passes_everything_at_it() {
        let f = Filter::new(Pass::AtLeast(LogLevel::Info));
        assert!(f.wants(LogLevel::Info, "rustdds::discovery"));
        assert!(!f.wants(LogLevel::Debug, "rustdds::discovery"));
        let mut f = Filter::new(Pass::AtLeast(LogLevel::Warn));
        assert!(f
            .admit(
                LogLevel::Error,
                "rustdds::network",
                "leave_multicast_group",
                0.0
            )
            .is_some());
    }
}
