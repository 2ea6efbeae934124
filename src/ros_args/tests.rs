//! Tests of the ROS argument, parameter-file and environment parsing (`src/ros_args.rs`).

use super::*;

fn s(v: &[&str]) -> Vec<String> {
    v.iter().map(|x| x.to_string()).collect()
}

#[test]
fn splits_blocks_and_keeps_app_args() {
    let (app, ros) = split_ros_args(&s(&[
        "run",
        "--config",
        "c.yaml",
        "--ros-args",
        "-p",
        "a:=1",
        "--",
        "--x",
        "--ros-args",
        "-r",
        "__node:=m",
    ]));
    assert_eq!(app, s(&["run", "--config", "c.yaml", "--x"]));
    assert_eq!(ros, s(&["-p", "a:=1", "-r", "__node:=m"]));
}

#[test]
fn parses_every_flag() {
    let a = parse_ros_args(&s(&[
        "--params-file",
        "p.yaml",
        "-p",
        "margin:=0.2",
        "--param",
        "latching:=true",
        "-p",
        "hardware_id:=gb-7",
        "-p",
        "speeds:=[1, 2]",
        "-p",
        "n:=3",
        "-r",
        "__ns:=/plant",
        "-r",
        "__node:=mon",
        "-r",
        "shaft_speed:=/tacho/omega",
        "-r",
        "other:vibration/measured:=/x",
        "--log-level",
        "debug",
        "--disable-rosout-logs",
    ]))
    .unwrap();
    assert_eq!(a.params_files, vec![PathBuf::from("p.yaml")]);
    assert_eq!(
        a.params,
        vec![
            ("margin".into(), ParamValue::Double(0.2)),
            ("latching".into(), ParamValue::Bool(true)),
            ("hardware_id".into(), ParamValue::String("gb-7".into())),
            ("speeds".into(), ParamValue::IntegerArray(vec![1, 2])),
            ("n".into(), ParamValue::Integer(3)),
        ]
    );
    assert_eq!(a.namespace.as_deref(), Some("/plant"));
    assert_eq!(a.node_name.as_deref(), Some("mon"));
    assert_eq!(a.log_level, LogLevel::Debug);
    assert!(!a.rosout_logs, "--disable-rosout-logs");
    assert_eq!(a.remaps.len(), 2);
    assert_eq!(a.remaps[1].node.as_deref(), Some("other"));
}

#[test]
fn errors_name_the_argument_and_value() {
    let cases: &[(&[&str], &str)] = &[
        (&["-p"], "-p"),
        (&["-p", "margin=0.2"], "margin=0.2"),
        (&["-p", "x:=[1, a]"], "x:=[1, a]"),
        (&["-r", "__ns:=plant"], "__ns:=plant"),
        (&["-r", "__node:=a/b"], "__node:=a/b"),
        (&["-r", "9x:=y"], "9x:=y"),
        (&["--frobnicate"], "--frobnicate"),
        (&["--log-level", "bogus"], "bogus"),
        (&["--log-level", "rcl:=loud"], "rcl:=loud"),
        (&["--enclave", "relative"], "relative"),
    ];
    for (args, needle) in cases {
        let e = parse_ros_args(&s(args)).unwrap_err().to_string();
        assert!(e.contains(needle), "{e:?} should name {needle:?}");
    }
}

#[test]
fn log_levels_as_rcl_reads_them() {
    for (v, l) in [
        ("debug", LogLevel::Debug),
        ("INFO", LogLevel::Info),
        ("Warn", LogLevel::Warn),
        ("warning", LogLevel::Warn),
        ("error", LogLevel::Error),
        ("FATAL", LogLevel::Fatal),
    ] {
        assert_eq!(
            parse_ros_args(&s(&["--log-level", v])).unwrap().log_level,
            l
        );
    }
    let a = parse_ros_args(&s(&["--log-level", "rcl:=debug"])).unwrap();
    assert_eq!(a.log_level, LogLevel::Info, "another logger's level");
    assert_eq!(a.logger_levels, vec![("rcl".to_string(), LogLevel::Debug)]);
    // A logger's own level wins over the default, the last one given wins, others get the default.
    let a = parse_ros_args(&s(&[
        "--log-level",
        "error",
        "--log-level",
        "plant.gearbox_monitor:=debug",
        "--log-level",
        "plant.gearbox_monitor:=warn",
    ]))
    .unwrap();
    assert_eq!(a.level_of("plant.gearbox_monitor"), LogLevel::Warn);
    assert_eq!(a.level_of("rustdds"), LogLevel::Error);
    assert_eq!(a.own_level_of("rustdds"), None);
    assert_eq!(
        logger_name("/plant/gearbox_monitor"),
        "plant.gearbox_monitor"
    );
    assert_eq!(LogLevel::Warn.code(), 30, "rcl_interfaces/msg/Log WARN");
    let a = parse_ros_args(&s(&["--enclave", "/gearbox"])).unwrap();
    assert_eq!(a.enclave.as_deref(), Some("/gearbox"));
    assert!(a.rosout_logs && a.stdout_logs);
}

#[test]
fn resolves_private_relative_absolute_and_remapped_names() {
    let args = parse_ros_args(&s(&[
        "-r",
        "__ns:=/plant",
        "-r",
        "shaft_speed:=/tacho/omega",
        "-r",
        "~/prediction:=~/band",
        "-r",
        "other_node:vibration/measured:=/nope",
    ]))
    .unwrap();
    let r = NameResolver::new("gearbox_monitor", "/", &args);
    assert_eq!(r.fqn(), "/plant/gearbox_monitor");
    assert_eq!(r.resolve("shaft_speed"), "/tacho/omega");
    assert_eq!(r.resolve("/diagnostics"), "/diagnostics");
    assert_eq!(r.resolve("~/prediction"), "/plant/gearbox_monitor/band");
    assert_eq!(r.resolve("~/alarm"), "/plant/gearbox_monitor/alarm");
    // A remap for another node does not apply.
    assert_eq!(r.resolve("vibration/measured"), "/plant/vibration/measured");
    let root = NameResolver::new("gearbox_monitor", "/", &RosArgs::default());
    assert_eq!(root.resolve("~/alarm"), "/gearbox_monitor/alarm");
    assert_eq!(root.resolve("shaft_speed"), "/shaft_speed");
}

const FILE: &str = r#"
/**:
  ros__parameters:
    margin: 0.1
    hardware_id: "any"
/plant/gearbox_monitor:
  ros__parameters:
    margin: 0.25
    alarm:
      on_delay: 0.5
plant:
  "*":
    ros__parameters:
      latching: true
gearbox_monitor:
  ros__parameters:
    margin: 9.0
"#;

#[test]
fn params_file_matches_exact_nested_and_wildcard_names() {
    let p = parse_params_file("f.yaml", FILE, "/plant/gearbox_monitor").unwrap();
    let last = |k: &str| p.iter().rev().find(|(n, _)| n == k).map(|(_, v)| v.clone());
    // The exact entry overrides the `/**` one; `gearbox_monitor:` means `/gearbox_monitor`.
    assert_eq!(last("margin"), Some(ParamValue::Double(0.25)));
    assert_eq!(last("hardware_id"), Some(ParamValue::String("any".into())));
    assert_eq!(last("alarm.on_delay"), Some(ParamValue::Double(0.5)));
    assert_eq!(last("latching"), Some(ParamValue::Bool(true)));
    let root = parse_params_file("f.yaml", FILE, "/gearbox_monitor").unwrap();
    let last = |k: &str| {
        root.iter()
            .rev()
            .find(|(n, _)| n == k)
            .map(|(_, v)| v.clone())
    };
    assert_eq!(last("margin"), Some(ParamValue::Double(9.0)));
    assert_eq!(last("latching"), None);
}

#[test]
fn params_file_errors_name_the_file_and_key() {
    let e = parse_params_file("bad.yaml", "a: [1", "/n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("bad.yaml"), "{e}");
    let e = parse_params_file("f.yaml", "/n:\n  ros__parameters:\n    k: ~\n", "/n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("`k`") && e.contains("f.yaml"), "{e}");
    let e = parse_params_file("f.yaml", "/n:\n  other: 1\n", "/n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("ros__parameters"), "{e}");
}

#[test]
fn wildcard_patterns() {
    assert!(node_pattern_matches("/**", "/a/b/c"));
    assert!(node_pattern_matches("/a/**", "/a/n"));
    assert!(node_pattern_matches("/**/n", "/n"));
    assert!(node_pattern_matches("/*/n", "/a/n"));
    assert!(!node_pattern_matches("/*/n", "/n"));
    assert!(!node_pattern_matches("/a/*", "/a/b/c"));
}

fn env(kv: &[(&str, &str)]) -> HashMap<String, String> {
    kv.iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect()
}

#[test]
fn environment() {
    let d = RosEnv::from_vars(&env(&[])).unwrap();
    assert_eq!(d.domain_id, 0);
    assert!(!d.localhost_only());
    let e = RosEnv::from_vars(&env(&[
        ("ROS_DOMAIN_ID", "232"),
        ("ROS_LOCALHOST_ONLY", "1"),
    ]))
    .unwrap();
    assert_eq!(e.domain_id, 232);
    assert!(e.localhost_only());
    // The newer variable wins over the older one.
    let e = RosEnv::from_vars(&env(&[
        ("ROS_LOCALHOST_ONLY", "1"),
        ("ROS_AUTOMATIC_DISCOVERY_RANGE", "SUBNET"),
    ]))
    .unwrap();
    assert_eq!(e.discovery_range, DiscoveryRange::Subnet);
    assert!(
        RosEnv::from_vars(&env(&[("ROS_AUTOMATIC_DISCOVERY_RANGE", "off")]))
            .unwrap()
            .localhost_only()
    );
    for (k, v) in [
        ("ROS_DOMAIN_ID", "233"),
        ("ROS_DOMAIN_ID", "-1"),
        ("ROS_DOMAIN_ID", "x"),
        ("ROS_LOCALHOST_ONLY", "yes"),
        ("ROS_AUTOMATIC_DISCOVERY_RANGE", "LAN"),
        ("ROS_STATIC_PEERS", "10.0.0.2:7400"),
        ("ROS_STATIC_PEERS", "a host"),
    ] {
        let e = RosEnv::from_vars(&env(&[(k, v)])).unwrap_err().to_string();
        assert!(e.contains(k) && e.contains(v), "{e}");
    }
}

/// `ROS_STATIC_PEERS` as rcl splits it: semicolons, blanks around entries and empty entries
/// ignored, addresses and host names kept as given.
#[test]
fn static_peers() {
    let e = RosEnv::from_vars(&env(&[(
        "ROS_STATIC_PEERS",
        " 192.168.0.1; remote.example.com;;fd00::2 ;",
    )]))
    .unwrap();
    assert_eq!(
        e.static_peers,
        vec!["192.168.0.1", "remote.example.com", "fd00::2"]
    );
    assert!(RosEnv::from_vars(&env(&[]))
        .unwrap()
        .static_peers
        .is_empty());
}
