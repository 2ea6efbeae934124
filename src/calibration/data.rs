//! Healthy telemetry reduced to what the likelihood needs (docs/calibration.md §2): pairs of
//! (shaft speed, measured amplitude), binned by speed. Each fine bin keeps its count, mean speed
//! and the mean and spread of the residual r = ln(measured) − ln(reference), the reference being
//! one fixed amplitude curve of the model (the prior band's mean). Subtracting it removes the model's own slope inside a bin, so the
//! likelihood evaluated at a bin's mean speed stays exact to second order however wide the bin.
//! Memory is the fixed number of bins, whatever the length of the recording.
//!
//! The measurement noise is estimated apart from the model, from the mean square successive
//! difference (von Neumann) of the residuals in time order: the reference leaves only a slowly
//! varying error, which successive differences cancel, while white noise doubles. It is the
//! yardstick of the misfit measure.
//!
//! Outliers (a spike, a dropped bit, a sample of another channel) are set aside before they reach
//! a bin (docs/calibration.md §2): a sample whose residual lies more than [`OUTLIER_SIGMAS`] noise
//! σ from the median of the five residuals around it in time (two before, two after) is counted
//! and not used. The σ of that test is the successive-difference noise of the samples accepted so
//! far, and, until [`WARM_UP`] differences were seen, the median absolute successive difference
//! (robust to the outliers themselves). Each sample is judged once two more have arrived, so a
//! bin lags the stream by two samples until [`SpeedBins::finish`] or a break in the sequence.
//! Gaussian noise never crosses 6 σ from a median of five (about 1 in 10¹⁰), so clean data lose
//! nothing; a recording of which over [`MAX_OUTLIER_FRACTION`] are outliers is refused.

use std::collections::VecDeque;

use serde::{Deserialize, Serialize};

use crate::sample::{Sample, Signal};

/// Sufficient statistics of one fine speed bin.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct BinStats {
    /// Samples in the bin.
    pub n: u64,
    /// Mean shaft speed [rad/s].
    pub speed: f64,
    /// Mean residual ln(measured / reference) [-].
    pub mean: f64,
    /// Sum of squared deviations of the residual from its mean [-].
    pub m2: f64,
}

impl BinStats {
    /// Adds one sample (Welford's update).
    pub fn push(&mut self, speed: f64, residual: f64) {
        self.n += 1;
        let n = self.n as f64;
        self.speed += (speed - self.speed) / n;
        let d = residual - self.mean;
        self.mean += d / n;
        self.m2 += d * (residual - self.mean);
    }

    /// Pools another bin into this one (Chan et al.'s parallel update).
    pub fn merge(&mut self, o: &BinStats) {
        if o.n == 0 {
            return;
        }
        if self.n == 0 {
            *self = *o;
            return;
        }
        let (na, nb) = (self.n as f64, o.n as f64);
        let n = na + nb;
        let d = o.mean - self.mean;
        self.mean += d * nb / n;
        self.m2 += o.m2 + d * d * na * nb / n;
        self.speed = (self.speed * na + o.speed * nb) / n;
        self.n += o.n;
    }

    /// Sample variance of the residual, 0 for fewer than two samples [-].
    pub fn variance(&self) -> f64 {
        if self.n < 2 {
            0.0
        } else {
            self.m2 / (self.n - 1) as f64
        }
    }
}

/// Why data cannot be calibrated on. Each names what is short and by how much.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DataError {
    #[error("sample {sample} at {time} s: {signal} = {value} is not a usable value ({reason})")]
    BadSample {
        sample: usize,
        time: f64,
        signal: &'static str,
        value: f64,
        reason: &'static str,
    },
    #[error("a gap of {length:.3} s without measurements at {time:.3} s (the limit is {limit} s): the recording is broken there")]
    Gap { time: f64, length: f64, limit: f64 },
    #[error("{got} paired samples: calibration needs at least {need}")]
    TooShort { got: u64, need: u64 },
    #[error("the speeds span {got_rpm:.0} r/min ({lo_rpm:.0}–{hi_rpm:.0} r/min): calibration needs at least {need_rpm:.0} r/min")]
    TooNarrow {
        got_rpm: f64,
        need_rpm: f64,
        lo_rpm: f64,
        hi_rpm: f64,
    },
    #[error("{got} speed bins hold data: calibration needs at least {need}")]
    TooFewBins { got: usize, need: usize },
    #[error(
        "no measurement could be paired with a shaft speed (none within {max_age} s before it)"
    )]
    NoPairs { max_age: f64 },
    #[error("{outliers} of {total} samples ({percent:.1} %) lie over {sigmas} noise σ from their neighbours (at most {limit_percent} % may): the recording is not clean enough to calibrate on")]
    Outliers {
        outliers: u64,
        total: u64,
        percent: f64,
        sigmas: f64,
        limit_percent: f64,
    },
    #[error("bin settings: {0}")]
    Settings(String),
}

/// Distance from the median of its neighbours beyond which a sample is an outlier [noise σ].
pub const OUTLIER_SIGMAS: f64 = 6.0;
/// Successive differences seen before the noise of the samples accepted so far is trusted as the
/// outlier test's σ (the median absolute difference stands in until then) [-].
pub const WARM_UP: usize = 32;
/// Largest fraction of a recording that may be outliers [-].
pub const MAX_OUTLIER_FRACTION: f64 = 0.05;
/// Samples on either side of the one judged.
const HALF_WINDOW: usize = 2;

/// A sample held until its neighbours have arrived.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
struct Held {
    bin: usize,
    speed: f64,
    residual: f64,
    judged: bool,
}

/// Fixed fine bins over a speed range, and the noise estimator.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SpeedBins {
    /// Lower edge of the first bin [rad/s].
    start: f64,
    /// Width of every bin [rad/s].
    width: f64,
    bins: Vec<BinStats>,
    /// Samples outside the range (not used).
    pub outside: u64,
    /// Sum of squared successive differences of the residual, and their count.
    ssd: f64,
    ssd_count: u64,
    /// Residual of the last accepted sample, while the sequence is unbroken.
    last: Option<f64>,
    /// Samples set aside as outliers.
    #[serde(default)]
    pub outliers: u64,
    /// The current sequence's last samples: judged context and those waiting to be judged.
    #[serde(default)]
    held: VecDeque<Held>,
    /// The first absolute successive differences of the raw residuals (the warm-up σ).
    #[serde(default)]
    warm_up: Vec<f64>,
    /// Residual of the last raw sample, while the sequence is unbroken.
    #[serde(default)]
    last_raw: Option<f64>,
}

impl SpeedBins {
    /// Bins of `width` [rad/s] from `start` to at least `stop` [rad/s].
    pub fn new(start: f64, stop: f64, width: f64) -> Result<Self, DataError> {
        if !(start.is_finite() && stop.is_finite() && start >= 0.0 && stop > start) {
            return Err(DataError::Settings(format!(
                "speed range {start}–{stop} rad/s must be finite, ≥ 0 and increasing"
            )));
        }
        if !(width.is_finite() && width > 0.0) {
            return Err(DataError::Settings(format!(
                "bin width {width} rad/s must be finite and > 0"
            )));
        }
        let count = ((stop - start) / width).ceil() as usize;
        if count > 1_000_000 {
            return Err(DataError::Settings(format!(
                "{count} bins of {width} rad/s over {start}–{stop} rad/s: at most 1,000,000"
            )));
        }
        Ok(Self {
            start,
            width,
            bins: vec![BinStats::default(); count.max(1)],
            outside: 0,
            ssd: 0.0,
            ssd_count: 0,
            last: None,
            outliers: 0,
            held: VecDeque::new(),
            warm_up: Vec::new(),
            last_raw: None,
        })
    }

    /// Adds one healthy pair: shaft speed [rad/s], measured amplitude [m] and the reference
    /// amplitude at that speed [m]. Values that are not finite and positive break the noise
    /// sequence and are not used (the caller counts them); a speed outside the range is counted.
    /// The sample reaches its bin once it is judged not to be an outlier (module doc).
    pub fn push(&mut self, speed: f64, measured: f64, reference: f64) {
        let ok = |v: f64| v.is_finite() && v > 0.0;
        if !(ok(speed) && ok(measured) && ok(reference)) {
            self.break_sequence();
            return;
        }
        let k = ((speed - self.start) / self.width).floor();
        if !(k >= 0.0 && (k as usize) < self.bins.len()) {
            self.outside += 1;
            self.break_sequence();
            return;
        }
        let r = measured.ln() - reference.ln();
        if let Some(prev) = self.last_raw {
            if self.warm_up.len() < WARM_UP {
                self.warm_up.push((r - prev).abs());
            }
        }
        self.last_raw = Some(r);
        self.held.push_back(Held {
            bin: k as usize,
            speed,
            residual: r,
            judged: false,
        });
        self.judge(false);
    }

    /// The σ of the outlier test: the accepted samples' noise once [`WARM_UP`] differences were
    /// seen, before that the median absolute raw difference / (0.6745·√2) once [`WARM_UP`] were
    /// (at the end of a sequence, 8), else none [-].
    fn test_sigma(&self, end: bool) -> Option<f64> {
        if self.ssd_count as usize >= WARM_UP {
            return self.noise();
        }
        if self.warm_up.len() < WARM_UP && !end {
            return None;
        }
        let mut d = self.warm_up.clone();
        if d.len() < 8 {
            return None;
        }
        d.sort_by(f64::total_cmp);
        Some(median_sorted(&d) / (0.674_489_75 * std::f64::consts::SQRT_2))
    }

    /// Judges the held samples whose neighbours have arrived (all of them at the end of a
    /// sequence), then drops what no later judgement needs.
    fn judge(&mut self, end: bool) {
        while let Some(i) = self.held.iter().position(|h| !h.judged) {
            let after = self.held.len() - 1 - i;
            if !end && after < HALF_WINDOW {
                break;
            }
            let sigma = match (self.test_sigma(end), end) {
                (Some(s), _) => Some(s),
                (None, false) => break,
                // Too little to judge by: accepted as it is.
                (None, true) => None,
            };
            let lo = i.saturating_sub(HALF_WINDOW);
            let hi = (i + HALF_WINDOW).min(self.held.len() - 1);
            // At most five residuals: sorted on the stack (this runs for every sample the node
            // learns from).
            let mut buf = [0.0; 2 * HALF_WINDOW + 1];
            let w = &mut buf[..=hi - lo];
            for (k, j) in (lo..=hi).enumerate() {
                w[k] = self.held[j].residual;
            }
            w.sort_by(f64::total_cmp);
            let h = self.held[i];
            let outlier = match sigma {
                Some(s) if w.len() >= 3 => {
                    (h.residual - median_sorted(w)).abs() > OUTLIER_SIGMAS * s
                }
                _ => false,
            };
            self.held[i].judged = true;
            if outlier {
                self.outliers += 1;
            } else {
                self.bins[h.bin].push(h.speed, h.residual);
                if let Some(prev) = self.last {
                    self.ssd += (h.residual - prev) * (h.residual - prev);
                    self.ssd_count += 1;
                }
                self.last = Some(h.residual);
            }
        }
        while self.held.len() > 2 * HALF_WINDOW
            && self.held.iter().take(HALF_WINDOW + 1).all(|h| h.judged)
        {
            self.held.pop_front();
        }
    }

    /// Marks a break in the time sequence: the held samples are judged with the neighbours they
    /// have, and the next sample starts a new run of differences.
    pub fn break_sequence(&mut self) {
        self.judge(true);
        self.held.clear();
        self.last = None;
        self.last_raw = None;
    }

    /// Judges the samples still held (the end of the recording).
    pub fn finish(&mut self) {
        self.break_sequence();
    }

    /// Forgets every sample.
    pub fn clear(&mut self) {
        self.bins.iter_mut().for_each(|b| *b = BinStats::default());
        self.outside = 0;
        self.ssd = 0.0;
        self.ssd_count = 0;
        self.last = None;
        self.outliers = 0;
        self.held.clear();
        self.warm_up.clear();
        self.last_raw = None;
    }

    /// The fine bins.
    pub fn bins(&self) -> &[BinStats] {
        &self.bins
    }

    /// Width of a fine bin [rad/s].
    pub fn width(&self) -> f64 {
        self.width
    }

    /// Samples in the bins.
    pub fn samples(&self) -> u64 {
        self.bins.iter().map(|b| b.n).sum()
    }

    /// Bins holding at least one sample.
    pub fn occupied(&self) -> usize {
        self.bins.iter().filter(|b| b.n > 0).count()
    }

    /// Lowest and highest mean speed of an occupied bin [rad/s], if any.
    pub fn span(&self) -> Option<(f64, f64)> {
        let first = self.bins.iter().find(|b| b.n > 0)?.speed;
        let last = self.bins.iter().rev().find(|b| b.n > 0)?.speed;
        Some((first, last))
    }

    /// The noise level from successive differences: σ² = Σ(rᵢ − rᵢ₋₁)² / (2·count) [-]
    /// (relative, as ln-amplitude), `None` before two consecutive samples.
    pub fn noise(&self) -> Option<f64> {
        (self.ssd_count > 0).then(|| (self.ssd / (2.0 * self.ssd_count as f64)).sqrt())
    }

    /// Checks the data against `req`; the first shortfall is the error.
    pub fn check(&self, req: &Requirements) -> Result<Coverage, DataError> {
        let samples = self.samples();
        let total = samples + self.outliers;
        if total > 0 && self.outliers as f64 > MAX_OUTLIER_FRACTION * total as f64 {
            return Err(DataError::Outliers {
                outliers: self.outliers,
                total,
                percent: 100.0 * self.outliers as f64 / total as f64,
                sigmas: OUTLIER_SIGMAS,
                limit_percent: 100.0 * MAX_OUTLIER_FRACTION,
            });
        }
        if samples < req.min_samples {
            return Err(DataError::TooShort {
                got: samples,
                need: req.min_samples,
            });
        }
        let (lo, hi) = self.span().expect("samples > 0");
        let rpm = crate::units::to_rpm;
        if hi - lo < req.min_span {
            return Err(DataError::TooNarrow {
                got_rpm: rpm(hi - lo),
                need_rpm: rpm(req.min_span),
                lo_rpm: rpm(lo),
                hi_rpm: rpm(hi),
            });
        }
        let occupied = self.occupied();
        if occupied < req.min_bins {
            return Err(DataError::TooFewBins {
                got: occupied,
                need: req.min_bins,
            });
        }
        Ok(self.coverage())
    }

    /// What the bins hold.
    pub fn coverage(&self) -> Coverage {
        let (lo, hi) = self.span().unwrap_or((f64::NAN, f64::NAN));
        Coverage {
            samples: self.samples(),
            occupied_bins: self.occupied(),
            low: lo,
            high: hi,
            noise: self.noise().unwrap_or(f64::NAN),
            outliers: self.outliers,
        }
    }

    /// The bins grouped into at most `max_bins` analysis bins of equal speed width over the
    /// occupied span. `reference` must be the curve the samples were pushed with: ln of it at a
    /// group's mean speed turns the mean residual back into a mean ln-amplitude there.
    pub fn analysis_bins(
        &self,
        max_bins: usize,
        reference: impl Fn(f64) -> f64,
    ) -> Vec<AnalysisBin> {
        let Some((lo, hi)) = self.span() else {
            return Vec::new();
        };
        let groups = max_bins.max(1);
        let width = ((hi - lo) / groups as f64).max(self.width);
        let mut out: Vec<(usize, BinStats)> = Vec::new();
        for b in self.bins.iter().filter(|b| b.n > 0) {
            let g = (((b.speed - lo) / width).floor() as usize).min(groups - 1);
            match out.last_mut() {
                Some((last, acc)) if *last == g => acc.merge(b),
                _ => out.push((g, *b)),
            }
        }
        out.into_iter()
            .map(|(_, s)| AnalysisBin {
                speed: s.speed,
                n: s.n as f64,
                mean: s.mean + reference(s.speed).ln(),
                ss: s.m2,
            })
            .collect()
    }
}

/// What calibration asks of the data.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Requirements {
    /// Paired samples.
    pub min_samples: u64,
    /// Span of the mean speeds of occupied bins [rad/s].
    pub min_span: f64,
    /// Occupied fine bins.
    pub min_bins: usize,
}

/// What a set of bins covers.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Coverage {
    /// Paired samples.
    pub samples: u64,
    /// Fine bins holding data.
    pub occupied_bins: usize,
    /// Lowest bin speed [rad/s].
    pub low: f64,
    /// Highest bin speed [rad/s].
    pub high: f64,
    /// Noise level from successive differences (relative) [-].
    pub noise: f64,
    /// Samples set aside as outliers (0 in files written before the test).
    #[serde(default)]
    pub outliers: u64,
}

/// The median of sorted, non-empty `v`.
fn median_sorted(v: &[f64]) -> f64 {
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// One bin of the likelihood: a group of fine bins at its mean speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AnalysisBin {
    /// Mean shaft speed [rad/s].
    pub speed: f64,
    /// Samples.
    pub n: f64,
    /// Mean ln(measured amplitude / 1 m), detrended to `speed` [-].
    pub mean: f64,
    /// Sum of squared deviations of the detrended ln-amplitudes from `mean` [-].
    pub ss: f64,
}

/// Pairs each measured sample of a recording with the latest speed sample at most `max_age` [s]
/// before it, refusing what a healthy commissioning recording must not contain: values that are
/// not finite and positive (named by sample), and gaps between measurements over `max_gap` [s].
/// Returns (time [s], speed [rad/s], measured [m]).
pub fn pair_samples(
    samples: &[Sample],
    max_age: f64,
    max_gap: f64,
) -> Result<Vec<(f64, f64, f64)>, DataError> {
    let mut speed: Option<(f64, f64)> = None;
    let mut last_measured: Option<f64> = None;
    let mut out = Vec::new();
    for (i, s) in samples.iter().enumerate() {
        let (name, reason) = match s.signal {
            Signal::Speed => ("shaft speed", "must be finite and > 0"),
            Signal::Measured => ("measured amplitude", "must be finite and > 0"),
        };
        if !(s.value.is_finite() && s.value > 0.0) {
            return Err(DataError::BadSample {
                sample: i + 1,
                time: s.time,
                signal: name,
                value: s.value,
                reason,
            });
        }
        match s.signal {
            Signal::Speed => speed = Some((s.time, s.value)),
            Signal::Measured => {
                if let Some(t) = last_measured {
                    if s.time - t > max_gap {
                        return Err(DataError::Gap {
                            time: t,
                            length: s.time - t,
                            limit: max_gap,
                        });
                    }
                }
                last_measured = Some(s.time);
                if let Some((ts, w)) = speed {
                    if s.time - ts <= max_age {
                        out.push((s.time, w, s.value));
                    }
                }
            }
        }
    }
    if out.is_empty() {
        return Err(DataError::NoPairs { max_age });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn welford_and_merge_agree_with_the_two_pass_formulas() {
        let xs = [0.3, -0.1, 0.25, 0.05, 0.4, -0.2, 0.11];
        let mut a = BinStats::default();
        let mut b = BinStats::default();
        for (i, &x) in xs.iter().enumerate() {
            if i < 3 { &mut a } else { &mut b }.push(100.0 + i as f64, x);
        }
        a.merge(&b);
        let n = xs.len() as f64;
        let m = xs.iter().sum::<f64>() / n;
        let m2: f64 = xs.iter().map(|x| (x - m) * (x - m)).sum();
        assert_eq!(a.n, 7);
        assert!((a.mean - m).abs() < 1e-15);
        assert!((a.m2 - m2).abs() < 1e-14);
        assert!((a.speed - 103.0).abs() < 1e-12);
    }

    #[test]
    fn successive_differences_recover_white_noise_under_a_slow_trend() {
        use rand::rngs::StdRng;
        use rand::SeedableRng;
        use rand_distr::{Distribution, StandardNormal};
        let mut rng = StdRng::seed_from_u64(4);
        let mut bins = SpeedBins::new(500.0, 700.0, 1.0).unwrap();
        for i in 0..20_000 {
            let w = 500.0 + 200.0 * i as f64 / 20_000.0;
            // The model misses the plant by a slow 5 % wave: the estimate must not see it.
            let truth = 1e-6 * (1.0 + 0.05 * (w / 20.0).sin());
            let n: f64 = StandardNormal.sample(&mut rng);
            bins.push(w, truth * (0.02 * n).exp(), 1e-6);
        }
        bins.finish();
        let s = bins.noise().unwrap();
        assert!((s - 0.02).abs() < 0.0005, "{s}");
        assert_eq!(bins.samples(), 20_000);
    }

    /// 20,000 samples of 2 % noise under a slow 5 % wave, every `every`-th (if any) a spike of
    /// `spike` × the amplitude.
    fn noisy(every: Option<usize>, spike: f64) -> (SpeedBins, u64) {
        use rand::rngs::StdRng;
        use rand::SeedableRng;
        use rand_distr::{Distribution, StandardNormal};
        let mut rng = StdRng::seed_from_u64(9);
        let mut bins = SpeedBins::new(500.0, 700.0, 1.0).unwrap();
        let mut spikes = 0;
        for i in 0..20_000 {
            let w = 500.0 + 200.0 * i as f64 / 20_000.0;
            let truth = 1e-6 * (1.0 + 0.05 * (w / 20.0).sin());
            let n: f64 = StandardNormal.sample(&mut rng);
            let mut y = truth * (0.02 * n).exp();
            if every.is_some_and(|e| i % e == e / 2) {
                y *= spike;
                spikes += 1;
            }
            bins.push(w, y, 1e-6);
        }
        bins.finish();
        (bins, spikes)
    }

    #[test]
    fn outliers_are_set_aside_and_counted_and_clean_data_lose_none() {
        let (clean, _) = noisy(None, 1.0);
        assert_eq!((clean.outliers, clean.samples()), (0, 20_000));
        // 1 % of the samples 5 × too large: without the test the noise reads ≈ 16 %.
        let (dirty, spikes) = noisy(Some(100), 5.0);
        assert_eq!(spikes, 200);
        assert_eq!(dirty.outliers, 200);
        assert_eq!(dirty.samples(), 19_800);
        let s = dirty.noise().unwrap();
        assert!((s - 0.02).abs() < 0.0005, "{s}");
        // Spikes down as well (a dropped bit): 0.5 ×, 35 σ.
        let (low, _) = noisy(Some(50), 0.5);
        assert_eq!(low.outliers, 400);
        // The within-bin spread is the noise's, not the spikes'.
        let var: f64 = dirty.bins().iter().map(|b| b.m2).sum::<f64>() / dirty.samples() as f64;
        assert!(var.sqrt() < 0.03, "{}", var.sqrt());
    }

    #[test]
    fn a_recording_of_many_outliers_is_refused_with_the_count() {
        // Every tenth sample: 10 %, over the 5 % allowed.
        let (bins, _) = noisy(Some(10), 5.0);
        let req = Requirements {
            min_samples: 100,
            min_span: 10.0,
            min_bins: 3,
        };
        let e = bins.check(&req).unwrap_err();
        assert!(
            matches!(
                e,
                DataError::Outliers {
                    outliers: 2000,
                    total: 20_000,
                    ..
                }
            ),
            "{e}"
        );
        assert!(e.to_string().contains("10.0 %"), "{e}");
    }

    #[test]
    fn analysis_bins_pool_and_detrend() {
        let mut bins = SpeedBins::new(0.0, 100.0, 1.0).unwrap();
        // ln y = 0.01·w exactly, reference the same curve: residual 0, detrended mean = ln ref.
        for i in 0..1000 {
            let w = 10.0 + 80.0 * i as f64 / 999.0;
            bins.push(w, (0.01 * w).exp(), (0.01 * w).exp());
        }
        bins.finish();
        let groups = bins.analysis_bins(8, |w| (0.01 * w).exp());
        assert_eq!(groups.len(), 8);
        for g in &groups {
            assert!((g.mean - 0.01 * g.speed).abs() < 1e-12, "{g:?}");
            assert!(g.ss.abs() < 1e-20);
        }
        assert_eq!(groups.iter().map(|g| g.n).sum::<f64>(), 1000.0);
        // Outside the range: counted, not binned.
        bins.push(150.0, 1.0, 1.0);
        assert_eq!(bins.outside, 1);
    }

    #[test]
    fn requirements_name_the_shortfall() {
        let mut bins = SpeedBins::new(0.0, 1000.0, 1.0).unwrap();
        for i in 0..50 {
            bins.push(600.0 + i as f64 * 0.1, 1e-6, 1e-6);
        }
        bins.finish();
        let req = Requirements {
            min_samples: 100,
            min_span: 10.0,
            min_bins: 3,
        };
        assert!(matches!(
            bins.check(&req),
            Err(DataError::TooShort { got: 50, need: 100 })
        ));
        let req = Requirements {
            min_samples: 10,
            ..req
        };
        let e = bins.check(&req).unwrap_err();
        assert!(matches!(e, DataError::TooNarrow { .. }), "{e}");
        assert!(e.to_string().contains("r/min"), "{e}");
    }

    #[test]
    fn pairing_refuses_bad_values_and_gaps() {
        let s = |time, signal, value| Sample {
            time,
            signal,
            value,
        };
        let ok = vec![
            s(0.0, Signal::Speed, 600.0),
            s(0.0, Signal::Measured, 1e-6),
            s(0.1, Signal::Speed, 601.0),
            s(0.1, Signal::Measured, 1.1e-6),
        ];
        assert_eq!(pair_samples(&ok, 0.5, 1.0).unwrap().len(), 2);
        let mut nan = ok.clone();
        nan[3].value = f64::NAN;
        let e = pair_samples(&nan, 0.5, 1.0).unwrap_err();
        assert!(matches!(e, DataError::BadSample { sample: 4, .. }), "{e}");
        let mut gap = ok.clone();
        gap[2].time = 5.0;
        gap[3].time = 5.0;
        let e = pair_samples(&gap, 0.5, 1.0).unwrap_err();
        assert!(e.to_string().contains("gap of 5.000 s"), "{e}");
    }
}
