//! A model-free baseline, the way a condition monitor without a model watches a machine: the mean
//! of ln(amplitude) per speed bin learned from a healthy reference run of the same machine, and a
//! two-sided CUSUM ([`crate::detection::Cusum`], the same threshold from the same false-alarm
//! interval as the model-based early warning) on the residual against it. The reference's own
//! error (each bin's mean is an estimate) is allowed for as the early warning allows for the
//! calibration's: z·σ/√n per bin at the nuisance coverage. No physics: it sees what the reference
//! saw, at the speeds it saw.

use crate::detection::{DetectionConfig, Event};
use crate::telemetry::{Sample, Signal};

/// The learned baseline.
#[derive(Debug, Clone)]
pub struct Baseline {
    /// Speed range of the bins [rad/s].
    lo: f64,
    hi: f64,
    /// Per bin: mean of ln(measurement) [ln m] and the reference samples in it.
    bins: Vec<(f64, usize)>,
    /// Pooled σ of ln(measurement) about the bin means [-].
    sigma: f64,
}

/// (time [s], speed [rad/s], measurement [m]) of each measurement, with the latest speed before it.
fn pairs(samples: &[Sample]) -> Vec<(f64, f64, f64)> {
    let mut speed = f64::NAN;
    let mut out = Vec::new();
    for s in samples {
        match s.signal {
            Signal::Speed => speed = s.value,
            Signal::Measured if speed.is_finite() && s.value > 0.0 => {
                out.push((s.time, speed, s.value))
            }
            Signal::Measured => {}
        }
    }
    out
}

impl Baseline {
    /// Learns the baseline from the healthy `reference` over `bins` speed bins on [lo, hi]
    /// [rad/s]; None without at least two samples in some bin.
    pub fn learn(reference: &[Sample], lo: f64, hi: f64, bins: usize) -> Option<Self> {
        let mut sum = vec![(0.0, 0.0, 0usize); bins];
        let mut b = Baseline {
            lo,
            hi,
            bins: Vec::new(),
            sigma: 0.0,
        };
        for (_, w, m) in pairs(reference) {
            if let Some(k) = b.bin(w, bins) {
                let x = m.ln();
                sum[k].0 += x;
                sum[k].1 += x * x;
                sum[k].2 += 1;
            }
        }
        let (mut ss, mut dof) = (0.0, 0usize);
        for &(s, s2, n) in &sum {
            if n >= 2 {
                ss += s2 - s * s / n as f64;
                dof += n - 1;
            }
        }
        if dof == 0 {
            return None;
        }
        b.sigma = (ss.max(0.0) / dof as f64).sqrt().max(1e-6);
        b.bins = sum
            .iter()
            .map(|&(s, _, n)| (if n > 0 { s / n as f64 } else { f64::NAN }, n))
            .collect();
        Some(b)
    }

    fn bin(&self, speed: f64, bins: usize) -> Option<usize> {
        let f = (speed - self.lo) / (self.hi - self.lo);
        (0.0..1.0)
            .contains(&f)
            .then(|| ((f * bins as f64) as usize).min(bins - 1))
    }

    /// The alerts the baseline raises on `samples`: (time raised, estimated onset) [s].
    pub fn alerts(&self, samples: &[Sample], config: &DetectionConfig) -> Vec<(f64, f64)> {
        let mut cusum = config.cusum();
        let z = config.nuisance_z();
        let mut out = Vec::new();
        for (t, w, m) in pairs(samples) {
            let Some(k) = self.bin(w, self.bins.len()) else {
                continue;
            };
            let (mean, n) = self.bins[k];
            if n == 0 {
                continue;
            }
            let e = (m.ln() - mean) / self.sigma;
            if let Event::Raised(a) = cusum.update(t, e, z / (n as f64).sqrt()) {
                out.push((a.time, a.onset));
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(shift: f64, seed: u64) -> Vec<Sample> {
        use rand::SeedableRng;
        use rand_distr::{Distribution, Normal};
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
        let noise = Normal::new(0.0, 0.02).unwrap();
        (0..2000)
            .flat_map(|i| {
                let t = i as f64 / 25.0;
                let w = 600.0 + 400.0 * (t / 80.0);
                let level = (-(w / 1000.0)).exp() * 1e-6;
                let m =
                    level * (noise.sample(&mut rng) + if t >= 40.0 { shift } else { 0.0 }).exp();
                [
                    Sample {
                        time: t,
                        signal: Signal::Speed,
                        value: w,
                    },
                    Sample {
                        time: t,
                        signal: Signal::Measured,
                        value: m,
                    },
                ]
            })
            .collect()
    }

    /// Learned on one healthy run, it stays quiet on another and sees a 3-σ step of a third.
    #[test]
    fn a_learned_baseline_sees_a_step_and_not_the_noise() {
        let b = Baseline::learn(&run(0.0, 1), 590.0, 1010.0, 40).unwrap();
        assert!((b.sigma - 0.02).abs() < 0.003, "{}", b.sigma);
        let c = DetectionConfig {
            learn_samples: 0,
            ..Default::default()
        };
        assert!(b.alerts(&run(0.0, 2), &c).is_empty());
        let a = b.alerts(&run(0.06, 3), &c);
        let (t, onset) = a.first().copied().expect("the step not seen");
        assert!(
            (40.0..42.0).contains(&t) && (onset - 40.0).abs() < 0.5,
            "{a:?}"
        );
    }
}
