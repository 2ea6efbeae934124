//! The `response` section: load case, output direction and the speed ranges of the forced response.

use serde::Deserialize;

use super::model::ShaftName;
use super::ConfigError;

/// Forced-response settings.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ResponseConfig {
    /// What drives the response.
    pub excitation: ExcitationConfig,
    /// Which DOF of the monitored point is reported (the paper: x).
    pub output_direction: Direction,
    /// The paper's analysed range (Fig. 9) [r/min].
    pub paper_range_rpm: RangeRpm,
    /// The whole operating range [r/min].
    pub operating_range_rpm: RangeRpm,
}

/// A load case, in engineering units.
#[derive(Debug, Clone, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum ExcitationConfig {
    /// Transmission error at every mesh, at `order` × the pinion speed.
    TransmissionError {
        /// Transmission-error amplitude [µm].
        amplitude_um: f64,
        /// Excitation order (1 = once per pinion revolution; z_p = 46 is the mesh order).
        order: f64,
    },
    /// Mass unbalance at the node nearest to (shaft, z), synchronous with that shaft.
    Unbalance {
        /// Shaft carrying the unbalance.
        shaft: ShaftName,
        /// Axial position from that shaft's left end [mm].
        z_mm: f64,
        /// Unbalance moment m·e [g·mm].
        moment_g_mm: f64,
        /// Angular position at t = 0 [°].
        phase_deg: f64,
    },
}

/// A node DOF direction.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Direction {
    X,
    Y,
    Z,
    ThetaX,
    ThetaY,
    ThetaZ,
}

/// An evenly spaced speed range, both ends included [r/min].
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RangeRpm {
    /// First speed [r/min].
    pub start: f64,
    /// Last speed [r/min].
    pub stop: f64,
    /// Number of speeds.
    pub count: usize,
}

impl RangeRpm {
    fn validate(&self, field: &str) -> Result<(), ConfigError> {
        for (name, v) in [("start", self.start), ("stop", self.stop)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(ConfigError::invalid(
                    format!("{field}.{name}"),
                    v,
                    "must be finite and > 0",
                ));
            }
        }
        if self.stop < self.start {
            return Err(ConfigError::invalid(
                format!("{field}.stop"),
                self.stop,
                format!("is below start = {}", self.start),
            ));
        }
        if self.count < 2 {
            return Err(ConfigError::invalid(
                format!("{field}.count"),
                self.count,
                "a range needs at least 2 speeds",
            ));
        }
        super::budget::check_sweep(&format!("{field}.count"), self.count)
    }
}

impl ResponseConfig {
    /// Checks every value.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let positive = |field: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(ConfigError::invalid(field, v, "must be finite and > 0"))
            }
        };
        match &self.excitation {
            ExcitationConfig::TransmissionError {
                amplitude_um,
                order,
            } => {
                positive(
                    "response.excitation.transmission_error.amplitude_um",
                    *amplitude_um,
                )?;
                positive("response.excitation.transmission_error.order", *order)?;
            }
            ExcitationConfig::Unbalance {
                z_mm,
                moment_g_mm,
                phase_deg,
                ..
            } => {
                if !(z_mm.is_finite() && *z_mm >= 0.0) {
                    return Err(ConfigError::invalid(
                        "response.excitation.unbalance.z_mm",
                        z_mm,
                        "must be finite and ≥ 0",
                    ));
                }
                positive("response.excitation.unbalance.moment_g_mm", *moment_g_mm)?;
                if !phase_deg.is_finite() {
                    return Err(ConfigError::invalid(
                        "response.excitation.unbalance.phase_deg",
                        phase_deg,
                        "must be finite",
                    ));
                }
            }
        }
        self.paper_range_rpm.validate("response.paper_range_rpm")?;
        self.operating_range_rpm
            .validate("response.operating_range_rpm")
    }
}
