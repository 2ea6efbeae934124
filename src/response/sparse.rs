//! Sparse assembly and LU of the dynamic stiffness A(ω) for the low-rank solver's one factorization
//! per speed. The shafts are banded and the meshes and bearings add a handful of entries, so a sparse
//! LU costs a small fraction of a dense one; the sparsity pattern and its symbolic analysis are shared
//! by every speed. (The dense path in [`super::direct`] stays the independent reference.)

use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Lu, SymbolicLu};
use faer::sparse::{Argsort, Pair, SparseColMat, SymbolicSparseColMat};
use faer::{c64, MatMut};

use super::system::{Blocks, ParametricSystem};

/// The pattern of A(ω) for one system, analysed once.
#[derive(Debug, Clone)]
pub struct SparseAssembly {
    /// Structural entries: (row, col, m, k, c, g) wherever any of M, K, C, G is non-zero.
    structural: Vec<(usize, usize, [f64; 4])>,
    symbolic: SymbolicSparseColMat<usize>,
    argsort: Argsort<usize>,
    symbolic_lu: SymbolicLu<usize>,
}

impl SparseAssembly {
    /// Collects the pattern of M, K, C, G, the meshes and the bearings and analyses it.
    pub fn new(sys: &ParametricSystem) -> Self {
        let n = sys.ndof();
        let mut structural = Vec::new();
        for j in 0..n {
            for i in 0..n {
                let e = [
                    sys.mass[(i, j)],
                    sys.stiffness[(i, j)],
                    sys.damping[(i, j)],
                    sys.gyroscopic[(i, j)],
                ];
                // The diagonal always, so that the pattern is structurally non-singular.
                if i == j || e.iter().any(|&v| v != 0.0) {
                    structural.push((i, j, e));
                }
            }
        }
        let pairs: Vec<Pair<usize, usize>> = structural
            .iter()
            .map(|&(row, col, _)| Pair { row, col })
            .chain(Self::coupling_positions(sys).map(|(row, col)| Pair { row, col }))
            .collect();
        let (symbolic, argsort) = SymbolicSparseColMat::try_new_from_indices(n, n, &pairs)
            .expect("indices are within the matrix");
        let symbolic_lu =
            SymbolicLu::try_new(symbolic.as_ref()).expect("symbolic LU of a square pattern");
        Self {
            structural,
            symbolic,
            argsort,
            symbolic_lu,
        }
    }

    /// Positions of the mesh (12 × 12 each) and bearing (2 × 2 each) entries, in a fixed order.
    fn coupling_positions(sys: &ParametricSystem) -> impl Iterator<Item = (usize, usize)> + '_ {
        let meshes = sys.meshes.iter().flat_map(|m| {
            m.dofs
                .iter()
                .flat_map(move |&q| m.dofs.iter().map(move |&p| (p, q)))
        });
        let supports = sys.supports.iter().flat_map(|s| {
            s.dofs
                .iter()
                .flat_map(move |&q| s.dofs.iter().map(move |&p| (p, q)))
        });
        meshes.chain(supports)
    }

    /// Factorizes A = −ω²M + iω(C + ΩG) + K + U D Uᵀ, with the blocks D at (Ω, ω) [rad/s].
    pub fn factorize(
        &self,
        sys: &ParametricSystem,
        speed: f64,
        omega: f64,
        blocks: &Blocks,
    ) -> Lu<usize, c64> {
        let mut values: Vec<c64> = self
            .structural
            .iter()
            .map(|&(_, _, [m, k, c, g])| c64::new(k - omega * omega * m, omega * (c + speed * g)))
            .collect();
        for (mesh, &d) in sys.meshes.iter().zip(&blocks.mesh) {
            for &vq in &mesh.v {
                for &vp in &mesh.v {
                    values.push(d * (vp * vq));
                }
            }
        }
        for d in &blocks.supports {
            for q in 0..2 {
                for p in 0..2 {
                    values.push(d[(p, q)]);
                }
            }
        }
        let a = SparseColMat::new_from_argsort(self.symbolic.clone(), &self.argsort, &values)
            .expect("values match the pattern");
        Lu::try_new_with_symbolic(self.symbolic_lu.clone(), a.as_ref()).expect("numeric LU")
    }

    /// Solves A X = B in place with a factorization from [`Self::factorize`].
    pub fn solve_in_place(lu: &Lu<usize, c64>, rhs: MatMut<'_, c64>) {
        lu.solve_in_place(rhs);
    }
}
