//! Multi-indices α ∈ ℕ^d of a truncated polynomial chaos basis, ψ_α(z) = Π_j ψ_{α_j}(z_j).
//!
//! - Total degree: |α|₁ ≤ p, with (d+p)!/(d!·p!) terms (paper Eq. 29).
//! - Hyperbolic (q-norm, Blatman & Sudret 2011): (Σ α_j^q)^{1/q} ≤ p, 0 < q ≤ 1. It keeps every
//!   univariate term up to degree p and prunes high-order interactions; q = 1 is total degree.
//!
//! Terms are ordered by total degree, then lexicographically with the first coordinate varying
//! slowest; the constant term is always first.

use super::error::UqError;

/// How the basis is truncated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Truncation {
    /// All α with |α|₁ ≤ p.
    TotalDegree,
    /// All α with (Σ α_j^q)^{1/q} ≤ p.
    Hyperbolic { q: f64 },
}

/// A set of multi-indices in `d` dimensions, stored flat (`d` entries per term).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct MultiIndexSet {
    dim: usize,
    degree: usize,
    flat: Vec<u32>,
}

impl MultiIndexSet {
    /// The truncated set of degree `degree` in `dim` dimensions.
    pub fn new(dim: usize, degree: usize, truncation: Truncation) -> Result<Self, UqError> {
        if dim == 0 {
            return Err(UqError::NoParameters);
        }
        let q = match truncation {
            Truncation::TotalDegree => 1.0,
            Truncation::Hyperbolic { q } if q > 0.0 && q <= 1.0 => q,
            Truncation::Hyperbolic { q } => return Err(UqError::InvalidQNorm(q)),
        };
        let p = degree as f64;
        let keep = |a: &[u32]| {
            q == 1.0 || {
                let s: f64 = a.iter().map(|&k| (k as f64).powf(q)).sum();
                s.powf(1.0 / q) <= p * (1.0 + 1e-12)
            }
        };
        let mut all = Vec::new();
        let mut cur = vec![0u32; dim];
        enumerate_total_degree(0, degree as u32, &mut cur, &mut |a| {
            if keep(a) {
                all.push(a.to_vec());
            }
        });
        all.sort_by(|a, b| {
            let (sa, sb): (u32, u32) = (a.iter().sum(), b.iter().sum());
            sa.cmp(&sb).then_with(|| b.cmp(a))
        });
        Ok(Self {
            dim,
            degree,
            flat: all.concat(),
        })
    }

    /// Number of dimensions d.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// The degree p the set was truncated at.
    pub fn degree(&self) -> usize {
        self.degree
    }

    /// Number of terms.
    pub fn len(&self) -> usize {
        self.flat.len() / self.dim
    }

    /// Never true: the constant term is always present.
    pub fn is_empty(&self) -> bool {
        self.flat.is_empty()
    }

    /// Multi-index of term `t`.
    pub fn get(&self, t: usize) -> &[u32] {
        &self.flat[t * self.dim..(t + 1) * self.dim]
    }

    /// Iterator over all multi-indices.
    pub fn iter(&self) -> impl Iterator<Item = &[u32]> {
        self.flat.chunks_exact(self.dim)
    }

    /// Position of `alpha` in this set, if present.
    pub fn position(&self, alpha: &[u32]) -> Option<usize> {
        self.iter().position(|a| a == alpha)
    }
}

/// Visit every α (from coordinate `j` on) with |α|₁ ≤ `budget`.
fn enumerate_total_degree(j: usize, budget: u32, cur: &mut [u32], visit: &mut impl FnMut(&[u32])) {
    if j == cur.len() {
        visit(cur);
        return;
    }
    for k in 0..=budget {
        cur[j] = k;
        enumerate_total_degree(j + 1, budget - k, cur, visit);
    }
    cur[j] = 0;
}

/// (d+p)!/(d!·p!), the number of total-degree terms.
pub fn total_degree_count(dim: usize, degree: usize) -> usize {
    // C(d+p, p) by the multiplicative formula, exact in integers at each step.
    (1..=degree).fold(1usize, |acc, k| acc * (dim + k) / k)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn total_degree_sizes_follow_binomial() {
        for (d, p) in [(1, 6), (2, 6), (3, 6), (4, 3), (5, 2)] {
            let s = MultiIndexSet::new(d, p, Truncation::TotalDegree).unwrap();
            assert_eq!(s.len(), total_degree_count(d, p));
            assert!(s.get(0).iter().all(|&k| k == 0));
        }
        assert_eq!(total_degree_count(3, 6), 84);
        assert_eq!(total_degree_count(2, 6), 28);
    }

    #[test]
    fn hyperbolic_prunes_interactions_but_keeps_univariate_terms() {
        let s = MultiIndexSet::new(3, 5, Truncation::Hyperbolic { q: 0.5 }).unwrap();
        let full = MultiIndexSet::new(3, 5, Truncation::TotalDegree).unwrap();
        assert!(s.len() < full.len());
        assert!(s.position(&[5, 0, 0]).is_some());
        assert!(s.position(&[0, 0, 5]).is_some());
        // (1 + 1)² = 4 ≤ 5 kept; (√2 + 1)² ≈ 5.83 > 5 pruned.
        assert!(s.position(&[1, 1, 0]).is_some());
        assert!(s.position(&[2, 1, 0]).is_none());
        let q1 = MultiIndexSet::new(3, 5, Truncation::Hyperbolic { q: 1.0 }).unwrap();
        assert_eq!(q1, full);
    }
}
