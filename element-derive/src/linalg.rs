//! Exact rational linear algebra: the dual matrix and its inverse.

use crate::parse::{Functional, Monomial};
use num_bigint::BigInt;
use num_rational::BigRational;
use num_traits::{One, Zero};

/// A dense row-major matrix of exact rationals.
pub type Matrix = Vec<Vec<BigRational>>;

/// Apply the functional `∂^{a+b+c}/∂ξ^a∂η^b∂ζ^c |_point` to the monomial `ξ^p η^q ζ^r`.
pub fn apply(f: &Functional, m: &Monomial, point: &[BigRational; 3]) -> BigRational {
    let mut value = BigRational::one();
    for axis in 0..3 {
        let (d, p) = (f[axis], m[axis]);
        if d > p {
            return BigRational::zero();
        }
        // ∂^d ξ^p = p!/(p-d)! ξ^(p-d)
        let falling: BigInt = (p - d + 1..=p).map(BigInt::from).product();
        value *= BigRational::from_integer(falling);
        for _ in 0..p - d {
            value *= &point[axis];
        }
    }
    value
}

/// The dual matrix `D[j][m] = functional_j(monomial_m)`, with the functionals ordered
/// node-major: all `functionals` at node 0, then node 1, and so on.
pub fn dual_matrix(monomials: &[Monomial], nodes: &[[BigRational; 3]], functionals: &[Functional]) -> Matrix {
    nodes
        .iter()
        .flat_map(|node| functionals.iter().map(move |f| (node, f)))
        .map(|(node, f)| monomials.iter().map(|m| apply(f, m, node)).collect())
        .collect()
}

/// Why a square matrix has no inverse.
#[derive(Debug, PartialEq)]
pub struct Singular {
    /// The rank of the matrix.
    pub rank: usize,
    /// A nonzero vector `v` with `A v = 0`.
    pub null_vector: Vec<BigRational>,
}

/// Invert a square matrix by Gauss–Jordan elimination in exact arithmetic.
pub fn invert(a: &Matrix) -> Result<Matrix, Singular> {
    let n = a.len();
    // Augmented [A | I], reduced to reduced row echelon form.
    let mut m: Matrix = a
        .iter()
        .enumerate()
        .map(|(i, row)| {
            let mut row = row.clone();
            row.extend((0..n).map(|j| BigRational::from_integer((i == j).into())));
            row
        })
        .collect();
    let mut pivots = Vec::new(); // (row, column)
    let mut free = Vec::new();
    for col in 0..n {
        let r = pivots.len();
        let Some(p) = (r..n).find(|&i| !m[i][col].is_zero()) else {
            free.push(col);
            continue;
        };
        m.swap(r, p);
        let inv = m[r][col].recip();
        for x in m[r].iter_mut() {
            *x *= &inv;
        }
        let pivot_row = m[r].clone();
        for (i, row) in m.iter_mut().enumerate() {
            if i == r || row[col].is_zero() {
                continue;
            }
            let factor = row[col].clone();
            for (x, p) in row.iter_mut().zip(&pivot_row) {
                *x -= &factor * p;
            }
        }
        pivots.push((r, col));
    }
    if let Some(&f) = free.first() {
        // In RREF, row r reads x_{pivot(r)} + Σ_free m[r][free] x_free = 0.
        let mut null_vector = vec![BigRational::zero(); n];
        null_vector[f] = BigRational::one();
        for &(r, c) in &pivots {
            null_vector[c] = -m[r][f].clone();
        }
        return Err(Singular {
            rank: pivots.len(),
            null_vector,
        });
    }
    Ok(m.into_iter().map(|row| row[n..].to_vec()).collect())
}

/// Transpose a matrix.
pub fn transpose(a: &Matrix) -> Matrix {
    let cols = a.first().map_or(0, Vec::len);
    (0..cols)
        .map(|j| a.iter().map(|row| row[j].clone()).collect())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn q(n: i64, d: i64) -> BigRational {
        BigRational::new(n.into(), d.into())
    }

    fn node(x: i64) -> [BigRational; 3] {
        [q(x, 1), q(0, 1), q(0, 1)]
    }

    #[test]
    fn derivative_of_monomial() {
        // ∂²/∂ξ∂η (ξ³ η² ζ) at (1/2, -1, 2) = 3ξ² · 2η · ζ = 3/4 · (-2) · 2 = -3
        let p = [q(1, 2), q(-1, 1), q(2, 1)];
        assert_eq!(apply(&[1, 1, 0], &[3, 2, 1], &p), q(-3, 1));
        assert_eq!(apply(&[0, 0, 2], &[3, 2, 1], &p), q(0, 1));
        assert_eq!(apply(&[0, 0, 0], &[0, 0, 0], &p), q(1, 1));
    }

    #[test]
    fn cubic_hermite_on_reference_interval() {
        let monomials = [[0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 0, 0]];
        let d = dual_matrix(&monomials, &[node(-1), node(1)], &[[0, 0, 0], [1, 0, 0]]);
        let c = transpose(&invert(&d).unwrap());
        // N1 = (2 - 3ξ + ξ³)/4, N2 = (1 - ξ - ξ² + ξ³)/4,
        // N3 = (2 + 3ξ - ξ³)/4, N4 = (-1 - ξ + ξ² + ξ³)/4.
        let expected = [[2, -3, 0, 1], [1, -1, -1, 1], [2, 3, 0, -1], [-1, -1, 1, 1]];
        for (row, exp) in c.iter().zip(expected) {
            let exp: Vec<_> = exp.iter().map(|&n| q(n, 4)).collect();
            assert_eq!(row, &exp);
        }
        // C · Dᵀ = I
        for (i, ci) in c.iter().enumerate() {
            for (j, dj) in d.iter().enumerate() {
                let s: BigRational = ci.iter().zip(dj).map(|(a, b)| a * b).sum();
                assert_eq!(s, q((i == j).into(), 1));
            }
        }
    }

    #[test]
    fn singular_matrix_reports_rank_and_null_vector() {
        // Only slopes at both ends of a linear space: the constant is invisible.
        let monomials = [[0, 0, 0], [1, 0, 0]];
        let d = dual_matrix(&monomials, &[node(-1), node(1)], &[[1, 0, 0]]);
        let err = invert(&d).unwrap_err();
        assert_eq!(err.rank, 1);
        assert_eq!(err.null_vector, vec![q(1, 1), q(0, 1)]);
    }

    #[test]
    fn inverse_with_row_swaps() {
        let a = vec![vec![q(0, 1), q(2, 1)], vec![q(3, 1), q(1, 1)]];
        let inv = invert(&a).unwrap();
        assert_eq!(inv, vec![vec![q(-1, 6), q(1, 3)], vec![q(1, 2), q(0, 1)]]);
    }
}
