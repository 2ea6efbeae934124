//! Journal bearings as massless 2×2 stiffness and damping on (x, y), cross-coupling included
//! (docs/design.md §Model, paper §2.3, Table 2).

use nalgebra::Matrix2;

use crate::config::model::{BearingCoefficientsConfig, BearingPointConfig, Coeff2};
use crate::units;

/// Bearing coefficients at one speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BearingPoint {
    /// Stiffness, rows = force (x, y), columns = displacement (x, y) [N/m].
    pub k: Matrix2<f64>,
    /// Damping, same layout [N·s/m].
    pub c: Matrix2<f64>,
}

/// Bearing coefficients, constant or tabulated over speed.
#[derive(Debug, Clone, PartialEq)]
pub enum BearingCoefficients {
    /// The same coefficients at every speed.
    Constant(BearingPoint),
    /// Rows (speed [rad/s], coefficients) in increasing speed; linear interpolation between rows,
    /// held at the first/last row outside the table (no extrapolation of fluid-film data).
    Table(Vec<(f64, BearingPoint)>),
}

fn mat(c: &Coeff2, scale: impl Fn(f64) -> f64) -> Matrix2<f64> {
    Matrix2::new(scale(c.xx), scale(c.xy), scale(c.yx), scale(c.yy))
}

impl BearingPoint {
    fn from_config(k: &Coeff2, c: &Coeff2) -> Self {
        Self {
            k: mat(k, units::n_per_mm),
            c: mat(c, units::ns_per_mm),
        }
    }
}

impl BearingCoefficients {
    /// From the (validated) configuration.
    pub fn from_config(c: &BearingCoefficientsConfig) -> Self {
        match c {
            BearingCoefficientsConfig::Constant(BearingPointConfig {
                k_n_per_mm,
                c_ns_per_mm,
            }) => Self::Constant(BearingPoint::from_config(k_n_per_mm, c_ns_per_mm)),
            BearingCoefficientsConfig::Table(rows) => Self::Table(
                rows.iter()
                    .map(|r| {
                        (
                            units::rpm(r.speed_rpm),
                            BearingPoint::from_config(&r.k_n_per_mm, &r.c_ns_per_mm),
                        )
                    })
                    .collect(),
            ),
        }
    }

    /// Stiffness [N/m] and damping [N·s/m] at shaft speed `speed` [rad/s].
    pub fn at(&self, speed: f64) -> (Matrix2<f64>, Matrix2<f64>) {
        match self {
            Self::Constant(p) => (p.k, p.c),
            Self::Table(rows) => {
                let (first, last) = (&rows[0], &rows[rows.len() - 1]);
                if speed <= first.0 {
                    return (first.1.k, first.1.c);
                }
                if speed >= last.0 {
                    return (last.1.k, last.1.c);
                }
                let i = rows.partition_point(|r| r.0 <= speed) - 1;
                let ((s0, p0), (s1, p1)) = (&rows[i], &rows[i + 1]);
                let f = (speed - s0) / (s1 - s0);
                (p0.k + (p1.k - p0.k) * f, p0.c + (p1.c - p0.c) * f)
            }
        }
    }
}

/// A bearing acting on one shaft node.
#[derive(Debug, Clone, PartialEq)]
pub struct BearingSupport {
    /// Display name, e.g. "bearing 1".
    pub name: String,
    /// Global node index.
    pub node: usize,
    /// Global DOFs of the node's x and y.
    pub dofs: [usize; 2],
    /// Stiffness and damping.
    pub coefficients: BearingCoefficients,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_interpolates_and_holds() {
        let p = |v: f64| BearingPoint {
            k: Matrix2::new(v, 2.0 * v, -v, 3.0 * v),
            c: Matrix2::new(v / 10.0, 0.0, 0.0, v / 5.0),
        };
        let t = BearingCoefficients::Table(vec![(100.0, p(1.0)), (200.0, p(3.0)), (400.0, p(4.0))]);
        assert_eq!(t.at(50.0).0, p(1.0).k);
        assert_eq!(t.at(1000.0).1, p(4.0).c);
        let (k, c) = t.at(150.0);
        assert!((k - p(2.0).k).norm() < 1e-12 && (c - p(2.0).c).norm() < 1e-12);
        assert!((t.at(300.0).0 - p(3.5).k).norm() < 1e-12);
        assert_eq!(t.at(200.0).0, p(3.0).k);
    }
}
