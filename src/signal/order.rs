//! The streaming order tracker: waveform messages and an angle reference in, block estimates of
//! amplitude and phase per order out (method, conventions, lag: the module doc of [`crate::signal`]).

use std::collections::VecDeque;
use std::f64::consts::TAU;

use super::angle::{AngleSource, Lookup, Reference};
use super::config::{TrackerConfig, Window};
use super::resample::{Value, Waveform};
use super::{SignalError, MAX_SAMPLE_RATE};

/// One order's estimate over one block.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrderEstimate {
    /// Block centre: the time at the block's middle revolution, where the window peaks [s].
    pub time: f64,
    /// Block start (a revolution boundary) [s].
    pub start: f64,
    /// Block end [s].
    pub end: f64,
    /// Mean shaft speed over the block, 2πR / (end − start) [rad/s].
    pub speed: f64,
    /// The order [-].
    pub order: f64,
    /// 0-to-peak amplitude, in the unit of the samples [same as the samples].
    pub amplitude: f64,
    /// φ of x = A·cos(kθ + φ), θ = 0 at the block's first keyphasor pulse; `None` without a
    /// keyphasor [rad].
    pub phase: Option<f64>,
}

/// What the tracker met so far.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct TrackerStats {
    /// Blocks estimated.
    pub blocks: u64,
    /// Messages refused (an `Err` returned).
    pub refused: u64,
    /// Waveform gaps (a new run started).
    pub gaps: u64,
    /// Sample-rate changes (a new run started).
    pub rate_changes: u64,
    /// Restarts of the angle reference.
    pub reference_restarts: u64,
    /// Partial blocks abandoned (gap, reset, dropped samples).
    pub partial_blocks_lost: u64,
    /// Waveform samples dropped before use (horizon, cap, or buffered when a new run started).
    pub dropped_samples: u64,
    /// Blocks whose estimate overflowed (not finite), not reported.
    pub non_finite_estimates: u64,
    /// Estimates or notices not taken in time and discarded (oldest first).
    pub lost_outputs: u64,
}

/// The most estimates and notices kept for [`OrderTracker::take_estimates`] / `take_notices`.
const MAX_PENDING: usize = 1 << 16;
const MAX_NOTICES: usize = 256;
/// Waveform samples appended between two processing passes.
const CHUNK: usize = 4096;

/// Computed order tracking of one waveform stream against one angle reference.
#[derive(Debug, Clone)]
pub struct OrderTracker {
    config: TrackerConfig,
    /// Revolutions between block starts.
    hop: usize,
    /// R·N.
    block_len: usize,
    window: Vec<f64>,
    window_sum: f64,
    wave: Waveform,
    reference: AngleSource,
    epoch: u64,
    /// The revolution the current block starts at.
    cursor: Option<u64>,
    /// The current block's angle samples so far, and their times [same as samples, s].
    values: Vec<f64>,
    times: Vec<f64>,
    /// The time of the latest angle sample [s].
    last_time: f64,
    estimates: VecDeque<OrderEstimate>,
    notices: VecDeque<SignalError>,
    stats: TrackerStats,
}

impl OrderTracker {
    pub fn new(config: TrackerConfig) -> Result<Self, SignalError> {
        config.validate()?;
        let r = config.revolutions_per_block;
        let block_len = r * config.samples_per_revolution;
        let hop = r
            .saturating_sub((r as f64 * config.overlap).round() as usize)
            .max(1);
        let window: Vec<f64> = match config.window {
            Window::Rectangular => vec![1.0; block_len],
            Window::Hann => (0..block_len)
                .map(|j| 0.5 - 0.5 * (TAU * j as f64 / block_len as f64).cos())
                .collect(),
        };
        let window_sum = window.iter().sum();
        Ok(OrderTracker {
            hop,
            block_len,
            window,
            window_sum,
            wave: Waveform::new(config.interpolation),
            reference: AngleSource::new(config.reference, config.pulse_ratio_limit, config.horizon),
            epoch: 0,
            cursor: None,
            values: Vec::with_capacity(block_len),
            times: Vec::with_capacity(block_len),
            last_time: f64::NEG_INFINITY,
            estimates: VecDeque::new(),
            notices: VecDeque::new(),
            stats: TrackerStats::default(),
            config,
        })
    }

    pub fn config(&self) -> &TrackerConfig {
        &self.config
    }

    pub fn stats(&self) -> TrackerStats {
        self.stats
    }

    /// The scatter of the recent keyphasor pulse intervals and the jitter it implies; `None` with
    /// a speed reference or before four pulses in a row.
    pub fn pulse_scatter(&self) -> Option<super::PulseScatter> {
        self.reference.pulse_scatter()
    }

    /// The most samples one waveform message may carry at `sample_rate`: the horizon's worth, at
    /// most `max_buffered_samples` (a longer message could not wait for its angle reference) [-].
    pub fn max_message_samples(&self, sample_rate: f64) -> usize {
        let by_horizon = (self.config.horizon * sample_rate).floor();
        (by_horizon.max(1.0) as usize).min(self.config.max_buffered_samples)
    }

    /// Waveform samples held now (bounded by the horizon and `max_buffered_samples`) [-].
    pub fn buffered_samples(&self) -> usize {
        self.wave.len()
    }

    /// The finished estimates, oldest first (block by block, orders in configured order).
    pub fn take_estimates(&mut self) -> Vec<OrderEstimate> {
        self.estimates.drain(..).collect()
    }

    /// The conditions reported without refusing an input (gaps, drops, restarts), oldest first.
    pub fn take_notices(&mut self) -> Vec<SignalError> {
        self.notices.drain(..).collect()
    }

    /// One waveform message: `samples[n]` at `t0` + n/`sample_rate` [s, Hz, any unit]. Refused
    /// (nothing used) on a bad rate, start time or sample, when empty, or when it starts more than
    /// half a sample period before the previous message's next sample was due. A start more than
    /// half a period after that (a sample or more missing) or a changed rate is a gap: the partial
    /// block is reset, a notice queued, the message used.
    pub fn push_waveform(
        &mut self,
        t0: f64,
        sample_rate: f64,
        samples: &[f64],
    ) -> Result<(), SignalError> {
        if let Err(e) = self.accept_waveform(t0, sample_rate, samples) {
            self.stats.refused += 1;
            return Err(e);
        }
        for chunk in samples.chunks(CHUNK) {
            self.wave.extend(chunk);
            self.process();
        }
        Ok(())
    }

    fn accept_waveform(&mut self, t0: f64, fs: f64, samples: &[f64]) -> Result<(), SignalError> {
        if !(fs.is_finite() && fs > 0.0 && fs <= MAX_SAMPLE_RATE) {
            return Err(SignalError::SampleRate { value: fs });
        }
        if !t0.is_finite() {
            return Err(SignalError::StartTime { value: t0 });
        }
        if samples.is_empty() {
            return Err(SignalError::EmptyBlock { t0 });
        }
        let max = self.max_message_samples(fs);
        if samples.len() > max {
            return Err(SignalError::LongBlock {
                t0,
                count: samples.len(),
                sample_rate: fs,
                span: samples.len() as f64 / fs,
                max,
                horizon: self.config.horizon,
            });
        }
        if let Some((index, &value)) = samples.iter().enumerate().find(|(_, x)| !x.is_finite()) {
            return Err(SignalError::NonFiniteSample { t0, index, value });
        }
        let Some((due, rate)) = self.wave.expected_next() else {
            self.new_run(t0, fs);
            return Ok(());
        };
        if (fs - rate).abs() > 1e-9 * rate {
            self.stats.rate_changes += 1;
            self.notice(SignalError::RateChange {
                t0,
                from: rate,
                to: fs,
            });
            self.new_run(t0, fs);
            return Ok(());
        }
        let late = t0 - due;
        if late < -0.5 / fs {
            return Err(SignalError::Overlap {
                t0,
                previous_end: due,
                by: -late,
            });
        }
        if late > 0.5 / fs {
            self.stats.gaps += 1;
            self.notice(SignalError::Gap {
                t0,
                previous_end: due,
                by: late,
            });
            self.new_run(t0, fs);
        }
        Ok(())
    }

    /// One keyphasor pulse at `t` [s]. Refused when not finite or not after the previous pulse.
    pub fn push_pulse(&mut self, t: f64) -> Result<(), SignalError> {
        let r = match &mut self.reference {
            AngleSource::Pulses(p) => p.push(t),
            AngleSource::Speeds(_) => Err(SignalError::WrongReference {
                expected: Reference::Tachometer,
                got: Reference::Keyphasor,
            }),
        };
        self.after_reference(r)
    }

    /// One speed sample `speed` [rad/s] stamped `t` [s]. Refused when not finite, negative, or not
    /// after the previous sample.
    pub fn push_speed(&mut self, t: f64, speed: f64) -> Result<(), SignalError> {
        let r = match &mut self.reference {
            AngleSource::Speeds(s) => s.push(t, speed),
            AngleSource::Pulses(_) => Err(SignalError::WrongReference {
                expected: Reference::Keyphasor,
                got: Reference::Tachometer,
            }),
        };
        self.after_reference(r)
    }

    fn after_reference(
        &mut self,
        r: Result<Option<SignalError>, SignalError>,
    ) -> Result<(), SignalError> {
        match r {
            Err(e) => {
                self.stats.refused += 1;
                Err(e)
            }
            Ok(restart) => {
                if let Some(n) = restart {
                    self.stats.reference_restarts += 1;
                    self.notice(n);
                }
                self.process();
                Ok(())
            }
        }
    }

    fn notice(&mut self, n: SignalError) {
        // Consecutive drops for want of a reference are one notice.
        if let (
            Some(SignalError::NoReference { dropped, to, .. }),
            SignalError::NoReference {
                dropped: more,
                to: until,
                ..
            },
        ) = (self.notices.back_mut(), &n)
        {
            *dropped += more;
            *to = *until;
            return;
        }
        if self.notices.len() >= MAX_NOTICES {
            self.notices.pop_front();
            self.stats.lost_outputs += 1;
        }
        self.notices.push_back(n);
    }

    fn new_run(&mut self, t0: f64, fs: f64) {
        let old = self.wave.start(t0, fs);
        self.stats.dropped_samples += old as u64;
        self.lose_block();
    }

    /// Abandons the current block; the next starts at the first revolution both inputs reach.
    fn lose_block(&mut self) {
        if !self.values.is_empty() {
            self.stats.partial_blocks_lost += 1;
        }
        self.values.clear();
        self.times.clear();
        self.cursor = None;
    }

    /// Resamples as far as both inputs reach, finishes the blocks that fill, then bounds memory.
    fn process(&mut self) {
        let n = self.config.samples_per_revolution;
        let mut budget = 4 * (self.wave.len() + self.block_len) + 64;
        while budget > 0 {
            budget -= 1;
            if self.reference.epoch() != self.epoch {
                self.epoch = self.reference.epoch();
                self.lose_block();
            }
            let start = match self.cursor {
                Some(r) => r,
                None => {
                    let Some(t_min) = self.wave.first_usable_time() else {
                        break;
                    };
                    let Some(r) = self.reference.first_revolution_after(t_min) else {
                        break;
                    };
                    self.cursor = Some(r);
                    r
                }
            };
            let j = self.values.len();
            let rev = start.saturating_add((j / n) as u64);
            let frac = (j % n) as f64 / n as f64;
            let t = match self.reference.time_at(rev, frac) {
                Lookup::At(t) => t,
                Lookup::Later => break,
                Lookup::Gone => {
                    self.lose_block();
                    continue;
                }
            };
            if j == self.block_len {
                self.finish_block(start, t);
                continue;
            }
            match self.wave.value_at(t) {
                Value::At(x) => {
                    self.values.push(x);
                    self.times.push(t);
                    self.last_time = t;
                }
                Value::Later => break,
                Value::Gone if j == 0 => self.cursor = Some(start.saturating_add(1)),
                Value::Gone => self.lose_block(),
            }
        }
        self.bound_memory();
    }

    fn finish_block(&mut self, start: u64, end: f64) {
        let n = self.config.samples_per_revolution;
        let r = self.config.revolutions_per_block;
        let t_start = self.times[0];
        let centre = self.times[self.block_len / 2];
        let speed = TAU * r as f64 / (end - t_start);
        let weighted: Vec<f64> = self
            .values
            .iter()
            .zip(&self.window)
            .map(|(x, w)| x * w)
            .collect();
        let keyphasor = self.reference.kind() == Reference::Keyphasor;
        for i in 0..self.config.orders.len() {
            let order = self.config.orders[i];
            let (re, im) = dft_at(&weighted, order * TAU / n as f64);
            let amplitude = 2.0 * re.hypot(im) / self.window_sum;
            if !(amplitude.is_finite() && speed.is_finite() && speed > 0.0) {
                self.stats.non_finite_estimates += 1;
                continue;
            }
            if self.estimates.len() >= MAX_PENDING {
                self.estimates.pop_front();
                self.stats.lost_outputs += 1;
            }
            self.estimates.push_back(OrderEstimate {
                time: centre,
                start: t_start,
                end,
                speed,
                order,
                amplitude,
                phase: keyphasor.then(|| im.atan2(re)),
            });
        }
        self.stats.blocks += 1;
        let keep_from = (self.hop * n).min(self.block_len);
        self.values.drain(..keep_from);
        self.times.drain(..keep_from);
        self.cursor = Some(start.saturating_add(self.hop as u64));
    }

    /// Forgets what no later angle sample needs; drops what the reference has not reached within
    /// the horizon, and anything over the cap.
    fn bound_memory(&mut self) {
        // Angle-sample times only increase: nothing before the latest one is needed again.
        let mut need = self.last_time;
        if self.cursor.is_none() {
            need = need.max(self.reference.oldest().unwrap_or(f64::NEG_INFINITY));
        }
        if need.is_finite() {
            self.wave.forget_before(need);
        }
        if let (Some(old), Some(new), Some((_, fs))) = (
            self.wave.oldest_time(),
            self.wave.newest_time(),
            self.wave.expected_next(),
        ) {
            let limit = new - self.config.horizon - 2.0 * self.wave.half() as f64 / fs;
            if old < limit {
                let count = ((limit - old) * fs).ceil().max(1.0) as usize;
                if let Some((dropped, from, to)) = self.wave.drop_front(count) {
                    self.stats.dropped_samples += dropped as u64;
                    self.notice(SignalError::NoReference {
                        dropped: dropped as u64,
                        from,
                        to,
                        horizon: self.config.horizon,
                    });
                    self.lose_block();
                }
            }
        }
        let over = self
            .wave
            .len()
            .saturating_sub(self.config.max_buffered_samples);
        if let Some((over, _, _)) = self.wave.drop_front(over) {
            self.stats.dropped_samples += over as u64;
            let cap = self.config.max_buffered_samples;
            self.notice(SignalError::BufferFull {
                dropped: over as u64,
                cap,
            });
            self.lose_block();
        }
        let keep = self
            .wave
            .oldest_time()
            .or_else(|| self.reference.newest().map(|t| t - self.config.horizon));
        if let Some(t) = keep {
            self.reference.forget_before(t);
        }
    }
}

/// Σ x_j·e^{−i·step·j}: a rotating phasor, re-seeded exactly every 64 samples.
fn dft_at(x: &[f64], step: f64) -> (f64, f64) {
    let (sr, cr) = step.sin_cos();
    let (mut re, mut im) = (0.0, 0.0);
    for (c, chunk) in x.chunks(64).enumerate() {
        let (s, co) = (step * (64 * c) as f64).sin_cos();
        let (mut zr, mut zi) = (co, -s);
        for &v in chunk {
            re += v * zr;
            im += v * zi;
            (zr, zi) = (zr * cr + zi * sr, zi * cr - zr * sr);
        }
    }
    (re, im)
}
