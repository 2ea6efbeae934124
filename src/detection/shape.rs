//! The model's complex response along speed, for the vector test of a tracked channel with a
//! keyphasor (docs/design.md §Detection, "The vector test").
//!
//! A measured 1X (or nX) vector z = A·e^{iφ} is compared with the model's complex response X(Ω) at
//! the band's operating point: ln(z / X(Ω)) is a constant (the load's level and its unknown angle
//! against the keyphasor mark) plus noise while the machine is healthy. The model gives the
//! *shape* (how the vector turns and grows with speed); the data give the constant. What the model
//! can get wrong is the shape: [`VectorShape`] keeps, for each corner of the parameter box, how
//! that corner's ln X differs from the operating point's, so that the test can bound the bias that
//! remains after the constant is learned at the speeds it was learned at.
//!
//! Pure data: `surrogate::shape` forms it from the rotor's factorized points.

use faer::c64;

/// ln X(Ω) on a speed grid: ln|X| and the phase, unwrapped along speed [ln m, rad].
#[derive(Debug, Clone, PartialEq)]
pub struct VectorShape {
    /// Increasing speeds [rad/s].
    speeds: Vec<f64>,
    /// ln X at the operating point, as (ln|X|, arg X unwrapped) [ln m, rad].
    centre: Vec<[f64; 2]>,
    /// For each corner of the parameter box, ln X(corner) − ln X(centre) at every speed, the
    /// phase wrapped to (−π, π] [-, rad].
    corners: Vec<Vec<[f64; 2]>>,
    /// The error of interpolating `centre` linearly between grid speeds, bounded from its second
    /// differences: per grid interval (ln|X|, phase) [-, rad].
    interpolation: Vec<[f64; 2]>,
    /// The factor on the channel's first load the shape was formed at (it matters when a second
    /// load adds to it) [-].
    excitation: f64,
}

/// A [`VectorShape`]'s numbers as stored (the surrogate cache, `src/surrogate/prepared.rs`):
/// [`VectorShape::from_parts`] checks them on the way back, so a damaged file cannot make one.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ShapeParts {
    /// Increasing speeds [rad/s].
    pub speeds: Vec<f64>,
    /// ln X at the operating point [ln m, rad].
    pub centre: Vec<[f64; 2]>,
    /// Each corner's ln X less the centre's [-, rad].
    pub corners: Vec<Vec<[f64; 2]>>,
    /// Interpolation error per grid interval [-, rad].
    pub interpolation: Vec<[f64; 2]>,
    /// The factor on the first load it was formed at [-].
    pub excitation: f64,
}

/// The shape at one speed.
#[derive(Debug, Clone, PartialEq)]
pub struct ShapeAt {
    /// ln X at the operating point (ln|X|, phase) [ln m, rad].
    pub centre: [f64; 2],
    /// Each corner's ln X less the centre's [-, rad].
    pub corners: Vec<[f64; 2]>,
    /// Bound of the interpolation error here (ln|X|, phase) [-, rad].
    pub interpolation: [f64; 2],
}

/// Wraps an angle to (−π, π] [rad].
pub fn wrap(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let r = a.rem_euclid(TAU);
    if r > PI {
        r - TAU
    } else {
        r
    }
}

impl VectorShape {
    /// The shape from complex responses: `centre[i]` at `speeds[i]` (increasing), `corners[j][i]`
    /// corner j's. None if the grid is not increasing, lengths differ, or a response is zero or
    /// not finite.
    pub fn from_responses(speeds: &[f64], centre: &[c64], corners: &[Vec<c64>]) -> Option<Self> {
        let n = speeds.len();
        let finite = |z: &c64| z.re.is_finite() && z.im.is_finite() && z.norm() > 0.0;
        if n < 2
            || centre.len() != n
            || speeds
                .windows(2)
                .any(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater))
            || !centre.iter().all(finite)
            || corners
                .iter()
                .any(|c| c.len() != n || !c.iter().all(finite))
        {
            return None;
        }
        let mut c: Vec<[f64; 2]> = Vec::with_capacity(n);
        for z in centre {
            let (ln_a, mut p) = (z.norm().ln(), z.arg());
            if let Some(prev) = c.last() {
                p = prev[1] + wrap(p - prev[1]);
            }
            c.push([ln_a, p]);
        }
        let corners = corners
            .iter()
            .map(|zs| {
                zs.iter()
                    .zip(centre)
                    .map(|(z, z0)| [(z.norm() / z0.norm()).ln(), wrap(z.arg() - z0.arg())])
                    .collect()
            })
            .collect();
        // Linear interpolation of f between grid points errs by at most h²/8·|f''|; with f'' from
        // the second difference of the neighbouring intervals (non-uniform grid).
        let second = |i: usize, k: usize| -> f64 {
            if i == 0 || i + 1 >= n {
                return 0.0;
            }
            let (h0, h1) = (speeds[i] - speeds[i - 1], speeds[i + 1] - speeds[i]);
            let d0 = (c[i][k] - c[i - 1][k]) / h0;
            let d1 = (c[i + 1][k] - c[i][k]) / h1;
            2.0 * (d1 - d0).abs() / (h0 + h1)
        };
        let interpolation = (0..n - 1)
            .map(|i| {
                let h = speeds[i + 1] - speeds[i];
                let e = |k| h * h / 8.0 * second(i, k).max(second(i + 1, k));
                [e(0), e(1)]
            })
            .collect();
        Some(VectorShape {
            speeds: speeds.to_vec(),
            centre: c,
            corners,
            interpolation,
            excitation: 1.0,
        })
    }

    /// Its numbers, to store.
    pub fn to_parts(&self) -> ShapeParts {
        ShapeParts {
            speeds: self.speeds.clone(),
            centre: self.centre.clone(),
            corners: self.corners.clone(),
            interpolation: self.interpolation.clone(),
            excitation: self.excitation,
        }
    }

    /// A shape from stored numbers, refused (with what is wrong) unless they are one: at least
    /// two increasing finite speeds, a centre and every corner at each of them, an interpolation
    /// bound per interval, all finite, and a positive excitation factor.
    pub fn from_parts(p: ShapeParts) -> Result<Self, String> {
        let n = p.speeds.len();
        let finite = |v: &[[f64; 2]]| v.iter().flatten().all(|x| x.is_finite());
        if n < 2 || !p.speeds.windows(2).all(|w| w[0].is_finite() && w[1] > w[0]) {
            return Err(format!("shape speeds: {n} speeds, not increasing"));
        }
        if p.centre.len() != n || !finite(&p.centre) {
            return Err(format!(
                "shape centre: {} values for {n} speeds, or not finite",
                p.centre.len()
            ));
        }
        if let Some((k, c)) = p
            .corners
            .iter()
            .enumerate()
            .find(|(_, c)| c.len() != n || !finite(c))
        {
            return Err(format!(
                "shape corner {k}: {} values for {n} speeds, or not finite",
                c.len()
            ));
        }
        if p.interpolation.len() != n - 1 || !finite(&p.interpolation) {
            return Err(format!(
                "shape interpolation: {} values for {} intervals, or not finite",
                p.interpolation.len(),
                n - 1
            ));
        }
        if !(p.excitation.is_finite() && p.excitation > 0.0) {
            return Err(format!("shape excitation = {}: needs > 0", p.excitation));
        }
        Ok(VectorShape {
            speeds: p.speeds,
            centre: p.centre,
            corners: p.corners,
            interpolation: p.interpolation,
            excitation: p.excitation,
        })
    }

    /// The same shape, said to be formed at the factor `excitation` on the first load [-].
    pub fn at_excitation(mut self, excitation: f64) -> Self {
        self.excitation = excitation;
        self
    }

    /// The factor on the first load it was formed at [-].
    pub fn excitation(&self) -> f64 {
        self.excitation
    }

    /// The speed range it covers [rad/s].
    pub fn range(&self) -> (f64, f64) {
        (self.speeds[0], self.speeds[self.speeds.len() - 1])
    }

    /// How many corners of the box it carries [-].
    pub fn corner_count(&self) -> usize {
        self.corners.len()
    }

    /// The shape at `speed` [rad/s], interpolated linearly; None outside the grid.
    pub fn at(&self, speed: f64) -> Option<ShapeAt> {
        let (lo, hi) = self.range();
        if !(speed >= lo && speed <= hi) {
            return None;
        }
        let n = self.speeds.len();
        let j = self.speeds.partition_point(|&s| s <= speed).clamp(1, n - 1);
        let (s0, s1) = (self.speeds[j - 1], self.speeds[j]);
        let w = (speed - s0) / (s1 - s0);
        let lerp = |a: [f64; 2], b: [f64; 2]| [a[0] + w * (b[0] - a[0]), a[1] + w * (b[1] - a[1])];
        Some(ShapeAt {
            centre: lerp(self.centre[j - 1], self.centre[j]),
            corners: self.corners.iter().map(|c| lerp(c[j - 1], c[j])).collect(),
            interpolation: self.interpolation[j - 1],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrapping_keeps_the_angle_and_lands_in_the_half_open_interval() {
        use std::f64::consts::PI;
        for a in [-7.0, -PI, -1.0, 0.0, 1.0, PI, 4.0, 20.0] {
            let w = wrap(a);
            assert!(w > -PI && w <= PI, "{a} → {w}");
            assert!(((a - w) / std::f64::consts::TAU).fract().abs() < 1e-12);
        }
    }

    /// A single-degree-of-freedom resonance: the phase turns through π across it, and the shape
    /// unwraps it without a jump; interpolation between grid points is exact at the points and
    /// bounded between them.
    #[test]
    fn the_shape_of_a_resonance_turns_through_half_a_turn_without_a_jump() {
        let (wn, zeta) = (100.0, 0.05);
        let x = |w: f64, k: f64| {
            c64::new(1.0, 0.0) / c64::new(k * wn * wn - w * w, 2.0 * zeta * wn * w)
        };
        let speeds: Vec<f64> = (0..=200).map(|i| 50.0 + i as f64).collect();
        let centre: Vec<c64> = speeds.iter().map(|&w| x(w, 1.0)).collect();
        let soft: Vec<c64> = speeds.iter().map(|&w| x(w, 0.9)).collect();
        let s = VectorShape::from_responses(&speeds, &centre, &[soft]).unwrap();
        let lo = s.at(50.0).unwrap().centre[1];
        let hi = s.at(250.0).unwrap().centre[1];
        // Nearly half a turn of lag, continuous: arg X falls from −0.07 to −3.09 rad.
        let want = x(250.0, 1.0).arg() - x(50.0, 1.0).arg();
        assert!(
            want < -3.0 && (hi - lo - want).abs() < 1e-12,
            "turned {}",
            hi - lo
        );
        for w in [60.0, 99.5, 100.0, 140.25] {
            let a = s.at(w).unwrap();
            let z = x(w, 1.0);
            let err = [
                (a.centre[0] - z.norm().ln()).abs(),
                wrap(a.centre[1] - z.arg()).abs(),
            ];
            for k in 0..2 {
                assert!(
                    err[k] <= a.interpolation[k] * 1.5 + 1e-12,
                    "{w}: {err:?} {:?}",
                    a.interpolation
                );
            }
            // The softer corner resonates lower: above the centre's resonance it lags less.
            let d = a.corners[0];
            let r = x(w, 0.9) / z;
            let want = [r.norm().ln(), r.arg()];
            assert!(
                (d[0] - want[0]).abs() < 2e-2 && wrap(d[1] - want[1]).abs() < 2e-2,
                "{w}: {d:?} {want:?}"
            );
        }
        assert!(s.at(49.0).is_none() && s.at(251.0).is_none());
    }
}
