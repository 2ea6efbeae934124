//! The `tracking` section: the vibration sensors whose raw waveforms the node reads, how their orders
//! are tracked, and the monitored channels — one (order, sensor) pair each, with its own surrogate,
//! band and alarm (docs/design.md §Order tracking). Optional: without it the node serves only the
//! measured-amplitude channel.

use serde::Deserialize;

use super::model::ShaftName;
use super::ConfigError;
use crate::sample::Quantity;

/// The name of the channel fed with pre-computed amplitudes on `vibration/measured`
/// (`Prediction.channel`).
pub const MEASURED_CHANNEL: &str = "measured";

/// Raw-signal input and the channels tracked from it.
#[derive(Debug, Clone, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrackingConfig {
    /// The order tracker.
    #[serde(default)]
    pub tracker: TrackerConfig,
    /// The sensors whose waveforms are accepted (matched by name).
    #[serde(default)]
    pub sensors: Vec<SensorConfig>,
    /// The monitored channels.
    #[serde(default)]
    pub channels: Vec<ChannelConfig>,
}

/// Computed order tracking settings (docs/design.md §Order tracking).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrackerConfig {
    /// Angle-domain samples per revolution (a power of two, ≥ 4 × the highest order).
    pub samples_per_revolution: usize,
    /// Revolutions per DFT block: the order resolution is 1/this, the lag half a block.
    pub revolutions_per_block: usize,
    /// Overlap of consecutive blocks, in [0, 0.9] [-].
    pub overlap: f64,
    /// Where the shaft angle comes from.
    pub reference: AngleReference,
    /// Samples left without an angle reference this long are dropped as "keyphasor stopped" [s].
    pub reference_timeout_s: f64,
}

/// The angle reference of the order tracker.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AngleReference {
    /// Once-per-turn pulses on `keyphasor`: amplitude and phase.
    Keyphasor,
    /// The speed on `shaft_speed`, integrated (timed on arrival): amplitude only.
    Speed,
}

impl Default for TrackerConfig {
    fn default() -> Self {
        TrackerConfig {
            samples_per_revolution: 256,
            revolutions_per_block: 16,
            overlap: 0.5,
            reference: AngleReference::Keyphasor,
            reference_timeout_s: 1.0,
        }
    }
}

/// Direction of a sensor's measuring axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SensorDirection {
    X,
    Y,
}

impl SensorDirection {
    /// The wire code (`Waveform.DIRECTION_*`).
    pub fn code(self) -> u8 {
        match self {
            SensorDirection::X => 0,
            SensorDirection::Y => 1,
        }
    }
}

/// One vibration sensor.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorConfig {
    /// Name, as in `Waveform.sensor`.
    pub name: String,
    /// Shaft the sensor watches (the model has no housings: a housing sensor reads the journal).
    pub shaft: ShaftName,
    /// Axial position from that shaft's left end; the model node nearest to it is used [mm].
    pub z_mm: f64,
    /// Measuring direction.
    pub direction: SensorDirection,
    /// What it measures.
    pub quantity: Quantity,
}

/// What excites a channel's order.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum ChannelExcitation {
    /// The load case of `response.excitation` (its order must be the channel's).
    Configured,
    /// Transmission error at every mesh at the channel's order (the mesh order z_p: tooth mesh).
    TransmissionError {
        /// Transmission-error amplitude [µm].
        amplitude_um: f64,
    },
    /// The configured load plus a mass unbalance at the node nearest to (shaft, z), synchronous
    /// with that shaft: both at the channel's order, added as complex amplitudes (1X of the
    /// pinion: runout-like transmission error and unbalance together).
    ConfiguredWithUnbalance {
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

/// One monitored channel: an order of the pinion speed at a sensor.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChannelConfig {
    /// Name: the predictions and alarms carry it, the topics are `~/<name>/…`.
    pub name: String,
    /// The sensor (a `tracking.sensors[].name`).
    pub sensor: String,
    /// Order of the pinion speed: 1 = 1X, the mesh order = z_p [-].
    pub order: f64,
    /// What excites it.
    pub excitation: ChannelExcitation,
}

/// A ROS name token: letters, digits and underscores, not starting with a digit.
fn name_ok(s: &str) -> bool {
    let mut c = s.chars();
    matches!(c.next(), Some(f) if f.is_ascii_alphabetic() || f == '_')
        && c.all(|ch| ch.is_ascii_alphanumeric() || ch == '_')
}

impl TrackingConfig {
    /// Checks every value; `max_order` is the highest order the tracker resolves at its
    /// `samples_per_revolution`.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let t = &self.tracker;
        let n = t.samples_per_revolution;
        if !(n.is_power_of_two() && (8..=8192).contains(&n)) {
            return Err(ConfigError::invalid(
                "tracking.tracker.samples_per_revolution",
                n,
                "must be a power of two in 8..=8192",
            ));
        }
        if !(1..=1024).contains(&t.revolutions_per_block) {
            return Err(ConfigError::invalid(
                "tracking.tracker.revolutions_per_block",
                t.revolutions_per_block,
                "must be in 1..=1024",
            ));
        }
        if !(0.0..=0.9).contains(&t.overlap) {
            return Err(ConfigError::invalid(
                "tracking.tracker.overlap",
                t.overlap,
                "must be in [0, 0.9]",
            ));
        }
        if !(t.reference_timeout_s.is_finite()
            && t.reference_timeout_s > 0.0
            && t.reference_timeout_s <= 3600.0)
        {
            return Err(ConfigError::invalid(
                "tracking.tracker.reference_timeout_s",
                t.reference_timeout_s,
                "must be in (0, 3600]",
            ));
        }
        for (i, s) in self.sensors.iter().enumerate() {
            let f = |k: &str| format!("tracking.sensors[{i}].{k}");
            if !name_ok(&s.name) {
                return Err(ConfigError::invalid(
                    f("name"),
                    &s.name,
                    "must be letters, digits and _, not starting with a digit",
                ));
            }
            if self.sensors[..i].iter().any(|o| o.name == s.name) {
                return Err(ConfigError::invalid(f("name"), &s.name, "is listed twice"));
            }
            if !(s.z_mm.is_finite() && s.z_mm >= 0.0) {
                return Err(ConfigError::invalid(
                    f("z_mm"),
                    s.z_mm,
                    "must be finite and ≥ 0",
                ));
            }
        }
        if self.channels.len() > super::budget::MAX_CHANNELS {
            return Err(ConfigError::invalid(
                "tracking.channels",
                format!("{} channels", self.channels.len()),
                format!(
                    "above the budget of {} (each builds and serves its own surrogate)",
                    super::budget::MAX_CHANNELS
                ),
            ));
        }
        for (i, c) in self.channels.iter().enumerate() {
            let f = |k: &str| format!("tracking.channels[{i}].{k}");
            if !name_ok(&c.name) || c.name == MEASURED_CHANNEL {
                return Err(ConfigError::invalid(
                    f("name"),
                    &c.name,
                    "must be letters, digits and _, not starting with a digit, and not `measured`",
                ));
            }
            if self.channels[..i].iter().any(|o| o.name == c.name) {
                return Err(ConfigError::invalid(f("name"), &c.name, "is listed twice"));
            }
            if self.channels[..i]
                .iter()
                .any(|o| o.sensor == c.sensor && o.order == c.order)
            {
                return Err(ConfigError::invalid(
                    f("order"),
                    c.order,
                    format!("sensor `{}` has a channel at this order already", c.sensor),
                ));
            }
            if !self.sensors.iter().any(|s| s.name == c.sensor) {
                return Err(ConfigError::invalid(
                    f("sensor"),
                    &c.sensor,
                    "is not one of tracking.sensors",
                ));
            }
            let max_order = (n / 4) as f64;
            if !(c.order.is_finite() && c.order > 0.0 && c.order <= max_order) {
                return Err(ConfigError::invalid(
                    f("order"),
                    c.order,
                    format!(
                        "must be > 0 and ≤ samples_per_revolution / 4 = {max_order} (the tracker's Nyquist margin)"
                    ),
                ));
            }
            if let ChannelExcitation::ConfiguredWithUnbalance {
                z_mm,
                moment_g_mm,
                phase_deg,
                ..
            } = c.excitation
            {
                let g = |k: &str| f(&format!("excitation.configured_with_unbalance.{k}"));
                if !(moment_g_mm.is_finite() && moment_g_mm > 0.0 && moment_g_mm < 1e9) {
                    return Err(ConfigError::invalid(
                        g("moment_g_mm"),
                        moment_g_mm,
                        "must be in (0, 1e9) g·mm",
                    ));
                }
                if !(z_mm.is_finite() && z_mm >= 0.0) {
                    return Err(ConfigError::invalid(
                        g("z_mm"),
                        z_mm,
                        "must be finite and ≥ 0",
                    ));
                }
                if !phase_deg.is_finite() {
                    return Err(ConfigError::invalid(
                        g("phase_deg"),
                        phase_deg,
                        "must be finite",
                    ));
                }
            }
            if let ChannelExcitation::TransmissionError { amplitude_um } = c.excitation {
                if !(amplitude_um.is_finite() && amplitude_um > 0.0 && amplitude_um < 1e4) {
                    return Err(ConfigError::invalid(
                        f("excitation.transmission_error.amplitude_um"),
                        amplitude_um,
                        "must be in (0, 10000) µm",
                    ));
                }
            }
        }
        Ok(())
    }

    /// The sensor named `name`.
    pub fn sensor(&self, name: &str) -> Option<&SensorConfig> {
        self.sensors.iter().find(|s| s.name == name)
    }
}
