//! `gearbox_monitor uq`: the paper's uncertainty study (§4, Figs. 10–16) — PCE against Monte Carlo
//! for every single-parameter and hybrid case, CSV and SVG per case, one summary JSON, the
//! interactive report.

use super::out::say;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context};
use clap::{Args, ValueEnum};
use rand::rngs::StdRng;
use rand::SeedableRng;
use serde_json::{json, Value};

use super::args::DofSpec;
use super::args::SpeedRangeRpm;
use super::common::{load_config, output_dir, rotor_setup, write_file};
use crate::plot::amplitude::{AmplitudeChart, Band, Curve};
use crate::report::amplitude::amplitude_figure;
use crate::report::{Figure, Report, Table};
use crate::response::rotor::RotorSetup;
use crate::response::LowRankSweep;
use crate::study::{
    compare, deterministic_amplitudes, paper_cases, run_monte_carlo, run_pce, Case, Comparison,
    NoiseLevels, PceSummary, Remedy, StudyOptions,
};
use crate::surrogate::UncertainParameter;
use crate::units;
use crate::uq::{BoundWarning, DegreeChoice, OutputTransform, PceOptions, SampleStats};

/// An uncertain parameter on the command line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ParamArg {
    /// Mesh stiffness k_m (ξ_km).
    MeshStiffness,
    /// Bearing stiffness, all entries of every bearing (ξ_kb).
    BearingStiffness,
    /// Bearing damping, all entries of every bearing (ξ_cb).
    BearingDamping,
}

impl From<ParamArg> for UncertainParameter {
    fn from(p: ParamArg) -> Self {
        match p {
            ParamArg::MeshStiffness => Self::MeshStiffness,
            ParamArg::BearingStiffness => Self::BearingStiffness,
            ParamArg::BearingDamping => Self::BearingDamping,
        }
    }
}

/// The fitted quantity.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FitArg {
    /// The amplitude itself (the paper's).
    Identity,
    /// 1/|X|², nearly polynomial near a resonance.
    ReciprocalSquare,
}

/// The remedy applied when the LOO error is above tolerance.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum RemedyArg {
    /// None: report the baseline fit.
    None,
    /// Degree chosen per speed by corrected LOO, up to --remedy-degree.
    HigherDegree,
    /// --remedy-oversampling × terms design points.
    Oversampling,
    /// Fit 1/|X|² with ≥ 3× oversampling, degree chosen by corrected LOO up to --remedy-degree.
    ReciprocalSquare,
}

/// Arguments of `uq`.
#[derive(Debug, Args)]
pub struct UqArgs {
    /// Configuration file (YAML); the built-in paper system without one.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Uncertain parameters, comma-separated.
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        default_value = "mesh-stiffness,bearing-stiffness,bearing-damping"
    )]
    pub params: Vec<ParamArg>,
    /// Deviation coefficients ξ, comma-separated (each parameter lies in [k(1 − ξ), k(1 + ξ)]).
    #[arg(long, value_delimiter = ',', default_value = "0.05,0.1,0.15")]
    pub xi: Vec<f64>,
    /// ξ of the parameters that do not vary in a hybrid case (paper Fig. 16).
    #[arg(long, default_value_t = 0.05)]
    pub hybrid_base: f64,
    /// Skip the hybrid cases.
    #[arg(long)]
    pub no_hybrid: bool,
    /// Speeds START:STOP:COUNT [r/min]; default: the config's paper range.
    #[arg(long)]
    pub speed_range: Option<SpeedRangeRpm>,
    /// Excitation order of the transmission error (ω = order·Ω); overrides the config.
    #[arg(long)]
    pub order: Option<f64>,
    /// DOF to report: `monitored:x` or `NODE:DIR` (see `response --dof`).
    #[arg(long)]
    pub dof: Option<DofSpec>,
    /// Total degree of the baseline expansion (the paper's: 6).
    #[arg(long, default_value_t = 6)]
    pub degree: usize,
    /// Design points of the baseline fit per term.
    #[arg(long, default_value_t = 2.0)]
    pub oversampling: f64,
    /// Fitted quantity of the baseline.
    #[arg(long, value_enum, default_value = "identity")]
    pub fit: FitArg,
    /// Remedy when the corrected LOO error exceeds --loo-tol.
    #[arg(long, value_enum, default_value = "reciprocal-square")]
    pub remedy: RemedyArg,
    /// Highest degree tried by `--remedy higher-degree` and `--remedy reciprocal-square`.
    #[arg(long, default_value_t = 12)]
    pub remedy_degree: usize,
    /// Oversampling of `--remedy oversampling`.
    #[arg(long, default_value_t = 4.0)]
    pub remedy_oversampling: f64,
    /// Corrected relative LOO error that triggers the remedy.
    #[arg(long, default_value_t = 1e-4)]
    pub loo_tol: f64,
    /// Monte Carlo samples per case.
    #[arg(long, default_value_t = 20_000)]
    pub mc: usize,
    /// Relative noise granted to Monte Carlo extremes as bounds.
    #[arg(long, default_value_t = 0.01)]
    pub bound_noise: f64,
    /// Seed of every random draw.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output folder.
    #[arg(long, default_value = "out/uq")]
    pub out: PathBuf,
}

impl UqArgs {
    fn options(&self) -> anyhow::Result<StudyOptions> {
        if self.degree == 0 {
            bail!("--degree 0: the expansion needs degree ≥ 1");
        }
        if !(self.oversampling.is_finite() && self.oversampling > 1.0) {
            bail!(
                "--oversampling {}: must be > 1 (more design points than terms)",
                self.oversampling
            );
        }
        if !(self.bound_noise.is_finite() && self.bound_noise > 0.0) {
            bail!("--bound-noise {}: must be finite and > 0", self.bound_noise);
        }
        let remedy = match self.remedy {
            RemedyArg::None => Remedy::None,
            RemedyArg::HigherDegree | RemedyArg::ReciprocalSquare if self.remedy_degree == 0 => {
                bail!("--remedy-degree 0: the remedy needs degree ≥ 1")
            }
            RemedyArg::HigherDegree if self.remedy_degree <= self.degree => bail!(
                "--remedy-degree {} must exceed --degree {}",
                self.remedy_degree,
                self.degree
            ),
            RemedyArg::HigherDegree => Remedy::HigherDegree {
                max: self.remedy_degree,
            },
            RemedyArg::Oversampling => Remedy::Oversampling {
                factor: self.remedy_oversampling,
            },
            RemedyArg::ReciprocalSquare => Remedy::ReciprocalSquare {
                max_degree: self.remedy_degree,
            },
        };
        let opts = StudyOptions {
            fit: PceOptions {
                degree: DegreeChoice::Fixed(self.degree),
                oversampling: self.oversampling,
                transform: match self.fit {
                    FitArg::Identity => OutputTransform::Identity,
                    FitArg::ReciprocalSquare => OutputTransform::ReciprocalSquare,
                },
                ..PceOptions::default()
            },
            remedy,
            loo_tolerance: self.loo_tol,
            mc_samples: self.mc,
            ..StudyOptions::default()
        };
        opts.validate().context("uq options")?;
        Ok(opts)
    }
}

/// Everything measured for one case.
struct CaseRun {
    case: Case,
    baseline: PceSummary,
    remedied: Option<PceSummary>,
    mc: SampleStats,
    pce_s: f64,
    mc_s: f64,
}

/// Runs `uq`.
pub fn run(args: UqArgs) -> anyhow::Result<()> {
    let t_all = Instant::now();
    let opts = args.options()?;
    let params: Vec<UncertainParameter> = args.params.iter().map(|&p| p.into()).collect();
    let hybrid = (!args.no_hybrid).then_some(args.hybrid_base);
    let cases = paper_cases(&params, &args.xi, hybrid).context("study cases")?;

    let cfg = load_config(args.config.as_deref())?;
    let RotorSetup {
        rotor,
        system: sys,
        excitation,
        ..
    } = rotor_setup(&cfg, args.order)?;
    let spec = args.dof.unwrap_or(DofSpec {
        node: None,
        dof: cfg.response.output_direction.into(),
    });
    let node = spec.node.unwrap_or(rotor.monitored.node);
    if node >= rotor.nodes.len() {
        bail!(
            "--dof: node {node} does not exist (the model has {} nodes, 0–{})",
            rotor.nodes.len(),
            rotor.nodes.len() - 1
        );
    }
    let dof_label = match spec.node {
        None => format!("{} {:?}", rotor.monitored.label, spec.dof).to_lowercase(),
        Some(n) => format!("node {n} {:?}", spec.dof).to_lowercase(),
    };
    let range = args.speed_range.unwrap_or(SpeedRangeRpm {
        start: cfg.response.paper_range_rpm.start,
        stop: cfg.response.paper_range_rpm.stop,
        count: cfg.response.paper_range_rpm.count,
    });
    let speeds = range.speeds_rad_s();
    let dir = output_dir(&args.out)?;

    let t0 = Instant::now();
    let sweep = LowRankSweep::new(&sys, &excitation, &speeds, &[rotor.dof(node, spec.dof)])
        .context("factorizing the sweep")?;
    let deterministic = deterministic_amplitudes(&sweep, 0)?;
    let t_sweep = t0.elapsed().as_secs_f64();
    say!(
        "uq: {} cases, {} speeds {:.0}–{:.0} r/min, {dof_label}, load {excitation:?}; sweep set up in {t_sweep:.2} s",
        cases.len(),
        speeds.len(),
        range.start,
        range.stop
    );

    let rpm: Vec<f64> = speeds.iter().map(|&w| units::to_rpm(w)).collect();
    let mut runs = Vec::new();
    let mut figures = Vec::new();
    for (i, case) in cases.iter().enumerate() {
        let mut rng_pce =
            StdRng::seed_from_u64(args.seed.wrapping_mul(1000).wrapping_add(i as u64));
        let mut rng_mc =
            StdRng::seed_from_u64(args.seed.wrapping_mul(1000).wrapping_add(500 + i as u64));
        let t = Instant::now();
        let outcome = run_pce(&sweep, 0, case, &opts, &mut rng_pce)?;
        let pce_s = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let mc = run_monte_carlo(&sweep, 0, case, &opts, &mut rng_mc)?;
        let mc_s = t.elapsed().as_secs_f64();
        let run = CaseRun {
            case: case.clone(),
            baseline: outcome.baseline,
            remedied: outcome.remedied,
            mc,
            pce_s,
            mc_s,
        };
        print_case(&run, &args);
        figures.push(write_case(&dir, &run, &rpm, &deterministic, &dof_label)?);
        runs.push(run);
    }
    figures.extend(write_family_plots(
        &dir,
        &runs,
        &rpm,
        &deterministic,
        &dof_label,
    )?);
    let total_s = t_all.elapsed().as_secs_f64();
    let summary = json!({
        "study": "uq",
        "output": dof_label,
        "excitation": format!("{excitation:?}"),
        "speed_range_rpm": { "start": range.start, "stop": range.stop, "count": range.count },
        "settings": {
            "degree": args.degree, "oversampling": args.oversampling,
            "fit": format!("{:?}", args.fit), "remedy": format!("{:?}", opts.remedy),
            "loo_tolerance": args.loo_tol, "mc_samples": args.mc, "seed": args.seed,
            "bounds": "PCE: interval (min/max of the surrogate over the box); MC: sample min/max",
        },
        "threads": rayon::current_num_threads(),
        "sweep_setup_s": t_sweep,
        "total_s": total_s,
        "cases": runs.iter().map(|r| case_json(r, &args, &rpm)).collect::<Vec<_>>(),
    });
    let p = write_file(
        &dir,
        "summary.json",
        &serde_json::to_string_pretty(&summary)?,
    )?;
    let mut report = Report::new("gearbox_monitor uq");
    report
        .paragraph(&format!(
            "{} cases, {} speeds {:.0}–{:.0} r/min, {dof_label}, load {excitation:?}; PCE bounds: \
             interval (min/max of the surrogate over the box); MC bounds: sample min/max.",
            runs.len(),
            speeds.len(),
            range.start,
            range.stop
        ))
        .table(summary_table(&runs, &args));
    for f in figures {
        report.figure(f);
    }
    let html = write_file(&dir, "report.html", &report.to_html())?;
    say!(
        "whole study: {total_s:.1} s; wrote {} and {}",
        p.display(),
        html.display()
    );
    Ok(())
}

/// One fit against Monte Carlo, as the terminal and the report show it: the worst corrected LOO
/// error, the largest relative differences of mean, std, lower and upper bound [%], and whether
/// every difference lies within the Monte Carlo noise.
fn fit_cells(s: &PceSummary, r: &CaseRun, noise: &NoiseLevels) -> ([String; 5], bool) {
    let c = compare(s, &r.mc);
    (
        [
            format!("{:.1e}", s.worst_loo().0),
            format!("{:.2}", 100.0 * c.mean.value),
            format!("{:.2}", 100.0 * c.std.value),
            format!("{:.2}", 100.0 * c.lower.value),
            format!("{:.2}", 100.0 * c.upper.value),
        ],
        c.within(noise),
    )
}

/// The report's table of every case: each fit against Monte Carlo, as printed per case.
fn summary_table(runs: &[CaseRun], args: &UqArgs) -> Table {
    let mut rows = Vec::new();
    for r in runs {
        let noise = NoiseLevels::of_monte_carlo(&r.mc, args.bound_noise);
        for (tag, s) in std::iter::once(("paper fit", &r.baseline))
            .chain(r.remedied.as_ref().map(|x| ("remedied", x)))
        {
            let (cells, within) = fit_cells(s, r, &noise);
            let mut row = vec![
                r.case.name.clone(),
                tag.to_string(),
                format!("{:.2}", r.pce_s),
                format!("{:.2}", r.mc_s),
            ];
            row.extend(cells);
            row.push(if within { "yes" } else { "no" }.to_string());
            rows.push(row);
        }
    }
    Table::new(
        "PCE against Monte Carlo: largest relative differences over the speeds",
        &[
            "case",
            "fit",
            "PCE [s]",
            "MC [s]",
            "worst corrected LOO [-]",
            "Δmean [%]",
            "Δstd [%]",
            "Δlower [%]",
            "Δupper [%]",
            "within MC noise",
        ],
        rows,
    )
}

fn comparison_json(c: &Comparison, rpm: &[f64], noise: &NoiseLevels) -> Value {
    let one = |d: crate::study::MaxRelativeDifference| json!({ "max_relative_difference": d.value, "at_rpm": rpm[d.speed_index] });
    json!({
        "mean": one(c.mean), "std": one(c.std), "lower": one(c.lower), "upper": one(c.upper),
        "within_noise": c.within(noise),
    })
}

fn fit_json(s: &PceSummary) -> Value {
    let (loo, k) = s.worst_loo();
    json!({
        "degree": format!("{:?}", s.options.degree),
        "degrees_used": [s.degrees.iter().min(), s.degrees.iter().max()],
        "oversampling": s.options.oversampling,
        "transform": format!("{:?}", s.options.transform),
        "model_evaluations": s.n_samples,
        "worst_corrected_loo": loo,
        "worst_loo_at_index": k,
    })
}

fn case_json(r: &CaseRun, args: &UqArgs, rpm: &[f64]) -> Value {
    let noise = NoiseLevels::of_monte_carlo(&r.mc, args.bound_noise);
    let base = compare(&r.baseline, &r.mc);
    let mut v = json!({
        "name": r.case.name,
        "label": r.case.label(),
        "parameters": r.case.intervals.iter()
            .map(|i| json!({ "name": i.parameter.name(), "xi": i.deviation }))
            .collect::<Vec<_>>(),
        "pce_s": r.pce_s,
        "mc_s": r.mc_s,
        "mc_samples": r.mc.n,
        "mc_noise": noise,
        "baseline": fit_json(&r.baseline),
        "baseline_vs_mc": comparison_json(&base, rpm, &noise),
        "remedy_applied": r.remedied.is_some(),
    });
    if let Some(rem) = &r.remedied {
        v["remedied"] = fit_json(rem);
        v["remedied_vs_mc"] = comparison_json(&compare(rem, &r.mc), rpm, &noise);
    }
    v
}

fn print_case(r: &CaseRun, args: &UqArgs) {
    let noise = NoiseLevels::of_monte_carlo(&r.mc, args.bound_noise);
    let line = |tag: &str, s: &PceSummary| {
        let ([loo, mean, std, lower, upper], within) = fit_cells(s, r, &noise);
        format!(
            "{tag}: LOO {loo}, Δmean {mean} %, Δstd {std} %, Δlower {lower} %, Δupper {upper} %{}",
            if within { " (within MC noise)" } else { "" }
        )
    };
    say!(
        "{:<40} PCE {:.2} s, MC {:.2} s | {}",
        r.case.name,
        r.pce_s,
        r.mc_s,
        line("paper fit", &r.baseline)
    );
    if let Some(rem) = &r.remedied {
        say!("{:<40} {}", "", line("remedied", rem));
    }
    for (tag, s) in std::iter::once(("paper fit", &r.baseline))
        .chain(r.remedied.as_ref().map(|x| ("remedied", x)))
    {
        for w in &s.fit_warnings {
            say!("{:<40} warning ({tag}): {w}", "");
        }
        if let Some(low) = s
            .bound_warnings
            .iter()
            .map(|w| match w {
                BoundWarning::NegativeLowerBound { lower, .. } => *lower,
            })
            .reduce(f64::min)
        {
            say!(
                "{:<40} warning ({tag}): the lower bound of the amplitude is below 0 at {} of {} speeds (lowest {:.3} µm): the polynomial undershoots (not clamped); fit: reciprocal_square avoids it",
                "",
                s.bound_warnings.len(),
                s.lower.len(),
                units::to_um(low)
            );
        }
    }
}

/// Writes the CSV and SVG of a case; returns its figure for the report.
fn write_case(
    dir: &Path,
    r: &CaseRun,
    rpm: &[f64],
    deterministic: &[f64],
    dof_label: &str,
) -> anyhow::Result<Figure> {
    let best = r.remedied.as_ref().unwrap_or(&r.baseline);
    let names: Vec<&str> = r
        .case
        .intervals
        .iter()
        .map(|i| i.parameter.name())
        .collect();
    let mut csv = String::from(
        "speed_rpm,deterministic_m,pce_mean_m,pce_std_m,pce_lower_m,pce_upper_m,pce_corrected_loo,pce_degree",
    );
    for n in &names {
        write!(csv, ",sobol_first_{n}").unwrap();
    }
    for n in &names {
        write!(csv, ",sobol_total_{n}").unwrap();
    }
    csv.push_str(",mc_mean_m,mc_std_m,mc_min_m,mc_max_m");
    for l in &r.mc.levels {
        write!(csv, ",mc_q{l}_m").unwrap();
    }
    if r.remedied.is_some() {
        csv.push_str(
            ",paper_fit_mean_m,paper_fit_lower_m,paper_fit_upper_m,paper_fit_corrected_loo",
        );
    }
    csv.push('\n');
    for k in 0..rpm.len() {
        write!(
            csv,
            "{:.3},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.3e},{}",
            rpm[k],
            deterministic[k],
            best.mean[k],
            best.std[k],
            best.lower[k],
            best.upper[k],
            best.loo[k],
            best.degrees[k]
        )
        .unwrap();
        for v in best.sobol_first[k].iter().chain(&best.sobol_total[k]) {
            write!(csv, ",{v:.4}").unwrap();
        }
        write!(
            csv,
            ",{:.6e},{:.6e},{:.6e},{:.6e}",
            r.mc.mean[k], r.mc.std[k], r.mc.min[k], r.mc.max[k]
        )
        .unwrap();
        for q in &r.mc.quantiles {
            write!(csv, ",{:.6e}", q[k]).unwrap();
        }
        if r.remedied.is_some() {
            let b = &r.baseline;
            write!(
                csv,
                ",{:.6e},{:.6e},{:.6e},{:.3e}",
                b.mean[k], b.lower[k], b.upper[k], b.loo[k]
            )
            .unwrap();
        }
        csv.push('\n');
    }
    write_file(dir, &format!("{}.csv", r.case.name), &csv)?;

    let um = |v: &[f64]| v.iter().map(|&a| units::to_um(a)).collect::<Vec<_>>();
    let curve = |label: &str, y: &[f64], dashed: bool| Curve {
        label: label.into(),
        x: rpm.to_vec(),
        y: um(y),
        dashed,
    };
    let mut curves = vec![
        curve("PCE mean", &best.mean, false),
        curve("MC mean", &r.mc.mean, true),
        curve("deterministic", deterministic, false),
    ];
    if r.remedied.is_some() {
        curves.push(curve("paper fit lower", &r.baseline.lower, true));
        curves.push(curve("paper fit upper", &r.baseline.upper, true));
    }
    let chart = AmplitudeChart {
        title: format!("{}, {dof_label}", r.case.label()),
        x_label: "pinion speed [r/min]".into(),
        y_label: "amplitude [µm]".into(),
        bands: vec![
            Band {
                label: "PCE interval bounds".into(),
                x: rpm.to_vec(),
                lower: um(&best.lower),
                upper: um(&best.upper),
            },
            Band {
                label: format!("MC min–max ({} samples)", r.mc.n),
                x: rpm.to_vec(),
                lower: um(&r.mc.min),
                upper: um(&r.mc.max),
            },
        ],
        curves,
    };
    write_file(
        dir,
        &format!("{}.svg", r.case.name),
        &chart.to_svg(900, 560).map_err(anyhow::Error::msg)?,
    )?;
    Ok(amplitude_figure(&chart))
}

/// One chart per family (each single parameter; each varied hybrid parameter): the PCE bands of
/// every ξ over each other, as in the paper's Figs. 10–16; returns their figures for the report.
fn write_family_plots(
    dir: &Path,
    runs: &[CaseRun],
    rpm: &[f64],
    deterministic: &[f64],
    dof_label: &str,
) -> anyhow::Result<Vec<Figure>> {
    let mut families: Vec<(String, Vec<&CaseRun>)> = Vec::new();
    for r in runs {
        let key = match r.case.family {
            crate::study::CaseFamily::Single { parameter } => parameter.name().to_string(),
            crate::study::CaseFamily::Hybrid { varied } => format!("hybrid_{}", varied.name()),
        };
        match families.iter_mut().find(|(k, _)| *k == key) {
            Some((_, v)) => v.push(r),
            None => families.push((key, vec![r])),
        }
    }
    // The hybrid case with every parameter at the base ξ belongs to each hybrid family (Fig. 16
    // a–c all start from it) but is run once, under the first family: add it to the others.
    let all_base = runs.iter().find(|r| {
        matches!(r.case.family, crate::study::CaseFamily::Hybrid { .. })
            && r.case
                .intervals
                .iter()
                .all(|i| i.deviation == r.case.intervals[0].deviation)
    });
    if let Some(base) = all_base {
        for (key, members) in families.iter_mut() {
            if key.starts_with("hybrid_") && !members.iter().any(|m| std::ptr::eq(*m, base)) {
                members.push(base);
            }
        }
    }
    let um = |v: &[f64]| v.iter().map(|&a| units::to_um(a)).collect::<Vec<_>>();
    let mut figures = Vec::new();
    for (key, members) in families {
        // Widest band first so that the narrower ones stay visible on top.
        let mut members = members;
        members.sort_by(|a, b| b.case.xi().total_cmp(&a.case.xi()));
        let chart = AmplitudeChart {
            title: format!("PCE bands, {key}, {dof_label}"),
            x_label: "pinion speed [r/min]".into(),
            y_label: "amplitude [µm]".into(),
            bands: members
                .iter()
                .map(|r| {
                    let best = r.remedied.as_ref().unwrap_or(&r.baseline);
                    // Every ξ spelled out: the shared all-base case belongs to several families.
                    let label = match r.case.family {
                        crate::study::CaseFamily::Single { .. } => r.case.label(),
                        crate::study::CaseFamily::Hybrid { .. } => r
                            .case
                            .intervals
                            .iter()
                            .map(|i| format!("{} = {:.2}", i.parameter.xi_symbol(), i.deviation))
                            .collect::<Vec<_>>()
                            .join(", "),
                    };
                    Band {
                        label,
                        x: rpm.to_vec(),
                        lower: um(&best.lower),
                        upper: um(&best.upper),
                    }
                })
                .collect(),
            curves: vec![Curve {
                label: "deterministic".into(),
                x: rpm.to_vec(),
                y: um(deterministic),
                dashed: false,
            }],
        };
        write_file(
            dir,
            &format!("bands_{key}.svg"),
            &chart.to_svg(900, 560).map_err(anyhow::Error::msg)?,
        )?;
        figures.push(amplitude_figure(&chart));
    }
    Ok(figures)
}
