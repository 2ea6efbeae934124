//! The band at a sorted list of speeds, interpolated between them: piecewise monotone cubic
//! Hermite (Fritsch–Carlson, the PCHIP of SciPy/MATLAB) in log-amplitude, which follows the
//! near-exponential flanks of a resonance and never overshoots between two grid values. A query
//! is a binary search plus a few dozen flops and four `exp`s; it allocates nothing. Outside the
//! grid there is no answer: the caller flags it, nothing is extrapolated.

use crate::uq::BoundKind;

/// The band of the monitored amplitude at one speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BandPoint {
    /// Mean amplitude [m].
    pub mean: f64,
    /// Standard deviation of the amplitude [m].
    pub std: f64,
    /// Lower bound [m].
    pub lower: f64,
    /// Upper bound [m].
    pub upper: f64,
}

impl BandPoint {
    fn get(&self, q: usize) -> f64 {
        [self.mean, self.std, self.lower, self.upper][q]
    }

    /// The largest relative difference of mean, lower and upper between `self` (an estimate) and
    /// `reference`, each relative to the reference value; values below 0.1 % of the reference's
    /// upper bound count as that floor, so a bound near zero does not demand absurd accuracy [-].
    pub fn relative_error(&self, reference: &BandPoint) -> f64 {
        let floor = 1e-3 * reference.upper.abs();
        [0, 2, 3]
            .iter()
            .map(|&q| {
                let r = reference.get(q);
                (self.get(q) - r).abs() / r.abs().max(floor).max(f64::MIN_POSITIVE)
            })
            .fold(0.0, f64::max)
    }
}

/// How one quantity is interpolated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Scale {
    /// In ln(value): every grid value of the quantity is > 0.
    Log,
    /// In the value itself (some grid value is ≤ 0, e.g. a polynomial lower bound below zero).
    Linear,
}

/// One interpolated quantity: transformed values and PCHIP slopes at every grid speed.
#[derive(Debug, Clone)]
struct Curve {
    scale: Scale,
    y: Vec<f64>,
    slope: Vec<f64>,
}

impl Curve {
    fn new(x: &[f64], raw: impl Iterator<Item = f64>) -> Self {
        let raw: Vec<f64> = raw.collect();
        let scale = if raw.iter().all(|&v| v > 0.0 && v.is_finite()) {
            Scale::Log
        } else {
            Scale::Linear
        };
        let y: Vec<f64> = match scale {
            Scale::Log => raw.iter().map(|v| v.ln()).collect(),
            Scale::Linear => raw,
        };
        let slope = pchip_slopes(x, &y);
        Self { scale, y, slope }
    }

    #[inline]
    fn at(&self, k: usize, h: f64, t: f64) -> f64 {
        let (t2, t3) = (t * t, t * t * t);
        let h00 = 2.0 * t3 - 3.0 * t2 + 1.0;
        let h10 = t3 - 2.0 * t2 + t;
        let h01 = -2.0 * t3 + 3.0 * t2;
        let h11 = t3 - t2;
        let v = h00 * self.y[k]
            + h10 * h * self.slope[k]
            + h01 * self.y[k + 1]
            + h11 * h * self.slope[k + 1];
        match self.scale {
            Scale::Log => v.exp(),
            Scale::Linear => v,
        }
    }
}

/// Fritsch–Carlson slopes with the weighted harmonic mean inside and the three-point end
/// formula limited to keep monotonicity (as SciPy's `PchipInterpolator`).
fn pchip_slopes(x: &[f64], y: &[f64]) -> Vec<f64> {
    let n = x.len();
    let h: Vec<f64> = x.windows(2).map(|w| w[1] - w[0]).collect();
    let delta: Vec<f64> = (0..n - 1).map(|k| (y[k + 1] - y[k]) / h[k]).collect();
    if n == 2 {
        return vec![delta[0]; 2];
    }
    let mut d = vec![0.0; n];
    for k in 1..n - 1 {
        let (a, b) = (delta[k - 1], delta[k]);
        if a * b > 0.0 {
            let w1 = 2.0 * h[k] + h[k - 1];
            let w2 = h[k] + 2.0 * h[k - 1];
            d[k] = (w1 + w2) / (w1 / a + w2 / b);
        }
    }
    let end = |h0: f64, h1: f64, d0: f64, d1: f64| {
        let s = ((2.0 * h0 + h1) * d0 - h0 * d1) / (h0 + h1);
        if s.signum() != d0.signum() || d0 == 0.0 {
            0.0
        } else if d0.signum() != d1.signum() && s.abs() > 3.0 * d0.abs() {
            3.0 * d0
        } else {
            s
        }
    };
    d[0] = end(h[0], h[1], delta[0], delta[1]);
    d[n - 1] = end(h[n - 2], h[n - 3], delta[n - 2], delta[n - 3]);
    d
}

/// The band at sorted grid speeds, with its interpolant.
#[derive(Debug, Clone)]
pub struct BandTable {
    /// Grid speeds, strictly increasing [rad/s].
    speeds: Vec<f64>,
    /// The band at each grid speed, as given.
    points: Vec<BandPoint>,
    /// mean, std, lower, upper.
    curves: [Curve; 4],
    kind: BoundKind,
}

/// A grid that cannot be interpolated.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TableError {
    #[error("a band table needs at least 2 speeds, got {0}")]
    TooFew(usize),
    #[error("{count} speeds but {bands} bands")]
    Mismatch { count: usize, bands: usize },
    #[error("grid speeds must be finite and strictly increasing: speed {index} is {value} rad/s after {previous} rad/s")]
    NotIncreasing {
        index: usize,
        value: f64,
        previous: f64,
    },
    #[error("the band at {speed} rad/s is not finite: {band:?}")]
    NonFinite { speed: f64, band: BandPoint },
}

impl BandTable {
    /// A table of `bands` at `speeds` [rad/s] (strictly increasing), whose bounds are of `kind`.
    pub fn new(
        speeds: Vec<f64>,
        bands: Vec<BandPoint>,
        kind: BoundKind,
    ) -> Result<Self, TableError> {
        if speeds.len() != bands.len() {
            return Err(TableError::Mismatch {
                count: speeds.len(),
                bands: bands.len(),
            });
        }
        if speeds.len() < 2 {
            return Err(TableError::TooFew(speeds.len()));
        }
        for (i, w) in speeds.windows(2).enumerate() {
            if !(w[0].is_finite() && w[1].is_finite() && w[1] > w[0]) {
                return Err(TableError::NotIncreasing {
                    index: i + 1,
                    value: w[1],
                    previous: w[0],
                });
            }
        }
        if let Some((s, b)) = speeds.iter().zip(&bands).find(|(_, b)| {
            ![b.mean, b.std, b.lower, b.upper]
                .iter()
                .all(|v| v.is_finite())
        }) {
            return Err(TableError::NonFinite {
                speed: *s,
                band: *b,
            });
        }
        let curves = [0, 1, 2, 3].map(|q| Curve::new(&speeds, bands.iter().map(|b| b.get(q))));
        Ok(Self {
            speeds,
            points: bands,
            curves,
            kind,
        })
    }

    /// Grid speeds [rad/s].
    pub fn speeds(&self) -> &[f64] {
        &self.speeds
    }

    /// The band at each grid speed.
    pub fn points(&self) -> &[BandPoint] {
        &self.points
    }

    /// The kind of the bounds.
    pub fn kind(&self) -> BoundKind {
        self.kind
    }

    /// Lowest and highest speed covered [rad/s].
    pub fn range(&self) -> (f64, f64) {
        (self.speeds[0], self.speeds[self.speeds.len() - 1])
    }

    /// The interpolated band at `speed` [rad/s], or `None` outside the grid (or for NaN).
    #[inline]
    pub fn query(&self, speed: f64) -> Option<BandPoint> {
        let (lo, hi) = self.range();
        if !(speed >= lo && speed <= hi) {
            return None;
        }
        // First grid speed above `speed`, minus one: the interval [x_k, x_k+1] holding it.
        let k = (self.speeds.partition_point(|&s| s <= speed) - 1).min(self.speeds.len() - 2);
        let h = self.speeds[k + 1] - self.speeds[k];
        let t = (speed - self.speeds[k]) / h;
        let [m, s, l, u] = &self.curves;
        let mean = m.at(k, h, t);
        Some(BandPoint {
            mean,
            std: s.at(k, h, t).max(0.0),
            lower: l.at(k, h, t).min(mean),
            upper: u.at(k, h, t).max(mean),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn band(v: f64) -> BandPoint {
        BandPoint {
            mean: v,
            std: 0.1 * v,
            lower: 0.8 * v,
            upper: 1.2 * v,
        }
    }

    #[test]
    fn reproduces_grid_values_and_exponentials_exactly_enough() {
        // e^{-x}: linear in log, so PCHIP in log reproduces it to rounding.
        let x: Vec<f64> = (0..9).map(|i| 1.0 + 0.37 * i as f64 * i as f64).collect();
        let b: Vec<BandPoint> = x.iter().map(|&x| band((-x).exp())).collect();
        let t = BandTable::new(x.clone(), b.clone(), BoundKind::Interval).unwrap();
        // Grid values come back (to the rounding of ln/exp).
        for (xi, bi) in x.iter().zip(&b) {
            let q = t.query(*xi).unwrap();
            for (a, e) in [
                (q.mean, bi.mean),
                (q.std, bi.std),
                (q.lower, bi.lower),
                (q.upper, bi.upper),
            ] {
                assert!((a - e).abs() <= 1e-14 * e, "{xi}: {q:?} vs {bi:?}");
            }
        }
        for i in 0..200 {
            let s = 1.0 + 23.68 * i as f64 / 199.0;
            let q = t.query(s).unwrap();
            let e = band((-s).exp());
            assert!(q.relative_error(&e) < 1e-12, "{s}: {q:?} vs {e:?}");
        }
        assert!(t.query(0.999).is_none());
        assert!(t.query(x[8] + 1e-9).is_none());
        assert!(t.query(f64::NAN).is_none());
    }

    #[test]
    fn monotone_between_monotone_data_no_overshoot_at_a_peak() {
        // A sharp peak sampled coarsely: the interpolant stays within the neighbouring values.
        let x: Vec<f64> = (0..11).map(|i| i as f64).collect();
        let f = |x: f64| 1.0 / ((x - 5.3).powi(2) + 0.05);
        let b: Vec<BandPoint> = x.iter().map(|&x| band(f(x))).collect();
        let t = BandTable::new(x.clone(), b, BoundKind::Interval).unwrap();
        for k in 0..10 {
            let (a, c) = (f(x[k]), f(x[k + 1]));
            for j in 1..20 {
                let m = t.query(x[k] + j as f64 / 20.0).unwrap().mean;
                assert!(m >= a.min(c) * (1.0 - 1e-12) && m <= a.max(c) * (1.0 + 1e-12));
            }
        }
    }

    #[test]
    fn nonpositive_lower_bounds_fall_back_to_linear() {
        let x = vec![1.0, 2.0, 3.0];
        let mut b = vec![band(1.0), band(2.0), band(4.0)];
        b[1].lower = -0.5;
        let t = BandTable::new(x, b, BoundKind::Interval).unwrap();
        let q = t.query(1.5).unwrap();
        assert!(q.lower.is_finite() && q.lower <= q.mean);
        assert_eq!(t.query(2.0).unwrap().lower, -0.5);
    }

    #[test]
    fn bad_grids_are_refused_with_the_offending_values() {
        let e = BandTable::new(vec![1.0, 1.0], vec![band(1.0); 2], BoundKind::Interval);
        assert_eq!(
            e.unwrap_err(),
            TableError::NotIncreasing {
                index: 1,
                value: 1.0,
                previous: 1.0
            }
        );
        let mut b = vec![band(1.0); 2];
        b[1].upper = f64::NAN;
        assert!(matches!(
            BandTable::new(vec![1.0, 2.0], b, BoundKind::Interval),
            Err(TableError::NonFinite { speed, .. }) if speed == 2.0
        ));
    }
}
