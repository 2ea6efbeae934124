//! Adaptive refinement of the speed grid: bisect every interval whose midpoint the interpolant
//! misses by more than a tolerance, judged against a fresh band computed at that midpoint. The
//! extra speeds gather where the band bends fast — around resonances.
//!
//! Each round computes the bands at all midpoints not yet known in one batch (one PCE build for
//! all of them), then inserts the midpoints that failed. A midpoint that passed is remembered: a
//! later insertion changes the cubic slopes of its neighbours, so every interval is re-judged each
//! round, at no extra cost. At the end (when `converged`) every interval's midpoint is within the
//! tolerance of its fresh band.

use std::collections::HashMap;

use super::table::{BandPoint, BandTable, TableError};
use crate::uq::BoundKind;

/// When to stop refining.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RefineOptions {
    /// Largest relative midpoint error accepted (see [`BandPoint::relative_error`]) [-].
    pub tolerance: f64,
    /// Most speeds in the grid.
    pub max_count: usize,
}

/// A refined grid and how the refinement went.
#[derive(Debug, Clone)]
pub struct Refined {
    /// The table on the refined grid.
    pub table: BandTable,
    /// Every midpoint is within the tolerance (false: `max_count` stopped the refinement).
    pub converged: bool,
    /// The largest midpoint error left [-].
    pub worst_error: f64,
    /// Speeds whose band was computed (grid and midpoints).
    pub evaluations: usize,
    /// Refinement rounds (batches of midpoints).
    pub rounds: usize,
}

/// Why a refinement failed.
#[derive(Debug, thiserror::Error)]
pub enum RefineError<E> {
    #[error(transparent)]
    Bands(E),
    #[error(transparent)]
    Table(#[from] TableError),
}

/// Refines the grid `initial` (speeds [rad/s], strictly increasing). `bands` computes the band at
/// a batch of speeds; it is called once for the initial grid and once per round.
pub fn refine<E>(
    initial: &[f64],
    kind: BoundKind,
    opts: RefineOptions,
    mut bands: impl FnMut(&[f64]) -> Result<Vec<BandPoint>, E>,
) -> Result<Refined, RefineError<E>> {
    let mut speeds = initial.to_vec();
    let mut values = bands(&speeds).map_err(RefineError::Bands)?;
    let mut evaluations = speeds.len();
    let mut known: HashMap<u64, BandPoint> = HashMap::new();
    let mut rounds = 0;
    loop {
        let table = BandTable::new(speeds.clone(), values.clone(), kind)?;
        let mids: Vec<f64> = speeds.windows(2).map(|w| 0.5 * (w[0] + w[1])).collect();
        let fresh: Vec<f64> = mids
            .iter()
            .copied()
            .filter(|m| !known.contains_key(&m.to_bits()))
            .collect();
        if !fresh.is_empty() {
            rounds += 1;
            let computed = bands(&fresh).map_err(RefineError::Bands)?;
            evaluations += fresh.len();
            known.extend(fresh.iter().map(|m| m.to_bits()).zip(computed));
        }
        // (midpoint error, interval index), worst first.
        let mut errors: Vec<(f64, usize)> = mids
            .iter()
            .enumerate()
            .map(|(k, m)| {
                let truth = &known[&m.to_bits()];
                let est = table.query(*m).expect("a midpoint lies inside the grid");
                (est.relative_error(truth), k)
            })
            .collect();
        errors.sort_by(|a, b| b.0.total_cmp(&a.0));
        let worst_error = errors.first().map_or(0.0, |e| e.0);
        let room = opts.max_count.saturating_sub(speeds.len());
        let failing: Vec<usize> = errors
            .iter()
            .take_while(|e| e.0 > opts.tolerance)
            .map(|e| e.1)
            .collect();
        if failing.is_empty() || room == 0 {
            return Ok(Refined {
                table,
                converged: failing.is_empty(),
                worst_error,
                evaluations,
                rounds,
            });
        }
        let mut insert: Vec<usize> = failing.into_iter().take(room).collect();
        insert.sort_unstable();
        // Rebuild the grid with the chosen midpoints in place.
        let (mut s2, mut v2) = (Vec::new(), Vec::new());
        let mut next = insert.iter().peekable();
        for k in 0..speeds.len() {
            s2.push(speeds[k]);
            v2.push(values[k]);
            if next.peek() == Some(&&k) {
                next.next();
                let m = mids[k];
                s2.push(m);
                v2.push(known.remove(&m.to_bits()).expect("computed above"));
            }
        }
        speeds = s2;
        values = v2;
    }
}

/// `count` evenly spaced speeds from `start` to `stop`, both included [rad/s].
pub fn linspace(start: f64, stop: f64, count: usize) -> Vec<f64> {
    (0..count)
        .map(|i| {
            if i + 1 == count {
                stop
            } else {
                start + (stop - start) * i as f64 / (count - 1) as f64
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::convert::Infallible;

    /// A damped resonance |X| = 1/√((1 − r²)² + (2ζr)²), r = ω/ω_n, and a ±10 % band.
    fn resonance(w: f64) -> BandPoint {
        let r: f64 = w / 600.0;
        let a = 1.0 / ((1.0 - r * r).powi(2) + (0.04 * r).powi(2)).sqrt();
        BandPoint {
            mean: a,
            std: 0.05 * a,
            lower: 0.9 * a,
            upper: 1.1 * a,
        }
    }

    fn oracle(s: &[f64]) -> Result<Vec<BandPoint>, Infallible> {
        Ok(s.iter().map(|&w| resonance(w)).collect())
    }

    #[test]
    fn refinement_gathers_at_the_resonance_and_meets_the_tolerance() {
        let opts = RefineOptions {
            tolerance: 0.01,
            max_count: 400,
        };
        let r = refine(
            &linspace(100.0, 1500.0, 15),
            BoundKind::Interval,
            opts,
            oracle,
        )
        .unwrap();
        assert!(r.converged, "worst {}", r.worst_error);
        // The initial spacing is 100; near the peak it is bisected at least three times, far
        // from it not at all.
        let s = r.table.speeds();
        let spacing = |lo: f64, hi: f64| {
            s.windows(2)
                .filter(|w| w[0] >= lo && w[1] <= hi)
                .map(|w| w[1] - w[0])
                .fold(f64::INFINITY, f64::min)
        };
        assert!(spacing(550.0, 650.0) <= 12.5 + 1e-9, "{s:?}");
        assert!(spacing(1000.0, 1500.0) >= 100.0 - 1e-9, "{s:?}");
        // Every final midpoint is within the tolerance of the truth.
        for w in s.windows(2) {
            let m = 0.5 * (w[0] + w[1]);
            let e = r.table.query(m).unwrap().relative_error(&resonance(m));
            assert!(e <= opts.tolerance, "{m}: {e}");
        }
        // And off the midpoints too (dense check), with the honest slack of a midpoint test.
        let worst = (0..5000)
            .map(|i| 100.0 + 1400.0 * i as f64 / 4999.0)
            .map(|w| r.table.query(w).unwrap().relative_error(&resonance(w)))
            .fold(0.0, f64::max);
        assert!(worst <= 2.0 * opts.tolerance, "dense worst {worst}");
    }

    #[test]
    fn the_size_cap_stops_refinement_and_says_so() {
        let opts = RefineOptions {
            tolerance: 1e-6,
            max_count: 40,
        };
        let r = refine(
            &linspace(100.0, 1500.0, 15),
            BoundKind::Interval,
            opts,
            oracle,
        )
        .unwrap();
        assert!(!r.converged);
        assert_eq!(r.table.speeds().len(), 40);
        assert!(r.worst_error > 1e-6);
    }

    #[test]
    fn linspace_hits_both_ends() {
        let s = linspace(1.0, 2.0, 3);
        assert_eq!(s, vec![1.0, 1.5, 2.0]);
    }
}
