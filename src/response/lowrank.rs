//! Fast parametric response by a low-rank update of one factorization per speed (docs/design.md
//! §Parametric solves).
//!
//! With U the coupling basis (mesh line-of-action vectors and bearing unit vectors) and D(θ) the
//! complex blocks of the mesh and bearing terms, A(θ) = A₀ + U ΔD(θ) Uᵀ with A₀ = A(θ = 1) and
//! ΔD = D(θ) − D(1). One LU of A₀ per speed gives W = A₀⁻¹U and S = UᵀW (r × r, r ≈ 10). Then
//! - for transmission error the load lies in the span of U, Q(θ) = U a(θ), and
//!   X(θ) = W (I + ΔD S)⁻¹ a(θ);
//! - for a fixed load Q, with z = A₀⁻¹Q and y = Uᵀz, X(θ) = z − W (I + ΔD S)⁻¹ ΔD y.
//!
//! Both are exact (the Woodbury identity), so a sample costs one r × r solve: a few thousand flops.

use arrayvec::ArrayVec;
use faer::{c64, Mat};
use nalgebra::{DMatrix, DVector, Matrix2};
use rayon::prelude::*;

use super::excitation::Excitation;
use super::sparse::SparseAssembly;
use super::system::{Blocks, MeshDampingScaling, NominalCoefficients, ParametricSystem, Scales};
use super::{check_outputs, check_speed, ResponseError};

/// Most meshes one system may have (a herringbone pair has two).
pub const MAX_MESHES: usize = 4;
/// Most bearings one system may have.
pub const MAX_BEARINGS: usize = 8;
const MAX_BLOCKS: usize = MAX_MESHES + MAX_BEARINGS;
const MAX_RANK: usize = MAX_MESHES + 2 * MAX_BEARINGS;

/// The change ΔD of one block (1 × 1 for a mesh, 2 × 2 for a bearing) for one sample [N/m].
#[derive(Debug, Clone, Copy)]
struct BlockDelta {
    /// First row/column of the block in the reduced space.
    start: usize,
    /// 1 or 2.
    size: usize,
    /// The change; only the leading `size` × `size` part is used.
    delta: Matrix2<c64>,
}

impl BlockDelta {
    /// Whether the block differs from nominal at all (an unchanged block drops out exactly).
    fn changed(&self) -> bool {
        self.delta.iter().any(|z| *z != c64::ZERO)
    }
}

/// How the load enters the reduced solve.
#[derive(Debug, Clone)]
enum PointLoad {
    /// Q(θ) = U a(θ): transmission error of amplitude e [m] on every mesh.
    InSpan { amplitude: f64 },
    /// A fixed load: z = A₀⁻¹Q at the outputs, and y = UᵀA₀⁻¹Q.
    Fixed { z_out: Vec<c64>, y: DVector<c64> },
}

/// One speed, factorized once: everything a parameter sample needs.
#[derive(Debug, Clone)]
pub struct LowRankPoint {
    /// Reference shaft speed Ω [rad/s].
    pub speed: f64,
    /// Excitation frequency ω [rad/s].
    pub omega: f64,
    nominal: NominalCoefficients,
    base: Blocks,
    /// S = Uᵀ A₀⁻¹ U (r × r).
    s: DMatrix<c64>,
    /// Rows of W = A₀⁻¹U at the output DOFs (outputs × r).
    w_out: DMatrix<c64>,
    load: PointLoad,
    scaling: MeshDampingScaling,
    uniform: UniformParts,
    /// Per output: the bearing-stiffness-only and bearing-damping-only responses in pole–residue
    /// form (`None` where the eigenbasis was too ill-conditioned to reproduce the elimination).
    one_parameter: Vec<[Option<PoleResidue>; 2]>,
}

/// A response that depends on one complex factor t only (one kind of bearing coefficient scaled on
/// every bearing): with (I + tB) = V (I + tΛ) V⁻¹ the reduced solve becomes
/// wx(t) = c₀ + Σ_j q_j·t / (1 + t·λ_j), a few complex divisions per sample.
#[derive(Debug, Clone)]
struct PoleResidue {
    c0: c64,
    lambda: Vec<c64>,
    q: Vec<c64>,
}

impl PoleResidue {
    fn eval(&self, t: c64) -> c64 {
        self.c0
            + self
                .lambda
                .iter()
                .zip(&self.q)
                .map(|(&l, &q)| q * t / (c64::ONE + t * l))
                .sum::<c64>()
    }
}

/// Precomputed for samples whose factors are the same for every bearing (the paper's study): the
/// rows of ΔD·S split into the part that scales with stiffness and the part that scales with damping,
/// so that a sample only forms I + a·(D_K S) + b·(D_C S) on its changed rows and eliminates.
#[derive(Debug, Clone)]
struct UniformParts {
    /// Number of mesh rows (they come first in the reduced space).
    meshes: usize,
    /// D_K·S, row-major r × r, D_K = blockdiag(mesh k, bearing K) (dimensionless).
    ks: Vec<c64>,
    /// D_C·S, row-major r × r, D_C = blockdiag(mesh c, bearing C) [s].
    cs: Vec<c64>,
    /// For a fixed load: D_K·y [N] and D_C·y [N·s] (empty otherwise).
    ky: Vec<c64>,
    cy: Vec<c64>,
}

impl UniformParts {
    fn new(nominal: &NominalCoefficients, s: &DMatrix<c64>, y: Option<&DVector<c64>>) -> Self {
        let r = s.nrows();
        let nm = nominal.mesh.len();
        // Row `row` of blockdiag(D)·v for a vector v given by its entries.
        let apply = |row: usize, v: &dyn Fn(usize) -> c64, stiffness: bool| -> c64 {
            if row < nm {
                let (k, c) = nominal.mesh[row];
                v(row) * if stiffness { k } else { c }
            } else {
                let b = (row - nm) / 2;
                let p = (row - nm) % 2;
                let (k, c) = &nominal.supports[b];
                let d = if stiffness { k } else { c };
                (0..2).map(|q| v(nm + 2 * b + q) * d[(p, q)]).sum()
            }
        };
        let mut ks = vec![c64::ZERO; r * r];
        let mut cs = vec![c64::ZERO; r * r];
        for row in 0..r {
            for col in 0..r {
                ks[row * r + col] = apply(row, &|i| s[(i, col)], true);
                cs[row * r + col] = apply(row, &|i| s[(i, col)], false);
            }
        }
        let (ky, cy) = match y {
            Some(y) => (0..r)
                .map(|row| (apply(row, &|i| y[i], true), apply(row, &|i| y[i], false)))
                .unzip(),
            None => (Vec::new(), Vec::new()),
        };
        Self {
            meshes: nm,
            ks,
            cs,
            ky,
            cy,
        }
    }
}

/// Solves m·x = b in place (Gaussian elimination with partial pivoting, size known at compile
/// time so that the loops unroll); a singular system leaves NaN in `b`.
fn gauss_solve<const N: usize>(m: &mut [[c64; N]; N], b: &mut [c64; N]) {
    for k in 0..N {
        let (mut p, mut best) = (k, m[k][k].norm_sqr());
        for (i, row) in m.iter().enumerate().skip(k + 1) {
            let v = row[k].norm_sqr();
            if v > best {
                (p, best) = (i, v);
            }
        }
        if best == 0.0 || !best.is_finite() {
            b.fill(c64::new(f64::NAN, f64::NAN));
            return;
        }
        if p != k {
            m.swap(k, p);
            b.swap(k, p);
        }
        let inv = m[k][k].inv();
        let (top, rest) = m.split_at_mut(k + 1);
        let pivot = &top[k];
        for (off, row) in rest.iter_mut().enumerate() {
            let f = row[k] * inv;
            for j in k + 1..N {
                row[j] -= f * pivot[j];
            }
            b[k + 1 + off] -= f * b[k];
        }
    }
    for k in (0..N).rev() {
        let mut acc = b[k];
        for j in k + 1..N {
            acc -= m[k][j] * b[j];
        }
        b[k] = acc / m[k][k];
    }
}

impl LowRankPoint {
    /// Factorizes the nominal system at `speed` [rad/s] and keeps what the samples need.
    pub fn new(
        sys: &ParametricSystem,
        excitation: &Excitation,
        speed: f64,
        outputs: &[usize],
    ) -> Result<Self, ResponseError> {
        Self::with_assembly(sys, &SparseAssembly::new(sys), excitation, speed, outputs)
    }

    /// As [`Self::new`], with the sparse pattern analysed once for many speeds.
    pub fn with_assembly(
        sys: &ParametricSystem,
        assembly: &SparseAssembly,
        excitation: &Excitation,
        speed: f64,
        outputs: &[usize],
    ) -> Result<Self, ResponseError> {
        check_speed(speed)?;
        check_outputs(outputs, sys.ndof())?;
        excitation.validate(sys)?;
        if sys.meshes.len() > MAX_MESHES || sys.supports.len() > MAX_BEARINGS {
            return Err(ResponseError::TooManyTerms {
                meshes: sys.meshes.len(),
                bearings: sys.supports.len(),
                max_meshes: MAX_MESHES,
                max_bearings: MAX_BEARINGS,
            });
        }
        let omega = excitation.frequency(sys, speed);
        let nominal_scales = Scales::nominal(sys.supports.len());
        let nominal = sys.coefficients_at(speed);
        let base = nominal.blocks(sys.mesh_damping_scaling, omega, &nominal_scales);
        let lu = assembly.factorize(sys, speed, omega, &base);
        let u = sys.coupling_basis();
        let r = u.ncols();
        let mut rhs = Mat::<c64>::from_fn(sys.ndof(), r + 1, |i, j| {
            if j < r {
                c64::from(u[(i, j)])
            } else {
                c64::ZERO
            }
        });
        let fixed = matches!(excitation, Excitation::Unbalance { .. });
        if fixed {
            let q = excitation.load(sys, speed, &base);
            for i in 0..sys.ndof() {
                rhs[(i, r)] = q[i];
            }
        }
        SparseAssembly::solve_in_place(&lu, rhs.as_mut());
        // Uᵀ·(columns of A₀⁻¹[U Q]) exploiting the sparsity of U's columns.
        let ut_times = |col: usize| -> DVector<c64> {
            DVector::from_fn(r, |i, _| {
                (0..sys.ndof())
                    .filter(|&d| u[(d, i)] != 0.0)
                    .map(|d| rhs[(d, col)] * u[(d, i)])
                    .sum()
            })
        };
        let mut s = DMatrix::<c64>::zeros(r, r);
        for j in 0..r {
            s.set_column(j, &ut_times(j));
        }
        let w_out = DMatrix::from_fn(outputs.len(), r, |o, j| rhs[(outputs[o], j)]);
        let load = match *excitation {
            Excitation::TransmissionError { amplitude, .. } => PointLoad::InSpan { amplitude },
            Excitation::Unbalance { .. } => PointLoad::Fixed {
                z_out: outputs.iter().map(|&d| rhs[(d, r)]).collect(),
                y: ut_times(r),
            },
        };
        let uniform = UniformParts::new(
            &nominal,
            &s,
            match &load {
                PointLoad::Fixed { y, .. } => Some(y),
                PointLoad::InSpan { .. } => None,
            },
        );
        let point = Self {
            speed,
            omega,
            nominal,
            base,
            s,
            w_out,
            load,
            scaling: sys.mesh_damping_scaling,
            uniform,
            one_parameter: Vec::new(),
        };
        let mut point = point;
        point.one_parameter = (0..point.n_outputs())
            .map(|o| [point.pole_residue(o, true), point.pole_residue(o, false)])
            .collect();
        if point
            .s
            .iter()
            .chain(point.w_out.iter())
            .all(|z| z.re.is_finite() && z.im.is_finite())
        {
            Ok(point)
        } else {
            Err(ResponseError::NonFinite { speed })
        }
    }

    /// Number of outputs this point was built for.
    pub fn n_outputs(&self) -> usize {
        self.w_out.nrows()
    }

    /// Complex responses at the outputs for one parameter sample [m, rad], written into `out`.
    /// `scales` must be valid for the system (see [`Scales::validate`]).
    ///
    /// Only the blocks whose coefficients actually change enter the reduced solve: their rows of
    /// I + ΔD S are the only ones that differ from the identity, so the system is block triangular and
    /// a study of the mesh stiffness alone solves 2 × 2, of the bearings alone 8 × 8.
    pub fn solve_into(&self, scales: &Scales, out: &mut [c64]) {
        let blocks = self.deltas(scales);
        // Right-hand side in the full reduced space, and the unknowns initialised to it: rows of
        // unchanged blocks are identity rows, so their unknowns equal their right-hand side.
        let mut x = [c64::ZERO; MAX_RANK];
        match &self.load {
            PointLoad::InSpan { amplitude } => {
                for (j, d0) in self.base.mesh.iter().enumerate() {
                    x[j] = (d0 + blocks[j].delta[(0, 0)]) * *amplitude;
                }
            }
            PointLoad::Fixed { y, .. } => {
                for b in &blocks {
                    for p in 0..b.size {
                        x[b.start + p] =
                            (0..b.size).map(|q| b.delta[(p, q)] * y[b.start + q]).sum();
                    }
                }
            }
        }
        let mut active = ArrayVec::<usize, MAX_RANK>::new();
        for b in blocks.iter().filter(|b| b.changed()) {
            active.extend(b.start..b.start + b.size);
        }
        if !active.is_empty() {
            let solved = self.active_solve(&blocks, &active, &x);
            for (&i, v) in active.iter().zip(solved) {
                x[i] = v;
            }
        }
        let r = self.s.nrows();
        for (o, slot) in out.iter_mut().enumerate() {
            let wx: c64 = (0..r).map(|j| self.w_out[(o, j)] * x[j]).sum();
            *slot = match &self.load {
                PointLoad::InSpan { .. } => wx,
                PointLoad::Fixed { z_out, .. } => z_out[o] - wx,
            };
        }
    }

    /// Solves the rows of the changed blocks: (I + ΔD_a S_aa) x_a = rhs_a − ΔD_a S_ai x_i, where `x`
    /// holds the right-hand side on the active rows and the (known) unknowns elsewhere.
    fn active_solve(
        &self,
        blocks: &[BlockDelta],
        active: &[usize],
        x: &[c64; MAX_RANK],
    ) -> ArrayVec<c64, MAX_RANK> {
        // The reduced system is tiny: solve it on the stack with its size known at compile time.
        macro_rules! by_size {
            ($($n:literal)*) => {
                match active.len() {
                    $($n => self.sized_solve(nalgebra::Const::<$n>, blocks, active, x),)*
                    n => self.sized_solve(nalgebra::Dyn(n), blocks, active, x),
                }
            };
        }
        by_size!(1 2 3 4 5 6 7 8 9 10 11 12)
    }

    fn sized_solve<N>(
        &self,
        n: N,
        blocks: &[BlockDelta],
        active: &[usize],
        x: &[c64; MAX_RANK],
    ) -> ArrayVec<c64, MAX_RANK>
    where
        N: nalgebra::DimMin<N, Output = N>,
        nalgebra::DefaultAllocator:
            nalgebra::allocator::Allocator<N, N> + nalgebra::allocator::Allocator<N>,
    {
        let r = self.s.nrows();
        // S x over the inactive columns, for every active row of S.
        let mut s_xi = [c64::ZERO; MAX_RANK];
        if active.len() < r {
            let mut inactive = [true; MAX_RANK];
            for &k in active {
                inactive[k] = false;
            }
            for &row in active {
                s_xi[row] = (0..r)
                    .filter(|&k| inactive[k])
                    .map(|k| self.s[(row, k)] * x[k])
                    .sum();
            }
        }
        let mut m = nalgebra::OMatrix::<c64, N, N>::identity_generic(n, n);
        let mut rhs = nalgebra::OVector::<c64, N>::zeros_generic(n, nalgebra::Const::<1>);
        let mut ia = 0;
        for b in blocks.iter().filter(|b| b.changed()) {
            for p in 0..b.size {
                let mut correction = c64::ZERO;
                for q in 0..b.size {
                    let d = b.delta[(p, q)];
                    let srow = b.start + q;
                    for (ja, &col) in active.iter().enumerate() {
                        m[(ia, ja)] += d * self.s[(srow, col)];
                    }
                    correction += d * s_xi[srow];
                }
                rhs[ia] = x[b.start + p] - correction;
                ia += 1;
            }
        }
        match m.lu().solve(&rhs) {
            Some(sol) => sol.iter().copied().collect(),
            None => active
                .iter()
                .map(|_| c64::new(f64::NAN, f64::NAN))
                .collect(),
        }
    }

    /// ΔD(θ) = D(θ) − D(1) at this point, block by block: per mesh (s−1)k + iω(g(s)−1)c, per
    /// bearing (s_k−1)K + iω(s_c−1)C [N/m]. Allocation-free.
    fn deltas(&self, scales: &Scales) -> ArrayVec<BlockDelta, MAX_BLOCKS> {
        let sm = scales.mesh_stiffness;
        let dg = self.scaling.factor(sm) - 1.0;
        let nm = self.nominal.mesh.len();
        let mesh = self
            .nominal
            .mesh
            .iter()
            .enumerate()
            .map(|(j, &(k, c))| BlockDelta {
                start: j,
                size: 1,
                delta: Matrix2::new(
                    c64::new((sm - 1.0) * k, self.omega * dg * c),
                    c64::ZERO,
                    c64::ZERO,
                    c64::ZERO,
                ),
            });
        let supports = self
            .nominal
            .supports
            .iter()
            .zip(scales.bearing_stiffness.iter().zip(&scales.bearing_damping))
            .enumerate()
            .map(|(b, ((k, c), (&sk, &sc)))| BlockDelta {
                start: nm + 2 * b,
                size: 2,
                delta: Matrix2::from_fn(|p, q| {
                    c64::new((sk - 1.0) * k[(p, q)], self.omega * (sc - 1.0) * c[(p, q)])
                }),
            });
        mesh.chain(supports).collect()
    }

    /// Complex response at output `output` for factors that are the same for every bearing: mesh
    /// stiffness `sm`, bearing stiffness `sk`, bearing damping `sc` (dimensionless) [m, rad]. The
    /// same number as [`Self::solve_into`] with [`Scales::uniform`], by a leaner path: the changed
    /// rows of I + ΔD S are formed from precomputed products and eliminated on the stack.
    pub fn solve_uniform(&self, sm: f64, sk: f64, sc: f64, output: usize) -> c64 {
        // One kind of bearing coefficient alone: the pole–residue form.
        if sm == 1.0 && (sk == 1.0) != (sc == 1.0) {
            let stiffness = sk != 1.0;
            if let Some(pr) = &self.one_parameter[output][usize::from(!stiffness)] {
                let t = if stiffness {
                    c64::from(sk - 1.0)
                } else {
                    c64::new(0.0, self.omega * (sc - 1.0))
                };
                return self.finish(pr.eval(t), output);
            }
        }
        self.eliminate_uniform(sm, sk, sc, output)
    }

    /// [`Self::solve_uniform`] by elimination of the changed rows.
    fn eliminate_uniform(&self, sm: f64, sk: f64, sc: f64, output: usize) -> c64 {
        let u = &self.uniform;
        let r = self.s.nrows();
        let nm = u.meshes;
        let g = self.scaling.factor(sm);
        // Row factors: ΔD row = a·(D_K row) + b·(D_C row).
        let mesh = (c64::from(sm - 1.0), c64::new(0.0, self.omega * (g - 1.0)));
        let bearing = (c64::from(sk - 1.0), c64::new(0.0, self.omega * (sc - 1.0)));
        let factors = |row: usize| if row < nm { mesh } else { bearing };
        let mut x = [c64::ZERO; MAX_RANK];
        match &self.load {
            PointLoad::InSpan { amplitude } => {
                for (j, (d0, &(k, c))) in self.base.mesh.iter().zip(&self.nominal.mesh).enumerate()
                {
                    x[j] = (d0 + mesh.0 * k + mesh.1 * c) * *amplitude;
                }
            }
            PointLoad::Fixed { .. } => {
                for (row, xr) in x.iter_mut().enumerate().take(r) {
                    let (a, b) = factors(row);
                    *xr = a * u.ky[row] + b * u.cy[row];
                }
            }
        }
        let zero = |(a, b): (c64, c64)| a == c64::ZERO && b == c64::ZERO;
        // The changed rows form one contiguous range: meshes first, then bearings.
        let lo = if zero(mesh) { nm } else { 0 };
        let hi = if zero(bearing) { nm } else { r };
        // Sizes of the paper's cases get their own unrolled solve; others are padded with identity.
        match hi - lo {
            0 => {}
            1 => self.changed_rows::<1>(lo, hi, mesh, bearing, &mut x),
            2 => self.changed_rows::<2>(lo, hi, mesh, bearing, &mut x),
            n if n <= 4 => self.changed_rows::<4>(lo, hi, mesh, bearing, &mut x),
            n if n <= 8 => self.changed_rows::<8>(lo, hi, mesh, bearing, &mut x),
            n if n <= 10 => self.changed_rows::<10>(lo, hi, mesh, bearing, &mut x),
            _ => self.changed_rows::<MAX_RANK>(lo, hi, mesh, bearing, &mut x),
        }
        let wx: c64 = (0..r).map(|j| self.w_out[(output, j)] * x[j]).sum();
        match &self.load {
            PointLoad::InSpan { .. } => wx,
            PointLoad::Fixed { z_out, .. } => z_out[output] - wx,
        }
    }

    /// The pole–residue form of output `output` when only the bearing stiffness (`stiffness`) or
    /// only the bearing damping changes; checked against the elimination at two factors.
    fn pole_residue(&self, output: usize, stiffness: bool) -> Option<PoleResidue> {
        use faer::linalg::solvers::Solve;
        let u = &self.uniform;
        let (r, nm) = (self.s.nrows(), u.meshes);
        let n = r - nm;
        if n == 0 {
            return None;
        }
        let full = if stiffness { &u.ks } else { &u.cs };
        // The unchanged mesh rows: their unknowns are their right-hand side.
        let mut x_mesh = vec![c64::ZERO; nm];
        if let PointLoad::InSpan { amplitude } = &self.load {
            for (j, d0) in self.base.mesh.iter().enumerate() {
                x_mesh[j] = d0 * *amplitude;
            }
        }
        let b = Mat::<c64>::from_fn(n, n, |i, j| full[(nm + i) * r + nm + j]);
        let h = Mat::<c64>::from_fn(n, 1, |i, _| {
            let row = nm + i;
            let load = match &self.load {
                PointLoad::Fixed { .. } if stiffness => u.ky[row],
                PointLoad::Fixed { .. } => u.cy[row],
                PointLoad::InSpan { .. } => c64::ZERO,
            };
            load - (0..nm).map(|c| full[row * r + c] * x_mesh[c]).sum::<c64>()
        });
        let evd = b.eigen().ok()?;
        let v = evd.U();
        let z = v.partial_piv_lu().solve(&h);
        let lambda: Vec<c64> = (0..n).map(|j| evd.S()[j]).collect();
        let q: Vec<c64> = (0..n)
            .map(|j| {
                let wv: c64 = (0..n)
                    .map(|i| self.w_out[(output, nm + i)] * v[(i, j)])
                    .sum();
                wv * z[(j, 0)]
            })
            .collect();
        let c0: c64 = (0..nm).map(|j| self.w_out[(output, j)] * x_mesh[j]).sum();
        let pr = PoleResidue { c0, lambda, q };
        // Accept it only if it reproduces the elimination where the study samples.
        let ok = [0.5, 1.5].iter().all(|&f| {
            let (sk, sc) = if stiffness { (f, 1.0) } else { (1.0, f) };
            let t = if stiffness {
                c64::from(f - 1.0)
            } else {
                c64::new(0.0, self.omega * (f - 1.0))
            };
            let exact = self.eliminate_uniform(1.0, sk, sc, output);
            let fast = self.finish(pr.eval(t), output);
            (fast - exact).norm() <= 1e-12 * exact.norm()
        });
        ok.then_some(pr)
    }

    /// The response from w·x for the load kind of this point.
    fn finish(&self, wx: c64, output: usize) -> c64 {
        match &self.load {
            PointLoad::InSpan { .. } => wx,
            PointLoad::Fixed { z_out, .. } => z_out[output] - wx,
        }
    }

    /// Solves the changed rows lo..hi of (I + ΔD S) x = rhs (N ≥ hi − lo; extra rows are identity),
    /// where `x` holds the right-hand side on those rows and the known unknowns elsewhere. The row
    /// factors are (a, b) = (real, imaginary): ΔD row = a·(D_K row) + b·(D_C row).
    fn changed_rows<const N: usize>(
        &self,
        lo: usize,
        hi: usize,
        mesh: (c64, c64),
        bearing: (c64, c64),
        x: &mut [c64; MAX_RANK],
    ) {
        let u = &self.uniform;
        let r = self.s.nrows();
        let mut m = [[c64::ZERO; N]; N];
        let mut rhs = [c64::ZERO; N];
        for (ia, mrow) in m.iter_mut().enumerate() {
            let row = lo + ia;
            if row >= hi {
                mrow[ia] = c64::ONE;
                continue;
            }
            let (a, b) = if row < u.meshes { mesh } else { bearing };
            // a is real, b imaginary: a·z + b·w in four real products.
            let (a, b) = (a.re, b.im);
            let ks = &u.ks[row * r..(row + 1) * r];
            let cs = &u.cs[row * r..(row + 1) * r];
            let mut known = c64::ZERO;
            for col in 0..r {
                let v = c64::new(
                    a * ks[col].re - b * cs[col].im,
                    a * ks[col].im + b * cs[col].re,
                );
                if (lo..hi).contains(&col) {
                    mrow[col - lo] = v;
                } else {
                    known += v * x[col];
                }
            }
            mrow[ia] += c64::ONE;
            rhs[ia] = x[row] - known;
        }
        gauss_solve(&mut m, &mut rhs);
        x[lo..hi].copy_from_slice(&rhs[..hi - lo]);
    }

    /// Complex responses at the outputs for one sample [m, rad].
    pub fn solve(&self, scales: &Scales) -> Vec<c64> {
        let mut out = vec![c64::ZERO; self.n_outputs()];
        self.solve_into(scales, &mut out);
        out
    }
}

/// A speed sweep of factorized points, for many parameter samples.
#[derive(Debug, Clone)]
pub struct LowRankSweep {
    points: Vec<LowRankPoint>,
    outputs: Vec<usize>,
    bearings: usize,
}

impl LowRankSweep {
    /// Factorizes the nominal system at every speed [rad/s] (in parallel).
    pub fn new(
        sys: &ParametricSystem,
        excitation: &Excitation,
        speeds: &[f64],
        outputs: &[usize],
    ) -> Result<Self, ResponseError> {
        if speeds.is_empty() {
            return Err(ResponseError::EmptySpeeds);
        }
        let assembly = SparseAssembly::new(sys);
        let points = speeds
            .par_iter()
            .map(|&speed| LowRankPoint::with_assembly(sys, &assembly, excitation, speed, outputs))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self {
            points,
            outputs: outputs.to_vec(),
            bearings: sys.supports.len(),
        })
    }

    /// The factorized points, one per speed.
    pub fn points(&self) -> &[LowRankPoint] {
        &self.points
    }

    /// The reference speeds [rad/s].
    pub fn speeds(&self) -> Vec<f64> {
        self.points.iter().map(|p| p.speed).collect()
    }

    /// The output DOFs.
    pub fn outputs(&self) -> &[usize] {
        &self.outputs
    }

    /// Number of bearings the scales must cover.
    pub fn bearings(&self) -> usize {
        self.bearings
    }

    /// Response amplitudes |X| [m, rad] of output `output` (index into [`Self::outputs`]) for every
    /// sample (rows) and speed (columns). Parallel over speeds.
    pub fn amplitudes(&self, samples: &[Scales], output: usize) -> Result<Mat<f64>, ResponseError> {
        for s in samples {
            s.validate(self.bearings)?;
        }
        // Factors shared by every bearing (the paper's study) take the lean path.
        let uniform: Option<Vec<[f64; 3]>> = samples
            .iter()
            .map(|s| {
                let same = |v: &[f64]| v.iter().all(|&x| x == v[0]);
                (same(&s.bearing_stiffness) && same(&s.bearing_damping)).then(|| {
                    [
                        s.mesh_stiffness,
                        s.bearing_stiffness.first().copied().unwrap_or(1.0),
                        s.bearing_damping.first().copied().unwrap_or(1.0),
                    ]
                })
            })
            .collect();
        let columns: Vec<Vec<f64>> = self
            .points
            .par_iter()
            .map(|p| match &uniform {
                Some(u) => u
                    .iter()
                    .map(|&[sm, sk, sc]| p.solve_uniform(sm, sk, sc, output).norm())
                    .collect(),
                None => {
                    let mut out = vec![c64::ZERO; p.n_outputs()];
                    samples
                        .iter()
                        .map(|s| {
                            p.solve_into(s, &mut out);
                            out[output].norm()
                        })
                        .collect()
                }
            })
            .collect();
        let mat = Mat::from_fn(samples.len(), self.points.len(), |i, j| columns[j][i]);
        if let Some(j) =
            (0..mat.ncols()).find(|&j| (0..mat.nrows()).any(|i| !mat[(i, j)].is_finite()))
        {
            return Err(ResponseError::NonFinite {
                speed: self.points[j].speed,
            });
        }
        Ok(mat)
    }
}
