//! The standard ROS 2 command-line arguments, parameter files and environment, parsed by us because
//! `ros2-client` does not: `--ros-args … [--]` with `--params-file F`, `-p name:=value`,
//! `-r __ns:=/x`, `-r __node:=n`, `-r from:=to`, `--log-level L`; the `ros__parameters` YAML format;
//! name resolution (`~/x` → `/<ns>/<node>/x`, `x` → `/<ns>/x`); and `ROS_DOMAIN_ID`,
//! `ROS_LOCALHOST_ONLY`, `ROS_AUTOMATIC_DISCOVERY_RANGE`.
//!
//! Everything here is pure: arguments, file text and the environment come in as values (the CLI
//! reads the real files and environment), so every rule is testable without DDS.

use std::collections::HashMap;
use std::path::PathBuf;

pub mod yaml_depth;

/// A parameter value, typed the way ROS 2 types YAML scalars and sequences.
#[derive(Debug, Clone, PartialEq)]
pub enum ParamValue {
    Bool(bool),
    Integer(i64),
    Double(f64),
    String(String),
    BoolArray(Vec<bool>),
    IntegerArray(Vec<i64>),
    DoubleArray(Vec<f64>),
    StringArray(Vec<String>),
}

impl ParamValue {
    /// The value as a double; integers widen. The node takes an integer for a floating-point
    /// parameter in every way it is set (`-p k:=1`, a parameter file, `ros2 param set k 1`), where
    /// rclcpp refuses it in every way.
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            ParamValue::Double(v) => Some(*v),
            ParamValue::Integer(v) => Some(*v as f64),
            _ => None,
        }
    }

    /// The type's name as ROS 2 says it (`rcl_interfaces/msg/ParameterType`, `ros2 param`).
    pub fn type_name(&self) -> &'static str {
        match self {
            ParamValue::Bool(_) => "bool",
            ParamValue::Integer(_) => "integer",
            ParamValue::Double(_) => "double",
            ParamValue::String(_) => "string",
            ParamValue::BoolArray(_) => "bool_array",
            ParamValue::IntegerArray(_) => "integer_array",
            ParamValue::DoubleArray(_) => "double_array",
            ParamValue::StringArray(_) => "string_array",
        }
    }
}

/// As `ros2 param get` shows a value: `true`, `1`, `0.5`, `'abc'`, `[1, 2]`.
impl std::fmt::Display for ParamValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        fn list<T>(
            f: &mut std::fmt::Formatter<'_>,
            v: &[T],
            one: impl Fn(&T) -> String,
        ) -> std::fmt::Result {
            let items: Vec<String> = v.iter().map(one).collect();
            write!(f, "[{}]", items.join(", "))
        }
        match self {
            ParamValue::Bool(b) => write!(f, "{b}"),
            ParamValue::Integer(i) => write!(f, "{i}"),
            ParamValue::Double(x) => write!(f, "{x:?}"),
            ParamValue::String(s) => write!(f, "'{s}'"),
            ParamValue::BoolArray(v) => list(f, v, |b| b.to_string()),
            ParamValue::IntegerArray(v) => list(f, v, |i| i.to_string()),
            ParamValue::DoubleArray(v) => list(f, v, |x| format!("{x:?}")),
            ParamValue::StringArray(v) => list(f, v, |s| format!("'{s}'")),
        }
    }
}

/// Why the ROS arguments, a parameter file or the environment were refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RosArgsError {
    #[error("ROS argument `{flag}` needs a value")]
    MissingValue { flag: String },
    #[error("ROS argument `{flag} {value}`: expected NAME:=VALUE")]
    NotAnAssignment { flag: String, value: String },
    #[error("ROS argument `{flag} {value}`: {reason}")]
    BadValue {
        flag: String,
        value: String,
        reason: String,
    },
    #[error("unknown ROS argument `{arg}` (known: --params-file, -p/--param, -r/--remap, --log-level, -e/--enclave, --[enable|disable]-{{rosout,stdout,external-lib}}-logs)")]
    Unknown { arg: String },
    #[error("parameter file {file}: {reason}")]
    ParamsFile { file: String, reason: String },
    #[error("environment variable {name}=`{value}`: {reason}")]
    Env {
        name: String,
        value: String,
        reason: String,
    },
    #[error("name `{name}`: {reason}")]
    BadName { name: String, reason: String },
}

/// A topic remapping `from:=to`, optionally restricted to one node (`node:from:=to`).
#[derive(Debug, Clone, PartialEq)]
pub struct Remap {
    /// Only for the node of this name, if given.
    pub node: Option<String>,
    pub from: String,
    pub to: String,
}

/// Severity of a log message, as rcutils and `rcl_interfaces/msg/Log` number them.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum LogLevel {
    Debug = 10,
    #[default]
    Info = 20,
    Warn = 30,
    Error = 40,
    Fatal = 50,
}

impl LogLevel {
    pub const ALL: [LogLevel; 5] = [
        LogLevel::Debug,
        LogLevel::Info,
        LogLevel::Warn,
        LogLevel::Error,
        LogLevel::Fatal,
    ];

    /// The name rcutils uses (`--log-level warn`, `rqt_console`).
    pub fn name(self) -> &'static str {
        match self {
            LogLevel::Debug => "debug",
            LogLevel::Info => "info",
            LogLevel::Warn => "warn",
            LogLevel::Error => "error",
            LogLevel::Fatal => "fatal",
        }
    }

    /// The value of `rcl_interfaces/msg/Log.level`.
    pub fn code(self) -> u8 {
        self as u8
    }

    /// `--log-level` as rcl reads it: a severity name in any case (`warning` too), or
    /// `LOGGER:=SEVERITY` for one logger (this node's logger is its name).
    pub fn parse(value: &str) -> Option<LogLevel> {
        let v = value.to_ascii_lowercase();
        let v = if v == "warning" {
            "warn".to_string()
        } else {
            v
        };
        LogLevel::ALL.into_iter().find(|l| l.name() == v)
    }
}

/// The node's logging, from `--log-level` and `--[enable|disable]-{rosout,stdout}-logs`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LogSettings {
    /// Least severity logged.
    pub level: LogLevel,
    /// Log to `/rosout`.
    pub rosout: bool,
    /// Log to stderr (rcutils' "stdout" logs go to stderr too).
    pub stderr: bool,
}

impl Default for LogSettings {
    fn default() -> Self {
        LogSettings {
            level: LogLevel::Info,
            rosout: true,
            stderr: true,
        }
    }
}

/// What `--ros-args` said. Parameters keep command-line order (later wins).
#[derive(Debug, Clone, PartialEq)]
pub struct RosArgs {
    /// `-r __node:=NAME`.
    pub node_name: Option<String>,
    /// `-r __ns:=/NS`.
    pub namespace: Option<String>,
    pub remaps: Vec<Remap>,
    /// `--params-file F`, in order.
    pub params_files: Vec<PathBuf>,
    /// `-p name:=value`, in order.
    pub params: Vec<(String, ParamValue)>,
    /// `--log-level L`: the least severity logged (default info).
    pub log_level: LogLevel,
    /// `--log-level NAME:=L`: the level of one logger (the node's own, by its logger name, or
    /// `rustdds`, RustDDS's records: src/host/dds_log.rs), in order (later wins).
    pub logger_levels: Vec<(String, LogLevel)>,
    /// `--disable-rosout-logs` turns this off.
    pub rosout_logs: bool,
    /// `--disable-stdout-logs` turns this off.
    pub stdout_logs: bool,
    /// `-e/--enclave E`: the security enclave (an absolute name).
    pub enclave: Option<String>,
}

/// The logger name of a node: `/plant/gearbox_monitor` → `plant.gearbox_monitor`.
pub fn logger_name(fqn: &str) -> String {
    fqn.trim_start_matches('/').replace('/', ".")
}

impl RosArgs {
    /// The least severity that logger `name` logs: its own `--log-level NAME:=L` (the last one
    /// given), else `--log-level L`, as rcl reads them.
    pub fn level_of(&self, name: &str) -> LogLevel {
        self.logger_levels
            .iter()
            .rev()
            .find(|(n, _)| n == name)
            .map_or(self.log_level, |(_, l)| *l)
    }

    /// The level given to logger `name` itself, if any.
    pub fn own_level_of(&self, name: &str) -> Option<LogLevel> {
        self.logger_levels
            .iter()
            .rev()
            .find(|(n, _)| n == name)
            .map(|(_, l)| *l)
    }
}

impl Default for RosArgs {
    fn default() -> Self {
        RosArgs {
            node_name: None,
            namespace: None,
            remaps: Vec::new(),
            params_files: Vec::new(),
            params: Vec::new(),
            log_level: LogLevel::default(),
            logger_levels: Vec::new(),
            rosout_logs: true,
            stdout_logs: true,
            enclave: None,
        }
    }
}

/// Splits a command line into the application's own arguments and the contents of all
/// `--ros-args … [--]` blocks (there may be several; a block ends at `--` or at the end).
pub fn split_ros_args(args: &[String]) -> (Vec<String>, Vec<String>) {
    let (mut app, mut ros) = (Vec::new(), Vec::new());
    let mut in_ros = false;
    for a in args {
        match (in_ros, a.as_str()) {
            (false, "--ros-args") => in_ros = true,
            (true, "--ros-args") => {}
            (true, "--") => in_ros = false,
            (true, _) => ros.push(a.clone()),
            (false, _) => app.push(a.clone()),
        }
    }
    (app, ros)
}

/// Parses the contents of `--ros-args` blocks (see [`split_ros_args`]).
pub fn parse_ros_args(args: &[String]) -> Result<RosArgs, RosArgsError> {
    let mut out = RosArgs::default();
    let mut it = args.iter();
    while let Some(flag) = it.next() {
        let mut value = || {
            it.next()
                .cloned()
                .ok_or_else(|| RosArgsError::MissingValue { flag: flag.clone() })
        };
        match flag.as_str() {
            "--params-file" => out.params_files.push(PathBuf::from(value()?)),
            "-p" | "--param" => {
                let v = value()?;
                let (name, text) = assignment(flag, &v)?;
                let pv = parse_yaml_value(text).map_err(|reason| RosArgsError::BadValue {
                    flag: flag.clone(),
                    value: v.clone(),
                    reason,
                })?;
                out.params.push((name.to_string(), pv));
            }
            "-r" | "--remap" => {
                let v = value()?;
                let (lhs, to) = assignment(flag, &v)?;
                let (node, from) = match lhs.split_once(':') {
                    Some((n, f)) => (Some(n.to_string()), f),
                    None => (None, lhs),
                };
                let bad = |reason: &str| RosArgsError::BadValue {
                    flag: flag.clone(),
                    value: v.clone(),
                    reason: reason.into(),
                };
                match from {
                    "__ns" => {
                        if !to.starts_with('/') {
                            return Err(bad("a namespace must be absolute (start with /)"));
                        }
                        check_name(to).map_err(|r| bad(&r))?;
                        out.namespace = Some(to.to_string());
                    }
                    "__node" | "__name" => {
                        if to.is_empty() || to.contains('/') || !valid_token(to) {
                            return Err(bad(
                                "a node name is one token of letters, digits and _ not starting with a digit",
                            ));
                        }
                        out.node_name = Some(to.to_string());
                    }
                    _ => {
                        check_name(from).map_err(|r| bad(&r))?;
                        check_name(to).map_err(|r| bad(&r))?;
                        out.remaps.push(Remap {
                            node,
                            from: from.to_string(),
                            to: to.to_string(),
                        });
                    }
                }
            }
            "--log-level" => {
                let v = value()?;
                let bad = || RosArgsError::BadValue {
                    flag: flag.clone(),
                    value: v.clone(),
                    reason:
                        "expected a severity (debug, info, warn, error, fatal) or LOGGER:=SEVERITY"
                            .into(),
                };
                match v.split_once(":=") {
                    Some((logger, level)) => {
                        let l = LogLevel::parse(level).ok_or_else(bad)?;
                        if logger.is_empty() {
                            return Err(bad());
                        }
                        out.logger_levels.push((logger.to_string(), l));
                    }
                    None => out.log_level = LogLevel::parse(&v).ok_or_else(bad)?,
                }
            }
            "-e" | "--enclave" => {
                let v = value()?;
                if !v.starts_with('/') {
                    return Err(RosArgsError::BadValue {
                        flag: flag.clone(),
                        value: v,
                        reason: "an enclave is an absolute name (starts with /)".into(),
                    });
                }
                out.enclave = Some(v);
            }
            "--enable-rosout-logs" => out.rosout_logs = true,
            "--disable-rosout-logs" => out.rosout_logs = false,
            "--enable-stdout-logs" => out.stdout_logs = true,
            "--disable-stdout-logs" => out.stdout_logs = false,
            "--enable-external-lib-logs" | "--disable-external-lib-logs" => {}
            other => {
                return Err(RosArgsError::Unknown {
                    arg: other.to_string(),
                })
            }
        }
    }
    Ok(out)
}

fn assignment<'a>(flag: &str, v: &'a str) -> Result<(&'a str, &'a str), RosArgsError> {
    match v.split_once(":=") {
        Some((n, val)) if !n.is_empty() => Ok((n, val)),
        _ => Err(RosArgsError::NotAnAssignment {
            flag: flag.to_string(),
            value: v.to_string(),
        }),
    }
}

fn valid_token(t: &str) -> bool {
    !t.is_empty()
        && !t.starts_with(|c: char| c.is_ascii_digit())
        && t.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// A topic or namespace name: tokens separated by `/`, optionally starting with `/` or `~/`.
fn check_name(n: &str) -> Result<(), String> {
    let body = n
        .strip_prefix("~/")
        .or_else(|| n.strip_prefix('/'))
        .unwrap_or(n);
    if n == "/" || n == "~" {
        return Ok(());
    }
    if body.is_empty() || body.split('/').any(|t| !valid_token(t)) {
        return Err(
            "names are /-separated tokens of letters, digits and _ (a token may not start with a digit)"
                .into(),
        );
    }
    Ok(())
}

/// Types a scalar or sequence the way ROS 2 does for `-p` and parameter files (YAML rules).
pub fn parse_yaml_value(text: &str) -> Result<ParamValue, String> {
    yaml_depth::check(text).map_err(|e| e.to_string())?;
    let v: serde_yaml_ng::Value =
        serde_yaml_ng::from_str(text).map_err(|e| format!("not a YAML value: {e}"))?;
    yaml_to_param(&v)
}

/// A YAML value as a parameter value (as a `ros__parameters` file gives it).
pub fn yaml_to_param(v: &serde_yaml_ng::Value) -> Result<ParamValue, String> {
    use serde_yaml_ng::Value as Y;
    Ok(match v {
        Y::Bool(b) => ParamValue::Bool(*b),
        Y::Number(n) => match n.as_i64() {
            Some(i) => ParamValue::Integer(i),
            None => ParamValue::Double(n.as_f64().ok_or("number out of range")?),
        },
        Y::String(s) => ParamValue::String(s.clone()),
        Y::Sequence(items) => {
            let typed: Vec<ParamValue> =
                items.iter().map(yaml_to_param).collect::<Result<_, _>>()?;
            let all = |f: fn(&ParamValue) -> bool| typed.iter().all(f);
            if typed.is_empty() {
                return Err("an empty sequence has no type".into());
            } else if all(|p| matches!(p, ParamValue::Bool(_))) {
                ParamValue::BoolArray(
                    typed
                        .iter()
                        .map(|p| matches!(p, ParamValue::Bool(true)))
                        .collect(),
                )
            } else if all(|p| matches!(p, ParamValue::Integer(_))) {
                ParamValue::IntegerArray(
                    typed
                        .iter()
                        .map(|p| {
                            if let ParamValue::Integer(i) = p {
                                *i
                            } else {
                                0
                            }
                        })
                        .collect(),
                )
            } else if all(|p| matches!(p, ParamValue::Double(_))) {
                ParamValue::DoubleArray(typed.iter().filter_map(ParamValue::as_f64).collect())
            } else if all(|p| matches!(p, ParamValue::String(_))) {
                ParamValue::StringArray(
                    typed
                        .iter()
                        .map(|p| {
                            if let ParamValue::String(s) = p {
                                s.clone()
                            } else {
                                String::new()
                            }
                        })
                        .collect(),
                )
            } else {
                return Err("sequence elements must all have the same type".into());
            }
        }
        Y::Null => return Err("null is not a parameter value".into()),
        Y::Mapping(_) => return Err("a mapping is not a parameter value".into()),
        Y::Tagged(t) => yaml_to_param(&t.value)?,
    })
}

/// The parameters that a `ros__parameters` YAML file assigns to the node `node_fqn`
/// (e.g. `/plant/gearbox_monitor`). Keys may be fully qualified (`/plant/gearbox_monitor`), relative
/// to the root (`gearbox_monitor` = `/gearbox_monitor`), nested namespaces (`plant: {gearbox_monitor:
/// {ros__parameters: …}}`) or wildcards (`/**` any number of tokens, `*` exactly one). Nested
/// parameter maps flatten to dotted names. Wildcard entries apply first, exact ones override them;
/// within each group, file order.
pub fn parse_params_file(
    file: &str,
    text: &str,
    node_fqn: &str,
) -> Result<Vec<(String, ParamValue)>, RosArgsError> {
    use serde_yaml_ng::Value as Y;
    let err = |reason: String| RosArgsError::ParamsFile {
        file: file.to_string(),
        reason,
    };
    yaml_depth::check(text).map_err(|e| err(e.to_string()))?;
    let root: Y = serde_yaml_ng::from_str(text).map_err(|e| err(format!("not YAML: {e}")))?;
    // Collect (node pattern, parameter map) pairs.
    let mut entries: Vec<(String, &serde_yaml_ng::Mapping)> = Vec::new();
    fn walk<'a>(
        prefix: &str,
        v: &'a Y,
        out: &mut Vec<(String, &'a serde_yaml_ng::Mapping)>,
    ) -> Result<(), String> {
        let Y::Mapping(m) = v else {
            return Err(format!(
                "`{prefix}` must map to `ros__parameters:` or to nodes"
            ));
        };
        for (k, child) in m {
            let k = k
                .as_str()
                .ok_or_else(|| format!("key {k:?} under `{prefix}` is not a string"))?;
            if k == "ros__parameters" {
                let Y::Mapping(p) = child else {
                    return Err(format!("`{prefix}/ros__parameters` is not a mapping"));
                };
                out.push((prefix.to_string(), p));
            } else {
                let k = k.trim_matches('/');
                walk(&format!("{prefix}/{k}"), child, out)?;
            }
        }
        Ok(())
    }
    walk("", &root, &mut entries).map_err(err)?;
    if entries.is_empty() {
        return Err(err("no `ros__parameters` section".into()));
    }
    let mut wild = Vec::new();
    let mut exact = Vec::new();
    for (pattern, params) in entries {
        let is_wild = pattern.contains('*');
        if !node_pattern_matches(&pattern, node_fqn) {
            continue;
        }
        let mut flat = Vec::new();
        flatten("", params, &mut flat).map_err(|r| err(format!("{pattern}: {r}")))?;
        if is_wild { &mut wild } else { &mut exact }.extend(flat);
    }
    wild.extend(exact);
    Ok(wild)
}

fn flatten(
    prefix: &str,
    m: &serde_yaml_ng::Mapping,
    out: &mut Vec<(String, ParamValue)>,
) -> Result<(), String> {
    for (k, v) in m {
        let k = k
            .as_str()
            .ok_or_else(|| format!("parameter key {k:?} is not a string"))?;
        let name = if prefix.is_empty() {
            k.to_string()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            serde_yaml_ng::Value::Mapping(sub) => flatten(&name, sub, out)?,
            _ => out.push((
                name.clone(),
                yaml_to_param(v).map_err(|r| format!("`{name}`: {r}"))?,
            )),
        }
    }
    Ok(())
}

/// Does the node-name pattern (tokens, `*` = one token, `**` = any number) match the FQN?
fn node_pattern_matches(pattern: &str, fqn: &str) -> bool {
    fn m(p: &[&str], n: &[&str]) -> bool {
        match (p.first(), n.first()) {
            (None, None) => true,
            (Some(&"**"), _) => m(&p[1..], n) || (!n.is_empty() && m(p, &n[1..])),
            (Some(&"*"), Some(_)) => m(&p[1..], &n[1..]),
            (Some(a), Some(b)) if a == b => m(&p[1..], &n[1..]),
            _ => false,
        }
    }
    let toks = |s: &str| -> Vec<String> {
        s.split('/')
            .filter(|t| !t.is_empty())
            .map(String::from)
            .collect()
    };
    let (p, n) = (toks(pattern), toks(fqn));
    let p: Vec<&str> = p.iter().map(String::as_str).collect();
    let n: Vec<&str> = n.iter().map(String::as_str).collect();
    m(&p, &n)
}

/// Resolves topic names for one node: `~/x` → `/<ns>/<node>/x`, relative `x` → `/<ns>/x`, then
/// applies remaps (whose both sides are resolved the same way before matching).
#[derive(Debug, Clone, PartialEq)]
pub struct NameResolver {
    /// Absolute namespace, `/` for the root [-].
    pub namespace: String,
    pub node_name: String,
    remaps: Vec<(String, String)>,
}

impl NameResolver {
    /// The node's name and namespace: the defaults unless `--ros-args` remapped them.
    pub fn new(default_node: &str, default_ns: &str, args: &RosArgs) -> Self {
        let node_name = args
            .node_name
            .clone()
            .unwrap_or_else(|| default_node.into());
        let mut namespace = args.namespace.clone().unwrap_or_else(|| default_ns.into());
        if !namespace.starts_with('/') {
            namespace.insert(0, '/');
        }
        if namespace.len() > 1 && namespace.ends_with('/') {
            namespace.pop();
        }
        let mut r = NameResolver {
            namespace,
            node_name,
            remaps: Vec::new(),
        };
        let remaps = args
            .remaps
            .iter()
            .filter(|m| m.node.as_deref().is_none_or(|n| n == r.node_name))
            .map(|m| (r.expand(&m.from), r.expand(&m.to)))
            .collect();
        r.remaps = remaps;
        r
    }

    /// The node's fully qualified name, e.g. `/plant/gearbox_monitor`.
    pub fn fqn(&self) -> String {
        if self.namespace == "/" {
            format!("/{}", self.node_name)
        } else {
            format!("{}/{}", self.namespace, self.node_name)
        }
    }

    /// Expansion without remapping.
    pub fn expand(&self, name: &str) -> String {
        if let Some(rest) = name.strip_prefix("~/") {
            format!("{}/{rest}", self.fqn())
        } else if name == "~" {
            self.fqn()
        } else if name.starts_with('/') {
            name.to_string()
        } else if self.namespace == "/" {
            format!("/{name}")
        } else {
            format!("{}/{name}", self.namespace)
        }
    }

    /// The absolute topic name for `name` after expansion and the first matching remap.
    pub fn resolve(&self, name: &str) -> String {
        let e = self.expand(name);
        self.remaps
            .iter()
            .find(|(from, _)| *from == e)
            .map_or(e, |(_, to)| to.clone())
    }
}

/// `ROS_AUTOMATIC_DISCOVERY_RANGE`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DiscoveryRange {
    /// Only this machine (loopback).
    Localhost,
    /// The local subnet (the DDS default).
    Subnet,
    /// No automatic discovery. We treat it as localhost only (nothing leaves the machine).
    Off,
    SystemDefault,
}

/// What the ROS environment variables ask for.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RosEnv {
    /// DDS domain, 0–232 [-].
    pub domain_id: u16,
    pub discovery_range: DiscoveryRange,
    /// `ROS_STATIC_PEERS`: the hosts (addresses or names, as given) to announce to by unicast
    /// besides the automatic discovery, unless that is `OFF`.
    pub static_peers: Vec<String>,
}

impl RosEnv {
    /// Highest domain id ROS 2 allows on every platform (port arithmetic of the RTPS spec).
    pub const MAX_DOMAIN_ID: u16 = 232;

    /// Reads the variables from `env` (the CLI passes the process environment). Empty values count
    /// as unset. `ROS_AUTOMATIC_DISCOVERY_RANGE` wins over the older `ROS_LOCALHOST_ONLY`.
    pub fn from_vars(env: &HashMap<String, String>) -> Result<Self, RosArgsError> {
        let get = |k: &str| env.get(k).map(|s| s.trim()).filter(|s| !s.is_empty());
        let bad = |name: &str, value: &str, reason: &str| RosArgsError::Env {
            name: name.into(),
            value: value.into(),
            reason: reason.into(),
        };
        let domain_id = match get("ROS_DOMAIN_ID") {
            None => 0,
            Some(v) => match v.parse::<u16>() {
                Ok(d) if d <= Self::MAX_DOMAIN_ID => d,
                _ => return Err(bad("ROS_DOMAIN_ID", v, "must be an integer 0–232")),
            },
        };
        let localhost_only = match get("ROS_LOCALHOST_ONLY") {
            None | Some("0") => false,
            Some("1") => true,
            Some(v) => return Err(bad("ROS_LOCALHOST_ONLY", v, "must be 0 or 1")),
        };
        let discovery_range = match get("ROS_AUTOMATIC_DISCOVERY_RANGE") {
            Some(v) => match v.to_ascii_uppercase().as_str() {
                "LOCALHOST" => DiscoveryRange::Localhost,
                "SUBNET" => DiscoveryRange::Subnet,
                "OFF" => DiscoveryRange::Off,
                "SYSTEM_DEFAULT" => DiscoveryRange::SystemDefault,
                _ => {
                    return Err(bad(
                        "ROS_AUTOMATIC_DISCOVERY_RANGE",
                        v,
                        "must be LOCALHOST, SUBNET, OFF or SYSTEM_DEFAULT",
                    ))
                }
            },
            None if localhost_only => DiscoveryRange::Localhost,
            None => DiscoveryRange::SystemDefault,
        };
        // Semicolon-separated, as rcl splits it; an entry with a space or a port is refused
        // (an address or a host name only).
        let mut static_peers = Vec::new();
        for p in get("ROS_STATIC_PEERS").unwrap_or("").split(';') {
            let p = p.trim();
            if p.is_empty() {
                continue;
            }
            let ip_like = p.parse::<std::net::IpAddr>().is_ok();
            let host_like = p
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '.');
            if !(ip_like || host_like) {
                return Err(bad(
                    "ROS_STATIC_PEERS",
                    p,
                    "each entry must be an IP address or a host name (entries separated by ';')",
                ));
            }
            static_peers.push(p.to_string());
        }
        Ok(RosEnv {
            domain_id,
            discovery_range,
            static_peers,
        })
    }

    /// Must the participant stay on loopback?
    pub fn localhost_only(&self) -> bool {
        matches!(
            self.discovery_range,
            DiscoveryRange::Localhost | DiscoveryRange::Off
        )
    }
}

#[cfg(test)]
mod tests;
