//! `gearbox_monitor run [--config F] [--ros-args ...]`: the condition-monitoring node.
//!
//! Reads the configuration (its `node:` section gives the settings, its `surrogate:` section the
//! band model), the `--params-file`s and the process environment (`ROS_DOMAIN_ID`,
//! `ROS_LOCALHOST_ONLY`, `ROS_AUTOMATIC_DISCOVERY_RANGE`), builds the rotor surrogate, and serves
//! it until Ctrl-C (SIGINT) or SIGTERM.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use anyhow::Context;
use clap::Args;

use super::bands::node_builder;
use super::common::{calibration_path, load_config};
use crate::node::launch::launch;
use crate::ros_args::parse_ros_args;
use crate::units;

/// Arguments of `run` (the `--ros-args` block is split off before clap sees the line).
#[derive(Debug, Args)]
pub struct RunArgs {
    /// Configuration file (YAML); the built-in paper system without one.
    #[arg(long)]
    pub config: Option<PathBuf>,
}

/// `~/rest` → `$HOME/rest` (a quoted `--params-file ~/p.yaml` reaches us unexpanded).
fn expand_home(p: &Path, env: &HashMap<String, String>) -> PathBuf {
    match (p.strip_prefix("~"), env.get("HOME")) {
        (Ok(rest), Some(home)) => Path::new(home).join(rest),
        _ => p.to_path_buf(),
    }
}

/// Runs the node with the contents of the `--ros-args` blocks `ros_args`.
pub fn run(args: RunArgs, ros_args: &[String]) -> anyhow::Result<()> {
    let cfg = load_config(args.config.as_deref())?;
    let ros = parse_ros_args(ros_args).context("--ros-args")?;
    let env: HashMap<String, String> = std::env::vars().collect();
    let mut files = Vec::new();
    for p in &ros.params_files {
        let path = expand_home(p, &env);
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("cannot read --params-file {}", path.display()))?;
        files.push((path.display().to_string(), text));
    }
    // Predictions name the model's monitored point and direction.
    let t0 = Instant::now();
    let (builder, mut settings) = node_builder(&cfg)?;
    // A relative calibration file in the config is relative to the config file.
    if let Some(p) = calibration_path(&cfg, args.config.as_deref()) {
        settings.calibration.file = p.display().to_string();
    }
    let l = launch(settings, &ros, &files, &env)?
        .with_calibration(cfg.calibration)
        .with_tracking(cfg.tracking.clone());
    let (lo, hi) = builder.builder.options().speed_range;
    eprintln!(
        "gearbox_monitor: node {} on domain {}{}; surrogate over {:.0}–{:.0} r/min, {} grid speeds, built in {:.2} s",
        l.names.fqn(),
        l.env.domain_id,
        if l.env.localhost_only() { ", localhost only" } else { "" },
        units::to_rpm(lo),
        units::to_rpm(hi),
        builder.builder.base_grid().len(),
        t0.elapsed().as_secs_f64()
    );
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .context("starting the tokio runtime")?;
    rt.block_on(crate::node::ros::run(l, Arc::new(builder), async {
        let mut term = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate())
            .expect("SIGTERM handler");
        tokio::select! {
            _ = tokio::signal::ctrl_c() => {}
            _ = term.recv() => {}
        }
    }))?;
    eprintln!("gearbox_monitor: stopped");
    Ok(())
}
