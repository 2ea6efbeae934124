//! Where the next measurement should fall: the predictive distribution of ln(measurement).
//!
//! The band gives the amplitude's mean μ and spread s over the posterior (or, on a prior band,
//! over the parameter boxes). Matched to a log-normal law, ln a has mean ln μ − ½·ln(1 + (s/μ)²)
//! and variance ln(1 + (s/μ)²). The model's own error δ (the calibration's discrepancy) adds δ²,
//! the relative measurement noise σₙ adds σₙ². The first two are the band's error: static along a
//! run (the same at the same speed), the detector allows for them; the noise is what each
//! measurement adds afresh.

/// The predictive law of ln(measurement) at one speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Predictive {
    /// Mean of ln(amplitude) [ln m].
    pub ln_mean: f64,
    /// σ of the band's error in ln: posterior (or prior) spread and model error [-].
    pub model_sigma: f64,
    /// σ of the measurement noise in ln [-].
    pub noise_sigma: f64,
}

/// The largest residual a single measurement contributes, in noise σ [-]: a zero measurement
/// (ln 0 = −∞) counts as a very large fall, not as an infinity.
const MAX_RESIDUAL: f64 = 50.0;

impl Predictive {
    /// The law for a band of mean `mean` and standard deviation `std` [m], relative model error
    /// `model_error` [-] and relative noise `noise` [-]. None unless the mean is finite and > 0,
    /// the std finite and ≥ 0, and the noise finite and > 0.
    pub fn new(mean: f64, std: f64, model_error: f64, noise: f64) -> Option<Self> {
        let ok = mean.is_finite()
            && mean > 0.0
            && std.is_finite()
            && std >= 0.0
            && noise.is_finite()
            && noise > 0.0
            && model_error.is_finite()
            && model_error >= 0.0;
        if !ok {
            return None;
        }
        let spread = (1.0 + (std / mean).powi(2)).ln();
        Some(Predictive {
            ln_mean: mean.ln() - 0.5 * spread,
            model_sigma: (spread + model_error * model_error).sqrt(),
            noise_sigma: noise,
        })
    }

    /// σ of ln(measurement): the band's error and the noise together [-].
    pub fn sigma(&self) -> f64 {
        self.model_sigma.hypot(self.noise_sigma)
    }

    /// The band of the measurement, (lower, upper) [m], `z` predictive σ either side of the
    /// median.
    pub fn band(&self, z: f64) -> (f64, f64) {
        let w = z * self.sigma();
        ((self.ln_mean - w).exp(), (self.ln_mean + w).exp())
    }

    /// The standardized residual of measurement `y` [m]: (ln y − mean) / σ [-].
    pub fn standardized(&self, y: f64) -> f64 {
        ((y.ln() - self.ln_mean) / self.sigma()).clamp(-MAX_RESIDUAL, MAX_RESIDUAL)
    }

    /// The residual of `y` [m] in units of the measurement noise: what the detector sums [-].
    pub fn in_noise_units(&self, y: f64) -> f64 {
        ((y.ln() - self.ln_mean) / self.noise_sigma).clamp(-MAX_RESIDUAL, MAX_RESIDUAL)
    }

    /// The bias of the band the detector allows for, in noise σ: `z` model σ [-].
    pub fn allowance(&self, z: f64) -> f64 {
        z * self.model_sigma / self.noise_sigma
    }

    /// The relative change of the amplitude that a residual shift of `shift` noise σ is [-].
    pub fn relative_change(&self, shift: f64) -> f64 {
        (shift * self.noise_sigma).exp_m1()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_band_without_spread_is_the_noise_alone() {
        let p = Predictive::new(2e-6, 0.0, 0.0, 0.02).unwrap();
        assert!((p.ln_mean - (2e-6f64).ln()).abs() < 1e-15);
        assert_eq!(p.sigma(), 0.02);
        let (lo, hi) = p.band(1.959_964);
        assert!((hi / 2e-6 - (0.02f64 * 1.959_964).exp()).abs() < 1e-12);
        assert!((lo * hi - 4e-12).abs() < 1e-24, "symmetric in ln");
        assert!((p.in_noise_units(2e-6 * 0.06f64.exp()) - 3.0).abs() < 1e-9);
        assert!((p.relative_change(3.0) - (0.06f64.exp() - 1.0)).abs() < 1e-15);
    }

    /// A log-normal band: its mean and std give back the ln-law's parameters exactly.
    #[test]
    fn a_lognormal_band_gives_back_its_log_law() {
        let (m, s): (f64, f64) = (-13.0, 0.1); // ln-mean, ln-σ
        let mean = (m + 0.5 * s * s).exp();
        let std = mean * ((s * s).exp() - 1.0).sqrt();
        let p = Predictive::new(mean, std, 0.03, 0.02).unwrap();
        assert!((p.ln_mean - m).abs() < 1e-12);
        assert!((p.model_sigma - (s * s + 0.03 * 0.03).sqrt()).abs() < 1e-12);
        assert!((p.sigma() - (s * s + 0.03f64.powi(2) + 0.02f64.powi(2)).sqrt()).abs() < 1e-12);
        assert!((p.allowance(2.0) - 2.0 * p.model_sigma / 0.02).abs() < 1e-12);
    }

    #[test]
    fn what_cannot_give_a_law_gives_none_and_a_zero_reading_a_large_fall() {
        assert!(Predictive::new(f64::NAN, 0.0, 0.0, 0.02).is_none());
        assert!(Predictive::new(1e-6, 0.0, 0.0, 0.0).is_none());
        assert!(Predictive::new(0.0, 0.0, 0.0, 0.02).is_none());
        let p = Predictive::new(1e-6, 0.0, 0.0, 0.02).unwrap();
        assert_eq!(p.in_noise_units(0.0), -MAX_RESIDUAL);
    }
}
