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
    #[error("bin settings: {0}")]
    Settings(String),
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
    /// Residual of the last sample, while the sequence is unbroken.
    last: Option<f64>,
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
        })
    }

    /// Adds one healthy pair: shaft speed [rad/s], measured amplitude [m] and the reference
    /// amplitude at that speed [m]. Values that are not finite and positive break the noise
    /// sequence and are not used (the caller counts them); a speed outside the range is counted.
    pub fn push(&mut self, speed: f64, measured: f64, reference: f64) {
        let ok = |v: f64| v.is_finite() && v > 0.0;
        if !(ok(speed) && ok(measured) && ok(reference)) {
            self.last = None;
            return;
        }
        let k = ((speed - self.start) / self.width).floor();
        if !(k >= 0.0 && (k as usize) < self.bins.len()) {
            self.outside += 1;
            self.last = None;
            return;
        }
        let r = measured.ln() - reference.ln();
        self.bins[k as usize].push(speed, r);
        if let Some(prev) = self.last {
            self.ssd += (r - prev) * (r - prev);
            self.ssd_count += 1;
        }
        self.last = Some(r);
    }

    /// Marks a break in the time sequence (the next sample starts a new run of differences).
    pub fn break_sequence(&mut self) {
        self.last = None;
    }

    /// Forgets every sample.
    pub fn clear(&mut self) {
        self.bins.iter_mut().for_each(|b| *b = BinStats::default());
        self.outside = 0;
        self.ssd = 0.0;
        self.ssd_count = 0;
        self.last = None;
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
        let s = bins.noise().unwrap();
        assert!((s - 0.02).abs() < 0.0005, "{s}");
        assert_eq!(bins.samples(), 20_000);
    }

    #[test]
    fn analysis_bins_pool_and_detrend() {
        let mut bins = SpeedBins::new(0.0, 100.0, 1.0).unwrap();
        // ln y = 0.01·w exactly, reference the same curve: residual 0, detrended mean = ln ref.
        for i in 0..1000 {
            let w = 10.0 + 80.0 * i as f64 / 999.0;
            bins.push(w, (0.01 * w).exp(), (0.01 * w).exp());
        }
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
