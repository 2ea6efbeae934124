//! Latency percentiles, drops, and the kill window, from the per-sample records.

use serde_json::{json, Value};

use super::drive::Record;
use super::procfs::r3;

/// Latency percentiles [ms] of a set of answered samples.
#[derive(Clone, Debug, Default)]
pub struct Lat {
    pub n: usize,
    pub p50: f64,
    pub p90: f64,
    pub p99: f64,
    pub p999: f64,
    pub max: f64,
}

impl Lat {
    pub fn of(mut v: Vec<f32>) -> Lat {
        if v.is_empty() {
            return Lat {
                p50: f64::NAN,
                p90: f64::NAN,
                p99: f64::NAN,
                p999: f64::NAN,
                max: f64::NAN,
                ..Lat::default()
            };
        }
        v.sort_by(f32::total_cmp);
        let q = |p: f64| v[((v.len() - 1) as f64 * p).round() as usize] as f64;
        Lat {
            n: v.len(),
            p50: q(0.5),
            p90: q(0.9),
            p99: q(0.99),
            p999: q(0.999),
            max: q(1.0),
        }
    }

    pub fn json(&self) -> Value {
        json!({ "n": self.n, "p50": r3(self.p50), "p90": r3(self.p90), "p99": r3(self.p99),
                "p99.9": r3(self.p999), "max": r3(self.max) })
    }
}

/// Samples sent in a stretch of time: how many, how many unanswered, and the latencies.
#[derive(Clone, Debug, Default)]
pub struct Tally {
    pub sent: u64,
    pub drops: u64,
    pub lat: Vec<f32>,
}

impl Tally {
    pub fn add(&mut self, other: &Tally) {
        self.sent += other.sent;
        self.drops += other.drops;
        self.lat.extend_from_slice(&other.lat);
    }

    pub fn json(&self) -> Value {
        json!({ "sent": self.sent, "answered": self.lat.len(), "drops": self.drops,
                "latency_ms": Lat::of(self.lat.clone()).json() })
    }
}

/// The kill of one node, as its own record shows it.
#[derive(Clone, Debug, Default)]
pub struct Outage {
    /// Samples between the last answered before the kill and the first answered after it.
    pub lost: u64,
    /// Kill → first prediction after it [s]; None: the node never came back.
    pub outage_s: Option<f64>,
    /// Time that first prediction after the kill arrived [s since start].
    pub back_at: Option<f64>,
}

/// One node over the measured stretch `[from, to)` of send times.
pub struct NodeStats {
    pub all: Tally,
    /// Inside and outside the kill window (`window`), for the nodes that were not killed; the
    /// inside split at the time the killed node answered again (`window.1`): while it was down
    /// or starting, and while it settled.
    pub inside: Tally,
    pub inside_down: Tally,
    pub inside_back: Tally,
    pub outside: Tally,
    pub outage: Option<Outage>,
}

/// `kill`: the time this node was killed, if it was; `window`: the kill window of the fleet
/// (kill, first answer after it, end).
pub fn node_stats(
    r: &Record,
    from: f64,
    to: f64,
    kill: Option<f64>,
    window: Option<(f64, f64, f64)>,
) -> NodeStats {
    let n = r.send.iter().take_while(|t| t.is_finite()).count();
    let answered = |k: usize| !r.lat[k].is_nan();
    // The samples lost to the kill: between the last answered before it and the first after.
    let (gap, outage) = match kill {
        Some(tk) => {
            let last_before = (0..n).rfind(|&k| r.send[k] < tk && answered(k));
            let first_after = (0..n).find(|&k| r.send[k] >= tk && answered(k));
            let lo = last_before.map_or(0, |k| k + 1);
            let hi = first_after.unwrap_or(n);
            let back_at = first_after.map(|k| r.send[k] + r.lat[k] as f64 / 1e3);
            let o = Outage {
                lost: (hi - lo) as u64,
                outage_s: back_at.map(|b| b - tk),
                back_at,
            };
            (lo..hi, Some(o))
        }
        None => (0..0, None),
    };
    let mut s = NodeStats {
        all: Tally::default(),
        inside: Tally::default(),
        inside_down: Tally::default(),
        inside_back: Tally::default(),
        outside: Tally::default(),
        outage,
    };
    for k in 0..n {
        let t = r.send[k];
        if t < from || t >= to || gap.contains(&k) {
            continue;
        }
        let mut sides = vec![&mut s.all];
        match window {
            Some((a, b, c)) if kill.is_none() && t >= a && t < c => {
                sides.push(&mut s.inside);
                sides.push(if t < b {
                    &mut s.inside_down
                } else {
                    &mut s.inside_back
                });
            }
            _ => sides.push(&mut s.outside),
        }
        for tally in sides {
            tally.sent += 1;
            if answered(k) {
                tally.lat.push(r.lat[k]);
            } else {
                tally.drops += 1;
            }
        }
    }
    s
}
