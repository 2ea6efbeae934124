//! `ros2 run gearbox_monitor gearbox_monitor_node --ros-args …` without the ros2 CLI (issue 12):
//! the package installed by `gearbox_monitor install`, its executable found the way `ros2 run`
//! finds it (ament_index_python's `get_package_prefix` + `lib/<package>/<executable>`, in the venv
//! of the rclpy wheels), started with remaps and a parameter, and answering a Rust peer over DDS.
//! Started by tests/interop/node.sh inside `unshare --net`.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

use gearbox_monitor::host::{self, types};
use gearbox_monitor::msgs::{Float64, Prediction};
use ros2_client::Name;

use super::drain;
use crate::install::{fresh_dir, install, PKG};

/// What `ros2 run PKG gearbox_monitor_node` would execute with `AMENT_PREFIX_PATH=prefix`, asked
/// of ament_index_python in the rclpy venv (GEARBOX_RCLPY_PYTHON, as tests/interop/node.sh sets).
fn ros2_run_executable(prefix: &Path) -> PathBuf {
    let python = std::env::var("GEARBOX_RCLPY_PYTHON").unwrap_or_else(|_| "python3".into());
    let o = Command::new(&python)
        .args([
            "-c",
            "import os, sys\n\
             from ament_index_python.packages import get_package_prefix\n\
             print(os.path.join(get_package_prefix(sys.argv[1]), 'lib', sys.argv[1], \
             'gearbox_monitor_node'))",
            PKG,
        ])
        .env("AMENT_PREFIX_PATH", prefix)
        .output()
        .unwrap_or_else(|e| panic!("cannot start {python}: {e}"));
    assert!(
        o.status.success(),
        "ament_index_python does not find {PKG} under {}: {}",
        prefix.display(),
        String::from_utf8_lossy(&o.stderr)
    );
    PathBuf::from(String::from_utf8(o.stdout).unwrap().trim())
}

/// The node process, killed if the test fails before it is stopped.
struct Running(Child);

impl Running {
    /// SIGINT, then its exit status (within 10 s).
    fn stop(mut self) -> ExitStatus {
        // SAFETY: kill(2) on our own child's pid.
        assert_eq!(unsafe { libc::kill(self.0.id() as i32, libc::SIGINT) }, 0);
        let t0 = Instant::now();
        while t0.elapsed() < Duration::from_secs(10) {
            if let Some(s) = self.0.try_wait().unwrap() {
                return s;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        panic!("still running 10 s after SIGINT");
    }
}

impl Drop for Running {
    fn drop(&mut self) {
        if let Ok(None) = self.0.try_wait() {
            let _ = self.0.kill();
            let _ = self.0.wait();
        }
    }
}

#[test]
#[ignore = "needs the rclpy venv and DDS: run tests/interop/node.sh"]
fn ros2_run_finds_and_starts_the_installed_node() {
    let domain: u16 = 81;
    let prefix = std::fs::canonicalize(fresh_dir("ros_run")).unwrap();
    install(&prefix);
    let exe = ros2_run_executable(&prefix);
    assert_eq!(exe, crate::install::node_executable(&prefix));

    let mut child = Command::new(&exe)
        .args([
            "--ros-args",
            "-r",
            "__node:=gm_run",
            "-r",
            "__ns:=/plant",
            "-p",
            "alarm.margin:=0.2",
        ])
        .env("ROS_DOMAIN_ID", domain.to_string())
        .env("ROS_LOCALHOST_ONLY", "1")
        .env("RUST_LOG", "error")
        .env("RUST_BACKTRACE", "0")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("cannot start {}: {e}", exe.display()));
    let mut stderr = child.stderr.take().unwrap();
    let mut child = Running(child);
    let log = std::thread::spawn(move || {
        let mut s = String::new();
        let _ = stderr.read_to_string(&mut s);
        s
    });
    // A peer in this process: /plant/shaft_speed in, /plant/gm_run/prediction out.
    let (ctx, mut node) = super::peer_node(domain, "ros_run_peer");
    let qos = host::reliable_qos(1000);
    let speed_t = node
        .create_topic(
            &Name::parse("/plant/shaft_speed").unwrap(),
            types::float64(),
            &qos,
        )
        .unwrap();
    let pred_t = node
        .create_topic(
            &Name::parse("/plant/gm_run/prediction").unwrap(),
            types::ours("Prediction"),
            &qos,
        )
        .unwrap();
    let speed = node
        .create_publisher::<Float64>(&speed_t, Some(qos.clone()))
        .unwrap();
    let prediction = node
        .create_subscription::<Prediction>(&pred_t, Some(qos.clone()))
        .unwrap();

    // The surrogate build takes a second or two: feed the speed until an answer to it comes.
    let w = 620.0; // [rad/s], inside the built-in surrogate's range
    let t0 = Instant::now();
    let p = loop {
        if let Some(s) = child.0.try_wait().unwrap() {
            panic!("the node exited ({s}): {}", log.join().unwrap());
        }
        if t0.elapsed() > Duration::from_secs(60) {
            let status = child.stop();
            panic!(
                "no prediction on /plant/gm_run/prediction within 60 s ({status}): {}",
                log.join().unwrap()
            );
        }
        speed.publish(Float64 { data: w }).unwrap();
        std::thread::sleep(Duration::from_millis(20));
        if let Some(p) = drain(&prediction).into_iter().find(|p| p.shaft_speed == w) {
            break p;
        }
    };
    // The wrapper `exec`s: the process is the installed binary, so signals reach the node.
    let proc_exe = std::fs::read_link(format!("/proc/{}/exe", child.0.id()));
    let status = child.stop();
    let log = log.join().unwrap();
    assert_eq!(
        proc_exe.ok(),
        Some(prefix.join("lib").join(PKG).join(PKG)),
        "{log}"
    );
    assert!(
        p.in_range && p.lower < p.upper && p.upper > 0.0,
        "{p:?}\n{log}"
    );
    // alarm.margin:=0.2 is in force (the configured margin is 0.1).
    let want = p.upper * 1.2;
    assert!(
        (p.alarm_threshold - want).abs() <= 1e-12 * want,
        "threshold {} is not upper × 1.2 = {want}\n{log}",
        p.alarm_threshold
    );
    assert!(log.contains("node /plant/gm_run on domain 81"), "{log}");
    assert_eq!(status.code(), Some(0), "{log}");
    assert!(
        log.contains("SIGINT: stopping") && !log.contains("panicked"),
        "{log}"
    );
    drop((prediction, speed, node, ctx));
    std::fs::remove_dir_all(&prefix).unwrap();
}
