//! The 6-DOF Timoshenko shaft element: 12×12 stiffness, consistent mass (translational + rotary),
//! gyroscopic matrix, after Friswell, Penny, Garvey & Lees, *Dynamics of Rotating Machines* (2010), §5.
//!
//! Local DOFs per node `[x, y, z, θx, θy, θz]`, node 1 then node 2 (docs/design.md §Model). Bending
//! in the x–z plane uses (x, θy) with dx/dz = +θy — the textbook (w, ψ) convention. Bending in the
//! y–z plane uses (y, θx) with dy/dz = −θx, i.e. the textbook matrices with the signs of the
//! rotations flipped (`S = diag(1, −1, 1, −1)`). The gyroscopic matrix follows from the
//! kinetic-energy term ρI_p·Ω·θ̇x·θy per unit length, with the rotation shape functions of the same
//! element.

use nalgebra::{SMatrix, SVector};

use super::material::Material;

/// 12×12 element matrix.
pub type Mat12 = SMatrix<f64, 12, 12>;
type Mat4 = SMatrix<f64, 4, 4>;

/// Element DOFs of the x–z bending plane, textbook order (w1, ψ1, w2, ψ2) = (x1, θy1, x2, θy2).
const XZ: [usize; 4] = [0, 4, 6, 10];
/// Element DOFs of the y–z bending plane, (y1, θx1, y2, θx2); textbook ψ = −θx.
const YZ: [usize; 4] = [1, 3, 7, 9];
/// Sign flip between the y–z plane's DOFs and the textbook (w, ψ) convention.
const S: [f64; 4] = [1.0, -1.0, 1.0, -1.0];
/// Axial DOFs (z1, z2).
const AXIAL: [usize; 2] = [2, 8];
/// Torsional DOFs (θz1, θz2).
const TORSION: [usize; 2] = [5, 11];

/// A uniform solid circular shaft element.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShaftElement {
    /// Length [m].
    pub length: f64,
    /// Outer diameter [m].
    pub diameter: f64,
    /// Material.
    pub material: Material,
}

impl ShaftElement {
    /// Cross-section area A = πd²/4 [m²].
    pub fn area(&self) -> f64 {
        std::f64::consts::PI * self.diameter.powi(2) / 4.0
    }

    /// Diametral second moment of area I = πd⁴/64 [m⁴].
    pub fn second_moment(&self) -> f64 {
        std::f64::consts::PI * self.diameter.powi(4) / 64.0
    }

    /// Polar second moment of area J = 2I [m⁴].
    pub fn polar_moment(&self) -> f64 {
        2.0 * self.second_moment()
    }

    /// Mass ρAL [kg].
    pub fn mass_total(&self) -> f64 {
        self.material.density * self.area() * self.length
    }

    /// Polar mass moment of inertia ρJL about the axis [kg·m²].
    pub fn polar_inertia(&self) -> f64 {
        self.material.density * self.polar_moment() * self.length
    }

    /// Shear deformation factor φ = 12EI/(κGAL²) [-].
    pub fn shear_factor(&self) -> f64 {
        let m = &self.material;
        12.0 * m.youngs_modulus * self.second_moment()
            / (m.shear_coefficient() * m.shear_modulus() * self.area() * self.length.powi(2))
    }

    /// Textbook bending stiffness on (w1, ψ1, w2, ψ2) [N/m, N, N·m/rad].
    fn bending_stiffness(&self) -> Mat4 {
        let (l, p) = (self.length, self.shear_factor());
        let c = self.material.youngs_modulus * self.second_moment() / (l.powi(3) * (1.0 + p));
        let (a, b) = ((4.0 + p) * l * l, (2.0 - p) * l * l);
        c * Mat4::new(
            12.0,
            6.0 * l,
            -12.0,
            6.0 * l, //
            6.0 * l,
            a,
            -6.0 * l,
            b, //
            -12.0,
            -6.0 * l,
            12.0,
            -6.0 * l, //
            6.0 * l,
            b,
            -6.0 * l,
            a,
        )
    }

    /// Textbook translational consistent mass on (w1, ψ1, w2, ψ2) [kg, kg·m, kg·m²].
    fn translational_mass(&self) -> Mat4 {
        let (l, p) = (self.length, self.shear_factor());
        let m1 = 13.0 / 35.0 + 7.0 * p / 10.0 + p * p / 3.0;
        let m2 = 11.0 / 210.0 + 11.0 * p / 120.0 + p * p / 24.0;
        let m3 = 9.0 / 70.0 + 3.0 * p / 10.0 + p * p / 6.0;
        let m4 = 13.0 / 420.0 + 3.0 * p / 40.0 + p * p / 24.0;
        let m5 = 1.0 / 105.0 + p / 60.0 + p * p / 120.0;
        let m6 = 1.0 / 140.0 + p / 60.0 + p * p / 120.0;
        let c = self.mass_total() / (1.0 + p).powi(2);
        c * Mat4::new(
            m1,
            m2 * l,
            m3,
            -m4 * l, //
            m2 * l,
            m5 * l * l,
            m4 * l,
            -m6 * l * l, //
            m3,
            m4 * l,
            m1,
            -m2 * l, //
            -m4 * l,
            -m6 * l * l,
            -m2 * l,
            m5 * l * l,
        )
    }

    /// Textbook rotary-inertia mass ρI∫N_ψᵀN_ψ on (w1, ψ1, w2, ψ2) [kg, kg·m, kg·m²].
    fn rotary_mass(&self) -> Mat4 {
        let (l, p) = (self.length, self.shear_factor());
        let m7 = 6.0 / 5.0;
        let m8 = 1.0 / 10.0 - p / 2.0;
        let m9 = 2.0 / 15.0 + p / 6.0 + p * p / 3.0;
        let m10 = -1.0 / 30.0 - p / 6.0 + p * p / 6.0;
        let c = self.material.density * self.second_moment() / (l * (1.0 + p).powi(2));
        c * Mat4::new(
            m7,
            m8 * l,
            -m7,
            m8 * l, //
            m8 * l,
            m9 * l * l,
            -m8 * l,
            m10 * l * l, //
            -m7,
            -m8 * l,
            m7,
            -m8 * l, //
            m8 * l,
            m10 * l * l,
            -m8 * l,
            m9 * l * l,
        )
    }

    /// Stiffness matrix: bending (both planes, shear), axial bar EA/L, torsion bar GJ/L [N/m, N·m/rad].
    pub fn stiffness(&self) -> Mat12 {
        let m = &self.material;
        let mut k = Mat12::zeros();
        scatter_planes(&mut k, &self.bending_stiffness());
        scatter_bar(&mut k, AXIAL, m.youngs_modulus * self.area() / self.length);
        scatter_bar(
            &mut k,
            TORSION,
            m.shear_modulus() * self.polar_moment() / self.length,
        );
        k
    }

    /// Consistent mass matrix: translational + rotary in both planes, axial and torsional bars
    /// with consistent mass [kg, kg·m²].
    pub fn mass(&self) -> Mat12 {
        let mut m = Mat12::zeros();
        scatter_planes(&mut m, &(self.translational_mass() + self.rotary_mass()));
        // Consistent bar mass (total/6)·[[2, 1], [1, 2]].
        let bar = |m: &mut Mat12, dofs: [usize; 2], total: f64| {
            m[(dofs[0], dofs[0])] += total / 3.0;
            m[(dofs[1], dofs[1])] += total / 3.0;
            m[(dofs[0], dofs[1])] += total / 6.0;
            m[(dofs[1], dofs[0])] += total / 6.0;
        };
        bar(&mut m, AXIAL, self.mass_total());
        bar(&mut m, TORSION, self.polar_inertia());
        m
    }

    /// Gyroscopic matrix per unit spin speed about +z, skew-symmetric; enters the equation of motion
    /// as `M q̈ + (C + Ω G) q̇ + K q = f` [kg·m²].
    pub fn gyroscopic(&self) -> Mat12 {
        // Polar inertia per length ρI_p = 2ρI, so the block is 2·(rotary mass) with the plane signs.
        let r = self.rotary_mass();
        let mut g = Mat12::zeros();
        for a in 0..4 {
            for b in 0..4 {
                // Rows x–z plane, columns y–z plane: G_xy = 2·R·S; G_yx = −G_xyᵀ = −2·S·R.
                let v = 2.0 * r[(a, b)] * S[b];
                g[(XZ[a], YZ[b])] += v;
                g[(YZ[b], XZ[a])] -= v;
            }
        }
        g
    }
}

/// Adds a textbook 4×4 plane matrix to both bending planes (the y–z plane through `S`).
fn scatter_planes(m: &mut Mat12, plane: &Mat4) {
    for a in 0..4 {
        for b in 0..4 {
            m[(XZ[a], XZ[b])] += plane[(a, b)];
            m[(YZ[a], YZ[b])] += S[a] * S[b] * plane[(a, b)];
        }
    }
}

/// Adds c·[[1, −1], [−1, 1]] on two DOFs.
fn scatter_bar(m: &mut Mat12, dofs: [usize; 2], v: f64) {
    m[(dofs[0], dofs[0])] += v;
    m[(dofs[1], dofs[1])] += v;
    m[(dofs[0], dofs[1])] -= v;
    m[(dofs[1], dofs[0])] -= v;
}

/// Rigid-body translation of an element along `dir` = (x, y, z) as a 12-vector [m].
pub fn rigid_translation(dir: [f64; 3]) -> SVector<f64, 12> {
    let mut v = SVector::<f64, 12>::zeros();
    for node in 0..2 {
        for (i, d) in dir.iter().enumerate() {
            v[6 * node + i] = *d;
        }
    }
    v
}
