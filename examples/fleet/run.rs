//! The run: arguments, the node processes, the kill and restart, the /proc readings.

use std::fs::File;
use std::os::unix::process::CommandExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::Context;
use clap::Parser;

use super::drive::{self, Shared, Target};
use super::procfs::{cpu_s, loopback, Usage};
use super::report::{self, Kill, Run};

/// A fleet of gearbox_monitor nodes on one host: latency, drops, CPU, RSS, kill and restart.
#[derive(Parser, Debug, Clone)]
pub struct Args {
    /// Node processes, namespaces /gearbox_01 … /gearbox_NN.
    #[arg(long, default_value_t = 20)]
    pub nodes: usize,
    /// Measured duration, after every node has answered [s].
    #[arg(long, default_value_t = 600.0)]
    pub secs: f64,
    /// Sample rate of the ordinary nodes [Hz].
    #[arg(long, default_value_t = 100.0)]
    pub rate: f64,
    /// Sample rate of the fast nodes [Hz].
    #[arg(long, default_value_t = 1000.0)]
    pub fast_rate: f64,
    /// How many nodes (the first ones) run at the fast rate.
    #[arg(long, default_value_t = 1)]
    pub fast: usize,
    /// The process (1-based: a node, or with --containers a container) killed with SIGKILL and
    /// restarted; default the middle one; 0: none.
    #[arg(long)]
    pub kill: Option<usize>,
    /// When to kill it, as a fraction of the measured duration.
    #[arg(long, default_value_t = 0.5)]
    pub kill_at: f64,
    /// ros2-client Contexts in the driver, one thread each (nodes dealt round-robin); default one
    /// per 5 nodes (one Context for 20 nodes adds ~2 ms to the median: docs/fleet.md).
    #[arg(long)]
    pub contexts: Option<usize>,
    /// ROS_DOMAIN_ID of the fleet (no test uses 90–99).
    #[arg(long, default_value_t = 93)]
    pub domain: u16,
    /// Give up on start-up after this long [s].
    #[arg(long, default_value_t = 120.0)]
    pub warmup_timeout: f64,
    /// The kill window lasts until this long after the killed node answers again [s].
    #[arg(long, default_value_t = 5.0)]
    pub settle: f64,
    /// Wait this long for late predictions after the last sample [s].
    #[arg(long, default_value_t = 2.0)]
    pub drain: f64,
    /// The gearbox_monitor binary (default: next to target/…/examples/).
    #[arg(long)]
    pub bin: Option<PathBuf>,
    /// Directory for the nodes' logs.
    #[arg(long, default_value = "out/fleet")]
    pub out: PathBuf,
    /// Also write the JSON document here.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Exit 1 when a check fails.
    #[arg(long)]
    pub check: bool,
    /// Drops tolerated per node (not killed) by --check.
    #[arg(long, default_value_t = 0)]
    pub max_drops: u64,
    /// Containers instead of node processes: the gearboxes dealt in blocks to this many
    /// `run --fleet` processes (0: one process per gearbox). A node's CPU, RSS and threads are
    /// then its container's divided by the gearboxes it carries; the kill kills a container.
    #[arg(long, default_value_t = 0)]
    pub containers: usize,
    /// The containers' surrogate cache (default: none, each container builds).
    #[arg(long)]
    pub surrogate_cache: Option<PathBuf>,
    /// The containers' `start_nice` (default: the fleet file's default; 0 leaves their
    /// priority alone while they start).
    #[arg(long)]
    pub start_nice: Option<i32>,
}

/// Starts a container of the gearboxes `ns` (its fleet file written beside its log).
fn spawn_container(
    a: &Args,
    bin: &Path,
    k: usize,
    ns: &[String],
    log: &Path,
) -> anyhow::Result<Child> {
    let fleet = a.out.join(format!("container_{k:02}.yaml"));
    let mut text = format!("name: container_{k:02}\n");
    if let Some(c) = &a.surrogate_cache {
        let c = std::path::absolute(c)?;
        text.push_str(&format!("surrogate_cache: {}\n", c.display()));
    }
    if let Some(n) = a.start_nice {
        text.push_str(&format!("start_nice: {n}\n"));
    }
    text.push_str("gearboxes:\n");
    for n in ns {
        text.push_str(&format!("  - {{namespace: {n}}}\n"));
    }
    std::fs::write(&fleet, text).with_context(|| format!("writing {}", fleet.display()))?;
    let fleet = std::path::absolute(&fleet)?;
    spawn_cmd(
        bin,
        &["run".into(), "--fleet".into(), fleet.display().to_string()],
        a.domain,
        log,
    )
}

fn spawn(bin: &Path, ns: &str, domain: u16, log: &Path) -> anyhow::Result<Child> {
    spawn_cmd(
        bin,
        &[
            "run".into(),
            "--ros-args".into(),
            "-r".into(),
            format!("__ns:={ns}"),
        ],
        domain,
        log,
    )
}

fn spawn_cmd(bin: &Path, args: &[String], domain: u16, log: &Path) -> anyhow::Result<Child> {
    let f = File::create(log).with_context(|| format!("creating {}", log.display()))?;
    let mut c = Command::new(bin);
    c.args(args)
        .env("ROS_DOMAIN_ID", domain.to_string())
        .env("ROS_LOCALHOST_ONLY", "1")
        .env(
            "RUST_LOG",
            std::env::var("RUST_LOG").unwrap_or_else(|_| "error".into()),
        )
        .stdin(Stdio::null())
        .stdout(Stdio::from(f.try_clone()?))
        .stderr(Stdio::from(f));
    // SAFETY: prctl is async-signal-safe; the node dies with the driver, whatever ends it.
    unsafe {
        c.pre_exec(|| {
            libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL);
            Ok(())
        });
    }
    c.spawn()
        .with_context(|| format!("starting {}", bin.display()))
}

fn loadavg() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .unwrap_or_default()
        .split_whitespace()
        .take(3)
        .collect::<Vec<_>>()
        .join(" ")
}

/// Stops a node: SIGTERM, then SIGKILL after 5 s.
fn stop(c: &mut Child) {
    // SAFETY: kill(2) on our own child.
    unsafe { libc::kill(c.id() as i32, libc::SIGTERM) };
    let t = Instant::now();
    while t.elapsed() < Duration::from_secs(5) {
        if let Ok(Some(_)) = c.try_wait() {
            return;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let _ = c.kill();
    let _ = c.wait();
}

pub fn main() -> anyhow::Result<i32> {
    let a = Args::parse();
    anyhow::ensure!(
        a.nodes > 0 && a.contexts != Some(0) && a.secs > 0.0,
        "bad arguments"
    );
    let bin = match &a.bin {
        Some(b) => b.clone(),
        None => std::env::current_exe()?
            .parent()
            .and_then(Path::parent)
            .context("no target directory")?
            .join("gearbox_monitor"),
    };
    anyhow::ensure!(bin.exists(), "no {} (build it first)", bin.display());
    std::fs::create_dir_all(&a.out)?;
    let ns: Vec<String> = (1..=a.nodes).map(|i| format!("/gearbox_{i:02}")).collect();
    let rate = |i: usize| if i < a.fast { a.fast_rate } else { a.rate };
    let load_start = loadavg();

    let lo_start = loopback();
    let start = Instant::now();
    let mut children = Vec::new();
    // The process of each node, and how many nodes each process carries.
    let mut proc_of = Vec::new();
    if a.containers == 0 {
        for (i, n) in ns.iter().enumerate() {
            let log = a.out.join(format!("{}.log", &n[1..]));
            children.push(spawn(&bin, n, a.domain, &log)?);
            proc_of.push(i);
        }
    } else {
        let per = a.nodes.div_ceil(a.containers.min(a.nodes));
        for (k, block) in ns.chunks(per).enumerate() {
            let log = a.out.join(format!("container_{k:02}.log"));
            children.push(spawn_container(&a, &bin, k, block, &log)?);
            proc_of.extend(std::iter::repeat_n(k, block.len()));
        }
    }
    // The process killed and restarted (a node, or with --containers a container), and the
    // gearboxes it carries.
    let kill = match a.kill {
        Some(0) => None,
        Some(k) => Some(k.clamp(1, children.len()) - 1),
        None if children.len() > 1 => Some(children.len() / 2),
        None => None,
    };
    let carried: Vec<usize> = (0..children.len())
        .map(|k| proc_of.iter().filter(|&&p| p == k).count())
        .collect();
    let shared = Arc::new(Shared {
        answered: (0..a.nodes).map(|_| AtomicBool::new(false)).collect(),
        answered_sent_us: (0..a.nodes).map(|_| AtomicU64::new(0)).collect(),
        stop_at: AtomicU64::new(u64::MAX),
        drain_us: (a.drain * 1e6) as u64,
        start,
    });
    let mut threads = Vec::new();
    let contexts = a.contexts.unwrap_or(a.nodes.div_ceil(5)).min(a.nodes);
    for th in 0..contexts {
        let targets: Vec<Target> = (th..a.nodes)
            .step_by(contexts)
            .map(|i| Target {
                index: i,
                ns: ns[i].clone(),
                rate: rate(i),
                capacity: ((a.warmup_timeout + a.secs + 10.0) * rate(i)) as usize,
            })
            .collect();
        let sh = shared.clone();
        let domain = a.domain;
        threads.push((
            targets.iter().map(|t| t.index).collect::<Vec<_>>(),
            std::thread::spawn(move || drive::run(th, domain, targets, sh)),
        ));
    }

    // Start-up: until every node has answered.
    let all = |s: &Shared| s.answered.iter().all(|b| b.load(Ordering::SeqCst));
    while !all(&shared) && start.elapsed().as_secs_f64() < a.warmup_timeout {
        std::thread::sleep(Duration::from_millis(50));
    }
    let t_ms = start.elapsed().as_secs_f64();
    let lo_answered = loopback();
    let never: Vec<usize> = (0..a.nodes)
        .filter(|&i| !shared.answered[i].load(Ordering::SeqCst))
        .collect();
    let secs = if never.is_empty() { a.secs } else { 0.0 };
    let t_me = t_ms + secs;
    shared.stop_at.store((t_me * 1e6) as u64, Ordering::SeqCst);
    eprintln!(
        "fleet: {} nodes answering {:.1} s after the start{}; measuring {secs} s",
        a.nodes - never.len(),
        t_ms,
        if never.is_empty() {
            String::new()
        } else {
            format!(", {} never did", never.len())
        }
    );

    let me = std::process::id();
    let mut usage: Vec<Vec<Usage>> = children
        .iter()
        .map(|c| vec![Usage::begin(c.id(), t_ms)])
        .collect();
    let mut driver = Usage::begin(me, t_ms);
    let mut k_info: Option<Kill> = None;
    let mut next_sample = t_ms;
    loop {
        let t = start.elapsed().as_secs_f64();
        if t >= t_me {
            break;
        }
        if t >= next_sample {
            for u in usage.iter_mut() {
                u.last_mut().unwrap().sample(t);
            }
            driver.sample(t);
            next_sample += 1.0;
        }
        if let Some(k) = kill.filter(|_| secs > 0.0) {
            let its: Vec<usize> = (0..a.nodes).filter(|&i| proc_of[i] == k).collect();
            if k_info.is_none() && t >= t_ms + a.kill_at * secs {
                usage[k].last_mut().unwrap().sample(t);
                for &i in &its {
                    shared.answered[i].store(false, Ordering::SeqCst);
                }
                let _ = children[k].kill(); // SIGKILL
                let _ = children[k].wait();
                let t_kill = start.elapsed().as_secs_f64();
                let (label, child) = if a.containers == 0 {
                    let log = a.out.join(format!("{}.restart.log", &ns[k][1..]));
                    (ns[k].clone(), spawn(&bin, &ns[k], a.domain, &log)?)
                } else {
                    let log = a.out.join(format!("container_{k:02}.restart.log"));
                    let block: Vec<String> = its.iter().map(|&i| ns[i].clone()).collect();
                    (
                        format!("container_{k:02}"),
                        spawn_container(&a, &bin, k, &block, &log)?,
                    )
                };
                children[k] = child;
                let t_restart = start.elapsed().as_secs_f64();
                eprintln!("fleet: {label} killed at {t_kill:.2} s, restarted");
                k_info = Some(Kill {
                    process: label,
                    nodes: its.clone(),
                    t_kill,
                    t_restart,
                    startup_cpu_s: None,
                });
            }
            if let Some(ki) = k_info.as_mut().filter(|ki| ki.startup_cpu_s.is_none()) {
                // Answers to speeds sent after the restart: the killed process's last predictions
                // may still arrive after it.
                let since_restart = (ki.t_restart * 1e6) as u64;
                if its
                    .iter()
                    .all(|&i| shared.answered_sent_us[i].load(Ordering::SeqCst) >= since_restart)
                {
                    // Back: its CPU so far is the start-up (surrogate build, discovery).
                    let pid = children[k].id();
                    ki.startup_cpu_s = cpu_s(pid);
                    usage[k].push(Usage::begin(pid, t));
                }
            }
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let t_end = start.elapsed().as_secs_f64();
    for u in usage.iter_mut() {
        u.last_mut().unwrap().sample(t_end);
    }
    driver.sample(t_end);
    let lo_end = loopback();
    let load_end = loadavg();

    let mut records: Vec<Option<drive::Record>> = (0..a.nodes).map(|_| None).collect();
    for (idx, h) in threads {
        let recs = h
            .join()
            .map_err(|_| anyhow::anyhow!("a driver thread panicked"))??;
        for (i, r) in idx.into_iter().zip(recs) {
            records[i] = Some(r);
        }
    }
    for c in children.iter_mut() {
        stop(c);
    }
    // Per node: its process's readings, or its share of its container's.
    let processes: Vec<Vec<Usage>> = usage.clone();
    let usage: Vec<Vec<Usage>> = (0..a.nodes)
        .map(|i| {
            let p = proc_of[i];
            if a.containers == 0 {
                usage[p].clone()
            } else {
                usage[p].iter().map(|u| u.share(carried[p])).collect()
            }
        })
        .collect();
    let records: Vec<drive::Record> = records.into_iter().map(Option::unwrap).collect();
    let run = Run {
        contexts,
        args: a.clone(),
        bin,
        ns,
        rates: (0..a.nodes).map(rate).collect(),
        t_ms,
        t_me,
        never,
        kill: k_info,
        records,
        usage,
        processes,
        driver,
        load: (load_start, load_end),
        lo: [lo_start, lo_answered, lo_end],
    };
    let (doc, failures) = report::report(&run);
    let text = serde_json::to_string_pretty(&doc)?;
    println!("{text}");
    if let Some(p) = &a.json {
        std::fs::write(p, format!("{text}\n")).with_context(|| format!("{}", p.display()))?;
    }
    if a.check && !failures.is_empty() {
        for f in &failures {
            eprintln!("FAIL: {f}");
        }
        return Ok(1);
    }
    if a.check {
        eprintln!("fleet: all checks passed");
    }
    Ok(0)
}
