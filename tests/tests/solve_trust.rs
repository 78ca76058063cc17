//! Trustworthy solves (issue 11): convergence criteria invariant to units and to a rigid
//! translation, round-off reported rather than substituted for the tolerance, adaptive
//! load stepping that grows again.

use ancf::run::solve;
use ancf::scene::SceneFile;
use ancf_solvers::WarningKind;
use ancf_tests::scenes::scene_with;

/// Solves a scene; returns the displacement of every global coordinate from the
/// reference, its derivative order (0 for `r`, 1 for `r_x`, …) and the report.
fn solve_field(file: &SceneFile) -> (Vec<(f64, u32)>, ancf::run::RunResult) {
    let built = file.build().unwrap_or_else(|e| panic!("{e}"));
    let (result, q) = solve(file, &built, 0.0, None);
    let model = &built.model;
    let q0 = model.reference_coordinates();
    let mut field = Vec::with_capacity(q.len());
    for v in model.nodal_vectors() {
        let (a, b, c) = v.functional;
        let order = (a + b + c) as u32;
        let k = model
            .vector_index(v.node, v.functional())
            .expect("vector of its node");
        for comp in 0..3 {
            field.push((q[3 * k + comp] - q0[3 * k + comp], order));
        }
    }
    (field, result)
}

/// The SI scene `name` and the same scene in millimetres (lengths × 1e3, moduli × 1e-6,
/// forces unchanged): each converges to the requested tolerance, the millimetre
/// displacements are the SI ones × 1e3 (a coordinate of derivative order `p` scales by
/// 1e3^(1 − p)), and the relative residuals agree.
fn assert_unit_invariant(name: &str, si_edits: &[(&str, &str)], mm_edits: &[(&str, &str)]) {
    let si = scene_with(name, si_edits);
    let all: Vec<(&str, &str)> = si_edits.iter().chain(mm_edits).copied().collect();
    let mm = scene_with(name, &all);
    let (u_si, r_si) = solve_field(&si);
    let (u_mm, r_mm) = solve_field(&mm);
    for (r, unit) in [(&r_si, "SI"), (&r_mm, "mm")] {
        assert!(r.converged, "{name} {unit}: {:?}", r.error);
        let c = &r.newton.convergence;
        assert!(c.tolerance_met, "{name} {unit}: {c:?}");
        assert!(
            c.relative_residual <= c.residual_tolerance,
            "{name} {unit}: {c:?}"
        );
        assert!(
            r.newton.warnings.is_empty(),
            "{name} {unit}: {:?}",
            r.newton.warnings
        );
    }
    assert_eq!(u_si.len(), u_mm.len());
    // Relative to the largest displacement of each derivative order.
    let mut worst = 0.0_f64;
    for order in 0..3 {
        let scale = 1e3_f64.powi(1 - order as i32);
        let max = u_si
            .iter()
            .filter(|(_, p)| *p == order)
            .fold(0.0_f64, |m, (d, _)| m.max(d.abs() * scale));
        if max == 0.0 {
            continue;
        }
        for ((a, p), (b, _)) in u_si.iter().zip(&u_mm) {
            if *p == order {
                worst = worst.max((b - a * scale).abs() / max);
            }
        }
    }
    let (c_si, c_mm) = (&r_si.newton.convergence, &r_mm.newton.convergence);
    println!(
        "{name}: mm vs SI × 1e3: max relative difference {worst:.2e}; relative residual SI {:.3e}, \
         mm {:.3e} (tolerance {:.0e}); iterations SI {}, mm {}",
        c_si.relative_residual,
        c_mm.relative_residual,
        c_si.residual_tolerance,
        r_si.newton_iterations,
        r_mm.newton_iterations
    );
    assert!(worst <= 1e-8, "{name}: mm differs from SI × 1e3 by {worst:e}");
    // The same iterations: the tests see the same (weighted, relative) numbers.
    assert_eq!(r_si.newton_iterations, r_mm.newton_iterations, "{name}");
    // The converged check with the held factorization (the default) passes at the state the
    // check with a new tangent passes at, in either unit system: the same displacements, bit
    // for bit, and the same iterations. With the scenes' increment tolerance (1e-9) their
    // last correction (6e-10 on B1) is the one that meets it, so no check is tried; at 1e-11
    // the state after it is checked (at 1e-12 B1's correction is at round-off, 1.1e-12).
    for (edits, unit) in [(si_edits, "SI"), (&all[..], "mm")] {
        let tight = ("increment_tolerance = 1e-9", "increment_tolerance = 1e-11");
        let held: Vec<(&str, &str)> = edits.iter().copied().chain([tight]).collect();
        let tangent: Vec<(&str, &str)> = held
            .iter()
            .copied()
            .chain([(
                "[analysis.newton]\n",
                "[analysis.newton]\nconverged_check = \"tangent\"\n",
            )])
            .collect();
        let (u_held, r_held) = solve_field(&scene_with(name, &held));
        let (u_tangent, r_tangent) = solve_field(&scene_with(name, &tangent));
        for r in [&r_held, &r_tangent] {
            assert!(r.converged, "{name} {unit}: {:?}", r.error);
        }
        let checks = |r: &ancf::run::RunResult| {
            r.newton
                .steps
                .iter()
                .flat_map(|s| &s.records)
                .filter(|it| it.held_check)
                .count()
        };
        println!(
            "{name} {unit}: {} converged checks with the held factorization, {} with a new tangent",
            checks(&r_held),
            checks(&r_tangent)
        );
        assert_eq!(
            checks(&r_held),
            r_held.load_steps,
            "{name} {unit}: one per load step"
        );
        assert_eq!(checks(&r_tangent), 0);
        assert_eq!(
            r_tangent.newton_iterations, r_held.newton_iterations,
            "{name} {unit}"
        );
        assert!(u_tangent == u_held, "{name} {unit}: the returned states differ");
    }
}

/// Done-when 1 of issue 11, B1: the simply supported plate in millimetres.
#[test]
fn b1_in_millimetres_gives_si_displacements_times_1e3() {
    assert_unit_invariant(
        "ss-plate.toml",
        &[("nx = 16", "nx = 8"), ("ny = 16", "ny = 8")],
        &[
            ("lx = 1.0", "lx = 1000.0"),
            ("ly = 1.0", "ly = 1000.0"),
            ("thickness = 0.01", "thickness = 10.0"),
            ("young = 1.0e7", "young = 10.0"),
        ],
    );
}

/// Done-when 1 of issue 11, B5 thin, small deformation, in millimetres.
#[test]
fn b5_thin_sd_in_millimetres_gives_si_displacements_times_1e3() {
    assert_unit_invariant(
        "b5-thin-sd.toml",
        &[],
        &[
            ("lx = 1.0", "lx = 1000.0"),
            ("ly = 1.0", "ly = 1000.0"),
            ("thickness = 0.01", "thickness = 10.0"),
            ("young = 2.1e11", "young = 2.1e5"),
        ],
    );
}

/// A tolerance below the attainable round-off floor is not silently replaced: the solve
/// ends with a round-off warning giving both numbers, and under `round_off = "error"`
/// fails with them.
#[test]
fn tolerance_below_round_off_floor_is_reported() {
    let edits = [
        ("nx = 16", "nx = 8"),
        ("ny = 16", "ny = 8"),
        ("residual_tolerance = 1e-6", "residual_tolerance = 1e-15"),
    ];
    let (_, r) = solve_field(&scene_with("ss-plate.toml", &edits));
    assert!(r.converged, "{:?}", r.error);
    let c = &r.newton.convergence;
    assert!(!c.tolerance_met, "{c:?}");
    assert!(c.round_off_limited_steps >= 1, "{c:?}");
    // The reached residual is above the tolerance and at the estimated floor's level.
    assert!(c.relative_residual > 1e-15 && c.relative_residual <= 10.0 * c.relative_round_off_floor);
    let w: Vec<_> = r
        .newton
        .warnings
        .iter()
        .filter(|w| w.kind == WarningKind::RoundOffFloor)
        .collect();
    assert_eq!(w.len(), 1, "{:?}", r.newton.warnings);
    assert!(
        w[0].message.contains("residual_tolerance = 1.0e-15"),
        "{}",
        w[0].message
    );
    assert!(
        w[0].message.contains("set residual_tolerance ≥"),
        "{}",
        w[0].message
    );
    println!("{}", w[0].message);

    let mut strict = edits.to_vec();
    strict.push((
        "residual_tolerance = 1e-15",
        "residual_tolerance = 1e-15\nround_off = \"error\"",
    ));
    let (_, r) = solve_field(&scene_with("ss-plate.toml", &strict));
    assert!(!r.converged);
    let e = r.error.expect("an error");
    assert!(e.contains("round-off limits the relative residual"), "{e}");
}

/// Done-when 8 of issue 11: the B5 thin cantilever with h = 1e-4 and F = 1 N (a membrane
/// hanging from its clamp, corner deflection ≈ 0.9 L) converges in at most 40 load steps
/// with the default stepping (before: 356 steps, 1,907 iterations), to the same state as
/// a run with smaller steps (a lower iteration target).
#[test]
fn thin_cantilever_converges_in_at_most_40_load_steps() {
    let edits = [
        ("thickness = 0.01", "thickness = 1e-4"),
        ("force = [0.0, 0.0, -100.0]", "force = [0.0, 0.0, -1.0]"),
    ];
    let (_, r) = solve_field(&scene_with("b5-thin-sd.toml", &edits));
    assert!(r.converged, "{:?}", r.error);
    println!(
        "default stepping: {} converged load steps, {} attempts, {} cuts, {} iterations",
        r.load_steps,
        r.newton.steps.len(),
        r.newton.cutbacks,
        r.newton_iterations
    );
    assert!(r.load_steps <= 40, "{} load steps", r.load_steps);
    let mut small = edits.to_vec();
    small.push((
        "increment_tolerance = 1e-9",
        "increment_tolerance = 1e-9\n\n[analysis.newton.stepping]\ntarget_iterations = 12",
    ));
    let (_, s) = solve_field(&scene_with("b5-thin-sd.toml", &small));
    assert!(s.converged, "{:?}", s.error);
    println!("target 12: {} converged load steps", s.load_steps);
    assert!(s.load_steps > r.load_steps);
    let (a, b) = (&r.points["ne"].displacement, &s.points["ne"].displacement);
    let norm = b.iter().map(|x| x * x).sum::<f64>().sqrt();
    let diff = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt();
    // Both are converged equilibria of the same (stable, monotonically loaded) path.
    assert!(diff <= 1e-8 * norm, "corner displacement {a:?} vs {b:?}");
}

/// Newton economy: with dead loads only (the end-shear strip, five load steps) the
/// tangent does not depend on the load factor, and every step after the first starts from
/// the factorization of the previous converged state; a configuration-dependent load (the
/// rolled-up strip's end moment acts through the current slopes) puts `λ` into the tangent,
/// and nothing is reused.
#[test]
fn dead_load_steps_reuse_the_converged_factorization() {
    use ancf_core::system::StaticSystem;
    // The converged check with a new tangent, whose factorization the next step reuses.
    let tangent_check = (
        "[analysis.newton]\n",
        "[analysis.newton]\nconverged_check = \"tangent\"\n",
    );
    let dead = scene_with("strip-end-shear.toml", &[tangent_check]);
    let built = dead.build().unwrap_or_else(|e| panic!("{e}"));
    assert!(!built.model.tangent_depends_on_load_factor());
    let (_, r) = solve_field(&dead);
    assert!(r.converged, "{:?}", r.error);
    let n = &r.newton;
    assert_eq!(n.cutbacks, 0);
    assert!(r.load_steps > 1);
    assert_eq!(n.reused_factorizations, r.load_steps - 1);
    // One linear solve per Newton correction and per step's converged check.
    assert_eq!(n.linear.solves, r.newton_iterations + r.load_steps);
    // Every solve but those of the converged checks of the steps before the last (whose
    // factorizations the next steps' first corrections reuse) is a factorization, or a
    // refinement with the previous iteration's held factorization (`factorization_reuse`,
    // near convergence). A step's first correction is such a refinement when its converged
    // check was one.
    let refined_first = n
        .steps
        .iter()
        .filter(|s| s.records.first().is_some_and(|it| it.held_factorization))
        .count();
    assert_eq!(
        n.linear.numeric_factorizations + n.linear.held_factorization_solves - refined_first,
        r.newton_iterations + 1
    );
    assert!(n.linear.held_factorization_solves > refined_first);
    // The default check with the held factorization assembles no tangent at the converged
    // state, so there is nothing to reuse: each later step's first correction refines with
    // the held factorization instead, and ends within the increment tolerance (1e-10 of
    // the displacement) of the same states (here on the same states: the check with a new
    // tangent had refined with the same held factorization, and its next step reused that).
    let (u_tangent, _) = solve_field(&dead);
    let (u_held, r) = solve_field(&scene_with("strip-end-shear.toml", &[]));
    assert!(r.converged, "{:?}", r.error);
    let n = &r.newton;
    assert_eq!(n.reused_factorizations, 0);
    let checks = n
        .steps
        .iter()
        .filter(|s| s.records.last().is_some_and(|it| it.held_check))
        .count();
    let refined_first = n
        .steps
        .iter()
        .skip(1)
        .filter(|s| s.records.first().is_some_and(|it| it.held_factorization))
        .count();
    println!(
        "{} steps: {checks} end with the check with the held factorization, {refined_first} start \
         with a refined correction",
        r.load_steps
    );
    assert_eq!(checks, r.load_steps);
    assert_eq!(refined_first, r.load_steps - 1);
    let scale = u_tangent.iter().fold(0.0_f64, |m, (d, _)| m.max(d.abs()));
    let worst = u_tangent
        .iter()
        .zip(&u_held)
        .fold(0.0_f64, |m, ((a, _), (b, _))| m.max((a - b).abs()));
    println!(
        "largest difference {:.2e} of the largest displacement",
        worst / scale
    );
    assert!(worst <= 1e-9 * scale, "{worst:e} against {scale:e}");
    let moment = scene_with("strip-end-moment.toml", &[("nx = 16", "nx = 4")]);
    let built = moment.build().unwrap_or_else(|e| panic!("{e}"));
    assert!(built.model.tangent_depends_on_load_factor());
    let (_, r) = solve_field(&moment);
    assert!(r.converged, "{:?}", r.error);
    assert_eq!(r.newton.reused_factorizations, 0);
    assert!(r.load_steps > 1);
}
