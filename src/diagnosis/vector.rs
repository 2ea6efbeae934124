//! The vector diagnosis of a tracked order with a keyphasor (docs/design.md §Diagnosis, "With
//! the phase"): which cause explains a change the vector test raised, from amplitude *and* phase.
//!
//! The data are the vector test's residuals since the onset, r = (ln A, φ) less the learned
//! baseline, per block, with each component's noise σ and lag-1 correlation ρ as the test learned
//! them. Each hypothesis moves r by Δ(Ω; u):
//!
//! | hypothesis | Δ(Ω) on (ln A, φ) |
//! |---|---|
//! | `bearing_damping`, `bearing_stiffness`, `mesh_stiffness` | ln X(Ω; θ̄ with a factor e^u) − ln X(Ω; θ̄), complex: the rotor fixes how much the vector turns for how much it grows |
//! | `excitation`, `sensor_gain` | (u, 0): the level alone, no turn (one set on one sensor) |
//! | `unbalance` | (a, p), any constant: a load vector added or moved (two numbers) |
//!
//! Under each, both components are Gaussian AR(1) about Δ, whitened (Prais–Winsten), and the
//! sizes are integrated over uniform priors (u, a on ±ln(1 + max_change), p on ±π) on the adaptive
//! grid of [`super::likelihood`]. The probabilities, the set and the fit test are the scalar
//! diagnosis's ([`super::Diagnosis`]). Where the amplitude alone cannot separate a bearing change
//! from the level (the paper's narrow run-up), the phase can: a damping loss turns the vector by an
//! amount the rotor fixes, a level change does not turn it, and an unbalance pays for its second
//! number unless the data need it.
//!
//! Pure: the caller supplies the residuals and the rotor's complex response.

use super::likelihood::{locate, Noise};
use super::report::{Diagnosis, Estimate};
use super::DiagnosisConfig;

/// ln X of the channel at a set of speeds for factors on (mesh stiffness, bearing stiffness,
/// bearing damping): what the rotor tells the vector diagnosis.
pub trait VectorSensitivity {
    /// The speeds it answers at, ascending [rad/s].
    fn speeds(&self) -> &[f64];
    /// (ln|X|, arg X) at each of [`Self::speeds`] for `scales` [-], into `out` [ln m, rad].
    fn log_response(&self, scales: [f64; 3], out: &mut [[f64; 2]]);
}

/// One tested block since the onset.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VectorObservation {
    /// [s]
    pub t: f64,
    /// [rad/s]
    pub speed: f64,
    /// (ln A, φ) less the baseline's prediction [-, rad].
    pub residual: [f64; 2],
}

/// What a vector diagnosis is asked on.
#[derive(Debug, Clone, PartialEq)]
pub struct VectorWindow {
    /// The blocks at or after the onset, in time order.
    pub observations: Vec<VectorObservation>,
    /// The change's estimated onset [s].
    pub onset: f64,
    /// Noise σ of (ln A, φ) [-, rad].
    pub noise: [f64; 2],
    /// Lag-1 autocorrelation of each component [-].
    pub rho: [f64; 2],
    /// The band's operating point (mesh stiffness, bearing stiffness, bearing damping) [-].
    pub scales: [f64; 3],
}

impl VectorWindow {
    /// `bins` speeds evenly over those seen (one where they are all the same) [rad/s].
    pub fn profile_speeds(&self, bins: usize) -> Vec<f64> {
        super::profile_speeds(self.observations.iter().map(|o| o.speed), bins)
    }
}

/// Tested blocks after a change's onset left out of its window: with half-overlapping blocks,
/// those that straddle the change carry part of it, which a step does not fit [-].
pub const STRADDLING_BLOCKS: usize = 2;

/// The window of a change since `onset` [s] from a channel's tested blocks `history` (in time
/// order): those at or after it less the first [`STRADDLING_BLOCKS`], at most `keep`, the latest.
pub fn since_onset(
    history: &[VectorObservation],
    onset: f64,
    keep: usize,
) -> Vec<VectorObservation> {
    let after: Vec<VectorObservation> = history
        .iter()
        .filter(|o| o.t >= onset)
        .skip(STRADDLING_BLOCKS)
        .copied()
        .collect();
    let drop = after.len().saturating_sub(keep);
    after[drop..].to_vec()
}

/// The unbalance hypothesis's two numbers, for the summary.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct VectorChangeEstimate {
    /// Relative change of the amplitude [-].
    pub amplitude: Estimate,
    /// Change of the phase (value, lower, upper) [rad].
    pub phase: Estimate,
}

/// A vector diagnosis: the scalar diagnosis's weighing, and the unbalance's two numbers.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct VectorDiagnosis {
    pub diagnosis: Diagnosis,
    /// What the unbalance hypothesis estimates the load vector did (of the lowest order, across
    /// channels).
    pub unbalance: VectorChangeEstimate,
}

/// An angle in (−π, π] [rad].
pub(crate) fn wrap(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let r = a.rem_euclid(TAU);
    if r > PI {
        r - TAU
    } else {
        r
    }
}

/// One channel's window on its rotor: the likelihood of its residuals under each kind of change
/// (both components Gaussian AR(1) about the change, whitened).
pub(crate) struct ChannelLikelihood<'a> {
    window: &'a VectorWindow,
    sensitivity: &'a dyn VectorSensitivity,
    noise: [Noise; 2],
    /// Each block's place among the sensitivity's speeds.
    at: Vec<(usize, f64)>,
    /// ln X at the band's operating point, at the sensitivity's speeds [ln m, rad].
    base: Vec<[f64; 2]>,
}

impl<'a> ChannelLikelihood<'a> {
    pub(crate) fn new(window: &'a VectorWindow, sensitivity: &'a dyn VectorSensitivity) -> Self {
        let speeds = sensitivity.speeds();
        let mut base = vec![[0.0; 2]; speeds.len()];
        sensitivity.log_response(window.scales, &mut base);
        ChannelLikelihood {
            window,
            sensitivity,
            noise: std::array::from_fn(|k| Noise::new(window.noise[k], window.rho[k], 0.0)),
            at: window
                .observations
                .iter()
                .map(|o| locate(speeds, o.speed))
                .collect(),
            base,
        }
    }

    /// Tested blocks [-].
    pub(crate) fn blocks(&self) -> usize {
        self.window.observations.len()
    }

    /// ln p and χ² of component `k` with the shift `d(i)` of observation i.
    fn component_with(&self, k: usize, d: impl Fn(usize) -> f64) -> (f64, f64) {
        let obs = &self.window.observations;
        self.noise[k].evaluate((0..obs.len()).map(|i| obs[i].residual[k] - d(i)))
    }

    /// ln p and χ² of component `k` (0 amplitude, 1 phase) shifted by the constant `c`.
    pub(crate) fn component(&self, k: usize, c: f64) -> (f64, f64) {
        self.component_with(k, |_| c)
    }

    /// ln p and χ² of both components with the constant shift (`a`, `p`) [-, rad].
    pub(crate) fn constant(&self, a: f64, p: f64) -> (f64, f64) {
        let (x, y) = (self.component(0, a), self.component(1, p));
        (x.0 + y.0, x.1 + y.1)
    }

    /// ln p and χ² under a factor e^u on model parameter `p` (0 mesh stiffness, 1 bearing
    /// stiffness, 2 bearing damping): the rotor's complex ln X change, interpolated to each block.
    pub(crate) fn parameter(&self, p: usize, u: f64) -> (f64, f64) {
        let mut s = self.window.scales;
        s[p] *= u.exp();
        let mut delta = vec![[0.0; 2]; self.base.len()];
        self.sensitivity.log_response(s, &mut delta);
        for (d, b) in delta.iter_mut().zip(&self.base) {
            *d = [d[0] - b[0], wrap(d[1] - b[1])];
        }
        let shift = |i: usize, k: usize| {
            let (j, f) = self.at[i];
            let a = delta[j][k];
            let b = delta.get(j + 1).map_or(a, |d| d[k]);
            a + f * (b - a)
        };
        let (x, y) = (
            self.component_with(0, |i| shift(i, 0)),
            self.component_with(1, |i| shift(i, 1)),
        );
        (x.0 + y.0, x.1 + y.1)
    }
}

/// Diagnoses the change of `window` with the rotor's `sensitivity`: the diagnosis across
/// channels ([`super::isolation`]) of one channel, whose level and gain are one set.
pub fn diagnose_vector(
    window: &VectorWindow,
    sensitivity: &dyn VectorSensitivity,
    config: &DiagnosisConfig,
) -> VectorDiagnosis {
    super::isolation::isolate(
        &[super::isolation::Part {
            sensor: "",
            order: 1.0,
            window,
            sensitivity,
        }],
        config,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::diagnosis::Hypothesis;
    use rand::rngs::StdRng;
    use rand::SeedableRng;
    use rand_distr::{Distribution, StandardNormal};

    /// One degree of freedom whose stiffness is 70 % bearing and 30 % mesh, below its resonance
    /// (the vector turns with speed and with damping).
    struct Sdof {
        speeds: Vec<f64>,
    }

    fn x(w: f64, s: [f64; 3]) -> (f64, f64) {
        let (kb, km, c) = (0.7e4, 0.3e4, 2.0 * 0.05 * 100.0);
        let re = kb * s[1] + km * s[0] - w * w;
        let im = c * s[2] * w;
        // 1 / (re + i·im)
        (-(re.hypot(im)).ln(), -im.atan2(re))
    }

    impl VectorSensitivity for Sdof {
        fn speeds(&self) -> &[f64] {
            &self.speeds
        }
        fn log_response(&self, s: [f64; 3], out: &mut [[f64; 2]]) {
            for (o, &w) in out.iter_mut().zip(&self.speeds) {
                let (a, p) = x(w, s);
                *o = [a, p];
            }
        }
    }

    /// 200 blocks over 80–95 rad/s after the onset, noise 0.2 % and 0.2° per component, the
    /// true change `truth(Ω)` on (ln A, φ).
    fn window(truth: impl Fn(f64) -> [f64; 2], seed: u64) -> VectorWindow {
        let mut rng = StdRng::seed_from_u64(seed);
        let sigma = [0.002, 0.002];
        let observations = (0..200)
            .map(|i| {
                let w = 80.0 + 15.0 * (i as f64 / 199.0);
                let d = truth(w);
                let r: [f64; 2] = std::array::from_fn(|k| {
                    let z: f64 = StandardNormal.sample(&mut rng);
                    d[k] + sigma[k] * z
                });
                VectorObservation {
                    t: 10.0 + 0.1 * i as f64,
                    speed: w,
                    residual: r,
                }
            })
            .collect();
        VectorWindow {
            observations,
            onset: 10.0,
            noise: sigma,
            rho: [0.0; 2],
            scales: [1.0; 3],
        }
    }

    fn diagnose(w: &VectorWindow) -> VectorDiagnosis {
        let sens = Sdof {
            speeds: w.profile_speeds(64),
        };
        diagnose_vector(w, &sens, &DiagnosisConfig::default())
    }

    fn names(d: &Diagnosis) -> Vec<&'static str> {
        d.set().iter().map(|h| h.name()).collect()
    }

    /// A 10 % damping loss grows the vector and turns it by what the rotor fixes: named, sized,
    /// and no level change or unbalance is as good (the amplitude alone could not tell).
    #[test]
    fn a_damping_loss_is_told_from_the_level_by_the_phase() {
        let truth = |w: f64| {
            let (a0, p0) = x(w, [1.0; 3]);
            let (a1, p1) = x(w, [1.0, 1.0, 0.9]);
            [a1 - a0, p1 - p0]
        };
        // The 90 % interval holds the truth about as often as it says (7 noise draws; 1 and 2
        // miss it by less than its half-width).
        let mut covered = 0;
        for seed in 1..8 {
            let d = diagnose(&window(truth, seed));
            let top = d.diagnosis.most_probable().unwrap();
            assert_eq!(
                top.hypothesis,
                Hypothesis::BearingDamping,
                "{:?}",
                d.diagnosis
            );
            assert!((top.size.value + 0.1).abs() < 0.002, "{:?}", top.size);
            covered += usize::from(top.size.lower < -0.1 && top.size.upper > -0.1);
        }
        assert!(
            covered >= 4,
            "the interval held the truth in {covered} of 7"
        );
        let d = diagnose(&window(truth, 3));
        let set = names(&d.diagnosis);
        assert!(
            !set.contains(&"excitation") && !set.contains(&"unbalance"),
            "{set:?}"
        );
        assert!(d.diagnosis.explained);
    }

    /// A level change (+5 %, no turn): the level and the sensor gain are one set (the same
    /// function of the data); the unbalance fits as well but pays for its second number.
    #[test]
    fn a_level_change_is_the_level_or_the_sensor_not_an_unbalance() {
        let d = diagnose(&window(|_| [0.05f64.ln_1p(), 0.0], 2));
        let top = d.diagnosis.most_probable().unwrap().hypothesis;
        assert!(
            [Hypothesis::Excitation, Hypothesis::SensorGain].contains(&top),
            "{:?}",
            d.diagnosis
        );
        let set = names(&d.diagnosis);
        assert!(
            set.contains(&"excitation") && set.contains(&"sensor_gain"),
            "{set:?}"
        );
        assert!(!set.contains(&"bearing_damping"), "{set:?}");
        let p = |h| {
            d.diagnosis
                .assessments
                .iter()
                .find(|a| a.hypothesis == h)
                .unwrap()
                .probability
        };
        assert!(
            p(Hypothesis::Unbalance) < p(Hypothesis::Excitation),
            "{:?}",
            d.diagnosis
        );
    }

    /// The load turned by 3° at constant amplitude: only the unbalance explains it, with the turn.
    #[test]
    fn a_turned_load_is_an_unbalance_with_its_angle() {
        let d = diagnose(&window(|_| [0.0, 3f64.to_radians()], 3));
        let top = d.diagnosis.most_probable().unwrap();
        assert_eq!(top.hypothesis, Hypothesis::Unbalance, "{:?}", d.diagnosis);
        assert_eq!(names(&d.diagnosis), vec!["unbalance"]);
        let turn = d.unbalance.phase;
        assert!((turn.value.to_degrees() - 3.0).abs() < 0.05, "{turn:?}");
        assert!(turn.lower < turn.value && turn.value < turn.upper);
        // |e^{i·3°} − 1| = 2 sin 1.5° ≈ 0.0524.
        assert!((top.size.value - 0.0524).abs() < 0.002, "{:?}", top.size);
        assert!(d.diagnosis.explained);
    }
}
