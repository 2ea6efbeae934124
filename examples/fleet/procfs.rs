//! CPU time and resident memory of a process, from /proc.

use serde_json::{json, Value};

/// CPU time (utime + stime) of `pid` [s]; None once the process is gone.
pub fn cpu_s(pid: u32) -> Option<f64> {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // The command name (field 2) may hold spaces: count fields after its closing parenthesis.
    let rest = &stat[stat.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    // rest starts at field 3 (state): utime is field 14, stime field 15.
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    // SAFETY: sysconf has no preconditions.
    let hz = unsafe { libc::sysconf(libc::_SC_CLK_TCK) } as f64;
    Some(ticks / hz)
}

/// Open file descriptors of `pid` (entries of /proc/PID/fd).
pub fn fds(pid: u32) -> Option<f64> {
    Some(std::fs::read_dir(format!("/proc/{pid}/fd")).ok()?.count() as f64)
}

/// VmRSS of `pid` [MiB].
pub fn rss_mib(pid: u32) -> Option<f64> {
    let s = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = s.lines().find(|l| l.starts_with("VmRSS:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

/// Packets and bytes sent on loopback so far (every DDS packet of the fleet, whose namespace has
/// only `lo`): discovery and data alike. From /proc/self/net/dev, which is this network
/// namespace's (sysfs shows the namespace it was mounted in).
pub fn loopback() -> (u64, u64) {
    let dev = std::fs::read_to_string("/proc/self/net/dev").unwrap_or_default();
    // `lo: rx_bytes rx_packets … (8 receive fields) tx_bytes tx_packets …`
    let f: Vec<u64> = dev
        .lines()
        .find_map(|l| l.trim_start().strip_prefix("lo:"))
        .map(|r| {
            r.split_whitespace()
                .filter_map(|x| x.parse().ok())
                .collect()
        })
        .unwrap_or_default();
    (
        f.get(9).copied().unwrap_or(0),
        f.get(8).copied().unwrap_or(0),
    )
}

/// Threads of `pid`.
pub fn threads(pid: u32) -> Option<f64> {
    let s = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = s.lines().find(|l| l.starts_with("Threads:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// The CPU and memory of one process over a stretch of the run.
#[derive(Clone, Debug, Default)]
pub struct Usage {
    pub pid: u32,
    /// When the stretch began and ended [s since start].
    pub t0: f64,
    pub t1: f64,
    /// CPU time at `t0` and at `t1` [s].
    pub cpu0: f64,
    pub cpu1: f64,
    /// RSS at `t0`, the last reading and the largest [MiB].
    pub rss_start: f64,
    pub rss_end: f64,
    pub rss_max: f64,
    /// Threads at the last reading.
    pub threads: f64,
    /// Open file descriptors at the last reading.
    pub fds: f64,
}

impl Usage {
    /// Starts a stretch of `pid` at `t`.
    pub fn begin(pid: u32, t: f64) -> Self {
        let rss = rss_mib(pid).unwrap_or(f64::NAN);
        let cpu = cpu_s(pid).unwrap_or(f64::NAN);
        Usage {
            pid,
            t0: t,
            t1: t,
            cpu0: cpu,
            cpu1: cpu,
            rss_start: rss,
            rss_end: rss,
            rss_max: rss,
            threads: threads(pid).unwrap_or(f64::NAN),
            fds: fds(pid).unwrap_or(f64::NAN),
        }
    }

    /// One of `n` gearboxes' share of this process (a container's): CPU, RSS and threads over
    /// `n`.
    pub fn share(&self, n: usize) -> Self {
        let k = 1.0 / n.max(1) as f64;
        Usage {
            cpu0: self.cpu0 * k,
            cpu1: self.cpu1 * k,
            rss_start: self.rss_start * k,
            rss_end: self.rss_end * k,
            rss_max: self.rss_max * k,
            threads: self.threads * k,
            fds: self.fds * k,
            ..self.clone()
        }
    }

    /// A reading at `t` (nothing once the process is gone).
    pub fn sample(&mut self, t: f64) {
        if let (Some(c), Some(r)) = (cpu_s(self.pid), rss_mib(self.pid)) {
            self.t1 = t;
            self.cpu1 = c;
            self.rss_end = r;
            self.rss_max = self.rss_max.max(r);
            self.threads = threads(self.pid).unwrap_or(self.threads);
            self.fds = fds(self.pid).unwrap_or(self.fds);
        }
    }

    /// CPU over the stretch, as % of one core.
    pub fn cpu_pct(&self) -> f64 {
        if self.t1 > self.t0 {
            100.0 * (self.cpu1 - self.cpu0) / (self.t1 - self.t0)
        } else {
            f64::NAN
        }
    }

    pub fn json(&self) -> Value {
        json!({
            "pid": self.pid,
            "from_s": r3(self.t0),
            "to_s": r3(self.t1),
            "cpu_pct_of_one_core": r3(self.cpu_pct()),
            "rss_mib": { "start": r3(self.rss_start), "end": r3(self.rss_end), "max": r3(self.rss_max) },
            "threads": r3(self.threads),
            "fds": r3(self.fds),
        })
    }
}

/// Rounded to 3 decimals (JSON null for NaN).
pub fn r3(x: f64) -> Value {
    if x.is_finite() {
        json!((x * 1e3).round() / 1e3)
    } else {
        Value::Null
    }
}
