//! The diagnosis on a closed-form machine: a one-degree-of-freedom oscillator whose stiffness is
//! the bearings' and the mesh's in series with weights, driven by a constant force. Across its
//! resonance damping and stiffness act differently on |X|; far below it both are a level shift.

use rand::rngs::StdRng;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};

use super::likelihood::fit;
use super::*;

/// |X| = |1 / (k_b·ω_n² − ω² + i·c·ω) + 0.2 / (9·k_m·ω_n² − ω² + i·c·ω)| (ω_n = 1000 rad/s,
/// c = 0.2·c_b·ω_n: ζ = 0.1): a bearing mode and, three times higher, a weaker mesh mode.
struct Oscillator {
    speeds: Vec<f64>,
}

const WN: f64 = 1000.0;

fn log_amplitude(s: [f64; 3], w: f64) -> f64 {
    type C = nalgebra::Complex<f64>;
    let c = 0.2 * s[2] * WN;
    let bearing = C::new(s[1] * WN * WN - w * w, c * w).inv();
    let mesh = 0.2 * C::new(9.0 * s[0] * WN * WN - w * w, c * w).inv();
    (bearing + mesh).norm().ln()
}

impl Sensitivity for Oscillator {
    fn speeds(&self) -> &[f64] {
        &self.speeds
    }
    fn log_amplitudes(&self, s: [f64; 3], out: &mut [f64]) {
        for (o, &w) in out.iter_mut().zip(&self.speeds) {
            *o = log_amplitude(s, w);
        }
    }
}

const NOISE: f64 = 0.02;

/// A run-up over `range` [rad/s] of `n` samples at 25 Hz, healthy before `onset` [s]; after it the
/// machine (factors `after`), a gain factor, a gain drift to `drift` at the end, or a flat line.
struct Run {
    range: (f64, f64),
    n: usize,
    onset: f64,
    after: [f64; 3],
    excitation: f64,
    drift: f64,
    flat: bool,
    seed: u64,
}

impl Default for Run {
    fn default() -> Self {
        Run {
            range: (600.0, 1400.0),
            n: 1000,
            onset: 20.0,
            after: [1.0; 3],
            excitation: 1.0,
            drift: 0.0,
            flat: false,
            seed: 7,
        }
    }
}

impl Run {
    fn window(&self) -> (Window, Oscillator) {
        let mut rng = StdRng::seed_from_u64(self.seed);
        let noise = Normal::new(0.0, NOISE).unwrap();
        let t_end = (self.n - 1) as f64 / 25.0;
        let mut stuck = None;
        let observations = (0..self.n)
            .map(|i| {
                let t = i as f64 / 25.0;
                let speed = self.range.0 + (self.range.1 - self.range.0) * t / t_end;
                let ln_mean = log_amplitude([1.0; 3], speed);
                let mut ln_value = ln_mean + noise.sample(&mut rng);
                if t >= self.onset {
                    ln_value += log_amplitude(self.after, speed) - ln_mean;
                    ln_value += self.excitation.ln();
                    ln_value += self.drift * (t - self.onset) / (t_end - self.onset);
                    if self.flat {
                        ln_value = *stuck.get_or_insert(ln_value);
                    }
                }
                Observation {
                    t,
                    speed,
                    ln_value,
                    ln_mean,
                }
            })
            .collect();
        let w = Window {
            observations,
            onset: self.onset,
            noise: NOISE,
            bias: 0.005,
            rho: 0.0,
            scales: [1.0; 3],
        };
        let speeds = w.profile_speeds(32);
        (w, Oscillator { speeds })
    }

    fn diagnose(&self) -> Diagnosis {
        let (w, s) = self.window();
        diagnose(&w, &s, &DiagnosisConfig::default())
    }
}

/// Across the resonance a damping loss has a shape of its own: it is named alone, with a size
/// whose interval holds the truth.
#[test]
fn a_damping_loss_across_the_resonance_is_named_alone_with_its_size() {
    let d = Run {
        after: [1.0, 1.0, 0.85],
        ..Default::default()
    }
    .diagnose();
    let top = d.most_probable().unwrap();
    assert_eq!(top.hypothesis, Hypothesis::BearingDamping, "{d:#?}");
    assert!(top.probability > 0.99, "{d:#?}");
    assert_eq!(d.set(), vec![Hypothesis::BearingDamping], "{d:#?}");
    assert!(
        top.size.lower < -0.15 && -0.15 < top.size.upper,
        "{:?}",
        top.size
    );
    assert!((top.size.value + 0.15).abs() < 0.01, "{:?}", top.size);
    assert!(d.explained, "{d:#?}");
}

#[test]
fn a_stiffness_gain_across_the_resonance_is_named_alone() {
    let d = Run {
        after: [1.0, 1.05, 1.0],
        ..Default::default()
    }
    .diagnose();
    let top = d.most_probable().unwrap();
    assert_eq!(top.hypothesis, Hypothesis::BearingStiffness, "{d:#?}");
    assert_eq!(d.set(), vec![Hypothesis::BearingStiffness], "{d:#?}");
    assert!(
        top.size.lower < 0.05 && 0.05 < top.size.upper,
        "{:?}",
        top.size
    );
}

/// Far below the resonance damping, stiffness, excitation and sensor gain are all a level shift:
/// the diagnosis names the set, not one of them.
#[test]
fn below_the_resonance_a_level_shift_is_a_set_not_a_confident_answer() {
    let d = Run {
        range: (100.0, 140.0),
        after: [1.0, 0.9, 1.0],
        ..Default::default()
    }
    .diagnose();
    let set = d.set();
    for h in [
        Hypothesis::BearingStiffness,
        Hypothesis::Excitation,
        Hypothesis::SensorGain,
    ] {
        assert!(set.contains(&h), "{h:?} missing from {set:?}: {d:#?}");
    }
    assert!(!set.contains(&Hypothesis::SensorFlat), "{d:#?}");
    assert!(d.most_probable().unwrap().probability < 0.9, "{d:#?}");
    let gain = d.of(Hypothesis::Excitation).unwrap();
    // about +11 % far below the resonances (|X| ≈ 1/k)
    let truth = (log_amplitude([1.0, 0.9, 1.0], 120.0) - log_amplitude([1.0; 3], 120.0)).exp_m1();
    assert!(
        (gain.size.value - truth).abs() < 0.01,
        "{gain:?} against {truth}"
    );
    // the excitation and the sensor gain are the same function of the data: same evidence
    let sensor = d.of(Hypothesis::SensorGain).unwrap();
    assert!((gain.log_evidence - sensor.log_evidence).abs() < 1e-9);
}

#[test]
fn a_flat_line_and_a_drift_are_the_sensor() {
    let d = Run {
        flat: true,
        ..Default::default()
    }
    .diagnose();
    assert_eq!(
        d.most_probable().unwrap().hypothesis,
        Hypothesis::SensorFlat,
        "{d:#?}"
    );
    assert!(d.most_probable().unwrap().probability > 0.999);
    assert_eq!(d.set(), vec![Hypothesis::SensorFlat]);
    let d = Run {
        range: (100.0, 140.0),
        drift: 0.15,
        ..Default::default()
    }
    .diagnose();
    let top = d.most_probable().unwrap();
    assert_eq!(top.hypothesis, Hypothesis::SensorDrift, "{d:#?}");
    assert!((top.size.value - 0.15f64.exp_m1()).abs() < 0.02, "{top:?}");
}

/// A change none of the hypotheses is (the level jumping up and down every second) is said to be
/// unexplained.
#[test]
fn a_change_no_hypothesis_is_says_so() {
    let (mut w, s) = Run::default().window();
    for o in w.observations.iter_mut().filter(|o| o.t >= 20.0) {
        o.ln_value += if (o.t as i64) % 2 == 0 { 0.1 } else { -0.1 };
    }
    let d = diagnose(&w, &s, &DiagnosisConfig::default());
    assert!(!d.explained, "{d:#?}");
    assert!(
        d.summary(0.9).contains("more misfit than the noise"),
        "{}",
        d.summary(0.9)
    );
}

/// The refined grid's evidence equals a brute-force quadrature on a uniform grid of 40,001
/// points, with correlated noise and a bias prior.
#[test]
fn the_evidence_is_the_integral_of_the_likelihood_over_the_prior() {
    let (mut w, _) = Run {
        after: [1.0, 1.0, 0.9],
        n: 200,
        onset: 4.0,
        ..Default::default()
    }
    .window();
    w.rho = 0.4;
    w.bias = 0.02;
    // the sensitivity at every observed speed: the profile is exact, not interpolated
    let s = Oscillator {
        speeds: w.observations.iter().map(|o| o.speed).collect(),
    };
    let config = DiagnosisConfig::default();
    for h in [Hypothesis::BearingDamping, Hypothesis::SensorGain] {
        let f = fit(h, &w, &s, &config);
        let half = config.max_log_change();
        let k = 40_001;
        let step = 2.0 * half / (k - 1) as f64;
        // the likelihood near the best size (the rest of the prior adds nothing), brute force
        let ll: Vec<f64> = (0..k)
            .map(|j| -half + j as f64 * step)
            .filter(|u| (u - f.best).abs() < 0.2)
            .map(|u| point_log_likelihood(h, &w, u))
            .collect();
        let brute = likelihood::log_sum_exp(ll.iter().copied()) + step.ln() - (2.0 * half).ln();
        assert!(
            (f.log_evidence - brute).abs() < 1e-3,
            "{h:?}: refined {} brute {}",
            f.log_evidence,
            brute
        );
    }
}

/// ln p(e | u) computed directly from the dense covariance σ²·R(ρ) + τ²·11ᵀ (Cholesky by
/// nalgebra): an independent check of the closed form with Prais–Winsten whitening.
fn point_log_likelihood(h: Hypothesis, w: &Window, u: f64) -> f64 {
    let n = w.observations.len();
    let x: Vec<f64> = w
        .observations
        .iter()
        .map(|o| {
            let d = if o.t < w.onset {
                0.0
            } else if let Some(p) = h.parameter() {
                let mut sc = w.scales;
                sc[p] *= u.exp();
                log_amplitude(sc, o.speed) - log_amplitude(w.scales, o.speed)
            } else {
                u
            };
            o.residual() - d
        })
        .collect();
    let cov = nalgebra::DMatrix::from_fn(n, n, |i, j| {
        NOISE * NOISE * w.rho.powi((i as i32 - j as i32).abs()) + w.bias * w.bias
    });
    let chol = nalgebra::Cholesky::new(cov).expect("positive definite");
    let xv = nalgebra::DVector::from_vec(x);
    let sol = chol.solve(&xv);
    let logdet: f64 = 2.0 * chol.l().diagonal().iter().map(|d| d.ln()).sum::<f64>();
    -0.5 * xv.dot(&sol) - 0.5 * logdet - 0.5 * n as f64 * (2.0 * std::f64::consts::PI).ln()
}

#[test]
fn a_bad_setting_is_named_with_its_value() {
    let c = DiagnosisConfig {
        set_level: 1.0,
        ..Default::default()
    };
    let e = c.validate().unwrap_err();
    assert_eq!((e.field, e.value), ("set_level", 1.0));
    assert!(DiagnosisConfig::default().validate().is_ok());
    assert!((DiagnosisConfig::default().set_threshold() - 6.634_897).abs() < 1e-4);
}
