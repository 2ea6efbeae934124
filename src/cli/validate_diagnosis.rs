//! `gearbox_monitor validate-diagnosis [--plants 10] --out DIR`: does the diagnosis name the cause?
//! Seeded plants of the built-in (or configured) model, calibrated, then a fault of every cause at
//! twice its detection limit, on the paper's range and on a wide run-up (crate::validation::
//! diagnosis): a confusion matrix of the most probable cause, how often the reported set holds the
//! truth, and how often a sensor fault was taken for a machine fault. Writes
//! `diagnosis_validation.json` and prints a summary.

use super::out::say;
use std::path::PathBuf;
use std::time::Instant;

use clap::Args;
use serde_json::json;

use super::common::{load_config, output_dir, write_file};
use crate::validation::diagnosis::{confusion, Cause, ConfusionReport};
use crate::validation::{paper_profile, wide_profile, Bench};

/// Arguments of `validate-diagnosis`.
#[derive(Debug, Args)]
pub struct ValidateDiagnosisArgs {
    /// Configuration file (YAML) of the node's model; the built-in paper system without one.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Plants per profile (each gets every cause).
    #[arg(long, default_value_t = 10)]
    pub plants: usize,
    /// Seed of the plants.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output folder.
    #[arg(long, default_value = "out/validate-diagnosis")]
    pub out: PathBuf,
}

fn print_report(name: &str, r: &ConfusionReport, seconds: f64) {
    say!(
        "{name} ({:.0}–{:.0} r/min, {} cases, {} diagnosed, {seconds:.1} s): most probable cause right in {:.0} % (right or tied with the truth: {:.0} %), the set holds the truth in {:.0} %, sensor faults taken for machine faults: {}",
        r.profile.low_rpm,
        r.profile.high_rpm,
        r.run,
        r.diagnosed,
        100.0 * r.top_accuracy,
        100.0 * r.top_or_tied,
        100.0 * r.set_coverage,
        r.sensor_as_machine
    );
    for (truth, row) in &r.matrix {
        let (d, top, set) = r.per_cause.get(truth).copied().unwrap_or_default();
        let cells: Vec<String> = row.iter().map(|(k, n)| format!("{k} {n}")).collect();
        say!(
            "  {truth:<15} diagnosed {d}, top right {top}, in the set {set}; most probable: {}",
            cells.join(", ")
        );
    }
}

/// Runs `validate-diagnosis`.
pub fn run(args: &ValidateDiagnosisArgs) -> anyhow::Result<()> {
    let cfg = load_config(args.config.as_deref())?;
    let dir = output_dir(&args.out)?;
    let (rate, noise) = (25.0, 0.02);
    let (paper, wide) = (paper_profile(40.0), wide_profile(40.0));
    let causes: Vec<(Cause, f64)> = Cause::ALL.iter().map(|&c| (c, c.default_level())).collect();
    let mut out = serde_json::Map::new();
    for (name, profile) in [("paper range", paper), ("wide run-up", wide)] {
        let t = Instant::now();
        let bench = Bench::new(&cfg, &cfg, None, profile.low * 0.98, profile.high * 1.02)?;
        let r = confusion(
            &bench,
            profile,
            &causes,
            args.plants,
            rate,
            noise,
            args.seed,
        )?;
        print_report(name, &r, t.elapsed().as_secs_f64());
        out.insert(name.replace(' ', "_"), serde_json::to_value(&r)?);
    }
    let doc = json!({
        "noise": noise,
        "rate_hz": rate,
        "plants": args.plants,
        "seed": args.seed,
        "levels": causes.iter().map(|(c, l)| (c.name(), *l)).collect::<std::collections::BTreeMap<_, _>>(),
        "profiles": out,
    });
    let path = write_file(
        &dir,
        "diagnosis_validation.json",
        &(serde_json::to_string_pretty(&doc)? + "\n"),
    )?;
    say!("wrote {}", path.display());
    Ok(())
}
