//! Configuration: a struct of sections, each parsed strictly (unknown keys are errors) and validated
//! on load. Loading is pure: [`Config::from_yaml_str`] takes text; reading files is the CLI's job.
//!
//! Engineering units live here, visible in every key name (`_mm`, `_n_per_mm`, `_deg`, ...); the model
//! converts them to SI through [`crate::units`].

pub mod budget;
pub mod calibration;
pub mod fleet;
pub mod model;
pub mod node;
pub mod node_params;
pub mod response;
pub mod surrogate;
pub mod tracking;
pub mod uncertain;

use serde::Deserialize;

pub use calibration::CalibrationConfig;
pub use model::ModelConfig;
pub use response::ResponseConfig;
pub use surrogate::SurrogateConfig;
pub use tracking::TrackingConfig;

pub use node::{NodeSettings, SettingsError};

/// The built-in default configuration (the paper's system), `config/default.yaml`.
pub const DEFAULT_YAML: &str = include_str!("../../config/default.yaml");

/// The whole configuration file.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// The rotordynamic model: shafts, gears, mesh, bearings, monitored point.
    pub model: ModelConfig,
    /// The forced response: load case, output direction, speed ranges. Optional: the built-in
    /// defaults apply when a file leaves it out.
    #[serde(default = "builtin_response")]
    pub response: ResponseConfig,
    /// The speed-indexed surrogate the node serves: speed range, grid refinement, PCE. Optional.
    #[serde(default = "builtin_surrogate")]
    pub surrogate: SurrogateConfig,
    /// Calibration to the watched machine: data requirements, priors, sampler, acceptance, band.
    /// Optional.
    #[serde(default = "builtin_calibration")]
    pub calibration: CalibrationConfig,
    /// The monitoring node: names, inputs, alarm, uncertain parameters (SI units, as on the wire).
    /// Optional; keys left out take the built-in values.
    #[serde(default = "builtin_node")]
    pub node: NodeSettings,
    /// Raw waveforms in, tracked orders out: sensors, tracker, channels. Optional; left out, the
    /// node serves only the measured-amplitude channel.
    #[serde(default)]
    pub tracking: TrackingConfig,
}

/// A configuration that cannot be used, with the field and the value that broke it.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The text is not valid YAML for this schema (unknown key, wrong type, missing field).
    #[error("configuration does not parse: {0}")]
    Parse(#[from] serde_yaml_ng::Error),
    /// The text nests deeper than [`budget::MAX_YAML_DEPTH`]; found before parsing.
    #[error("configuration: {0}")]
    TooDeep(crate::ros_args::yaml_depth::TooDeep),
    /// A value is out of range.
    #[error("`{field}` = {value}: {reason}")]
    Invalid {
        /// Dotted path of the offending field, e.g. `model.pinion.diameters_mm[3]`.
        field: String,
        /// The offending value as written.
        value: String,
        /// What is wrong with it.
        reason: String,
    },
}

/// A value as an error message shows it: numbers in their shortest form, in exponent notation
/// when tiny or huge (`1e-300`, not three hundred digits), everything else as displayed.
pub trait ShowValue {
    fn show_value(&self) -> String;
}

impl ShowValue for f64 {
    fn show_value(&self) -> String {
        budget::show(*self)
    }
}

impl ShowValue for f32 {
    fn show_value(&self) -> String {
        budget::show(*self as f64)
    }
}

macro_rules! show_by_display {
    ($($t:ty),*) => {$(
        impl ShowValue for $t {
            fn show_value(&self) -> String {
                self.to_string()
            }
        }
    )*};
}
show_by_display!(u8, u16, u32, u64, usize, i32, i64, bool, str, String);

impl<T: ShowValue + ?Sized> ShowValue for &T {
    fn show_value(&self) -> String {
        (**self).show_value()
    }
}

impl ConfigError {
    /// Shorthand for [`ConfigError::Invalid`].
    pub fn invalid(
        field: impl Into<String>,
        value: impl ShowValue,
        reason: impl Into<String>,
    ) -> Self {
        Self::Invalid {
            field: field.into(),
            value: value.show_value(),
            reason: reason.into(),
        }
    }
}

fn builtin_response() -> ResponseConfig {
    // The built-in file has every section, so this does not recurse.
    Config::default_builtin().response
}

fn builtin_surrogate() -> SurrogateConfig {
    Config::default_builtin().surrogate
}

fn builtin_calibration() -> CalibrationConfig {
    Config::default_builtin().calibration
}

fn builtin_node() -> NodeSettings {
    Config::default_builtin().node
}

impl Config {
    /// Parses and validates a configuration. Its nesting is measured first (the parser is
    /// quadratic in it), and validation refuses what would exceed the [`budget`].
    pub fn from_yaml_str(text: &str) -> Result<Self, ConfigError> {
        crate::ros_args::yaml_depth::check(text).map_err(ConfigError::TooDeep)?;
        // Enums with data are written as one-key maps (`constant: {...}`), not YAML tags.
        let cfg: Config = serde_yaml_ng::with::singleton_map_recursive::deserialize(
            serde_yaml_ng::Deserializer::from_str(text),
        )?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// The built-in default configuration (the paper's system).
    pub fn default_builtin() -> Self {
        Self::from_yaml_str(DEFAULT_YAML).expect("config/default.yaml is valid")
    }

    /// Checks every section.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.model.validate()?;
        self.response.validate()?;
        self.surrogate.validate()?;
        self.calibration.validate()?;
        self.tracking.validate()?;
        self.node.validate().map_err(|e| match e {
            SettingsError::Invalid {
                name,
                value,
                reason,
            } => ConfigError::invalid(format!("node.{name}"), value, reason),
            other => ConfigError::invalid("node", "", other.to_string()),
        })
    }
}
