//! One-dimensional orthonormal polynomials of the Askey scheme and their Gauss quadrature.
//!
//! - Legendre, orthonormal for the uniform law on [−1, 1] (density 1/2): ψ_n = √(2n+1)·P_n.
//! - Hermite, orthonormal for the standard normal law: ψ_n = He_n/√(n!) (probabilists' Hermite).
//!
//! Both are evaluated by their three-term recurrence in orthonormal form,
//! `√β_{n+1}·ψ_{n+1}(z) = z·ψ_n(z) − √β_n·ψ_{n−1}(z)`, with β_n = n²/(4n²−1) (Legendre) and
//! β_n = n (Hermite). The same coefficients make the Jacobi matrix of Golub–Welsch quadrature.

use nalgebra::{DMatrix, SymmetricEigen};

/// An orthonormal polynomial family, chosen by the law of the standard variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Family {
    /// Orthonormal Legendre on U[−1, 1].
    Legendre,
    /// Orthonormal (probabilists') Hermite on N(0, 1).
    Hermite,
}

impl Family {
    /// √β_n of the orthonormal recurrence (n ≥ 1).
    fn sqrt_beta(self, n: usize) -> f64 {
        let n = n as f64;
        match self {
            Family::Legendre => n / (4.0 * n * n - 1.0).sqrt(),
            Family::Hermite => n.sqrt(),
        }
    }

    /// Values ψ_0(z) … ψ_degree(z) written into `out` (length `degree + 1`).
    pub fn eval_into(self, z: f64, out: &mut [f64]) {
        let degree = out.len() - 1;
        out[0] = 1.0;
        if degree == 0 {
            return;
        }
        out[1] = z / self.sqrt_beta(1);
        for n in 1..degree {
            out[n + 1] =
                (z * out[n] - self.sqrt_beta(n) * out[n - 1]) * (1.0 / self.sqrt_beta(n + 1));
        }
    }

    /// Values ψ_0(z) … ψ_degree(z).
    pub fn eval(self, z: f64, degree: usize) -> Vec<f64> {
        let mut out = vec![0.0; degree + 1];
        self.eval_into(z, &mut out);
        out
    }

    /// Table of ψ_k(z_i) for every point and k = 0..=degree, stored degree-major:
    /// `table[k * z.len() + i] = ψ_k(z[i])`, so that each degree is one contiguous column.
    pub fn eval_table(self, z: &[f64], degree: usize) -> Vec<f64> {
        let mut t = vec![0.0; z.len() * (degree + 1)];
        self.eval_table_into(z, &mut t);
        t
    }

    /// [`Family::eval_table`] into `t`, whose length (a multiple of `z.len()`) sets the degree.
    pub fn eval_table_into(self, z: &[f64], t: &mut [f64]) {
        let n = z.len();
        assert!(
            n > 0 && t.len().is_multiple_of(n) && !t.is_empty(),
            "table must hold whole degrees"
        );
        let degree = t.len() / n - 1;
        t[..n].fill(1.0);
        if degree == 0 {
            return;
        }
        let s1 = self.sqrt_beta(1);
        for (dst, &zi) in t[n..2 * n].iter_mut().zip(z) {
            *dst = zi / s1;
        }
        for k in 1..degree {
            let (lo, hi) = t.split_at_mut((k + 1) * n);
            let prev = &lo[(k - 1) * n..k * n];
            let cur = &lo[k * n..];
            let next = &mut hi[..n];
            let (bk, inv) = (self.sqrt_beta(k), 1.0 / self.sqrt_beta(k + 1));
            for i in 0..n {
                next[i] = (z[i] * cur[i] - bk * prev[i]) * inv;
            }
        }
    }

    /// The recurrence coefficients up to `degree`, precomputed for fast repeated evaluation.
    pub fn recurrence(self, degree: usize) -> Recurrence {
        let sqrt_beta: Vec<f64> = (0..=degree + 1)
            .map(|n| if n == 0 { 0.0 } else { self.sqrt_beta(n) })
            .collect();
        Recurrence {
            inv_sqrt_beta: sqrt_beta
                .iter()
                .map(|&b| if b > 0.0 { 1.0 / b } else { 0.0 })
                .collect(),
            sqrt_beta,
        }
    }

    /// Gauss quadrature with `n` nodes for this family's probability measure (Golub–Welsch: the
    /// nodes are the eigenvalues of the Jacobi matrix, the weights the squared first components of
    /// its unit eigenvectors). Exact for polynomials of degree ≤ 2n − 1. Weights sum to 1.
    pub fn gauss(self, n: usize) -> (Vec<f64>, Vec<f64>) {
        assert!(n >= 1, "Gauss quadrature needs at least one node");
        let mut j = DMatrix::<f64>::zeros(n, n);
        for k in 1..n {
            let b = self.sqrt_beta(k);
            j[(k, k - 1)] = b;
            j[(k - 1, k)] = b;
        }
        let eig = SymmetricEigen::new(j);
        let mut pairs: Vec<(f64, f64)> = (0..n)
            .map(|i| (eig.eigenvalues[i], eig.eigenvectors[(0, i)].powi(2)))
            .collect();
        pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
        pairs.into_iter().unzip()
    }
}

/// Precomputed √β_n and 1/√β_n of a family (see [`Family::recurrence`]).
#[derive(Debug, Clone)]
pub struct Recurrence {
    sqrt_beta: Vec<f64>,
    inv_sqrt_beta: Vec<f64>,
}

impl Recurrence {
    /// Highest degree this recurrence can evaluate.
    pub fn degree(&self) -> usize {
        self.sqrt_beta.len() - 2
    }

    /// Values ψ_0(z) … ψ_{out.len()−1}(z) written into `out` (out.len() − 1 ≤ degree).
    pub fn eval_into(&self, z: f64, out: &mut [f64]) {
        out[0] = 1.0;
        let mut prev = 0.0;
        for n in 1..out.len() {
            let next = (z * out[n - 1] - self.sqrt_beta[n - 1] * prev) * self.inv_sqrt_beta[n];
            prev = out[n - 1];
            out[n] = next;
        }
    }

    /// Σ_k a_k ψ_k(z) for k < a.len() (a.len() − 1 ≤ degree), without storing the ψ_k.
    pub fn series(&self, a: &[f64], z: f64) -> f64 {
        let (mut prev, mut cur) = (0.0, 1.0);
        let mut sum = a[0];
        for (n, &an) in a.iter().enumerate().skip(1) {
            let next = (z * cur - self.sqrt_beta[n - 1] * prev) * self.inv_sqrt_beta[n];
            sum += an * next;
            (prev, cur) = (cur, next);
        }
        sum
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn low_degrees_match_closed_forms() {
        let z = 0.37_f64;
        let l = Family::Legendre.eval(z, 3);
        assert!((l[1] - 3f64.sqrt() * z).abs() < 1e-14);
        assert!((l[2] - 5f64.sqrt() * 0.5 * (3.0 * z * z - 1.0)).abs() < 1e-14);
        assert!((l[3] - 7f64.sqrt() * 0.5 * (5.0 * z.powi(3) - 3.0 * z)).abs() < 1e-14);
        let h = Family::Hermite.eval(z, 3);
        assert!((h[2] - (z * z - 1.0) / 2f64.sqrt()).abs() < 1e-14);
        assert!((h[3] - (z.powi(3) - 3.0 * z) / 6f64.sqrt()).abs() < 1e-14);
    }

    #[test]
    fn series_equals_sum_of_values() {
        let a = [0.3, -1.2, 0.7, 2.0, -0.4];
        for fam in [Family::Legendre, Family::Hermite] {
            let rec = fam.recurrence(6);
            for z in [-0.8, 0.2, 1.7] {
                let v = fam.eval(z, 4);
                let direct: f64 = a.iter().zip(&v).map(|(x, y)| x * y).sum();
                assert!((rec.series(&a, z) - direct).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn table_equals_pointwise() {
        let z = [-0.9, 0.1, 2.5];
        for fam in [Family::Legendre, Family::Hermite] {
            let t = fam.eval_table(&z, 5);
            for (i, &zi) in z.iter().enumerate() {
                let v = fam.eval(zi, 5);
                for k in 0..=5 {
                    assert!((t[k * z.len() + i] - v[k]).abs() < 1e-13);
                }
            }
        }
    }
}
