//! Seeded synthetic vibration signals for tests, benchmarks and demos: a shaft speed profile, order
//! components whose amplitude may follow the speed, Gaussian broadband noise at a given SNR; out
//! come the samples, the exact keyphasor pulse times and tachometer speed samples.
//!
//! θ(t) is exact for a ramp or a speed table (piecewise quadratic; the pulse times solve the
//! quadratic), and integrated by 5-point Gauss–Legendre per sample interval for a speed function
//! (pulse times by Newton's method on that integral). The signal is
//! x(t) = Σ A_c(Ω(t))·cos(k_c·θ(t) + φ_c) + noise, θ = 2πk at keyphasor pulse k.

use std::f64::consts::TAU;
use std::fmt;

use rand::rngs::StdRng;
use rand_distr::{Distribution, StandardNormal};

use super::{SignalError, MAX_SAMPLE_RATE};

/// A function of time or of speed, e.g. Ω(t) [rad/s] or A(Ω) [any unit].
pub type Curve = Box<dyn Fn(f64) -> f64 + Send + Sync>;

/// A vector of speed: Ω [rad/s] ↦ (amplitude [any unit], phase added to the component's [rad]).
pub type VectorCurve = Box<dyn Fn(f64) -> (f64, f64) + Send + Sync>;

/// The most samples, pulses or speed samples a record may hold [-].
pub const MAX_RECORD: usize = 100_000_000;

/// Shaft speed against time.
pub enum SpeedProfile {
    /// Constant acceleration from `from` to `to` over `duration`, then held at `to` [rad/s, rad/s, s].
    Ramp { from: f64, to: f64, duration: f64 },
    /// Piecewise-linear (time [s], speed [rad/s]) points, times increasing from ≥ 0; held at the
    /// first speed before the first point and at the last after the last.
    Table(Vec<(f64, f64)>),
    /// Any Ω(t) ≥ 0 [rad/s], integrated numerically.
    Function(Curve),
}

/// A component's amplitude.
pub enum Amplitude {
    /// The same at every speed [any unit].
    Constant(f64),
    /// A(Ω), Ω in [rad/s] [any unit].
    OfSpeed(Curve),
    /// A(Ω) and a phase ψ(Ω) added to φ: a component whose phase turns with speed, as a
    /// response does through a resonance [any unit, rad].
    VectorOfSpeed(VectorCurve),
}

/// One order component: A·cos(k·θ + φ).
pub struct Component {
    /// k [-].
    pub order: f64,
    pub amplitude: Amplitude,
    /// φ [rad].
    pub phase: f64,
}

/// What to generate.
pub struct Synth {
    pub profile: SpeedProfile,
    /// θ(0) [rad].
    pub start_angle: f64,
    pub components: Vec<Component>,
    /// [Hz]
    pub sample_rate: f64,
    /// Length of the record; samples at n / sample_rate for n·(1/sample_rate) < duration [s].
    pub duration: f64,
    /// Signal-to-noise ratio against the clean signal's mean power over the record; `None`: no
    /// noise [dB].
    pub snr_db: Option<f64>,
    /// Rate of the tachometer speed samples, from t = 0 [Hz].
    pub speed_rate: f64,
}

/// A generated record.
#[derive(Debug, Clone, PartialEq)]
pub struct Record {
    /// [Hz]
    pub sample_rate: f64,
    /// Sample n at n / sample_rate [s] [unit of the amplitudes].
    pub samples: Vec<f64>,
    /// Keyphasor pulse times, where θ crosses 2πk [s].
    pub pulses: Vec<f64>,
    /// Tachometer samples (time [s], speed [rad/s]).
    pub speeds: Vec<(f64, f64)>,
    /// Mean power of the clean signal [unit²].
    pub signal_power: f64,
    /// Standard deviation of the added noise [unit].
    pub noise_std: f64,
}

impl fmt::Debug for SpeedProfile {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SpeedProfile::Ramp { from, to, duration } => f
                .debug_struct("Ramp")
                .field("from", from)
                .field("to", to)
                .field("duration", duration)
                .finish(),
            SpeedProfile::Table(t) => f.debug_tuple("Table").field(t).finish(),
            SpeedProfile::Function(_) => f.write_str("Function(..)"),
        }
    }
}

impl fmt::Debug for Amplitude {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Amplitude::Constant(a) => f.debug_tuple("Constant").field(a).finish(),
            Amplitude::OfSpeed(_) => f.write_str("OfSpeed(..)"),
            Amplitude::VectorOfSpeed(_) => f.write_str("VectorOfSpeed(..)"),
        }
    }
}

fn bad(field: &'static str, value: f64, expected: &'static str) -> SignalError {
    SignalError::Config {
        field,
        value,
        expected,
    }
}

/// Speed linear between knots, θ quadratic; knot 0 at t = 0.
struct Piecewise {
    t: Vec<f64>,
    w: Vec<f64>,
    theta: Vec<f64>,
}

impl Piecewise {
    fn new(points: &[(f64, f64)], start_angle: f64) -> Self {
        let mut t = vec![0.0];
        let mut w = vec![points.first().map_or(0.0, |p| p.1)];
        for &(ti, wi) in points {
            if ti > 0.0 {
                t.push(ti);
                w.push(wi);
            } else {
                w[0] = wi;
            }
        }
        let mut theta = vec![start_angle];
        for i in 1..t.len() {
            theta.push(theta[i - 1] + 0.5 * (w[i - 1] + w[i]) * (t[i] - t[i - 1]));
        }
        Piecewise { t, w, theta }
    }

    fn segment(&self, t: f64) -> usize {
        self.t.partition_point(|&x| x <= t).saturating_sub(1)
    }

    /// Speed slope after knot i [rad/s²].
    fn slope(&self, i: usize) -> f64 {
        match (self.t.get(i + 1), self.w.get(i + 1)) {
            (Some(t1), Some(w1)) => (w1 - self.w[i]) / (t1 - self.t[i]),
            _ => 0.0,
        }
    }

    fn speed(&self, t: f64) -> f64 {
        let i = self.segment(t);
        self.w[i] + self.slope(i) * (t - self.t[i]).max(0.0)
    }

    fn angle(&self, t: f64) -> f64 {
        let i = self.segment(t);
        let u = t - self.t[i];
        if u < 0.0 {
            return self.theta[0] + self.w[0] * u;
        }
        self.theta[i] + self.w[i] * u + 0.5 * self.slope(i) * u * u
    }

    /// Times in [0, end] where θ = 2πk, in order [s].
    fn pulses(&self, end: f64, cap: usize) -> Result<Vec<f64>, SignalError> {
        let mut out = Vec::new();
        for i in 0..self.t.len() {
            let t_end = self.t.get(i + 1).copied().unwrap_or(end).min(end);
            if t_end < self.t[i] {
                break;
            }
            let last = i + 1 == self.t.len() || t_end >= end;
            let th_end = self.angle(t_end);
            let (w, a) = (self.w[i], self.slope(i));
            let mut k = (self.theta[i] / TAU).ceil();
            while TAU * k < th_end || (last && TAU * k <= th_end) {
                let y = TAU * k - self.theta[i];
                let den = w + (w * w + 2.0 * a * y).max(0.0).sqrt();
                let u = if den > 0.0 { 2.0 * y / den } else { 0.0 };
                out.push(self.t[i] + u);
                if out.len() > cap {
                    return Err(bad("duration", end, "too many keyphasor pulses"));
                }
                k += 1.0;
            }
            if last {
                break;
            }
        }
        Ok(out)
    }
}

/// ∫ f over [a, b] by 5-point Gauss–Legendre.
fn gauss5(f: &dyn Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    const X: [f64; 5] = [
        0.0,
        0.538_469_310_105_683,
        -0.538_469_310_105_683,
        0.906_179_845_938_664,
        -0.906_179_845_938_664,
    ];
    const W: [f64; 5] = [
        0.568_888_888_888_889,
        0.478_628_670_499_366,
        0.478_628_670_499_366,
        0.236_926_885_056_189,
        0.236_926_885_056_189,
    ];
    let (m, h) = (0.5 * (a + b), 0.5 * (b - a));
    X.iter().zip(W).map(|(x, w)| w * f(m + h * x)).sum::<f64>() * h
}

impl Synth {
    fn piecewise(&self) -> Option<Piecewise> {
        match &self.profile {
            SpeedProfile::Ramp { from, to, duration } => Some(Piecewise::new(
                &[(0.0, *from), (*duration, *to)],
                self.start_angle,
            )),
            SpeedProfile::Table(p) => Some(Piecewise::new(p, self.start_angle)),
            SpeedProfile::Function(_) => None,
        }
    }

    /// Ω(t) [rad/s].
    pub fn speed_at(&self, t: f64) -> f64 {
        match &self.profile {
            SpeedProfile::Function(f) => f(t),
            _ => self.piecewise().map_or(f64::NAN, |p| p.speed(t)),
        }
    }

    /// θ(t), exact for a ramp or table; composite Gauss–Legendre for a function (1 ms steps, at
    /// most 10⁷) [rad].
    pub fn angle_at(&self, t: f64) -> f64 {
        match &self.profile {
            SpeedProfile::Function(f) => {
                let steps = (t.abs() * 1000.0).ceil().clamp(1.0, 1e7) as usize;
                let h = t / steps as f64;
                let sum: f64 = (0..steps)
                    .map(|i| gauss5(f, i as f64 * h, (i + 1) as f64 * h))
                    .sum();
                self.start_angle + sum
            }
            _ => self.piecewise().map_or(f64::NAN, |p| p.angle(t)),
        }
    }

    /// The clean amplitude of component `c` at time `t` (`None`: no such component) [unit].
    pub fn amplitude_at(&self, c: usize, t: f64) -> Option<f64> {
        Some(match &self.components.get(c)?.amplitude {
            Amplitude::Constant(a) => *a,
            Amplitude::OfSpeed(f) => f(self.speed_at(t)),
            Amplitude::VectorOfSpeed(f) => f(self.speed_at(t)).0,
        })
    }

    fn validate(&self) -> Result<usize, SignalError> {
        let fs = self.sample_rate;
        if !(fs.is_finite() && fs > 0.0 && fs <= MAX_SAMPLE_RATE) {
            return Err(SignalError::SampleRate { value: fs });
        }
        let d = self.duration;
        if !(d.is_finite() && d > 0.0 && d * fs <= MAX_RECORD as f64) {
            return Err(bad("duration", d, "finite, > 0, ≤ 1e8 samples [s]"));
        }
        if !self.start_angle.is_finite() {
            return Err(bad("start_angle", self.start_angle, "finite [rad]"));
        }
        let r = self.speed_rate;
        if !(r.is_finite() && r > 0.0 && r * d <= MAX_RECORD as f64) {
            return Err(bad("speed_rate", r, "finite, > 0, ≤ 1e8 samples [Hz]"));
        }
        if let Some(s) = self.snr_db.filter(|s| !s.is_finite()) {
            return Err(bad("snr_db", s, "finite [dB]"));
        }
        for c in &self.components {
            if !(c.order.is_finite() && c.order > 0.0) {
                return Err(bad("components.order", c.order, "finite and > 0"));
            }
            if !c.phase.is_finite() {
                return Err(bad("components.phase", c.phase, "finite [rad]"));
            }
            if let Amplitude::Constant(a) = c.amplitude {
                if !a.is_finite() {
                    return Err(bad("components.amplitude", a, "finite"));
                }
            }
        }
        match &self.profile {
            SpeedProfile::Ramp { from, to, duration } => {
                for v in [*from, *to] {
                    if !(v.is_finite() && v >= 0.0) {
                        return Err(bad("profile.speed", v, "finite and ≥ 0 [rad/s]"));
                    }
                }
                if !(duration.is_finite() && *duration > 0.0) {
                    return Err(bad("profile.duration", *duration, "finite and > 0 [s]"));
                }
            }
            SpeedProfile::Table(p) => {
                if p.is_empty() {
                    return Err(bad("profile.table", 0.0, "at least one point"));
                }
                let mut prev = f64::NEG_INFINITY;
                for &(t, w) in p {
                    if !(t.is_finite() && t >= 0.0 && t > prev) {
                        return Err(bad("profile.time", t, "finite, ≥ 0, increasing [s]"));
                    }
                    if !(w.is_finite() && w >= 0.0) {
                        return Err(bad("profile.speed", w, "finite and ≥ 0 [rad/s]"));
                    }
                    prev = t;
                }
            }
            SpeedProfile::Function(_) => {}
        }
        Ok(((d * fs).ceil() as usize).max(1))
    }

    /// The record, its noise drawn from `rng`.
    pub fn generate(&self, rng: &mut StdRng) -> Result<Record, SignalError> {
        let n = self.validate()?;
        let fs = self.sample_rate;
        let mut theta = Vec::with_capacity(n);
        let mut speed = Vec::with_capacity(n);
        let pulses = match (&self.profile, self.piecewise()) {
            (_, Some(p)) => {
                for i in 0..n {
                    let t = i as f64 / fs;
                    theta.push(p.angle(t));
                    speed.push(p.speed(t));
                }
                p.pulses((n - 1) as f64 / fs, MAX_RECORD)?
            }
            (SpeedProfile::Function(f), None) => self.integrate(f, n, &mut theta, &mut speed)?,
            _ => Vec::new(),
        };
        let mut samples = vec![0.0; n];
        for c in &self.components {
            for (i, x) in samples.iter_mut().enumerate() {
                let (a, p) = match &c.amplitude {
                    Amplitude::Constant(a) => (*a, 0.0),
                    Amplitude::OfSpeed(g) => (g(speed[i]), 0.0),
                    Amplitude::VectorOfSpeed(g) => g(speed[i]),
                };
                *x += a * (c.order * theta[i] + c.phase + p).cos();
            }
        }
        let signal_power = samples.iter().map(|x| x * x).sum::<f64>() / n as f64;
        if !signal_power.is_finite() {
            return Err(bad(
                "components.amplitude",
                signal_power,
                "a finite signal power",
            ));
        }
        let noise_std = self
            .snr_db
            .map_or(0.0, |s| (signal_power / 10f64.powf(s / 10.0)).sqrt());
        if noise_std > 0.0 {
            for x in &mut samples {
                let z: f64 = StandardNormal.sample(rng);
                *x += noise_std * z;
            }
        }
        let m = (self.duration * self.speed_rate).ceil() as usize;
        let speeds = (0..m)
            .map(|i| i as f64 / self.speed_rate)
            .map(|t| (t, self.speed_at(t)))
            .collect();
        Ok(Record {
            sample_rate: fs,
            samples,
            pulses,
            speeds,
            signal_power,
            noise_std,
        })
    }

    /// θ and Ω at the sample times for a speed function, and the pulse times.
    fn integrate(
        &self,
        f: &Curve,
        n: usize,
        theta: &mut Vec<f64>,
        speed: &mut Vec<f64>,
    ) -> Result<Vec<f64>, SignalError> {
        let fs = self.sample_rate;
        let mut pulses = Vec::new();
        let mut th = self.start_angle;
        for i in 0..n {
            let t = i as f64 / fs;
            let w = f(t);
            if !(w.is_finite() && w >= 0.0) {
                return Err(bad("profile.speed", w, "finite and ≥ 0 [rad/s]"));
            }
            theta.push(th);
            speed.push(w);
            if i + 1 == n {
                if (th / TAU).fract() == 0.0 {
                    pulses.push(t);
                }
                break;
            }
            let next = th + gauss5(f, t, t + 1.0 / fs);
            let mut k = (th / TAU).ceil();
            while TAU * k < next {
                let y = TAU * k - th;
                let mut u = y / (next - th) / fs;
                for _ in 0..8 {
                    let g = gauss5(f, t, t + u) - y;
                    let d = f(t + u);
                    if d.is_nan() || d <= 0.0 {
                        break;
                    }
                    u = (u - g / d).clamp(0.0, 1.0 / fs);
                }
                pulses.push(t + u);
                if pulses.len() > MAX_RECORD {
                    return Err(bad("duration", self.duration, "too many keyphasor pulses"));
                }
                k += 1.0;
            }
            th = next;
        }
        Ok(pulses)
    }
}
