//! `gearbox_monitor campbell`: Campbell diagram, critical speeds and the comparison with the paper.

use super::out::{say, say_inline};
use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::Context;
use clap::Args;

use super::args::SpeedRangeRpm;
use super::common::load_config;
use crate::model::campbell::{campbell, Campbell, CampbellOptions, CriticalSpeed};
use crate::model::modal::ModeKind;
use crate::model::Rotor;
use crate::plot::campbell::campbell_svg;
use crate::report::campbell::campbell_figure;
use crate::report::{Report, Table};
use crate::units;

/// The paper's critical speeds (Fig. 7) without the unexplained 525 r/min [r/min].
pub const PAPER_CRITICAL_SPEEDS_RPM: [f64; 6] = [5709.0, 5929.0, 7603.0, 9217.0, 11619.0, 12135.0];

/// Arguments of `campbell`.
#[derive(Debug, Args)]
pub struct CampbellArgs {
    /// Configuration file (YAML); the built-in default (the paper's system) if omitted.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Pinion speed sweep START:STOP:COUNT [r/min].
    #[arg(long, default_value = "500:15000:50")]
    pub speed_range: SpeedRangeRpm,
    /// Excitation orders (multiples of pinion speed), comma separated; the mesh order is z_p = 46.
    #[arg(long, value_delimiter = ',', default_value = "1")]
    pub orders: Vec<f64>,
    /// Number of tracked modes.
    #[arg(long, default_value_t = 12)]
    pub modes: usize,
    /// Output directory (created): campbell.csv, critical_speeds.csv, campbell.svg, report.html.
    #[arg(long)]
    pub out: PathBuf,
}

/// Runs the subcommand.
pub fn run(args: &CampbellArgs) -> anyhow::Result<()> {
    for &o in &args.orders {
        anyhow::ensure!(
            o.is_finite() && o > 0.0,
            "--orders: order {o} must be finite and > 0"
        );
    }
    anyhow::ensure!(args.modes > 0, "--modes: must be ≥ 1, got 0");
    let cfg = load_config(args.config.as_deref())?;
    let rotor = Rotor::from_config(&cfg.model)?;
    let speeds = args.speed_range.speeds_rad_s();
    let opts = CampbellOptions {
        tracked_modes: args.modes,
        ..CampbellOptions::default()
    };
    let diagram = campbell(&rotor, &speeds, &opts)?;
    let criticals = diagram.critical_speeds(&args.orders);

    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let write = |name: &str, text: String| -> anyhow::Result<()> {
        let p = args.out.join(name);
        std::fs::write(&p, text).with_context(|| format!("writing {}", p.display()))
    };
    write("campbell.csv", campbell_csv(&diagram))?;
    write("critical_speeds.csv", criticals_csv(&criticals))?;
    write(
        "campbell.svg",
        campbell_svg(&diagram, &args.orders, &criticals)?,
    )?;
    write(
        "report.html",
        campbell_report(&diagram, &args.orders, &criticals).to_html(),
    )?;

    say!(
        "model: {} DOF ({} nodes), {} mesh(es), {} bearings; {} speeds {}–{} r/min",
        rotor.ndof,
        rotor.nodes.len(),
        rotor.meshes.len(),
        rotor.bearings.len(),
        speeds.len(),
        args.speed_range.start,
        args.speed_range.stop
    );
    say_inline!("{}", critical_table(&criticals));
    say!(
        "wrote campbell.csv, critical_speeds.csv, campbell.svg, report.html to {}",
        args.out.display()
    );
    Ok(())
}

/// Long-format Campbell table: one row per (speed, mode).
pub fn campbell_csv(c: &Campbell) -> String {
    let mut s = String::from(
        "speed_rpm,mode,frequency_hz,damping_ratio,log_decrement,whirl,kind,lateral_share,torsional_share,axial_share\n",
    );
    for (k, &speed) in c.speeds.iter().enumerate() {
        for (m, curve) in c.curves.iter().enumerate() {
            let (w, z) = (curve.frequency[k], curve.damping_ratio[k]);
            let logdec = 2.0 * std::f64::consts::PI * z / (1.0 - z * z).sqrt();
            let sh = curve.shares[k];
            let _ = writeln!(
                s,
                "{:.3},{m},{:.6},{:.6},{:.6},{},{},{:.4},{:.4},{:.4}",
                units::to_rpm(speed),
                units::to_hz(w),
                z,
                logdec,
                curve.whirl[k],
                kind_name(curve.kind(k)),
                sh.lateral,
                sh.torsional,
                sh.axial
            );
        }
    }
    s
}

/// `lateral`, `torsional`, `axial`, or `none` where a curve found no mode.
fn kind_name(k: Option<ModeKind>) -> String {
    k.map_or_else(|| "none".into(), |k| k.to_string())
}

/// Critical speeds table.
pub fn criticals_csv(cs: &[CriticalSpeed]) -> String {
    let mut s = String::from("order,mode,speed_rpm,frequency_hz,damping_ratio,whirl,kind\n");
    for c in cs {
        let _ = writeln!(
            s,
            "{},{},{:.3},{:.6},{:.6},{},{}",
            c.order,
            c.mode,
            units::to_rpm(c.speed),
            units::to_hz(c.frequency),
            c.damping_ratio,
            c.whirl,
            kind_name(c.kind)
        );
    }
    s
}

/// The cells of each critical speed, per order in order of speed: number within its order, speed
/// [r/min], frequency [Hz], ζ, whirl, kind, and for order 1 the paper's value [r/min] paired in
/// increasing order, with the difference [%].
pub fn critical_rows(cs: &[CriticalSpeed]) -> Vec<(f64, [String; 8])> {
    let mut orders: Vec<f64> = cs.iter().map(|c| c.order).collect();
    orders.dedup();
    let mut rows = Vec::new();
    for order in orders {
        for (i, c) in cs.iter().filter(|c| c.order == order).enumerate() {
            let n = units::to_rpm(c.speed);
            let paper = if order == 1.0 {
                PAPER_CRITICAL_SPEEDS_RPM.get(i)
            } else {
                None
            };
            let (p, d) = match paper {
                Some(&p) => (format!("{p:.0}"), format!("{:+.1} %", 100.0 * (n - p) / p)),
                None => (String::new(), String::new()),
            };
            rows.push((
                order,
                [
                    format!("{}", i + 1),
                    format!("{n:.0}"),
                    format!("{:.2}", units::to_hz(c.frequency)),
                    format!("{:.3}", c.damping_ratio),
                    c.whirl.to_string(),
                    kind_name(c.kind),
                    p,
                    d,
                ],
            ));
        }
    }
    rows
}

/// What the paper's list has that ours leaves out.
const PAPER_NOTE: &str =
    "(paper's 525 r/min = 8.75 Hz is not a lateral mode of these masses and bearings; left out)";

/// The critical speeds per order; for order 1 beside the paper's values, paired in increasing order.
pub fn critical_table(cs: &[CriticalSpeed]) -> String {
    let mut s = String::new();
    if cs.is_empty() {
        s.push_str("no critical speeds in the range\n");
    }
    let mut last = None;
    for (order, r) in critical_rows(cs) {
        if last != Some(order) {
            last = Some(order);
            let _ = writeln!(s, "\ncritical speeds, order {order}:");
            let _ = writeln!(
                s,
                "{:>3} {:>11} {:>10} {:>7} {:>9} {:>10}  {:>11} {:>9}",
                "#", "n [r/min]", "f [Hz]", "zeta", "whirl", "kind", "paper", "diff"
            );
        }
        let _ = writeln!(
            s,
            "{:>3} {:>11} {:>10} {:>7} {:>9} {:>10}  {:>11} {:>9}",
            r[0], r[1], r[2], r[3], r[4], r[5], r[6], r[7]
        );
    }
    s.push_str(PAPER_NOTE);
    s.push('\n');
    s
}

/// The interactive report: the diagram and the critical-speed table.
fn campbell_report(c: &Campbell, orders: &[f64], cs: &[CriticalSpeed]) -> Report {
    let rows = critical_rows(cs)
        .into_iter()
        .map(|(order, r)| {
            std::iter::once(format!("{order}"))
                .chain(r.into_iter().map(|c| c.trim_end_matches(" %").to_string()))
                .collect()
        })
        .collect();
    let table = Table::new(
        "Critical speeds (order 1 beside the paper's, Fig. 7)",
        &[
            "order [-]",
            "#",
            "n [r/min]",
            "f [Hz]",
            "ζ [-]",
            "whirl",
            "kind",
            "paper [r/min]",
            "diff [%]",
        ],
        rows,
    );
    let mut r = Report::new("gearbox_monitor campbell");
    r.paragraph(&format!(
        "{} tracked modes over {} speeds; excitation orders {}.",
        c.curves.len(),
        c.speeds.len(),
        orders
            .iter()
            .map(|o| o.to_string())
            .collect::<Vec<_>>()
            .join(", ")
    ))
    .figure(campbell_figure(c, orders, cs))
    .table(table)
    .paragraph(PAPER_NOTE);
    r
}
