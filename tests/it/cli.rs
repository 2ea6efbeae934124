//! The binary's edge: subcommands run end to end and refuse bad input with a named error.

use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gearbox_monitor"))
}

fn tmp(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("gearbox_monitor_it_{}_{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn response_writes_csv_and_svg_whose_values_match_the_library() {
    let out = tmp("response");
    let o = bin()
        .args(["response", "--speed-range", "5600:6100:11", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(out.join("response.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().collect();
    assert_eq!(rows.len(), 12, "header + 11 speeds");
    assert!(rows[0].starts_with("speed_rpm,frequency_hz,node_11_x_amplitude_m"));
    // The first row's amplitude is the direct solve of the default model at 5600 r/min.
    use gearbox_monitor::config::Config;
    use gearbox_monitor::model::assembly::{Dof, Rotor};
    use gearbox_monitor::response::rotor::excitation_from_config;
    use gearbox_monitor::response::{DirectSolver, ParametricSystem, Scales};
    let cfg = Config::default_builtin();
    let rotor = Rotor::from_config(&cfg.model).unwrap();
    let sys = ParametricSystem::from_rotor(&rotor, (&cfg.model.mesh.damping).into());
    let exc = excitation_from_config(&cfg.response.excitation, &rotor);
    let x = DirectSolver::new(&sys, exc)
        .unwrap()
        .solve(
            gearbox_monitor::units::rpm(5600.0),
            &Scales::nominal(4),
            &[rotor.dof(rotor.monitored.node, Dof::X)],
        )
        .unwrap()[0]
        .norm();
    let first: f64 = rows[1].split(',').nth(2).unwrap().parse().unwrap();
    assert!((first - x).abs() <= 1e-5 * x, "{first} vs {x}");
    let svg = std::fs::read_to_string(out.join("response.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("node 11 x"));
}

#[test]
fn bad_response_input_is_refused_with_the_value() {
    let cases: [(&[&str], &str); 4] = [
        (&["--order", "0"], "order 0"),
        (&["--order", "-2"], "order -2"),
        (&["--dof", "999:x"], "999"),
        (&["--speed-range", "0:6100:11"], "0:6100:11"),
    ];
    for (args, needle) in cases {
        let out = tmp("bad");
        let o = bin()
            .arg("response")
            .args(args)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{args:?} should fail");
        assert!(err.contains(needle), "{args:?}: `{err}` lacks `{needle}`");
    }
}

#[test]
fn campbell_writes_its_three_files() {
    let out = tmp("campbell");
    let o = bin()
        .args(["campbell", "--speed-range", "1000:14000:8", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("paper"), "{stdout}");
    for f in ["campbell.csv", "critical_speeds.csv", "campbell.svg"] {
        assert!(out.join(f).exists(), "{f}");
    }
}

/// An error is the message and its causes, never a backtrace, even with RUST_BACKTRACE set in
/// the environment (issue 23 item 11).
#[test]
fn an_error_prints_its_causes_and_no_backtrace() {
    for bt in ["1", "full"] {
        let o = bin()
            .args([
                "campbell",
                "--out",
                "/tmp/unused",
                "--config",
                "/nonexistent/plant.yaml",
            ])
            .env("RUST_BACKTRACE", bt)
            .output()
            .unwrap();
        assert!(!o.status.success());
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains("Error: ") && err.contains("/nonexistent/plant.yaml"),
            "{err}"
        );
        assert!(
            err.contains("Caused by:") && err.contains("No such file"),
            "{err}"
        );
        assert!(
            !err.to_lowercase().contains("backtrace") && !err.contains("at src/"),
            "{err}"
        );
    }
}
