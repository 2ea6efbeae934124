//! `gearbox_monitor run [--config F] [--ros-args ...]`: the condition-monitoring node.
//!
//! Reads the configuration (its `node:` section gives the settings, its `surrogate:` section the
//! band model), the `--params-file`s and the process environment (`ROS_DOMAIN_ID`,
//! `ROS_LOCALHOST_ONLY`, `ROS_AUTOMATIC_DISCOVERY_RANGE`), checks the node name and namespace,
//! builds the rotor surrogate, and serves it until SIGINT (Ctrl-C), SIGTERM or SIGHUP (a closed
//! terminal). The signals are handled from the start: one during the surrogate build stops the
//! node cleanly too (the build runs on a worker thread and is abandoned).

use super::out::tell;
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use anyhow::Context;
use clap::Args;

use super::common::{calibration_path, load_config};
use super::surrogate_cache::cached_node_builder;
use crate::node::launch::{check_names, launch};
use crate::ros_args::{parse_ros_args, NameResolver};
use crate::units;

/// Arguments of `run` (the `--ros-args` block is split off before clap sees the line).
#[derive(Debug, Args)]
pub struct RunArgs {
    /// Configuration file (YAML); the built-in paper system without one.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// A managed (lifecycle) node: it appears Unconfigured and builds its surrogate at
    /// `configure`, publishes once `activate`d (`ros2 lifecycle set`, lifecycle_msgs services).
    #[arg(long)]
    pub managed: bool,
    /// Keep the built surrogate in DIR, keyed by the model's fingerprint, and start from it when
    /// it is there and sound (a corrupt or foreign file is refused and rebuilt).
    #[arg(long, value_name = "DIR")]
    pub surrogate_cache: Option<PathBuf>,
    /// A container of gearboxes: every gearbox of FLEET.yaml a node of its own on one DDS
    /// participant, loadable and unloadable with `ros2 component load/unload`.
    #[arg(long, value_name = "FLEET.yaml", conflicts_with_all = ["config", "managed"])]
    pub fleet: Option<PathBuf>,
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
    if let Some(fleet) = &args.fleet {
        return super::fleet::run_fleet(fleet, args.surrogate_cache.as_deref(), ros_args);
    }
    let cfg = load_config(args.config.as_deref())?;
    let ros = parse_ros_args(ros_args).context("--ros-args")?;
    let env: HashMap<String, String> = std::env::vars().collect();
    super::process::install_dds_log(&ros, &env);
    let mut files = Vec::new();
    for p in &ros.params_files {
        let path = expand_home(p, &env);
        let text = std::fs::read_to_string(&path)
            .with_context(|| format!("cannot read --params-file {}", path.display()))?;
        files.push((path.display().to_string(), text));
    }
    // A name ROS 2 would refuse is an error now, not after the surrogate build.
    check_names(&NameResolver::new(
        &cfg.node.node_name,
        &cfg.node.namespace,
        &ros,
    ))?;
    // So is DDS Security that is enforced but cannot be had (the node checks again, for callers
    // of `ros::run`).
    let security = crate::security::SecurityRequest::from_vars(&env, ros.enclave.as_deref())?;
    crate::security::resolve(&security, cfg!(feature = "security"))?;
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .context("starting the tokio runtime")?;
    // Predictions name the model's monitored point and direction.
    let t0 = Instant::now();
    // One set of handlers for the whole run: a signal between the build and the node (a test
    // that signals at the start-up line) is not lost.
    let mut stop = Box::pin(rt.block_on(async { super::process::stop_signal() })?);
    let built = rt.block_on(async {
        let (cfg, dir) = (cfg.clone(), args.surrogate_cache.clone());
        let build = tokio::task::spawn_blocking(move || cached_node_builder(&cfg, dir.as_deref()));
        tokio::select! {
            r = build => r.context("the surrogate build thread").map(Some),
            sig = &mut stop => {
                tell!("gearbox_monitor: {sig} during the surrogate build: stopped");
                Ok(None)
            }
        }
    })?;
    let Some(built) = built else {
        rt.shutdown_background();
        return Ok(());
    };
    let (builder, mut settings, origin) = built?;
    // A relative calibration file in the config is relative to the config file.
    if let Some(p) = calibration_path(&cfg, args.config.as_deref()) {
        settings.calibration.file = p.display().to_string();
    }
    let mut l = launch(settings, &ros, &files, &env)?
        .with_calibration(cfg.calibration)
        .with_tracking(cfg.tracking.clone());
    l.managed = args.managed;
    let (lo, hi) = builder.builder.options().speed_range;
    let where_ = format!(
        "node {} on domain {}{}",
        l.names.fqn(),
        l.env.domain_id,
        if l.env.localhost_only() {
            ", localhost only"
        } else {
            ""
        }
    );
    let (grid, secs) = (
        builder.builder.base_grid().len(),
        t0.elapsed().as_secs_f64(),
    );
    let (lo, hi) = (units::to_rpm(lo), units::to_rpm(hi));
    if l.managed {
        // A managed node builds its surrogate at `configure`: say what is ready now.
        tell!(
            "gearbox_monitor: managed {where_}; model over {lo:.0}–{hi:.0} r/min, {grid} grid speeds, prepared in {secs:.2} s (the surrogate is built at configure)"
        );
    } else {
        tell!(
            "gearbox_monitor: {where_}; surrogate over {lo:.0}–{hi:.0} r/min, {grid} grid speeds, {} in {secs:.2} s",
            origin.describe()
        );
    }
    rt.block_on(async {
        crate::host::plain::run(l, Arc::new(builder), async {
            let sig = (&mut stop).await;
            tell!("gearbox_monitor: {sig}: stopping");
        })
        .await
        .map_err(anyhow::Error::from)
    })?;
    tell!("gearbox_monitor: stopped");
    Ok(())
}
