//! Sampling designs in standard space, driven by an RNG the caller owns (seeded for reproducibility).

use faer::Mat;
use rand::seq::SliceRandom;
use rand::Rng;

use super::law::Input;

/// How the experimental design is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DesignKind {
    /// Latin hypercube: each input's probability range cut into n equal strata, one point per
    /// stratum (uniformly placed inside it), strata paired across inputs by random permutations.
    LatinHypercube,
    /// Independent draws from the input laws.
    MonteCarlo,
}

/// A uniform draw in the open interval (0, 1), so that inverse CDFs stay finite.
pub fn open_unit(rng: &mut (impl Rng + ?Sized)) -> f64 {
    ((rng.next_u64() >> 11) as f64 + 0.5) * (1.0 / (1u64 << 53) as f64)
}

/// `n` points (n × d) in the standard space of `inputs`.
pub fn standard_design(
    inputs: &[Input],
    n: usize,
    kind: DesignKind,
    rng: &mut (impl Rng + ?Sized),
) -> Mat<f64> {
    let d = inputs.len();
    let mut z = Mat::<f64>::zeros(n, d);
    let mut strata: Vec<usize> = (0..n).collect();
    for (j, input) in inputs.iter().enumerate() {
        if kind == DesignKind::LatinHypercube {
            strata.shuffle(rng);
        }
        for i in 0..n {
            let u = match kind {
                DesignKind::LatinHypercube => (strata[i] as f64 + open_unit(rng)) / n as f64,
                DesignKind::MonteCarlo => open_unit(rng),
            };
            // The stratum offset can round to exactly 1 for the last stratum.
            z[(i, j)] = input.standard_quantile(u.min(1.0 - f64::EPSILON / 2.0));
        }
    }
    z
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::uq::law::Law;
    use rand::rngs::StdRng;
    use rand::SeedableRng;

    #[test]
    fn latin_hypercube_puts_one_point_per_stratum() {
        let inputs = vec![
            Input::new("a", Law::Uniform { lo: 0.0, hi: 1.0 }).unwrap(),
            Input::new("b", Law::Uniform { lo: 0.0, hi: 1.0 }).unwrap(),
        ];
        let n = 50;
        let z = standard_design(
            &inputs,
            n,
            DesignKind::LatinHypercube,
            &mut StdRng::seed_from_u64(1),
        );
        for j in 0..2 {
            let mut hit = vec![0; n];
            for i in 0..n {
                let u = 0.5 * (z[(i, j)] + 1.0);
                hit[(u * n as f64) as usize] += 1;
            }
            assert!(hit.iter().all(|&h| h == 1), "column {j}: {hit:?}");
        }
    }
}
