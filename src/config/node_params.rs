//! What the node's declared parameters mean, for `describe_parameters` (`ros2 param describe`,
//! rqt_reconfigure): a description with the unit, the constraints a range cannot say, whether the
//! parameter is read-only, and the numeric range. The ranges are the one source of truth for what
//! a numeric parameter may be: [`NodeSettings::validate`](super::node::NodeSettings::validate)
//! (and so `apply_param`, the config file, `-p` and parameter files) refuses a value outside them
//! through [`check_range`], so what the node advertises and what it accepts cannot disagree.
//!
//! Read-only parameters take effect at start-up only (the message type of a subscription, the
//! alarm journal opened once): they are set with `--ros-args -p`, a parameter file or the config
//! file, and the parameter services refuse to change them.
//!
//! Pure: no ROS types (the node's services in `host::params` turn these into
//! `rcl_interfaces/msg/ParameterDescriptor`).

use super::budget::{show, MAX_DURATION_S};
use super::node::SettingsError;
use crate::ros_args::ParamValue;

/// A numeric range as `rcl_interfaces` has it: closed, `from <= to`; `step` 0 = any value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ParamRange {
    None,
    Float { from: f64, to: f64, step: f64 },
    Integer { from: i64, to: i64, step: i64 },
}

impl ParamRange {
    /// Whether `value` lies in the range (a non-numeric value only in `None`). NaN lies in none.
    pub fn contains(&self, value: &ParamValue) -> bool {
        match (*self, value) {
            (ParamRange::None, _) => true,
            (ParamRange::Float { from, to, step }, v) => v.as_f64().is_some_and(|x| {
                (from..=to).contains(&x) && (step == 0.0 || on_step(x - from, step))
            }),
            (ParamRange::Integer { from, to, step }, ParamValue::Integer(i)) => {
                (from..=to).contains(i) && (step == 0 || (i - from) % step == 0)
            }
            (ParamRange::Integer { .. }, _) => false,
        }
    }

    /// `[from, to]` (with the step when there is one); empty for `None`.
    pub fn show(&self) -> String {
        match *self {
            ParamRange::None => String::new(),
            ParamRange::Float {
                from,
                to,
                step: 0.0,
            } => {
                format!("[{}, {}]", show(from), show(to))
            }
            ParamRange::Float { from, to, step } => {
                format!("[{}, {}] in steps of {}", show(from), show(to), show(step))
            }
            ParamRange::Integer { from, to, step: 0 } => format!("[{from}, {to}]"),
            ParamRange::Integer { from, to, step } => {
                format!("[{from}, {to}] in steps of {step}")
            }
        }
    }
}

/// rclcpp's test for a value on a step of a floating-point range: within 1e-9 relative.
fn on_step(offset: f64, step: f64) -> bool {
    let n = (offset / step).round();
    (offset - n * step).abs() <= 1e-9 * step.abs().max(offset.abs())
}

/// What `describe_parameters` says of one parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamDescriptor {
    pub name: String,
    /// What it does, with the unit in brackets at the end for a numeric one (SI, as the value).
    pub description: String,
    /// What the range cannot say: the allowed strings, special values.
    pub additional_constraints: String,
    /// Takes effect at start-up only; the parameter services refuse to change it.
    pub read_only: bool,
    pub range: ParamRange,
}

/// One row of the table.
struct Entry {
    name: &'static str,
    text: &'static str,
    /// The unit of a numeric parameter (`-` for a dimensionless one).
    unit: Option<&'static str>,
    constraints: &'static str,
    read_only: bool,
    range: ParamRange,
}

const fn float(from: f64, to: f64) -> ParamRange {
    ParamRange::Float {
        from,
        to,
        step: 0.0,
    }
}

/// A duration: from `from` to the budget of any duration (one day) [s].
const fn duration(from: f64) -> ParamRange {
    float(from, MAX_DURATION_S)
}

/// An uncertain parameter's scale: a factor on the configured nominal [-].
const SCALE: ParamRange = float(0.01, 100.0);
/// An uncertain parameter's deviation coefficient ξ: the box is scale·(1 ± ξ), open at ξ → 0
/// for the stiffnesses and the damping; 1e-6 and 0.99 are the bounds the calibration clamps a
/// posterior's ξ to before publishing it [-].
const DEVIATION: ParamRange = float(1e-6, 0.99);

const fn text(name: &'static str, text: &'static str, constraints: &'static str) -> Entry {
    Entry {
        name,
        text,
        unit: None,
        constraints,
        read_only: false,
        range: ParamRange::None,
    }
}

const fn number(
    name: &'static str,
    text: &'static str,
    unit: &'static str,
    range: ParamRange,
) -> Entry {
    Entry {
        name,
        text,
        unit: Some(unit),
        constraints: "",
        read_only: false,
        range,
    }
}

const fn start_up(e: Entry) -> Entry {
    Entry {
        read_only: true,
        ..e
    }
}

const fn with(e: Entry, constraints: &'static str) -> Entry {
    Entry { constraints, ..e }
}

/// Every declared parameter of [`NodeSettings::to_params`](super::node::NodeSettings::to_params).
const TABLE: &[Entry] = &[
    text(
        "hardware_id",
        "hardware_id of the node's /diagnostics statuses",
        "any text",
    ),
    text(
        "speed_unit",
        "Unit of a std_msgs/Float64 shaft_speed (REP 103 says rad/s; some plants publish r/min)",
        "\"rad_per_s\" or \"rpm\"; a gearbox_monitor_msgs/ShaftSpeed is always rad/s",
    ),
    start_up(text(
        "speed_type",
        "Message type on shaft_speed: std_msgs/Float64 (a prediction is stamped on arrival) or \
         gearbox_monitor_msgs/ShaftSpeed (it carries the sample's stamp)",
        "\"float64\" or \"stamped\"; read-only: the subscription is made at start-up",
    )),
    start_up(text(
        "measurement_type",
        "Message type on vibration/measured: std_msgs/Float64 or gearbox_monitor_msgs/Measurement",
        "\"float64\" or \"stamped\"; read-only: the subscription is made at start-up",
    )),
    text(
        "use_sim_time",
        "use /clock (rosgraph_msgs/Clock) as the node's time instead of the system clock",
        "true or false",
    ),
    number(
        "max_speed",
        "Speeds above this are refused as absurd",
        "rad/s",
        float(0.1, 1.0e5),
    ),
    number(
        "diagnostics_period",
        "Period of /diagnostics",
        "s",
        duration(0.01),
    ),
    number(
        "stale_timeout",
        "An input silent for longer is stale (WARN in /diagnostics)",
        "s",
        duration(0.01),
    ),
    number(
        "alarm.margin",
        "Alarm threshold = the band's upper bound × (1 + margin)",
        "-",
        float(0.0, 10.0),
    ),
    with(
        number(
            "alarm.absolute_limit",
            "Cap on the alarm threshold of the measured amplitude; 0 = no cap",
            "m",
            float(0.0, 0.01),
        ),
        "0 = no cap; otherwise the threshold is min(upper·(1 + margin), absolute_limit)",
    ),
    number(
        "alarm.on_delay",
        "An exceedance must last this long to raise the alarm",
        "s",
        duration(0.0),
    ),
    number(
        "alarm.off_delay",
        "The amplitude must stay below the clear level this long to clear the alarm",
        "s",
        duration(0.0),
    ),
    number(
        "alarm.hysteresis",
        "Clear level = threshold × (1 − hysteresis)",
        "-",
        float(0.0, 0.9),
    ),
    text(
        "alarm.latching",
        "A raised alarm stays asserted until acknowledged on ~/acknowledge (std_msgs/Empty)",
        "true or false",
    ),
    text(
        "calibration.commissioning",
        "Commissioning: off = serve the calibration in force (or the prior band); learn = gather \
         healthy samples and calibrate when the data requirements are met",
        "\"off\" or \"learn\"",
    ),
    text(
        "calibration.uncalibrated_alarm",
        "The alarm while no calibration is in force: armed on the prior band, or disarmed",
        "\"prior\" or \"disarmed\"",
    ),
    text(
        "calibration.file",
        "Calibration file: loaded at start-up and when set, written at every calibration",
        "a file path, or empty for none",
    ),
    text(
        "detection.enabled",
        "The early warning: a two-sided CUSUM on the residual of each measurement (~/alert)",
        "true or false",
    ),
    number(
        "detection.false_alarm_interval",
        "Mean operating time between false early warnings of one channel, at detection.sample_rate; \
         sets the CUSUM's threshold (31557600 s: one year)",
        "s",
        float(60.0, 3.2e9),
    ),
    number(
        "detection.coverage",
        "Coverage of the band of the measurement in ~/prediction (measurement_lower/upper)",
        "-",
        float(0.5, 0.9999),
    ),
    text(
        "diagnosis.enabled",
        "The diagnosis of each change the early warning raises (~/diagnosis)",
        "true or false",
    ),
    number(
        "diagnosis.update_interval",
        "Time between diagnoses of a change in force, as data come in",
        "s",
        duration(0.1),
    ),
    start_up(text(
        "journal_file",
        "Alarm journal: every alarm transition and acknowledgement appended, read at start-up to \
         hold a latch across a restart",
        "a file path, or empty for none; read-only: the journal is opened at start-up",
    )),
    with(
        number(
            "excitation.scale",
            "Factor on the configured load (response.excitation)",
            "-",
            SCALE,
        ),
        "the prior box is scale·(1 ± deviation)",
    ),
    with(
        number(
            "excitation.deviation",
            "Deviation coefficient ξ of the load factor; 0 takes the load as known",
            "-",
            float(0.0, 0.99),
        ),
        "0 ≤ ξ < 1; the prior box is scale·(1 ± ξ)",
    ),
    number(
        "mesh_stiffness.scale",
        "Factor on the configured mesh stiffness",
        "-",
        SCALE,
    ),
    with(
        number(
            "mesh_stiffness.deviation",
            "Deviation coefficient ξ of the mesh stiffness",
            "-",
            DEVIATION,
        ),
        "0 < ξ < 1; the box is scale·(1 ± ξ)",
    ),
    number(
        "bearing_stiffness.scale",
        "Factor on the configured bearing stiffnesses",
        "-",
        SCALE,
    ),
    with(
        number(
            "bearing_stiffness.deviation",
            "Deviation coefficient ξ of the bearing stiffnesses",
            "-",
            DEVIATION,
        ),
        "0 < ξ < 1; the box is scale·(1 ± ξ)",
    ),
    number(
        "bearing_damping.scale",
        "Factor on the configured bearing damping",
        "-",
        SCALE,
    ),
    with(
        number(
            "bearing_damping.deviation",
            "Deviation coefficient ξ of the bearing damping",
            "-",
            DEVIATION,
        ),
        "0 < ξ < 1; the box is scale·(1 ± ξ)",
    ),
];

fn entry(name: &str) -> Option<&'static Entry> {
    TABLE.iter().find(|e| e.name == name)
}

/// The names the table describes, in its order.
pub fn names() -> impl Iterator<Item = &'static str> {
    TABLE.iter().map(|e| e.name)
}

/// The descriptor of a declared parameter; `None` for a name the node does not declare.
pub fn describe(name: &str) -> Option<ParamDescriptor> {
    entry(name).map(|e| ParamDescriptor {
        name: e.name.into(),
        description: match e.unit {
            Some(u) => format!("{} [{u}]", e.text),
            None => e.text.into(),
        },
        additional_constraints: e.constraints.into(),
        read_only: e.read_only,
        range: e.range,
    })
}

/// Whether the parameter services must refuse to change `name`.
pub fn is_read_only(name: &str) -> bool {
    entry(name).is_some_and(|e| e.read_only)
}

/// Checks `value` against the range of `name`. A name without a range (or unknown here) passes:
/// the range is the only thing checked. The error names the parameter, the value and the range.
pub fn check_range(name: &str, value: &ParamValue) -> Result<(), SettingsError> {
    let Some(e) = entry(name) else {
        return Ok(());
    };
    if e.range.contains(value) {
        return Ok(());
    }
    Err(SettingsError::Invalid {
        name: name.into(),
        value: match value.as_f64() {
            Some(x) => show(x),
            None => value.to_string(),
        },
        reason: format!(
            "outside its range {} [{}] (as describe_parameters advertises)",
            e.range.show(),
            e.unit.unwrap_or("-")
        ),
    })
}

/// What `rcl_interfaces/srv/ListParameters` answers, as rclcpp does: with no `prefixes`, the
/// names with fewer than `depth` separators (`.`; `depth` 0 = unlimited); otherwise the names
/// equal to a prefix or under `prefix.` within `depth` further levels. Also the distinct
/// namespaces (up to the last `.`) of the names listed. `names` in the order to list them.
pub fn list<'a>(
    names: impl IntoIterator<Item = &'a str>,
    prefixes: &[String],
    depth: u64,
) -> (Vec<String>, Vec<String>) {
    let within = |s: &str| depth == 0 || (s.matches('.').count() as u64) < depth;
    let (mut listed, mut spaces) = (Vec::new(), Vec::<String>::new());
    for name in names {
        let all = prefixes.is_empty() && within(name);
        let under = prefixes.iter().any(|p| {
            name == p
                || name
                    .strip_prefix(p.as_str())
                    .is_some_and(|rest| rest.starts_with('.') && within(rest))
        });
        if all || under {
            listed.push(name.to_string());
            if let Some((space, _)) = name.rsplit_once('.') {
                if !spaces.iter().any(|s| s == space) {
                    spaces.push(space.to_string());
                }
            }
        }
    }
    (listed, spaces)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::node::NodeSettings;
    use crate::config::uncertain::{ParamSetting, UncertainParameter};

    #[test]
    fn every_declared_parameter_is_described_and_its_default_in_range() {
        let declared: Vec<(String, ParamValue)> = NodeSettings::default().to_params();
        let names: Vec<&str> = declared.iter().map(|(n, _)| n.as_str()).collect();
        for n in super::names() {
            assert!(names.contains(&n), "{n} is described but not declared");
        }
        assert!(names.contains(&"use_sim_time"));
        for (n, v) in &declared {
            let d = describe(n).unwrap_or_else(|| panic!("{n} has no descriptor"));
            assert_eq!(&d.name, n);
            assert!(!d.description.is_empty(), "{n}");
            assert!(
                d.range.contains(v),
                "{n}: default {v:?} outside {:?}",
                d.range
            );
            match (v, d.range) {
                (ParamValue::Double(_), ParamRange::Float { from, to, step }) => {
                    assert!(from <= to && step == 0.0, "{n}");
                    assert!(
                        d.description.ends_with(']'),
                        "{n}: no unit in {}",
                        d.description
                    );
                }
                (ParamValue::Double(_), r) => panic!("{n}: a double without a range ({r:?})"),
                (_, ParamRange::None) => {}
                (_, r) => panic!("{n}: a range {r:?} for a non-numeric value"),
            }
        }
        assert!(describe("surrogate.degree").is_none());
    }

    /// The range and what apply_param accepts are the same set: both ends accepted, the floats
    /// just outside them refused with the name (and the range) in the error.
    #[test]
    fn apply_param_accepts_the_range_and_refuses_just_outside_it() {
        let mut checked = 0;
        for (n, _) in NodeSettings::default().to_params() {
            let Some(ParamRange::Float { from, to, .. }) = describe(&n).map(|d| d.range) else {
                continue;
            };
            for x in [from, to] {
                let mut s = NodeSettings::default();
                s.apply_param(&n, &ParamValue::Double(x))
                    .unwrap_or_else(|e| panic!("{n} = {x} (an end of its range): {e}"));
            }
            for x in [from.next_down(), to.next_up()] {
                let mut s = NodeSettings::default();
                let before = s.clone();
                let e = s
                    .apply_param(&n, &ParamValue::Double(x))
                    .unwrap_err()
                    .to_string();
                assert!(e.contains(&n), "{n} = {x}: {e}");
                assert_eq!(s, before, "{n} = {x} changed the settings");
                checked += 1;
            }
        }
        assert_eq!(checked, 2 * 19, "19 numeric parameters");
        // The range's own words when no earlier check fires.
        let e = NodeSettings::default()
            .apply_param("alarm.margin", &ParamValue::Double(10.5))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("alarm.margin") && e.contains("10.5") && e.contains("[0, 10] [-]"),
            "{e}"
        );
        // An integer is widened and checked the same way.
        let e = NodeSettings::default()
            .apply_param("max_speed", &ParamValue::Integer(200_000))
            .unwrap_err()
            .to_string();
        assert!(e.contains("max_speed") && e.contains("200000"), "{e}");
    }

    #[test]
    fn a_config_or_topic_value_outside_a_range_is_refused_too() {
        let mut s = NodeSettings::default();
        s.alarm.hysteresis = 0.95; // alarm's own check allows [0, 1)
        let e = s.validate().unwrap_err().to_string();
        assert!(e.contains("alarm.hysteresis") && e.contains("0.95"), "{e}");
        let mut s = NodeSettings::default();
        let big = ParamSetting {
            scale: 1e3,
            deviation: 0.1,
        };
        let e = s
            .set_uncertain(UncertainParameter::MeshStiffness, big)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("mesh_stiffness.scale") && e.contains("1000"),
            "{e}"
        );
        assert_eq!(s, NodeSettings::default());
    }

    #[test]
    fn start_up_parameters_are_read_only() {
        let ro: Vec<&str> = super::names().filter(|n| is_read_only(n)).collect();
        assert_eq!(ro, ["speed_type", "measurement_type", "journal_file"]);
        assert!(!is_read_only("use_sim_time") && !is_read_only("nonsense"));
        for n in ro {
            assert!(describe(n)
                .unwrap()
                .additional_constraints
                .contains("read-only"));
        }
    }

    #[test]
    fn ranges_contain_and_show() {
        let r = ParamRange::Float {
            from: 0.0,
            to: 1.0,
            step: 0.25,
        };
        assert!(r.contains(&ParamValue::Double(0.75)) && !r.contains(&ParamValue::Double(0.7)));
        assert!(!r.contains(&ParamValue::Double(f64::NAN)));
        assert!(!r.contains(&ParamValue::String("0.5".into())));
        assert_eq!(r.show(), "[0, 1] in steps of 0.25");
        let i = ParamRange::Integer {
            from: 2,
            to: 10,
            step: 2,
        };
        assert!(i.contains(&ParamValue::Integer(6)) && !i.contains(&ParamValue::Integer(7)));
        assert!(!i.contains(&ParamValue::Double(6.0)));
        assert_eq!(ParamRange::None.show(), "");
        assert!(ParamRange::None.contains(&ParamValue::Bool(true)));
    }

    /// The cases of ros2-client's `list_matches_rclcpp` (rclcpp's node_parameters.cpp).
    #[test]
    fn list_honours_prefixes_and_depth_as_rclcpp() {
        let all = ["a", "a.b", "a.b.c", "ab", "use_sim_time", "x.y"];
        let l = |prefixes: &[&str], depth| {
            let p: Vec<String> = prefixes.iter().map(|s| s.to_string()).collect();
            list(all, &p, depth)
        };
        let (names, spaces) = l(&[], 0);
        assert_eq!(names, all);
        assert_eq!(spaces, ["a", "a.b", "x"]);
        assert_eq!(l(&[], 1).0, ["a", "ab", "use_sim_time"]);
        assert_eq!(l(&["a"], 0).0, ["a", "a.b", "a.b.c"]);
        assert_eq!(l(&["a"], 1).0, ["a"]);
        assert_eq!(l(&["a"], 2).0, ["a", "a.b"]);
        assert_eq!(l(&["a.b", "x"], 0).0, ["a.b", "a.b.c", "x.y"]);
        assert!(l(&["nothing"], 0).0.is_empty());
    }
}
