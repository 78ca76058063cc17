//! The saddle-point systems of constrained dynamics, `[A Bᵀ; B 0]` with `A` positive
//! definite: `LDLᵀ` without pivoting under the fill-reducing (AMD) ordering meets a
//! multiplier's zero diagonal first and collapses; with the multipliers ordered last
//! ([`SparseSymmetricSolver::new_saddle`]) every pivot is regular (`A`'s, then the negative
//! definite Schur complement `−B A⁻¹ Bᵀ`) and the solution is exact.
use ancf_core::system::SparsityPattern;
use ancf_solvers::linear::{LinearMethod, LinearSolverOptions, SparseSymmetricSolver};

/// A tridiagonal SPD `A` (n × n) and `m` constraints each tying one unknown (`B` rows are
/// unit rows), stored with both triangles and the multipliers' zero diagonal.
fn saddle(n: usize, tied: &[usize]) -> (SparsityPattern, Vec<f64>) {
    let total = n + tied.len();
    let mut rows: Vec<Vec<(usize, f64)>> = vec![Vec::new(); total];
    for (i, row) in rows.iter_mut().enumerate().take(n) {
        row.push((i, 4.0 + i as f64 * 0.1));
        if i > 0 {
            row.push((i - 1, -1.0));
        }
        if i + 1 < n {
            row.push((i + 1, -1.0));
        }
    }
    for (e, &i) in tied.iter().enumerate() {
        rows[i].push((n + e, 2.0));
        rows[n + e].push((i, 2.0));
        rows[n + e].push((n + e, 0.0));
    }
    let (mut row_ptr, mut col_idx, mut values) = (vec![0], Vec::new(), Vec::new());
    for row in &mut rows {
        row.sort_by_key(|x| x.0);
        for &(j, v) in row.iter() {
            col_idx.push(j);
            values.push(v);
        }
        row_ptr.push(col_idx.len());
    }
    (
        SparsityPattern {
            n: total,
            row_ptr,
            col_idx,
        },
        values,
    )
}

#[test]
fn multipliers_ordered_last_make_ldlt_reliable_on_saddle_points() {
    let (n, tied) = (40, [0usize, 17, 39]);
    let (pattern, values) = saddle(n, &tied);
    let ldlt_only = LinearSolverOptions {
        method: LinearMethod::Ldlt,
        ..Default::default()
    };
    // AMD puts the degree-1 multipliers first: a zero pivot.
    let mut amd = SparseSymmetricSolver::new(&pattern, ldlt_only.clone()).unwrap();
    assert!(
        amd.factorize(&values).is_err(),
        "LDLᵀ under AMD should meet a zero pivot"
    );
    let mut ordered = SparseSymmetricSolver::new_saddle(&pattern, ldlt_only, n).unwrap();
    ordered.factorize(&values).unwrap();
    // Inertia: n positive pivots (A), m negative (the Schur complement).
    assert_eq!(ordered.negative_pivots(), Some(tied.len()));
    let b: Vec<f64> = (0..pattern.n).map(|i| (i as f64 * 0.37).sin()).collect();
    let mut x = vec![0.0; pattern.n];
    ordered.solve(&b, &mut x).unwrap();
    // Residual of the full system.
    let mut worst = 0.0f64;
    for (i, bi) in b.iter().enumerate() {
        let ax: f64 = (pattern.row_ptr[i]..pattern.row_ptr[i + 1])
            .map(|p| values[p] * x[pattern.col_idx[p]])
            .sum();
        worst = worst.max((ax - bi).abs());
    }
    assert!(worst < 1e-13, "residual {worst:e}");
    // The constraints hold: 2 x_i = b_{n+e}.
    for (e, &i) in tied.iter().enumerate() {
        assert!((2.0 * x[i] - b[n + e]).abs() < 1e-14);
    }
}
