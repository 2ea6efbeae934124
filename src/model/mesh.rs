//! The tooth mesh as a spring-damper along the line of action (docs/design.md §Model, paper §2.2).
//!
//! The mesh deflection is δ = V·q on the 12 DOFs `[pinion node (x y z θx θy θz), gear node (…)]` with
//! V = [n, ρ_p×n, −n, −ρ_g×n]: n is the unit normal along the line of action and ρ the contact point
//! relative to each shaft's centre (the pitch point; any point on the line of action gives the same
//! ρ×n). This is the relative approach of the two flanks along n: a small rotation θ moves a point at
//! ρ by θ×ρ, whose component along n is θ·(ρ×n).
//!
//! **Frame.** The pinion axis is the z axis; the gear axis is parallel, at the centre distance along
//! u = (cos ψ, sin ψ, 0), ψ the centre-line angle. With w = e_z×u, the transverse line of action of a
//! counter-clockwise pinion is t = cos α_t·w + sin α_t·u: it is tangent to both base circles, leaves
//! the pinion's base circle in the direction of its surface speed (the driver pushes), and its radial
//! part pushes the gear away from the pinion (separating force). A clockwise pinion mirrors the w part.
//! The normal is n = cos β_b·t ± sin β_b·e_z, the sign being the helix hand.

use super::gear::GearPair;
use crate::config::model::Rotation;

/// One mesh between a pinion node and a gear node.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshCoupling {
    /// Global DOFs: the pinion node's six, then the gear node's six.
    pub dofs: [usize; 12],
    /// Line-of-action row V: δ = V·q [1 for translations, m for rotations].
    pub v: [f64; 12],
    /// Normal mesh stiffness of this mesh [N/m].
    pub stiffness: f64,
    /// Mesh damping of this mesh [N·s/m].
    pub damping: f64,
}

impl MeshCoupling {
    /// The mesh deflection δ = V·q for a global displacement vector `q` [m].
    pub fn deflection(&self, q: &[f64]) -> f64 {
        self.dofs.iter().zip(&self.v).map(|(&d, v)| v * q[d]).sum()
    }
}

/// Helix hand of one helical mesh: sign of the axial part of the line-of-action normal.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Hand {
    /// n has +sin β_b along z.
    Plus,
    /// n has −sin β_b along z.
    Minus,
}

/// Where and how the pair is arranged in the transverse plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeshArrangement {
    /// Pinion → gear centre-line angle ψ from +x toward +y [rad].
    pub centre_line_angle: f64,
    /// Pinion sense of rotation about +z.
    pub pinion_rotation: Rotation,
}

impl MeshArrangement {
    /// Unit vector from the pinion axis toward the gear axis [-].
    pub fn centre_line(&self) -> [f64; 3] {
        [
            self.centre_line_angle.cos(),
            self.centre_line_angle.sin(),
            0.0,
        ]
    }

    /// Unit normal n along the line of action for the given helix hand [-].
    pub fn normal(&self, pair: &GearPair, hand: Hand) -> [f64; 3] {
        let u = self.centre_line();
        let w = [-u[1], u[0], 0.0];
        let sense = match self.pinion_rotation {
            Rotation::Ccw => 1.0,
            Rotation::Cw => -1.0,
        };
        let (sa, ca) = pair.transverse_pressure_angle().sin_cos();
        let (sb, cb) = pair.base_helix_angle().sin_cos();
        let t = [0, 1, 2].map(|i| sense * ca * w[i] + sa * u[i]);
        let axial = match hand {
            Hand::Plus => sb,
            Hand::Minus => -sb,
        };
        [cb * t[0], cb * t[1], axial]
    }

    /// Line-of-action row V = [n, ρ_p×n, −n, −ρ_g×n] for a contact at the pitch point, axially
    /// `dz_pinion` and `dz_gear` from the pinion and gear nodes [1, m].
    pub fn line_of_action(
        &self,
        pair: &GearPair,
        hand: Hand,
        dz_pinion: f64,
        dz_gear: f64,
    ) -> [f64; 12] {
        let n = self.normal(pair, hand);
        let u = self.centre_line();
        let (rp, rg) = (pair.pitch_radius_pinion(), pair.pitch_radius_gear());
        let rho_p = [rp * u[0], rp * u[1], dz_pinion];
        let rho_g = [-rg * u[0], -rg * u[1], dz_gear];
        let mp = cross(rho_p, n);
        let mg = cross(rho_g, n);
        [
            n[0], n[1], n[2], mp[0], mp[1], mp[2], //
            -n[0], -n[1], -n[2], -mg[0], -mg[1], -mg[2],
        ]
    }
}

/// Equivalent torsional mass of the pair m_e = J_p J_g / (J_p r_bg² + J_g r_bp²) [kg].
pub fn equivalent_mass(j_pinion: f64, j_gear: f64, pair: &GearPair) -> f64 {
    let rbp = pair.base_radius(pair.teeth_pinion);
    let rbg = pair.base_radius(pair.teeth_gear);
    j_pinion * j_gear / (j_pinion * rbg * rbg + j_gear * rbp * rbp)
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
