//! Damped modal analysis at one pinion speed (docs/design.md §Model).
//!
//! The state-space form of `M q̈ + (C(Ω) + ΩG) q̇ + K(Ω) q = 0` has 2·ndof eigenvalues λ; a mode's
//! damped natural frequency is Im λ, its damping ratio ζ = −Re λ/|λ| and its logarithmic decrement
//! δ = −2π Re λ/Im λ.
//!
//! **Reduced basis.** A dense nonsymmetric eigenproblem of 2·ndof (~600) costs about a second; a
//! Campbell diagram needs dozens. [`ModalBasis`] therefore holds the lowest `m` undamped modes Φ of the
//! symmetric problem (sym K(Ω_ref), M) (mass-normalised, ΦᵀMΦ = I); the full non-symmetric K, C and G
//! are projected on it and the 2m state-space problem is solved per speed. [`analyse_full`] keeps the
//! full problem (a generalized eigenproblem, M is never inverted) as the check.
//!
//! **Filter.** Free axial and torsional rigid-body motion (no thrust bearing, no torsional ground)
//! gives λ ≈ 0; stiffness-proportional damping makes the stiff local modes overdamped (real λ, or
//! nearly real with a small gyroscopic imaginary part). Kept: Im λ > 0, |λ| above the rigid-body
//! tolerance, ζ below the overdamping threshold.
//!
//! **Kind.** A mode is lateral, torsional or axial by where its kinetic energy lies: the shares of
//! φᴴMφ in the lateral (x, y, θx, θy), torsional (θz) and axial (z) DOFs. The shaft elements'
//! mass does not couple these kinds, so the shares are non-negative and sum to 1; the tooth mesh
//! couples them through the stiffness, which is why a mode can be, say, 70 % torsional (ROSS
//! classifies its modes the same way).
//!
//! **Whirl.** At every node with a lateral amplitude above 10 % of the largest, the orbit of (x, y)
//! turns counter-clockwise iff Im(x̄·y) < 0. It is forward when it turns with *that node's shaft's* spin
//! (the gear turns against the pinion, so a forward whirl of the gear shaft is clockwise for a
//! counter-clockwise pinion; for pinion nodes this is the pinion's sense). Forward or backward if every
//! such node agrees, mixed otherwise.

use faer::linalg::solvers::Eigen;
use faer::{c64, Mat, MatRef, Side};

use super::assembly::Rotor;

/// Direction of a mode's whirl relative to the shaft spin.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Whirl {
    /// Orbits turn with the shaft's spin everywhere.
    Forward,
    /// Orbits turn against the shaft's spin everywhere.
    Backward,
    /// Some nodes forward, some backward, straight-line orbits, or a mode with under 1 % of its
    /// energy in lateral motion (torsional or axial), whose orbits mean nothing.
    Mixed,
}

impl std::fmt::Display for Whirl {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Whirl::Forward => "forward",
            Whirl::Backward => "backward",
            Whirl::Mixed => "mixed",
        })
    }
}

/// What a mode mostly moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModeKind {
    /// Bending: x, y and the tilts θx, θy.
    Lateral,
    /// Twist about the shaft axis, θz.
    Torsional,
    /// Motion along the shaft axis, z.
    Axial,
}

impl std::fmt::Display for ModeKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            ModeKind::Lateral => "lateral",
            ModeKind::Torsional => "torsional",
            ModeKind::Axial => "axial",
        })
    }
}

/// Shares of a mode's kinetic energy φᴴMφ by kind of DOF; they sum to 1 [-].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnergyShares {
    /// In x, y, θx, θy [-].
    pub lateral: f64,
    /// In θz [-].
    pub torsional: f64,
    /// In z [-].
    pub axial: f64,
}

impl EnergyShares {
    /// No mode: every share NaN.
    pub const NAN: Self = Self {
        lateral: f64::NAN,
        torsional: f64::NAN,
        axial: f64::NAN,
    };

    /// The kind with the largest share (ties go lateral, then torsional).
    pub fn kind(&self) -> ModeKind {
        if self.lateral >= self.torsional && self.lateral >= self.axial {
            ModeKind::Lateral
        } else if self.torsional >= self.axial {
            ModeKind::Torsional
        } else {
            ModeKind::Axial
        }
    }
}

/// The mass matrix as its non-zeros, for the M-weighted products of mode shapes (energy shares,
/// the tracker's MAC): a few thousand entries instead of ndof².
#[derive(Debug, Clone)]
pub struct MassOperator {
    entries: Vec<(usize, usize, f64)>,
    ndof: usize,
}

impl MassOperator {
    /// The non-zeros of `mass` [kg | kg·m | kg·m²].
    pub fn new(mass: &Mat<f64>) -> Self {
        let mut entries = Vec::new();
        for j in 0..mass.ncols() {
            for i in 0..mass.nrows() {
                let v = mass[(i, j)];
                if v != 0.0 {
                    entries.push((i, j, v));
                }
            }
        }
        Self {
            entries,
            ndof: mass.nrows(),
        }
    }

    /// M·x.
    pub fn apply(&self, x: &[c64]) -> Vec<c64> {
        let mut y = vec![c64::new(0.0, 0.0); self.ndof];
        for &(i, j, v) in &self.entries {
            y[i] += x[j] * v;
        }
        y
    }

    /// The energy shares of shape φ by kind of DOF.
    pub fn shares(&self, phi: &[c64]) -> EnergyShares {
        let mphi = self.apply(phi);
        let mut e = [0.0; 3]; // lateral, torsional, axial
        for (d, (x, mx)) in phi.iter().zip(&mphi).enumerate() {
            let k = match d % 6 {
                2 => 2,
                5 => 1,
                _ => 0,
            };
            e[k] += (x.conj() * mx).re;
        }
        let total = e[0] + e[1] + e[2];
        if total.is_nan() || total <= 0.0 {
            return EnergyShares::NAN;
        }
        EnergyShares {
            lateral: e[0] / total,
            torsional: e[1] / total,
            axial: e[2] / total,
        }
    }
}

/// Root filter and basis size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModalOptions {
    /// Number of undamped modes in the reduced basis.
    pub basis_modes: usize,
    /// Roots with |λ| below this are rigid-body motion [rad/s].
    pub rigid_body_tolerance: f64,
    /// Roots with damping ratio at or above this are overdamped [-].
    pub max_damping_ratio: f64,
}

impl Default for ModalOptions {
    fn default() -> Self {
        Self {
            basis_modes: 30,
            rigid_body_tolerance: 1.0,
            max_damping_ratio: 0.99,
        }
    }
}

/// Why a modal analysis failed.
#[derive(Debug, thiserror::Error)]
pub enum ModalError {
    /// The mass matrix has no Cholesky factor.
    #[error("mass matrix is not positive definite")]
    MassNotPositiveDefinite,
    /// The eigensolver did not converge.
    #[error("eigensolver did not converge ({problem}, size {size})")]
    NoConvergence {
        /// Which problem.
        problem: &'static str,
        /// Its size.
        size: usize,
    },
    /// More basis modes requested than DOFs.
    #[error("basis_modes = {requested} exceeds the {ndof} DOFs of the model")]
    BasisTooLarge {
        /// Requested basis size.
        requested: usize,
        /// DOFs available.
        ndof: usize,
    },
}

/// One damped mode.
#[derive(Debug, Clone)]
pub struct Mode {
    /// Eigenvalue λ [rad/s].
    pub eigenvalue: c64,
    /// Displacement part of the eigenvector, physical DOFs, largest lateral entry scaled to 1.
    pub shape: Vec<c64>,
    /// Whirl direction.
    pub whirl: Whirl,
    /// Node with the largest lateral amplitude (the largest amplitude of any kind when the mode
    /// has no lateral motion).
    pub dominant_node: usize,
    /// Shares of its kinetic energy by kind of DOF.
    pub shares: EnergyShares,
}

impl Mode {
    /// Damped natural frequency Im λ [rad/s].
    pub fn frequency(&self) -> f64 {
        self.eigenvalue.im
    }

    /// Damped natural frequency [Hz].
    pub fn frequency_hz(&self) -> f64 {
        crate::units::to_hz(self.eigenvalue.im)
    }

    /// Damping ratio ζ = −Re λ / |λ| [-].
    pub fn damping_ratio(&self) -> f64 {
        -self.eigenvalue.re / self.eigenvalue.norm()
    }

    /// Logarithmic decrement δ = −2π Re λ / Im λ [-].
    pub fn log_decrement(&self) -> f64 {
        -2.0 * std::f64::consts::PI * self.eigenvalue.re / self.eigenvalue.im
    }

    /// Lateral, torsional or axial, by the largest energy share.
    pub fn kind(&self) -> ModeKind {
        self.shares.kind()
    }
}

/// The modes of the system at one speed, increasing frequency.
#[derive(Debug, Clone)]
pub struct ModalResult {
    /// Pinion speed [rad/s].
    pub speed: f64,
    /// Underdamped, non-rigid modes, increasing frequency.
    pub modes: Vec<Mode>,
}

impl ModalResult {
    /// Damped natural frequencies [rad/s].
    pub fn frequencies(&self) -> Vec<f64> {
        self.modes.iter().map(Mode::frequency).collect()
    }

    /// Damped natural frequencies [Hz].
    pub fn frequencies_hz(&self) -> Vec<f64> {
        self.modes.iter().map(Mode::frequency_hz).collect()
    }
}

/// The reduced modal basis with the speed-independent projected matrices.
#[derive(Debug, Clone)]
pub struct ModalBasis {
    /// Mass-normalised undamped modes, ndof × m [1/√kg].
    pub phi: Mat<f64>,
    /// Their undamped natural frequencies [rad/s].
    pub omega: Vec<f64>,
    /// Speed at which the bearings entered the basis [rad/s].
    pub reference_speed: f64,
    /// The physical mass matrix, for energy shares and M-weighted MACs.
    pub mass: MassOperator,
    k_structural: Mat<f64>,
    c_structural: Mat<f64>,
    gyroscopic: Mat<f64>,
}

/// Φᵀ A Φ.
fn project(phi: &Mat<f64>, a: &Mat<f64>) -> Mat<f64> {
    phi.transpose() * (a * phi)
}

impl ModalBasis {
    /// The Ritz basis spanned by the lowest `opts.basis_modes` modes of (sym K(reference_speed), M)
    /// and as many modes with the bearings clamped (the reduced basis of docs/design.md §Model,
    /// enriched).
    ///
    /// Table 2's bearing damping is so large (c·ω ≈ k near 100 Hz) that the damped modes lie between
    /// the free-bearing and the clamped-bearing shapes; the free modes alone miss the heavily damped
    /// bearing modes by tens of per cent. Both families together span them; a Rayleigh–Ritz step makes
    /// the combined basis M-orthonormal again.
    pub fn new(
        rotor: &Rotor,
        reference_speed: f64,
        opts: &ModalOptions,
    ) -> Result<Self, ModalError> {
        let n = rotor.ndof;
        let m = opts.basis_modes;
        if 2 * m > n {
            return Err(ModalError::BasisTooLarge {
                requested: 2 * m,
                ndof: n,
            });
        }
        let k = rotor.stiffness(reference_speed);
        let sym = Mat::from_fn(n, n, |i, j| 0.5 * (k[(i, j)] + k[(j, i)]));
        let llt = rotor
            .mass
            .llt(Side::Lower)
            .map_err(|_| ModalError::MassNotPositiveDefinite)?;
        let (free, _) = symmetric_modes(&sym, llt.L(), m)?;
        // Clamp: springs 1000× the largest bearing stiffness on every bearing DOF.
        let kmax = rotor
            .bearings
            .iter()
            .map(|b| b.coefficients.at(reference_speed).0.abs().max())
            .fold(0.0, f64::max);
        let mut clamped = sym.clone();
        for b in &rotor.bearings {
            for &d in &b.dofs {
                clamped[(d, d)] += 1e3 * kmax;
            }
        }
        let (fixed, _) = symmetric_modes(&clamped, llt.L(), m)?;
        let q = Mat::from_fn(n, 2 * m, |i, j| {
            if j < m {
                free[(i, j)]
            } else {
                fixed[(i, j - m)]
            }
        });
        // Rayleigh–Ritz: M-orthonormalise [free fixed], then diagonalise the projected stiffness.
        let mq = project(&q, &rotor.mass);
        let emq = mq
            .self_adjoint_eigen(Side::Lower)
            .map_err(|_| ModalError::NoConvergence {
                problem: "Ritz mass",
                size: 2 * m,
            })?;
        let smax = emq
            .S()
            .column_vector()
            .iter()
            .fold(0.0f64, |a, &b| a.max(b));
        let keep: Vec<usize> = (0..2 * m)
            .filter(|&i| emq.S().column_vector()[i] > 1e-10 * smax)
            .collect();
        let t = Mat::from_fn(2 * m, keep.len(), |i, j| {
            emq.U()[(i, keep[j])] / emq.S().column_vector()[keep[j]].sqrt()
        });
        let q = &q * &t;
        let kq = project(&q, &sym);
        let kq = Mat::from_fn(kq.nrows(), kq.ncols(), |i, j| {
            0.5 * (kq[(i, j)] + kq[(j, i)])
        });
        let ekq = kq
            .self_adjoint_eigen(Side::Lower)
            .map_err(|_| ModalError::NoConvergence {
                problem: "Ritz stiffness",
                size: kq.nrows(),
            })?;
        let phi = &q * ekq.U();
        let omega = ekq
            .S()
            .column_vector()
            .iter()
            .map(|s| s.max(0.0).sqrt())
            .collect();
        Ok(Self {
            k_structural: project(&phi, &rotor.structural_stiffness()),
            c_structural: project(&phi, &rotor.structural_damping()),
            gyroscopic: project(&phi, &rotor.gyroscopic),
            phi,
            omega,
            reference_speed,
            mass: MassOperator::new(&rotor.mass),
        })
    }

    /// Basis size m.
    pub fn len(&self) -> usize {
        self.omega.len()
    }

    /// Whether the basis is empty.
    pub fn is_empty(&self) -> bool {
        self.omega.is_empty()
    }

    /// Projected stiffness and damping (C + ΩG) at pinion speed `speed` [rad/s].
    fn reduced(&self, rotor: &Rotor, speed: f64) -> (Mat<f64>, Mat<f64>) {
        let mut k = self.k_structural.clone();
        let mut c = Mat::from_fn(self.len(), self.len(), |i, j| {
            self.c_structural[(i, j)] + speed * self.gyroscopic[(i, j)]
        });
        for b in &rotor.bearings {
            let (kb, cb) = b.coefficients.at(speed);
            let rows = [self.phi.row(b.dofs[0]), self.phi.row(b.dofs[1])];
            for i in 0..self.len() {
                for j in 0..self.len() {
                    for p in 0..2 {
                        for q in 0..2 {
                            let w = rows[p][i] * rows[q][j];
                            k[(i, j)] += w * kb[(p, q)];
                            c[(i, j)] += w * cb[(p, q)];
                        }
                    }
                }
            }
        }
        (k, c)
    }

    /// Damped modes at pinion speed `speed` [rad/s] on this basis.
    pub fn analyse(
        &self,
        rotor: &Rotor,
        speed: f64,
        opts: &ModalOptions,
    ) -> Result<ModalResult, ModalError> {
        let m = self.len();
        let (k, c) = self.reduced(rotor, speed);
        // ż = A z, z = [p; ṗ], A = [[0, I], [−K_r, −D_r]] (reduced mass is I).
        let a = Mat::from_fn(2 * m, 2 * m, |i, j| match (i < m, j < m) {
            (true, true) => 0.0,
            (true, false) => f64::from(j - m == i),
            (false, true) => -k[(i - m, j)],
            (false, false) => -c[(i - m, j - m)],
        });
        let evd = Eigen::new_from_real(a.as_ref()).map_err(|_| ModalError::NoConvergence {
            problem: "reduced state space",
            size: 2 * m,
        })?;
        let (s, u) = (evd.S().column_vector(), evd.U());
        let mut modes = Vec::new();
        for idx in 0..2 * m {
            let lambda = s[idx];
            if !keep(lambda, opts) {
                continue;
            }
            let shape: Vec<c64> = (0..rotor.ndof)
                .map(|dof| (0..m).map(|j| u[(j, idx)] * self.phi[(dof, j)]).sum())
                .collect();
            modes.push(make_mode(rotor, &self.mass, lambda, shape));
        }
        Ok(finish(speed, modes))
    }
}

/// The lowest `m` modes of (K, M) for symmetric K and M = LLᵀ: Φ (M-orthonormal) and ω² [rad²/s²].
fn symmetric_modes(
    k: &Mat<f64>,
    l: MatRef<'_, f64>,
    m: usize,
) -> Result<(Mat<f64>, Vec<f64>), ModalError> {
    let n = k.nrows();
    // A = L⁻¹ K L⁻ᵀ = L⁻¹ (L⁻¹ K)ᵀ, K symmetric.
    let mut x = k.clone();
    l.solve_lower_triangular_in_place(x.as_mut());
    let mut a = x.transpose().to_owned();
    l.solve_lower_triangular_in_place(a.as_mut());
    let a = Mat::from_fn(n, n, |i, j| 0.5 * (a[(i, j)] + a[(j, i)]));
    let evd = a
        .self_adjoint_eigen(Side::Lower)
        .map_err(|_| ModalError::NoConvergence {
            problem: "symmetric basis",
            size: n,
        })?;
    let s = evd.S().column_vector();
    let mut phi = evd.U().subcols(0, m).to_owned();
    l.transpose().solve_upper_triangular_in_place(phi.as_mut());
    Ok((phi, (0..m).map(|i| s[i]).collect()))
}

fn keep(lambda: c64, opts: &ModalOptions) -> bool {
    lambda.im > 0.0
        && lambda.norm() > opts.rigid_body_tolerance
        && -lambda.re / lambda.norm() < opts.max_damping_ratio
}

fn finish(speed: f64, mut modes: Vec<Mode>) -> ModalResult {
    modes.sort_by(|a, b| a.eigenvalue.im.total_cmp(&b.eigenvalue.im));
    ModalResult { speed, modes }
}

/// Below this lateral energy share a mode's orbits are too small to call its whirl [-].
const WHIRL_MIN_LATERAL_SHARE: f64 = 0.01;

fn make_mode(rotor: &Rotor, mass: &MassOperator, eigenvalue: c64, mut shape: Vec<c64>) -> Mode {
    let nn = rotor.nodes.len();
    let shares = mass.shares(&shape);
    let amp = |n: usize| shape[6 * n].norm_sqr() + shape[6 * n + 1].norm_sqr();
    let any = |n: usize| (0..6).map(|i| shape[6 * n + i].norm_sqr()).sum::<f64>();
    let mut dominant_node = (0..nn)
        .max_by(|&a, &b| amp(a).total_cmp(&amp(b)))
        .unwrap_or(0);
    let peak = amp(dominant_node);
    let lateral = peak > 0.0 && shares.lateral >= WHIRL_MIN_LATERAL_SHARE;
    if peak == 0.0 {
        dominant_node = (0..nn)
            .max_by(|&a, &b| any(a).total_cmp(&any(b)))
            .unwrap_or(0);
    }
    let (mut fwd, mut bwd) = (0, 0);
    for n in (0..nn).filter(|_| lateral) {
        if amp(n) < 0.01 * peak {
            continue; // below 10 % in amplitude
        }
        let (x, y) = (shape[6 * n], shape[6 * n + 1]);
        let ccw = -(x.conj() * y).im; // > 0: counter-clockwise orbit
        let spin = rotor.spin_ratio(rotor.nodes[n].shaft);
        if ccw * spin > 0.0 {
            fwd += 1;
        } else {
            bwd += 1;
        }
    }
    let whirl = match (fwd, bwd) {
        (_, 0) if fwd > 0 => Whirl::Forward,
        (0, _) if bwd > 0 => Whirl::Backward,
        _ => Whirl::Mixed,
    };
    // Scale so the dominant lateral entry is real and its larger component has modulus 1 (the
    // largest entry of the dominant node when there is no lateral motion).
    let r = if peak > 0.0 {
        let (x, y) = (shape[6 * dominant_node], shape[6 * dominant_node + 1]);
        if x.norm() >= y.norm() {
            x
        } else {
            y
        }
    } else {
        (0..6)
            .map(|i| shape[6 * dominant_node + i])
            .max_by(|a, b| a.norm().total_cmp(&b.norm()))
            .unwrap_or(c64::new(0.0, 0.0))
    };
    if r.norm() > 0.0 {
        let inv = r.inv();
        for v in &mut shape {
            *v *= inv;
        }
    }
    Mode {
        eigenvalue,
        shape,
        whirl,
        dominant_node,
        shares,
    }
}

/// Damped modes at pinion speed `speed` [rad/s] on a reduced basis built at that speed.
pub fn analyse(rotor: &Rotor, speed: f64) -> Result<ModalResult, ModalError> {
    let opts = ModalOptions::default();
    ModalBasis::new(rotor, speed, &opts)?.analyse(rotor, speed, &opts)
}

/// Damped modes at pinion speed `speed` [rad/s] from the full state-space problem (slow: the check
/// on the reduced basis). With M = LLᵀ and q = L⁻ᵀp the problem becomes
/// p̈ + L⁻¹DL⁻ᵀ ṗ + L⁻¹KL⁻ᵀ p = 0: triangular solves only, M is never inverted, and a standard
/// eigensolver of size 2·ndof serves (faer's QZ for the generalized pencil is ~50× slower here).
pub fn analyse_full(
    rotor: &Rotor,
    speed: f64,
    opts: &ModalOptions,
) -> Result<ModalResult, ModalError> {
    let n = rotor.ndof;
    let llt = rotor
        .mass
        .llt(Side::Lower)
        .map_err(|_| ModalError::MassNotPositiveDefinite)?;
    let l = llt.L();
    let congruence = |a: &Mat<f64>| {
        // L⁻¹ A L⁻ᵀ = L⁻¹ (L⁻¹ Aᵀ)ᵀ for a general A.
        let mut x = a.transpose().to_owned();
        l.solve_lower_triangular_in_place(x.as_mut());
        let mut y = x.transpose().to_owned();
        l.solve_lower_triangular_in_place(y.as_mut());
        y
    };
    let k = congruence(&rotor.stiffness(speed));
    let d = {
        let c = rotor.damping(speed);
        let g = &rotor.gyroscopic;
        congruence(&Mat::from_fn(n, n, |i, j| c[(i, j)] + speed * g[(i, j)]))
    };
    let a = Mat::from_fn(2 * n, 2 * n, |i, j| match (i < n, j < n) {
        (true, true) => 0.0,
        (true, false) => f64::from(j - n == i),
        (false, true) => -k[(i - n, j)],
        (false, false) => -d[(i - n, j - n)],
    });
    let evd = Eigen::new_from_real(a.as_ref()).map_err(|_| ModalError::NoConvergence {
        problem: "full state space",
        size: 2 * n,
    })?;
    let (s, u) = (evd.S().column_vector(), evd.U());
    let mass = MassOperator::new(&rotor.mass);
    let mut modes = Vec::new();
    for idx in 0..2 * n {
        let lambda = s[idx];
        if !keep(lambda, opts) {
            continue;
        }
        // Back to physical displacements q = L⁻ᵀ p.
        let mut p = Mat::from_fn(n, 2, |i, j| {
            if j == 0 {
                u[(i, idx)].re
            } else {
                u[(i, idx)].im
            }
        });
        l.transpose().solve_upper_triangular_in_place(p.as_mut());
        let shape = (0..n).map(|i| c64::new(p[(i, 0)], p[(i, 1)])).collect();
        modes.push(make_mode(rotor, &mass, lambda, shape));
    }
    Ok(finish(speed, modes))
}
