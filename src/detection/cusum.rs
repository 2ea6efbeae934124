//! The two-sided CUSUM of one channel, its threshold from a run length, and its alerts.
//!
//! Page's CUSUM for a shift of the mean of unit-variance innovations xₜ, with reference k and a
//! per-sample allowance βₜ for the band's own bias:
//! S⁺ₜ = max(0, S⁺ₜ₋₁ + xₜ − βₜ − k), S⁻ₜ = max(0, S⁻ₜ₋₁ − xₜ − βₜ − k); an alert when either passes
//! h. The change is estimated to have started where that side last left zero (the maximum-
//! likelihood change point of the CUSUM), its size as the mean residual since.

/// Which way the residuals moved.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Direction {
    /// The measurement rose above its prediction.
    Up,
    /// The measurement fell below its prediction.
    Down,
}

impl Direction {
    /// `up` or `down`, as `detections.csv` and the Alert message name it.
    pub fn name(self) -> &'static str {
        match self {
            Direction::Up => "up",
            Direction::Down => "down",
        }
    }
}

/// A change the detector found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Alert {
    pub direction: Direction,
    /// When the statistic passed its threshold [s].
    pub time: f64,
    /// Estimated start of the change [s].
    pub onset: f64,
    /// Mean residual since the onset, in measurement-noise σ (signed) [-].
    pub shift: f64,
    /// Measurements since the onset [-].
    pub samples: u64,
}

/// What the detector stands at, for the residual chart and `/diagnostics`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Statistic {
    /// S⁺ [-].
    pub up: f64,
    /// S⁻ [-].
    pub down: f64,
    /// h [-].
    pub threshold: f64,
    /// The lag-1 autocorrelation is still being learned: no alerts yet.
    pub learning: bool,
    /// The learned lag-1 autocorrelation of the residuals [-].
    pub rho: f64,
}

/// Siegmund's approximation of the mean run length of a one-sided CUSUM with threshold `h` and
/// reference `k` on N(μ, 1) increments [samples]:
/// (e^(−2Δb) + 2Δb − 1) / (2Δ²), Δ = μ − k, b = h + 1.166.
pub fn siegmund_run_length(h: f64, k: f64, mu: f64) -> f64 {
    let d = mu - k;
    let b = h + 1.166;
    if d.abs() < 1e-9 {
        return b * b;
    }
    ((-2.0 * d * b).exp() + 2.0 * d * b - 1.0) / (2.0 * d * d)
}

/// The threshold h that gives a two-sided CUSUM of reference `k` a mean run length of `samples`
/// on N(0, 1) increments (each side twice that: 1/L = 1/L⁺ + 1/L⁻) [-].
pub fn threshold_for_run_length(samples: f64, k: f64) -> f64 {
    let target = 2.0 * samples;
    let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
    while siegmund_run_length(hi, k, 0.0) < target && hi < 1e6 {
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if siegmund_run_length(mid, k, 0.0) < target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    hi
}

/// One side of the CUSUM.
#[derive(Debug, Clone, Copy, Default)]
struct Side {
    s: f64,
    onset: f64,
    sum: f64,
    n: u64,
    raised: bool,
}

impl Side {
    /// Adds the increment `x` (already less reference and allowance) for residual `e` at `t`;
    /// true when the side passes `h` for the first time.
    fn step(&mut self, t: f64, x: f64, e: f64, h: f64) -> bool {
        if self.s == 0.0 && x > 0.0 {
            self.onset = t;
            self.sum = 0.0;
            self.n = 0;
        }
        // Capped, so that a change that ends is seen to end within about 2h/k samples.
        self.s = (self.s + x).clamp(0.0, 2.0 * h);
        if self.s > 0.0 {
            self.sum += e;
            self.n += 1;
        } else {
            self.raised = false;
        }
        if self.s > h && !self.raised {
            self.raised = true;
            return true;
        }
        false
    }
}

/// What one measurement did to the detector.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Event {
    /// Nothing changed.
    None,
    /// A change was found.
    Raised(Alert),
    /// The statistic of a raised direction came back to zero: the change is over.
    Cleared(Direction),
}

/// The detector of one channel.
#[derive(Debug, Clone)]
pub struct Cusum {
    k: f64,
    h: f64,
    limit: f64,
    learn: usize,
    learned: Vec<f64>,
    rho: Option<f64>,
    prev: Option<f64>,
    up: Side,
    down: Side,
}

impl Cusum {
    /// A detector with reference `k` and threshold `h` that learns the residuals' lag-1
    /// autocorrelation over its first `learn` measurements (0: taken as white).
    pub fn new(k: f64, h: f64, learn: usize) -> Self {
        Cusum {
            k,
            h,
            limit: f64::INFINITY,
            learn,
            learned: Vec::with_capacity(learn),
            rho: (learn == 0).then_some(0.0),
            prev: None,
            up: Side::default(),
            down: Side::default(),
        }
    }

    /// A detector with reference `k` and threshold `h` on residuals whose lag-1 autocorrelation
    /// `rho` is known (learned elsewhere), clamped to [0, 0.95].
    pub fn whitened(k: f64, h: f64, rho: f64) -> Self {
        let mut c = Cusum::new(k, h, 0);
        c.rho = Some(if rho.is_finite() {
            rho.clamp(0.0, 0.95)
        } else {
            0.0
        });
        c
    }

    /// The same detector with every increment capped at `limit` − k [noise σ] (Huber's CUSUM: a
    /// lone outlier cannot raise an alert; under no change the increments only shrink, so the
    /// run length to a false alert only grows). The cap is on the increment, after the
    /// allowance, so that a wide band's allowance does not eat what a real change adds.
    pub fn limited(mut self, limit: f64) -> Self {
        self.limit = limit;
        self
    }

    /// Where the detector stands.
    pub fn statistic(&self) -> Statistic {
        Statistic {
            up: self.up.s,
            down: self.down.s,
            threshold: self.h,
            learning: self.rho.is_none(),
            rho: self.rho.unwrap_or(f64::NAN),
        }
    }

    /// The alert in force (raised and not cleared), if any: the larger statistic's.
    pub fn raised(&self) -> Option<Direction> {
        match (self.up.raised, self.down.raised) {
            (true, true) if self.down.s > self.up.s => Some(Direction::Down),
            (true, _) => Some(Direction::Up),
            (false, true) => Some(Direction::Down),
            (false, false) => None,
        }
    }

    /// The residual `e` (in noise σ) of a measurement at `t` [s], with the band's bias
    /// allowance `allowance` (in noise σ) at its speed.
    pub fn update(&mut self, t: f64, e: f64, allowance: f64) -> Event {
        let Some(rho) = self.rho else {
            self.learned.push(e);
            if self.learned.len() >= self.learn {
                self.rho = Some(lag1_autocorrelation(&self.learned).clamp(0.0, 0.95));
                self.learned = Vec::new();
            }
            self.prev = Some(e);
            return Event::None;
        };
        // AR(1) innovation of unit variance; a shift μ of e is μ·√((1−ρ)/(1+ρ)) in it, and so
        // is the allowance.
        let scale = ((1.0 - rho) / (1.0 + rho)).sqrt();
        let x = match self.prev {
            Some(p) => (e - rho * p) / (1.0 - rho * rho).sqrt(),
            None => e * scale,
        };
        self.prev = Some(e);
        let slack = allowance * scale + self.k;
        let was = self.raised();
        // Each increment is capped at limit − k (Huber): what one measurement can add, whatever
        // the allowance; decrements are not.
        let cap = self.limit - self.k;
        let up = self.up.step(t, (x - slack).min(cap), e, self.h);
        let down = self.down.step(t, (-x - slack).min(cap), e, self.h);
        let side = |s: &Side, direction| Alert {
            direction,
            time: t,
            onset: s.onset,
            shift: s.sum / s.n.max(1) as f64,
            samples: s.n,
        };
        match (up, down, was, self.raised()) {
            (true, _, _, _) => Event::Raised(side(&self.up, Direction::Up)),
            (_, true, _, _) => Event::Raised(side(&self.down, Direction::Down)),
            (_, _, Some(d), None) => Event::Cleared(d),
            _ => Event::None,
        }
    }
}

/// The lag-1 autocorrelation of `x` about its mean [-]; 0 for fewer than 3 values.
pub(crate) fn lag1_autocorrelation(x: &[f64]) -> f64 {
    if x.len() < 3 {
        return 0.0;
    }
    let m = x.iter().sum::<f64>() / x.len() as f64;
    let var: f64 = x.iter().map(|v| (v - m) * (v - m)).sum();
    if var <= 0.0 {
        return 0.0;
    }
    let cov: f64 = x.windows(2).map(|w| (w[0] - m) * (w[1] - m)).sum();
    cov / var
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::rngs::StdRng;
    use rand::SeedableRng;
    use rand_distr::{Distribution, StandardNormal};

    fn normal(rng: &mut StdRng) -> f64 {
        StandardNormal.sample(rng)
    }

    /// Siegmund's formula against the exact run length of a known case: with k = 0 the one-sided
    /// run length is ≈ (h + 1.166)², and its limits in Δ.
    #[test]
    fn the_run_length_formula_has_its_limits() {
        assert!((siegmund_run_length(4.0, 0.0, 0.0) - 5.166f64.powi(2)).abs() < 1e-12);
        // Continuous in Δ through 0.
        let a = siegmund_run_length(4.0, 1e-6, 0.0);
        assert!((a - 5.166f64.powi(2)).abs() < 1e-3 * a);
        // Under a large shift the run length is about (h + 1.166) / Δ.
        let l = siegmund_run_length(20.0, 0.5, 3.0);
        assert!((l - (21.166 / 2.5 - 1.0 / (2.0 * 2.5 * 2.5))).abs() < 1e-9);
        let h = threshold_for_run_length(1e6, 0.5);
        assert!((siegmund_run_length(h, 0.5, 0.0) / 2e6 - 1.0).abs() < 1e-9);
    }

    /// The threshold for a mean run length of 500 samples gives that run length on white
    /// N(0, 1) residuals, measured over 2000 seeded runs (Siegmund's approximation is good to a
    /// few percent at k = 0.5).
    #[test]
    fn the_threshold_gives_the_run_length_it_was_made_for() {
        let (k, target) = (0.5, 500.0);
        let h = threshold_for_run_length(target, k);
        let mut rng = StdRng::seed_from_u64(7);
        let runs = 2000;
        let mut total = 0u64;
        for _ in 0..runs {
            let mut c = Cusum::new(k, h, 0);
            let mut n = 0u64;
            loop {
                n += 1;
                if let Event::Raised(_) = c.update(n as f64, normal(&mut rng), 0.0) {
                    break;
                }
            }
            total += n;
        }
        let mean = total as f64 / runs as f64;
        assert!(
            (mean / target - 1.0).abs() < 0.1,
            "mean run length {mean} for a target {target} (h = {h:.3})"
        );
    }

    /// 1 % of the measurements 5 × too large (80 noise σ at 2 % noise), 100,000 measurements at
    /// the one-year threshold: the clipped detector raises nothing where the unclipped one
    /// alerts at the first spike; a real 3 σ shift is still seen, a few samples later at most.
    #[test]
    fn lone_spikes_raise_nothing_once_the_innovations_are_clipped() {
        let h = threshold_for_run_length(25.0 * crate::detection::YEAR, 0.5);
        let spike = 5f64.ln() / 0.02;
        let run = |limit: f64, shift: f64| {
            let mut rng = StdRng::seed_from_u64(3);
            let mut c = Cusum::new(0.5, h, 0).limited(limit);
            let mut first = None;
            for i in 0..100_000u64 {
                let e = normal(&mut rng)
                    + if i % 100 == 37 { spike } else { 0.0 }
                    + if i >= 50_000 { shift } else { 0.0 };
                if let (Event::Raised(a), None) = (c.update(i as f64, e, 0.0), first) {
                    first = Some(a.time);
                }
            }
            first
        };
        assert_eq!(run(f64::INFINITY, 0.0), Some(37.0));
        assert_eq!(run(6.0, 0.0), None);
        let seen = run(6.0, 3.0).expect("a 3 σ shift after the spikes");
        let unclipped_shift = {
            let mut rng = StdRng::seed_from_u64(3);
            let mut c = Cusum::new(0.5, h, 0);
            (0..100_000u64)
                .find(|&i| {
                    let e = normal(&mut rng) + if i >= 50_000 { 3.0 } else { 0.0 };
                    matches!(c.update(i as f64, e, 0.0), Event::Raised(_))
                })
                .unwrap() as f64
        };
        assert!(
            (50_000.0..50_000.0 + 25.0).contains(&seen) && seen - unclipped_shift < 8.0,
            "3 σ shift seen at {seen} with spikes (clean, unclipped: {unclipped_shift})"
        );
    }

    /// On a wide band the allowance is many σ: a change that exceeds it must still be summed —
    /// the cap is on the increment, not on the residual (a residual clipped at 6 σ, less an
    /// allowance of 5.6 σ and k, would add nothing).
    #[test]
    fn a_change_beyond_a_wide_allowance_is_still_alerted() {
        let h = threshold_for_run_length(25.0 * crate::detection::YEAR, 0.5);
        let mut c = Cusum::new(0.5, h, 0).limited(6.0);
        let alerted = (0..200).find_map(|i| match c.update(i as f64, -6.5, 5.6) {
            Event::Raised(a) => Some(a),
            _ => None,
        });
        let a = alerted.expect("a −6.5 σ shift against a 5.6 σ allowance");
        assert_eq!(a.direction, Direction::Down);
        // 0.4 per measurement: ⌈19.3 / 0.4⌉ = 49.
        assert!((45.0..=50.0).contains(&a.time), "{}", a.time);
    }

    /// A shift of 3 noise σ up and, in another run, down, starting at sample 1000: alerted within
    /// a few samples, in the right direction, with the onset and the size estimated.
    #[test]
    fn a_shift_either_way_is_alerted_with_its_onset_and_size() {
        let h = threshold_for_run_length(25.0 * crate::detection::YEAR, 0.5);
        for (sign, seed) in [(1.0, 1), (-1.0, 2)] {
            let mut rng = StdRng::seed_from_u64(seed);
            let mut c = Cusum::new(0.5, h, 0);
            let mut alert = None;
            for i in 0..2000 {
                let shift = if i >= 1000 { 3.0 * sign } else { 0.0 };
                if let Event::Raised(a) = c.update(i as f64, normal(&mut rng) + shift, 0.0) {
                    alert = Some(a);
                    break;
                }
            }
            let a = alert.expect("the shift was not alerted");
            let want = if sign > 0.0 {
                Direction::Up
            } else {
                Direction::Down
            };
            assert_eq!(a.direction, want);
            assert!(a.time >= 1000.0 && a.time < 1025.0, "alerted at {}", a.time);
            assert!((a.onset - 1000.0).abs() <= 3.0, "onset {}", a.onset);
            assert!((a.shift - 3.0 * sign).abs() < 1.0, "size {}", a.shift);
        }
    }

    /// 24 h at 25 Hz of a band biased by as much as its allowance: no alert at one false alert a
    /// year. Without the allowance the same bias alerts within minutes: the calibration's own
    /// error would be integrated into a false alert.
    #[test]
    fn a_bias_within_the_allowance_never_alerts_in_a_day_and_alerts_without_it() {
        let h = threshold_for_run_length(25.0 * crate::detection::YEAR, 0.5);
        let bias = 0.8; // noise σ: the band's mean off the truth by 1.6 % at 2 % noise
        let run = |allowance: f64| {
            let mut rng = StdRng::seed_from_u64(11);
            let mut c = Cusum::new(0.5, h, 0);
            (0..25 * 86_400)
                .position(|i| {
                    let e = normal(&mut rng) + bias;
                    matches!(c.update(i as f64 / 25.0, e, allowance), Event::Raised(_))
                })
                .map(|i| i as f64 / 25.0)
        };
        assert_eq!(
            run(bias),
            None,
            "alerted within a day despite the allowance"
        );
        let t = run(0.0).expect("no alert without the allowance");
        assert!(t < 600.0, "without the allowance: alert after {t} s");
    }

    /// AR(1) residuals (ρ = 0.7, unit marginal variance) over 10⁶ samples at a threshold for a
    /// mean run length of 10⁵: whitened with the learned ρ, about the 10 alerts white residuals
    /// would give; taken as white (no learning), many times more.
    #[test]
    fn correlated_residuals_are_whitened_before_they_are_summed() {
        let h = threshold_for_run_length(1e5, 0.5);
        let count = |learn: usize| {
            let mut rng = StdRng::seed_from_u64(5);
            let rho: f64 = 0.7;
            let mut e = normal(&mut rng);
            let mut c = Cusum::new(0.5, h, learn);
            let mut alerts = 0;
            for i in 0..1_000_000 {
                e = rho * e + (1.0 - rho * rho).sqrt() * normal(&mut rng);
                if i == learn && learn > 0 {
                    let learned = c.statistic().rho;
                    assert!((learned - rho).abs() < 0.1, "learned ρ {learned}");
                }
                if let Event::Raised(_) = c.update(i as f64, e, 0.0) {
                    alerts += 1;
                    // Start again from zero, keeping what was learned.
                    c.up = Side::default();
                    c.down = Side::default();
                }
            }
            alerts
        };
        let whitened = count(1000);
        let white = count(0);
        assert!(
            whitened <= 25,
            "{whitened} alerts with whitening (10 expected)"
        );
        assert!(
            white > 5 * whitened.max(4),
            "{white} alerts without whitening"
        );
    }

    #[test]
    fn an_alert_clears_when_the_change_ends() {
        let mut c = Cusum::new(0.5, 10.0, 0);
        let mut events = Vec::new();
        for i in 0..400 {
            let e = if (100..150).contains(&i) { 3.0 } else { 0.0 };
            match c.update(i as f64, e, 0.0) {
                Event::None => {}
                ev => events.push((i, ev)),
            }
        }
        assert!(matches!(events[0], (104, Event::Raised(_))), "{events:?}");
        assert!(matches!(events[1].1, Event::Cleared(Direction::Up)));
        assert_eq!(events.len(), 2);
        assert_eq!(c.raised(), None);
    }
}
