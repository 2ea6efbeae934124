//! Time → angle resampling: the waveform buffer of one continuous run of samples and the
//! interpolation kernels that evaluate it between samples.
//!
//! The default kernel is a Kaiser-windowed sinc, 12 samples each side (β = 9), tabulated at 512
//! fractional delays with linear interpolation between them (kernel error < 2e-6) and each row
//! normalised to unit DC gain. Its gain is within 5e-5 of 1 at every fractional delay up to 0.36 ×
//! the sample rate (0.5 % at 0.4), where the 46X of a 6000 r/min shaft (0.18 × 25.6 kHz) sits
//! comfortably. There linear interpolation reads the component ≈ 10 % low (its mean gain over the
//! fractional delays is sinc²(f/fs) = 0.90) and Catmull–Rom cubic ≈ 1.7 % low
//! (`tests/it/signal.rs`). The price: 24 multiply-adds per angle sample, 12 samples of latency.

use std::collections::VecDeque;
use std::f64::consts::PI;
use std::sync::{Arc, OnceLock};

/// How the time signal is interpolated at the times of the angle samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Interpolation {
    /// Two-point linear; reads a component at 0.18 × the sample rate ≈ 10 % low. For comparison.
    Linear,
    /// Four-point Catmull–Rom (Keys, a = −½) cubic convolution; ≈ 1.7 % low at 0.18 × the rate.
    Cubic,
    /// 24-tap Kaiser-windowed sinc (β = 9): within 5e-5 up to 0.36 × the rate. The default.
    #[default]
    Sinc,
}

const SINC_HALF: usize = 12;
const SINC_BETA: f64 = 9.0;
const PHASES: usize = 512;

/// The weights of an interpolation kernel.
#[derive(Debug, Clone)]
pub(crate) struct Kernel {
    kind: Interpolation,
    half: usize,
    /// Sinc only: (PHASES + 1) rows of 2·half weights, one table for every kernel
    /// ([`sinc_table`]).
    table: Arc<[f64]>,
}

/// The sinc kernel's table (98 kB), computed once and shared: a container of hundreds of
/// gearboxes tracks several channels each, and built one table per channel (5 % of a
/// restarting container's CPU, a tenth of its memory per gearbox).
fn sinc_table() -> Arc<[f64]> {
    static TABLE: OnceLock<Arc<[f64]>> = OnceLock::new();
    TABLE
        .get_or_init(|| {
            let taps = 2 * SINC_HALF;
            let mut table = Vec::with_capacity((PHASES + 1) * taps);
            for ph in 0..=PHASES {
                let mu = ph as f64 / PHASES as f64;
                // Sample i + k − (half − 1) sits at distance k − (half − 1) − mu from the point.
                let row: Vec<f64> = (0..taps)
                    .map(|k| kaiser_sinc(k as f64 - (SINC_HALF as f64 - 1.0) - mu))
                    .collect();
                let sum: f64 = row.iter().sum();
                table.extend(row.iter().map(|w| w / sum));
            }
            table.into()
        })
        .clone()
}

/// The modified Bessel function I₀ by its power series (converges for every finite x).
fn bessel_i0(x: f64) -> f64 {
    let q = 0.25 * x * x;
    let (mut sum, mut term) = (1.0, 1.0);
    for m in 1..200 {
        term *= q / (m * m) as f64;
        sum += term;
        if term < 1e-17 * sum {
            break;
        }
    }
    sum
}

fn kaiser_sinc(x: f64) -> f64 {
    let l = SINC_HALF as f64;
    let r = x / l;
    if r.abs() >= 1.0 {
        return 0.0;
    }
    let sinc = if x.abs() < 1e-12 {
        1.0
    } else {
        (PI * x).sin() / (PI * x)
    };
    sinc * bessel_i0(SINC_BETA * (1.0 - r * r).sqrt()) / bessel_i0(SINC_BETA)
}

impl Kernel {
    pub(crate) fn new(kind: Interpolation) -> Self {
        match kind {
            Interpolation::Linear => Kernel {
                kind,
                half: 1,
                table: Arc::new([]),
            },
            Interpolation::Cubic => Kernel {
                kind,
                half: 2,
                table: Arc::new([]),
            },
            Interpolation::Sinc => Kernel {
                kind,
                half: SINC_HALF,
                table: sinc_table(),
            },
        }
    }

    /// Samples used on each side of the point.
    pub(crate) fn half(&self) -> usize {
        self.half
    }

    /// The weights of samples i − half + 1 ..= i + half for a point at i + `mu`, mu ∈ [0, 1).
    fn weights(&self, mu: f64, out: &mut [f64]) {
        match self.kind {
            Interpolation::Linear => {
                out[0] = 1.0 - mu;
                out[1] = mu;
            }
            Interpolation::Cubic => {
                let (m2, m3) = (mu * mu, mu * mu * mu);
                out[0] = 0.5 * (-m3 + 2.0 * m2 - mu);
                out[1] = 0.5 * (3.0 * m3 - 5.0 * m2 + 2.0);
                out[2] = 0.5 * (-3.0 * m3 + 4.0 * m2 + mu);
                out[3] = 0.5 * (m3 - m2);
            }
            Interpolation::Sinc => {
                let taps = 2 * self.half;
                let f = (mu * PHASES as f64).clamp(0.0, PHASES as f64);
                let ph = (f as usize).min(PHASES - 1);
                let g = f - ph as f64;
                let a = &self.table[ph * taps..(ph + 1) * taps];
                let b = &self.table[(ph + 1) * taps..(ph + 2) * taps];
                for ((o, x), y) in out.iter_mut().zip(a).zip(b) {
                    *o = x + g * (y - x);
                }
            }
        }
    }
}

/// A value of the waveform at a time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Value {
    At(f64),
    /// The samples around that time have not arrived yet.
    Later,
    /// Before the buffer (dropped, or before the run started).
    Gone,
}

/// The samples of one continuous run: sample n of the run is at t0 + n/fs.
#[derive(Debug, Clone)]
pub(crate) struct Waveform {
    kernel: Kernel,
    /// Time of run sample 0 [s].
    t0: f64,
    /// [Hz]
    fs: f64,
    /// Run index of `samples[0]`.
    first: u64,
    samples: VecDeque<f64>,
    active: bool,
    scratch: Vec<f64>,
}

impl Waveform {
    pub(crate) fn new(kind: Interpolation) -> Self {
        let kernel = Kernel::new(kind);
        let scratch = vec![0.0; 2 * kernel.half()];
        Waveform {
            kernel,
            t0: 0.0,
            fs: 1.0,
            first: 0,
            samples: VecDeque::new(),
            active: false,
            scratch,
        }
    }

    pub(crate) fn half(&self) -> usize {
        self.kernel.half()
    }

    /// Where the next sample of the run is due, and the run's sample rate [s, Hz].
    pub(crate) fn expected_next(&self) -> Option<(f64, f64)> {
        self.active.then(|| {
            (
                self.time_of(self.first + self.samples.len() as u64),
                self.fs,
            )
        })
    }

    /// Starts a new run at `t0` [s] and `fs` [Hz]; returns how many samples of the old one were
    /// still buffered (now discarded).
    pub(crate) fn start(&mut self, t0: f64, fs: f64) -> usize {
        let old = self.samples.len();
        self.samples.clear();
        self.t0 = t0;
        self.fs = fs;
        self.first = 0;
        self.active = true;
        old
    }

    pub(crate) fn extend(&mut self, xs: &[f64]) {
        self.samples.extend(xs.iter().copied());
    }

    pub(crate) fn len(&self) -> usize {
        self.samples.len()
    }

    fn time_of(&self, n: u64) -> f64 {
        self.t0 + n as f64 / self.fs
    }

    /// The time of the newest buffered sample [s].
    pub(crate) fn newest_time(&self) -> Option<f64> {
        let n = self.samples.len() as u64;
        (self.active && n > 0).then(|| self.time_of(self.first + n - 1))
    }

    /// The time of the oldest buffered sample [s].
    pub(crate) fn oldest_time(&self) -> Option<f64> {
        (self.active && !self.samples.is_empty()).then(|| self.time_of(self.first))
    }

    /// The earliest time the buffer can be evaluated at [s].
    pub(crate) fn first_usable_time(&self) -> Option<f64> {
        self.oldest_time()
            .map(|_| self.time_of(self.first + self.half() as u64 - 1))
    }

    /// The waveform at `t` [s].
    pub(crate) fn value_at(&mut self, t: f64) -> Value {
        let half = self.half();
        let p = (t - self.t0) * self.fs;
        let i = p.floor();
        let (lo, hi) = (i - (half as f64 - 1.0), i + half as f64);
        if !self.active || !p.is_finite() || lo < self.first as f64 {
            return Value::Gone;
        }
        if hi >= (self.first + self.samples.len() as u64) as f64 {
            return Value::Later;
        }
        let start = (lo as u64 - self.first) as usize;
        self.kernel.weights(p - i, &mut self.scratch);
        let x = self
            .samples
            .range(start..start + 2 * half)
            .zip(&self.scratch)
            .map(|(x, w)| x * w)
            .sum();
        Value::At(x)
    }

    /// Forgets the samples no evaluation at or after `t` [s] needs.
    pub(crate) fn forget_before(&mut self, t: f64) {
        let p = ((t - self.t0) * self.fs).floor() - (self.half() as f64 - 1.0);
        if p.is_nan() || p <= self.first as f64 {
            return;
        }
        let n = ((p - self.first as f64) as usize).min(self.samples.len());
        self.drop_front(n);
    }

    /// Drops the `n` oldest samples; returns how many, and the times of the first and last [-, s, s].
    pub(crate) fn drop_front(&mut self, n: usize) -> Option<(usize, f64, f64)> {
        let n = n.min(self.samples.len());
        if n == 0 {
            return None;
        }
        let from = self.time_of(self.first);
        let to = self.time_of(self.first + n as u64 - 1);
        self.samples.drain(..n);
        self.first += n as u64;
        Some((n, from, to))
    }
}
