//! `gearbox_monitor run --fleet FLEET.yaml [--ros-args …]`: a container of gearboxes
//! (`src/host/container.rs`, docs/fleet.md). Reads the fleet file (`src/config/fleet.rs`),
//! makes the loader that turns a fleet entry or a `ros2 component load` into a gearbox (its
//! configuration read, its model's builder taken from the shelf — shared by fingerprint, kept in
//! the surrogate cache: `src/cli/surrogate_cache.rs`), and runs the container until SIGINT,
//! SIGTERM or SIGHUP.
//!
//! The container's own `--ros-args` name the container (`-r __node:=`, `-r __ns:=`) and set
//! the log (`--log-level`, `--disable-rosout-logs`, `--disable-stdout-logs`) and the enclave for
//! every gearbox; a gearbox's name, namespace, parameters and remaps are its own (its fleet
//! entry, or the load's).

use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

use anyhow::Context;

use super::common::{calibration_path, load_config};
use super::out::tell;
use super::surrogate_cache::Shelf;
use crate::config::fleet::Fleet;
use crate::host::container::{run_container, ContainerLaunch, GearboxSpec, Loaded, Loader};
use crate::node::launch::{check_names, launch};
use crate::ros_args::{parse_ros_args, LogSettings, NameResolver, RosArgs, RosEnv};

/// How many gearboxes of the fleet file are loaded at once [-].
const PARALLEL_LOADS: usize = 4;

/// Runs the container of `fleet_path` with the contents of the `--ros-args` blocks `ros_args`;
/// `cache` (from `--surrogate-cache`) wins over the file's `surrogate_cache`.
pub fn run_fleet(
    fleet_path: &Path,
    cache: Option<&Path>,
    ros_args: &[String],
) -> anyhow::Result<()> {
    let fleet = read_fleet(fleet_path)?;
    // First, while this is the only thread: every thread started from here on inherits it.
    let start_priority = super::priority::lower(fleet.start_nice);
    let restore = super::priority::Restore::new(&start_priority);
    let ros = parse_ros_args(ros_args).context("--ros-args")?;
    let env: HashMap<String, String> = std::env::vars().collect();
    super::process::install_dds_log(&ros, &env);
    let names = NameResolver::new(&fleet.name, &fleet.namespace, &ros);
    check_names(&names)?;
    let security = crate::security::SecurityRequest::from_vars(&env, ros.enclave.as_deref())?;
    crate::security::resolve(&security, cfg!(feature = "security"))?;
    let shelf = Arc::new(Shelf::new(
        cache
            .map(Path::to_path_buf)
            .or(fleet.surrogate_cache.clone()),
    ));
    let gearboxes: Vec<GearboxSpec> = fleet
        .gearboxes
        .iter()
        .map(|g| GearboxSpec {
            name: g.name.clone(),
            namespace: g.namespace.clone(),
            config: g.config.clone(),
            params: g.params.clone(),
            ..Default::default()
        })
        .collect();
    let c = ContainerLaunch {
        log: LogSettings {
            level: ros.level_of(&crate::ros_args::logger_name(&names.fqn())),
            rosout: ros.rosout_logs,
            stderr: ros.stdout_logs,
        },
        names,
        env: RosEnv::from_vars(&env)?,
        security,
        workers: fleet.workers,
        gearboxes,
        parallel_loads: PARALLEL_LOADS,
        on_ready: Some(Box::new({
            let restore = restore.clone();
            move || restore.now("every gearbox serves")
        })),
    };
    tell!(
        "gearbox_monitor: container {} loading {} gearboxes ({} worker threads)",
        c.names.fqn(),
        c.gearboxes.len(),
        c.workers
    );
    tell!("gearbox_monitor: {}", start_priority.describe());
    if let Some((from, to)) = raise_open_files() {
        tell!("gearbox_monitor: open files: soft limit raised from {from} to {to}");
    }
    let loader = loader(shelf, ros, env);
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(1)
        .enable_all()
        .build()
        .context("starting the tokio runtime")?;
    let mut stop = Box::pin(rt.block_on(async { super::process::stop_signal() })?);
    rt.spawn(async move {
        tokio::time::sleep(super::priority::AT_MOST).await;
        restore.now("its start took too long");
    });
    rt.block_on(run_container(c, loader, async {
        let sig = (&mut stop).await;
        tell!("gearbox_monitor: {sig}: stopping the container");
    }))?;
    tell!("gearbox_monitor: stopped");
    Ok(())
}

/// Raises this process's limit of open files. A gearbox's node held about 140 file descriptors
/// before RustDDS's patch 28 (a socketpair for each of its ~45 readers and status channels), so
/// that a limit of 20,000 stopped a container at ~140 gearboxes; a container of 100 now holds 21,
/// and the raise stays as a margin for readers that are polled. The soft limit goes to the hard
/// one, and both to [`OPEN_FILES`] where the process may raise the hard limit (root,
/// CAP_SYS_RESOURCE).
/// Returns (from, to) if it changed.
fn raise_open_files() -> Option<(libc::rlim_t, libc::rlim_t)> {
    let mut r = libc::rlimit {
        rlim_cur: 0,
        rlim_max: 0,
    };
    // SAFETY: getrlimit/setrlimit on this process with a valid rlimit struct.
    unsafe {
        if libc::getrlimit(libc::RLIMIT_NOFILE, &mut r) != 0 {
            return None;
        }
        let from = r.rlim_cur;
        let want = libc::rlimit {
            rlim_cur: r.rlim_max.max(OPEN_FILES),
            rlim_max: r.rlim_max.max(OPEN_FILES),
        };
        if libc::setrlimit(libc::RLIMIT_NOFILE, &want) != 0 {
            r.rlim_cur = r.rlim_max;
            if libc::setrlimit(libc::RLIMIT_NOFILE, &r) != 0 {
                return None;
            }
        }
        libc::getrlimit(libc::RLIMIT_NOFILE, &mut r);
        let to = r.rlim_cur;
        (to != from).then_some((from, to))
    }
}

/// The open files a container asks for: room for ~1,800 gearboxes [-].
const OPEN_FILES: libc::rlim_t = 262_144;

/// The fleet file at `path` (its relative paths from its folder).
pub(crate) fn read_fleet(path: &Path) -> anyhow::Result<Fleet> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read fleet file {}", path.display()))?;
    let dir = path.parent().unwrap_or(Path::new("."));
    Fleet::parse(&text, dir).with_context(|| path.display().to_string())
}

/// The fully qualified node name the container gives the gearbox of fleet entry `g`: its own
/// name and namespace, else its configuration's (as `load_gearbox` resolves them). The uplink's.
#[cfg(feature = "zenoh")]
pub(crate) fn gearbox_fqn(g: &crate::config::fleet::FleetGearbox) -> anyhow::Result<String> {
    let cfg = load_config(g.config.as_deref())?;
    let mut ros = parse_ros_args(&[]).context("--ros-args")?;
    ros.node_name = g.name.clone();
    ros.namespace = g.namespace.clone();
    Ok(NameResolver::new(&cfg.node.node_name, &cfg.node.namespace, &ros).fqn())
}

/// The loader of a container whose own arguments are `base`.
fn loader(shelf: Arc<Shelf>, base: RosArgs, env: HashMap<String, String>) -> Loader {
    Arc::new(move |spec: &GearboxSpec| {
        load_gearbox(&shelf, &base, &env, spec).map_err(|e| format!("{e:#}"))
    })
}

fn load_gearbox(
    shelf: &Shelf,
    base: &RosArgs,
    env: &HashMap<String, String>,
    spec: &GearboxSpec,
) -> anyhow::Result<Loaded> {
    let cfg = load_config(spec.config.as_deref())?;
    let mut ros = gearbox_args(base, spec)?;
    // A name ROS 2 would refuse is an error before the surrogate is looked for.
    let names = NameResolver::new(&cfg.node.node_name, &cfg.node.namespace, &ros);
    check_names(&names)?;
    let (builder, mut settings, origin) = shelf.get(&cfg)?;
    if let Some(p) = calibration_path(&cfg, spec.config.as_deref()) {
        settings.calibration.file = p.display().to_string();
    }
    ros.params = spec.params.clone();
    let l = launch(settings, &ros, &[], env)?
        .with_calibration(cfg.calibration)
        .with_tracking(cfg.tracking.clone());
    Ok(Loaded {
        launch: l,
        builder,
        note: origin.describe(),
    })
}

/// A gearbox's arguments: the container's log and enclave, its own name, namespace, remaps,
/// log level and parameters.
fn gearbox_args(base: &RosArgs, spec: &GearboxSpec) -> anyhow::Result<RosArgs> {
    let mut own: Vec<String> = Vec::new();
    for r in &spec.remaps {
        own.push("-r".into());
        own.push(r.clone());
    }
    let remapped = parse_ros_args(&own).context("remap_rules")?;
    Ok(RosArgs {
        node_name: spec.name.clone().or(remapped.node_name),
        namespace: spec.namespace.clone().or(remapped.namespace),
        remaps: remapped.remaps,
        params_files: Vec::new(),
        params: spec.params.clone(),
        log_level: spec.log_level.unwrap_or(base.log_level),
        logger_levels: if spec.log_level.is_some() {
            Vec::new()
        } else {
            base.logger_levels.clone()
        },
        rosout_logs: base.rosout_logs,
        stdout_logs: base.stdout_logs,
        enclave: base.enclave.clone(),
    })
}
