//! The node's view of the surrogate: a small trait the real surrogate implements, the builder
//! trait the rebuild worker ([`super::worker`]) calls, and the slot that holds the current one
//! (swapped atomically). No DDS here: this is testable on its own.

use std::sync::{Arc, RwLock};

use crate::calibration::{SpeedBins, StoredCalibration};

pub use crate::config::uncertain::{ParamError, ParamSetting, UncertainParameter, UncertainParams};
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
    /// What the calibration estimated of the measurement, if this is a calibrated band: its
    /// noise and the model's own error. A prior band has none (the detector takes the configured
    /// noise).
    fn measurement_error(&self) -> Option<MeasurementError> {
        None
    }
    /// The factors on (mesh stiffness, bearing stiffness, bearing damping) the band is centred
    /// on: the posterior mean of a calibration, the nominal of a prior band [-]. The diagnosis
    /// takes the model's sensitivity there.
    fn operating_point(&self) -> [f64; 3] {
        [1.0; 3]
    }
    /// The model's complex response along speed at the operating point, for the vector test of
    /// a channel with a keyphasor; None where the band has none.
    fn vector_shape(&self) -> Option<&crate::detection::VectorShape> {
        None
    }
}

/// The errors between a calibrated band and a measurement (docs/design.md, "Detection").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeasurementError {
    /// Relative noise σ of ln(measurement), estimated without the model [-].
    pub noise: f64,
    /// Relative σ of the model's own error (the fit's discrepancy) [-].
    pub model_error: f64,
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

/// Builds surrogates; slow (up to about a second), runs on the rebuild worker (the worker pool).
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

    /// Diagnoses the change of `window` with this channel's rotor model (crate::diagnosis).
    /// Builders without a rotor model cannot.
    fn diagnose(
        &self,
        window: &crate::diagnosis::Window,
        config: &crate::diagnosis::DiagnosisConfig,
    ) -> Result<crate::diagnosis::Diagnosis, String> {
        let _ = (window, config);
        Err("this band model cannot diagnose".into())
    }

    /// Diagnoses the vector test's change of `window` (amplitude and phase) with this channel's
    /// rotor model, its first load at the factor `excitation` (crate::diagnosis::vector), on
    /// [`Self::vector_sensitivity`].
    fn diagnose_vector(
        &self,
        window: &crate::diagnosis::vector::VectorWindow,
        excitation: f64,
        config: &crate::diagnosis::DiagnosisConfig,
    ) -> Result<crate::diagnosis::Diagnosis, String> {
        let rotor = self.vector_sensitivity(window, excitation, config)?;
        Ok(crate::diagnosis::vector::diagnose_vector(window, &*rotor, config).diagnosis)
    }

    /// The rotor's complex response for the vector diagnosis of `window`, its first load at the
    /// factor `excitation` (a part of a diagnosis across channels). Builders without a rotor
    /// model have none.
    fn vector_sensitivity(
        &self,
        window: &crate::diagnosis::vector::VectorWindow,
        excitation: f64,
        config: &crate::diagnosis::DiagnosisConfig,
    ) -> Result<Box<dyn crate::diagnosis::vector::VectorSensitivity>, String> {
        let _ = (window, excitation, config);
        Err("this band model has no rotor for a vector diagnosis".into())
    }

    /// The tracked channels' band builders, each with what its predictions say it is for, in
    /// configuration order (docs/design.md §Order tracking); none by default.
    fn channels(&self) -> Vec<(crate::node::monitor::ChannelInfo, Arc<dyn BandModelBuilder>)> {
        Vec::new()
    }
}

/// The current surrogate. Readers take a cheap snapshot (`Arc` clone under a read lock held for
/// nanoseconds); the rebuild worker swaps in a new one atomically.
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
