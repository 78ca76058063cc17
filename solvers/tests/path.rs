//! Load-level paths (`solve_load_levels`) on the hardening spring chain.
mod common;

use ancf_solvers::{solve_load_levels, NewtonOptions, SolveErrorKind};
use common::SpringChain;

#[test]
fn every_level_is_the_equilibrium_at_that_load() {
    // Strongly hardening springs: each level's state matches the closed-form elongations
    // (every spring carries the end load λ F), reached from the previous level.
    let chain = SpringChain::new(6, true, 2.0, 5.0);
    let levels = [0.1, 0.35, 0.6, 1.0];
    let points = solve_load_levels(&chain, &NewtonOptions::default(), &levels).expect("path");
    assert_eq!(points.len(), levels.len());
    for (p, &l) in points.iter().zip(&levels) {
        assert_eq!(p.load_factor, l);
        let mut prev = 0.0;
        for (i, u) in p.unknowns.iter().enumerate() {
            let e = u - prev;
            let exact = chain.exact_elongation(i, l);
            assert!(
                (e - exact).abs() < 1e-8 * exact.abs(),
                "λ = {l}, spring {i}: {e} vs {exact}"
            );
            prev = *u;
        }
        assert!(p.report.converged_steps >= 1);
    }
}

#[test]
fn levels_must_increase_within_the_load() {
    let chain = SpringChain::new(3, false, 0.0, 1.0);
    for bad in [&[0.5, 0.5][..], &[0.0, 0.5], &[0.5, 1.2], &[0.7, 0.3]] {
        let e = solve_load_levels(&chain, &NewtonOptions::default(), bad).unwrap_err();
        assert!(e.points.is_empty());
        match e.error.kind {
            SolveErrorKind::InvalidInput(m) => assert!(m.contains("levels must increase"), "{m}"),
            k => panic!("{bad:?}: {k:?}"),
        }
    }
}
