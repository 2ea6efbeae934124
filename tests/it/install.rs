//! `gearbox_monitor install --prefix DIR` (issue 12): the ament install layout that `ros2 run` and
//! `ros2 launch` look for, laid out by the built binary itself. No DDS here: the wrapper is run
//! only into errors that come before the node starts (tests/it/node/ros_run.rs runs it over DDS,
//! found through ament_index_python).

use std::collections::BTreeSet;
use std::os::unix::fs::PermissionsExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub const PKG: &str = "gearbox_monitor";
const SRC: &str = env!("CARGO_MANIFEST_DIR");

/// A fresh, empty directory under the system temp dir, unique to this process and `tag`.
pub fn fresh_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gm_install_{tag}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap_or_else(|e| panic!("cannot create {}: {e}", d.display()));
    d
}

fn run_install(prefix: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gearbox_monitor"))
        .arg("install")
        .arg("--prefix")
        .arg(prefix)
        .output()
        .expect("cannot start gearbox_monitor install")
}

/// `install --prefix prefix`, which must succeed: its stdout.
pub fn install(prefix: &Path) -> String {
    let o = run_install(prefix);
    assert!(
        o.status.success(),
        "install --prefix {} failed: {}",
        prefix.display(),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).unwrap()
}

/// The executable `ros2 run gearbox_monitor gearbox_monitor_node` starts under `prefix`.
pub fn node_executable(prefix: &Path) -> PathBuf {
    prefix.join("lib").join(PKG).join("gearbox_monitor_node")
}

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{} is not installed: {e}", p.display()))
}

fn mode(p: &Path) -> u32 {
    std::fs::metadata(p)
        .unwrap_or_else(|e| panic!("{}: {e}", p.display()))
        .permissions()
        .mode()
        & 0o777
}

/// The `*.yaml` names of a directory.
fn yaml_names(dir: &Path) -> BTreeSet<String> {
    std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".yaml"))
        .collect()
}

/// Every file under `dir`, relative to it.
fn files_under(dir: &Path) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.insert(p.strip_prefix(dir).unwrap().display().to_string());
            }
        }
    }
    out
}

#[test]
fn install_lays_out_the_ament_package() {
    let prefix = fresh_dir("layout");
    let stdout = install(&prefix);
    let lib = prefix.join("lib").join(PKG);
    let share = prefix.join("share").join(PKG);

    // The binary: a byte copy of the one that ran, executable.
    let bin = lib.join(PKG);
    assert!(
        read(&bin) == read(Path::new(env!("CARGO_BIN_EXE_gearbox_monitor"))),
        "{} is not a copy of the binary",
        bin.display()
    );
    assert_eq!(mode(&bin), 0o755, "{}", bin.display());

    // The wrapper: /bin/sh, mode 755, the `run` subcommand in front of whatever it is given.
    let wrapper = node_executable(&prefix);
    let text = String::from_utf8(read(&wrapper)).unwrap();
    assert!(text.starts_with("#!/bin/sh\n"), "{text}");
    assert!(
        text.lines()
            .any(|l| l == r#"exec "$(dirname "$0")/gearbox_monitor" run "$@""#),
        "{text}"
    );
    assert_eq!(mode(&wrapper), 0o755);
    let sh = Command::new("sh").arg("-n").arg(&wrapper).output().unwrap();
    assert!(sh.status.success(), "sh -n: {sh:?}");

    // package.xml: the repository root's, format 3, naming the package, built as ament_cargo.
    let xml = String::from_utf8(read(&share.join("package.xml"))).unwrap();
    assert_eq!(
        xml,
        std::fs::read_to_string(format!("{SRC}/package.xml")).unwrap()
    );
    let doc = roxmltree::Document::parse(&xml).unwrap();
    let root = doc.root_element();
    assert_eq!(
        (root.tag_name().name(), root.attribute("format")),
        ("package", Some("3"))
    );
    let child = |name: &str| -> Vec<String> {
        root.descendants()
            .filter(|n| n.has_tag_name(name))
            .map(|n| n.text().unwrap_or("").trim().to_string())
            .collect()
    };
    assert_eq!(child("name"), [PKG]);
    assert_eq!(child("build_type"), ["ament_cargo"]);
    let deps = child("exec_depend");
    for d in [
        "gearbox_monitor_msgs",
        "std_msgs",
        "std_srvs",
        "diagnostic_msgs",
        "rosgraph_msgs",
        "lifecycle_msgs",
        "rcl_interfaces",
        "launch_ros",
    ] {
        assert!(deps.iter().any(|x| x == d), "no exec_depend {d}: {deps:?}");
    }

    // The launch file: the repository's, valid Python, starting our executable.
    let launch = share.join("launch").join("gearbox_monitor.launch.py");
    let py = String::from_utf8(read(&launch)).unwrap();
    assert_eq!(
        py,
        std::fs::read_to_string(format!("{SRC}/launch/gearbox_monitor.launch.py")).unwrap()
    );
    assert!(py.contains("executable='gearbox_monitor_node'") && py.contains("package=PACKAGE"));
    let parsed = Command::new("python3")
        .args([
            "-c",
            "import ast,sys; ast.parse(open(sys.argv[1]).read(), sys.argv[1])",
        ])
        .arg(&launch)
        .output()
        .expect("cannot start python3");
    assert!(
        parsed.status.success(),
        "{} does not parse: {}",
        launch.display(),
        String::from_utf8_lossy(&parsed.stderr)
    );

    // Every configuration of config/, unchanged (a file added there must be embedded too).
    let src_configs = yaml_names(Path::new(&format!("{SRC}/config")));
    assert!(src_configs.contains("default.yaml"));
    assert_eq!(yaml_names(&share.join("config")), src_configs);
    for name in &src_configs {
        assert!(
            read(&share.join("config").join(name))
                == read(Path::new(&format!("{SRC}/config/{name}"))),
            "config/{name} differs from its install"
        );
    }

    // The ament index marker: an empty file named after the package.
    let marker = prefix
        .join("share/ament_index/resource_index/packages")
        .join(PKG);
    assert!(read(&marker).is_empty(), "{}", marker.display());

    // Nothing else (no temporary files left behind).
    let mut want: BTreeSet<String> = [
        "lib/gearbox_monitor/gearbox_monitor",
        "lib/gearbox_monitor/gearbox_monitor_node",
        "share/gearbox_monitor/package.xml",
        "share/gearbox_monitor/launch/gearbox_monitor.launch.py",
        "share/ament_index/resource_index/packages/gearbox_monitor",
    ]
    .map(String::from)
    .into();
    want.extend(
        src_configs
            .iter()
            .map(|n| format!("share/gearbox_monitor/config/{n}")),
    );
    assert_eq!(files_under(&prefix), want);

    // What the user needs next.
    let canon = std::fs::canonicalize(&prefix).unwrap();
    assert!(
        stdout.contains(&format!(
            "export AMENT_PREFIX_PATH={}${{AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}}",
            canon.display()
        )),
        "{stdout}"
    );
    assert!(
        stdout.contains("ros2 run gearbox_monitor gearbox_monitor_node"),
        "{stdout}"
    );
    assert!(
        stdout.contains("ros2 launch gearbox_monitor gearbox_monitor.launch.py"),
        "{stdout}"
    );
    std::fs::remove_dir_all(&prefix).unwrap();
}

#[test]
fn install_again_replaces_every_file_whole() {
    let prefix = fresh_dir("again");
    install(&prefix);
    let wrapper = node_executable(&prefix);
    let config = prefix.join("share/gearbox_monitor/config/default.yaml");
    let bin = prefix.join("lib/gearbox_monitor/gearbox_monitor");
    let before = files_under(&prefix);
    // A damaged install: a truncated binary, an edited config, a wrapper that lost its mode.
    std::fs::write(&bin, b"not a binary").unwrap();
    std::fs::write(&config, "garbage: [").unwrap();
    std::fs::set_permissions(&wrapper, std::fs::Permissions::from_mode(0o600)).unwrap();
    install(&prefix);
    assert!(read(&bin) == read(Path::new(env!("CARGO_BIN_EXE_gearbox_monitor"))));
    assert!(read(&config) == read(Path::new(&format!("{SRC}/config/default.yaml"))));
    assert_eq!(mode(&wrapper), 0o755);
    assert_eq!(files_under(&prefix), before, "no temporary file is left");
    std::fs::remove_dir_all(&prefix).unwrap();
}

#[test]
fn an_install_error_names_the_path() {
    let file = fresh_dir("err").join("a_file");
    std::fs::write(&file, "").unwrap();
    let o = run_install(&file.join("prefix"));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains(&format!(
            "cannot create the prefix {}/prefix",
            file.display()
        )),
        "{err}"
    );
    std::fs::remove_dir_all(file.parent().unwrap()).unwrap();
}

/// The wrapper run with the command line launch_ros composes — app arguments, then its
/// `--ros-args` blocks (`ros_arguments`, then `-r __node:= -r __ns:= --params-file`) — reaches
/// `run` whole: `--config F` is read and the remaps are applied. Each case ends in a node-name
/// error, which `run` reports before the surrogate build and before any DDS.
#[test]
fn the_wrapper_hands_launch_ros_arguments_to_run() {
    let prefix = fresh_dir("wrapper");
    install(&prefix);
    let default = std::fs::read_to_string(format!("{SRC}/config/default.yaml")).unwrap();
    assert!(default.contains("node_name: gearbox_monitor"));
    let bad_cfg = prefix.join("bad_name.yaml");
    std::fs::write(
        &bad_cfg,
        default.replacen("node_name: gearbox_monitor", "node_name: 9lives", 1),
    )
    .unwrap();
    let good_cfg = prefix.join("share/gearbox_monitor/config/default.yaml");
    let params = prefix.join("launch_params.yaml");
    std::fs::write(
        &params,
        "/plant/gearbox_monitor:\n  ros__parameters:\n    use_sim_time: true\n",
    )
    .unwrap();
    let missing = prefix.join("no_such_params.yaml");
    let refused_remap = "ROS argument `-r __node:=gear-box`: a node name is one token";
    let unread = format!("cannot read --params-file {}", missing.display());
    for (cfg, node, params, want) in [
        // The name comes from the configuration: --config F was read, and the --ros-args blocks
        // of launch_ros (two of them, --log-level, -r __ns:=, --params-file) were accepted.
        (
            &bad_cfg,
            None,
            &params,
            "node name `9lives`: must not start with a digit",
        ),
        // The remap reaches run's --ros-args parser.
        (&good_cfg, Some("__node:=gear-box"), &params, refused_remap),
        // And so does the parameter file.
        (&good_cfg, None, &missing, unread.as_str()),
    ] {
        let mut cmd = Command::new(node_executable(&prefix));
        cmd.arg("--config")
            .arg(cfg)
            .args(["--ros-args", "--log-level", "info", "--ros-args"]);
        if let Some(n) = node {
            cmd.args(["-r", n]);
        }
        let o = cmd
            .args(["-r", "__ns:=/plant", "--params-file"])
            .arg(params)
            .env("ROS_DOMAIN_ID", "82")
            .env("ROS_LOCALHOST_ONLY", "1")
            .env("RUST_LOG", "error")
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{want}: {err}");
        assert!(err.contains(want), "{want}: {err}");
        assert!(!err.contains("built in"), "{err}");
    }
    // A missing configuration is named.
    let o = Command::new(node_executable(&prefix))
        .arg("--config")
        .arg(&missing)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains(&format!("cannot read config file {}", missing.display())),
        "{err}"
    );
    std::fs::remove_dir_all(&prefix).unwrap();
}
