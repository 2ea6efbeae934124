//! The vector test's false alerts at scale, block by block (docs/design.md §The vector test): a
//! tracked channel of a healthy plant whose true scales are anywhere in the box, its blocks' vectors
//! the plant's own response times a constant load, with the noise and lag-1 correlation a replay of
//! the raw signals learned, over hours of a speed cycling inside the band's range — tested against
//! the band's shape at its operating point, as the node tests them. Raw-signal synthesis would cost
//! a second per 40 s of one plant; this costs a microsecond per block.

use faer::c64;
use rand::rngs::StdRng;
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};

use crate::detection::{DetectionConfig, VectorEvent, VectorShape, VectorTest};

/// A healthy channel's run of blocks.
#[derive(Debug, Clone, Copy)]
pub struct HealthyBlocks {
    /// Blocks [-].
    pub blocks: usize,
    /// Blocks per second [1/s].
    pub rate: f64,
    /// The speed cycles between these, up and down [rad/s].
    pub low: f64,
    pub high: f64,
    /// One cycle up and down [s].
    pub period: f64,
    /// Noise σ of (ln A, φ) per block [-, rad].
    pub noise: [f64; 2],
    /// Its lag-1 correlation from block to block [-].
    pub rho: [f64; 2],
}

/// The vector alerts raised by `config`'s test on `run` of a plant whose true response is the
/// operating point of `truth`, tested on `band`'s shape.
pub fn healthy_alerts(
    truth: &VectorShape,
    band: &VectorShape,
    config: DetectionConfig,
    run: &HealthyBlocks,
    seed: u64,
) -> usize {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut test = VectorTest::new(config);
    // Any constant load: the test learns it.
    let load = c64::from_polar(1.0, 0.7);
    let mut e = [0.0f64; 2];
    let innovation: [f64; 2] = std::array::from_fn(|k| (1.0 - run.rho[k].powi(2)).max(0.0).sqrt());
    let mut alerts = 0;
    for i in 0..run.blocks {
        let t = i as f64 / run.rate;
        let x = (t / run.period).fract();
        let tri = if x < 0.5 { 2.0 * x } else { 2.0 - 2.0 * x };
        let w = run.low + (run.high - run.low) * tri;
        let Some(at) = truth.at(w) else {
            continue;
        };
        for k in 0..2 {
            let z: f64 = StandardNormal.sample(&mut rng);
            e[k] = if i == 0 {
                run.noise[k] * z
            } else {
                run.rho[k] * e[k] + innovation[k] * run.noise[k] * z
            };
        }
        let z = load * c64::from_polar((at.centre[0] + e[0]).exp(), at.centre[1] + e[1]);
        alerts += test
            .update(t, w, z.norm(), z.arg(), band)
            .iter()
            .filter(|v| matches!(v, VectorEvent::Raised(_)))
            .count();
    }
    alerts
}
