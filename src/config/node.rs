//! The node's settings: one struct that is both the `node:` section of the config file (serde)
//! and the node's declared ROS 2 parameters (flat dotted names, see [`NodeSettings::apply_param`]).
//! SI units throughout, as on the wire.

use serde::{Deserialize, Serialize};

use super::budget::MAX_DURATION_S;
use super::uncertain::{ParamSetting, UncertainParameter, UncertainParams};
use crate::alarm::AlarmConfig;
use crate::ros_args::ParamValue;

/// Unit of the incoming `shaft_speed` (REP 103 says rad/s; some plants publish r/min).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SpeedUnit {
    RadPerS,
    Rpm,
}

impl SpeedUnit {
    pub fn name(self) -> &'static str {
        match self {
            SpeedUnit::RadPerS => "rad_per_s",
            SpeedUnit::Rpm => "rpm",
        }
    }

    /// A raw sample in this unit to rad/s [rad/s].
    pub fn to_rad_per_s(self, raw: f64) -> f64 {
        match self {
            SpeedUnit::RadPerS => raw,
            SpeedUnit::Rpm => crate::units::rpm(raw),
        }
    }
}

/// Message type on `vibration/measured`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MeasurementType {
    /// `std_msgs/msg/Float64` [m].
    Float64,
    /// `gearbox_monitor_msgs/msg/Measurement` [m].
    Stamped,
}

/// Message type on `shaft_speed`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SpeedType {
    /// `std_msgs/msg/Float64` [rad/s or r/min]: a prediction is stamped with its arrival time.
    Float64,
    /// `gearbox_monitor_msgs/msg/ShaftSpeed` [rad/s]: a prediction carries the stamp of the speed
    /// sample it was made from.
    Stamped,
}

impl SpeedType {
    pub fn name(self) -> &'static str {
        match self {
            SpeedType::Float64 => "float64",
            SpeedType::Stamped => "stamped",
        }
    }
}

impl MeasurementType {
    pub fn name(self) -> &'static str {
        match self {
            MeasurementType::Float64 => "float64",
            MeasurementType::Stamped => "stamped",
        }
    }
}

/// Direction of the monitored amplitude.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Direction {
    X,
    Y,
}

/// Commissioning in the running node (docs/calibration.md §5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Commissioning {
    /// Serve the calibration in force (from `calibration.file`), or the prior band; never learn.
    Off,
    /// Without a calibration in force, gather healthy samples and calibrate once the data
    /// requirements of the `calibration:` config section are met.
    Learn,
}

impl Commissioning {
    pub fn name(self) -> &'static str {
        match self {
            Commissioning::Off => "off",
            Commissioning::Learn => "learn",
        }
    }
}

/// What the alarm does while the node serves the uncalibrated prior band.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum UncalibratedAlarm {
    /// Armed on the prior band (the paper's population box).
    Prior,
    /// Not armed: no alarm decision until a calibration is in force.
    Disarmed,
}

impl UncalibratedAlarm {
    pub fn name(self) -> &'static str {
        match self {
            UncalibratedAlarm::Prior => "prior",
            UncalibratedAlarm::Disarmed => "disarmed",
        }
    }
}

/// The node's calibration settings (the numerical ones are the `calibration:` config section).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NodeCalibration {
    pub commissioning: Commissioning,
    pub uncalibrated_alarm: UncalibratedAlarm,
    /// The calibration file: loaded at start-up if it exists, written (with the previous one kept
    /// inside) whenever the node calibrates or restores; empty for none.
    pub file: String,
}

impl Default for NodeCalibration {
    fn default() -> Self {
        NodeCalibration {
            commissioning: Commissioning::Off,
            uncalibrated_alarm: UncalibratedAlarm::Prior,
            file: String::new(),
        }
    }
}

/// One uncertain parameter in the config file.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UncertainSetting {
    /// Multiplies the configured nominal [-].
    pub scale: f64,
    /// Deviation coefficient ξ [-].
    pub deviation: f64,
}

impl From<ParamSetting> for UncertainSetting {
    fn from(s: ParamSetting) -> Self {
        UncertainSetting {
            scale: s.scale,
            deviation: s.deviation,
        }
    }
}

impl Default for UncertainSetting {
    fn default() -> Self {
        UncertainSetting {
            scale: 1.0,
            deviation: 0.1,
        }
    }
}

impl Default for UncertainSettings {
    fn default() -> Self {
        UncertainSettings {
            excitation: UncertainSetting {
                scale: 1.0,
                deviation: 0.0,
            },
            mesh_stiffness: UncertainSetting::default(),
            bearing_stiffness: UncertainSetting::default(),
            bearing_damping: UncertainSetting::default(),
        }
    }
}

/// The uncertain section.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct UncertainSettings {
    /// Factor on the configured load; ξ = 0 (the default) takes the load as known, as the
    /// paper does.
    pub excitation: UncertainSetting,
    pub mesh_stiffness: UncertainSetting,
    pub bearing_stiffness: UncertainSetting,
    pub bearing_damping: UncertainSetting,
}

/// Everything the node needs besides the surrogate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NodeSettings {
    /// Default node name (`-r __node:=` overrides).
    pub node_name: String,
    /// Default namespace (`-r __ns:=` overrides).
    pub namespace: String,
    /// `hardware_id` of the diagnostics.
    pub hardware_id: String,
    /// Finite-element node index of the monitored point (reported in predictions).
    pub monitored_node: u32,
    pub direction: Direction,
    pub speed_unit: SpeedUnit,
    pub speed_type: SpeedType,
    pub measurement_type: MeasurementType,
    /// Take the node's time from `/clock` (rosgraph_msgs/Clock) instead of the system clock, as
    /// every ROS 2 node does: stamps, alarm delays and staleness then follow a replayed bag.
    pub use_sim_time: bool,
    /// Speeds above this are refused as absurd [rad/s].
    pub max_speed: f64,
    /// An input silent for longer is stale (WARN in diagnostics) [s].
    pub stale_timeout: f64,
    /// Period of `/diagnostics` [s].
    pub diagnostics_period: f64,
    pub alarm: AlarmConfig,
    /// The early warning on the calibrated residual (docs/design.md, "Detection").
    pub detection: crate::detection::DetectionConfig,
    /// The diagnosis of what the early warning raises (docs/design.md, "Diagnosis").
    pub diagnosis: crate::diagnosis::DiagnosisConfig,
    /// The alarm journal: every alarm transition and acknowledgement appended (synced to disk
    /// before it is published), read at start-up to hold a latch across a restart; empty for none.
    pub journal_file: String,
    pub uncertain: UncertainSettings,
    pub calibration: NodeCalibration,
}

impl Default for NodeSettings {
    fn default() -> Self {
        NodeSettings {
            node_name: "gearbox_monitor".into(),
            namespace: "/".into(),
            hardware_id: "gearbox".into(),
            monitored_node: 11,
            direction: Direction::X,
            speed_unit: SpeedUnit::RadPerS,
            speed_type: SpeedType::Float64,
            measurement_type: MeasurementType::Float64,
            use_sim_time: false,
            max_speed: crate::units::rpm(30_000.0),
            stale_timeout: 2.0,
            diagnostics_period: 1.0,
            alarm: AlarmConfig::default(),
            detection: Default::default(),
            diagnosis: Default::default(),
            journal_file: String::new(),
            uncertain: UncertainSettings::default(),
            calibration: NodeCalibration::default(),
        }
    }
}

/// A setting or parameter refused, with the reason.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SettingsError {
    #[error("node setting `{name}` = {value}: {reason}")]
    Invalid {
        name: String,
        value: String,
        reason: String,
    },
    #[error("parameter `{name}` is not a parameter of this node (known: {known})")]
    Unknown { name: String, known: String },
    #[error("parameter `{name}` = {value}: expected {expected}")]
    WrongType {
        name: String,
        value: ParamValue,
        expected: &'static str,
    },
}

/// What changing a parameter affects.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Effect {
    /// Takes effect at once (alarm logic, diagnostics, input handling).
    Immediate,
    /// Needs a new surrogate.
    Rebuild,
    /// Changes commissioning or the calibration file: the node's calibration logic reacts.
    Calibration,
}

impl NodeSettings {
    /// The uncertain parameters the surrogate is to be built for.
    pub fn uncertain_params(&self) -> UncertainParams {
        let p = |s: UncertainSetting| ParamSetting {
            scale: s.scale,
            deviation: s.deviation,
        };
        UncertainParams {
            excitation: p(self.uncertain.excitation),
            mesh_stiffness: p(self.uncertain.mesh_stiffness),
            bearing_stiffness: p(self.uncertain.bearing_stiffness),
            bearing_damping: p(self.uncertain.bearing_damping),
        }
    }

    fn uncertain_mut(&mut self, k: UncertainParameter) -> &mut UncertainSetting {
        match k {
            UncertainParameter::Excitation => &mut self.uncertain.excitation,
            UncertainParameter::MeshStiffness => &mut self.uncertain.mesh_stiffness,
            UncertainParameter::BearingStiffness => &mut self.uncertain.bearing_stiffness,
            UncertainParameter::BearingDamping => &mut self.uncertain.bearing_damping,
        }
    }

    /// Sets an uncertain parameter (from a parameter topic or a parameter), validated.
    pub fn set_uncertain(
        &mut self,
        k: UncertainParameter,
        s: ParamSetting,
    ) -> Result<(), SettingsError> {
        s.validate(k).map_err(|e| SettingsError::Invalid {
            name: format!("{}.{}", k.name(), e.field),
            value: super::budget::show(e.value),
            reason: e.reason.into(),
        })?;
        for (field, x) in [("scale", s.scale), ("deviation", s.deviation)] {
            let name = format!("{}.{field}", k.name());
            super::node_params::check_range(&name, &ParamValue::Double(x))?;
        }
        *self.uncertain_mut(k) = s.into();
        Ok(())
    }

    /// Takes back what a failed rebuild asked for: every uncertain parameter whose setting is still
    /// the one of the `failed` request and differs from the band `in_force` returns to the value in
    /// force. A newer change made since the failed request is kept. Returns the parameters that
    /// were taken back, so that what the node reports can follow.
    pub fn revert_failed(
        &mut self,
        failed: &UncertainParams,
        in_force: &UncertainParams,
    ) -> Vec<UncertainParameter> {
        let now = self.uncertain_params();
        let mut reverted = Vec::new();
        for k in UncertainParameter::NODE {
            if now.get(k) == failed.get(k) && failed.get(k) != in_force.get(k) {
                *self.uncertain_mut(k) = in_force.get(k).into();
                reverted.push(k);
            }
        }
        reverted
    }

    /// Checks every field; the error names the first bad one and its value.
    pub fn validate(&self) -> Result<(), SettingsError> {
        let bad = |name: &str, value: f64, reason: &str| SettingsError::Invalid {
            name: name.into(),
            value: super::budget::show(value),
            reason: reason.into(),
        };
        if !(self.max_speed.is_finite() && self.max_speed > 0.0) {
            return Err(bad(
                "max_speed",
                self.max_speed,
                "must be finite and > 0 [rad/s]",
            ));
        }
        // Durations: finite, positive and within the budget of one day (a longer one is a typo;
        // one beyond ~1e19 s does not fit the `Duration` the node's timers take).
        let day = MAX_DURATION_S;
        if !(self.stale_timeout.is_finite()
            && self.stale_timeout > 0.0
            && self.stale_timeout <= day)
        {
            return Err(bad(
                "stale_timeout",
                self.stale_timeout,
                &format!("must be in (0, {day}] s (the budget of any duration: one day)"),
            ));
        }
        if !(self.diagnostics_period.is_finite()
            && self.diagnostics_period >= 0.01
            && self.diagnostics_period <= day)
        {
            return Err(bad(
                "diagnostics_period",
                self.diagnostics_period,
                &format!("must be in [0.01, {day}] s (the budget of any duration: one day)"),
            ));
        }
        self.alarm.validate().map_err(|e| SettingsError::Invalid {
            name: format!("alarm.{}", e.field),
            value: super::budget::show(e.value),
            reason: e.reason.into(),
        })?;
        self.detection
            .validate()
            .map_err(|e| SettingsError::Invalid {
                name: format!("detection.{}", e.field),
                value: super::budget::show(e.value),
                reason: e.reason.into(),
            })?;
        self.diagnosis
            .validate()
            .map_err(|e| SettingsError::Invalid {
                name: format!("diagnosis.{}", e.field),
                value: super::budget::show(e.value),
                reason: e.reason.into(),
            })?;
        for (name, v) in [
            ("alarm.on_delay", self.alarm.on_delay),
            ("alarm.off_delay", self.alarm.off_delay),
        ] {
            if v > day {
                return Err(bad(
                    name,
                    v,
                    &format!("must be in [0, {day}] s (the budget of any duration: one day)"),
                ));
            }
        }
        self.uncertain_params()
            .validate()
            .map_err(|e| SettingsError::Invalid {
                name: format!("{}.{}", e.which.name(), e.field),
                value: super::budget::show(e.value),
                reason: e.reason.into(),
            })?;
        // Every declared parameter inside the range describe_parameters advertises.
        self.to_params()
            .iter()
            .try_for_each(|(name, v)| super::node_params::check_range(name, v))
    }

    /// The declared ROS 2 parameters with their current values. `alarm.absolute_limit` = 0 means
    /// no cap (a ROS parameter cannot be absent).
    pub fn to_params(&self) -> Vec<(String, ParamValue)> {
        let mut v = vec![
            (
                "hardware_id".to_string(),
                ParamValue::String(self.hardware_id.clone()),
            ),
            (
                "speed_unit".into(),
                ParamValue::String(self.speed_unit.name().into()),
            ),
            (
                "speed_type".into(),
                ParamValue::String(self.speed_type.name().into()),
            ),
            (
                "measurement_type".into(),
                ParamValue::String(self.measurement_type.name().into()),
            ),
            ("use_sim_time".into(), ParamValue::Bool(self.use_sim_time)),
            ("max_speed".into(), ParamValue::Double(self.max_speed)),
            (
                "diagnostics_period".into(),
                ParamValue::Double(self.diagnostics_period),
            ),
            (
                "stale_timeout".into(),
                ParamValue::Double(self.stale_timeout),
            ),
            ("alarm.margin".into(), ParamValue::Double(self.alarm.margin)),
            (
                "alarm.absolute_limit".into(),
                ParamValue::Double(self.alarm.absolute_limit.unwrap_or(0.0)),
            ),
            (
                "alarm.on_delay".into(),
                ParamValue::Double(self.alarm.on_delay),
            ),
            (
                "alarm.off_delay".into(),
                ParamValue::Double(self.alarm.off_delay),
            ),
            (
                "alarm.hysteresis".into(),
                ParamValue::Double(self.alarm.hysteresis),
            ),
            (
                "alarm.latching".into(),
                ParamValue::Bool(self.alarm.latching),
            ),
            (
                "calibration.commissioning".into(),
                ParamValue::String(self.calibration.commissioning.name().into()),
            ),
            (
                "calibration.uncalibrated_alarm".into(),
                ParamValue::String(self.calibration.uncalibrated_alarm.name().into()),
            ),
            (
                "calibration.file".into(),
                ParamValue::String(self.calibration.file.clone()),
            ),
            (
                "detection.enabled".into(),
                ParamValue::Bool(self.detection.enabled),
            ),
            (
                "detection.false_alarm_interval".into(),
                ParamValue::Double(self.detection.false_alarm_interval),
            ),
            (
                "detection.coverage".into(),
                ParamValue::Double(self.detection.coverage),
            ),
            (
                "diagnosis.enabled".into(),
                ParamValue::Bool(self.diagnosis.enabled),
            ),
            (
                "diagnosis.update_interval".into(),
                ParamValue::Double(self.diagnosis.update_interval),
            ),
            (
                "journal_file".into(),
                ParamValue::String(self.journal_file.clone()),
            ),
        ];
        let p = self.uncertain_params();
        for k in UncertainParameter::NODE {
            let s = p.get(k);
            v.push((format!("{}.scale", k.name()), ParamValue::Double(s.scale)));
            v.push((
                format!("{}.deviation", k.name()),
                ParamValue::Double(s.deviation),
            ));
        }
        v
    }

    /// Applies one parameter (from a parameter file, `-p`, or the parameter services): type-checked
    /// and validated as a whole; on error `self` is unchanged.
    pub fn apply_param(&mut self, name: &str, value: &ParamValue) -> Result<Effect, SettingsError> {
        let mut next = self.clone();
        let double = || {
            value.as_f64().ok_or_else(|| SettingsError::WrongType {
                name: name.into(),
                value: value.clone(),
                expected: "a double",
            })
        };
        let boolean = || match value {
            ParamValue::Bool(b) => Ok(*b),
            _ => Err(SettingsError::WrongType {
                name: name.into(),
                value: value.clone(),
                expected: "a bool",
            }),
        };
        let mut effect = Effect::Immediate;
        match name {
            "detection.enabled" => next.detection.enabled = boolean()?,
            "detection.false_alarm_interval" => next.detection.false_alarm_interval = double()?,
            "detection.coverage" => next.detection.coverage = double()?,
            "diagnosis.enabled" => next.diagnosis.enabled = boolean()?,
            "diagnosis.update_interval" => next.diagnosis.update_interval = double()?,
            "hardware_id" => match value {
                ParamValue::String(s) => next.hardware_id = s.clone(),
                _ => {
                    return Err(SettingsError::WrongType {
                        name: name.into(),
                        value: value.clone(),
                        expected: "a string",
                    })
                }
            },
            "speed_unit" => {
                next.speed_unit = match value {
                    ParamValue::String(s) if s == "rad_per_s" => SpeedUnit::RadPerS,
                    ParamValue::String(s) if s == "rpm" => SpeedUnit::Rpm,
                    _ => {
                        return Err(SettingsError::WrongType {
                            name: name.into(),
                            value: value.clone(),
                            expected: "\"rad_per_s\" or \"rpm\"",
                        })
                    }
                }
            }
            "speed_type" => {
                next.speed_type = match value {
                    ParamValue::String(s) if s == "float64" => SpeedType::Float64,
                    ParamValue::String(s) if s == "stamped" => SpeedType::Stamped,
                    _ => {
                        return Err(SettingsError::WrongType {
                            name: name.into(),
                            value: value.clone(),
                            expected: "\"float64\" or \"stamped\"",
                        })
                    }
                }
            }
            "measurement_type" => {
                next.measurement_type = match value {
                    ParamValue::String(s) if s == "float64" => MeasurementType::Float64,
                    ParamValue::String(s) if s == "stamped" => MeasurementType::Stamped,
                    _ => {
                        return Err(SettingsError::WrongType {
                            name: name.into(),
                            value: value.clone(),
                            expected: "\"float64\" or \"stamped\"",
                        })
                    }
                }
            }
            "use_sim_time" => match value {
                ParamValue::Bool(b) => next.use_sim_time = *b,
                _ => {
                    return Err(SettingsError::WrongType {
                        name: name.into(),
                        value: value.clone(),
                        expected: "a bool",
                    })
                }
            },
            "diagnostics_period" => next.diagnostics_period = double()?,
            "max_speed" => next.max_speed = double()?,
            "stale_timeout" => next.stale_timeout = double()?,
            "alarm.margin" => next.alarm.margin = double()?,
            "alarm.absolute_limit" => {
                let l = double()?;
                next.alarm.absolute_limit = (l != 0.0).then_some(l);
            }
            "alarm.on_delay" => next.alarm.on_delay = double()?,
            "alarm.off_delay" => next.alarm.off_delay = double()?,
            "alarm.hysteresis" => next.alarm.hysteresis = double()?,
            "alarm.latching" => match value {
                ParamValue::Bool(b) => next.alarm.latching = *b,
                _ => {
                    return Err(SettingsError::WrongType {
                        name: name.into(),
                        value: value.clone(),
                        expected: "a bool",
                    })
                }
            },
            "calibration.commissioning" => {
                next.calibration.commissioning = match value {
                    ParamValue::String(s) if s == "off" => Commissioning::Off,
                    ParamValue::String(s) if s == "learn" => Commissioning::Learn,
                    // YAML 1.1 reads an unquoted `off` as false, and so do `ros2 param set` and
                    // `ros2 param load`: false is off, true is learn.
                    ParamValue::Bool(false) => Commissioning::Off,
                    ParamValue::Bool(true) => Commissioning::Learn,
                    _ => {
                        return Err(SettingsError::WrongType {
                            name: name.into(),
                            value: value.clone(),
                            expected: "\"off\" or \"learn\"",
                        })
                    }
                };
                effect = Effect::Calibration;
            }
            "calibration.uncalibrated_alarm" => {
                next.calibration.uncalibrated_alarm = match value {
                    ParamValue::String(s) if s == "prior" => UncalibratedAlarm::Prior,
                    ParamValue::String(s) if s == "disarmed" => UncalibratedAlarm::Disarmed,
                    _ => {
                        return Err(SettingsError::WrongType {
                            name: name.into(),
                            value: value.clone(),
                            expected: "\"prior\" or \"disarmed\"",
                        })
                    }
                }
            }
            "journal_file" => match value {
                ParamValue::String(s) => next.journal_file = s.clone(),
                _ => {
                    return Err(SettingsError::WrongType {
                        name: name.into(),
                        value: value.clone(),
                        expected: "a string (a file path, or empty)",
                    })
                }
            },
            "calibration.file" => match value {
                ParamValue::String(s) => {
                    next.calibration.file = s.clone();
                    effect = Effect::Calibration;
                }
                _ => {
                    return Err(SettingsError::WrongType {
                        name: name.into(),
                        value: value.clone(),
                        expected: "a string (a file path, or empty)",
                    })
                }
            },
            _ => {
                let (k, field) = name
                    .split_once('.')
                    .and_then(|(p, f)| {
                        Some((
                            UncertainParameter::NODE
                                .into_iter()
                                .find(|k| k.name() == p)?,
                            f,
                        ))
                    })
                    .ok_or_else(|| SettingsError::Unknown {
                        name: name.into(),
                        known: self
                            .to_params()
                            .into_iter()
                            .map(|(n, _)| n)
                            .collect::<Vec<_>>()
                            .join(", "),
                    })?;
                let x = double()?;
                let s = next.uncertain_mut(k);
                match field {
                    "scale" => s.scale = x,
                    "deviation" => s.deviation = x,
                    _ => {
                        return Err(SettingsError::Unknown {
                            name: name.into(),
                            known: format!("{0}.scale, {0}.deviation", k.name()),
                        })
                    }
                }
                effect = Effect::Rebuild;
            }
        }
        next.validate()?;
        *self = next;
        Ok(effect)
    }
}

#[cfg(test)]
#[path = "node_tests.rs"]
mod tests;
