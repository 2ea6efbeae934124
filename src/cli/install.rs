//! `gearbox_monitor install --prefix DIR`: the node as an ament package, without a ROS build tool.
//!
//! Lays out under DIR what `ros2 run gearbox_monitor gearbox_monitor_node` and `ros2 launch
//! gearbox_monitor gearbox_monitor.launch.py` look for once DIR is on `AMENT_PREFIX_PATH`:
//!
//! | path under DIR | what |
//! | --- | --- |
//! | `lib/gearbox_monitor/gearbox_monitor` | a copy of this binary |
//! | `lib/gearbox_monitor/gearbox_monitor_node` | `/bin/sh` wrapper adding the `run` subcommand |
//! | `share/gearbox_monitor/package.xml` | the package manifest (repository root's) |
//! | `share/gearbox_monitor/launch/gearbox_monitor.launch.py` | the launch_ros file |
//! | `share/gearbox_monitor/config/*.yaml` | the configurations of `config/` |
//! | `share/ament_index/resource_index/packages/gearbox_monitor` | the ament index marker (empty) |
//!
//! `ros2 run` and launch_ros start an executable with the app arguments (`--config F`) followed
//! by `--ros-args …`; the wrapper puts `run` in front, which is what the binary expects.
//! Everything but the binary is embedded at build time, so a released binary installs without the
//! source tree. Each file is written under a temporary name beside its target and renamed over
//! it: an install over a running one replaces files whole (a running node keeps its old binary).

use std::fs;
use std::io::Write;
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::Args;

use super::out::say;

/// The ament package name (package.xml's `<name>`).
pub const PACKAGE: &str = "gearbox_monitor";

/// The executable `ros2 run` and launch_ros start.
pub const NODE_EXECUTABLE: &str = "gearbox_monitor_node";

const PACKAGE_XML: &str = include_str!("../../package.xml");
const LAUNCH_FILE: &str = "gearbox_monitor.launch.py";
const LAUNCH: &str = include_str!("../../launch/gearbox_monitor.launch.py");
/// The files of `config/` (tests/it/install.rs checks that none is missing from this list).
const CONFIGS: &[(&str, &str)] = &[("default.yaml", include_str!("../../config/default.yaml"))];

/// The `ros2 run` entry point: the binary beside it with the `run` subcommand.
const WRAPPER: &str = r#"#!/bin/sh
# gearbox_monitor_node: the entry point of `ros2 run gearbox_monitor gearbox_monitor_node` and of
# launch_ros, which pass the app arguments (--config F) and --ros-args ...; the binary beside this
# script takes them after its `run` subcommand. Written by `gearbox_monitor install`.
exec "$(dirname "$0")/gearbox_monitor" run "$@"
"#;

/// Arguments of `install`.
#[derive(Debug, Args)]
pub struct InstallArgs {
    /// The install prefix: put it on AMENT_PREFIX_PATH (created if missing; an existing
    /// install of the package there is replaced).
    #[arg(long)]
    pub prefix: PathBuf,
}

/// One file of the layout: its path under the prefix, its contents, its mode.
struct Entry {
    path: PathBuf,
    contents: Contents,
    mode: u32,
}

enum Contents {
    Text(&'static str),
    /// A copy of the file at this path (the running binary).
    Copy(PathBuf),
}

/// The layout under a prefix, binary first (a wrapper never points at a missing binary).
fn layout(exe: &Path) -> Vec<Entry> {
    let lib = Path::new("lib").join(PACKAGE);
    let share = Path::new("share").join(PACKAGE);
    let text = |path: PathBuf, s: &'static str| Entry {
        path,
        contents: Contents::Text(s),
        mode: 0o644,
    };
    let mut v = vec![
        Entry {
            path: lib.join(PACKAGE),
            contents: Contents::Copy(exe.to_path_buf()),
            mode: 0o755,
        },
        Entry {
            mode: 0o755,
            ..text(lib.join(NODE_EXECUTABLE), WRAPPER)
        },
        text(share.join("package.xml"), PACKAGE_XML),
        text(share.join("launch").join(LAUNCH_FILE), LAUNCH),
    ];
    v.extend(
        CONFIGS
            .iter()
            .map(|(name, s)| text(share.join("config").join(name), s)),
    );
    // Last: the package is visible to ament only once everything it points at is in place.
    v.push(text(
        Path::new("share/ament_index/resource_index/packages").join(PACKAGE),
        "",
    ));
    v
}

/// Writes `e` under `prefix` through a temporary file in the same directory, then renames it.
fn put(prefix: &Path, e: &Entry) -> anyhow::Result<PathBuf> {
    let target = prefix.join(&e.path);
    let dir = target.parent().expect("a layout path has a parent");
    fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let name = target.file_name().expect("a layout path has a file name");
    let tmp = dir.join(format!(
        ".{}.install-{}",
        name.to_string_lossy(),
        std::process::id()
    ));
    let written = (|| -> anyhow::Result<()> {
        match &e.contents {
            Contents::Text(s) => {
                let mut f = fs::File::create(&tmp)
                    .with_context(|| format!("cannot create {}", tmp.display()))?;
                f.write_all(s.as_bytes())
                    .and_then(|()| f.sync_all())
                    .with_context(|| format!("cannot write {}", tmp.display()))?;
            }
            Contents::Copy(from) => {
                fs::copy(from, &tmp)
                    .and_then(|_| fs::File::open(&tmp)?.sync_all())
                    .with_context(|| {
                        format!("cannot copy {} to {}", from.display(), tmp.display())
                    })?;
            }
        }
        fs::set_permissions(&tmp, fs::Permissions::from_mode(e.mode))
            .with_context(|| format!("cannot set the mode of {}", tmp.display()))?;
        fs::rename(&tmp, &target)
            .with_context(|| format!("cannot rename {} to {}", tmp.display(), target.display()))?;
        Ok(())
    })();
    if written.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    written.map(|()| target)
}

/// `s` as one shell word: unchanged when it is plain, else single-quoted.
fn shell_quoted(s: &str) -> String {
    let plain = |c: char| c.is_ascii_alphanumeric() || "/._-+,@%".contains(c);
    if !s.is_empty() && s.chars().all(plain) {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', r"'\''"))
    }
}

/// Runs `install`.
pub fn run(args: &InstallArgs) -> anyhow::Result<()> {
    let exe = std::env::current_exe().context("cannot find the running binary (current_exe)")?;
    // AMENT_PREFIX_PATH is `:`-separated: such a prefix could never be found.
    let colon = |p: &Path| {
        if p.to_string_lossy().contains(':') {
            anyhow::bail!(
                "the prefix {} contains `:`, which AMENT_PREFIX_PATH cannot hold",
                p.display()
            );
        }
        Ok(())
    };
    colon(&args.prefix)?;
    fs::create_dir_all(&args.prefix)
        .with_context(|| format!("cannot create the prefix {}", args.prefix.display()))?;
    // Absolute, so that the line printed for AMENT_PREFIX_PATH works from any directory.
    let prefix = fs::canonicalize(&args.prefix)
        .with_context(|| format!("cannot resolve the prefix {}", args.prefix.display()))?;
    colon(&prefix)?;
    for e in layout(&exe) {
        let target = put(&prefix, &e)?;
        say!("installed {}", target.display());
    }
    say!();
    // (No empty entry when AMENT_PREFIX_PATH was unset: ament would read it as the cwd.)
    say!(
        "export AMENT_PREFIX_PATH={}${{AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}}",
        shell_quoted(&prefix.display().to_string())
    );
    say!("ros2 run {PACKAGE} {NODE_EXECUTABLE} --ros-args -r __ns:=/plant");
    say!("ros2 launch {PACKAGE} {LAUNCH_FILE} config:=plant.yaml namespace:=/plant");
    Ok(())
}
