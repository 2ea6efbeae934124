//! Computed order tracking (COT) of raw vibration waveforms: the amplitude (0-to-peak, the same
//! quantity as the model's |X|) and, with a keyphasor, the phase of the signal at configured shaft
//! orders (1X, 2X, the 46X gear mesh, any order, non-integer allowed) through run-ups and run-downs.
//!
//! # Method
//!
//! 1. **Shaft angle** θ(t) ([`angle`]). From a once-per-turn keyphasor: pulse k is at θ = 2πk;
//!    between pulses k and k+1 the angle is the linear blend (weight going 0 → 1 over the interval) of
//!    the quadratic θ(t) through pulses k−1, k, k+1 and the one through k, k+1, k+2 — a C¹ cubic
//!    that is exact for constant acceleration (both quadratics are then the true θ(t)). From stamped
//!    speed samples: the trapezoid rule, i.e. speed linear between samples and θ quadratic, also exact
//!    for constant acceleration; the angle's origin is then arbitrary and no phase is reported.
//! 2. **Resampling** ([`resample`]): the waveform is interpolated at the times of uniform angle
//!    increments 2π/N (N samples per revolution, a power of two ≥ 4 × the highest order) by a
//!    Kaiser-windowed sinc of 24 taps (β = 9, tabulated at 512 fractional delays). Why not linear or
//!    cubic: the 46X of a 6000 r/min shaft is 4.6 kHz, 0.18 of a 25.6 kHz sample rate (5.6 samples a
//!    cycle), where linear interpolation reads the amplitude ≈ 10 % low and Catmull–Rom cubic
//!    ≈ 1.7 % low (measured in `tests/it/signal.rs`); the windowed sinc's gain is within 5e-5 of 1 up
//!    to 0.36 of the sample rate. Linear and cubic stay selectable ([`Interpolation`]).
//! 3. **Block DFT** ([`order`]): blocks of R whole revolutions (R·N angle samples, starting at a
//!    revolution boundary, i.e. at a keyphasor pulse), hop R·(1 − overlap) revolutions; each
//!    configured order k is evaluated directly, X_k = Σ w_j x_j e^{−ik·2πj/N}, so any order works.
//!    Window: Hann by default. Integer orders in whole-revolution blocks fall exactly on DFT bins,
//!    where the (periodic) Hann window's spectrum is zero two or more bins away, so orders 2/R apart
//!    do not leak into each other; unlike the rectangular window (also exact there, and 1.5× less
//!    noise) it keeps the leakage of non-integer orders and of an amplitude changing within the block
//!    at −31 dB sidelobes falling as 1/f³ instead of −13 dB falling as 1/f. Amplitude 2|X_k|/Σw_j,
//!    so a pure cosine of amplitude A reads A; phase arg X_k.
//!
//! **Phase convention**: x(θ) = A·cos(k·θ + φ) with θ = 0 at a keyphasor pulse — for a non-integer
//! order, at the pulse that starts the block. In (−π, π] [rad].
//!
//! **Why COT rather than Vold–Kalman**: COT gives block estimates that are exact for any speed change
//! within the block once the angle is known (in the angle domain an order is a stationary line),
//! costs an interpolation and a few dot products per sample, and is the standard method of commercial
//! order analysers. Vold–Kalman filtering gives sample-wise envelopes but needs a bandwidth choice
//! (a trade between tracking speed and selectivity) and a large sparse (banded) solve over the
//! record, awkward in a streaming node.
//!
//! **Lag and settling**: an estimate describes its block; its time stamp is the block's angular
//! centre (the time at revolution R/2 of the block, where the window peaks), and against the truth
//! at that stamp it has no lag (measured through a resonance: best-fit shift 0 ms on a 1 ms grid).
//! It is available when the block ends — half a block after its stamp (R = 16 at 6000 r/min: 80 ms)
//! plus up to two revolutions (pulse k+2 resolves interval k) and 12 samples (the sinc's half
//! width) — so lag = half a block; settling = one block (the first estimate comes one block after
//! the start or after any reset); with overlap, a new estimate every hop.
//!
//! **Noise sets R**: with noise σ and M samples in a block, an amplitude A scatters by
//! (σ/A)·√(2·ENBW/M) (the Cramér–Rao bound; ENBW 1 rectangular, 1.5 Hann), measured to within a
//! few per cent in `tests/it/signal.rs`. At 25.6 kHz and ≈ 6000 r/min, R = 16 is 4200 samples: at
//! 20 dB SNR a 46X of a quarter of the 1X (with a 2X of 0.4) scatters 0.84 % (Hann); R = 128 (1.3 s),
//! 0.30 %.
//!
//! # Streaming
//!
//! [`OrderTracker`] takes waveform messages, keyphasor pulses or speed samples in any interleaving
//! (the topics have different latencies): it resamples as far as both the waveform and the angle
//! reference reach and keeps the rest. Interval k of the keyphasor is resolved when pulse k+2 has
//! arrived. Memory is bounded: samples the angle reference has not reached within the `horizon`
//! (of waveform time) are dropped and reported, the waveform buffer is capped at
//! `max_buffered_samples`, the reference's history and the pending estimates are capped too.
//! A waveform message longer than the horizon (or than the buffer cap) is refused
//! ([`SignalError::LongBlock`]): it could not wait for its angle reference, and a recorder that
//! writes minutes in one message is broken. A bad message is refused with a [`SignalError`] naming
//! the field and the value; conditions that
//! are not the message's fault (a gap, dropped samples, a restarted reference) are counted in
//! [`TrackerStats`] and queued as notices ([`OrderTracker::take_notices`]). Nothing panics on any input.
//!
//! Times are seconds from any origin; keep it recent (e.g. the node's start): an f64 Unix time
//! resolves only 0.24 µs, 1 % of a 25.6 kHz sample period and 0.1° of a 46X at 6000 r/min. The
//! node subtracts its origin from the ROS times in integer nanoseconds
//! ([`crate::msgs::Time::secs_since`]) before anything becomes an f64.
//!
//! **Keyphasor jitter**: an error of rms σ in the pulse times reaches the interpolated angle
//! (weights [`angle::jitter_gain`], 0.90 rms over a revolution) and, at order k and pulse interval
//! T, averages the order's phasor by exp(−φ²/2), φ ≈ 0.9·2πkσ/T: the amplitude reads low
//! ([`PulseScatter::amplitude_bias`]: 12 % at 46X for 20 µs at 5700 r/min). Measured in
//! `tests/it/signal/jitter.rs` (R = 16, no noise, 4 seeds): 46X 10.0 % low, 1X 0.005 % — the
//! closed form ignores the block's finite number of pulses, whose scatter lifts the mean magnitude,
//! so it errs on the high side. [`OrderTracker::pulse_scatter`] measures the scatter of the pulse
//! intervals about their local mean and the jitter it implies.
//!
//! Limits: the resampled signal is not low-pass filtered to the order Nyquist N/2 (no tracking
//! anti-alias filter), so content above N/2 orders folds back: broadband noise adds variance (up
//! to fs / (N·f_shaft) times as much), a discrete line of order k above N/2 lands on N − k. With
//! N·f_shaft ≥ fs at the lowest speed (N = 512 for 25.6 kHz down to 3000 r/min) resampling only
//! upsamples and nothing folds. [`synth`] generates seeded test signals.
//!
//! Pure: no files, clocks, environment, network or global RNG.

pub mod angle;
pub mod config;
pub mod order;
pub mod resample;
pub mod synth;

pub use angle::{jitter_gain, PulseScatter, Reference, SCATTER_WINDOW};
pub use config::{TrackerConfig, Window};
pub use order::{OrderEstimate, OrderTracker, TrackerStats};
pub use resample::Interpolation;
pub use synth::{Amplitude, Component, Record, SpeedProfile, Synth, VectorCurve};

/// The highest sample rate accepted; anything above is taken for a unit error [Hz].
pub const MAX_SAMPLE_RATE: f64 = 1.0e7;

/// A refused input, or a condition reported without refusing anything (see [`SignalError::is_refusal`]).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SignalError {
    #[error("configuration {field} = {value:?}: {expected}")]
    Config {
        field: &'static str,
        value: f64,
        expected: &'static str,
    },
    #[error("sample_rate = {value:?} Hz: must be finite, > 0 and ≤ 10 MHz")]
    SampleRate { value: f64 },
    #[error("waveform t0 = {value:?} s is not finite")]
    StartTime { value: f64 },
    #[error("empty waveform block at t0 = {t0} s")]
    EmptyBlock { t0: f64 },
    #[error(
        "waveform block at t0 = {t0} s: samples has {count} values ({span} s at {sample_rate} Hz), more than the {max} a message may carry (the horizon of {horizon} s of samples, at most the buffer cap): send shorter messages"
    )]
    LongBlock {
        t0: f64,
        count: usize,
        sample_rate: f64,
        span: f64,
        max: usize,
        horizon: f64,
    },
    #[error("waveform block at t0 = {t0} s: samples[{index}] = {value:?} is not finite")]
    NonFiniteSample { t0: f64, index: usize, value: f64 },
    #[error(
        "waveform block at t0 = {t0} s overlaps the previous block, which ends at {previous_end} s, by {by} s"
    )]
    Overlap { t0: f64, previous_end: f64, by: f64 },
    #[error(
        "gap of {by} s before the waveform block at t0 = {t0} s (previous block ended at {previous_end} s): partial block reset"
    )]
    Gap { t0: f64, previous_end: f64, by: f64 },
    #[error("sample_rate changed from {from} Hz to {to} Hz at t0 = {t0} s: partial block reset")]
    RateChange { t0: f64, from: f64, to: f64 },
    #[error("keyphasor pulse t = {value:?} s is not finite")]
    PulseTime { value: f64 },
    #[error("keyphasor pulse t = {t} s is not after the previous pulse at {previous} s")]
    PulseOrder { t: f64, previous: f64 },
    #[error("speed sample time t = {value:?} s is not finite")]
    SpeedTime { value: f64 },
    #[error("speed sample at t = {t} s: speed = {value:?} rad/s must be finite and ≥ 0")]
    Speed { t: f64, value: f64 },
    #[error("speed sample t = {t} s is not after the previous sample at {previous} s")]
    SpeedOrder { t: f64, previous: f64 },
    #[error("{got:?} input given to a tracker configured for the {expected:?}")]
    WrongReference { expected: Reference, got: Reference },
    #[error(
        "angle reference restarted at t = {t} s: interval {interval} s after an interval of {previous} s (ratio limit {limit}, horizon {horizon} s)"
    )]
    ReferenceRestart {
        t: f64,
        interval: f64,
        previous: f64,
        limit: f64,
        horizon: f64,
    },
    #[error(
        "{dropped} waveform samples from {from} s to {to} s dropped: no angle reference within the horizon of {horizon} s (keyphasor or tachometer stopped?)"
    )]
    NoReference {
        dropped: u64,
        from: f64,
        to: f64,
        horizon: f64,
    },
    #[error("{dropped} waveform samples dropped: buffer cap of {cap} samples")]
    BufferFull { dropped: u64, cap: usize },
}

impl SignalError {
    /// The kind of refusal or notice, for counting them by kind (the variant's name).
    pub fn kind(&self) -> &'static str {
        match self {
            SignalError::Config { .. } => "configuration",
            SignalError::SampleRate { .. } => "sample rate",
            SignalError::StartTime { .. } => "start time",
            SignalError::EmptyBlock { .. } => "empty waveform",
            SignalError::LongBlock { .. } => "waveform too long",
            SignalError::NonFiniteSample { .. } => "non-finite sample",
            SignalError::Overlap { .. } => "overlapping waveform",
            SignalError::Gap { .. } => "waveform gap",
            SignalError::RateChange { .. } => "sample-rate change",
            SignalError::PulseTime { .. } => "non-finite pulse",
            SignalError::PulseOrder { .. } => "stale pulse (not after the previous one)",
            SignalError::SpeedTime { .. } => "non-finite speed time",
            SignalError::Speed { .. } => "bad speed",
            SignalError::SpeedOrder { .. } => "stale speed sample",
            SignalError::WrongReference { .. } => "wrong angle reference",
            SignalError::ReferenceRestart { .. } => "angle reference restart",
            SignalError::NoReference { .. } => "samples dropped without a reference",
            SignalError::BufferFull { .. } => "samples dropped at the buffer cap",
        }
    }

    /// True when the input was refused (nothing of it used); false for the conditions reported as
    /// notices while the input was accepted (gap, rate change, dropped samples, restarted reference).
    pub fn is_refusal(&self) -> bool {
        !matches!(
            self,
            SignalError::Gap { .. }
                | SignalError::RateChange { .. }
                | SignalError::ReferenceRestart { .. }
                | SignalError::NoReference { .. }
                | SignalError::BufferFull { .. }
        )
    }
}
