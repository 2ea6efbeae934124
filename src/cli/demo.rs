//! `gearbox_monitor demo`: the newcomer's first command. In one process, a simulated plant that is
//! not the node's model (excitation 30 % above the configured load, scales drawn in their boxes;
//! three speed cycles through the 5929 r/min critical; bearing damping falling 40 % in the third)
//! publishes over DDS — localhost only unless told otherwise — to the node, which runs in its own
//! Context. The node commissions itself: it learns from the first cycle (alarm not armed),
//! calibrates in the background, then monitors with the calibrated band. A live terminal line
//! shows speed, measured amplitude, band, alarm and calibration state; at the end a plot and a
//! summary (calibration, fault time, detection time, alarms) are written.

use super::out::{say, say_inline};
use std::collections::HashMap;
use std::io::{IsTerminal, Write as _};
use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{anyhow, bail, Context as _};
use clap::Args;
use ros2_client::{Name, NodeName, NodeOptions, Publisher, Subscription};

use super::bands::{band_builder, BandChoice};
use super::common::{output_dir, write_file};
use super::demo_raw::RawFeed;
use super::plant::{describe_fault, describe_truth, PlantArgs, PlantDefaults};
use super::raw::{simulate_raw, RawArgs};
use super::recording::{write_recording, Format};
use crate::alarm::State;
use crate::config::node::{Commissioning, UncalibratedAlarm};
use crate::host::{self, types};
use crate::msgs::{AlarmState, Alert, Calibration, Diagnosis, Float64, Prediction};
use crate::node::launch::launch;
use crate::plot::replay::{PlotPoint, ReplayPlot};
use crate::report::replay::replay_figures;
use crate::report::{Report, Section, Table};
use crate::ros_args::RosArgs;
use crate::telemetry::bag::Topics;
use crate::telemetry::Row;
use crate::units;

/// Arguments of `demo`.
#[derive(Debug, Args)]
pub struct DemoArgs {
    #[command(flatten)]
    pub plant: PlantArgs,
    /// Output folder of the plot and the report (`demo.svg`, `report.html`).
    #[arg(long, default_value = "out/demo")]
    pub out: PathBuf,
    /// Also write the published telemetry to this file (`.csv` or `.mcap`).
    #[arg(long)]
    pub record: Option<PathBuf>,
    /// DDS domain id (default: `ROS_DOMAIN_ID`, else 0).
    #[arg(long)]
    pub domain: Option<u16>,
    /// The band model the node serves (`sampled` cannot be calibrated: the node then alarms on
    /// the prior band, which this plant exceeds).
    #[arg(long, value_enum, default_value = "pce")]
    pub band: BandChoice,
    /// Skip commissioning: the node serves the uncalibrated prior band, armed (to see why a
    /// monitor must be calibrated to its machine).
    #[arg(long)]
    pub uncalibrated: bool,
    /// Let DDS use every network interface. Without it the demo stays on localhost, whatever the
    /// environment says.
    #[arg(long)]
    pub all_networks: bool,
    /// Growth of the mesh-order transmission error at the fault (tooth damage), as a fraction:
    /// with it the fault shows at the mesh order too [-].
    #[arg(long, default_value_t = 0.0)]
    pub mesh_wear: f64,
}

/// What the demo saw of one published row.
#[derive(Debug, Clone, Copy)]
struct Seen {
    row: Row,
    /// (lower, upper, threshold) of the prediction made for this row's speed [m].
    band: Option<(f64, f64, f64)>,
    /// The surrogate of that prediction.
    surrogate_id: u64,
}

fn drain<M: serde::de::DeserializeOwned + 'static>(s: &Subscription<M>) -> Vec<M> {
    let mut v = Vec::new();
    while let Ok(Some((m, _))) = s.take() {
        v.push(m);
    }
    v
}

fn state_name(s: u8) -> &'static str {
    match s {
        x if x == State::Normal as u8 => "normal",
        x if x == State::Pending as u8 => "pending",
        x if x == State::Active as u8 => "ALARM",
        x if x == State::Clearing as u8 => "clearing",
        x if x == State::Latched as u8 => "latched",
        _ => "?",
    }
}

/// What the viewer knows of the node's calibration.
#[derive(Debug, Default)]
struct CalView {
    /// For the live line.
    view: String,
    message: String,
    /// When (plant time [s]) the first calibration arrived, and its message.
    calibrated: Option<(f64, Calibration)>,
}

impl CalView {
    fn absorb(&mut self, c: Calibration, t: f64) {
        self.view = match c.state {
            Calibration::STATE_LEARNING => format!("learning {}/{}", c.samples, c.samples_needed),
            Calibration::STATE_CALIBRATING => "calibrating".into(),
            Calibration::STATE_CALIBRATED => format!("calibrated #{}", c.calibration_id),
            _ => "prior band".into(),
        };
        self.message = c.message.clone();
        if c.state == Calibration::STATE_CALIBRATED && self.calibrated.is_none() {
            self.calibrated = Some((t, c));
        }
    }
}

/// Runs `demo`.
pub fn run(args: &DemoArgs) -> anyhow::Result<()> {
    let t_setup = Instant::now();
    // RustDDS's own faults (not its routine noise) on stderr, as `run` shows them.
    crate::host::dds_log::install(
        crate::host::dds_log::Pass::Curated,
        true,
        std::env::var("GEARBOX_DDS_DEBUG_LOG").ok().as_deref(),
    );
    let (mut cfg, _rs, plant, _bands) = args.plant.build(&PlantDefaults::DEMO)?;
    let truth = plant.truth;
    let fault = plant.config.fault;
    let duration = plant.config.profile.duration;
    say!(
        "plant: {:.0} → {:.0} → {:.0} r/min over {duration} s, {} Hz; {}",
        args.plant.low_rpm,
        args.plant.high_rpm,
        args.plant.low_rpm,
        args.plant.rate,
        describe_truth(&truth)
    );
    if let Some(f) = fault {
        say!("{}", describe_fault(&f));
    }

    // The same plant's raw signals (both sensors at 25.6 kHz, the keyphasor) for the tracked
    // channels, published beside the measured amplitude.
    let raw = if cfg.tracking.channels.is_empty() {
        None
    } else {
        let (_, rec, about) = simulate_raw(
            &args.plant,
            &PlantDefaults::DEMO,
            &RawArgs {
                sample_rate: 25_600.0,
                snr_db: 30.0,
                mesh_wear: args.mesh_wear,
                sensor_gain: None,
                unbalance_turn_deg: 0.0,
            },
            0.0,
        )?;
        say!("raw signals: {about}");
        Some(rec)
    };

    let mut vars: HashMap<String, String> = std::env::vars().collect();
    if !args.all_networks {
        vars.insert("ROS_AUTOMATIC_DISCOVERY_RANGE".into(), "LOCALHOST".into());
    }
    if let Some(d) = args.domain {
        vars.insert("ROS_DOMAIN_ID".into(), d.to_string());
    }
    let (lo, hi) = (plant.config.profile.low, plant.config.profile.high);
    // Commissioning: learn from the first cycle (80 % of its samples and of its speed span),
    // alarm not armed until the calibration serves; the calibration file goes to the output
    // folder (a fresh one each run).
    let commission = !args.uncalibrated && args.band == BandChoice::Pce;
    let dir = output_dir(&args.out)?;
    let cal_file = dir.join("calibration.json");
    let _ = std::fs::remove_file(&cal_file);
    if commission {
        let cycle = plant.len() as f64 / f64::from(plant.config.profile.cycles.max(1));
        let d = &mut cfg.calibration.data;
        d.min_samples = ((0.8 * cycle) as u64).max(10);
        d.min_span_rpm = 0.8 * (args.plant.high_rpm - args.plant.low_rpm);
        d.min_bins = d.min_bins.min((0.4 * cycle) as usize).max(2);
    }
    let (builder, mut settings) = band_builder(&cfg, args.band, lo * 0.99, hi * 1.01)?;
    if commission {
        settings.calibration.commissioning = Commissioning::Learn;
        settings.calibration.uncalibrated_alarm = UncalibratedAlarm::Disarmed;
        settings.calibration.file = cal_file.display().to_string();
    }
    let l = launch(settings, &RosArgs::default(), &[], &vars)
        .context("node start-up")?
        .with_calibration(cfg.calibration)
        .with_tracking(cfg.tracking.clone());
    let env = l.env.clone();
    let names = l.names.clone();
    say!(
        "DDS domain {}, {}",
        env.domain_id,
        if env.localhost_only() {
            "localhost only"
        } else {
            "all networks"
        }
    );

    // The node, in its own Context on its own thread.
    let node = host::NodeThread::spawn(l, builder).context("starting the node thread")?;

    // The plant and the viewer, in a second Context.
    let ctx = host::context(&env).map_err(|e| anyhow!("{e}"))?;
    let mut peer = ctx
        .new_node(
            NodeName::new("/", "demo_plant").map_err(|e| anyhow!("{e:?}"))?,
            NodeOptions::new().enable_rosout(false),
        )
        .map_err(|e| anyhow!("plant node: {e:?}"))?;
    let topic = |name: &str, ty, qos: &ros2_client::QosProfile| {
        let n = Name::parse(&names.resolve(name)).map_err(|e| anyhow!("{name}: {e:?}"))?;
        peer.create_topic(&n, ty, qos)
            .map_err(|e| anyhow!("topic {name}: {e:?}"))
    };
    let rel = host::reliable_qos(1000);
    let latched = host::latched_qos();
    let t_speed = topic("shaft_speed", types::float64(), &rel)?;
    let t_meas = topic("vibration/measured", types::float64(), &rel)?;
    let t_pred = topic("~/prediction", types::ours("Prediction"), &rel)?;
    let t_alarm = topic("~/alarm", types::ours("AlarmState"), &latched)?;
    let t_cal = topic("~/calibration", types::ours("Calibration"), &latched)?;
    let t_alert = topic("~/alert", types::ours("Alert"), &latched)?;
    let t_diag = topic("~/diagnosis", types::ours("Diagnosis"), &latched)?;
    fn e<E: std::fmt::Debug>(e: E) -> anyhow::Error {
        anyhow!("DDS: {e:?}")
    }
    let speed_pub: Publisher<Float64> = peer
        .create_publisher(&t_speed, Some(rel.clone()))
        .map_err(e)?;
    let meas_pub: Publisher<Float64> = peer
        .create_publisher(&t_meas, Some(rel.clone()))
        .map_err(e)?;
    let pred_sub: Subscription<Prediction> = peer
        .create_subscription(&t_pred, Some(rel.clone()))
        .map_err(e)?;
    let alarm_sub: Subscription<AlarmState> = peer
        .create_subscription(&t_alarm, Some(latched.clone()))
        .map_err(e)?;
    let cal_sub: Subscription<Calibration> = peer
        .create_subscription(&t_cal, Some(latched.clone()))
        .map_err(e)?;
    let alert_sub: Subscription<Alert> = peer
        .create_subscription(&t_alert, Some(latched.clone()))
        .map_err(e)?;
    let diag_sub: Subscription<Diagnosis> = peer
        .create_subscription(&t_diag, Some(latched.clone()))
        .map_err(e)?;
    let mut raw_feed = match &raw {
        Some(rec) => Some(RawFeed::new(
            &mut peer,
            &names,
            &cfg.tracking,
            rec,
            &rel,
            &latched,
        )?),
        None => None,
    };

    // Wait until the node answers (its surrogate is built before it joins, then discovery).
    let first_speed = plant.config.profile.low;
    let t_wait = Instant::now();
    loop {
        if t_wait.elapsed() > Duration::from_secs(60) {
            bail!("the node did not answer within 60 s (is DDS traffic on loopback blocked?)");
        }
        let _ = speed_pub.publish(Float64 { data: first_speed });
        std::thread::sleep(Duration::from_millis(50));
        if !drain(&pred_sub).is_empty() {
            break;
        }
    }
    drain(&alarm_sub);
    say!(
        "node up after {:.1} s (model, band, discovery); running for {duration} s …",
        t_setup.elapsed().as_secs_f64()
    );

    let tty = std::io::stdout().is_terminal();
    let mut seen: Vec<Seen> = Vec::new();
    let mut pred_cursor = 0usize;
    let mut alarm_cursor = 0usize;
    // (row index, asserted) at each change of the alarm output.
    let mut transitions: Vec<(usize, bool)> = Vec::new();
    let mut last_state = "normal";
    // (row index, the alert) at each early warning raised.
    let mut alerts: Vec<(usize, Alert)> = Vec::new();
    let mut alert_cursor = 0usize;
    // (demo time [s] when received, the diagnosis) of every diagnosis.
    let mut diagnoses: Vec<(f64, Diagnosis)> = Vec::new();
    let mut cal = CalView::default();
    let mut last_view = Instant::now() - Duration::from_secs(10);
    let start = Instant::now();
    let unix_start = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64());
    let mut absorb = |seen: &mut Vec<Seen>, last_state: &mut &'static str, cal: &mut CalView| {
        for c in drain(&cal_sub) {
            let t = seen.last().map_or(0.0, |s| s.row.time);
            cal.absorb(c, t);
        }
        for p in drain(&pred_sub) {
            // Predictions carry the speed we sent: pair them with the row exactly.
            if let Some(k) = (pred_cursor..seen.len()).find(|&k| seen[k].row.speed == p.shaft_speed)
            {
                seen[k].band = Some((p.lower, p.upper, p.alarm_threshold));
                seen[k].surrogate_id = p.surrogate_id;
                pred_cursor = k + 1;
            }
        }
        for d in drain(&diag_sub) {
            diagnoses.push((seen.last().map_or(0.0, |s| s.row.time), d));
        }
        for a in drain(&alert_sub) {
            // Each change keeps its stamps in every publication: a new one has a new raised_at.
            let raised_before = alerts.last().map(|x| x.1.raised_at);
            if a.state != Alert::STATE_NONE && raised_before != Some(a.raised_at) {
                if let Some(k) =
                    (alert_cursor..seen.len()).find(|&k| seen[k].row.measured == a.measured)
                {
                    alert_cursor = k;
                    alerts.push((k, a));
                }
            }
        }
        for a in drain(&alarm_sub) {
            *last_state = state_name(a.state);
            if let Some(k) =
                (alarm_cursor..seen.len()).find(|&k| seen[k].row.measured == a.measured)
            {
                alarm_cursor = k;
                if transitions.last().map(|t| t.1) != Some(a.asserted)
                    && (a.asserted || !transitions.is_empty())
                {
                    transitions.push((k, a.asserted));
                }
            }
        }
    };
    for row in plant {
        let due = start + Duration::from_secs_f64(row.time);
        if let Some(wait) = due.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
        let _ = speed_pub.publish(Float64 { data: row.speed });
        let _ = meas_pub.publish(Float64 { data: row.measured });
        if let Some(f) = &mut raw_feed {
            f.publish_until(row.time, unix_start);
        }
        seen.push(Seen {
            row,
            band: None,
            surrogate_id: 0,
        });
        absorb(&mut seen, &mut last_state, &mut cal);
        if last_view.elapsed() >= Duration::from_millis(if tty { 100 } else { 2000 }) {
            last_view = Instant::now();
            let band = seen.iter().rev().find_map(|s| s.band);
            let um = |v: f64| {
                if v.is_finite() {
                    format!("{:6.3}", units::to_um(v))
                } else {
                    "   –  ".to_string()
                }
            };
            let (lo, up, th) = band.unwrap_or((f64::NAN, f64::NAN, f64::NAN));
            let frac = (row.time / duration).clamp(0.0, 1.0);
            let filled = (frac * 20.0).round() as usize;
            let line = format!(
                "[{}{}] {:5.1}/{duration:.0} s  {:6.0} r/min  measured {:7.3} µm  band {}–{} µm  threshold {} µm  {} [{}]{}",
                "#".repeat(filled),
                ".".repeat(20 - filled),
                row.time,
                units::to_rpm(row.speed),
                units::to_um(row.measured),
                um(lo),
                um(up),
                um(th),
                last_state,
                cal.view,
                if fault.is_some_and(|f| row.time >= f.time) { "  (fault present)" } else { "" }
            );
            if tty {
                say_inline!("\r\x1b[2K{line}");
                let _ = std::io::stdout().flush();
            } else {
                say!("{line}");
            }
        }
    }
    // Let the last answers arrive.
    let t_end = Instant::now();
    while t_end.elapsed() < Duration::from_millis(500) {
        std::thread::sleep(Duration::from_millis(50));
        absorb(&mut seen, &mut last_state, &mut cal);
        if let Some(f) = &mut raw_feed {
            f.absorb();
        }
    }
    if tty {
        say!();
    }
    node.stop().map_err(|e| anyhow!("the node stopped: {e}"))?;

    // Summary and plot.
    let answered = seen.iter().filter(|s| s.band.is_some()).count();
    let mut asserted = false;
    let mut ti = transitions.iter().peekable();
    let points: Vec<PlotPoint> = seen
        .iter()
        .enumerate()
        .map(|(k, s)| {
            while let Some(&&(i, a)) = ti.peek() {
                if i > k {
                    break;
                }
                asserted = a;
                ti.next();
            }
            let (lo, up, th) = s.band.unwrap_or((f64::NAN, f64::NAN, f64::NAN));
            PlotPoint {
                time: s.row.time,
                speed: units::to_rpm(s.row.speed),
                measured: units::to_um(s.row.measured),
                lower: units::to_um(lo),
                upper: units::to_um(up),
                threshold: units::to_um(th),
                asserted,
                surrogate_id: s.surrogate_id,
            }
        })
        .collect();
    let time_of = |k: usize| seen[k].row.time;
    let raised: Vec<f64> = transitions
        .iter()
        .filter(|t| t.1)
        .map(|t| time_of(t.0))
        .collect();
    let cleared: Vec<f64> = transitions
        .iter()
        .filter(|t| !t.1)
        .map(|t| time_of(t.0))
        .collect();
    let plot = ReplayPlot {
        title: "gearbox_monitor demo: measured vibration against the predicted band".into(),
        points,
        raised: raised.clone(),
        cleared: cleared.clone(),
        fault: fault.map(|f| f.time),
    };
    let svg = write_file(
        &dir,
        "demo.svg",
        &plot.to_svg(1000, 800).map_err(anyhow::Error::msg)?,
    )?;
    if let Some(path) = &args.record {
        let format = Format::from_path(path)?;
        let rows: Vec<Row> = seen.iter().map(|s| s.row).collect();
        write_recording(path, format, &rows, &Topics::default())?;
        say!("recorded {} rows to {}", rows.len(), path.display());
    }
    say!(
        "{} rows published, {} predictions received",
        seen.len(),
        answered
    );
    if let Some((t, c)) = &cal.calibrated {
        let get = |name: &str| c.unknowns.iter().find(|u| u.name == name);
        let e = get("excitation").map_or(String::new(), |u| {
            format!(
                ": excitation {:.3} (90 % {:.3}–{:.3}; true {:.3})",
                u.q50, u.q05, u.q95, truth.excitation
            )
        });
        say!(
            "calibrated at {t:.2} s on {} samples (calibration {}, misfit {:.2}){e}",
            c.samples,
            c.calibration_id,
            c.misfit
        );
        say!("calibration file: {}", cal_file.display());
    } else if commission {
        say!("not calibrated: {}", cal.message);
    }
    let before = fault.map_or(raised.len(), |f| {
        raised.iter().filter(|&&t| t < f.time).count()
    });
    say!(
        "alarms raised: {} ({} before the fault)",
        raised.len(),
        before
    );
    if let Some(f) = fault {
        say!("fault injected at {:.2} s", f.time);
        match raised.iter().find(|&&t| t >= f.time) {
            Some(t) => {
                let k = transitions
                    .iter()
                    .find(|x| x.1 && time_of(x.0) == *t)
                    .map(|x| x.0)
                    .unwrap_or(0);
                say!(
                    "fault detected at {t:.2} s ({:.2} s later, at {:.0} r/min)",
                    t - f.time,
                    units::to_rpm(seen[k].row.speed)
                );
            }
            None => say!("fault not detected"),
        }
    }
    let early: Vec<(f64, &Alert)> = alerts.iter().map(|(k, a)| (time_of(*k), a)).collect();
    say!("early warnings raised: {}", early.len());
    for (t, a) in &early {
        let onset = t - 1e-9 * (a.raised_at.as_nanos() - a.onset.as_nanos()) as f64;
        let dir = if a.state == Alert::STATE_UP {
            "up"
        } else {
            "down"
        };
        let vs_fault = fault.map_or(String::new(), |f| {
            format!(", {:.2} s after the fault", t - f.time)
        });
        say!(
            "  early warning at {t:.2} s{vs_fault}: the measurements moved {dir} by {:+.1} % since {onset:.2} s",
            100.0 * a.change
        );
    }
    say!("diagnoses received: {}", diagnoses.len());
    // The last of each channel, in the order their first diagnoses came.
    let mut channels: Vec<&str> = Vec::new();
    for (_, d) in &diagnoses {
        if !channels.contains(&d.channel.as_str()) {
            channels.push(&d.channel);
        }
    }
    for channel in channels {
        let Some((t, d)) = diagnoses.iter().rev().find(|(_, d)| d.channel == channel) else {
            continue;
        };
        let vs_fault = fault.map_or(String::new(), |f| {
            format!(", {:.2} s after the fault", t - f.time)
        });
        let of = if channel.is_empty() {
            String::new()
        } else {
            format!(" of channel {channel}")
        };
        say!(
            "  last diagnosis{of} at {t:.2} s{vs_fault}, on {} measurements since the onset at {:.0}–{:.0} r/min: {}",
            d.samples,
            units::to_rpm(d.speed_min),
            units::to_rpm(d.speed_max),
            d.summary
        );
    }
    if let Some(f) = &raw_feed {
        f.summary(fault.map(|f| f.time));
    }
    let mut facts = vec![
        ("rows published".to_string(), seen.len().to_string()),
        ("predictions received".to_string(), answered.to_string()),
    ];
    if let Some((t, c)) = &cal.calibrated {
        facts.push(("calibrated at [s]".into(), format!("{t:.2}")));
        facts.push(("calibration id".into(), c.calibration_id.to_string()));
        facts.push(("calibration misfit [-]".into(), format!("{:.2}", c.misfit)));
    }
    facts.push(("alarms raised".into(), raised.len().to_string()));
    facts.push(("alarms raised before the fault".into(), before.to_string()));
    if let Some(f) = fault {
        facts.push(("fault injected at [s]".into(), format!("{:.2}", f.time)));
        let found = raised.iter().find(|&&t| t >= f.time);
        facts.push((
            "fault detected at [s]".into(),
            found.map_or("not detected".into(), |t| format!("{t:.2}")),
        ));
        let warned = early.iter().find(|x| x.0 >= f.time);
        facts.push((
            "fault warned of at [s]".into(),
            warned.map_or("not warned of".into(), |x| format!("{:.2}", x.0)),
        ));
    }
    let html = write_file(&dir, "report.html", &demo_report(&plot, facts).to_html())?;
    say!("plot: {}", svg.display());
    say!("report: {}", html.display());
    Ok(())
}

/// The interactive report of the demo: both panels and the summary beside the first.
fn demo_report(plot: &ReplayPlot, facts: Vec<(String, String)>) -> Report {
    let mut figs = replay_figures(plot).into_iter();
    let mut r = Report::new(&plot.title);
    if let Some(f) = figs.next() {
        r.push(Section::Row(vec![
            Section::Figure(f),
            Section::Table(Table::key_values("Summary", facts)),
        ]));
    }
    for f in figs {
        r.figure(f);
    }
    r
}
