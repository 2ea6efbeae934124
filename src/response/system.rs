//! The linear system of the forced response, split into what the uncertainty study varies and what it
//! does not.
//!
//! A(ω; θ) = −ω²M + iω(C + ΩG) + K, with the mesh and bearing contributions kept apart as low-rank
//! terms, because only they depend on the uncertain scales θ (docs/design.md §Parametric solves):
//! - each mesh j adds k_j·vⱼvⱼᵀ + iω c_j·vⱼvⱼᵀ on its 12 DOFs (rank 1);
//! - each bearing b adds K_b(Ω) + iω C_b(Ω) on its (x, y) DOFs (rank 2).
//!
//! The system knows nothing of how it was built (see [`ParametricSystem::from_rotor`] for the adapter).

use std::sync::Arc;

use faer::{c64, Mat};
use nalgebra::Matrix2;

use super::ResponseError;

/// A rank-one mesh term on 12 DOFs: K = k·vvᵀ, C = c·vvᵀ.
#[derive(Debug, Clone)]
pub struct MeshTerm {
    /// Global DOFs of the pinion node (6) then the gear node (6).
    pub dofs: [usize; 12],
    /// Line-of-action row: mesh deflection δ = v·q (entries [1] for translations, [m] for rotations).
    pub v: [f64; 12],
    /// Nominal mesh stiffness [N/m].
    pub stiffness: f64,
    /// Nominal mesh damping [N·s/m].
    pub damping: f64,
}

/// Stiffness and damping of a support at a shaft speed: `(K [N/m], C [N·s/m])` on (x, y).
pub type SupportLaw = Arc<dyn Fn(f64) -> (Matrix2<f64>, Matrix2<f64>) + Send + Sync>;

/// A rank-two bearing term on the (x, y) DOFs of one node.
#[derive(Clone)]
pub struct SupportTerm {
    /// Bearing name, for messages.
    pub name: String,
    /// Global (x, y) DOFs.
    pub dofs: [usize; 2],
    /// Coefficients as a function of shaft speed [rad/s] → (K [N/m], C [N·s/m]).
    pub law: SupportLaw,
}

impl std::fmt::Debug for SupportTerm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SupportTerm")
            .field("name", &self.name)
            .field("dofs", &self.dofs)
            .finish_non_exhaustive()
    }
}

/// How mesh damping follows a change of mesh stiffness.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MeshDampingScaling {
    /// c = 2ζ√(k·mₑ): scaling k by s scales c by √s (damping derived from a damping ratio).
    SqrtOfStiffness,
    /// c is given on its own and does not move with k.
    Constant,
}

impl MeshDampingScaling {
    /// The damping factor for a stiffness factor `s` (dimensionless).
    pub fn factor(self, s: f64) -> f64 {
        match self {
            Self::SqrtOfStiffness => s.sqrt(),
            Self::Constant => 1.0,
        }
    }
}

/// Multipliers of the nominal mesh and bearing coefficients: the uncertain parameters θ.
#[derive(Debug, Clone, PartialEq)]
pub struct Scales {
    /// Mesh stiffness factor, the same for every mesh (dimensionless).
    pub mesh_stiffness: f64,
    /// Bearing stiffness factor per bearing, all four 2×2 entries (dimensionless).
    pub bearing_stiffness: Vec<f64>,
    /// Bearing damping factor per bearing, all four 2×2 entries (dimensionless).
    pub bearing_damping: Vec<f64>,
}

impl Scales {
    /// All factors 1: the nominal system.
    pub fn nominal(bearings: usize) -> Self {
        Self::uniform(1.0, 1.0, 1.0, bearings)
    }

    /// One factor per kind, shared by every bearing (the paper's study).
    pub fn uniform(mesh: f64, bearing_k: f64, bearing_c: f64, bearings: usize) -> Self {
        Self {
            mesh_stiffness: mesh,
            bearing_stiffness: vec![bearing_k; bearings],
            bearing_damping: vec![bearing_c; bearings],
        }
    }

    /// Checks that every factor is finite and positive and that there is one per bearing.
    pub fn validate(&self, bearings: usize) -> Result<(), ResponseError> {
        let check = |name: String, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(ResponseError::BadScale { name, value: v })
            }
        };
        check("mesh_stiffness".into(), self.mesh_stiffness)?;
        for (kind, v) in [
            ("bearing_stiffness", &self.bearing_stiffness),
            ("bearing_damping", &self.bearing_damping),
        ] {
            if v.len() != bearings {
                return Err(ResponseError::ScaleCount {
                    name: kind,
                    expected: bearings,
                    got: v.len(),
                });
            }
            for (b, &s) in v.iter().enumerate() {
                check(format!("{kind}[{b}]"), s)?;
            }
        }
        Ok(())
    }
}

/// The assembled system with its parametric terms kept apart.
#[derive(Debug, Clone)]
pub struct ParametricSystem {
    /// Mass matrix [kg, kg·m²].
    pub mass: Mat<f64>,
    /// Stiffness that does not vary (shafts) [N/m, N·m/rad].
    pub stiffness: Mat<f64>,
    /// Damping that does not vary (shafts) [N·s/m].
    pub damping: Mat<f64>,
    /// Gyroscopic matrix per unit reference speed (G in C + ΩG) [kg·m²].
    pub gyroscopic: Mat<f64>,
    /// Mesh terms (two for a herringbone pair, one for a single helical mesh).
    pub meshes: Vec<MeshTerm>,
    /// Bearing terms.
    pub supports: Vec<SupportTerm>,
    /// How mesh damping follows mesh stiffness.
    pub mesh_damping_scaling: MeshDampingScaling,
    /// Signed spin of each node's shaft per unit reference speed about +z (e.g. +1 pinion, −z_p/z_g gear).
    pub node_speed_ratio: Vec<f64>,
}

impl ParametricSystem {
    /// Number of degrees of freedom.
    pub fn ndof(&self) -> usize {
        self.mass.nrows()
    }

    /// Rank of the parametric part: one column per mesh, two per bearing.
    pub fn rank(&self) -> usize {
        self.meshes.len() + 2 * self.supports.len()
    }

    /// The columns U of the low-rank part (ndof × rank, real): mesh line-of-action vectors, then the
    /// unit vectors of each bearing's x and y DOFs.
    pub fn coupling_basis(&self) -> Mat<f64> {
        let mut u = Mat::<f64>::zeros(self.ndof(), self.rank());
        for (j, mesh) in self.meshes.iter().enumerate() {
            for (&d, &v) in mesh.dofs.iter().zip(&mesh.v) {
                u[(d, j)] += v;
            }
        }
        let nm = self.meshes.len();
        for (b, s) in self.supports.iter().enumerate() {
            u[(s.dofs[0], nm + 2 * b)] = 1.0;
            u[(s.dofs[1], nm + 2 * b + 1)] = 1.0;
        }
        u
    }

    /// The nominal mesh and bearing coefficients at a reference speed Ω [rad/s].
    pub fn coefficients_at(&self, speed: f64) -> NominalCoefficients {
        NominalCoefficients {
            mesh: self
                .meshes
                .iter()
                .map(|m| (m.stiffness, m.damping))
                .collect(),
            supports: self.supports.iter().map(|s| (s.law)(speed)).collect(),
        }
    }

    /// The complex blocks D(θ) of the low-rank part at reference speed Ω and excitation frequency ω
    /// [rad/s] (see [`NominalCoefficients::blocks`]).
    pub fn blocks(&self, speed: f64, omega: f64, scales: &Scales) -> Blocks {
        self.coefficients_at(speed)
            .blocks(self.mesh_damping_scaling, omega, scales)
    }

    /// The dynamic stiffness A(ω; θ) assembled in full, dense:
    /// −ω²M + iω(C + ΩG + Σ c_j(θ)vvᵀ + Σ C_b(Ω; θ)) + K + Σ k_j(θ)vvᵀ + Σ K_b(Ω; θ).
    /// `speed` is the reference shaft speed Ω [rad/s], `omega` the excitation frequency ω [rad/s].
    pub fn dynamic_stiffness(&self, speed: f64, omega: f64, scales: &Scales) -> Mat<c64> {
        let n = self.ndof();
        let mut a = Mat::<c64>::from_fn(n, n, |i, j| {
            c64::new(
                self.stiffness[(i, j)] - omega * omega * self.mass[(i, j)],
                omega * (self.damping[(i, j)] + speed * self.gyroscopic[(i, j)]),
            )
        });
        let blocks = self.blocks(speed, omega, scales);
        for (mesh, &d) in self.meshes.iter().zip(&blocks.mesh) {
            for (&dp, &vp) in mesh.dofs.iter().zip(&mesh.v) {
                for (&dq, &vq) in mesh.dofs.iter().zip(&mesh.v) {
                    a[(dp, dq)] += d * (vp * vq);
                }
            }
        }
        for (s, d) in self.supports.iter().zip(&blocks.supports) {
            for p in 0..2 {
                for q in 0..2 {
                    a[(s.dofs[p], s.dofs[q])] += d[(p, q)];
                }
            }
        }
        a
    }
}

/// Nominal mesh `(k [N/m], c [N·s/m])` and bearing `(K [N/m], C [N·s/m])` coefficients at one speed.
#[derive(Debug, Clone)]
pub struct NominalCoefficients {
    /// Per mesh: stiffness [N/m] and damping [N·s/m].
    pub mesh: Vec<(f64, f64)>,
    /// Per bearing: 2×2 stiffness [N/m] and damping [N·s/m].
    pub supports: Vec<(Matrix2<f64>, Matrix2<f64>)>,
}

impl NominalCoefficients {
    /// The complex blocks D(θ) at excitation frequency ω [rad/s]: k s + iω c g(s) per mesh and
    /// s_k K + iω s_c C per bearing, in the column order of [`ParametricSystem::coupling_basis`].
    pub fn blocks(&self, scaling: MeshDampingScaling, omega: f64, scales: &Scales) -> Blocks {
        let sm = scales.mesh_stiffness;
        let g = scaling.factor(sm);
        Blocks {
            mesh: self
                .mesh
                .iter()
                .map(|&(k, c)| c64::new(sm * k, omega * g * c))
                .collect(),
            supports: self
                .supports
                .iter()
                .zip(scales.bearing_stiffness.iter().zip(&scales.bearing_damping))
                .map(|((k, c), (&sk, &sc))| {
                    Matrix2::from_fn(|p, q| c64::new(sk * k[(p, q)], omega * sc * c[(p, q)]))
                })
                .collect(),
        }
    }
}

/// The complex low-rank blocks D(θ) at one (Ω, ω): one scalar per mesh, one 2×2 per bearing [N/m].
#[derive(Debug, Clone, PartialEq)]
pub struct Blocks {
    /// Per mesh: k s + iω c g(s) [N/m].
    pub mesh: Vec<c64>,
    /// Per bearing: s_k K + iω s_c C [N/m].
    pub supports: Vec<Matrix2<c64>>,
}
