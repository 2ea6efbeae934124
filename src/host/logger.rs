//! The node's log: `/rosout` (`rcl_interfaces/msg/Log`, what rqt_console and log collectors read)
//! and stderr in rcutils' format (`[WARN] [1765962000.123456789] [gearbox_monitor]: …`), each
//! message at a severity, filtered by `--log-level`; `--disable-rosout-logs` and
//! `--disable-stdout-logs` turn either off, as for rclcpp nodes.
//!
//! What the node logs: start-up and readiness, refused inputs and parameter updates, rebuilds and
//! their failures, calibrations and their refusals, alarm transitions. A storm of bad samples is
//! throttled: the first is logged, then at most one line per [`THROTTLE`] with the count since.

use std::collections::HashMap;
use std::io::Write as _;

use ros2_client::dds::{NodeLoggingHandle, RosoutRaw};

use crate::msgs::Time;
use crate::ros_args::LogLevel;

/// Least interval between two log lines of one throttled kind [s].
pub const THROTTLE: f64 = 5.0;

/// Where the node's log goes and what passes.
pub struct NodeLog {
    /// Least severity logged.
    level: LogLevel,
    /// The logger's name: the node's name with its namespace, dots for slashes, as rclcpp names
    /// a node's logger (`plant.gearbox_monitor`).
    name: String,
    rosout: Option<NodeLoggingHandle>,
    stderr: bool,
    throttled: HashMap<&'static str, Throttle>,
}

/// A throttled kind of message: when it was last logged, and how many were held back since.
#[derive(Debug, Clone, Copy, Default)]
struct Throttle {
    last: Option<f64>,
    held: u64,
}

pub use crate::ros_args::logger_name;

impl NodeLog {
    pub fn new(
        level: LogLevel,
        fqn: &str,
        rosout: Option<NodeLoggingHandle>,
        stderr: bool,
    ) -> Self {
        NodeLog {
            level,
            name: logger_name(fqn),
            rosout,
            stderr,
            throttled: HashMap::new(),
        }
    }

    /// Whether a message at `level` passes.
    pub fn enabled(&self, level: LogLevel) -> bool {
        level >= self.level
    }

    /// Logs `msg` at `level`; `/rosout` stamped `stamp` (the node's ROS time, simulated with
    /// `use_sim_time`), the console with the system time. `/rosout` names the caller's file and
    /// line, as rclcpp's macros do.
    #[track_caller]
    pub fn log(&self, level: LogLevel, stamp: Time, msg: &str) {
        if !self.enabled(level) {
            return;
        }
        if self.stderr {
            // The console shows the system time, as rcutils does; /rosout the node's ROS time.
            let now = std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .unwrap_or_default();
            let _ = writeln!(
                std::io::stderr().lock(),
                "[{}] [{}.{:09}] [{}]: {msg}",
                level.name().to_ascii_uppercase(),
                now.as_secs(),
                now.subsec_nanos(),
                self.name
            );
        }
        if let Some(h) = &self.rosout {
            let nanos = stamp.sec as i64 * 1_000_000_000 + stamp.nanosec as i64;
            let at = std::panic::Location::caller();
            h.rosout_raw(
                ros2_client::builtin_interfaces::Time::from_nanos(nanos),
                to_rosout(level),
                &self.name,
                msg,
                at.file(),
                "",
                at.line(),
            );
        }
    }

    /// Logs `msg` of kind `kind` unless one of that kind went out less than [`THROTTLE`] ago at
    /// monitor time `t` [s]; held-back messages are counted into the next one.
    #[track_caller]
    pub fn throttled(
        &mut self,
        kind: &'static str,
        t: f64,
        level: LogLevel,
        stamp: Time,
        msg: &str,
    ) {
        if !self.enabled(level) {
            return;
        }
        let th = self.throttled.entry(kind).or_default();
        if th.last.is_some_and(|l| t - l < THROTTLE) {
            th.held += 1;
            return;
        }
        let held = std::mem::take(&mut th.held);
        th.last = Some(t);
        if held > 0 {
            self.log(
                level,
                stamp,
                &format!("{msg} ({held} more like it in the last {THROTTLE} s)"),
            );
        } else {
            self.log(level, stamp, msg);
        }
    }
}

pub(crate) fn to_rosout(l: LogLevel) -> ros2_client::log::LogLevel {
    use ros2_client::log::LogLevel as R;
    match l {
        LogLevel::Debug => R::Debug,
        LogLevel::Info => R::Info,
        LogLevel::Warn => R::Warn,
        LogLevel::Error => R::Error,
        LogLevel::Fatal => R::Fatal,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn logger_names_and_levels() {
        assert_eq!(logger_name("/gearbox_monitor"), "gearbox_monitor");
        assert_eq!(logger_name("/plant/a/mon"), "plant.a.mon");
        let l = NodeLog::new(LogLevel::Warn, "/x", None, false);
        assert!(!l.enabled(LogLevel::Info));
        assert!(l.enabled(LogLevel::Warn) && l.enabled(LogLevel::Fatal));
        for l in LogLevel::ALL {
            assert_eq!(to_rosout(l) as u8, l.code());
        }
    }

    #[test]
    fn a_storm_is_throttled_and_counted() {
        let mut l = NodeLog::new(LogLevel::Debug, "/x", None, false);
        let s = Time::default();
        for i in 0..100 {
            l.throttled("bad", i as f64 * 0.01, LogLevel::Warn, s, "bad");
        }
        assert_eq!(l.throttled["bad"].held, 99);
        l.throttled("bad", 5.0, LogLevel::Warn, s, "bad");
        assert_eq!(l.throttled["bad"].held, 0);
        assert_eq!(l.throttled["bad"].last, Some(5.0));
    }
}
