//! The multivariate orthonormal basis: one polynomial family per input and a multi-index set.
//!
//! The basis matrix Ψ (points × terms) is built from one 1-D recurrence table per dimension; each
//! column is the elementwise product of the tables of the nonzero entries of its multi-index.

use faer::reborrow::ReborrowMut;
use faer::{Mat, MatMut, MatRef};

use super::multi_index::MultiIndexSet;
use super::poly::Family;

/// A tensor-product orthonormal basis truncated to a multi-index set.
#[derive(Debug, Clone, PartialEq)]
pub struct Basis {
    families: Vec<Family>,
    indices: MultiIndexSet,
    /// Highest degree appearing in each dimension.
    max_degree: Vec<usize>,
}

impl Basis {
    /// Basis of the given families (one per dimension) over `indices`.
    pub fn new(families: Vec<Family>, indices: MultiIndexSet) -> Self {
        assert_eq!(families.len(), indices.dim(), "one family per dimension");
        let max_degree = (0..indices.dim())
            .map(|j| indices.iter().map(|a| a[j] as usize).max().unwrap_or(0))
            .collect();
        Self {
            families,
            indices,
            max_degree,
        }
    }

    /// Number of dimensions.
    pub fn dim(&self) -> usize {
        self.families.len()
    }

    /// Number of terms.
    pub fn len(&self) -> usize {
        self.indices.len()
    }

    /// Never true: the constant term is always present.
    pub fn is_empty(&self) -> bool {
        self.indices.is_empty()
    }

    /// The multi-index set.
    pub fn indices(&self) -> &MultiIndexSet {
        &self.indices
    }

    /// Highest degree of dimension `j` in the set.
    pub fn max_degree(&self, j: usize) -> usize {
        self.max_degree[j]
    }

    /// The polynomial family of each dimension.
    pub fn families(&self) -> &[Family] {
        &self.families
    }

    /// Ψ[i, t] = ψ_{α_t}(z_i) for standard-space points `z` (n × d).
    pub fn matrix(&self, z: MatRef<'_, f64>) -> Mat<f64> {
        let mut psi = Mat::<f64>::zeros(z.nrows(), self.len());
        self.matrix_into(z, psi.as_mut(), &mut Vec::new());
        psi
    }

    /// [`Basis::matrix`] written into `psi` (n × terms, columns contiguous), reusing `scratch` for
    /// the 1-D tables so that repeated block evaluations do not allocate.
    pub fn matrix_into(
        &self,
        z: MatRef<'_, f64>,
        mut psi: MatMut<'_, f64>,
        scratch: &mut Vec<f64>,
    ) {
        let n = z.nrows();
        assert_eq!(
            z.ncols(),
            self.dim(),
            "points must have one column per dimension"
        );
        assert_eq!(psi.shape(), (n, self.len()), "Ψ must be points × terms");
        if n == 0 {
            return;
        }
        // Table of dimension j, degree k starts at offset[j] + k·n.
        let mut offset = Vec::with_capacity(self.dim());
        let mut total = 0;
        for j in 0..self.dim() {
            offset.push(total);
            total += (self.max_degree[j] + 1) * n;
        }
        scratch.resize(total, 0.0);
        let mut col = vec![0.0; n];
        for j in 0..self.dim() {
            for (i, c) in col.iter_mut().enumerate() {
                *c = z[(i, j)];
            }
            let end = offset[j] + (self.max_degree[j] + 1) * n;
            self.families[j].eval_table_into(&col, &mut scratch[offset[j]..end]);
        }
        let table = |j: usize, k: u32| &scratch[offset[j] + k as usize * n..][..n];
        for (t, alpha) in self.indices.iter().enumerate() {
            let dst = psi
                .rb_mut()
                .col_mut(t)
                .try_as_col_major_mut()
                .expect("Ψ columns must be contiguous")
                .as_slice_mut();
            let mut active = alpha.iter().enumerate().filter(|(_, k)| **k > 0);
            match (active.next(), active.next()) {
                (None, _) => dst.fill(1.0),
                (Some((j, &k)), None) => dst.copy_from_slice(table(j, k)),
                (Some((j1, &k1)), Some((j2, &k2))) => {
                    let (a, b) = (table(j1, k1), table(j2, k2));
                    for ((d, &x), &y) in dst.iter_mut().zip(a).zip(b) {
                        *d = x * y;
                    }
                    for (j, &k) in active {
                        for (d, &x) in dst.iter_mut().zip(table(j, k)) {
                            *d *= x;
                        }
                    }
                }
            }
        }
    }
}
