//! Arc-length continuation through the snap-through of the shallow von Mises truss, whose
//! equilibrium path is known in closed form (see [`VonMisesTruss`]):
//! `λ P = EA (h² − y²) y / l₀³` on the symmetric path `x = 0`, with a maximum
//! `P_lim = 2 EA h³ / (3√3 l₀³)` at `y = h/√3` and a minimum `−P_lim` at `y = −h/√3`.
mod common;

use ancf_solvers::{solve_arc_length, ArcLengthOptions, EquilibriumPath, SolveErrorKind, StopReason};
use common::{LinearSystem, VonMisesTruss};

/// Supports at `x = ±1`, apex at height 0.3 (shallow), `EA = 1e4`, and the reference
/// load twice the limit load: the path must snap through to reach `λ = 1`.
fn truss() -> VonMisesTruss {
    let mut t = VonMisesTruss::new(1.0, 0.3, 1.0e4, 1.0);
    t.p = 2.0 * t.limit_load();
    t
}

fn trace(t: &VonMisesTruss, psi: f64) -> EquilibriumPath {
    let options = ArcLengthOptions {
        psi,
        ..ArcLengthOptions::default()
    };
    solve_arc_length(t, &options).unwrap_or_else(|e| panic!("{e}"))
}

/// The checks shared by the spherical and cylindrical variants.
fn check_path(t: &VonMisesTruss, path: &EquilibriumPath) {
    let lam_lim = t.limit_load() / t.p; // 0.5
    let y_lim = t.h / 3f64.sqrt();
    assert_eq!(path.stop, Some(StopReason::TargetLoadFactor));
    let last = path.points.last().unwrap();
    assert_eq!(last.load_factor, 1.0);
    // Every converged point lies on the closed-form path. The residual test
    // ‖W r‖ ≤ 1e-8 |λ| ‖W F_ext‖ bounds |r_y| = P |λ − λ(y)| by 1e-8 |λ| P.
    for (i, p) in path.points.iter().enumerate() {
        let (x, y) = (p.unknowns[0], p.unknowns[1]);
        let exact = t.load_at(y) / t.p;
        assert!(
            (p.load_factor - exact).abs() <= 1e-8 * p.load_factor.abs(),
            "point {i}: λ = {}, closed form λ(y = {y}) = {exact}",
            p.load_factor
        );
        assert!(x.abs() <= 1e-12, "point {i}: x = {x} left the symmetric path");
    }
    // The apex moves down monotonically: through the limit point, along the unstable
    // branch and onto the inverted stable branch (no turning back at the maximum).
    for w in path.points.windows(2) {
        assert!(
            w[1].unknowns[1] < w[0].unknowns[1],
            "the path turned back at y = {}",
            w[0].unknowns[1]
        );
    }
    assert!(
        last.unknowns[1] < -t.h,
        "final apex height {} is not inverted",
        last.unknowns[1]
    );
    // λ passes a maximum and a minimum: increments change sign twice.
    // (The path ends at λ = 1 > λ_lim on the inverted branch: the peak is sought where
    // the apex is still above the supports.)
    let upper = path.points.iter().filter(|p| p.unknowns[1] >= 0.0);
    let peak = upper.map(|p| p.load_factor).fold(f64::MIN, f64::max);
    let valley = path.points.iter().map(|p| p.load_factor).fold(f64::MAX, f64::min);
    assert!(
        peak > 0.9 * lam_lim && peak <= lam_lim * (1.0 + 1e-8),
        "peak {peak}"
    );
    assert!(valley < -0.9 * lam_lim, "valley {valley}");
    let limits = path.limit_points();
    assert_eq!(limits.len(), 2, "{limits:?}");
    assert!(limits[0].maximum && !limits[1].maximum);
    let err_max = (limits[0].load_factor - lam_lim).abs() / lam_lim;
    let err_min = (limits[1].load_factor + lam_lim).abs() / lam_lim;
    println!(
        "points {}, attempts {}, cutbacks {}, iterations {}; limit load error {err_max:.2e} (max), {err_min:.2e} (min)",
        path.points.len(),
        path.attempts,
        path.cutbacks,
        path.total_iterations
    );
    assert!(err_max <= 1e-3 && err_min <= 1e-3, "{err_max:e} {err_min:e}");
    // Stability: the tangent has one negative eigenvalue exactly between the limit points.
    for p in &path.points {
        let y = p.unknowns[1];
        let expected = usize::from(y.abs() < y_lim);
        if (y.abs() - y_lim).abs() > 1e-6 {
            assert_eq!(p.negative_pivots, Some(expected), "at y = {y}");
        }
    }
}

#[test]
fn spherical_arc_length_snaps_through_the_von_mises_truss() {
    let t = truss();
    let path = trace(&t, 1.0);
    check_path(&t, &path);
    // One symbolic analysis; corrections converge quadratically (few per point).
    assert_eq!(path.linear.symbolic_analyses, 1);
    let max_it = path.points.iter().map(|p| p.iterations).max().unwrap();
    assert!(max_it <= 8, "{max_it} corrections at some point");
}

#[test]
fn cylindrical_arc_length_snaps_through_the_von_mises_truss() {
    let t = truss();
    check_path(&t, &trace(&t, 0.0));
}

#[test]
fn small_steps_give_a_closer_limit_load() {
    let t = truss();
    let options = ArcLengthOptions {
        initial_load_increment: 0.01,
        max_step_ratio: 1.0,
        max_points: 2000,
        ..ArcLengthOptions::default()
    };
    let path = solve_arc_length(&t, &options).unwrap();
    check_path(&t, &path);
    let lam_lim = t.limit_load() / t.p;
    let err = (path.limit_points()[0].load_factor - lam_lim).abs() / lam_lim;
    assert!(err <= 1e-6, "{err:e}");
}

#[test]
fn stops_at_max_points_and_records_selected_unknowns() {
    let t = truss();
    let options = ArcLengthOptions {
        max_points: 3,
        recorded_unknowns: Some(vec![1]),
        ..ArcLengthOptions::default()
    };
    let path = solve_arc_length(&t, &options).unwrap();
    assert_eq!(path.stop, Some(StopReason::MaxPoints));
    assert_eq!(path.points.len(), 4); // the start and three steps
    assert!(path.points.iter().all(|p| p.unknowns.len() == 1));
    assert_eq!(path.unknowns.len(), 2);
    assert_eq!(path.points.last().unwrap().unknowns[0], path.unknowns[1]);
}

#[test]
fn bad_input_is_refused_with_the_cause() {
    let t = truss();
    let bad = ArcLengthOptions {
        recorded_unknowns: Some(vec![5]),
        ..ArcLengthOptions::default()
    };
    let e = solve_arc_length(&t, &bad).unwrap_err();
    assert!(
        matches!(&e.kind, SolveErrorKind::InvalidInput(m) if m.contains("recorded unknown 5")),
        "{e}"
    );
    let bad = ArcLengthOptions {
        psi: -1.0,
        ..ArcLengthOptions::default()
    };
    assert!(matches!(
        solve_arc_length(&t, &bad).unwrap_err().kind,
        SolveErrorKind::InvalidInput(_)
    ));
    // No external load: nothing to continue in.
    let unloaded = LinearSystem::from_triplets(1, &[(0, 0, 2.0)], vec![0.0], vec![0.0]);
    let e = solve_arc_length(&unloaded, &ArcLengthOptions::default()).unwrap_err();
    assert!(e.to_string().contains("external load F_ext is zero"), "{e}");
}

#[test]
fn linear_system_reaches_the_target_exactly() {
    // r = K u − λ f: the path is a straight line, the target point is K⁻¹ f.
    let sys = LinearSystem::from_triplets(
        2,
        &[(0, 0, 4.0), (0, 1, 1.0), (1, 1, 3.0)],
        vec![1.0, 2.0],
        vec![0.0, 0.0],
    );
    let path = solve_arc_length(&sys, &ArcLengthOptions::default()).unwrap();
    assert_eq!(path.stop, Some(StopReason::TargetLoadFactor));
    let (x, y) = (path.unknowns[0], path.unknowns[1]);
    // K⁻¹ f with det 11: x = (3·1 − 1·2)/11, y = (4·2 − 1·1)/11.
    assert!(
        (x - 1.0 / 11.0).abs() <= 1e-12 && (y - 7.0 / 11.0).abs() <= 1e-12,
        "{x} {y}"
    );
}

#[test]
fn a_failed_continuation_returns_the_path_so_far() {
    let t = truss();
    let mut options = ArcLengthOptions::default();
    options.newton.stepping.max_steps = 4;
    let e = solve_arc_length(&t, &options).unwrap_err();
    assert!(matches!(e.kind, SolveErrorKind::MaxSteps { steps: 4 }), "{e}");
    assert_eq!(e.path.points.len(), 5, "the start and four converged steps");
    assert_eq!(e.path.stop, None);
    assert_eq!(e.path.unknowns[1], e.path.points[4].unknowns[1]);
    // Too few corrections allowed: every attempt fails, Δs is cut to its minimum.
    let mut options = ArcLengthOptions::default();
    options.newton.max_iterations = 1;
    options.newton.residual_tolerance = 1e-14;
    options.min_step_ratio = 1e-2;
    let e = solve_arc_length(&t, &options).unwrap_err();
    assert!(matches!(e.kind, SolveErrorKind::StepBelowMinimum { .. }), "{e}");
    assert!(e.to_string().contains("last load factor"), "{e}");
}
