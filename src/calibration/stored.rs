//! A calibration as it is kept on disk and sent to a node: the posterior draws that rebuild the
//! band, the summary an operator reads, and a fingerprint of the model it belongs to. The node
//! keeps the one in force and the one before it, so that "restore the previous" survives a
//! restart. (The format is JSON; reading and writing files is the caller's.)

use serde::{Deserialize, Serialize};

use super::data::Coverage;
use super::inference::{Fit, Regime, SamplerReport};
use super::posterior::{Draw, UnknownSummary};

/// The current version of the format.
pub const FORMAT: u32 = 1;

/// One calibration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StoredCalibration {
    /// Format version ([`FORMAT`]).
    pub format: u32,
    /// Where the data came from (a file, or "node commissioning").
    pub source: String,
    /// When it was made, seconds since the Unix epoch (0 if unknown) [s].
    pub created_unix_s: f64,
    /// Nominal amplitude of the model at a few speeds, (speed [rad/s], amplitude [m]): a
    /// calibration is only valid for the model it was made with.
    pub fingerprint: Vec<[f64; 2]>,
    /// Quantile levels of the band's bounds [-].
    pub band_lo: f64,
    /// [-]
    pub band_hi: f64,
    /// Relative model error added to the band (the fit's discrepancy) [-].
    pub model_error: f64,
    /// What the data covered.
    pub coverage: Coverage,
    /// The fit against the noise.
    pub fit: Fit,
    /// What was identified.
    pub regime: Regime,
    /// How the sampler did.
    pub sampler: SamplerReport,
    /// Per unknown: mean, std, quantiles, width ratio, edge, R̂, ESS.
    pub summary: Vec<UnknownSummary>,
    /// Posterior draws: excitation, mesh stiffness, bearing stiffness, bearing damping, noise.
    pub draws: Vec<Draw>,
}

/// The node's calibration file: the calibration in force and the one before it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct CalibrationStore {
    pub current: Option<StoredCalibration>,
    pub previous: Option<StoredCalibration>,
}

/// A calibration file that cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StoredError {
    #[error("not a calibration file: {0}")]
    Parse(String),
    #[error("calibration format {got}, this version reads {FORMAT}")]
    Format { got: u32 },
    #[error("the calibration was made for another model: its nominal amplitude at {rpm:.0} r/min is {stored_um:.4} µm, the configured model's is {model_um:.4} µm")]
    OtherModel {
        rpm: f64,
        stored_um: f64,
        model_um: f64,
    },
    #[error("the calibration has {0} draws: at least 10 are needed")]
    TooFewDraws(usize),
    #[error("draw {index}: {name} = {value} is not finite and > 0")]
    BadDraw {
        index: usize,
        name: &'static str,
        value: f64,
    },
    #[error("band levels lo = {lo}, hi = {hi}: need 0 < lo < 0.5 < hi < 1")]
    Levels { lo: f64, hi: f64 },
}

impl StoredCalibration {
    /// Checks the values that rebuild the band.
    pub fn validate(&self) -> Result<(), StoredError> {
        if self.format != FORMAT {
            return Err(StoredError::Format { got: self.format });
        }
        if self.draws.len() < 10 {
            return Err(StoredError::TooFewDraws(self.draws.len()));
        }
        for (i, d) in self.draws.iter().enumerate() {
            for (k, &v) in d.iter().enumerate() {
                if !(v.is_finite() && v > 0.0) {
                    return Err(StoredError::BadDraw {
                        index: i,
                        name: super::posterior::Unknown::ALL[k].name(),
                        value: v,
                    });
                }
            }
        }
        if !(self.band_lo > 0.0 && self.band_lo < 0.5 && self.band_hi > 0.5 && self.band_hi < 1.0) {
            return Err(StoredError::Levels {
                lo: self.band_lo,
                hi: self.band_hi,
            });
        }
        Ok(())
    }

    /// Checks the fingerprint against `model` (the nominal amplitude [m] at a speed [rad/s]).
    pub fn check_model(&self, model: impl Fn(f64) -> f64) -> Result<(), StoredError> {
        for &[speed, stored] in &self.fingerprint {
            let m = model(speed);
            let close = (m - stored).abs() <= 1e-6 * stored.abs();
            if !close {
                return Err(StoredError::OtherModel {
                    rpm: crate::units::to_rpm(speed),
                    stored_um: crate::units::to_um(stored),
                    model_um: crate::units::to_um(m),
                });
            }
        }
        Ok(())
    }

    /// The summary of `unknown`.
    pub fn get(&self, unknown: super::posterior::Unknown) -> Option<&UnknownSummary> {
        self.summary.iter().find(|s| s.unknown == unknown)
    }
}

impl CalibrationStore {
    /// Reads a store from JSON text; a bare calibration (as `calibrate` writes) is the current one.
    pub fn from_json(text: &str) -> Result<Self, StoredError> {
        if let Ok(s) = serde_json::from_str::<CalibrationStore>(text) {
            for c in s.current.iter().chain(&s.previous) {
                c.validate()?;
            }
            return Ok(s);
        }
        let c: StoredCalibration =
            serde_json::from_str(text).map_err(|e| StoredError::Parse(e.to_string()))?;
        c.validate()?;
        Ok(CalibrationStore {
            current: Some(c),
            previous: None,
        })
    }

    /// The store as JSON text.
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("a store serializes")
    }

    /// Makes `new` current, keeping the one it replaces as the previous.
    pub fn push(&mut self, new: StoredCalibration) {
        self.previous = self.current.take();
        self.current = Some(new);
    }

    /// Swaps current and previous ("restore the previous calibration"); false without a previous.
    pub fn restore_previous(&mut self) -> bool {
        if self.previous.is_none() {
            return false;
        }
        std::mem::swap(&mut self.current, &mut self.previous);
        true
    }
}

/// A small valid calibration for the tests of the node's machinery (not of the numbers).
#[cfg(test)]
pub mod tests_support {
    use super::*;
    use crate::calibration::rotor::ForwardKind as ForwardKindOf;

    /// A calibration whose draws all read `level` for the excitation.
    pub fn stored(level: u64) -> StoredCalibration {
        StoredCalibration {
            format: FORMAT,
            source: "test".into(),
            created_unix_s: 0.0,
            fingerprint: vec![],
            band_lo: 0.005,
            band_hi: 0.995,
            model_error: 0.0,
            coverage: Coverage {
                samples: level,
                occupied_bins: 1,
                low: 1.0,
                high: 2.0,
                noise: 0.02,
                outliers: 0,
            },
            fit: Fit {
                noise_reference: 0.02,
                noise_posterior: 0.02,
                misfit: 1.0,
                discrepancy: 0.0,
                forward: ForwardKindOf::Exact,
                surrogate_error: 0.0,
                bins: vec![],
                bin_chi2: 0.0,
                bin_dof: 0.0,
            },
            regime: Regime::LevelOnly,
            sampler: SamplerReport {
                walkers: 8,
                steps: 10,
                burn_in: 1,
                acceptance: 0.5,
                max_rhat: 1.0,
                min_ess: 100.0,
                evaluations: 80,
            },
            summary: vec![],
            draws: vec![[level.max(1) as f64, 1.0, 1.0, 1.0, 0.02]; 10],
        }
    }
}
