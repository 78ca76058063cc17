//! Convergence tests invariant to units (issue 11): the same nonlinear problem written in
//! other length units takes the same iterations, reports the same relative residuals and
//! gives the same displacements in the new unit.
mod common;

use ancf_solvers::{solve_static, NewtonOptions};
use common::SpringChain;

/// A hardening chain `N(e) = k e + c e³` in length unit `s` (1 = the original, 1e3 =
/// lengths × 1e3): forces are unchanged, `k` scales by `1/s` and `c` by `1/s³`, so the
/// displacements scale by `s`.
fn chain(s: f64) -> SpringChain {
    let mut sys = SpringChain::new(150, true, 1.0, 3.0);
    sys.k.iter_mut().for_each(|k| *k /= s);
    sys.c /= s * s * s;
    sys
}

#[test]
fn nonlinear_chain_is_unit_invariant() {
    let opt = NewtonOptions {
        residual_tolerance: 1e-10,
        increment_tolerance: 1e-10,
        ..Default::default()
    };
    let a = solve_static(&chain(1.0), &opt, None).expect("converges");
    for s in [1e-3, 1e3] {
        let b = solve_static(&chain(s), &opt, None).expect("converges");
        assert_eq!(a.report.steps.len(), b.report.steps.len(), "s = {s}");
        for (x, y) in a.report.steps.iter().zip(&b.report.steps) {
            assert_eq!(x.records.len(), y.records.len(), "s = {s}");
            for (p, q) in x.records.iter().zip(&y.records) {
                // The two sequences differ by rounding only: accumulated over the
                // iterations it reaches a few 1e-7 of a relative residual near 1e-7
                // (measured 4.5e-7 at s = 1e-3), i.e. 2e-14 in absolute terms, near the
                // chain's round-off floor; 1e-5 relative plus 1e-12 absolute bounds it
                // while any change of the test's scale (a factor s or s² for a
                // non-invariant norm) fails by orders of magnitude.
                let d = (p.relative_residual - q.relative_residual).abs();
                assert!(d <= 1e-5 * p.relative_residual + 1e-12, "s = {s}: {p:?} vs {q:?}");
            }
        }
        let ca = &a.report.convergence;
        let cb = &b.report.convergence;
        assert!(ca.tolerance_met && cb.tolerance_met);
        let max = a.unknowns.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        for (x, y) in a.unknowns.iter().zip(&b.unknowns) {
            assert!((y - s * x).abs() <= 1e-12 * s * max, "s = {s}: {y} vs {}", s * x);
        }
        println!(
            "s = {s}: {} steps, relative residual {:.3e} vs {:.3e}",
            b.report.steps.len(),
            ca.relative_residual,
            cb.relative_residual
        );
    }
}
