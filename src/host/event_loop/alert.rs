//! The early warning over DDS: `~/alert` (gearbox_monitor_msgs/Alert, transient-local) at every
//! change and every diagnostics period, and a line on /rosout at each change (WARN when raised);
//! `~/diagnosis` (gearbox_monitor_msgs/Diagnosis, transient-local) with a WARN line for every
//! diagnosis of a change; both recorded in the alarm journal, if there is one.
//! The decisions are the monitor's (crate::node::early_warning); this only moves them out.

use super::EventLoop;
use crate::detection::{Component, VectorEvent};
use crate::msgs::{Alert, Time};
use crate::node::diagnosis::{diagnosis_msg, Diagnosed};
use crate::node::early_warning::Warning;
use crate::node::journal::EntryKind;
use crate::ros_args::LogLevel;

impl EventLoop {
    /// The alert message now, its monitor times turned into ROS times once, when the change is
    /// first published (so that every later publication carries the same stamps).
    fn alert_msg(&mut self) -> Alert {
        let (now, stamp) = (self.now(), self.stamp());
        let header = self.header();
        let to_ros = |t: f64| Time::from_nanos(stamp.as_nanos() - ((now - t) * 1e9).round() as i64);
        let change = self.monitor.early_warning().change();
        self.alert_stamps = match (change, self.alert_stamps) {
            (Some(c), Some(s)) if s.0 == c.raised_at => Some(s),
            (Some(c), _) => Some((c.raised_at, to_ros(c.raised_at), to_ros(c.onset))),
            (None, _) => None,
        };
        let mut msg = self.monitor.alert_msg(header, to_ros);
        if let Some((_, raised_at, onset)) = self.alert_stamps {
            (msg.raised_at, msg.onset) = (raised_at, onset);
        }
        msg
    }

    /// Publishes the alert state as it is now.
    pub(crate) async fn publish_alert(&mut self) {
        let msg = self.alert_msg();
        let _ = self.pubs.alert.async_publish(msg).await;
    }

    /// Logs what the early warning raised and cleared since the last call, and publishes the
    /// state when anything changed.
    pub(crate) async fn publish_warnings(&mut self) {
        let warnings = self.monitor.take_warnings();
        if warnings.is_empty() {
            return;
        }
        let channel = self.monitor.channel().name.clone();
        for w in &warnings {
            self.log_warning(&channel, w);
        }
        self.publish_alert().await;
    }

    /// One line on /rosout for what the early warning of `channel` did (WARN when raised).
    pub(crate) fn log_warning(&mut self, channel: &str, w: &Warning) {
        let now = self.now();
        let (level, text) = match w {
            Warning::Raised(c) => (
                LogLevel::Warn,
                format!(
                    "early warning, channel {channel}: the measurements moved {} by {:+.1} % ({:+.1} noise σ) since {:.1} s ago; the alarm is the protection level",
                    c.direction.name(),
                    100.0 * c.relative,
                    c.shift,
                    now - c.onset
                ),
            ),
            Warning::Cleared(d, _) => (
                LogLevel::Info,
                format!("early warning, channel {channel}: the change {} is over", d.name()),
            ),
        };
        let stamp = self.stamp();
        self.log.log(level, stamp, &text);
        let (from, to) = match w {
            Warning::Raised(c) => ("none", c.direction.name()),
            Warning::Cleared(d, _) => (d.name(), "none"),
        };
        self.journal_note(EntryKind::Alert, channel, from, to, &text);
    }

    /// Logs what a channel's vector test raised (WARN) or cleared (INFO) on /rosout, and
    /// journals it (kind `alert`, the transition named `vector <direction>`).
    pub(crate) fn log_vector(&mut self, channel: &str, e: &VectorEvent) {
        let now = self.now();
        let (level, text, from, to) = match e {
            VectorEvent::Raised(c) => {
                let name = c.component.direction_name(c.direction);
                let size = match c.component {
                    Component::Amplitude => format!("{:+.2} %", 100.0 * c.size),
                    Component::Phase => format!("{:+.2}°", crate::units::to_deg(c.size)),
                };
                (
                    LogLevel::Warn,
                    format!(
                        "vector test, channel {channel}: the {} moved {name} by {size} ({:+.1} noise σ) since {:.1} s ago, against its learned baseline",
                        c.component.name(),
                        c.shift,
                        now - c.onset
                    ),
                    "none".to_string(),
                    format!("vector {name}"),
                )
            }
            VectorEvent::Cleared(k, d, _) => {
                let name = k.direction_name(*d);
                (
                    LogLevel::Info,
                    format!("vector test, channel {channel}: the change {name} is over"),
                    format!("vector {name}"),
                    "none".to_string(),
                )
            }
        };
        let stamp = self.stamp();
        self.log.log(level, stamp, &text);
        self.journal_note(EntryKind::Alert, channel, &from, &to, &text);
    }
}

impl EventLoop {
    /// Publishes a diagnosis on `~/diagnosis` (transient-local: a late joiner gets the latest)
    /// and logs it (WARN); one that could not run is logged only.
    pub(crate) async fn publish_diagnosis(&mut self, d: Diagnosed) {
        let (now, stamp) = (self.now(), self.stamp());
        let to_ros = |t: f64| Time::from_nanos(stamp.as_nanos() - ((now - t) * 1e9).round() as i64);
        let interval = self.monitor.settings().diagnosis.interval;
        let header = self.header();
        match diagnosis_msg(&d, header, interval, to_ros) {
            Some(msg) => {
                let text = format!(
                    "diagnosis, channel {}, of the change since {:.1} s ago ({} measurements, {:.0} ms): {}",
                    d.channel,
                    now - d.result.as_ref().map_or(now, |x| x.onset),
                    msg.samples,
                    1e3 * d.seconds,
                    msg.summary
                );
                self.log.log(LogLevel::Warn, stamp, &text);
                self.journal_note(EntryKind::Diagnosis, &d.channel, "none", "none", &text);
                self.last_diagnosis = Some(msg.summary.clone());
                let _ = self.pubs.diagnosis.async_publish(msg).await;
            }
            None => {
                let why = d.result.err().unwrap_or_default();
                self.warn(&format!(
                    "diagnosis, channel {}, could not run: {why}",
                    d.channel
                ));
            }
        }
    }
}
