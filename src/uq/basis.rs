//! The multivariate orthonormal basis: one polynomial family per input and a multi-index set.
//!
//! The basis matrix Ψ (points × terms) is built from one 1-D recurrence table per dimension; each
//! column is the elementwise product of the tables of the nonzero entries of its multi-index.

use faer::{Mat, MatRef};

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
        let n = z.nrows();
        assert_eq!(
            z.ncols(),
            self.dim(),
            "points must have one column per dimension"
        );
        let tables: Vec<Vec<f64>> = (0..self.dim())
            .map(|j| {
                let col: Vec<f64> = (0..n).map(|i| z[(i, j)]).collect();
                self.families[j].eval_table(&col, self.max_degree[j])
            })
            .collect();
        let mut psi = Mat::<f64>::zeros(n, self.len());
        for (t, alpha) in self.indices.iter().enumerate() {
            let col = psi.col_as_slice_mut(t);
            let mut first = true;
            for (j, &k) in alpha.iter().enumerate() {
                if k == 0 {
                    continue;
                }
                let src = &tables[j][k as usize * n..(k as usize + 1) * n];
                if first {
                    col.copy_from_slice(src);
                    first = false;
                } else {
                    for (c, &s) in col.iter_mut().zip(src) {
                        *c *= s;
                    }
                }
            }
            if first {
                col.fill(1.0);
            }
        }
        psi
    }
}
