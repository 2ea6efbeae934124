//! The configuration of an [`OrderTracker`](super::OrderTracker) and its validation.

use super::angle::Reference;
use super::resample::Interpolation;
use super::SignalError;

/// The window of the block DFT.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Window {
    /// No leakage between integer orders in whole-revolution blocks, least noise (ENBW 1 bin);
    /// −13 dB sidelobes for anything off a bin.
    Rectangular,
    /// Periodic Hann: no leakage between integer orders 2/R or more apart, −31 dB sidelobes falling
    /// as 1/f³ for non-integer orders and amplitude changes; ENBW 1.5 bins.
    #[default]
    Hann,
}

/// How an [`OrderTracker`](super::OrderTracker) works.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackerConfig {
    /// The shaft orders tracked (finite, > 0, non-integer allowed; at most 64) [-].
    pub orders: Vec<f64>,
    /// Angle samples per revolution N: a power of two from 8 to 65,536, ≥ 4 × the highest order;
    /// N × the lowest shaft frequency ≥ the sample rate keeps broadband noise from folding in [-].
    pub samples_per_revolution: usize,
    /// Revolutions per block R (1 … 4096, R·N ≤ 4,194,304) [-].
    pub revolutions_per_block: usize,
    /// Overlap of consecutive blocks in [0, 1); the hop is max(1, R − round(R·overlap)) revolutions [-].
    pub overlap: f64,
    pub window: Window,
    pub interpolation: Interpolation,
    /// Keyphasor pulses or tachometer speed samples.
    pub reference: Reference,
    /// Waveform samples the angle reference has not reached this long (of waveform time) after
    /// them are dropped and reported; also the longest pulse or speed interval accepted before the
    /// reference restarts (finite, > 0) [s].
    pub horizon: f64,
    /// Cap on buffered waveform samples (1024 … 2²⁸) [-].
    pub max_buffered_samples: usize,
    /// A pulse interval more than this factor longer or shorter than the previous one (a missed or a
    /// spurious pulse) restarts the keyphasor sequence (finite, > 1) [-].
    pub pulse_ratio_limit: f64,
}

impl Default for TrackerConfig {
    /// 1X and 2X, N = 256, R = 16, 50 % overlap, Hann, windowed sinc, keyphasor, 2 s horizon.
    fn default() -> Self {
        TrackerConfig {
            orders: vec![1.0, 2.0],
            samples_per_revolution: 256,
            revolutions_per_block: 16,
            overlap: 0.5,
            window: Window::Hann,
            interpolation: Interpolation::Sinc,
            reference: Reference::Keyphasor,
            horizon: 2.0,
            max_buffered_samples: 1 << 20,
            pulse_ratio_limit: 1.5,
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

impl TrackerConfig {
    /// Checks every field; the first bad one is named with its value.
    pub fn validate(&self) -> Result<(), SignalError> {
        let n = self.samples_per_revolution;
        if !n.is_power_of_two() || !(8..=65_536).contains(&n) {
            return Err(bad(
                "samples_per_revolution",
                n as f64,
                "a power of two, 8 … 65536",
            ));
        }
        let r = self.revolutions_per_block;
        if !(1..=4096).contains(&r) || r * n > 1 << 22 {
            return Err(bad(
                "revolutions_per_block",
                r as f64,
                "1 … 4096 with R·N ≤ 4194304",
            ));
        }
        if self.orders.is_empty() || self.orders.len() > 64 {
            let len = self.orders.len() as f64;
            return Err(bad("orders", len, "1 … 64 orders"));
        }
        if let Some(&k) = self.orders.iter().find(|k| !(k.is_finite() && **k > 0.0)) {
            return Err(bad("orders", k, "finite and > 0"));
        }
        if let Some(&k) = self.orders.iter().find(|k| 4.0 * **k > n as f64) {
            return Err(bad("orders", k, "≤ samples_per_revolution / 4"));
        }
        if !(self.overlap >= 0.0 && self.overlap < 1.0) {
            return Err(bad("overlap", self.overlap, "in [0, 1)"));
        }
        if !(self.horizon.is_finite() && self.horizon > 0.0) {
            return Err(bad("horizon", self.horizon, "finite and > 0 [s]"));
        }
        let cap = self.max_buffered_samples;
        if !(1024..=1 << 28).contains(&cap) {
            return Err(bad("max_buffered_samples", cap as f64, "1024 … 268435456"));
        }
        if !(self.pulse_ratio_limit.is_finite() && self.pulse_ratio_limit > 1.0) {
            let v = self.pulse_ratio_limit;
            return Err(bad("pulse_ratio_limit", v, "finite and > 1"));
        }
        Ok(())
    }
}
