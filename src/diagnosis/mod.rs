//! Diagnosis: which one-parameter change of the machine (or of its sensor) explains a change the
//! detector saw, how large it is, and which causes the data cannot tell apart (docs/design.md,
//! "Diagnosis").
//!
//! The data are the residuals eᵢ = ln yᵢ − E[ln y | Ωᵢ] of the band in force over a window that
//! starts before the estimated onset t₀ and ends at the latest measurement. Each [`Hypothesis`] is
//! a change of one number at t₀ (a factor on bearing damping, bearing stiffness or mesh stiffness,
//! on the excitation level, on the sensor's gain, a gain drifting linearly from t₀, or a sensor
//! stuck at a constant), whose effect on ln y at each speed, Δ(Ω; u), comes from the model itself
//! ([`Sensitivity`]: the rotor at the band's operating point). Under each the residuals are
//!
//! ```text
//! eᵢ = Δ(Ωᵢ, tᵢ; u)·[tᵢ ≥ t₀] + b + εᵢ,   b ~ N(0, τ²),   εᵢ AR(1) with lag-1 correlation ρ, σ
//! ```
//!
//! with b the band's own static error (the calibration's posterior spread and model error: the
//! nuisance the detector allows for) integrated out in closed form, ε whitened (Prais–Winsten),
//! and u (the size: ln of the factor) integrated over its prior, uniform on ±ln(1 + max_change),
//! on an adaptively refined grid ([`likelihood`]). The evidences give each hypothesis's posterior
//! probability (equal priors), the posterior of u its size and interval. Where hypotheses fit the
//! data equally well (their best fits within a χ²₁ likelihood-ratio level of the best one), the
//! diagnosis says so and names the set: on the paper's narrow run-up every bearing change is a
//! near-constant level shift, as is an excitation or a sensor-gain step, and no data of that run
//! can tell them apart. A best fit that leaves a χ² too large for the noise says that none of the
//! hypotheses explains the change.
//!
//! Pure: the caller gathers the window and supplies the model's sensitivity; no clock or files.

pub mod isolation;
pub mod likelihood;
mod report;
pub mod vector;

pub use report::{Assessment, Diagnosis, Estimate};

use crate::uq::law::inverse_normal_cdf;

/// The causes a diagnosis weighs. Each is one number that changes at the onset.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Hypothesis {
    /// A factor on every bearing's damping.
    BearingDamping,
    /// A factor on every bearing's stiffness.
    BearingStiffness,
    /// A factor on the mesh stiffness (tooth damage shows at the mesh order).
    MeshStiffness,
    /// A factor on the excitation (the configured load, or the unbalance at 1X).
    Excitation,
    /// A step of the sensor's gain.
    SensorGain,
    /// The sensor's gain drifting linearly from the onset.
    SensorDrift,
    /// The sensor reading a constant (a flat line).
    SensorFlat,
    /// The 1X (or nX) load's vector changed in magnitude and angle: an unbalance added or moved
    /// (two numbers; weighed only by the vector diagnosis, with a keyphasor).
    Unbalance,
}

impl Hypothesis {
    pub const ALL: [Hypothesis; 7] = [
        Hypothesis::BearingDamping,
        Hypothesis::BearingStiffness,
        Hypothesis::MeshStiffness,
        Hypothesis::Excitation,
        Hypothesis::SensorGain,
        Hypothesis::SensorDrift,
        Hypothesis::SensorFlat,
    ];

    /// The machine-readable name (diagnosis.json, the message).
    pub fn name(self) -> &'static str {
        match self {
            Hypothesis::BearingDamping => "bearing_damping",
            Hypothesis::BearingStiffness => "bearing_stiffness",
            Hypothesis::MeshStiffness => "mesh_stiffness",
            Hypothesis::Excitation => "excitation",
            Hypothesis::SensorGain => "sensor_gain",
            Hypothesis::SensorDrift => "sensor_drift",
            Hypothesis::SensorFlat => "sensor_flat",
            Hypothesis::Unbalance => "unbalance",
        }
    }

    /// What an operator reads.
    pub fn label(self) -> &'static str {
        match self {
            Hypothesis::BearingDamping => "bearing damping",
            Hypothesis::BearingStiffness => "bearing stiffness",
            Hypothesis::MeshStiffness => "mesh stiffness",
            Hypothesis::Excitation => "excitation level",
            Hypothesis::SensorGain => "sensor gain step",
            Hypothesis::SensorDrift => "sensor gain drift",
            Hypothesis::SensorFlat => "sensor flat line",
            Hypothesis::Unbalance => "unbalance (vector)",
        }
    }

    /// The model parameter it scales: 0 mesh stiffness, 1 bearing stiffness, 2 bearing damping.
    pub fn parameter(self) -> Option<usize> {
        match self {
            Hypothesis::MeshStiffness => Some(0),
            Hypothesis::BearingStiffness => Some(1),
            Hypothesis::BearingDamping => Some(2),
            _ => None,
        }
    }

    /// A fault of the sensor rather than of the machine.
    pub fn is_sensor(self) -> bool {
        matches!(
            self,
            Hypothesis::SensorGain | Hypothesis::SensorDrift | Hypothesis::SensorFlat
        )
    }
}

/// ln |X| of the channel at a set of speeds, for factors on (mesh stiffness, bearing stiffness,
/// bearing damping) relative to the model's nominal values: what the rotor model tells the
/// diagnosis. Implemented on factorized speeds by the node; by closed forms in the tests.
pub trait Sensitivity {
    /// The speeds it answers at, ascending [rad/s].
    fn speeds(&self) -> &[f64];
    /// ln |X| at each of [`Self::speeds`] for the factors `scales` [-], into `out` [ln m].
    fn log_amplitudes(&self, scales: [f64; 3], out: &mut [f64]);
}

/// One measurement of the window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    /// [s]
    pub t: f64,
    /// Shaft speed [rad/s].
    pub speed: f64,
    /// ln(measurement) [ln m].
    pub ln_value: f64,
    /// The band's mean of ln(measurement) at that speed [ln m].
    pub ln_mean: f64,
}

impl Observation {
    /// ln y − E[ln y] [-].
    pub fn residual(&self) -> f64 {
        self.ln_value - self.ln_mean
    }
}

/// What a diagnosis is asked on: the window, the change's onset, and the laws of the errors.
#[derive(Debug, Clone, PartialEq)]
pub struct Window {
    /// In time order; those before `onset` are the healthy reference.
    pub observations: Vec<Observation>,
    /// The estimated onset of the change [s].
    pub onset: f64,
    /// σ of the measurement noise in ln [-].
    pub noise: f64,
    /// σ of the band's static error in ln (posterior spread and model error) [-].
    pub bias: f64,
    /// Lag-1 autocorrelation of the residuals, in (−1, 1) [-].
    pub rho: f64,
    /// The band's operating point: factors on (mesh stiffness, bearing stiffness, bearing
    /// damping) at which the sensitivity is taken [-].
    pub scales: [f64; 3],
}

impl Window {
    /// Observations at or after the onset.
    pub fn after_onset(&self) -> usize {
        self.observations
            .iter()
            .filter(|o| o.t >= self.onset)
            .count()
    }

    /// The speeds the sensitivity is needed at: `bins` points evenly over the speeds seen after
    /// the onset (one where they are all the same) [rad/s].
    pub fn profile_speeds(&self, bins: usize) -> Vec<f64> {
        profile_speeds(
            self.observations
                .iter()
                .filter(|o| o.t >= self.onset)
                .map(|o| o.speed),
            bins,
        )
    }
}

/// `bins` speeds evenly over `speeds` (one where they are all the same; none without any)
/// [rad/s].
pub fn profile_speeds(speeds: impl Iterator<Item = f64>, bins: usize) -> Vec<f64> {
    let (lo, hi) = speeds.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), s| {
        (lo.min(s), hi.max(s))
    });
    if !(lo.is_finite() && hi.is_finite()) {
        return Vec::new();
    }
    if hi - lo <= 1e-9 * hi.abs().max(1.0) || bins < 2 {
        return vec![0.5 * (lo + hi)];
    }
    (0..bins)
        .map(|k| lo + (hi - lo) * k as f64 / (bins - 1) as f64)
        .collect()
}

/// Settings of the diagnosis (the `node.diagnosis` config section; absent keys take the
/// defaults).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DiagnosisConfig {
    /// Diagnose the changes the detector raises at all.
    pub enabled: bool,
    /// Healthy data kept before the onset as the reference [s].
    pub reference_window: f64,
    /// Most measurements a diagnosis looks at (the latest ones) [-].
    pub max_samples: u32,
    /// Measurements after the onset before the first diagnosis: fewer say little, and the
    /// detector's estimate of the onset weighs on them most [-].
    pub min_samples: u32,
    /// Time between diagnoses of a change in force, as data come in [s].
    pub update_interval: f64,
    /// The largest change a hypothesis may be, as a factor 1 + max_change either way [-].
    pub max_change: f64,
    /// Coverage of the size's interval [-].
    pub interval: f64,
    /// Level of the likelihood-ratio test that decides which hypotheses the data cannot tell
    /// apart from the best one [-].
    pub set_level: f64,
    /// Level of the goodness-of-fit test above which no hypothesis explains the change [-].
    pub fit_level: f64,
    /// Speeds at which the model's sensitivity is evaluated over the window [-].
    pub profile_speeds: u32,
    /// The noise of a flat-lined sensor, as a fraction of the measurement noise [-].
    pub flat_noise: f64,
}

impl Default for DiagnosisConfig {
    fn default() -> Self {
        DiagnosisConfig {
            enabled: true,
            reference_window: 30.0,
            max_samples: 3000,
            min_samples: 25,
            update_interval: 5.0,
            max_change: 1.0,
            interval: 0.9,
            set_level: 0.99,
            fit_level: 0.999,
            profile_speeds: 16,
            flat_noise: 0.01,
        }
    }
}

/// A setting of [`DiagnosisConfig`] that is out of its domain.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("diagnosis setting `{field}` = {value}: {reason}")]
pub struct DiagnosisConfigError {
    pub field: &'static str,
    pub value: f64,
    pub reason: &'static str,
}

impl DiagnosisConfig {
    /// Checks every field; the error names the first bad one and its value.
    pub fn validate(&self) -> Result<(), DiagnosisConfigError> {
        let check = |field, value: f64, ok: bool, reason| {
            if ok && value.is_finite() {
                Ok(())
            } else {
                Err(DiagnosisConfigError {
                    field,
                    value,
                    reason,
                })
            }
        };
        let unit = |x: f64| x > 0.0 && x < 1.0;
        let w = self.reference_window;
        check("reference_window", w, w >= 0.0, "must be ≥ 0 [s]")?;
        let n = f64::from(self.max_samples);
        check("max_samples", n, n >= 20.0, "must be ≥ 20")?;
        let m = f64::from(self.min_samples);
        check(
            "min_samples",
            m,
            m >= 2.0 && m <= n,
            "must be in [2, max_samples]",
        )?;
        let u = self.update_interval;
        check("update_interval", u, u > 0.0, "must be > 0 [s]")?;
        let m = self.max_change;
        check(
            "max_change",
            m,
            m > 0.0 && m <= 10.0,
            "must be in (0, 10] [-]",
        )?;
        check(
            "interval",
            self.interval,
            unit(self.interval),
            "must be in (0, 1)",
        )?;
        check(
            "set_level",
            self.set_level,
            unit(self.set_level),
            "must be in (0, 1)",
        )?;
        check(
            "fit_level",
            self.fit_level,
            unit(self.fit_level),
            "must be in (0, 1)",
        )?;
        let p = f64::from(self.profile_speeds);
        check(
            "profile_speeds",
            p,
            (2.0..=256.0).contains(&p),
            "must be in [2, 256]",
        )?;
        let f = self.flat_noise;
        check("flat_noise", f, unit(f), "must be in (0, 1) [-]")
    }

    /// The half-width of the prior of u = ln(factor) [-].
    pub fn max_log_change(&self) -> f64 {
        (1.0 + self.max_change).ln()
    }

    /// The χ²₁ quantile at `set_level`: twice the log-likelihood ratio within which two
    /// hypotheses are not told apart [-].
    pub fn set_threshold(&self) -> f64 {
        inverse_normal_cdf(0.5 + 0.5 * self.set_level).powi(2)
    }
}

/// Diagnoses the change of `window` with the rotor's `sensitivity` (at the window's
/// [`Window::profile_speeds`]).
pub fn diagnose(
    window: &Window,
    sensitivity: &dyn Sensitivity,
    config: &DiagnosisConfig,
) -> Diagnosis {
    let fits: Vec<likelihood::Fit> = Hypothesis::ALL
        .iter()
        .map(|&h| likelihood::fit(h, window, sensitivity, config))
        .collect();
    report::assess(window, &fits, config)
}

#[cfg(test)]
mod tests;
