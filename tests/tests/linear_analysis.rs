//! Linear static analysis (`ancf_solvers::solve_linear`): it is the first Newton iterate
//! from the reference with the whole load, and the limit of the nonlinear solution as the
//! load goes to zero.

use ancf_core::system::{AssemblyTimings, SparsityPattern, StaticSystem, SystemError};
use ancf_solvers::{
    solve_linear, solve_static, ConvergenceCriterion, LinearSolverOptions, NewtonOptions, WarningKind,
};
use ancf_tests::scenes::scene_with;

/// A system whose load is scaled by `s`: `r_s(u, λ) = r(u, s λ)` (the scenes have no dead
/// loads, so this scales every load).
struct ScaledLoad<'a> {
    system: &'a dyn StaticSystem,
    s: f64,
}

impl StaticSystem for ScaledLoad<'_> {
    fn n_unknowns(&self) -> usize {
        self.system.n_unknowns()
    }
    fn pattern(&self) -> &SparsityPattern {
        self.system.pattern()
    }
    fn initial_unknowns(&self) -> Vec<f64> {
        self.system.initial_unknowns()
    }
    fn residual(&self, u: &[f64], lambda: f64, r: &mut [f64]) -> Result<(), SystemError> {
        self.system.residual(u, self.s * lambda, r)
    }
    fn residual_and_tangent(
        &self,
        u: &[f64],
        lambda: f64,
        r: &mut [f64],
        k: &mut [f64],
    ) -> Result<AssemblyTimings, SystemError> {
        self.system.residual_and_tangent(u, self.s * lambda, r, k)
    }
    fn energy(&self, u: &[f64]) -> Result<f64, SystemError> {
        self.system.energy(u)
    }
    fn load_norm(&self) -> f64 {
        self.s * self.system.load_norm()
    }
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).fold(0.0, |m, (x, y)| m.max((x - y).abs()))
}

/// `‖u − u_ref‖∞`.
fn displacement(u: &[f64], u_ref: &[f64]) -> f64 {
    max_abs_diff(u, u_ref)
}

/// B5 thin cantilever (thesis Section 19.1) on a 4 × 4 mesh of 8-node RI shells.
fn b5_thin() -> ancf::scene::BuiltScene {
    scene_with("b5-thin-sd.toml", &[("nx = 8", "nx = 4"), ("ny = 8", "ny = 4")])
        .build()
        .unwrap_or_else(|e| panic!("{e}"))
}

/// Newton stopped after its first correction returns `u_ref − K⁻¹ r(u_ref, 1)` computed by
/// the same factorization; the linear analysis must give it to round-off (1e-12 of the
/// displacement: both are one sparse solve of the same matrix and right-hand side). The
/// stop: the increment test alone with tolerance 1e-2 (the reference state has no
/// displacement, so it fails there; the correction computed at the first iterate is
/// 1.7e-3 of its displacement, so it passes there, and a converged iterate is returned
/// without that correction), no line search, the whole load in one step. (The residual
/// test cannot stop there: the first iterate's membrane residual is 69 times the load.)
#[test]
fn linear_analysis_is_the_first_newton_iterate() {
    let built = b5_thin();
    let model = &built.model;
    let lin = solve_linear(model, &LinearSolverOptions::default()).unwrap();
    let mut o = NewtonOptions {
        convergence: ConvergenceCriterion::Increment,
        increment_tolerance: 1e-2,
        ..NewtonOptions::default()
    };
    o.line_search.enabled = false;
    o.stepping.initial_steps = 1;
    o.stepping.adaptive = false;
    let newton = solve_static(model, &o, None).unwrap();
    assert_eq!(newton.report.total_iterations, 1, "{:?}", newton.report.steps);
    let u_ref = model.initial_unknowns();
    let d = displacement(&lin.unknowns, &u_ref);
    let diff = max_abs_diff(&lin.unknowns, &newton.unknowns);
    eprintln!(
        "linear vs first Newton iterate: {:.2e} of the displacement",
        diff / d
    );
    assert!(
        diff <= 1e-12 * d,
        "linear vs first Newton iterate: {diff:e} of {d:e}"
    );
    // The linear solve itself is accurate, and the reference tangent is positive definite.
    assert!(lin.report.linear_residual < 1e-10, "{:?}", lin.report);
    assert_eq!(lin.report.negative_pivots, Some(0));
    assert!(lin.report.warnings.is_empty(), "{:?}", lin.report.warnings);
    // At F = 100 N the cantilever is mildly nonlinear: the linear state is not in
    // equilibrium, and the report says by how much.
    assert!(lin.report.relative_nonlinear_residual > 1e-8);
}

/// The nonlinear solution approaches the linear one as the load goes to zero, with an
/// error proportional to the load (the first neglected term of the load expansion is
/// quadratic): at s = 1e-2 and 1e-1 of the B5 load the relative difference is below
/// 1e-3 and the two differences scale by 10 within a factor of 2.
#[test]
fn nonlinear_solution_tends_to_the_linear_one_at_small_loads() {
    let built = b5_thin();
    let model = &built.model;
    let u_ref = model.initial_unknowns();
    let lin = solve_linear(model, &LinearSolverOptions::default()).unwrap();
    let o = NewtonOptions {
        residual_tolerance: 1e-12,
        increment_tolerance: 1e-12,
        ..NewtonOptions::default()
    };
    let mut errors = Vec::new();
    for s in [1e-2, 1e-1] {
        let scaled = ScaledLoad { system: model, s };
        let nl = solve_static(&scaled, &o, None).unwrap();
        assert!(
            nl.report
                .warnings
                .iter()
                .all(|w| w.kind != WarningKind::UnstableEquilibrium),
            "{:?}",
            nl.report.warnings
        );
        let u_lin: Vec<f64> = u_ref
            .iter()
            .zip(&lin.unknowns)
            .map(|(r, u)| r + s * (u - r))
            .collect();
        let e = max_abs_diff(&nl.unknowns, &u_lin) / displacement(&u_lin, &u_ref);
        errors.push(e);
    }
    eprintln!(
        "relative difference nonlinear vs linear at s = 1e-2, 1e-1: {:.3e}, {:.3e}",
        errors[0], errors[1]
    );
    assert!(
        errors[0] < 1e-3,
        "relative difference at s = 1e-2: {:e}",
        errors[0]
    );
    let ratio = errors[1] / errors[0];
    assert!((5.0..20.0).contains(&ratio), "errors {errors:?}: ratio {ratio}");
}

/// A model with a free rigid-body mode: the reference tangent is singular, and the linear
/// analysis says so (naming the unknown) instead of returning a drifting answer.
#[test]
fn singular_reference_tangent_is_an_error() {
    let built = scene_with(
        "b5-thin-sd.toml",
        &[
            ("nx = 8", "nx = 2"),
            ("ny = 8", "ny = 2"),
            ("kinds = [\"all\"]", "kinds = [\"r\"]\ncomponents = [\"z\"]"),
        ],
    )
    .build()
    .unwrap_or_else(|e| panic!("{e}"));
    let e = solve_linear(&built.model, &LinearSolverOptions::default()).unwrap_err();
    assert!(e.to_string().contains("singular"), "{e}");
}

/// `analysis.kind = "linear"` in a scene runs the linear analysis: the reported corner
/// deflection is the library's linear solution bit for bit, the run says it is linear
/// (its report is present, Newton's totals are zero), and it differs from the nonlinear
/// run of the same scene by the (small) geometric nonlinearity of B5 at F = 100 N.
#[test]
fn linear_kind_in_a_scene() {
    let edits = [("nx = 8", "nx = 4"), ("ny = 8", "ny = 4")];
    let mut linear_edits = edits.to_vec();
    linear_edits.push(("kind = \"static\"", "kind = \"linear\""));
    let linear_scene = scene_with("b5-thin-sd.toml", &linear_edits);
    let r = ancf_tests::scenes::solve_scene(&linear_scene);
    assert!(r.converged, "{:?}", r.error);
    let report = r.linear.as_ref().expect("a linear report");
    assert!(report.linear_residual < 1e-10);
    assert_eq!((r.newton_iterations, r.load_steps), (0, 0));
    let built = b5_thin();
    let lin = solve_linear(&built.model, &LinearSolverOptions::default()).unwrap();
    let q = built.model.coordinates(&lin.unknowns);
    let node = built.mesh.points["ne"];
    let w = built.model.node_position(&q, node).unwrap().z
        - built
            .model
            .node_position(built.model.reference_coordinates(), node)
            .unwrap()
            .z;
    assert_eq!(r.points["ne"].displacement[2].to_bits(), w.to_bits());
    let nonlinear = ancf_tests::scenes::solve_scene(&scene_with("b5-thin-sd.toml", &edits));
    let d = nonlinear.points["ne"].displacement[2];
    let rel = (w / d - 1.0).abs();
    eprintln!("B5 4 × 4 corner deflection: linear {w:.6e}, nonlinear {d:.6e} ({rel:.2e})");
    assert!(rel > 1e-6 && rel < 1e-2, "linear {w:e} vs nonlinear {d:e}");
}

/// A linear run reports the reactions and the energy of its own equations: the support
/// reactions balance the applied load to round-off (`R + F = 0`: the rigid translations
/// are in the null space of the reference tangent), and the strain energy is Clapeyron's
/// `½ F · u` (the linear elastic energy is half the work of the loads). The nonlinear
/// residual of the linear state does not balance (the linear state is not a nonlinear
/// equilibrium): on B5 at 24 × 24 it left −0.74 N in x before the reactions were taken
/// from the linearized equations, which this test catches on the 4 × 4 mesh as well.
#[test]
fn linear_reactions_balance_the_load_and_energy_is_clapeyrons() {
    let edits = [
        ("nx = 8", "nx = 4"),
        ("ny = 8", "ny = 4"),
        ("kind = \"static\"", "kind = \"linear\""),
    ];
    let r = ancf_tests::scenes::solve_scene(&scene_with("b5-thin-sd.toml", &edits));
    assert!(r.converged, "{:?}", r.error);
    // External work λ F·(q − q₀) of the point load; for a linear state W = ½ F·u.
    let clapeyron = 0.5 * r.external_work;
    let rel = (r.elastic_energy / clapeyron - 1.0).abs();
    assert!(
        rel < 1e-9,
        "linear strain energy {:e} vs ½ F·u {clapeyron:e} ({rel:.1e})",
        r.elastic_energy
    );
    // The nonlinear measures of the same state disagree (a check that the two differ).
    let built = b5_thin();
    let lin = solve_linear(&built.model, &LinearSolverOptions::default()).unwrap();
    let q = built.model.coordinates(&lin.unknowns);
    let nonlinear_residual = built.model.global_residual(&q, 1.0).unwrap();
    let linear_residual = built.model.linearized_residual(&q, 1.0).unwrap();
    let free_max = |res: &[f64]| {
        (0..q.len())
            .filter(|c| !built.model.is_fixed(*c))
            .fold(0.0f64, |m, c| m.max(res[c].abs()))
    };
    // The linearized residual is a sum of element forces of size ‖K‖ ‖q‖ (the element
    // forces are evaluated at absolute coordinates), so its round-off floor is
    // ε ‖K‖_max ‖q‖_max √n, as in the published-number checks.
    let mut r0 = vec![0.0; lin.unknowns.len()];
    let mut k = vec![0.0; built.model.pattern().nnz()];
    built
        .model
        .residual_and_tangent(&lin.unknowns, 1.0, &mut r0, &mut k)
        .unwrap();
    let k_max = k.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let q_max = q.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let floor = f64::EPSILON * k_max * q_max * (lin.unknowns.len() as f64).sqrt();
    let (lin_max, nonlin_max) = (free_max(&linear_residual), free_max(&nonlinear_residual));
    eprintln!(
        "free residuals: linearized {lin_max:.2e}, nonlinear {nonlin_max:.2e}, round-off floor {floor:.2e}"
    );
    assert!(
        lin_max <= floor,
        "linearized residual {lin_max:e} above the round-off floor {floor:e}"
    );
    let applied = [0.0, 0.0, -100.0];
    for a in 0..3 {
        assert!(
            (r.reaction_force[a] + applied[a]).abs() <= floor,
            "reaction {:?} does not balance the load {applied:?}",
            r.reaction_force
        );
    }
    assert!(
        nonlin_max > 100.0 * floor,
        "nonlinear residual {nonlin_max:e} vs floor {floor:e}"
    );
}
