//! The node's view of the surrogate: a small trait the real surrogate implements, the builder
//! trait the rebuild worker ([`super::worker`]) calls, and the slot that holds the current one
//! (swapped atomically). No DDS here: this is testable on its own.

use std::sync::{Arc, RwLock};

use crate::calibration::{SpeedBins, StoredCalibration};

pub use crate::surrogate::UncertainParameter;
/// How a band's bounds were obtained (interval or quantile); `Prediction.bounds_kind` numbers them.
pub use crate::uq::BoundKind;

/// The predicted band of vibration amplitude at one speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Band {
    /// Mean amplitude [m].
    pub mean: f64,
    /// Standard deviation of the amplitude [m].
    pub std: f64,
    /// Lower bound [m].
    pub lower: f64,
    /// Upper bound [m].
    pub upper: f64,
    pub kind: BoundKind,
    /// The speed lies inside the surrogate's range; outside, the numbers are not to be trusted.
    pub in_range: bool,
}

/// One built surrogate: immutable, cheap to query (well under a microsecond).
pub trait BandModel: Send + Sync {
    /// Which build this is; the node stamps it on every prediction.
    fn id(&self) -> u64;
    /// The band at shaft speed `speed` [rad/s]. Outside the range: `in_range = false`.
    fn predict(&self, speed: f64) -> Band;
    /// The calibration this band is the posterior predictive band of; 0 for the uncalibrated
    /// prior band (the configured parameter boxes).
    fn calibration_id(&self) -> u64 {
        0
    }
}

/// One uncertain parameter: uniform on [s·k₀(1 − ξ), s·k₀(1 + ξ)] around the configured nominal k₀.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamSetting {
    /// Multiplies the configured nominal, > 0 [-].
    pub scale: f64,
    /// Deviation coefficient ξ, 0 < ξ < 1 (0 ≤ ξ for the excitation: a known load) [-].
    pub deviation: f64,
}

impl ParamSetting {
    /// Checks the domain; the error names the parameter, the field and the value.
    pub fn validate(&self, which: UncertainParameter) -> Result<(), ParamError> {
        let bad = |field: &'static str, value: f64, reason: &'static str| ParamError {
            which,
            field,
            value,
            reason,
        };
        if !(self.scale.is_finite() && self.scale > 0.0) {
            return Err(bad("scale", self.scale, "must be finite and > 0"));
        }
        if which == UncertainParameter::Excitation {
            if !(self.deviation >= 0.0 && self.deviation < 1.0) {
                return Err(bad("deviation", self.deviation, "must satisfy 0 ≤ ξ < 1"));
            }
        } else if !(self.deviation > 0.0 && self.deviation < 1.0) {
            return Err(bad("deviation", self.deviation, "must satisfy 0 < ξ < 1"));
        }
        Ok(())
    }
}

/// An uncertain-parameter setting out of its domain.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}.{field} = {value}: {reason}", which.name())]
pub struct ParamError {
    pub which: UncertainParameter,
    pub field: &'static str,
    pub value: f64,
    pub reason: &'static str,
}

/// The uncertain parameters a surrogate is built for: the excitation level and the three scales.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UncertainParams {
    pub excitation: ParamSetting,
    pub mesh_stiffness: ParamSetting,
    pub bearing_stiffness: ParamSetting,
    pub bearing_damping: ParamSetting,
}

impl UncertainParams {
    pub fn get(&self, k: UncertainParameter) -> ParamSetting {
        match k {
            UncertainParameter::Excitation => self.excitation,
            UncertainParameter::MeshStiffness => self.mesh_stiffness,
            UncertainParameter::BearingStiffness => self.bearing_stiffness,
            UncertainParameter::BearingDamping => self.bearing_damping,
        }
    }

    pub fn get_mut(&mut self, k: UncertainParameter) -> &mut ParamSetting {
        match k {
            UncertainParameter::Excitation => &mut self.excitation,
            UncertainParameter::MeshStiffness => &mut self.mesh_stiffness,
            UncertainParameter::BearingStiffness => &mut self.bearing_stiffness,
            UncertainParameter::BearingDamping => &mut self.bearing_damping,
        }
    }

    pub fn validate(&self) -> Result<(), ParamError> {
        UncertainParameter::NODE
            .iter()
            .try_for_each(|&k| self.get(k).validate(k))
    }
}

/// Healthy data gathered by the node, to calibrate on.
#[derive(Clone)]
pub struct CalibrationJob {
    /// The speed-binned samples.
    pub bins: SpeedBins,
    /// The prior the data were gathered under (its boxes are the calibration's priors).
    pub prior: UncertainParams,
    /// The band whose mean the samples were detrended with.
    pub reference: Arc<dyn BandModel>,
    /// Where the data came from, for the record.
    pub source: String,
    /// When the calibration was asked for, seconds since the Unix epoch [s].
    pub created_unix_s: f64,
}

/// A calibration that ran (accepted or not).
#[derive(Debug, Clone)]
pub struct CalibrationReport {
    /// The result, as it would be stored.
    pub stored: StoredCalibration,
    /// Why it is not applied; empty when accepted.
    pub refusals: Vec<String>,
    /// Duration of the calibration [s].
    pub seconds: f64,
}

/// Builds surrogates; slow (up to about a second), runs on the rebuild thread.
pub trait BandModelBuilder: Send + Sync {
    /// A surrogate for `params` that reports `id`. An error says why (and keeps the old one).
    fn build(&self, params: &UncertainParams, id: u64) -> Result<Arc<dyn BandModel>, String>;

    /// The speeds the bands cover [rad/s] (where commissioning gathers data), if known.
    fn speed_range(&self) -> Option<(f64, f64)> {
        None
    }

    /// Calibrates on `job` (seconds of MCMC). Builders without a rotor model cannot.
    fn calibrate(&self, job: &CalibrationJob) -> Result<CalibrationReport, String> {
        let _ = job;
        Err("this band model cannot be calibrated".into())
    }

    /// The calibrated band of `stored` (checked against the model), reporting `id` and
    /// `calibration_id`.
    fn build_calibrated(
        &self,
        stored: &StoredCalibration,
        id: u64,
        calibration_id: u64,
    ) -> Result<Arc<dyn BandModel>, String> {
        let _ = (stored, id, calibration_id);
        Err("this band model cannot serve a calibration".into())
    }
}

/// The current surrogate. Readers take a cheap snapshot (`Arc` clone under a read lock held for
/// nanoseconds); the rebuild thread swaps in a new one atomically.
pub struct SurrogateSlot {
    current: RwLock<Arc<dyn BandModel>>,
}

impl SurrogateSlot {
    pub fn new(initial: Arc<dyn BandModel>) -> Self {
        SurrogateSlot {
            current: RwLock::new(initial),
        }
    }

    /// The surrogate in force now.
    pub fn snapshot(&self) -> Arc<dyn BandModel> {
        self.current
            .read()
            .unwrap_or_else(|e| e.into_inner())
            .clone()
    }

    pub(crate) fn swap(&self, new: Arc<dyn BandModel>) {
        *self.current.write().unwrap_or_else(|e| e.into_inner()) = new;
    }
}

/// Parameters with every scale `scale` (ξ 0.1) and the known excitation, for tests.
#[cfg(test)]
pub(crate) fn test_params(scale: f64) -> UncertainParams {
    let s = ParamSetting {
        scale,
        deviation: 0.1,
    };
    UncertainParams {
        excitation: ParamSetting {
            scale: 1.0,
            deviation: 0.0,
        },
        mesh_stiffness: s,
        bearing_stiffness: s,
        bearing_damping: s,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(scale: f64) -> UncertainParams {
        test_params(scale)
    }

    #[test]
    fn validation_names_parameter_field_and_value() {
        let mut p = params(1.0);
        p.mesh_stiffness.scale = -2.0;
        let e = p.validate().unwrap_err().to_string();
        assert!(
            e.contains("mesh_stiffness.scale") && e.contains("-2"),
            "{e}"
        );
        let mut p = params(1.0);
        p.bearing_stiffness.deviation = f64::NAN;
        assert_eq!(p.validate().unwrap_err().field, "deviation");
    }
}
