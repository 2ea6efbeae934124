//! Configurations that pass the range checks but would panic, abort or hang (GitHub issue 13):
//! validation estimates the work and memory they imply (src/config/budget.rs) and refuses them
//! at once, naming the field, the value and the limit — through the config file, parameter
//! files, `-p` and the runtime parameter validator alike.

use std::collections::HashMap;
use std::time::{Duration, Instant};

use gearbox_monitor::config::budget::{self, MAX_YAML_DEPTH};
use gearbox_monitor::config::{Config, DEFAULT_YAML};
use gearbox_monitor::node::launch::launch;
use gearbox_monitor::node::monitor::Monitor;
use gearbox_monitor::node::NodeSettings;
use gearbox_monitor::ros_args::{parse_ros_args, ParamValue};

/// An answer must come back this fast (the refused configs took from 0.1 s to an abort, or no
/// answer in 90 s; a refusal takes microseconds). Generous for a loaded 2-core machine.
const FAST: Duration = Duration::from_millis(500);

fn with(from: &str, to: &str) -> String {
    assert!(
        DEFAULT_YAML.contains(from),
        "fixture `{from}` not in default.yaml"
    );
    DEFAULT_YAML.replacen(from, to, 1)
}

/// Loads `yaml`, which must be refused fast with every `needle` in the message.
fn refused(yaml: &str, needles: &[&str]) -> String {
    let t = Instant::now();
    let e = Config::from_yaml_str(yaml).expect_err("must be refused");
    let took = t.elapsed();
    let msg = e.to_string();
    assert!(took < FAST, "took {took:?}: {msg}");
    for n in needles {
        assert!(msg.contains(n), "`{msg}` does not name `{n}`");
    }
    msg
}

#[test]
fn the_issue_configs_are_refused_fast_with_field_value_and_limit() {
    let cases: &[(&str, &str, &[&str])] = &[
        // AllocError of 2 TB (rc 101).
        (
            "oversampling: 3.0 ",
            "oversampling: 1.0e9 ",
            &["surrogate.oversampling", "1000000000", "50000"],
        ),
        // An allocation of 96 GB.
        (
            "bounds: interval ",
            "bounds: { quantile: { lo: 0.025, hi: 0.975, draws: 4000000000 } } ",
            &["surrogate.bounds.quantile.draws", "4000000000", "10000000"],
        ),
        // 3.3 PB of dense matrices.
        (
            "max_element_length_mm: 100.0",
            "max_element_length_mm: 0.001",
            &["model.max_element_length_mm", "0.001", "4000", "DOF"],
        ),
        // Ate memory until killed.
        (
            "lengths_mm: [105, 113",
            "lengths_mm: [1.0e300, 113",
            &["model.pinion.lengths_mm[0]", "1e300", "4000", "DOF"],
        ),
        // No answer in 90 s.
        (
            "degree: 6 ",
            "degree: 1000000 ",
            &["surrogate.degree", "1000000", "1000"],
        ),
        // A panic converting to a Duration when the node starts.
        (
            "diagnostics_period: 1.0 ",
            "diagnostics_period: 1.0e300 ",
            &["node.diagnostics_period", "1e300", "86400"],
        ),
    ];
    for (from, to, needles) in cases {
        let msg = refused(&with(from, to), needles);
        eprintln!("{to:>30} → {msg}");
    }
}

#[test]
fn other_work_budgets_hold() {
    // Work the issue did not list, refused the same way.
    refused(
        &with("max_count: 400", "max_count: 100000000"),
        &["surrogate.max_count", "100000000", "5000"],
    );
    refused(
        &with(
            "{ start: 500, stop: 15000, count: 1451 }",
            "{ start: 500, stop: 15000, count: 1000000000 }",
        ),
        &["response.operating_range_rpm.count", "1000000000", "100000"],
    );
    // draws within the per-speed budget, but draws × max_count too many values at once.
    refused(
        &with(
            "bounds: interval ",
            "bounds: { quantile: { lo: 0.025, hi: 0.975, draws: 1000000 } } ",
        ),
        &[
            "surrogate.bounds.quantile.draws",
            "1000000",
            "max_count",
            "5e7",
        ],
    );
    // Oversampling fine for degree 6, too much for the remedy's degree 12.
    refused(
        &with("oversampling: 3.0 ", "oversampling: 300.0 "),
        &["surrogate.oversampling", "300", "degree 12"],
    );
    refused(
        &with("stale_timeout: 2.0 ", "stale_timeout: 1.0e12 "),
        &["node.stale_timeout", "1000000000000", "86400"],
    );
    refused(
        &with("on_delay: 0.5", "on_delay: 1.0e300"),
        &["node.alarm.on_delay", "1e300", "86400"],
    );
    refused(
        &with("max_gap_s: 2.0", "max_gap_s: 1.0e300"),
        &["calibration.data.max_gap_s", "1e300", "86400"],
    );
    // Near the limits is still fine: degree 16 (969 terms), a mesh of ~2100 DOF.
    for (from, to) in [
        ("degree: 6 ", "degree: 16 "),
        (
            "max_element_length_mm: 100.0",
            "max_element_length_mm: 10.0",
        ),
        ("diagnostics_period: 1.0 ", "diagnostics_period: 86400.0 "),
    ] {
        Config::from_yaml_str(&with(from, to)).unwrap_or_else(|e| panic!("{to}: {e}"));
    }
    assert_eq!((budget::pce_terms(6), budget::pce_terms(16)), (84.0, 969.0));
}

#[test]
fn deep_yaml_is_refused_before_parsing() {
    let n = 100_000;
    let flow = format!("model: {}{}\n", "[".repeat(n), "]".repeat(n));
    let map = format!("model: {}1{}\n", "{a: ".repeat(n), "}".repeat(n));
    let seq = format!("model:\n{}1\n", "- ".repeat(n));
    for text in [&flow, &map, &seq] {
        let msg = refused(text, &["line", &MAX_YAML_DEPTH.to_string(), "nested"]);
        eprintln!("{} bytes → {msg}", text.len());
    }
    // The built-in config and one just within the budget parse (and fail only on content).
    Config::from_yaml_str(DEFAULT_YAML).unwrap();
    let ok = format!(
        "x: {}{}\n",
        "[".repeat(MAX_YAML_DEPTH - 1),
        "]".repeat(MAX_YAML_DEPTH - 1)
    );
    let e = Config::from_yaml_str(&ok).unwrap_err().to_string();
    assert!(!e.contains("nested"), "{e}");
}

fn args(a: &[&str]) -> Vec<String> {
    a.iter().map(|s| s.to_string()).collect()
}

#[test]
fn parameters_from_ros_args_files_and_services_meet_the_same_checks() {
    let env = HashMap::new();
    let start = |ros: &[&str], files: &[(String, String)]| {
        let t = Instant::now();
        let r = parse_ros_args(&args(ros))
            .map_err(|e| e.to_string())
            .and_then(|a| {
                launch(NodeSettings::default(), &a, files, &env).map_err(|e| e.to_string())
            });
        assert!(t.elapsed() < FAST);
        r
    };
    // The surrogate is configured by the file only: it is no parameter of the node.
    let e = start(&["-p", "surrogate.degree:=1000000"], &[]).unwrap_err();
    assert!(
        e.contains("surrogate.degree") && e.contains("not a parameter"),
        "{e}"
    );
    // Durations: -p and parameter files.
    let e = start(&["-p", "stale_timeout:=1e300"], &[]).unwrap_err();
    assert!(
        e.contains("stale_timeout") && e.contains("1e300") && e.contains("86400"),
        "{e}"
    );
    let file = "/**:\n  ros__parameters:\n    alarm:\n      off_delay: 1.0e300\n".to_string();
    let e = start(&[], &[("p.yaml".into(), file)]).unwrap_err();
    assert!(
        e.contains("p.yaml") && e.contains("alarm.off_delay") && e.contains("86400"),
        "{e}"
    );
    // A deep parameter file and a deep -p value.
    let deep = format!(
        "/**:\n  ros__parameters:\n    x: {}{}\n",
        "[".repeat(100_000),
        "]".repeat(100_000)
    );
    let e = start(&[], &[("deep.yaml".into(), deep)]).unwrap_err();
    assert!(e.contains("deep.yaml") && e.contains("nested"), "{e}");
    let value = format!("x:={}{}", "[".repeat(100_000), "]".repeat(100_000));
    let e = start(&["-p", &value], &[]).unwrap_err();
    assert!(e.contains("nested"), "{}", &e[..e.len().min(300)]);
    // At run time: the parameter service's validator and the event loop's apply.
    let mut m = Monitor::new(NodeSettings::default(), 0.0);
    for name in ["stale_timeout", "alarm.on_delay", "alarm.off_delay"] {
        let v = ParamValue::Double(1e300);
        let e = m.check_param(name, &v).unwrap_err().to_string();
        assert!(e.contains(name) && e.contains("86400"), "{e}");
        assert!(m.on_param(name, &v).is_err());
    }
    assert_eq!(m.settings().stale_timeout, 2.0);
}
