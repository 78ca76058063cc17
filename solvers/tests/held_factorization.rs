//! Solves of a new tangent with the held factorization of an earlier one
//! (`SparseSymmetricSolver::solve_new_tangent`) against dense references.
mod common;

use ancf_solvers::{CorrectionPath, HeldFactorizationTolerance, LinearSolverOptions, SparseSymmetricSolver};
use common::LinearSystem;

/// The 9-point-stencil grid matrix of `common::grid` on `nx × nx` nodes with two unknowns
/// per node, minus `sigma · I`.
fn grid(nx: usize, sigma: f64) -> LinearSystem {
    common::grid(nx, nx, 2, sigma)
}
use nalgebra::{DMatrix, DVector};

/// `K` with every entry `(i, j)` scaled by `1 + epsilon · sin(i + j)`: symmetric, and
/// `epsilon` sets how far it is from `K`.
fn perturbed(sys: &LinearSystem, epsilon: f64) -> LinearSystem {
    let mut out = sys.clone();
    let p = &sys.pattern;
    for i in 0..p.n {
        for k in p.row_ptr[i]..p.row_ptr[i + 1] {
            out.values[k] *= 1.0 + epsilon * ((i + p.col_idx[k]) as f64).sin();
        }
    }
    out
}

fn dense_solve(sys: &LinearSystem) -> DVector<f64> {
    let m: DMatrix<f64> = sys.dense();
    m.lu()
        .solve(&DVector::from_column_slice(&sys.f))
        .expect("regular")
}

/// `‖S⁻¹ (x − y)‖₂ / ‖S⁻¹ y‖₂` with `S = diag(|kᵢᵢ|^{-1/2})`, the norm of the tolerance.
fn scaled_relative_error(sys: &LinearSystem, x: &[f64], y: &[f64]) -> f64 {
    let p = &sys.pattern;
    let (mut e, mut s) = (0.0, 0.0);
    for i in 0..p.n {
        let d = sys.values[p.find(i, i).expect("diagonal")].abs().sqrt();
        e += ((x[i] - y[i]) * d).powi(2);
        s += (y[i] * d).powi(2);
    }
    (e / s).sqrt()
}

const TOLERANCE: HeldFactorizationTolerance = HeldFactorizationTolerance {
    relative_error: 1e-8,
    max_contraction: 0.1,
    max_corrections: 4,
};

/// A tangent 1e-3 away from the factorized one: solved with the held factorization, to the
/// promised accuracy of the *new* tangent's solution (the chord step `P⁻¹ b` is 1e-4 off),
/// without a factorization.
#[test]
fn a_nearby_tangent_is_solved_with_the_held_factorization() {
    let k0 = grid(16, 0.0);
    let k1 = perturbed(&k0, 1e-3);
    let n = k0.pattern.n;
    let mut solver = SparseSymmetricSolver::new(&k0.pattern, LinearSolverOptions::default()).unwrap();
    solver.factorize(&k0.values).unwrap();
    let mut chord = vec![0.0; n];
    solver.solve(&k1.f, &mut chord).unwrap();
    let mut x = vec![0.0; n];
    let path = solver
        .solve_new_tangent(&k1.values, &k1.f, &mut x, Some(&TOLERANCE))
        .unwrap();
    let reference = dense_solve(&k1);
    let error = scaled_relative_error(&k1, &x, reference.as_slice());
    let chord_error = scaled_relative_error(&k1, &chord, reference.as_slice());
    println!("{path:?}: error {error:.2e}, chord step error {chord_error:.2e}");
    assert!(
        matches!(path, CorrectionPath::Reused { corrections } if corrections >= 2),
        "{path:?}"
    );
    assert!(error <= TOLERANCE.relative_error, "{error:e}");
    assert!(
        chord_error > 1e-5,
        "{chord_error:e}: the perturbation is too small to tell"
    );
    let stats = solver.stats();
    assert_eq!(stats.numeric_factorizations, 1);
    assert_eq!(stats.held_factorization_solves, 1);
    assert_eq!(stats.held_factorization_declined, 0);
    // The solver now holds the new values: a direct solve against them is checked against
    // the new matrix (its backward error), and agrees.
    let mut y = vec![0.0; n];
    solver.factorize(&k1.values).unwrap();
    solver.solve(&k1.f, &mut y).unwrap();
    assert!(scaled_relative_error(&k1, &x, &y) <= TOLERANCE.relative_error);
}

/// A tangent far from the factorized one (30 % changes) does not contract fast enough: the
/// solver factorizes it and solves directly, to the direct solve's accuracy.
#[test]
fn a_distant_tangent_is_factorized() {
    let k0 = grid(16, 0.0);
    let k1 = perturbed(&k0, 0.3);
    let n = k0.pattern.n;
    let mut solver = SparseSymmetricSolver::new(&k0.pattern, LinearSolverOptions::default()).unwrap();
    solver.factorize(&k0.values).unwrap();
    let mut x = vec![0.0; n];
    let path = solver
        .solve_new_tangent(&k1.values, &k1.f, &mut x, Some(&TOLERANCE))
        .unwrap();
    assert_eq!(path, CorrectionPath::Factorized);
    let reference = dense_solve(&k1);
    let error = scaled_relative_error(&k1, &x, reference.as_slice());
    assert!(error < 1e-12, "{error:e}");
    let stats = solver.stats();
    assert_eq!(stats.numeric_factorizations, 2);
    assert_eq!(stats.held_factorization_solves, 0);
    assert_eq!(stats.held_factorization_declined, 1);
}

/// Without a held factorization, or without a tolerance, the new tangent is factorized.
#[test]
fn nothing_held_or_no_tolerance_factorizes() {
    let k0 = grid(8, 0.0);
    let k1 = perturbed(&k0, 1e-6);
    let n = k0.pattern.n;
    let mut solver = SparseSymmetricSolver::new(&k0.pattern, LinearSolverOptions::default()).unwrap();
    let mut x = vec![0.0; n];
    let first = solver
        .solve_new_tangent(&k0.values, &k0.f, &mut x, Some(&TOLERANCE))
        .unwrap();
    let second = solver.solve_new_tangent(&k1.values, &k1.f, &mut x, None).unwrap();
    assert_eq!(
        (first, second),
        (CorrectionPath::Factorized, CorrectionPath::Factorized)
    );
    assert_eq!(solver.stats().numeric_factorizations, 2);
    let error = scaled_relative_error(&k1, &x, dense_solve(&k1).as_slice());
    assert!(error < 1e-12, "{error:e}");
}

/// An indefinite tangent near the held indefinite one: solved with it, and the held
/// negative-pivot count is the new tangent's number of negative eigenvalues (the path
/// `(1 − t) P + t K` stays regular when the refinement contracts).
#[test]
fn inertia_of_the_held_factorization_is_the_new_tangents() {
    let k0 = grid(10, 1.3);
    let k1 = perturbed(&k0, 1e-4);
    let negative = k1
        .dense()
        .symmetric_eigen()
        .eigenvalues
        .iter()
        .filter(|&&l| l < 0.0)
        .count();
    assert!(negative > 0);
    let n = k0.pattern.n;
    let mut solver = SparseSymmetricSolver::new(&k0.pattern, LinearSolverOptions::default()).unwrap();
    solver.factorize(&k0.values).unwrap();
    assert!(!solver.uses_lu());
    let mut x = vec![0.0; n];
    let path = solver
        .solve_new_tangent(&k1.values, &k1.f, &mut x, Some(&TOLERANCE))
        .unwrap();
    assert!(matches!(path, CorrectionPath::Reused { .. }), "{path:?}");
    assert_eq!(solver.negative_pivots(), Some(negative));
    let error = scaled_relative_error(&k1, &x, dense_solve(&k1).as_slice());
    assert!(error <= TOLERANCE.relative_error, "{error:e}");
}

/// Bad input: a non-finite new tangent is named, as by a factorization.
#[test]
fn a_non_finite_new_tangent_is_an_error() {
    let k0 = grid(6, 0.0);
    let mut k1 = k0.clone();
    k1.values[7] = f64::NAN;
    let mut solver = SparseSymmetricSolver::new(&k0.pattern, LinearSolverOptions::default()).unwrap();
    solver.factorize(&k0.values).unwrap();
    let mut x = vec![0.0; k0.pattern.n];
    let err = solver
        .solve_new_tangent(&k1.values, &k1.f, &mut x, Some(&TOLERANCE))
        .unwrap_err();
    assert!(err.to_string().contains("non-finite tangent entry"), "{err}");
}

/// The held factorization's correction alone (`held_correction`, the converged check of
/// `NewtonOptions::converged_check`): `P⁻¹ b` and the contraction `q` that bounds its distance
/// from `K⁻¹ b`, against dense solves. `q` is 0 for the matrix's own factorization, the
/// refinement's estimate after a solve with an earlier one; `P⁻¹ b` is then within
/// `q / (1 − q)` of the new matrix's solution (checked with a factor 2 for the estimate).
#[test]
fn held_correction_reports_its_contraction() {
    let k0 = grid(16, 0.0);
    let k1 = perturbed(&k0, 1e-3);
    let n = k0.pattern.n;
    let mut solver = SparseSymmetricSolver::new(&k0.pattern, LinearSolverOptions::default()).unwrap();
    let mut x = vec![0.0; n];
    assert!(
        solver.held_correction(&k0.f, &mut x).is_err(),
        "nothing is factorized yet"
    );
    solver.factorize(&k0.values).unwrap();
    let q = solver.held_correction(&k0.f, &mut x).unwrap();
    assert_eq!(q, Some(0.0));
    let own = dense_solve(&k0);
    assert!(scaled_relative_error(&k0, &x, own.as_slice()) < 1e-12);

    let mut refined = vec![0.0; n];
    let path = solver
        .solve_new_tangent(&k1.values, &k1.f, &mut refined, Some(&TOLERANCE))
        .unwrap();
    assert!(matches!(path, CorrectionPath::Reused { .. }), "{path:?}");
    let q = solver
        .held_correction(&k1.f, &mut x)
        .unwrap()
        .expect("the refinement estimated it");
    let reference = dense_solve(&k1);
    let chord_error = scaled_relative_error(&k1, &x, reference.as_slice());
    println!("q = {q:.2e}, P⁻¹b against K⁻¹b: {chord_error:.2e}");
    assert!(q > 0.0 && q <= TOLERANCE.max_contraction, "{q:e}");
    assert!(
        chord_error <= 2.0 * q / (1.0 - q),
        "{chord_error:e} against q = {q:e}"
    );
    // `P⁻¹ b` is the earlier matrix's solution, not the new one's.
    let mut p_solution = vec![0.0; n];
    let mut direct = SparseSymmetricSolver::new(&k0.pattern, LinearSolverOptions::default()).unwrap();
    direct.factorize(&k0.values).unwrap();
    direct.solve(&k1.f, &mut p_solution).unwrap();
    assert!(scaled_relative_error(&k1, &x, &p_solution) < 1e-12);
    assert_eq!(solver.stats().held_checks, 2);
    assert_eq!(solver.stats().numeric_factorizations, 1);
    // A non-finite right-hand side is named, not solved.
    let mut bad = k1.f.clone();
    bad[3] = f64::NAN;
    let err = solver.held_correction(&bad, &mut x).unwrap_err();
    assert!(err.to_string().contains("entry 3"), "{err}");
}
