//! The sparse symmetric linear solver against dense references.
mod common;

use ancf_core::system::SparsityPattern;
use ancf_solvers::{
    LinearMethod, LinearSolverError, LinearSolverOptions, SparseSymmetricSolver, SupernodalMode,
};
use common::{grid, LinearSystem};
use nalgebra::{DMatrix, DVector};

fn dense_solve(sys: &LinearSystem, b: &[f64]) -> DVector<f64> {
    let m: DMatrix<f64> = sys.dense();
    m.lu().solve(&DVector::from_column_slice(b)).expect("regular")
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).fold(0.0, |m, (x, y)| f64::max(m, (x - y).abs()))
}

fn opts(mode: SupernodalMode) -> LinearSolverOptions {
    LinearSolverOptions {
        supernodal: mode,
        ..Default::default()
    }
}

const MODES: [SupernodalMode; 3] = [
    SupernodalMode::Auto,
    SupernodalMode::Never,
    SupernodalMode::Always,
];

#[test]
fn spd_grid_matches_dense_and_reuses_symbolic() {
    for mode in MODES {
        spd_grid(mode);
    }
}

fn spd_grid(mode: SupernodalMode) {
    let mut sys = grid(14, 14, 2, 0.0);
    let n = sys.pattern.n;
    let mut solver = SparseSymmetricSolver::new(&sys.pattern, opts(mode)).expect("valid pattern");
    assert_eq!(solver.is_supernodal(), mode == SupernodalMode::Always);
    let mut x = vec![0.0; n];
    for round in 0..4 {
        for v in sys.values.iter_mut() {
            *v *= 1.0 + 0.1 * round as f64;
        }
        solver.factorize(&sys.values).expect("SPD");
        solver.solve(&sys.f, &mut x).expect("solve");
        let reference = dense_solve(&sys, &sys.f);
        let scale = reference.amax();
        assert!(max_diff(&x, reference.as_slice()) < 1e-10 * scale);
        assert_eq!(solver.negative_pivots(), Some(0));
        assert!(!solver.uses_lu());
    }
    let stats = solver.stats();
    assert_eq!(stats.symbolic_analyses, 1);
    assert_eq!(stats.lu_symbolic_analyses, 0);
    assert_eq!(stats.numeric_factorizations, 4);
    assert_eq!(stats.ldlt_factorizations, 4);
    assert_eq!(stats.solves, 4);
    println!("supernodal: {}, stats: {stats:?}", solver.is_supernodal());
}

#[test]
fn indefinite_grid_counts_negative_eigenvalues() {
    for mode in MODES {
        indefinite_grid(mode);
    }
}

fn indefinite_grid(mode: SupernodalMode) {
    for (nx, dofs) in [(6, 1), (16, 2)] {
        let sys = grid(nx, nx, dofs, 1.3);
        let n = sys.pattern.n;
        let eig = sys.dense().symmetric_eigen();
        let negative = eig.eigenvalues.iter().filter(|&&l| l < 0.0).count();
        let min_abs = eig.eigenvalues.iter().fold(f64::INFINITY, |m, l| m.min(l.abs()));
        assert!(
            negative > 0 && min_abs > 1e-6,
            "test matrix should be indefinite, regular"
        );
        let mut solver = SparseSymmetricSolver::new(&sys.pattern, opts(mode)).unwrap();
        solver.factorize(&sys.values).expect("regular indefinite");
        let mut x = vec![0.0; n];
        solver.solve(&sys.f, &mut x).expect("solve");
        let reference = dense_solve(&sys, &sys.f);
        assert!(max_diff(&x, reference.as_slice()) < 1e-8 * reference.amax());
        if !solver.uses_lu() {
            assert_eq!(solver.negative_pivots(), Some(negative));
        }
        println!(
            "n = {n}: {negative} negative eigenvalues, supernodal {}, lu {}, negative pivots {:?}",
            solver.is_supernodal(),
            solver.uses_lu(),
            solver.negative_pivots()
        );
    }
}

/// `[[0, 1], [1, 0]]` blocks chained weakly: LDLᵀ without pivoting meets zero pivots; the
/// solver falls back to LU, whose symbolic analysis is also reused.
#[test]
fn zero_diagonal_falls_back_to_lu() {
    let blocks = 60;
    let n = 2 * blocks;
    let mut t = Vec::new();
    for b in 0..blocks {
        t.push((2 * b, 2 * b + 1, 1.0 + 0.01 * b as f64));
        t.push((2 * b, 2 * b, 0.0));
        t.push((2 * b + 1, 2 * b + 1, 0.0));
        if b + 1 < blocks {
            t.push((2 * b + 1, 2 * b + 2, 0.1));
        }
    }
    let f: Vec<f64> = (0..n).map(|i| 1.0 + (i as f64).sin()).collect();
    let sys = LinearSystem::from_triplets(n, &t, f, vec![0.0; n]);
    let mut solver = SparseSymmetricSolver::new(&sys.pattern, LinearSolverOptions::default()).unwrap();
    let mut x = vec![0.0; n];
    for _ in 0..3 {
        solver.factorize(&sys.values).expect("regular");
        assert!(solver.uses_lu());
        solver.solve(&sys.f, &mut x).expect("solve");
        let kx = sys.matvec(&x);
        assert!(max_diff(&kx, &sys.f) < 1e-12);
    }
    let s = solver.stats();
    assert_eq!(s.symbolic_analyses, 1);
    assert_eq!(s.lu_symbolic_analyses, 1);
    assert_eq!(s.lu_factorizations, 3);
    assert_eq!(s.lu_fallbacks, 3);

    // LDLᵀ only: a clean error naming the problem.
    let opts = LinearSolverOptions {
        method: LinearMethod::Ldlt,
        ..Default::default()
    };
    let mut ldlt = SparseSymmetricSolver::new(&sys.pattern, opts).unwrap();
    let e = ldlt.factorize(&sys.values).unwrap_err();
    assert!(e.to_string().contains("singular"), "{e}");

    // LU only.
    let opts = LinearSolverOptions {
        method: LinearMethod::Lu,
        ..Default::default()
    };
    let mut lu = SparseSymmetricSolver::new(&sys.pattern, opts).unwrap();
    lu.factorize(&sys.values).unwrap();
    lu.solve(&sys.f, &mut x).unwrap();
    assert!(max_diff(&sys.matvec(&x), &sys.f) < 1e-12);
    assert_eq!(lu.stats().symbolic_analyses, 0);
}

#[test]
fn floating_chain_is_singular() {
    for mode in MODES {
        floating_chain(mode);
    }
}

fn floating_chain(mode: SupernodalMode) {
    // Free–free chain of springs: one rigid-body mode.
    let n = 300;
    let t: Vec<_> = (1..n)
        .flat_map(|i| {
            let k = 1.0 + 0.5 * (i as f64).sin();
            [(i - 1, i - 1, k), (i, i, k), (i - 1, i, -k)]
        })
        .collect();
    let mut f = vec![0.0; n];
    f[n - 1] = 1.0;
    let sys = LinearSystem::from_triplets(n, &t, f, vec![0.0; n]);
    let mut solver = SparseSymmetricSolver::new(&sys.pattern, opts(mode)).unwrap();
    let mut x = vec![0.0; n];
    let result = solver
        .factorize(&sys.values)
        .and_then(|_| solver.solve(&sys.f, &mut x));
    let e = result.unwrap_err();
    assert!(matches!(e, LinearSolverError::SingularTangent { .. }), "{e:?}");
    let msg = e.to_string();
    assert!(
        msg.contains("singular") && msg.contains("check supports"),
        "{msg}"
    );
    println!("{msg}");
}

#[test]
fn disconnected_unknown_is_singular() {
    for mode in MODES {
        disconnected_unknown(mode);
    }
}

fn disconnected_unknown(mode: SupernodalMode) {
    // Unknown 1 has no stiffness at all (a mechanism).
    let sys = LinearSystem::from_triplets(
        3,
        &[(0, 0, 2.0), (1, 1, 0.0), (2, 2, 3.0), (0, 2, -1.0)],
        vec![1.0, 1.0, 1.0],
        vec![0.0; 3],
    );
    let mut solver = SparseSymmetricSolver::new(&sys.pattern, opts(mode)).unwrap();
    let mut x = vec![0.0; 3];
    let e = solver
        .factorize(&sys.values)
        .and_then(|_| solver.solve(&sys.f, &mut x))
        .unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("singular") && msg.contains("unknown 1"), "{msg}");
    println!("{msg}");
}

#[test]
fn bad_inputs_are_errors_not_panics() {
    let bad = SparsityPattern {
        n: 2,
        row_ptr: vec![0, 1, 2],
        col_idx: vec![0, 0],
    };
    let e = SparseSymmetricSolver::new(&bad, LinearSolverOptions::default()).unwrap_err();
    assert!(matches!(e, LinearSolverError::InvalidPattern(_)), "{e}");
    let unsym = SparsityPattern {
        n: 2,
        row_ptr: vec![0, 2, 3],
        col_idx: vec![0, 1, 1],
    };
    assert!(SparseSymmetricSolver::new(&unsym, LinearSolverOptions::default()).is_err());

    let sys = grid(3, 3, 1, 0.0);
    let mut solver = SparseSymmetricSolver::new(&sys.pattern, LinearSolverOptions::default()).unwrap();
    let mut x = vec![0.0; sys.pattern.n];
    assert!(matches!(
        solver.solve(&sys.f, &mut x),
        Err(LinearSolverError::NotFactorized)
    ));
    let mut v = sys.values.clone();
    v[3] = f64::NAN;
    assert_eq!(
        non_finite_entry(&mut solver, &v),
        Some(entry_position(&sys.pattern, 3))
    );
    assert!(solver.factorize(&v[1..]).is_err());

    // Beyond the first of the chunks the check runs over in parallel: the first
    // non-finite entry is the one named.
    let big = grid(60, 60, 3, 0.0);
    assert!(big.values.len() > 1 << 16, "{} entries", big.values.len());
    let mut solver = SparseSymmetricSolver::new(&big.pattern, LinearSolverOptions::default()).unwrap();
    let mut v = big.values.clone();
    let (first, later) = (v.len() - 40_000, v.len() - 1);
    v[later] = f64::NAN;
    v[first] = f64::NEG_INFINITY;
    assert_eq!(
        non_finite_entry(&mut solver, &v),
        Some(entry_position(&big.pattern, first))
    );
    solver.factorize(&big.values).unwrap();
}

/// The `(row, col)` of the non-finite entry `factorize` reports, if it reports one.
fn non_finite_entry(solver: &mut SparseSymmetricSolver, values: &[f64]) -> Option<(usize, usize)> {
    match solver.factorize(values) {
        Err(LinearSolverError::NonFiniteMatrix { row, col }) => Some((row, col)),
        _ => None,
    }
}

/// `(row, col)` of the `k`-th stored entry of `pattern`.
fn entry_position(pattern: &SparsityPattern, k: usize) -> (usize, usize) {
    let row = pattern.row_ptr.partition_point(|&p| p <= k) - 1;
    (row, pattern.col_idx[k])
}

#[test]
fn empty_system() {
    let p = SparsityPattern {
        n: 0,
        row_ptr: vec![0],
        col_idx: vec![],
    };
    let mut solver = SparseSymmetricSolver::new(&p, LinearSolverOptions::default()).unwrap();
    solver.factorize(&[]).unwrap();
    let mut x: Vec<f64> = vec![];
    solver.solve(&[], &mut x).unwrap();
}
