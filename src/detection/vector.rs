//! The vector test of a tracked order with a keyphasor: amplitude and phase together, against a
//! learned baseline on the model's shape (docs/design.md §Detection, "The vector test").
//!
//! A measured vector z = A·e^{iφ} at speed Ω is divided by the model's response X(Ω) at the band's
//! operating point ([`VectorShape`]): w = ln(z / X(Ω)) = ln(A/|X|) + i·(φ − arg X) is, while the
//! machine is healthy, a constant (the load's level and its angle against the keyphasor mark,
//! which no model knows) plus noise. Over its first `learn_samples` measurements the test learns
//! that constant (the mean level, the circular mean angle), the noise of each component and its
//! lag-1 correlation; from then on it runs a two-sided CUSUM on each component — the amplitude
//! (up, down) and the phase (lead, lag) — each at twice the configured mean time between false
//! alerts, so that the pair has the configured one.
//!
//! What the learned constant cannot absorb is where the model's *shape* is wrong: if the machine
//! sits at another corner of the parameter box than the operating point, ln X differs by
//! d(Ω) = ln X(Ω; corner) − ln X(Ω; centre), a function of speed. The test learned the constant
//! at the speeds it saw, so at Ω the bias is d(Ω) less d's mean over those speeds; every
//! increment gives up the largest such bias over the box's corners, plus the interpolation error of
//! the shape and the baseline's own standard error (z·σ/√n, widened for correlation). At the
//! speeds it learned at this is nearly nothing; far from them, where the box lets the shape
//! differ, it is what the box allows. An acceptance region of commercial diagnostics is the same
//! idea at one speed, drawn by hand.
//!
//! Pure: no clock; the caller passes times.

use super::cusum::{lag1_autocorrelation, Cusum, Direction, Event, Statistic};
use super::shape::{wrap, ShapeAt, VectorShape};
use super::{threshold_for_run_length, DetectionConfig};

/// The two components of the vector test.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Component {
    /// ln of the amplitude.
    Amplitude,
    /// The phase [rad].
    Phase,
}

impl Component {
    pub const BOTH: [Component; 2] = [Component::Amplitude, Component::Phase];

    /// `amplitude` or `phase`.
    pub fn name(self) -> &'static str {
        match self {
            Component::Amplitude => "amplitude",
            Component::Phase => "phase",
        }
    }

    /// How `detections.csv` and the VectorAlert message name a direction of this component:
    /// `up`/`down` for the amplitude, `lead`/`lag` for the phase (φ grows: the vector leads).
    pub fn direction_name(self, d: Direction) -> &'static str {
        match (self, d) {
            (Component::Amplitude, Direction::Up) => "up",
            (Component::Amplitude, Direction::Down) => "down",
            (Component::Phase, Direction::Up) => "lead",
            (Component::Phase, Direction::Down) => "lag",
        }
    }

    fn index(self) -> usize {
        self as usize
    }
}

/// The healthy vector the test learned.
#[derive(Debug, Clone, PartialEq)]
pub struct Baseline {
    /// Mean of ln(A / |X|) [-].
    pub level: f64,
    /// Circular mean of φ − arg X [rad].
    pub angle: f64,
    /// Noise σ of (ln A, φ) about the baseline [-, rad].
    pub noise: [f64; 2],
    /// Lag-1 autocorrelation of each component [-].
    pub rho: [f64; 2],
    /// Measurements it was learned on [-].
    pub samples: usize,
    /// The median speed it was learned at: the polar plot's reference [rad/s].
    pub reference_speed: f64,
    /// Each corner's mean deviation d over the learned speeds [-, rad].
    corners: Vec<[f64; 2]>,
}

/// The smallest noise σ the test takes, so that a noiseless simulation does not divide by zero
/// [-, rad].
const NOISE_FLOOR: f64 = 1e-6;

/// A change the vector test found and that is in force.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VectorChange {
    pub component: Component,
    pub direction: Direction,
    /// When it was alerted [s].
    pub raised_at: f64,
    /// Its estimated start [s].
    pub onset: f64,
    /// Mean residual since the onset, in noise σ [-].
    pub shift: f64,
    /// The change: relative, of the amplitude [-]; of the phase [rad].
    pub size: f64,
}

/// What one measurement did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum VectorEvent {
    Raised(VectorChange),
    /// The change of this component and direction is over at this time [s].
    Cleared(Component, Direction, f64),
}

/// The residual of the last measurement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VectorResidual {
    /// Its speed [rad/s].
    pub speed: f64,
    /// (ln A, φ) less the baseline's prediction at this speed [-, rad].
    pub residual: [f64; 2],
    /// The same in noise σ [-].
    pub standardized: [f64; 2],
    /// The bias bound given up per increment, in noise σ [-].
    pub allowance: [f64; 2],
}

/// One learned measurement.
#[derive(Debug, Clone)]
struct Learned {
    speed: f64,
    w: [f64; 2],
    corners: Vec<[f64; 2]>,
}

/// The vector test of one channel.
#[derive(Debug, Clone)]
pub struct VectorTest {
    config: DetectionConfig,
    nuisance_z: f64,
    learned: Vec<Learned>,
    baseline: Option<Baseline>,
    cusums: Option<[Cusum; 2]>,
    changes: [Option<VectorChange>; 2],
    last: Option<VectorResidual>,
}

impl VectorTest {
    pub fn new(config: DetectionConfig) -> Self {
        VectorTest {
            nuisance_z: config.nuisance_z(),
            config,
            learned: Vec::new(),
            baseline: None,
            cusums: None,
            changes: [None; 2],
            last: None,
        }
    }

    /// The settings it runs with.
    pub fn config(&self) -> &DetectionConfig {
        &self.config
    }

    /// Each component's threshold: the two-sided run length of twice the configured interval
    /// [-].
    pub fn threshold(&self) -> f64 {
        let c = &self.config;
        threshold_for_run_length(2.0 * c.false_alarm_interval * c.sample_rate, c.reference())
    }

    /// The learned baseline, once learned.
    pub fn baseline(&self) -> Option<&Baseline> {
        self.baseline.as_ref()
    }

    /// Still learning the baseline: no alert yet.
    pub fn learning(&self) -> bool {
        self.baseline.is_none()
    }

    /// It has taken at least one measurement (learned or tested).
    pub fn has_learned_any(&self) -> bool {
        !self.learned.is_empty() || self.baseline.is_some()
    }

    /// The changes in force, amplitude first.
    pub fn changes(&self) -> impl Iterator<Item = &VectorChange> {
        self.changes.iter().flatten()
    }

    /// The residual of the last measurement, if it was tested (not while learning, not outside
    /// the shape).
    pub fn last(&self) -> Option<VectorResidual> {
        self.last
    }

    /// Each component's statistic (amplitude, phase); NaN statistics while learning.
    pub fn statistics(&self) -> [Statistic; 2] {
        match &self.cusums {
            Some(c) => [c[0].statistic(), c[1].statistic()],
            None => {
                [Statistic {
                    up: f64::NAN,
                    down: f64::NAN,
                    threshold: self.threshold(),
                    learning: true,
                    rho: f64::NAN,
                }; 2]
            }
        }
    }

    /// w = (ln A − ln|X|, φ − arg X) [-, rad], φ wrapped near the baseline's angle once known.
    fn ratio(&self, shape: &ShapeAt, amplitude: f64, phase: f64) -> [f64; 2] {
        let p = wrap(phase - shape.centre[1]);
        let p = match &self.baseline {
            Some(b) => b.angle + wrap(p - b.angle),
            None => p,
        };
        [amplitude.ln() - shape.centre[0], p]
    }

    /// The vector (`amplitude` [m, m/s, m/s²], `phase` [rad]) measured at `t` [s] and `speed`
    /// [rad/s], against `shape`. Nothing outside the shape's range or for a non-positive or
    /// non-finite amplitude or phase (the caller counts those).
    pub fn update(
        &mut self,
        t: f64,
        speed: f64,
        amplitude: f64,
        phase: f64,
        shape: &VectorShape,
    ) -> Vec<VectorEvent> {
        self.last = None;
        if !(amplitude > 0.0 && amplitude.is_finite() && phase.is_finite()) {
            return Vec::new();
        }
        let Some(at) = shape.at(speed) else {
            return Vec::new();
        };
        let w = self.ratio(&at, amplitude, phase);
        if self.baseline.is_none() {
            self.learned.push(Learned {
                speed,
                w,
                corners: at.corners,
            });
            if self.learned.len() >= (self.config.learn_samples as usize).max(3) {
                self.learn();
            }
            return Vec::new();
        }
        self.test(t, speed, w, &at)
    }

    /// The baseline from the learned measurements, and the two detectors on it.
    fn learn(&mut self) {
        let l = std::mem::take(&mut self.learned);
        let n = l.len() as f64;
        let level = l.iter().map(|s| s.w[0]).sum::<f64>() / n;
        let (sin, cos) = l
            .iter()
            .fold((0.0, 0.0), |(s, c), x| (s + x.w[1].sin(), c + x.w[1].cos()));
        let angle = sin.atan2(cos);
        let centre = [level, angle];
        let residuals: [Vec<f64>; 2] = std::array::from_fn(|k| {
            l.iter()
                .map(|s| {
                    let d = s.w[k] - centre[k];
                    if k == 1 {
                        wrap(d)
                    } else {
                        d
                    }
                })
                .collect()
        });
        let noise = std::array::from_fn(|k| {
            let v = residuals[k].iter().map(|e| e * e).sum::<f64>() / (n - 1.0);
            v.sqrt().max(NOISE_FLOOR)
        });
        let rho = std::array::from_fn(|k| lag1_autocorrelation(&residuals[k]).clamp(0.0, 0.95));
        let corners = (0..l[0].corners.len())
            .map(|j| std::array::from_fn(|k| l.iter().map(|s| s.corners[j][k]).sum::<f64>() / n))
            .collect();
        let mut speeds: Vec<f64> = l.iter().map(|s| s.speed).collect();
        speeds.sort_by(f64::total_cmp);
        let (k, h) = (self.config.reference(), self.threshold());
        let limit = self.config.innovation_limit;
        self.cusums = Some(std::array::from_fn(|c| {
            Cusum::whitened(k, h, rho[c]).limited(limit)
        }));
        self.baseline = Some(Baseline {
            level,
            angle,
            noise,
            rho,
            samples: l.len(),
            reference_speed: speeds[speeds.len() / 2],
            corners,
        });
    }

    /// The bias bound at this speed per component, in its own units [-, rad]: the largest
    /// corner's deviation from what the baseline absorbed, the interpolation error, and the
    /// baseline's standard error at the nuisance coverage.
    fn bias_bound(&self, b: &Baseline, at: &ShapeAt) -> [f64; 2] {
        std::array::from_fn(|k| {
            let shape = at
                .corners
                .iter()
                .zip(&b.corners)
                .map(|(d, c)| {
                    let e = d[k] - c[k];
                    if k == 1 {
                        wrap(e).abs()
                    } else {
                        e.abs()
                    }
                })
                .fold(0.0, f64::max);
            let r = b.rho[k];
            let standard_error = b.noise[k] * ((1.0 + r) / (1.0 - r) / b.samples as f64).sqrt();
            shape + at.interpolation[k] + self.nuisance_z * standard_error
        })
    }

    fn test(&mut self, t: f64, speed: f64, w: [f64; 2], at: &ShapeAt) -> Vec<VectorEvent> {
        let b = self.baseline.as_ref().expect("tested after learning");
        let residual = [w[0] - b.level, w[1] - b.angle];
        let bound = self.bias_bound(b, at);
        let standardized = std::array::from_fn(|k| residual[k] / b.noise[k]);
        let allowance = std::array::from_fn(|k| bound[k] / b.noise[k]);
        let noise = b.noise;
        self.last = Some(VectorResidual {
            speed,
            residual,
            standardized,
            allowance,
        });
        if !self.config.enabled {
            return Vec::new();
        }
        let cusums = self.cusums.as_mut().expect("made with the baseline");
        let mut events = Vec::new();
        for c in Component::BOTH {
            let i = c.index();
            match cusums[i].update(t, standardized[i], allowance[i]) {
                Event::None => {}
                Event::Raised(a) => {
                    let size = match c {
                        Component::Amplitude => (a.shift * noise[i]).exp_m1(),
                        Component::Phase => a.shift * noise[i],
                    };
                    let ch = VectorChange {
                        component: c,
                        direction: a.direction,
                        raised_at: a.time,
                        onset: a.onset,
                        shift: a.shift,
                        size,
                    };
                    self.changes[i] = Some(ch);
                    events.push(VectorEvent::Raised(ch));
                }
                Event::Cleared(d) => {
                    self.changes[i] = None;
                    events.push(VectorEvent::Cleared(c, d, t));
                }
            }
        }
        events
    }

    /// The measured vector carried to the baseline's reference speed along the model's shape,
    /// (amplitude, phase) [m, rad]: where it would sit on the polar plot if the machine ran at
    /// that speed. None before the baseline or outside the shape.
    pub fn compensated(
        &self,
        shape: &VectorShape,
        speed: f64,
        amplitude: f64,
        phase: f64,
    ) -> Option<(f64, f64)> {
        let b = self.baseline.as_ref()?;
        let here = shape.at(speed)?;
        let there = shape.at(b.reference_speed)?;
        let a = amplitude * (there.centre[0] - here.centre[0]).exp();
        Some((a, wrap(phase - here.centre[1] + there.centre[1])))
    }

    /// The acceptance region of one measurement at the reference speed, at `coverage` of the
    /// noise and the bias bound there: (amplitude low, high, phase centre, half-width) [m, m, rad,
    /// rad]. None before the baseline.
    pub fn acceptance_region(&self, shape: &VectorShape, z: f64) -> Option<[f64; 4]> {
        let b = self.baseline.as_ref()?;
        let at = shape.at(b.reference_speed)?;
        let bound = self.bias_bound(b, &at);
        let half = |k: usize| bound[k] + z * b.noise[k];
        let ln_mid = b.level + at.centre[0];
        Some([
            (ln_mid - half(0)).exp(),
            (ln_mid + half(0)).exp(),
            wrap(b.angle + at.centre[1]),
            half(1),
        ])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::c64;
    use rand::rngs::StdRng;
    use rand::SeedableRng;
    use rand_distr::{Distribution, StandardNormal};

    /// One degree of freedom through its resonance; the corners soften and stiffen it by 2 %.
    fn shape() -> VectorShape {
        shape_with(&[0.98, 1.02])
    }

    fn shape_with(corner_stiffness: &[f64]) -> VectorShape {
        let (wn, zeta) = (100.0, 0.05);
        let x = |w: f64, k: f64| {
            c64::new(1e-3, 0.0) / c64::new(k * wn * wn - w * w, 2.0 * zeta * wn * w)
        };
        let speeds: Vec<f64> = (0..=400).map(|i| 50.0 + 0.5 * i as f64).collect();
        let centre: Vec<c64> = speeds.iter().map(|&w| x(w, 1.0)).collect();
        let corners: Vec<Vec<c64>> = corner_stiffness
            .iter()
            .map(|&k| speeds.iter().map(|&w| x(w, k)).collect())
            .collect();
        VectorShape::from_responses(&speeds, &centre, &corners).unwrap()
    }

    fn config(interval_samples: f64) -> DetectionConfig {
        DetectionConfig {
            false_alarm_interval: interval_samples,
            sample_rate: 1.0,
            learn_samples: 200,
            ..Default::default()
        }
    }

    /// Healthy vectors of the centre model of `s` at speeds sweeping 70–90 rad/s, load 2∠40°, noise
    /// `sigma` on each component; from `change_at` on the load is multiplied by `change`.
    fn run_on(
        s: &VectorShape,
        test: &mut VectorTest,
        n: usize,
        sigma: f64,
        change_at: usize,
        change: c64,
        seed: u64,
    ) -> Vec<(usize, VectorEvent)> {
        let mut rng = StdRng::seed_from_u64(seed);
        let g = c64::from_polar(2.0, 40f64.to_radians());
        let mut out = Vec::new();
        for i in 0..n {
            let w = 80.0 + 10.0 * (i as f64 * 0.01).sin();
            let at = s.at(w).unwrap();
            let x = c64::from_polar(at.centre[0].exp(), at.centre[1]);
            let mut z = g * x;
            if i >= change_at {
                z *= change;
            }
            let e: [f64; 2] = std::array::from_fn(|_| StandardNormal.sample(&mut rng));
            let z = z * c64::from_polar((sigma * e[0]).exp(), sigma * e[1]);
            for ev in test.update(i as f64, w, z.norm(), z.arg(), s) {
                out.push((i, ev));
            }
        }
        out
    }

    #[test]
    fn the_baseline_is_the_load_and_its_angle() {
        let mut t = VectorTest::new(config(1e6));
        run_on(&shape(), &mut t, 300, 0.001, usize::MAX, c64::ONE, 1);
        let b = t.baseline().unwrap();
        assert!((b.level - 2f64.ln()).abs() < 3e-4, "{}", b.level);
        assert!((b.angle - 40f64.to_radians()).abs() < 3e-4, "{}", b.angle);
        for k in 0..2 {
            assert!((b.noise[k] / 0.001 - 1.0).abs() < 0.15, "{:?}", b.noise);
        }
    }

    /// A turn of the load by 3° with its magnitude unchanged (a moved unbalance): the amplitude
    /// never changes, so no test of the amplitude can see it; the phase test does, and says
    /// `lead` with the size.
    #[test]
    fn a_turn_of_the_vector_that_keeps_its_amplitude_is_seen_by_the_phase() {
        let mut t = VectorTest::new(config(1e6));
        let turn = c64::from_polar(1.0, 3f64.to_radians());
        let events = run_on(&shape(), &mut t, 1500, 0.01, 600, turn, 2);
        let raised: Vec<_> = events
            .iter()
            .filter_map(|(i, e)| match e {
                VectorEvent::Raised(c) => Some((*i, *c)),
                _ => None,
            })
            .collect();
        assert!(!raised.is_empty(), "not raised");
        let (i, c) = raised[0];
        assert_eq!(c.component, Component::Phase);
        assert_eq!(c.component.direction_name(c.direction), "lead");
        assert!((600..640).contains(&i), "raised at {i}");
        assert!((c.onset - 600.0).abs() <= 5.0, "onset {}", c.onset);
        assert!(
            (c.size.to_degrees() - 3.0).abs() < 0.6,
            "{}°",
            c.size.to_degrees()
        );
        assert!(
            raised.iter().all(|(_, c)| c.component == Component::Phase),
            "{raised:?}"
        );
    }

    /// Healthy runs give false alerts at about the configured rate: 40 runs of 20 000 tested
    /// measurements at an interval of 5 000 samples allow 160 on average. The shape has no
    /// corners (the model is exact), so the allowance is the baseline's own error alone and the
    /// count tests the thresholds, not the allowance.
    #[test]
    fn healthy_runs_raise_no_more_than_the_configured_rate() {
        let exact = shape_with(&[]);
        let mut alerts = 0;
        for seed in 0..40 {
            let mut t = VectorTest::new(config(5_000.0));
            let events = run_on(
                &exact,
                &mut t,
                20_200,
                0.01,
                usize::MAX,
                c64::ONE,
                100 + seed,
            );
            alerts += events
                .iter()
                .filter(|(_, e)| matches!(e, VectorEvent::Raised(_)))
                .count();
        }
        assert!(alerts <= 160, "{alerts} false alerts, 160 allowed");
        eprintln!("{alerts} false alerts in 40 × 20 000 measurements, 160 allowed");
    }

    #[test]
    fn the_compensated_vector_of_a_healthy_machine_sits_in_its_acceptance_region() {
        let mut t = VectorTest::new(config(1e6));
        run_on(&shape(), &mut t, 300, 0.002, usize::MAX, c64::ONE, 4);
        let s = shape();
        let [lo, hi, centre, half] = t.acceptance_region(&s, 3.0).unwrap();
        let g = c64::from_polar(2.0, 40f64.to_radians());
        for w in [72.0, 80.0, 89.0] {
            let at = s.at(w).unwrap();
            let z = g * c64::from_polar(at.centre[0].exp(), at.centre[1]);
            let (a, p) = t.compensated(&s, w, z.norm(), z.arg()).unwrap();
            assert!(a > lo && a < hi, "{w}: {a} not in {lo}..{hi}");
            assert!(
                wrap(p - centre).abs() < half,
                "{w}: {p} vs {centre} ± {half}"
            );
        }
    }
}
