//! Raw sensor signals at the command line (docs/design.md §Order tracking): the simulated plant's
//! waveforms (`simulate --waveforms`, the demo) and the replay of a raw-signal recording through
//! the tracked channels (`replay` of an MCAP file with `/vibration/waveform`). Shared by
//! `simulate`, `replay` and `demo`.

use super::out::say;
use std::fmt::Write as _;
use std::path::Path;
use std::sync::Arc;

use anyhow::{bail, Context};
use clap::Args;

use super::plant::{PlantArgs, PlantDefaults};
use crate::config::tracking::ChannelExcitation;
use crate::config::Config;
use crate::node::band::{BandModel, BandModelBuilder};
use crate::node::monitor::ChannelInfo;
use crate::node::rotor::RotorNodeBuilder;
use crate::response::rotor::RotorSetup;
use crate::response::LowRankSweep;
use crate::telemetry::plant::AmplitudeTable;
use crate::telemetry::waveform_bag::RawRecording;
use crate::telemetry::waveforms::{self, PlantComponent, PlantSensor, WaveformReplay, WaveformRun};
use crate::units;

/// Speeds of each channel's sweep over the run.
const SWEEP_POINTS: usize = 201;

/// Options of the raw signals.
#[derive(Debug, Clone, Args)]
pub struct RawArgs {
    /// Sample rate of every vibration sensor [Hz].
    #[arg(long, default_value_t = 25_600.0)]
    pub sample_rate: f64,
    /// Broadband noise of each sensor: signal-to-noise ratio over the run [dB].
    #[arg(long, default_value_t = 30.0)]
    pub snr_db: f64,
    /// Growth of the mesh-order transmission error at the fault (tooth damage), as a fraction
    /// (0.6 = 60 % more) [-].
    #[arg(long, default_value_t = 0.0)]
    pub mesh_wear: f64,
    /// At the fault the 1X load turns by this angle, its magnitude unchanged (an unbalance that
    /// moved on the shaft: the amplitude alone cannot see it; the vector test can) [deg].
    #[arg(long, default_value_t = 0.0)]
    pub unbalance_turn_deg: f64,
    /// At the fault this sensor's gain steps by the factor: `SENSOR=FACTOR` (`probe_x=1.05`: a
    /// probe reading 5 % high, every order it carries; the machine unchanged) [-].
    #[arg(long, value_name = "SENSOR=FACTOR")]
    pub sensor_gain: Option<String>,
}

impl RawArgs {
    fn validate(&self) -> anyhow::Result<()> {
        if !(self.sample_rate.is_finite() && (100.0..=1e6).contains(&self.sample_rate)) {
            bail!(
                "--sample-rate {}: must be in [100, 1e6] Hz",
                self.sample_rate
            );
        }
        if !(self.snr_db.is_finite() && (-20.0..=200.0).contains(&self.snr_db)) {
            bail!("--snr-db {}: must be in [−20, 200] dB", self.snr_db);
        }
        if !(self.mesh_wear.is_finite() && (0.0..=10.0).contains(&self.mesh_wear)) {
            bail!("--mesh-wear {}: must be in [0, 10]", self.mesh_wear);
        }
        let t = self.unbalance_turn_deg;
        if !(t.is_finite() && (-180.0..=180.0).contains(&t)) {
            bail!("--unbalance-turn-deg {t}: must be in [−180, 180] deg");
        }
        self.sensor_gain()?;
        Ok(())
    }

    /// `--sensor-gain` parsed: (sensor, factor).
    fn sensor_gain(&self) -> anyhow::Result<Option<(&str, f64)>> {
        let Some(text) = &self.sensor_gain else {
            return Ok(None);
        };
        let (name, factor) = text
            .split_once('=')
            .with_context(|| format!("--sensor-gain {text:?}: expected SENSOR=FACTOR"))?;
        let g: f64 = factor.trim().parse().with_context(|| {
            format!("--sensor-gain {text:?}: the factor {factor:?} is not a number")
        })?;
        if !(g.is_finite() && g > 0.0 && g <= 10.0) {
            bail!("--sensor-gain {text:?}: the factor {g} must be in (0, 10]");
        }
        Ok(Some((name.trim(), g)))
    }
}

/// The raw-signal recording of the plant of `plant` (its true parameters and fault) on the sensors
/// and channels of its config's `tracking:` section, starting at Unix time `start` [s].
pub fn simulate_raw(
    plant: &PlantArgs,
    defaults: &PlantDefaults,
    raw: &RawArgs,
    start: f64,
) -> anyhow::Result<(Config, RawRecording, String)> {
    raw.validate()?;
    let (cfg, _, p, _) = plant.build(defaults)?;
    if cfg.tracking.channels.is_empty() {
        bail!("the configuration has no tracking.channels: nothing to simulate raw signals for");
    }
    let pc = p.config;
    let truth = p.truth;
    let (lo, hi) = (pc.profile.low * 0.99, pc.profile.high * 1.01);
    let speeds: Vec<f64> = (0..SWEEP_POINTS)
        .map(|k| lo + (hi - lo) * k as f64 / (SWEEP_POINTS - 1) as f64)
        .collect();
    let gain = raw.sensor_gain()?;
    if let Some((name, _)) = gain {
        if cfg.tracking.sensor(name).is_none() {
            bail!("--sensor-gain: no sensor {name:?} in tracking.sensors");
        }
    }
    let mut sensors: Vec<PlantSensor> = Vec::new();
    for ch in &cfg.tracking.channels {
        let c = RotorSetup::for_channel(&cfg, ch)?;
        let (node, quantity) = (c.node, c.quantity);
        let RotorSetup {
            system,
            excitation,
            monitored_dof,
            ..
        } = c.setup;
        let sweep = |load: &crate::response::Excitation| {
            LowRankSweep::new(&system, load, &speeds, &[monitored_dof])
                .with_context(|| format!("the sweep of channel {}", ch.name))
        };
        let main = sweep(&excitation)?;
        let extra = c.extra.as_ref().map(sweep).transpose()?;
        let b = system.supports.len();
        // The configured load carries the plant's true excitation; the mesh-order load grows at
        // the fault by --mesh-wear; an unbalance is as configured.
        let (level, wear) = match ch.excitation {
            ChannelExcitation::Configured | ChannelExcitation::ConfiguredWithUnbalance { .. } => {
                (truth.excitation, 1.0)
            }
            ChannelExcitation::TransmissionError { .. } => (1.0, 1.0 + raw.mesh_wear),
        };
        let loads = |f: f64| {
            let mut v = vec![(&main, f)];
            if let Some(e) = &extra {
                v.push((e, 1.0));
            }
            v
        };
        let healthy = AmplitudeTable::from_sweeps(&loads(level), 0, &truth.scales(b))?;
        let faulty_scales = match pc.fault {
            Some(f) => f.apply(&truth).scales(b),
            None => truth.scales(b),
        };
        let faulty = AmplitudeTable::from_sweeps(&loads(level * wear), 0, &faulty_scales)?;
        let sensor = cfg.tracking.sensor(&ch.sensor).expect("validated");
        let component = PlantComponent {
            order: ch.order,
            healthy,
            faulty,
            phase: 0.3 * sensors.len() as f64,
            turn: if ch.order == 1.0 {
                units::deg(raw.unbalance_turn_deg)
            } else {
                0.0
            },
        };
        match sensors.iter_mut().find(|s| s.name == sensor.name) {
            Some(s) => s.components.push(component),
            None => sensors.push(PlantSensor {
                info: crate::node::tracked::channel_info(
                    &ch.name,
                    ch.order,
                    quantity,
                    node,
                    sensor.direction,
                    cfg.tracking.tracker.reference,
                ),
                name: sensor.name.clone(),
                components: vec![component],
                gain: match gain {
                    Some((name, g)) if name == sensor.name => g,
                    _ => 1.0,
                },
            }),
        }
    }
    // Tooth damage, a turned unbalance or a sensor's gain alone (no bearing fault) sets in at
    // --fault-at too.
    let wear_time = (raw.mesh_wear > 0.0 || raw.unbalance_turn_deg != 0.0 || gain.is_some())
        .then(|| plant.fault_at.unwrap_or(defaults.fault_at) * pc.profile.duration);
    let run = WaveformRun {
        profile: pc.profile,
        sample_rate: raw.sample_rate,
        snr_db: raw.snr_db,
        fault_time: pc.fault.map(|f| f.time).or(wear_time),
        start,
        speed_rate: pc.rate,
    };
    let rec = waveforms::simulate(&run, &sensors, plant.seed).context("synthesizing waveforms")?;
    let mut about = format!(
        "{} sensors at {:.0} Hz, SNR {} dB: ",
        sensors.len(),
        raw.sample_rate,
        raw.snr_db
    );
    for s in &sensors {
        let orders: Vec<String> = s
            .components
            .iter()
            .map(|c| format!("{}X", c.order))
            .collect();
        let _ = write!(
            about,
            "{} ({}, {}) ",
            s.name,
            s.info.quantity.name(),
            orders.join(", ")
        );
    }
    if let (Some(t), Some((name, g))) = (run.fault_time, gain) {
        let _ = write!(about, "; {name}'s gain × {g} from {t:.2} s");
    }
    if let (Some(t), true) = (run.fault_time, raw.mesh_wear > 0.0) {
        let _ = write!(
            about,
            "; mesh-order transmission error +{:.0} % from {t:.2} s",
            100.0 * raw.mesh_wear
        );
    }
    Ok((cfg, rec, about))
}

/// Each tracked channel's info, band and builder, in configuration order.
pub type ChannelBands = (
    Vec<ChannelInfo>,
    Vec<Arc<dyn BandModel>>,
    Vec<Arc<crate::surrogate::RotorBandBuilder>>,
);

/// The tracked channels of `cfg` (their infos, prior bands and builders).
pub fn channel_bands(cfg: &Config) -> anyhow::Result<ChannelBands> {
    let params = cfg.node.uncertain_params();
    let mut infos = Vec::new();
    let mut models = Vec::new();
    let mut builders = Vec::new();
    for (k, (info, b)) in RotorNodeBuilder::tracked_channels(cfg)
        .context("building the tracked channels")?
        .into_iter()
        .enumerate()
    {
        let m = BandModelBuilder::build(&*b, &params, 1 + k as u64)
            .map_err(anyhow::Error::msg)
            .with_context(|| format!("the band of channel {}", info.name))?;
        infos.push(info);
        models.push(m);
        builders.push(b);
    }
    Ok((infos, models, builders))
}

/// Replays a raw-signal recording through the tracked channels of `cfg`; writes `tracked.csv`
/// into `dir` and prints a summary per channel, every kind of refusal and notice, and the
/// keyphasor's jitter. An error (after writing) when every waveform message was refused.
pub fn replay_raw(cfg: &Config, rec: &RawRecording, dir: &Path) -> anyhow::Result<WaveformReplay> {
    let bands = channel_bands(cfg)?;
    let (r, diagnosed) = track_raw(cfg, rec, &bands)?;
    let (infos, models, _) = bands;
    let names: Vec<(String, f64, &str)> = infos
        .iter()
        .map(|i| (i.name.clone(), i.order, i.quantity.unit()))
        .collect();
    let path = super::common::write_file(dir, "tracked.csv", &tracked_csv(&r))?;
    let c = r.counters;
    say!(
        "raw signals: {} waveform messages ({} refused), {} keyphasor pulses ({} refused), {} notices",
        c.waveforms,
        c.refused_waveforms,
        c.pulses,
        c.refused_pulses,
        c.notices
    );
    for line in r.refusals.lines() {
        say!("  refused: {line}");
    }
    for line in r.notices.lines() {
        say!("  notice: {line}");
    }
    if let Some(s) = &r.scatter {
        say!(
            "keyphasor: pulse intervals scatter {:.4} % rms about their local mean over the last {} (pulse jitter ≈ {:.3} µs)",
            100.0 * s.relative_rms,
            s.intervals,
            1e6 * s.jitter_rms
        );
    }
    if let Some(j) = &r.jitter {
        say!("warning: {j}");
    }
    for (i, (name, order, unit)) in names.iter().enumerate() {
        let outs: Vec<_> = r.outputs.iter().filter(|b| b.output.channel == i).collect();
        let over = outs
            .iter()
            .filter(|b| b.output.track.amplitude > b.output.prediction.alarm_threshold)
            .count();
        let raised = &r.raised[i];
        say!(
            "channel {name} ({order}X, {unit}): {} blocks, {over} above the threshold; alarm raised {}",
            outs.len(),
            if raised.is_empty() {
                "never".to_string()
            } else {
                raised.iter().map(|t| format!("at {t:.2} s")).collect::<Vec<_>>().join(", ")
            }
        );
        let alerts: Vec<String> = outs
            .iter()
            .flat_map(|b| &b.output.warnings)
            .filter_map(|w| match w {
                crate::node::early_warning::Warning::Raised(c) => Some(format!(
                    "{} {:+.1} % at {:.2} s (onset {:.2} s)",
                    c.direction.name(),
                    100.0 * c.relative,
                    c.raised_at,
                    c.onset
                )),
                _ => None,
            })
            .collect();
        if !alerts.is_empty() {
            say!("  early warning (band): {}", alerts.join("; "));
        }
        if let Some(line) = vector_summary(&r, i, &models[i]) {
            say!("  {line}");
        }
    }
    say!("wrote {}", path.display());
    let d = super::common::write_file(dir, "detections.csv", &r.detections_csv())?;
    say!("wrote {}", d.display());
    let mut channels = Vec::new();
    for (i, (name, _, _)) in names.iter().enumerate() {
        let polar = polar_plot(&r, i, name, &models[i]);
        if let Some(svg) = polar.as_ref().and_then(|p| p.svg().ok()) {
            let p = super::common::write_file(dir, &format!("polar_{name}.svg"), &svg)?;
            say!("wrote {}", p.display());
        }
        channels.push((name.clone(), polar, vector_summary(&r, i, &models[i])));
    }
    let interval = cfg.node.diagnosis.interval;
    let report = raw_report("Replay of raw signals", &channels, &diagnosed, interval);
    let p = super::common::write_file(dir, "report.html", &report.to_html())?;
    say!("wrote {}", p.display());
    if !diagnosed.is_empty() {
        super::diagnose::print_diagnoses(&diagnosed, interval, super::diagnose::Detail::Summary);
        let text = super::diagnose::diagnosis_json(&diagnosed, interval)?;
        let p = super::common::write_file(dir, "diagnosis.json", &text)?;
        say!("wrote {}", p.display());
    }
    if r.all_waveforms_refused() {
        bail!(
            "every one of the {} waveform messages was refused ({}): nothing was tracked",
            c.waveforms,
            r.refusals
                .0
                .iter()
                .filter(|(k, _)| k.starts_with("waveform:"))
                .map(|(k, v)| format!("{} × {k}", v.count))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    Ok(r)
}

/// `rec` through the tracked channels of `bands` (`channel_bands(cfg)`), quietly: the replay and
/// every diagnosis it asked for, run in order on each channel's own rotor.
pub fn track_raw(
    cfg: &Config,
    rec: &RawRecording,
    bands: &ChannelBands,
) -> anyhow::Result<(WaveformReplay, Vec<crate::node::diagnosis::Diagnosed>)> {
    let (infos, models, builders) = bands;
    let r = waveforms::replay(rec, &cfg.tracking, infos.clone(), models, &cfg.node)
        .context("the order tracker")?;
    let diagnosed = tracked_diagnoses(&r, builders);
    Ok((r, diagnosed))
}

/// The vector test's line of channel `i`: its baseline and what it raised; None without a phase.
fn vector_summary(r: &WaveformReplay, i: usize, model: &Arc<dyn BandModel>) -> Option<String> {
    let test = r.vectors.get(i)?.as_ref()?;
    let Some(b) = test.baseline() else {
        let phased = r
            .outputs
            .iter()
            .filter(|o| o.output.channel == i && o.output.track.has_phase)
            .count();
        return (phased > 0).then(|| {
            format!("vector test: still learning its baseline after {phased} blocks with a phase")
        });
    };
    let shape = model.vector_shape()?;
    let [lo, hi, centre, half] = test.acceptance_region(shape, test.config().coverage_z())?;
    let quantity = r
        .outputs
        .iter()
        .find(|o| o.output.channel == i)
        .and_then(|o| crate::sample::Quantity::from_code(o.output.track.quantity))?;
    let (f, unit) = quantity.display();
    let mut line = format!(
        "vector test: baseline {:.4} {unit} ∠ {:.2}° at {:.0} r/min (learned on {} blocks; noise {:.3} %, {:.3}°), \
         acceptance {:.4}–{:.4} {unit}, {:.2}° ± {:.2}°",
        f * (lo * hi).sqrt(),
        units::to_deg(centre),
        units::to_rpm(b.reference_speed),
        b.samples,
        100.0 * b.noise[0],
        units::to_deg(b.noise[1]),
        f * lo,
        f * hi,
        units::to_deg(centre),
        units::to_deg(half)
    );
    let raised: Vec<String> = r
        .outputs
        .iter()
        .filter(|o| o.output.channel == i)
        .flat_map(|o| &o.output.vector)
        .filter_map(|e| match e {
            crate::detection::VectorEvent::Raised(c) => Some(format!(
                "{} {} at {:.2} s (onset {:.2} s)",
                c.component.direction_name(c.direction),
                match c.component {
                    crate::detection::Component::Amplitude => format!("{:+.2} %", 100.0 * c.size),
                    crate::detection::Component::Phase => format!("{:+.2}°", units::to_deg(c.size)),
                },
                c.raised_at,
                c.onset
            )),
            _ => None,
        })
        .collect();
    let _ = write!(
        line,
        "; raised {}",
        if raised.is_empty() {
            "nothing".to_string()
        } else {
            raised.join(", ")
        }
    );
    Some(line)
}

/// Every diagnosis the tracked channels asked for during the replay (the band's test's, the
/// vector test's on `<channel>/vector`, and those across channels), run in order on each
/// channel's own rotor: the node's logic and schedule, offline.
fn tracked_diagnoses(
    r: &WaveformReplay,
    builders: &[Arc<crate::surrogate::RotorBandBuilder>],
) -> Vec<crate::node::diagnosis::Diagnosed> {
    r.outputs
        .iter()
        .flat_map(|b| {
            b.output.diagnoses.iter().map(move |q| {
                let on: Vec<&dyn BandModelBuilder> = q
                    .runs_on(b.output.channel)
                    .into_iter()
                    .map(|i| &*builders[i] as &dyn BandModelBuilder)
                    .collect();
                crate::node::diagnosis::run_request(&on, q)
            })
        })
        .collect()
}

/// The polar plot of channel `i` (its compensated vectors and acceptance region); None without a
/// learned baseline.
fn polar_plot(
    r: &WaveformReplay,
    i: usize,
    name: &str,
    model: &Arc<dyn BandModel>,
) -> Option<crate::plot::polar::PolarPlot> {
    let test = r.vectors.get(i)?.as_ref()?;
    let b = test.baseline()?;
    let shape = model.vector_shape()?;
    let region = test.acceptance_region(shape, test.config().coverage_z())?;
    // The blocks the test judged, carried to its reference speed.
    let points = r
        .outputs
        .iter()
        .filter(|o| o.output.channel == i && o.output.vector_residual.is_some())
        .filter_map(|o| {
            let t = &o.output.track;
            test.compensated(shape, t.shaft_speed, t.amplitude, t.phase)
                .map(|(a, p)| (o.available, a, p))
        })
        .collect();
    let alerts = r
        .outputs
        .iter()
        .filter(|o| o.output.channel == i)
        .flat_map(|o| &o.output.vector)
        .filter_map(|e| match e {
            crate::detection::VectorEvent::Raised(c) => Some(c.raised_at),
            _ => None,
        })
        .collect();
    let unit = r
        .outputs
        .iter()
        .find(|o| o.output.channel == i)
        .and_then(|o| crate::sample::Quantity::from_code(o.output.track.quantity))?;
    crate::plot::polar::PolarPlot {
        title: format!(
            "channel {name}: the vector at {:.0} r/min and its acceptance region",
            units::to_rpm(b.reference_speed)
        ),
        quantity: unit,
        points,
        region,
        alerts,
    }
    .into()
}

/// `report.html` of a raw replay: per channel its polar plot beside what the vector test learned
/// and raised, then every diagnosis.
fn raw_report(
    title: &str,
    channels: &[(
        String,
        Option<crate::plot::polar::PolarPlot>,
        Option<String>,
    )],
    diagnosed: &[crate::node::diagnosis::Diagnosed],
    interval: f64,
) -> crate::report::Report {
    use crate::report::{Report, Section, Table};
    let mut rep = Report::new(title);
    for (name, polar, summary) in channels {
        rep.push(Section::Heading(format!("Channel {name}")));
        let text = Section::Paragraph(summary.clone().unwrap_or_else(|| {
            "no vector test: no phase (the speed reference) or no learned baseline".into()
        }));
        match polar {
            Some(p) => rep.push(Section::Row(vec![
                Section::Figure(crate::report::polar::polar_figure(p)),
                text,
            ])),
            None => rep.push(text),
        };
    }
    let rows: Vec<Vec<String>> = diagnosed
        .iter()
        .map(|d| match &d.result {
            Ok(x) => vec![
                d.channel.clone(),
                format!("{:.2}", x.time),
                format!("{:.2}", x.onset),
                x.samples.to_string(),
                x.summary(interval),
            ],
            Err(e) => vec![
                d.channel.clone(),
                "-".into(),
                "-".into(),
                "-".into(),
                e.clone(),
            ],
        })
        .collect();
    if !rows.is_empty() {
        rep.table(Table::new(
            "Diagnoses",
            &[
                "channel",
                "time [s]",
                "onset [s]",
                "blocks",
                "most probable cause; the set",
            ],
            rows,
        ));
    }
    rep
}

/// `tracked.csv`: one row per block and channel; times in seconds since the recording's first log
/// time — the block's start, centre (what the estimate describes) and end in the waveform's
/// clock, and the log time of the message after which the block came out.
fn tracked_csv(r: &WaveformReplay) -> String {
    let mut csv = String::from(
        "block_start_s,block_centre_s,block_end_s,available_s,channel,order,quantity,shaft_speed_rpm,amplitude,phase_rad,mean,lower,upper,alarm_threshold\n",
    );
    for b in &r.outputs {
        let (o, p) = (&b.output, &b.output.prediction);
        let _ = writeln!(
            csv,
            "{:.6},{:.6},{:.6},{:.6},{},{},{},{:.3},{:.6e},{:.5},{:.6e},{:.6e},{:.6e},{:.6e}",
            b.start,
            b.centre,
            b.end,
            b.available,
            o.track.channel,
            o.track.order,
            crate::sample::Quantity::from_code(o.track.quantity).map_or("?", |q| q.name()),
            units::to_rpm(o.track.shaft_speed),
            o.track.amplitude,
            o.track.phase,
            p.mean,
            p.lower,
            p.upper,
            p.alarm_threshold
        );
    }
    csv
}
