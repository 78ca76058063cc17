//! The eigensolvers on spring–mass chains with closed-form spectra: a fixed–fixed chain
//! (`λ_j = (2k/m)(1 − cos(jπ/(n+1)))`), two identical chains (every eigenvalue double: the
//! Lanczos result must hold both copies, checked by the Sturm count), and a free–free chain
//! (one rigid mode, `λ_j = (2k/m)(1 − cos(jπ/n))`, `j = 0 … n−1`).
mod common;

use ancf_solvers::eigen::{eigen_pencil, EigenMethod, EigenOptions};
use common::pattern_from_entries;

/// `copies` uncoupled chains of `n` unit masses and springs `k`; `free`: no end springs.
fn chains(
    n: usize,
    copies: usize,
    k: f64,
    free: bool,
) -> (ancf_core::system::SparsityPattern, Vec<f64>, Vec<f64>) {
    let size = n * copies;
    let mut entries = Vec::new();
    for c in 0..copies {
        for i in 0..n {
            let a = c * n + i;
            entries.push((a, a));
            if i + 1 < n {
                entries.push((a, a + 1));
                entries.push((a + 1, a));
            }
        }
    }
    let pattern = pattern_from_entries(size, entries);
    let mut kv = vec![0.0; pattern.nnz()];
    let mut mv = vec![0.0; pattern.nnz()];
    for c in 0..copies {
        for i in 0..n {
            let a = c * n + i;
            let ends = usize::from(i > 0 || !free) + usize::from(i + 1 < n || !free);
            kv[pattern.find(a, a).unwrap()] = k * ends as f64;
            mv[pattern.find(a, a).unwrap()] = 1.0;
            if i + 1 < n {
                kv[pattern.find(a, a + 1).unwrap()] = -k;
                kv[pattern.find(a + 1, a).unwrap()] = -k;
            }
        }
    }
    (pattern, kv, mv)
}

fn options(modes: usize, method: EigenMethod) -> EigenOptions {
    EigenOptions {
        modes,
        method,
        ..Default::default()
    }
}

#[test]
fn fixed_chain_matches_the_closed_form_on_both_paths() {
    let (n, k) = (400, 1e6);
    let (p, kv, mv) = chains(n, 1, k, false);
    for method in [EigenMethod::Dense, EigenMethod::Sparse] {
        let s = eigen_pencil(&p, &kv, &mv, &options(12, method)).unwrap();
        assert_eq!(s.modes.len(), 12);
        for (j, m) in s.modes.iter().enumerate() {
            let exact = 2.0 * k * (1.0 - ((j + 1) as f64 * std::f64::consts::PI / (n + 1) as f64).cos());
            assert!(
                (m.omega_squared / exact - 1.0).abs() < 1e-10,
                "{method:?} mode {j}: {} vs {exact}",
                m.omega_squared
            );
            // Dense: backward stable; sparse: Ritz pairs accepted at a relative residual of
            // `tolerance` = 1e-10 in the transformed problem.
            let bound = if method == EigenMethod::Dense { 1e-12 } else { 1e-9 };
            assert!(
                !m.rigid && m.relative_residual < bound,
                "{method:?} mode {j}: {:e}",
                m.relative_residual
            );
        }
    }
}

#[test]
fn repeated_eigenvalues_are_all_found() {
    let (n, k) = (300, 1e4);
    let (p, kv, mv) = chains(n, 2, k, false);
    let s = eigen_pencil(
        &p,
        &kv,
        &mv,
        &EigenOptions {
            block_size: 1,
            ..options(10, EigenMethod::Sparse)
        },
    )
    .unwrap();
    assert!(s.sturm_verified);
    for (i, m) in s.modes.iter().enumerate() {
        let j = i / 2 + 1;
        let exact = 2.0 * k * (1.0 - (j as f64 * std::f64::consts::PI / (n + 1) as f64).cos());
        assert!(
            (m.omega_squared / exact - 1.0).abs() < 1e-9,
            "mode {i}: {} vs {exact}",
            m.omega_squared
        );
    }
}

#[test]
fn free_chain_reports_its_rigid_mode() {
    let (n, k) = (200, 1e8);
    let (p, kv, mv) = chains(n, 1, k, true);
    for method in [EigenMethod::Dense, EigenMethod::Sparse] {
        let s = eigen_pencil(&p, &kv, &mv, &options(5, method)).unwrap();
        assert!(
            s.modes[0].rigid && s.modes[0].frequency.abs() < 1e-3,
            "{method:?}: {}",
            s.modes[0].frequency
        );
        for (j, m) in s.modes.iter().enumerate().skip(1) {
            let exact = 2.0 * k * (1.0 - (j as f64 * std::f64::consts::PI / n as f64).cos());
            assert!(
                !m.rigid && (m.omega_squared / exact - 1.0).abs() < 1e-9,
                "{method:?} mode {j}"
            );
        }
    }
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let (p, kv, mut mv) = chains(10, 1, 1.0, false);
    assert!(eigen_pencil(&p, &kv, &mv, &options(0, EigenMethod::Dense))
        .unwrap_err()
        .message
        .contains("modes = 0"));
    mv[0] = 0.0;
    let e = eigen_pencil(&p, &kv, &mv, &options(3, EigenMethod::Dense)).unwrap_err();
    assert!(e.message.contains("non-positive diagonal"), "{}", e.message);
    mv[0] = f64::NAN;
    assert!(eigen_pencil(&p, &kv, &mv, &options(3, EigenMethod::Sparse)).is_err());
    let e = eigen_pencil(
        &p,
        &kv,
        &vec![1.0; p.nnz()],
        &EigenOptions {
            max_subspace: 3,
            ..options(3, EigenMethod::Sparse)
        },
    )
    .unwrap_err();
    assert!(e.message.contains("max_subspace"), "{}", e.message);
}
