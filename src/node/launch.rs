//! Putting a node's start-up together (pure): config settings, then parameter files, then `-p`
//! overrides (later wins, as in ROS 2), node name and namespace, topic remaps and environment.
//! The CLI reads the files and the environment and passes their contents in.

use std::collections::HashMap;

use crate::config::node::{NodeSettings, SettingsError};
use crate::config::{CalibrationConfig, Config, TrackingConfig};
use crate::ros_args::{parse_params_file, NameResolver, RosArgs, RosArgsError, RosEnv};
use crate::security::SecurityRequest;

/// Everything the node needs to start, resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct Launch {
    pub settings: NodeSettings,
    pub names: NameResolver,
    pub env: RosEnv,
    /// DDS Security (SROS2): `ROS_SECURITY_*` and `--enclave` ([`crate::security`]).
    pub security: SecurityRequest,
    /// `--log-level` and where the log goes.
    pub log: crate::ros_args::LogSettings,
    /// A managed (lifecycle) node: it appears Unconfigured and waits for `configure`/`activate`
    /// through the `lifecycle_msgs` services (`run --managed`). Plain (false) by default.
    pub managed: bool,
    /// Parameters accepted but not applied, with where they came from: REP 2003-style
    /// `qos_overrides.*` (the node's QoS is fixed: docs/design.md §Surrogate and node), logged at
    /// start-up.
    pub not_applied: Vec<String>,
    /// The numerical calibration settings (the config's `calibration:` section).
    pub calibration: CalibrationConfig,
    /// Raw-signal input: sensors, tracker, channels (the config's `tracking:` section).
    pub tracking: TrackingConfig,
}

impl Launch {
    /// With the calibration settings of a config.
    pub fn with_calibration(mut self, c: CalibrationConfig) -> Self {
        self.calibration = c;
        self
    }

    /// With the raw-signal input of a config (its channels need their builders too:
    /// [`crate::node::BandModelBuilder::channels`]).
    pub fn with_tracking(mut self, t: TrackingConfig) -> Self {
        self.tracking = t;
        self
    }
}

/// The prefix of REP 2003-style per-topic QoS overrides (`qos_overrides./topic.publisher.depth`).
pub const QOS_OVERRIDES: &str = "qos_overrides.";

/// Why the node cannot start with these arguments.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LaunchError {
    #[error(transparent)]
    RosArgs(#[from] RosArgsError),
    /// A node name or namespace that ROS 2 would refuse (`rmw_validate_node_name`,
    /// `rmw_validate_namespace`).
    #[error("{what} `{value}`: {reason}")]
    Name {
        what: &'static str,
        value: String,
        reason: String,
    },
    #[error("{source_name}: {error}")]
    Param {
        /// The parameter file, or `-p`.
        source_name: String,
        error: SettingsError,
    },
}

/// Resolves the start-up. `params_files` are (path, text) in `--params-file` order.
pub fn launch(
    settings: NodeSettings,
    ros_args: &RosArgs,
    params_files: &[(String, String)],
    env: &HashMap<String, String>,
) -> Result<Launch, LaunchError> {
    settings.validate().map_err(|error| LaunchError::Param {
        source_name: "config".into(),
        error,
    })?;
    let names = NameResolver::new(&settings.node_name, &settings.namespace, ros_args);
    check_names(&names)?;
    let fqn = names.fqn();
    let mut settings = settings;
    let mut not_applied = Vec::new();
    for (path, text) in params_files {
        for (name, value) in parse_params_file(path, text, &fqn)? {
            if name.starts_with(QOS_OVERRIDES) {
                not_applied.push(format!("{name} ({path})"));
                continue;
            }
            settings
                .apply_param(&name, &value)
                .map_err(|error| LaunchError::Param {
                    source_name: path.clone(),
                    error,
                })?;
        }
    }
    for (name, value) in &ros_args.params {
        if name.starts_with(QOS_OVERRIDES) {
            not_applied.push(format!("{name} (-p)"));
            continue;
        }
        settings
            .apply_param(name, value)
            .map_err(|error| LaunchError::Param {
                source_name: "-p".into(),
                error,
            })?;
    }
    Ok(Launch {
        settings,
        names,
        env: RosEnv::from_vars(env)?,
        security: SecurityRequest::from_vars(env, ros_args.enclave.as_deref())?,
        log: crate::ros_args::LogSettings {
            level: ros_args.level_of(&crate::ros_args::logger_name(&fqn)),
            rosout: ros_args.rosout_logs,
            stderr: ros_args.stdout_logs,
        },
        managed: false,
        not_applied,
        calibration: Config::default_builtin().calibration,
        tracking: TrackingConfig::default(),
    })
}

/// The longest node name or namespace ROS 2 accepts [characters].
const MAX_NAME_LEN: usize = 255;

/// Why `token` (a node name, or one part of a namespace) is not a ROS 2 name: empty, a character
/// other than `[A-Za-z0-9_]`, or a leading digit.
fn token_error(token: &str) -> Option<String> {
    if token.is_empty() {
        return Some("is empty".into());
    }
    if let Some((i, c)) = token
        .char_indices()
        .find(|(_, c)| !(c.is_ascii_alphanumeric() || *c == '_'))
    {
        return Some(format!(
            "character {c:?} at {i} is not allowed (only letters, digits and `_`)"
        ));
    }
    if token.starts_with(|c: char| c.is_ascii_digit()) {
        return Some("must not start with a digit".into());
    }
    None
}

/// Checks the resolved node name and namespace against the ROS 2 naming rules, before anything
/// is built: a name the middleware would refuse is an error naming the value and the rule.
pub fn check_names(names: &NameResolver) -> Result<(), LaunchError> {
    let bad = |what, value: &str, reason: String| LaunchError::Name {
        what,
        value: value.to_string(),
        reason,
    };
    let node = &names.node_name;
    if node.len() > MAX_NAME_LEN {
        return Err(bad(
            "node name",
            node,
            format!("longer than {MAX_NAME_LEN} characters"),
        ));
    }
    if let Some(r) = token_error(node) {
        return Err(bad("node name", node, r));
    }
    let ns = &names.namespace;
    if ns.len() > MAX_NAME_LEN {
        return Err(bad(
            "namespace",
            ns,
            format!("longer than {MAX_NAME_LEN} characters"),
        ));
    }
    let Some(rest) = ns.strip_prefix('/') else {
        return Err(bad("namespace", ns, "must start with `/`".into()));
    };
    if !rest.is_empty() {
        for part in rest.split('/') {
            if let Some(r) = token_error(part) {
                let r = if part.is_empty() {
                    "has an empty part (`//` or a trailing `/`)".to_string()
                } else {
                    format!("part `{part}` {r}")
                };
                return Err(bad("namespace", ns, r));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ros_args::{parse_ros_args, split_ros_args, LogLevel};

    #[test]
    fn files_then_overrides_then_names() {
        let argv: Vec<String> = [
            "run",
            "--ros-args",
            "--params-file",
            "a.yaml",
            "-p",
            "alarm.margin:=0.4",
            "-r",
            "__ns:=/plant",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        let (_, ros) = split_ros_args(&argv);
        let args = parse_ros_args(&ros).unwrap();
        let file = "/plant/gearbox_monitor:\n  ros__parameters:\n    alarm:\n      margin: 0.3\n      latching: true\n    mesh_stiffness:\n      deviation: 0.15\n    use_sim_time: false\n";
        let env: HashMap<String, String> = [("ROS_DOMAIN_ID".to_string(), "7".to_string())].into();
        let l = launch(
            NodeSettings::default(),
            &args,
            &[("a.yaml".into(), file.into())],
            &env,
        )
        .unwrap();
        assert_eq!(l.settings.alarm.margin, 0.4, "-p wins over the file");
        assert!(l.settings.alarm.latching);
        assert_eq!(l.settings.uncertain.mesh_stiffness.deviation, 0.15);
        assert_eq!(l.names.fqn(), "/plant/gearbox_monitor");
        assert_eq!(l.env.domain_id, 7);
        let bad = "/**:\n  ros__parameters:\n    bearing_damping:\n      deviation: 1.2\n";
        let e = launch(
            NodeSettings::default(),
            &args,
            &[("b.yaml".into(), bad.into())],
            &env,
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("b.yaml") && e.contains("bearing_damping.deviation") && e.contains("1.2"),
            "{e}"
        );
    }

    #[test]
    fn the_nodes_own_log_level_is_its_loggers() {
        let env = HashMap::new();
        let level = |args: &[&str]| {
            let argv: Vec<String> = std::iter::once("--ros-args")
                .chain(args.iter().copied())
                .map(String::from)
                .collect();
            let (_, ros) = split_ros_args(&argv);
            launch(
                NodeSettings::default(),
                &parse_ros_args(&ros).unwrap(),
                &[],
                &env,
            )
            .unwrap()
            .log
            .level
        };
        assert_eq!(level(&[]), LogLevel::Info);
        assert_eq!(
            level(&["--log-level", "gearbox_monitor:=warn"]),
            LogLevel::Warn
        );
        assert_eq!(level(&["--log-level", "other:=debug"]), LogLevel::Info);
        assert_eq!(
            level(&[
                "-r",
                "__ns:=/plant",
                "--log-level",
                "plant.gearbox_monitor:=error"
            ]),
            LogLevel::Error
        );
    }

    #[test]
    fn qos_overrides_are_accepted_and_reported_not_applied() {
        let file = "/**:\n  ros__parameters:\n    qos_overrides:\n      /shaft_speed:\n        subscription:\n          depth: 5\n";
        let (_, ros) = split_ros_args(&[
            "--ros-args".to_string(),
            "-p".into(),
            "qos_overrides./x.publisher.depth:=3".into(),
        ]);
        let l = launch(
            NodeSettings::default(),
            &parse_ros_args(&ros).unwrap(),
            &[("q.yaml".into(), file.into())],
            &HashMap::new(),
        )
        .unwrap();
        assert_eq!(
            l.not_applied,
            vec![
                "qos_overrides./shaft_speed.subscription.depth (q.yaml)".to_string(),
                "qos_overrides./x.publisher.depth (-p)".to_string()
            ]
        );
    }

    #[test]
    fn tiny_and_huge_values_are_shown_short_in_errors() {
        let env = HashMap::new();
        for (p, shown) in [
            ("alarm.margin:=-1e-300", "-1e-300"),
            ("mesh_stiffness.deviation:=-1e-300", "-1e-300"),
            ("stale_timeout:=1e300", "1e300"),
            ("max_speed:=-1e-300", "-1e-300"),
        ] {
            let (_, ros) = split_ros_args(&["--ros-args".to_string(), "-p".into(), p.into()]);
            let args = parse_ros_args(&ros).unwrap();
            let e = launch(NodeSettings::default(), &args, &[], &env)
                .unwrap_err()
                .to_string();
            assert!(e.contains(shown) && e.len() < 200, "{p}: {e}");
        }
    }
}
