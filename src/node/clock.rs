//! The node's time, as ROS 2 defines it (design.ros2.org "Clock and Time"): the system clock, or
//! with `use_sim_time` the latest `/clock` (`rosgraph_msgs/Clock`, e.g. `ros2 bag play --clock`).
//! Two readings come out of it:
//!
//! - **stamps** for headers: ROS time (system or simulated), zero in sim time before the first
//!   `/clock`, as rclcpp does;
//! - **monitor time** for alarm delays, staleness and commissioning: seconds on a line that never
//!   runs backwards. On the system clock it is the steady clock (an NTP step does not shorten an
//!   alarm delay); in sim time it is the simulated clock, or a stamped sample's own stamp; when
//!   the source changes (use_sim_time toggled, a bag looped back to its start) the line carries on
//!   from where it was instead of jumping back.
//!
//! Pure: the caller passes the steady and system readings in (docs/design.md §Surrogate and node, time).

use crate::msgs::Time;

/// Where ROS time comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TimeSource {
    System,
    /// `/clock`.
    Simulated,
}

/// The node's clock (see the module doc).
#[derive(Debug, Clone)]
pub struct NodeClock {
    source: TimeSource,
    /// Latest `/clock` [s], none before the first.
    sim: Option<f64>,
    /// Monitor time = offset + the source's reading [s].
    offset: f64,
    /// Latest monitor time handed out [s].
    last: f64,
    /// `/clock` samples that ran backwards.
    jumps_back: u64,
}

impl NodeClock {
    /// A clock on `source`; `steady` is the steady clock's reading now [s].
    pub fn new(source: TimeSource, steady: f64) -> Self {
        let mut c = NodeClock {
            source,
            sim: None,
            offset: 0.0,
            last: 0.0,
            jumps_back: 0,
        };
        c.offset = -c.reading(steady).unwrap_or(0.0);
        c
    }

    pub fn source(&self) -> TimeSource {
        self.source
    }

    /// `/clock` samples that ran backwards (each one re-anchored the monitor time).
    pub fn jumps_back(&self) -> u64 {
        self.jumps_back
    }

    /// Latest `/clock` [s].
    pub fn sim_time(&self) -> Option<f64> {
        self.sim
    }

    /// The source's reading [s]: steady seconds, or the latest `/clock`.
    fn reading(&self, steady: f64) -> Option<f64> {
        match self.source {
            TimeSource::System => Some(steady),
            TimeSource::Simulated => self.sim,
        }
    }

    /// Switches the source (`use_sim_time` set at run time); monitor time carries on.
    pub fn set_source(&mut self, source: TimeSource, steady: f64) {
        if source == self.source {
            return;
        }
        self.source = source;
        self.reanchor(steady);
    }

    /// Re-anchors the monitor time so that it continues from its last value.
    fn reanchor(&mut self, steady: f64) {
        if let Some(r) = self.reading(steady) {
            self.offset = self.last - r;
        }
    }

    /// A `/clock` sample [s]. One earlier than the last (a bag looped or restarted) re-anchors
    /// the monitor time instead of running it backwards.
    pub fn on_clock(&mut self, t: f64, steady: f64) {
        if !t.is_finite() {
            return;
        }
        let back = self.sim.is_some_and(|s| t < s);
        self.sim = Some(t);
        if self.source == TimeSource::Simulated {
            if back {
                self.jumps_back += 1;
                self.reanchor(steady);
            } else if self.last == 0.0 && self.offset == 0.0 {
                // The first /clock: the line starts where it stood.
                self.reanchor(steady);
            }
        }
    }

    /// Monitor time now [s] (never less than before).
    pub fn now(&mut self, steady: f64) -> f64 {
        let t = self
            .reading(steady)
            .map_or(self.last, |r| (self.offset + r).max(self.last));
        self.last = t;
        t
    }

    /// Monitor time of a sample stamped `stamp`: in sim time its own stamp (so a replayed bag
    /// keeps its timing whatever the transport delay), else its arrival, now [s].
    pub fn sample_time(&mut self, stamp: Option<&Time>, steady: f64) -> f64 {
        match (self.source, stamp, self.sim) {
            (TimeSource::Simulated, Some(s), Some(_)) if *s != Time::default() => {
                let t = (self.offset + s.as_secs_f64()).max(self.last);
                self.last = t;
                t
            }
            _ => self.now(steady),
        }
    }

    /// ROS time for a header: `system` (the system clock now), or the latest `/clock` (zero
    /// before the first).
    pub fn stamp(&self, system: Time) -> Time {
        match self.source {
            TimeSource::System => system,
            TimeSource::Simulated => self.sim.map(Time::from_secs_f64).unwrap_or_default(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn system_clock_is_the_steady_clock_from_zero_and_stamps_are_system_time() {
        let mut c = NodeClock::new(TimeSource::System, 100.0);
        assert_eq!(c.now(100.0), 0.0);
        assert_eq!(c.now(102.5), 2.5);
        let sys = Time {
            sec: 1_700_000_000,
            nanosec: 5,
        };
        assert_eq!(c.stamp(sys), sys);
        c.on_clock(5.0, 103.0);
        assert_eq!(c.now(103.0), 3.0, "/clock is ignored on the system clock");
        assert_eq!(
            c.sample_time(Some(&sys), 104.0),
            4.0,
            "stamps are not used off sim time"
        );
    }

    #[test]
    fn sim_time_stands_still_until_clock_then_follows_it_and_stamps() {
        let mut c = NodeClock::new(TimeSource::Simulated, 50.0);
        assert_eq!(c.now(60.0), 0.0, "no /clock: time stands still");
        assert_eq!(c.stamp(Time::from_secs_f64(9.0)), Time::default());
        c.on_clock(1000.0, 61.0);
        assert_eq!(c.stamp(Time::default()), Time::from_secs_f64(1000.0));
        let t0 = c.now(61.0);
        c.on_clock(1002.25, 70.0);
        assert_eq!(
            c.now(500.0) - t0,
            2.25,
            "follows /clock, not the steady clock"
        );
        // A stamped sample's own time.
        let s = Time::from_secs_f64(1002.75);
        assert!((c.sample_time(Some(&s), 70.0) - t0 - 2.75).abs() < 1e-9);
        // An unstamped (zero) sample: now.
        assert!((c.sample_time(Some(&Time::default()), 70.0) - t0 - 2.75).abs() < 1e-9);
    }

    #[test]
    fn a_bag_looped_back_does_not_run_the_monitor_time_backwards() {
        let mut c = NodeClock::new(TimeSource::Simulated, 0.0);
        c.on_clock(10.0, 0.0);
        let a = c.now(0.0);
        c.on_clock(20.0, 0.0);
        let b = c.now(0.0);
        assert_eq!(b - a, 10.0);
        c.on_clock(10.0, 0.0);
        assert_eq!(c.jumps_back(), 1);
        assert_eq!(c.now(0.0), b, "continues from where it was");
        c.on_clock(11.0, 0.0);
        assert_eq!(c.now(0.0), b + 1.0);
    }

    #[test]
    fn switching_the_source_carries_the_monitor_time_on() {
        let mut c = NodeClock::new(TimeSource::System, 0.0);
        assert_eq!(c.now(7.0), 7.0);
        c.on_clock(1e6, 7.0);
        c.set_source(TimeSource::Simulated, 7.0);
        assert_eq!(c.now(8.0), 7.0);
        c.on_clock(1e6 + 1.0, 9.0);
        assert_eq!(c.now(9.0), 8.0);
        c.set_source(TimeSource::System, 20.0);
        assert_eq!(c.now(20.0), 8.0);
        assert_eq!(c.now(21.5), 9.5);
    }
}
