//! Wire messages: our `gearbox_monitor_msgs` (the `.msg` files in `msg/msg/`) and the standard ones
//! we use (std_msgs, builtin_interfaces, diagnostic_msgs). Serde structs whose fields follow the
//! `.msg` field order exactly, because CDR is positional. SI units on the wire (REP 103).
//!
//! A test (`tests/interop/cdr_check.py`) checks our CDR bytes against `rosbags` reading the same
//! `.msg` files.

use serde::{Deserialize, Serialize};

/// `builtin_interfaces/msg/Time`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Time {
    /// Seconds since the epoch [s].
    pub sec: i32,
    /// Nanoseconds past `sec` [ns].
    pub nanosec: u32,
}

impl Time {
    /// From seconds since the epoch [s].
    pub fn from_secs_f64(t: f64) -> Self {
        let sec = t.floor();
        let nanosec = ((t - sec) * 1e9).round().min(999_999_999.0) as u32;
        Time {
            sec: sec as i32,
            nanosec,
        }
    }

    /// Seconds since the epoch [s]. Near 1.7e9 s an f64 resolves only ≈ 240 ns: to take a
    /// difference of two times, subtract [`Time::as_nanos`] first.
    pub fn as_secs_f64(&self) -> f64 {
        self.sec as f64 + self.nanosec as f64 * 1e-9
    }

    /// Nanoseconds since the epoch, exact (a `nanosec` above 10⁹ − 1 counts as it is) [ns].
    pub fn as_nanos(&self) -> i64 {
        i64::from(self.sec) * 1_000_000_000 + i64::from(self.nanosec)
    }

    /// From nanoseconds since the epoch, exact; saturates at the ends of the `i32` seconds [ns].
    pub fn from_nanos(ns: i64) -> Self {
        let sec = ns.div_euclid(1_000_000_000);
        let nanosec = ns.rem_euclid(1_000_000_000) as u32;
        match i32::try_from(sec) {
            Ok(sec) => Time { sec, nanosec },
            Err(_) if sec < 0 => Time {
                sec: i32::MIN,
                nanosec: 0,
            },
            Err(_) => Time {
                sec: i32::MAX,
                nanosec: 999_999_999,
            },
        }
    }

    /// The time `self` − `origin` as f64 seconds, subtracted in integer nanoseconds first, so that
    /// it is exact to 1 ns whatever the epoch (for |difference| < 2⁵³ ns ≈ 104 days) [s].
    pub fn secs_since(&self, origin_ns: i64) -> f64 {
        nanos_to_secs(self.as_nanos() - origin_ns)
    }
}

/// A duration in integer nanoseconds as f64 seconds (exact to 1 ns up to 2⁵³ ns ≈ 104 days) [s].
pub fn nanos_to_secs(ns: i64) -> f64 {
    ns as f64 / 1e9
}

/// `std_msgs/msg/Header`.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Header {
    pub stamp: Time,
    pub frame_id: String,
}

/// `std_msgs/msg/Float64`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Float64 {
    pub data: f64,
}

/// `std_msgs/msg/Empty` (CDR needs one member; rosidl names it so).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Empty {
    pub structure_needs_at_least_one_member: u8,
}

/// `diagnostic_msgs/msg/KeyValue`.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct KeyValue {
    pub key: String,
    pub value: String,
}

/// `diagnostic_msgs/msg/DiagnosticStatus`.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct DiagnosticStatus {
    /// One of [`DiagnosticStatus::OK`], `WARN`, `ERROR`, `STALE`.
    pub level: u8,
    pub name: String,
    pub message: String,
    pub hardware_id: String,
    pub values: Vec<KeyValue>,
}

impl DiagnosticStatus {
    pub const OK: u8 = 0;
    pub const WARN: u8 = 1;
    pub const ERROR: u8 = 2;
    pub const STALE: u8 = 3;
}

/// `diagnostic_msgs/msg/DiagnosticArray`.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct DiagnosticArray {
    pub header: Header,
    pub status: Vec<DiagnosticStatus>,
}

/// `gearbox_monitor_msgs/msg/Prediction`: the band for one speed sample.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Prediction {
    pub header: Header,
    /// Shaft speed [rad/s].
    pub shaft_speed: f64,
    /// Finite-element node index of the monitored point.
    pub monitored_node: u32,
    /// [`Prediction::DIRECTION_X`] or `DIRECTION_Y`.
    pub direction: u8,
    /// Mean amplitude [m].
    pub mean: f64,
    /// Standard deviation of the amplitude [m].
    pub std: f64,
    /// Lower bound [m].
    pub lower: f64,
    /// Upper bound [m].
    pub upper: f64,
    /// Alarm threshold, NaN out of range [m].
    pub alarm_threshold: f64,
    /// [`Prediction::BOUNDS_INTERVAL`] or `BOUNDS_QUANTILE`.
    pub bounds_kind: u8,
    pub in_range: bool,
    pub surrogate_id: u64,
    /// [`Prediction::BAND_PRIOR`] or `BAND_CALIBRATED`.
    pub band_source: u8,
    /// The calibration of the band, 0 for the prior band.
    pub calibration_id: u64,
    /// False: no alarm decision on this band.
    pub alarm_armed: bool,
    /// The channel the band is for: `measured` (fed on `vibration/measured`) or a tracked channel.
    pub channel: String,
    /// Order of the pinion speed [-].
    pub order: f64,
    /// [`Waveform::QUANTITY_DISPLACEMENT`], `VELOCITY` or `ACCELERATION`: the unit of the band.
    pub quantity: u8,
    /// Lower bound of where the next measurement should fall, NaN without one [m].
    pub measurement_lower: f64,
    /// Upper bound of where the next measurement should fall, NaN without one [m].
    pub measurement_upper: f64,
    /// Coverage of that band [-].
    pub measurement_coverage: f64,
}

impl Prediction {
    pub const DIRECTION_X: u8 = 0;
    pub const DIRECTION_Y: u8 = 1;
    pub const BOUNDS_INTERVAL: u8 = 0;
    pub const BOUNDS_QUANTILE: u8 = 1;
    pub const BAND_PRIOR: u8 = 0;
    pub const BAND_CALIBRATED: u8 = 1;
}

/// `gearbox_monitor_msgs/msg/Alert`: the early warning of one channel.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Alert {
    pub header: Header,
    /// [`Alert::STATE_NONE`], `STATE_UP` or `STATE_DOWN`.
    pub state: u8,
    /// [`Alert::DECISION_EVALUATED`], `LEARNING`, `NO_BAND` or `DISABLED`.
    pub decision: u8,
    pub raised_at: Time,
    pub onset: Time,
    /// Relative change of the amplitude since the onset [-].
    pub change: f64,
    /// The same in measurement-noise σ [-].
    pub shift: f64,
    /// Standardized residual of the last measurement [-].
    pub residual: f64,
    /// [m]
    pub measured: f64,
    /// [m]
    pub measurement_lower: f64,
    /// [m]
    pub measurement_upper: f64,
    /// [-]
    pub statistic_up: f64,
    /// [-]
    pub statistic_down: f64,
    /// [-]
    pub threshold: f64,
    /// [s]
    pub false_alarm_interval: f64,
    pub surrogate_id: u64,
    pub calibration_id: u64,
    pub channel: String,
    /// [-]
    pub order: f64,
}

/// `gearbox_monitor_msgs/msg/VectorAlert`: the vector test of one tracked order.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct VectorAlert {
    pub header: Header,
    pub channel: String,
    /// [-]
    pub order: f64,
    /// [`VectorAlert::DECISION_EVALUATED`], `LEARNING`, `NO_PHASE` or `DISABLED`.
    pub decision: u8,
    /// [`VectorAlert::AMPLITUDE_NONE`], `UP` or `DOWN`.
    pub amplitude_state: u8,
    /// [`VectorAlert::PHASE_NONE`], `LEAD` or `LAG`.
    pub phase_state: u8,
    pub raised_at: Time,
    pub onset: Time,
    /// [-]
    pub amplitude_change: f64,
    /// [rad]
    pub phase_change: f64,
    /// [rad/s]
    pub reference_speed: f64,
    /// [m | m/s | m/s²]
    pub baseline_amplitude: f64,
    /// [rad]
    pub baseline_phase: f64,
    /// [m | m/s | m/s²]
    pub acceptance_lower: f64,
    /// [m | m/s | m/s²]
    pub acceptance_upper: f64,
    /// [rad]
    pub acceptance_half_angle: f64,
    /// [-]
    pub amplitude_noise: f64,
    /// [rad]
    pub phase_noise: f64,
    /// [-]
    pub statistic_up: f64,
    /// [-]
    pub statistic_down: f64,
    /// [-]
    pub statistic_lead: f64,
    /// [-]
    pub statistic_lag: f64,
    /// [-]
    pub threshold: f64,
    /// [s]
    pub false_alarm_interval: f64,
    pub surrogate_id: u64,
}

impl VectorAlert {
    pub const AMPLITUDE_NONE: u8 = 0;
    pub const AMPLITUDE_UP: u8 = 1;
    pub const AMPLITUDE_DOWN: u8 = 2;
    pub const PHASE_NONE: u8 = 0;
    pub const PHASE_LEAD: u8 = 1;
    pub const PHASE_LAG: u8 = 2;
    pub const DECISION_EVALUATED: u8 = 0;
    pub const DECISION_LEARNING: u8 = 1;
    pub const DECISION_NO_PHASE: u8 = 2;
    pub const DECISION_DISABLED: u8 = 3;
}

/// `gearbox_monitor_msgs/msg/DiagnosisHypothesis`: one cause of a change, weighed.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct DiagnosisHypothesis {
    pub name: String,
    pub label: String,
    /// [-]
    pub probability: f64,
    /// Relative change of its parameter [-].
    pub size: f64,
    /// [-]
    pub size_lower: f64,
    /// [-]
    pub size_upper: f64,
    pub in_set: bool,
}

/// `gearbox_monitor_msgs/msg/Diagnosis`: what a change the early warning raised is.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Diagnosis {
    pub header: Header,
    pub channel: String,
    pub onset: Time,
    pub last_sample: Time,
    pub samples: u32,
    pub reference_samples: u32,
    /// [rad/s]
    pub speed_min: f64,
    /// [rad/s]
    pub speed_max: f64,
    pub hypotheses: Vec<DiagnosisHypothesis>,
    pub explained: bool,
    /// [-]
    pub chi2: f64,
    /// [-]
    pub chi2_dof: f64,
    /// [-]
    pub chi2_limit: f64,
    /// [-]
    pub interval: f64,
    pub summary: String,
    pub surrogate_id: u64,
    pub calibration_id: u64,
}

impl Alert {
    pub const STATE_NONE: u8 = 0;
    pub const STATE_UP: u8 = 1;
    pub const STATE_DOWN: u8 = 2;
    pub const DECISION_EVALUATED: u8 = 0;
    pub const DECISION_LEARNING: u8 = 1;
    pub const DECISION_NO_BAND: u8 = 2;
    pub const DECISION_DISABLED: u8 = 3;
}

/// `gearbox_monitor_msgs/msg/AlarmState`. `state` and `decision` use the numbering of
/// [`crate::alarm::State`] and [`crate::alarm::Decision`].
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct AlarmState {
    pub header: Header,
    pub state: u8,
    pub asserted: bool,
    pub latched: bool,
    pub decision: u8,
    /// Last measured amplitude, NaN if none [m].
    pub measured: f64,
    /// Lower bound of the band [m].
    pub lower: f64,
    /// Upper bound of the band [m].
    pub upper: f64,
    /// Alarm threshold, NaN without a decision [m].
    pub threshold: f64,
    /// Measured − threshold, NaN without a decision [m].
    pub residual: f64,
    /// Speed of the band [rad/s].
    pub shaft_speed: f64,
    pub surrogate_id: u64,
    /// Calibration of the band, 0 for the prior band.
    pub calibration_id: u64,
    /// The channel of this alarm (see [`Prediction::channel`]).
    pub channel: String,
    /// Its order [-].
    pub order: f64,
}

/// `gearbox_monitor_msgs/msg/Waveform`: a block of raw samples from one vibration sensor.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Waveform {
    /// Stamp: the time of the first sample.
    pub header: Header,
    /// Sensor name in the node's configuration.
    pub sensor: String,
    /// Finite-element node index of the sensor location.
    pub node: u32,
    /// [`Waveform::DIRECTION_X`] or `DIRECTION_Y`.
    pub direction: u8,
    /// One of `QUANTITY_*`.
    pub quantity: u8,
    /// Samples per second [Hz].
    pub sample_rate: f64,
    /// The samples, oldest first [m | m/s | m/s²].
    pub samples: Vec<f64>,
}

impl Waveform {
    pub const QUANTITY_DISPLACEMENT: u8 = 0;
    pub const QUANTITY_VELOCITY: u8 = 1;
    pub const QUANTITY_ACCELERATION: u8 = 2;
    pub const DIRECTION_X: u8 = 0;
    pub const DIRECTION_Y: u8 = 1;
}

/// `gearbox_monitor_msgs/msg/Keyphasor`: once-per-revolution pulses (shaft angle 0).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Keyphasor {
    pub header: Header,
    /// Pulse times since the previous message, ascending.
    pub pulses: Vec<Time>,
}

/// `gearbox_monitor_msgs/msg/OrderTrack`: one tracked order of one sensor over one block.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct OrderTrack {
    /// Stamp: the block's centre.
    pub header: Header,
    pub channel: String,
    pub sensor: String,
    /// Order of the pinion speed [-].
    pub order: f64,
    /// `Waveform::QUANTITY_*`.
    pub quantity: u8,
    /// Mean pinion speed over the block [rad/s].
    pub shaft_speed: f64,
    /// 0-to-peak amplitude [m | m/s | m/s²].
    pub amplitude: f64,
    pub has_phase: bool,
    /// φ of x = A·cos(order·θ + φ), θ = 0 at a keyphasor pulse; NaN without [rad].
    pub phase: f64,
    /// First instant of the block [s].
    pub block_start: f64,
    /// Last instant of the block [s].
    pub block_end: f64,
}

/// `gearbox_monitor_msgs/msg/UncertainParameter`: new scale and deviation of one parameter.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct UncertainParameter {
    pub header: Header,
    /// Multiplies the configured nominal, > 0 [-].
    pub scale: f64,
    /// Deviation coefficient ξ, 0 < ξ < 1 [-].
    pub deviation: f64,
}

/// `gearbox_monitor_msgs/msg/Measurement`: a stamped measured amplitude.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Measurement {
    pub header: Header,
    /// Measured amplitude [m].
    pub amplitude: f64,
}

/// `gearbox_monitor_msgs/msg/ShaftSpeed`: a speed with the time it was measured.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct ShaftSpeed {
    pub header: Header,
    /// Shaft speed, in the node's `speed_unit` [rad/s or r/min].
    pub speed: f64,
}

/// `rosgraph_msgs/msg/Clock`: the simulated time on `/clock` (`ros2 bag play --clock`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Clock {
    pub clock: Time,
}

/// `gearbox_monitor_msgs/msg/PosteriorSummary`: what a calibration learned about one unknown.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PosteriorSummary {
    pub name: String,
    /// [-]
    pub mean: f64,
    /// [-]
    pub std: f64,
    /// [-]
    pub q05: f64,
    /// [-]
    pub q50: f64,
    /// [-]
    pub q95: f64,
    /// [-]
    pub prior_low: f64,
    /// [-]
    pub prior_high: f64,
    /// [-]
    pub width_ratio: f64,
    pub identification: String,
    pub edge: String,
    /// [-]
    pub rhat: f64,
    /// [-]
    pub ess: f64,
}

/// `gearbox_monitor_msgs/msg/Calibration`: where commissioning stands and what was learned.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Calibration {
    pub header: Header,
    /// One of `STATE_*` ([`crate::node::commissioning::Phase`]).
    pub state: u8,
    pub calibration_id: u64,
    pub surrogate_id: u64,
    pub message: String,
    pub attempts: u64,
    pub refused: u64,
    pub samples: u64,
    pub samples_needed: u64,
    /// [rad/s]
    pub speed_low: f64,
    /// [rad/s]
    pub speed_high: f64,
    /// [rad/s]
    pub span_needed: f64,
    /// [-]
    pub noise: f64,
    /// [-]
    pub misfit: f64,
    /// [-]
    pub model_error: f64,
    /// [-]
    pub max_rhat: f64,
    /// [-]
    pub min_ess: f64,
    pub regime: String,
    pub source: String,
    pub unknowns: Vec<PosteriorSummary>,
}

impl Calibration {
    pub const STATE_UNCALIBRATED: u8 = 0;
    pub const STATE_LEARNING: u8 = 1;
    pub const STATE_CALIBRATING: u8 = 2;
    pub const STATE_CALIBRATED: u8 = 3;
}

/// `std_srvs/srv/Trigger` request (CDR needs one member; rosidl names it so).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct TriggerRequest {
    pub structure_needs_at_least_one_member: u8,
}

/// `std_srvs/srv/Trigger` response.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct TriggerResponse {
    pub success: bool,
    pub message: String,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_differences_near_1_7e9_s_are_exact_to_1_ns() {
        let origin = Time {
            sec: 1_700_000_000,
            nanosec: 987_654_321,
        };
        let mut worst_naive: f64 = 0.0;
        for k in 0..1000_i64 {
            // 5 s and k·1.37 ms + k ns later: every sub-microsecond digit matters.
            let ns = 5_000_000_000 + k * 1_370_001 + 7;
            let t = Time::from_nanos(origin.as_nanos() + ns);
            assert_eq!(t.as_nanos() - origin.as_nanos(), ns);
            let exact = ns as f64 / 1e9;
            let rel = t.secs_since(origin.as_nanos());
            assert!((rel - exact).abs() < 1e-12, "{rel} vs {exact}");
            worst_naive = worst_naive.max((t.as_secs_f64() - origin.as_secs_f64() - exact).abs());
        }
        // What subtracting f64 seconds since the epoch would have given: off by tens of ns.
        assert!(
            worst_naive > 1e-8,
            "naive difference off by {worst_naive} s only"
        );
        assert_eq!(
            Time::from_nanos(-1),
            Time {
                sec: -1,
                nanosec: 999_999_999
            }
        );
        assert_eq!(Time::from_nanos(i64::MAX).sec, i32::MAX);
    }

    #[test]
    fn time_round_trip() {
        for t in [0.0, 1.5, 1_700_000_000.123_456] {
            let back = Time::from_secs_f64(t).as_secs_f64();
            assert!((back - t).abs() < 1e-6, "{t} -> {back}");
        }
        assert_eq!(
            Time::from_secs_f64(2.25),
            Time {
                sec: 2,
                nanosec: 250_000_000
            }
        );
    }
}
