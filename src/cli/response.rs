//! `gearbox_monitor response`: amplitude of one DOF against speed (paper Figs. 8–9).

use super::out::say;
use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::{bail, Context};
use clap::Args;

use super::args::{DofSpec, SpeedRangeRpm};
use super::common::{load_config, output_dir, rotor_setup, write_file};
use crate::config::response::RangeRpm;
use crate::plot::amplitude::{AmplitudeChart, Curve};
use crate::report::amplitude::amplitude_figure;
use crate::report::{Report, Table};
use crate::response::rotor::RotorSetup;
use crate::response::{LowRankSweep, Scales};
use crate::units;

/// Arguments of `response`.
#[derive(Debug, Args)]
pub struct ResponseArgs {
    /// Configuration file (YAML); the built-in paper system without one.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Speeds START:STOP:COUNT [r/min]; without it, both the paper's range and the operating range
    /// from the config are written.
    #[arg(long)]
    pub speed_range: Option<SpeedRangeRpm>,
    /// Excitation order of the transmission error (ω = order·Ω); overrides the config.
    #[arg(long, allow_hyphen_values = true)]
    pub order: Option<f64>,
    /// DOFs to report: `monitored:x` (the config's monitored point), or `NODE:DIR` with a global
    /// node index; DIR is x, y, z, tx, ty or tz. Comma-separated.
    #[arg(long, value_delimiter = ',')]
    pub dof: Vec<DofSpec>,
    /// Output folder.
    #[arg(long, default_value = "out/response")]
    pub out: PathBuf,
}

fn range_speeds(r: &RangeRpm) -> SpeedRangeRpm {
    SpeedRangeRpm {
        start: r.start,
        stop: r.stop,
        count: r.count,
    }
}

/// Runs `response`.
pub fn run(args: ResponseArgs) -> anyhow::Result<()> {
    if let Some(r) = &args.speed_range {
        r.require_running("--speed-range")
            .map_err(anyhow::Error::msg)?;
    }
    let cfg = load_config(args.config.as_deref())?;
    let RotorSetup {
        rotor,
        system: sys,
        excitation,
        ..
    } = rotor_setup(&cfg, args.order)?;
    let specs = if args.dof.is_empty() {
        vec![DofSpec {
            node: None,
            dof: cfg.response.output_direction.into(),
        }]
    } else {
        args.dof.clone()
    };
    let mut outputs = Vec::new();
    for s in &specs {
        let node = s.node.unwrap_or(rotor.monitored.node);
        if node >= rotor.nodes.len() {
            bail!(
                "--dof {node}:{}: node {node} does not exist (the model has {} nodes, 0–{})",
                s.dir(),
                rotor.nodes.len(),
                rotor.nodes.len() - 1
            );
        }
        outputs.push(rotor.dof(node, s.dof));
    }
    excitation
        .validate(&sys)
        .context("--order / response.excitation")?;
    let runs: Vec<(&str, SpeedRangeRpm)> = match args.speed_range {
        Some(r) => vec![("response", r)],
        None => vec![
            ("response", range_speeds(&cfg.response.paper_range_rpm)),
            ("operating", range_speeds(&cfg.response.operating_range_rpm)),
        ],
    };
    let dir = output_dir(&args.out)?;
    say!(
        "model: {} DOFs, {} meshes, {} bearings; load: {excitation:?}",
        rotor.ndof,
        rotor.meshes.len(),
        rotor.bearings.len()
    );
    let (mut figures, mut peaks) = (Vec::new(), Vec::new());
    for (name, range) in runs {
        let speeds = range.speeds_rad_s();
        let sweep = LowRankSweep::new(&sys, &excitation, &speeds, &outputs)
            .with_context(|| format!("{name} sweep"))?;
        let nominal = Scales::nominal(sys.supports.len());
        let mut csv = String::from("speed_rpm,frequency_hz");
        for s in &specs {
            let l = s.label(&rotor).replace(' ', "_");
            write!(csv, ",{l}_amplitude_m,{l}_phase_deg").unwrap();
        }
        csv.push('\n');
        let responses: Vec<Vec<faer::c64>> =
            sweep.points().iter().map(|p| p.solve(&nominal)).collect();
        for (p, resp) in sweep.points().iter().zip(&responses) {
            write!(
                csv,
                "{:.3},{:.4}",
                units::to_rpm(p.speed),
                units::to_hz(p.omega)
            )
            .unwrap();
            for z in resp {
                write!(csv, ",{:.6e},{:.3}", z.norm(), units::to_deg(z.arg())).unwrap();
            }
            csv.push('\n');
        }
        let x: Vec<f64> = speeds.iter().map(|&w| units::to_rpm(w)).collect();
        let chart = AmplitudeChart {
            title: format!("Forced response, {name} range"),
            x_label: "pinion speed [r/min]".into(),
            y_label: "amplitude [µm]".into(),
            curves: specs
                .iter()
                .enumerate()
                .map(|(o, s)| Curve {
                    label: s.label(&rotor),
                    x: x.clone(),
                    y: responses
                        .iter()
                        .map(|r| units::to_um(r[o].norm()))
                        .collect(),
                    dashed: false,
                })
                .collect(),
            ..Default::default()
        };
        let csv_path = write_file(&dir, &format!("{name}.csv"), &csv)?;
        let svg_path = write_file(
            &dir,
            &format!("{name}.svg"),
            &chart.to_svg(900, 560).map_err(anyhow::Error::msg)?,
        )?;
        let (imax, amax) = responses
            .iter()
            .map(|r| r[0].norm())
            .enumerate()
            .fold((0, 0.0), |acc, (i, a)| if a > acc.1 { (i, a) } else { acc });
        let peak = [
            name.to_string(),
            format!("{}", speeds.len()),
            format!("{:.0}", range.start),
            format!("{:.0}", range.stop),
            format!("{:.4}", units::to_um(amax)),
            format!("{:.1}", x[imax]),
            specs[0].label(&rotor),
        ];
        say!(
            "{}: {} speeds {}–{} r/min; peak {} µm at {} r/min ({}); wrote {} and {}",
            peak[0],
            peak[1],
            peak[2],
            peak[3],
            peak[4],
            peak[5],
            peak[6],
            csv_path.display(),
            svg_path.display()
        );
        figures.push(amplitude_figure(&chart));
        peaks.push(peak.to_vec());
    }
    let mut report = Report::new("gearbox_monitor response");
    report.table(Table::new(
        "Peak amplitude per range",
        &[
            "range",
            "speeds",
            "from [r/min]",
            "to [r/min]",
            "peak [µm]",
            "at [r/min]",
            "DOF",
        ],
        peaks,
    ));
    for f in figures {
        report.figure(f);
    }
    let html = write_file(&dir, "report.html", &report.to_html())?;
    say!("report: {}", html.display());
    Ok(())
}
