//! Campbell diagram: damped natural frequencies over pinion speed, modes tracked between speeds by
//! the modal assurance criterion on the whole mode shape (all six DOFs per node, weighted by the
//! mass matrix so that translations and rotations count by their kinetic energy), and critical
//! speeds where a mode meets an excitation order line. A torsional or axial mode, which has no
//! lateral motion when a shaft is decoupled, is tracked like any other.

use faer::c64;

use super::assembly::Rotor;
use super::modal::{
    EnergyShares, MassOperator, ModalBasis, ModalError, ModalOptions, Mode, ModeKind, Whirl,
};

/// Options of a Campbell computation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CampbellOptions {
    /// Number of mode curves tracked (the lowest at the first speed).
    pub tracked_modes: usize,
    /// Extra candidates above the tracked ones offered to the tracker at each speed.
    pub candidate_margin: usize,
    /// Modal analysis options (basis size, root filter).
    pub modal: ModalOptions,
}

impl Default for CampbellOptions {
    fn default() -> Self {
        Self {
            tracked_modes: 12,
            candidate_margin: 6,
            modal: ModalOptions::default(),
        }
    }
}

/// One tracked mode over the speed grid.
#[derive(Debug, Clone, PartialEq)]
pub struct ModeCurve {
    /// Damped natural frequency at each speed [rad/s].
    pub frequency: Vec<f64>,
    /// Damping ratio at each speed [-].
    pub damping_ratio: Vec<f64>,
    /// Whirl direction at each speed.
    pub whirl: Vec<Whirl>,
    /// Energy shares by kind of DOF at each speed (NaN where the curve found no mode).
    pub shares: Vec<EnergyShares>,
}

impl ModeCurve {
    /// Lateral, torsional or axial at speed index `k`; `None` where the curve found no mode.
    pub fn kind(&self, k: usize) -> Option<ModeKind> {
        let s = self.shares.get(k)?;
        s.lateral.is_finite().then(|| s.kind())
    }
}

/// A Campbell diagram.
#[derive(Debug, Clone, PartialEq)]
pub struct Campbell {
    /// Pinion speeds [rad/s].
    pub speeds: Vec<f64>,
    /// Tracked modes, numbered by increasing frequency at the first speed.
    pub curves: Vec<ModeCurve>,
}

/// A crossing of a mode curve with an excitation line ω = order·Ω.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CriticalSpeed {
    /// Excitation order (multiple of pinion speed) [-].
    pub order: f64,
    /// Index of the mode curve.
    pub mode: usize,
    /// Pinion speed of the crossing [rad/s].
    pub speed: f64,
    /// Natural frequency there, = order·speed [rad/s].
    pub frequency: f64,
    /// Damping ratio there (interpolated) [-].
    pub damping_ratio: f64,
    /// Whirl at the nearer grid speed.
    pub whirl: Whirl,
    /// Kind of the mode at the nearer grid speed.
    pub kind: Option<ModeKind>,
}

/// A whole mode shape with M times it, for M-weighted MACs.
#[derive(Debug, Clone)]
struct Tracked {
    shape: Vec<c64>,
    mass_shape: Vec<c64>,
}

impl Tracked {
    fn new(m: &Mode, mass: &MassOperator) -> Self {
        Self {
            mass_shape: mass.apply(&m.shape),
            shape: m.shape.clone(),
        }
    }

    /// M-weighted MAC |aᴴMb|² / ((aᴴMa)(bᴴMb)) [-]; 0 for a null shape.
    fn mac(&self, other: &Tracked) -> f64 {
        let dot =
            |x: &[c64], y: &[c64]| -> c64 { x.iter().zip(y).map(|(a, b)| a.conj() * b).sum() };
        let ab = dot(&self.shape, &other.mass_shape);
        let aa = dot(&self.shape, &self.mass_shape).re;
        let bb = dot(&other.shape, &other.mass_shape).re;
        if aa > 0.0 && bb > 0.0 {
            ab.norm_sqr() / (aa * bb)
        } else {
            0.0
        }
    }
}

/// Computes the Campbell diagram over `speeds` [rad/s] (increasing). The reduced basis is built once,
/// with the bearings of the middle speed.
pub fn campbell(
    rotor: &Rotor,
    speeds: &[f64],
    opts: &CampbellOptions,
) -> Result<Campbell, ModalError> {
    let reference = speeds.get(speeds.len() / 2).copied().unwrap_or(0.0);
    let basis = ModalBasis::new(rotor, reference, &opts.modal)?;
    let n = opts.tracked_modes;
    let mut curves = vec![
        ModeCurve {
            frequency: Vec::with_capacity(speeds.len()),
            damping_ratio: Vec::with_capacity(speeds.len()),
            whirl: Vec::with_capacity(speeds.len()),
            shares: Vec::with_capacity(speeds.len()),
        };
        n
    ];
    let mut previous: Vec<Tracked> = Vec::new();
    for &speed in speeds {
        let result = basis.analyse(rotor, speed, &opts.modal)?;
        let candidates: Vec<&Mode> = result
            .modes
            .iter()
            .take(n + opts.candidate_margin)
            .collect();
        let shapes: Vec<Tracked> = candidates
            .iter()
            .map(|m| Tracked::new(m, &basis.mass))
            .collect();
        let assignment: Vec<Option<usize>> = if previous.is_empty() {
            (0..n)
                .map(|i| (i < candidates.len()).then_some(i))
                .collect()
        } else {
            assign(&previous, &shapes)
        };
        let mut next = previous.clone();
        for (c, curve) in curves.iter_mut().enumerate() {
            match assignment.get(c).copied().flatten() {
                Some(j) => {
                    let m = candidates[j];
                    curve.frequency.push(m.frequency());
                    curve.damping_ratio.push(m.damping_ratio());
                    curve.whirl.push(m.whirl);
                    curve.shares.push(m.shares);
                    if c < next.len() {
                        next[c] = shapes[j].clone();
                    } else {
                        next.push(shapes[j].clone());
                    }
                }
                None => {
                    curve.frequency.push(f64::NAN);
                    curve.damping_ratio.push(f64::NAN);
                    curve.whirl.push(Whirl::Mixed);
                    curve.shares.push(EnergyShares::NAN);
                }
            }
        }
        previous = next;
    }
    Ok(Campbell {
        speeds: speeds.to_vec(),
        curves,
    })
}

/// Greedy MAC assignment: repeatedly pair the (previous, candidate) with the largest MAC.
fn assign(previous: &[Tracked], candidates: &[Tracked]) -> Vec<Option<usize>> {
    let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
    for (i, p) in previous.iter().enumerate() {
        for (j, c) in candidates.iter().enumerate() {
            pairs.push((p.mac(c), i, j));
        }
    }
    pairs.sort_by(|a, b| b.0.total_cmp(&a.0));
    let mut out = vec![None; previous.len()];
    let mut taken = vec![false; candidates.len()];
    for (_, i, j) in pairs {
        if out[i].is_none() && !taken[j] {
            out[i] = Some(j);
            taken[j] = true;
        }
    }
    out
}

impl Campbell {
    /// Crossings of every mode curve with ω = order·Ω for each order, linearly interpolated between
    /// grid speeds; sorted by order, then speed.
    pub fn critical_speeds(&self, orders: &[f64]) -> Vec<CriticalSpeed> {
        let mut out = Vec::new();
        for &order in orders {
            for (mode, c) in self.curves.iter().enumerate() {
                for k in 0..self.speeds.len().saturating_sub(1) {
                    let (s0, s1) = (self.speeds[k], self.speeds[k + 1]);
                    let g0 = c.frequency[k] - order * s0;
                    let g1 = c.frequency[k + 1] - order * s1;
                    if !(g0.is_finite() && g1.is_finite()) || g0 * g1 > 0.0 || g0 == g1 {
                        continue;
                    }
                    if g1 == 0.0 && k + 2 < self.speeds.len() {
                        continue; // counted at the next interval's start
                    }
                    let t = g0 / (g0 - g1);
                    let speed = s0 + t * (s1 - s0);
                    out.push(CriticalSpeed {
                        order,
                        mode,
                        speed,
                        frequency: order * speed,
                        damping_ratio: c.damping_ratio[k]
                            + t * (c.damping_ratio[k + 1] - c.damping_ratio[k]),
                        whirl: if t < 0.5 { c.whirl[k] } else { c.whirl[k + 1] },
                        kind: c.kind(if t < 0.5 { k } else { k + 1 }),
                    });
                }
            }
        }
        out.sort_by(|a, b| {
            a.order
                .total_cmp(&b.order)
                .then(a.speed.total_cmp(&b.speed))
        });
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A mode at constant 100 rad/s and one rising as 50 + 0.5·Ω meet the order-1 line at exactly
    /// 100 and 100 rad/s, the order-2 line at 50 and 33.3 rad/s (linear curves: interpolation exact).
    #[test]
    fn crossings_of_linear_curves_are_exact() {
        let speeds: Vec<f64> = (0..=20).map(|i| 10.0 * i as f64).collect();
        let curve = |f: &dyn Fn(f64) -> f64| ModeCurve {
            frequency: speeds.iter().map(|&s| f(s)).collect(),
            damping_ratio: vec![0.1; speeds.len()],
            whirl: vec![Whirl::Forward; speeds.len()],
            shares: vec![
                EnergyShares {
                    lateral: 1.0,
                    torsional: 0.0,
                    axial: 0.0
                };
                speeds.len()
            ],
        };
        let c = Campbell {
            speeds: speeds.clone(),
            curves: vec![curve(&|_| 100.0), curve(&|s| 50.0 + 0.5 * s)],
        };
        let cs = c.critical_speeds(&[1.0, 2.0]);
        let got: Vec<(f64, usize, f64)> = cs.iter().map(|c| (c.order, c.mode, c.speed)).collect();
        let want = [
            (1.0, 0, 100.0),
            (1.0, 1, 100.0),
            (2.0, 1, 100.0 / 3.0),
            (2.0, 0, 50.0),
        ];
        assert_eq!(got.len(), want.len(), "{got:?}");
        for (g, w) in got.iter().zip(&want) {
            assert!(
                g.0 == w.0 && g.1 == w.1 && (g.2 - w.2).abs() < 1e-9,
                "{got:?}"
            );
        }
        assert!((cs[0].frequency - 100.0).abs() < 1e-9);
    }

    #[test]
    fn mac_is_one_for_scaled_shapes_and_zero_for_orthogonal() {
        // With M = I the weighted MAC is the plain one, |aᴴb|² / (|a|²|b|²).
        let unit = |v: [c64; 2]| Tracked {
            shape: v.to_vec(),
            mass_shape: v.to_vec(),
        };
        let a = unit([c64::new(1.0, 0.0), c64::new(0.0, 2.0)]);
        let b = unit([c64::new(0.0, 3.0), c64::new(-6.0, 0.0)]); // 3i·a
        assert!((a.mac(&b) - 1.0).abs() < 1e-12);
        let o = unit([c64::new(2.0, 0.0), c64::new(0.0, -1.0)]);
        assert!(a.mac(&o).abs() < 1e-12);
    }
}
