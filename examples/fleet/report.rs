//! The JSON document, the table and the checks.

use std::path::PathBuf;

use serde_json::{json, Value};

use super::drive::Record;
use super::procfs::{r3, Usage};
use super::run::Args;
use super::stats::{node_stats, Lat, NodeStats, Outage, Tally};

/// The kill and restart of one process: a node, or a container and its gearboxes.
#[derive(Clone, Debug)]
pub struct Kill {
    /// The node's namespace, or `container_KK`.
    pub process: String,
    /// The gearboxes it carried.
    pub nodes: Vec<usize>,
    pub t_kill: f64,
    pub t_restart: f64,
    /// CPU time of the new process when it first answered [s].
    pub startup_cpu_s: Option<f64>,
}

/// Everything the run measured.
pub struct Run {
    pub args: Args,
    pub contexts: usize,
    pub bin: PathBuf,
    pub ns: Vec<String>,
    pub rates: Vec<f64>,
    /// The measured stretch [s since start].
    pub t_ms: f64,
    pub t_me: f64,
    /// Nodes that never answered during start-up.
    pub never: Vec<usize>,
    pub kill: Option<Kill>,
    pub records: Vec<Record>,
    /// Per node, per incarnation (in containers: its share of its container's).
    pub usage: Vec<Vec<Usage>>,
    /// Per process (node or container), per incarnation.
    pub processes: Vec<Vec<Usage>>,
    pub driver: Usage,
    pub load: (String, String),
    /// Loopback (packets, bytes) at the start, when every node had answered, at the end.
    pub lo: [(u64, u64); 3],
}

fn median(mut v: Vec<f64>) -> f64 {
    v.retain(|x| x.is_finite());
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// RSS has not grown without bound: at most 25 % + 16 MiB over the stretch.
fn rss_bounded(u: &Usage) -> bool {
    let limit = 1.25 * u.rss_start + 16.0;
    u.rss_end.partial_cmp(&limit) != Some(std::cmp::Ordering::Greater)
}

/// The fleet's DDS traffic (all of it on loopback): until every node answered (discovery, with
/// the first samples), and over the measured stretch.
fn loopback_json(run: &Run, secs: f64) -> Value {
    let [s, a, e] = run.lo;
    let (pk, by) = (a.0 - s.0, a.1 - s.1);
    let (pm, bm) = (e.0 - a.0, e.1 - a.1);
    eprintln!(
        "loopback: {pk} packets, {:.1} MiB until all answered ({:.1} s); {:.0} packets/s, {:.2} MiB/s while measured",
        by as f64 / 1048576.0,
        run.t_ms,
        pm as f64 / secs,
        bm as f64 / 1048576.0 / secs
    );
    json!({
        "until_all_answered": { "packets": pk, "bytes": by, "s": r3(run.t_ms) },
        "measured": { "packets": pm, "bytes": bm, "packets_per_s": r3(pm as f64 / secs),
                      "bytes_per_s": r3(bm as f64 / secs) },
    })
}

pub fn report(run: &Run) -> (Value, Vec<String>) {
    let a = &run.args;
    let secs = run.t_me - run.t_ms;
    let mut failures = Vec::new();
    for &i in &run.never {
        failures.push(format!(
            "{} never answered within {} s of the start",
            run.ns[i], a.warmup_timeout
        ));
    }
    // The killed gearboxes' own view first: when the last of them answered again bounds the
    // kill window.
    let killed: Vec<usize> = run.kill.as_ref().map_or(Vec::new(), |k| k.nodes.clone());
    let kstats: Vec<NodeStats> = run.kill.as_ref().map_or(Vec::new(), |k| {
        k.nodes
            .iter()
            .map(|&i| node_stats(&run.records[i], run.t_ms, run.t_me, Some(k.t_kill), None))
            .collect()
    });
    let window = run.kill.as_ref().map(|k| {
        let backs: Option<Vec<f64>> = kstats.iter().map(|s| s.outage.as_ref()?.back_at).collect();
        let back = backs.map(|b| b.into_iter().fold(f64::NEG_INFINITY, f64::max));
        (
            k.t_kill,
            back.unwrap_or(run.t_me).min(run.t_me),
            back.map_or(run.t_me, |b| (b + a.settle).min(run.t_me)),
        )
    });
    let stats: Vec<NodeStats> = (0..run.records.len())
        .map(|i| match run.kill.as_ref() {
            Some(k) if killed.contains(&i) => {
                node_stats(&run.records[i], run.t_ms, run.t_me, Some(k.t_kill), None)
            }
            _ => node_stats(&run.records[i], run.t_ms, run.t_me, None, window),
        })
        .collect();

    let mut nodes = Vec::new();
    let (mut fleet, mut slow, mut fast) = (Tally::default(), Tally::default(), Tally::default());
    let (mut inside, mut outside) = (Tally::default(), Tally::default());
    let (mut down, mut back) = (Tally::default(), Tally::default());
    eprintln!(
        "{:<11} {:>6} {:>7} {:>5} {:>7} {:>7} {:>7} {:>7} {:>6} {:>8}",
        "node", "Hz", "sent", "drops", "p50 ms", "p99", "p99.9", "max", "cpu %", "rss MiB"
    );
    for (i, s) in stats.iter().enumerate() {
        let r = &run.records[i];
        let rate = run.rates[i];
        let is_killed = killed.contains(&i);
        fleet.add(&s.all);
        if rate == a.fast_rate && i < a.fast {
            fast.add(&s.all);
        } else {
            slow.add(&s.all);
        }
        if !is_killed {
            inside.add(&s.inside);
            down.add(&s.inside_down);
            back.add(&s.inside_back);
            outside.add(&s.outside);
            if s.all.drops > a.max_drops {
                failures.push(format!(
                    "{}: {} of {} samples unanswered after discovery",
                    run.ns[i], s.all.drops, s.all.sent
                ));
            }
        }
        if r.out_of_range > 0 {
            failures.push(format!(
                "{}: {} predictions out of the surrogate's range",
                run.ns[i], r.out_of_range
            ));
        }
        // The driver kept up (else the figures say little about the node).
        let expected = secs * rate;
        if secs > 0.0 && (s.all.sent as f64) < 0.8 * expected - 10.0 && !is_killed {
            failures.push(format!(
                "{}: the driver sent {} samples, {expected:.0} due",
                run.ns[i], s.all.sent
            ));
        }
        for (n, u) in run.usage[i].iter().enumerate() {
            if !rss_bounded(u) {
                failures.push(format!(
                    "{} (process {}): RSS grew from {:.1} to {:.1} MiB",
                    run.ns[i],
                    n + 1,
                    u.rss_start,
                    u.rss_end
                ));
            }
        }
        let l = Lat::of(s.all.lat.clone());
        let u = run.usage[i].last().unwrap();
        eprintln!(
            "{:<11} {:>6} {:>7} {:>5} {:>7.3} {:>7.3} {:>7.3} {:>7.2} {:>6.1} {:>8.1}{}",
            run.ns[i],
            rate,
            s.all.sent,
            s.all.drops,
            l.p50,
            l.p99,
            l.p999,
            l.max,
            u.cpu_pct(),
            u.rss_end,
            if is_killed { "  (killed)" } else { "" }
        );
        let mut v = json!({
            "namespace": run.ns[i],
            "rate_hz": rate,
            "sent": s.all.sent,
            "answered": s.all.lat.len(),
            "drops": s.all.drops,
            "send_rate_hz": r3(s.all.sent as f64 / secs),
            "latency_ms": l.json(),
            "unmatched_predictions": r.unmatched,
            "out_of_range": r.out_of_range,
            "alarm_armed_predictions": r.armed,
            "processes": run.usage[i].iter().map(Usage::json).collect::<Vec<_>>(),
        });
        if !is_killed && window.is_some() {
            v["kill_window"] = json!({ "inside": s.inside.json(), "down": s.inside_down.json(),
                                       "back": s.inside_back.json(), "outside": s.outside.json() });
        }
        nodes.push(v);
    }

    let kill = match (&run.kill, window) {
        (Some(k), Some(w)) => {
            let outages: Vec<Outage> = kstats
                .iter()
                .map(|s| s.outage.clone().unwrap_or_default())
                .collect();
            for (o, &i) in outages.iter().zip(&k.nodes) {
                if o.outage_s.is_none() {
                    failures.push(format!("{}: did not answer after the restart", run.ns[i]));
                }
            }
            for (s, &i) in kstats.iter().zip(&k.nodes) {
                if s.all.drops > a.max_drops {
                    failures.push(format!(
                        "{} (killed): {} samples unanswered outside its outage",
                        run.ns[i], s.all.drops
                    ));
                }
            }
            // The process is back when its last gearbox is.
            let outage: Option<f64> = outages
                .iter()
                .map(|o| o.outage_s)
                .collect::<Option<Vec<f64>>>()
                .map(|v| v.into_iter().fold(0.0, f64::max));
            let back_at: Option<f64> = outage.map(|x| k.t_kill + x);
            let lost: u64 = outages.iter().map(|o| o.lost).sum();
            let drops: u64 = kstats.iter().map(|s| s.all.drops).sum();
            let (li, lo) = (Lat::of(inside.lat.clone()), Lat::of(outside.lat.clone()));
            // Loose on purpose (a shared machine): the median inside the window within 3× + 10 ms.
            if li.n > 0 && lo.n > 0 && li.p50 > 3.0 * lo.p50 + 10.0 {
                failures.push(format!(
                    "other nodes' median latency {:.2} ms in the kill window, {:.2} ms outside",
                    li.p50, lo.p50
                ));
            }
            let recovery = back_at.map(|b| b - k.t_restart);
            eprintln!(
                "kill: {} ({} gearbox(es)) SIGKILLed at {:.1} s, outage {} s (restart → first prediction of every one {} s), {} samples lost",
                k.process,
                k.nodes.len(),
                k.t_kill - run.t_ms,
                outage.map_or("-".into(), |x| format!("{x:.2}")),
                recovery.map_or("-".into(), |x| format!("{x:.2}")),
                lost
            );
            eprintln!(
                "other nodes in the kill window ({:.1} s): p50 {:.3} p99 {:.3} max {:.2} ms, drops {}/{}; outside: p50 {:.3} p99 {:.3} max {:.2} ms, drops {}/{}",
                w.2 - w.0, li.p50, li.p99, li.max, inside.drops, inside.sent,
                lo.p50, lo.p99, lo.max, outside.drops, outside.sent
            );
            let (ld, lb) = (Lat::of(down.lat.clone()), Lat::of(back.lat.clone()));
            eprintln!(
                "  of which while it was down or starting ({:.1} s): p50 {:.3} p99 {:.3} max {:.2} ms; after it answered ({:.1} s): p50 {:.3} p99 {:.3} max {:.2} ms",
                w.1 - w.0, ld.p50, ld.p99, ld.max, w.2 - w.1, lb.p50, lb.p99, lb.max
            );
            json!({
                "node": k.process,
                "gearboxes": k.nodes.len(),
                "killed_at_s": r3(k.t_kill - run.t_ms),
                "restarted_at_s": r3(k.t_restart - run.t_ms),
                "outage_s": outage.map(r3),
                "recovery_s": recovery.map(r3),
                "samples_lost_to_the_kill": lost,
                "drops_outside_the_outage": drops,
                "startup_cpu_s": k.startup_cpu_s.map(r3),
                "window_s": [r3(w.0 - run.t_ms), r3(w.2 - run.t_ms)],
                "back_at_s": r3(w.1 - run.t_ms),
                "others_inside": inside.json(),
                "others_inside_while_down": down.json(),
                "others_inside_after_back": back.json(),
                "others_outside": outside.json(),
            })
        }
        _ => Value::Null,
    };
    if !rss_bounded(&run.driver) {
        failures.push(format!(
            "driver: RSS grew from {:.1} to {:.1} MiB",
            run.driver.rss_start, run.driver.rss_end
        ));
    }

    let cpu: Vec<f64> = run.usage.iter().map(|u| u[0].cpu_pct()).collect();
    let cpu_slow: Vec<f64> = (0..cpu.len())
        .filter(|&i| i >= a.fast && !killed.contains(&i))
        .map(|i| cpu[i])
        .collect();
    let cpu_fast: Vec<f64> = (0..cpu.len().min(a.fast)).map(|i| cpu[i]).collect();
    let rss_end: Vec<f64> = run.usage.iter().map(|u| u[0].rss_end).collect();
    let rss_max = run
        .usage
        .iter()
        .flatten()
        .map(|u| u.rss_max)
        .fold(f64::NAN, f64::max);
    let lf = Lat::of(fleet.lat.clone());
    eprintln!(
        "fleet: {} nodes, {secs:.0} s: {} samples, {} drops; latency p50 {:.3} p90 {:.3} p99 {:.3} p99.9 {:.3} max {:.2} ms",
        run.records.len(), fleet.sent, fleet.drops, lf.p50, lf.p90, lf.p99, lf.p999, lf.max
    );
    let fds: f64 = run
        .processes
        .iter()
        .map(|u| u.last().map_or(0.0, |u| u.fds))
        .sum();
    eprintln!(
        "fds: {fds:.0} open in the node processes ({:.1} per node)",
        fds / run.records.len().max(1) as f64
    );
    eprintln!(
        "cpu: nodes {:.1} % of one core in all (median {:.1} % at {} Hz, {:.1} % at {} Hz), driver {:.1} %; rss: median {:.1} MiB, max {:.1} MiB, driver {:.1} MiB; load {} → {}",
        cpu.iter().filter(|x| x.is_finite()).sum::<f64>(),
        median(cpu_slow.clone()),
        a.rate,
        median(cpu_fast.clone()),
        a.fast_rate,
        run.driver.cpu_pct(),
        median(rss_end.clone()),
        rss_max,
        run.driver.rss_end,
        run.load.0,
        run.load.1
    );
    let doc = json!({
        "config": {
            "nodes": run.records.len(),
            "measured_s": r3(secs),
            "rate_hz": a.rate,
            "fast_rate_hz": a.fast_rate,
            "fast_nodes": run.ns[..a.fast.min(run.ns.len())],
            "contexts": run.contexts,
            "containers": a.containers,
            "domain": a.domain,
            "bin": run.bin.display().to_string(),
            "cores": std::thread::available_parallelism().map_or(0, |n| n.get()),
            "loadavg_start": run.load.0,
            "loadavg_end": run.load.1,
        },
        "startup_s": r3(run.t_ms),
        "fleet": {
            "all": fleet.json(),
            "ordinary_nodes": slow.json(),
            "fast_nodes": fast.json(),
            "cpu_pct_of_one_core": {
                "nodes_total": r3(cpu.iter().filter(|x| x.is_finite()).sum::<f64>()),
                "node_median_ordinary": r3(median(cpu_slow)),
                "node_median_fast": r3(median(cpu_fast)),
                "driver": r3(run.driver.cpu_pct()),
            },
            "rss_mib": {
                "node_median_end": r3(median(rss_end)),
                "node_max": r3(rss_max),
            },
            "driver": run.driver.json(),
            "processes": run.processes.iter().map(|u| u[0].json()).collect::<Vec<_>>(),
            "threads_total": r3(run.processes.iter().map(|u| u.last().map_or(0.0, |u| u.threads)).sum::<f64>()),
            "fds_total": r3(run.processes.iter().map(|u| u.last().map_or(0.0, |u| u.fds)).sum::<f64>()),
            "rss_mib_total": r3(run.processes.iter().map(|u| u.last().map_or(0.0, |u| u.rss_end)).sum::<f64>()),
            "cpu_pct_total": r3(run.processes.iter().map(|u| u[0].cpu_pct()).filter(|x| x.is_finite()).sum::<f64>()),
        },
        "kill": kill,
        "loopback": loopback_json(run, secs),
        "nodes": nodes,
        "checks": { "passed": failures.is_empty(), "failures": failures },
    });
    (doc, failures)
}
