//! The shaft angle reference θ(t), built incrementally from keyphasor pulses or stamped speed
//! samples (docs: the module doc of [`crate::signal`]).
//!
//! Angles are addressed as (whole revolution r, fraction f ∈ [0, 1)) of the current sequence, so a
//! keyphasor angle is exact: θ = 2π(r + f) with θ = 0 at the sequence's first pulse. A sequence
//! restarts (its `epoch` counts up) when the reference breaks: a pulse interval outside the ratio
//! limit of the previous one (a missed or a spurious pulse), or an interval longer than the horizon.

use std::collections::VecDeque;
use std::f64::consts::TAU;

use super::SignalError;

/// Where the shaft angle comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reference {
    /// Once-per-turn pulses (θ = 2πk at pulse k): amplitude and phase.
    Keyphasor,
    /// Stamped shaft speed samples, integrated: amplitude only (the angle's origin is arbitrary).
    Tachometer,
}

/// The most pulses or speed samples kept; older ones are forgotten first.
const MAX_HISTORY: usize = 1 << 16;

/// The answer to "when does the shaft reach this angle?".
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Lookup {
    /// At this time [s].
    At(f64),
    /// Not known yet: the reference has not reached that angle.
    Later,
    /// Before the kept history (or the sequence's start).
    Gone,
}

/// The angle reference of a tracker.
#[derive(Debug, Clone)]
pub(crate) enum AngleSource {
    Pulses(Pulses),
    Speeds(Speeds),
}

impl AngleSource {
    pub(crate) fn new(kind: Reference, ratio_limit: f64, horizon: f64) -> Self {
        match kind {
            Reference::Keyphasor => AngleSource::Pulses(Pulses {
                times: VecDeque::new(),
                first: 0,
                epoch: 0,
                ratio_limit,
                horizon,
                scatter: ScatterMeter::default(),
            }),
            Reference::Tachometer => AngleSource::Speeds(Speeds {
                samples: VecDeque::new(),
                epoch: 0,
                horizon,
            }),
        }
    }

    pub(crate) fn kind(&self) -> Reference {
        match self {
            AngleSource::Pulses(_) => Reference::Keyphasor,
            AngleSource::Speeds(_) => Reference::Tachometer,
        }
    }

    /// Counts up at every restart of the sequence.
    pub(crate) fn epoch(&self) -> u64 {
        match self {
            AngleSource::Pulses(p) => p.epoch,
            AngleSource::Speeds(s) => s.epoch,
        }
    }

    /// The time at which the shaft reaches revolution `rev` + `frac` of the sequence.
    pub(crate) fn time_at(&self, rev: u64, frac: f64) -> Lookup {
        match self {
            AngleSource::Pulses(p) => p.time_at(rev, frac),
            AngleSource::Speeds(s) => s.time_at(rev, frac),
        }
    }

    /// The first whole revolution of the sequence reached at or after `t` [s]; `None` while the
    /// reference has not reached `t`.
    pub(crate) fn first_revolution_after(&self, t: f64) -> Option<u64> {
        match self {
            AngleSource::Pulses(p) => p.first_revolution_after(t),
            AngleSource::Speeds(s) => s.first_revolution_after(t),
        }
    }

    /// The oldest kept input time [s].
    pub(crate) fn oldest(&self) -> Option<f64> {
        match self {
            AngleSource::Pulses(p) => p.times.front().copied(),
            AngleSource::Speeds(s) => s.samples.front().map(|x| x.t),
        }
    }

    /// The newest input time [s].
    pub(crate) fn newest(&self) -> Option<f64> {
        match self {
            AngleSource::Pulses(p) => p.times.back().copied(),
            AngleSource::Speeds(s) => s.samples.back().map(|x| x.t),
        }
    }

    /// The scatter of the recent keyphasor pulse intervals; `None` for a speed reference or
    /// before four pulses in a row.
    pub(crate) fn pulse_scatter(&self) -> Option<PulseScatter> {
        match self {
            AngleSource::Pulses(p) => p.scatter.get(),
            AngleSource::Speeds(_) => None,
        }
    }

    /// Forgets the history that no angle at or after `t` [s] needs.
    pub(crate) fn forget_before(&mut self, t: f64) {
        match self {
            AngleSource::Pulses(p) => p.forget_before(t),
            AngleSource::Speeds(s) => s.forget_before(t),
        }
    }
}

/// Keyphasor pulses of the current sequence.
#[derive(Debug, Clone)]
pub(crate) struct Pulses {
    /// Pulse times from sequence index `first` on [s].
    times: VecDeque<f64>,
    /// Sequence index of `times[0]`.
    first: u64,
    epoch: u64,
    /// Largest accepted ratio of consecutive pulse intervals (either way) [-].
    ratio_limit: f64,
    /// Longest accepted pulse interval [s].
    horizon: f64,
    scatter: ScatterMeter,
}

impl Pulses {
    /// Adds a pulse at `t` [s]; a notice when it restarted the sequence.
    pub(crate) fn push(&mut self, t: f64) -> Result<Option<SignalError>, SignalError> {
        if !t.is_finite() {
            return Err(SignalError::PulseTime { value: t });
        }
        let Some(&last) = self.times.back() else {
            self.times.push_back(t);
            return Ok(None);
        };
        if t <= last {
            return Err(SignalError::PulseOrder { t, previous: last });
        }
        let interval = t - last;
        let previous = match self.times.len() {
            n if n >= 2 => last - self.times[n - 2],
            _ => f64::NAN,
        };
        let ratio_ok = previous.is_nan()
            || (interval <= self.ratio_limit * previous && interval * self.ratio_limit >= previous);
        if interval > self.horizon || !ratio_ok {
            self.times.clear();
            self.times.push_back(t);
            self.first = 0;
            self.epoch += 1;
            return Ok(Some(SignalError::ReferenceRestart {
                t,
                interval,
                previous,
                limit: self.ratio_limit,
                horizon: self.horizon,
            }));
        }
        self.times.push_back(t);
        if let n @ 4.. = self.times.len() {
            let [t0, t1, t2, t3] = [n - 4, n - 3, n - 2, n - 1].map(|i| self.times[i]);
            self.scatter.push(t1 - t0, t2 - t1, t3 - t2);
        }
        if self.times.len() > MAX_HISTORY {
            self.times.pop_front();
            self.first += 1;
        }
        Ok(None)
    }

    fn pulse(&self, k: u64) -> Option<f64> {
        let i = usize::try_from(k.checked_sub(self.first)?).ok()?;
        self.times.get(i).copied()
    }

    fn last_index(&self) -> Option<u64> {
        let n = self.times.len() as u64;
        (n > 0).then(|| self.first + n - 1)
    }

    fn time_at(&self, rev: u64, frac: f64) -> Lookup {
        let Some(last) = self.last_index() else {
            return Lookup::Later;
        };
        if rev < self.first {
            return Lookup::Gone;
        }
        if frac <= 0.0 {
            return match self.pulse(rev) {
                Some(t) => Lookup::At(t),
                None => Lookup::Later,
            };
        }
        if rev.saturating_add(2) > last {
            return Lookup::Later;
        }
        let (Some(t0), Some(t1), Some(t2)) =
            (self.pulse(rev), self.pulse(rev + 1), self.pulse(rev + 2))
        else {
            return Lookup::Later;
        };
        let before = rev.checked_sub(1).and_then(|k| self.pulse(k));
        let cubic = Cubic::new(before.map(|tm| t0 - tm), t1 - t0, t2 - t1);
        Lookup::At(t0 + cubic.solve(TAU * frac.min(1.0)))
    }

    fn first_revolution_after(&self, t: f64) -> Option<u64> {
        let i = self.times.partition_point(|&x| x < t);
        (i < self.times.len()).then(|| self.first + i as u64)
    }

    fn forget_before(&mut self, t: f64) {
        // Keep the pulse before the interval holding `t`: its quadratic is part of that interval.
        let i = self.times.partition_point(|&x| x <= t);
        let drop = i.saturating_sub(2);
        self.times.drain(..drop);
        self.first += drop as u64;
    }
}

/// Pulse intervals measured by [`PulseScatter`]: the most recent this many [-].
pub const SCATTER_WINDOW: usize = 1024;

/// The scatter of keyphasor pulse intervals about their local mean, and what it does to the
/// tracked orders (docs/design.md §Order tracking, "Keyphasor jitter").
///
/// Each interval b between its neighbours a and c is compared with their mean m = (a + c)/2, which
/// follows any smooth speed change (exact for a linear trend of the intervals); `relative_rms` is
/// the rms of (b − m)/m over the last [`SCATTER_WINDOW`] intervals. Independent pulse-time errors of
/// rms σ give b − m = 1.5(e₂ − e₁) − 0.5(e₃ − e₀), of variance 5σ², so σ = rms(b − m)/√5.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PulseScatter {
    /// Intervals measured (at most [`SCATTER_WINDOW`]) [-].
    pub intervals: usize,
    /// rms of (b − m)/m [-].
    pub relative_rms: f64,
    /// The pulse-time jitter it implies, rms(b − m)/√5 [s].
    pub jitter_rms: f64,
    /// The mean pulse interval over those intervals: one revolution [s].
    pub mean_interval: f64,
}

impl PulseScatter {
    /// The rms over a revolution of the angle error at `order` the jitter leaves in the
    /// interpolated angle: 2π·order·σ/T times the rms of the interpolation's weight norm
    /// ([`jitter_gain`], 0.90 rms over a revolution) [rad].
    pub fn phase_rms(&self, order: f64) -> f64 {
        let phi = TAU * order * self.jitter_rms / self.mean_interval;
        let mean_sq = quadrature(|u| jitter_gain(u).powi(2));
        phi * mean_sq.sqrt()
    }

    /// The expected fraction the amplitude at `order` reads low: a Gaussian angle error of rms
    /// φ(u) = 2π·order·σ/T·g(u) at fraction u of the revolution averages the order's phasor to
    /// exp(−φ(u)²/2), so the bias is 1 − mean over u of exp(−φ(u)²/2) (g: [`jitter_gain`]) [-].
    pub fn amplitude_bias(&self, order: f64) -> f64 {
        let phi = TAU * order * self.jitter_rms / self.mean_interval;
        1.0 - quadrature(|u| (-0.5 * (phi * jitter_gain(u)).powi(2)).exp())
    }
}

/// The mean over u ∈ [0, 1] of `f(u)`, midpoint rule on 64 points.
fn quadrature(f: impl Fn(f64) -> f64) -> f64 {
    (0..64).map(|i| f((i as f64 + 0.5) / 64.0)).sum::<f64>() / 64.0
}

/// How independent pulse-time errors of rms 1 reach the interpolated time at fraction u ∈ [0, 1]
/// of an interval, at constant speed and to first order: √Σ wᵢ(u)² over the four pulses k−1 … k+2,
/// wᵢ the blend (1 − u)·(Lagrange on k−1, k, k+1) + u·(Lagrange on k, k+1, k+2) [-].
pub fn jitter_gain(u: f64) -> f64 {
    let w = [
        (1.0 - u) * u * (u - 1.0) / 2.0,
        (1.0 - u) * (1.0 - u * u) + u * (u - 1.0) * (u - 2.0) / 2.0,
        (1.0 - u) * u * (u + 1.0) / 2.0 + u * u * (2.0 - u),
        u * u * (u - 1.0) / 2.0,
    ];
    w.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// The last [`SCATTER_WINDOW`] interval deviations, with running sums.
#[derive(Debug, Clone, Default)]
struct ScatterMeter {
    /// (((b − m)/m)², (b − m)² [s²], m [s]) per interval.
    ring: VecDeque<(f64, f64, f64)>,
    sum: (f64, f64, f64),
    /// Pushes since the sums were last recomputed from the ring (bounds the rounding drift).
    since_exact: usize,
}

impl ScatterMeter {
    fn push(&mut self, a: f64, b: f64, c: f64) {
        let m = 0.5 * (a + c);
        let d = b - m;
        let v = ((d / m).powi(2), d * d, m);
        if !(v.0.is_finite() && v.1.is_finite() && m > 0.0) {
            return;
        }
        self.ring.push_back(v);
        self.sum = (self.sum.0 + v.0, self.sum.1 + v.1, self.sum.2 + v.2);
        if self.ring.len() > SCATTER_WINDOW {
            if let Some(o) = self.ring.pop_front() {
                self.sum = (self.sum.0 - o.0, self.sum.1 - o.1, self.sum.2 - o.2);
            }
        }
        self.since_exact += 1;
        if self.since_exact >= SCATTER_WINDOW {
            self.since_exact = 0;
            self.sum = self
                .ring
                .iter()
                .fold((0.0, 0.0, 0.0), |s, v| (s.0 + v.0, s.1 + v.1, s.2 + v.2));
        }
    }

    fn get(&self) -> Option<PulseScatter> {
        let n = self.ring.len();
        (n > 0).then(|| {
            let k = n as f64;
            PulseScatter {
                intervals: n,
                relative_rms: (self.sum.0.max(0.0) / k).sqrt(),
                jitter_rms: (self.sum.1.max(0.0) / k / 5.0).sqrt(),
                mean_interval: self.sum.2 / k,
            }
        })
    }
}

/// θ(u) − 2πk on one pulse interval of length b (u = t − t_k): the blend (1 − u/b)·q_a + (u/b)·q_b
/// of the quadratics through pulses k−1, k, k+1 (q_a) and k, k+1, k+2 (q_b) — q_b alone at the
/// sequence's start — expanded to c1·u + c2·u² + c3·u³.
#[derive(Debug, Clone, Copy)]
struct Cubic {
    /// [s]
    b: f64,
    /// [rad/s, rad/s², rad/s³]
    c: [f64; 3],
}

/// The quadratic y = c1·x + c2·x² through the origin and (x1, y1), (x2, y2).
fn through_origin(x1: f64, y1: f64, x2: f64, y2: f64) -> (f64, f64) {
    let (s1, s2) = (y1 / x1, y2 / x2);
    let c2 = (s2 - s1) / (x2 - x1);
    (s1 - c2 * x1, c2)
}

impl Cubic {
    /// `a`, `b`, `c`: the intervals before, of and after this one [s].
    fn new(a: Option<f64>, b: f64, c: f64) -> Self {
        let (b1, b2) = through_origin(b, TAU, b + c, 2.0 * TAU);
        let (a1, a2) = match a {
            Some(a) => through_origin(-a, -TAU, b, TAU),
            None => (b1, b2),
        };
        // (1 − u/b)(a1 u + a2 u²) + (u/b)(b1 u + b2 u²)
        Cubic {
            b,
            c: [a1, a2 + (b1 - a1) / b, (b2 - a2) / b],
        }
    }

    fn value(&self, u: f64) -> f64 {
        ((self.c[2] * u + self.c[1]) * u + self.c[0]) * u
    }

    fn slope(&self, u: f64) -> f64 {
        (3.0 * self.c[2] * u + 2.0 * self.c[1]) * u + self.c[0]
    }

    /// The u ∈ [0, b] with θ(u) = y: Newton's method, kept inside a bisection bracket [s].
    fn solve(&self, y: f64) -> f64 {
        let (mut lo, mut hi) = (0.0, self.b);
        let mut u = self.b * y / TAU;
        for _ in 0..60 {
            let f = self.value(u) - y;
            if f.abs() <= 1e-13 * TAU {
                break;
            }
            if f > 0.0 {
                hi = u;
            } else {
                lo = u;
            }
            let d = self.slope(u);
            let next = u - f / d;
            u = if d > 0.0 && next > lo && next < hi {
                next
            } else {
                0.5 * (lo + hi)
            };
            if hi - lo <= 1e-15 * self.b {
                break;
            }
        }
        u.clamp(0.0, self.b)
    }
}

/// One speed sample and the angle integrated up to it.
#[derive(Debug, Clone, Copy)]
struct SpeedSample {
    /// [s]
    t: f64,
    /// [rad/s]
    w: f64,
    /// θ since the sequence's first sample [rad].
    theta: f64,
}

/// Speed samples of the current sequence, integrated by the trapezoid rule.
#[derive(Debug, Clone)]
pub(crate) struct Speeds {
    samples: VecDeque<SpeedSample>,
    epoch: u64,
    /// Longest accepted interval between samples [s].
    horizon: f64,
}

impl Speeds {
    /// Adds speed `w` [rad/s] at `t` [s]; a notice when it restarted the sequence.
    pub(crate) fn push(&mut self, t: f64, w: f64) -> Result<Option<SignalError>, SignalError> {
        if !t.is_finite() {
            return Err(SignalError::SpeedTime { value: t });
        }
        if !w.is_finite() || w < 0.0 {
            return Err(SignalError::Speed { t, value: w });
        }
        let Some(&last) = self.samples.back() else {
            self.samples.push_back(SpeedSample { t, w, theta: 0.0 });
            return Ok(None);
        };
        if t <= last.t {
            return Err(SignalError::SpeedOrder {
                t,
                previous: last.t,
            });
        }
        let interval = t - last.t;
        if interval > self.horizon {
            let n = self.samples.len();
            let previous = match n {
                n if n >= 2 => last.t - self.samples[n - 2].t,
                _ => f64::NAN,
            };
            self.samples.clear();
            self.samples.push_back(SpeedSample { t, w, theta: 0.0 });
            self.epoch += 1;
            return Ok(Some(SignalError::ReferenceRestart {
                t,
                interval,
                previous,
                limit: f64::INFINITY,
                horizon: self.horizon,
            }));
        }
        let theta = last.theta + 0.5 * (last.w + w) * interval;
        if !theta.is_finite() {
            return Err(SignalError::Speed { t, value: w });
        }
        self.samples.push_back(SpeedSample { t, w, theta });
        if self.samples.len() > MAX_HISTORY {
            self.samples.pop_front();
        }
        Ok(None)
    }

    fn time_at(&self, rev: u64, frac: f64) -> Lookup {
        let (Some(first), Some(last)) = (self.samples.front(), self.samples.back()) else {
            return Lookup::Later;
        };
        let theta = TAU * (rev as f64 + frac);
        if theta < first.theta {
            return Lookup::Gone;
        }
        if theta > last.theta {
            return Lookup::Later;
        }
        let i = self.samples.partition_point(|s| s.theta <= theta);
        let (Some(a), Some(b)) = (self.samples.get(i.wrapping_sub(1)), self.samples.get(i)) else {
            return Lookup::At(last.t);
        };
        let h = b.t - a.t;
        let acc = (b.w - a.w) / h;
        let y = theta - a.theta;
        // ½·acc·u² + w_a·u = y, the root that is continuous at acc = 0.
        let disc = (a.w * a.w + 2.0 * acc * y).max(0.0);
        let den = a.w + disc.sqrt();
        let u = if den > 0.0 { 2.0 * y / den } else { h };
        Lookup::At(a.t + u.clamp(0.0, h))
    }

    fn first_revolution_after(&self, t: f64) -> Option<u64> {
        let first = self.samples.front()?;
        let last = self.samples.back()?;
        if t > last.t {
            return None;
        }
        let theta = if t <= first.t {
            first.theta
        } else {
            let i = self.samples.partition_point(|s| s.t <= t);
            let a = self.samples.get(i.wrapping_sub(1))?;
            let b = self.samples.get(i).unwrap_or(a);
            let u = t - a.t;
            let acc = if b.t > a.t {
                (b.w - a.w) / (b.t - a.t)
            } else {
                0.0
            };
            a.theta + a.w * u + 0.5 * acc * u * u
        };
        Some((theta / TAU).ceil() as u64)
    }

    fn forget_before(&mut self, t: f64) {
        let i = self.samples.partition_point(|s| s.t <= t);
        self.samples.drain(..i.saturating_sub(1));
    }
}
