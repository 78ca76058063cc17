//! Constraints with Lagrange multipliers in implicit dynamics (scaled index-3
//! generalized-α): a plate hanging from a revolute joint swings as a compound pendulum
//! (issue 13, Done-when 3d); the AD Jacobians and Hessians of the library constraints
//! against finite differences; a rigid link (the nonlinear distance constraint) keeps its
//! length.
use ancf::scene::{BuiltScene, SceneFile};
use ancf_core::constraint::{
    Constraint, ConstraintSet, DistanceToPoint, PrescribedMotion, RevoluteJoint, SphericalJoint, Tie,
};
use ancf_core::interpolation::Functional;
use ancf_core::model::Model;
use ancf_core::system::StaticSystem;
use ancf_solvers::dynamics::{integrate_constrained, DynamicsOptions, StepControl};
use std::path::Path;
use std::sync::Arc;

const RHO: f64 = 7800.0;
const G: f64 = 9.81;

/// A thin plate `l × w × h` (thin48-c1 Kirchhoff, `r, r_x, r_y, r_xy` at the nodes) under
/// gravity along +x, no supports.
fn hanging_plate(n: usize, l: f64, w: f64, h: f64) -> BuiltScene {
    let text = format!(
        "[geometry]\nkind = \"rectangle\"\nlx = {l}\nly = {w}\nthickness = {h}\n[mesh]\nnx = {n}\nny = {n}\n\
         [element]\nvariant = \"thin48-c1\"\n[material]\nyoung = 2.1e11\npoisson = 0.3\ndensity = {RHO}\n\
         [[load]]\nkind = \"gravity\"\nacceleration = [{G}, 0.0, 0.0]\n"
    );
    SceneFile::parse(Path::new("pendulum.toml"), text)
        .unwrap()
        .build()
        .unwrap()
}

/// Global coordinates → unknowns.
fn unknowns_of(model: &Model, q: &[f64]) -> Vec<f64> {
    (0..model.n_unknowns())
        .map(|i| q[model.coordinate_of_unknown(i).unwrap()])
        .collect()
}

/// The unknown holding component `c` of the position of `node`.
fn unknown_of(model: &Model, node: usize, c: usize) -> usize {
    let v = model.vector_index(node, Functional::new(0, 0, 0)).unwrap();
    (0..model.n_unknowns())
        .find(|&i| model.coordinate_of_unknown(i) == Some(3 * v + c))
        .unwrap()
}

/// The reference configuration rotated by `theta` about the y axis through `pivot`: every
/// nodal vector rotated, positions about the pivot.
fn rotated_about_y(model: &Model, pivot: [f64; 3], theta: f64) -> Vec<f64> {
    let mut q = model.reference_coordinates().to_vec();
    let (c, s) = (theta.cos(), theta.sin());
    for (k, v) in model.nodal_vectors().iter().enumerate() {
        let o = if v.functional == (0, 0, 0) {
            pivot
        } else {
            [0.0; 3]
        };
        let (x, z) = (q[3 * k] - o[0], q[3 * k + 2] - o[2]);
        q[3 * k] = o[0] + c * x + s * z;
        q[3 * k + 2] = o[2] - s * x + c * z;
    }
    q
}

/// Period from the zero crossings (linear interpolation) of a history `(t, x)`.
fn period_from_crossings(history: &[(f64, f64)]) -> (f64, usize) {
    period_from_crossings_min(history, 3)
}

/// [`period_from_crossings`] asserting at least `min` crossings.
fn period_from_crossings_min(history: &[(f64, f64)], min: usize) -> (f64, usize) {
    let crossings: Vec<f64> = history
        .windows(2)
        .filter(|w| w[0].1 * w[1].1 < 0.0)
        .map(|w| w[0].0 - w[0].1 * (w[1].0 - w[0].0) / (w[1].1 - w[0].1))
        .collect();
    assert!(crossings.len() >= min, "{} zero crossings", crossings.len());
    let half_periods = (crossings.len() - 1) as f64;
    (
        2.0 * (crossings[crossings.len() - 1] - crossings[0]) / half_periods,
        crossings.len(),
    )
}

/// Done-when 3d: a 0.2 × 0.2 × 0.01 m steel plate hangs from a revolute joint (hinge axis
/// y) at the midpoint of its edge x = 0, released at rest from a rigid rotation of 0.01
/// rad. Closed form (compound pendulum, small angles): `T = 2π √(I_O/(m g d))` with
/// `I_O = m L²/3` about the hinge edge (the Kirchhoff plate's mass is its midplane's: no
/// rotary inertia through the thickness) and `d = L/2`, so `T = 2π √(2L/(3g))`; the
/// amplitude correction `θ₀²/16 = 6e-6` and the plate's flexibility (first elastic
/// frequency ≈ 200 Hz against 1.4 Hz: `(f_p/f_e)² ≈ 5e-5`) are far below the 0.5 % asserted.
/// `|Φ| ≤ 1e-8` at every step.
#[test]
fn plate_on_a_revolute_joint_swings_as_a_compound_pendulum() {
    let (l, w, h) = (0.2, 0.2, 0.01);
    let built = hanging_plate(2, l, w, h);
    let model = &built.model;
    let hinge = built.mesh.points["west-mid"];
    let pivot = model.node_reference_position(hinge);
    let joint = RevoluteJoint::new(model, hinge, pivot, [0.0, 1.0, 0.0]).unwrap();
    let constraints = ConstraintSet::new(model, vec![Box::new(joint)]).unwrap();
    assert_eq!(constraints.n_equations(), 5);
    let theta0 = 0.01;
    let d0 = unknowns_of(model, &rotated_about_y(model, pivot, theta0));
    let v0 = vec![0.0; d0.len()];
    let period = 2.0 * std::f64::consts::PI * (2.0 * l / (3.0 * G)).sqrt();
    let options = DynamicsOptions {
        time_step: period / 200.0,
        end_time: 3.0 * period,
        spectral_radius: 0.8,
        constraint_tolerance: 1e-10,
        ..Default::default()
    };
    let tip = unknown_of(model, built.mesh.points["east-mid"], 2);
    let z_ref = model.initial_unknowns()[tip];
    let mut history = Vec::new();
    let mut worst_phi = 0.0f64;
    let solution = integrate_constrained(
        model,
        &constraints,
        RHO,
        &d0,
        &v0,
        &|_| 1.0,
        &options,
        &mut |s, e| {
            history.push((s.time, s.displacement[tip] - z_ref));
            worst_phi = worst_phi.max(e.constraint_violation);
            // Recomputed from the state, not trusted from the integrator.
            worst_phi = worst_phi.max(constraints.violation(&s.displacement, s.time));
            StepControl::Continue
        },
    )
    .unwrap();
    let (measured, crossings) = period_from_crossings(&history);
    let error = measured / period - 1.0;
    eprintln!(
        "compound pendulum: T = {period:.6} s, measured {measured:.6} s ({crossings} crossings), error {error:+.3e}; \
         max |Φ| = {worst_phi:.3e}; {} steps, {} Newton iterations, {} LU fallbacks, {:.2} ms/step; hinge reaction {:?}",
        solution.steps,
        solution.iterations,
        solution.lu_fallbacks,
        1e3 * solution.seconds_per_step,
        &solution.multipliers[..3]
    );
    assert!(worst_phi <= 1e-8, "constraint violation {worst_phi:e}");
    assert!(error.abs() < 5e-3, "period error {error:e}");
    // The scaled saddle-point systems were factored by LDLᵀ without pivoting every time.
    assert_eq!(solution.lu_fallbacks, 0);
    // The hinge carries the weight (plus the small centripetal force at θ ≤ 0.01): the
    // multipliers of the position equations are the reaction's negative, λ_x ≈ m g.
    let mass = RHO * l * w * h;
    let lambda_x = solution.multipliers[0];
    assert!(
        (lambda_x - mass * G).abs() < 2e-3 * mass * G,
        "λ_x = {lambda_x}, m g = {}",
        mass * G
    );
}

/// Jacobians and weighted Hessians from AD against central differences of the values
/// (and of the AD Jacobian), for every library constraint at a perturbed state.
#[test]
fn constraint_derivatives_match_finite_differences() {
    let built = hanging_plate(2, 0.2, 0.2, 0.01);
    let model = &built.model;
    let p = &built.mesh.points;
    let f = Functional::new;
    let constraints: Vec<Box<dyn Constraint>> = vec![
        Box::new(SphericalJoint::new(model, p["sw"], [0.0, 0.0, 0.01]).unwrap()),
        Box::new(RevoluteJoint::new(model, p["west-mid"], [0.0, 0.1, 0.0], [0.3, 1.0, 0.0]).unwrap()),
        Box::new(Tie::new(model, (p["ne"], f(1, 0, 0)), (p["se"], f(1, 0, 0))).unwrap()),
        Box::new(
            PrescribedMotion::new(model, p["center"], f(0, 0, 0), 2, Arc::new(|t: f64| 0.01 * t * t))
                .unwrap(),
        ),
        Box::new(DistanceToPoint::new(model, p["ne"], [0.5, -0.3, 0.2]).unwrap()),
    ];
    let q0 = model.reference_coordinates();
    for con in &constraints {
        let k = con.coordinates().len();
        let m = con.n_equations();
        let x: Vec<f64> = con
            .coordinates()
            .iter()
            .enumerate()
            .map(|(a, &c)| q0[c] + 0.01 * ((a as f64) * 1.7).sin())
            .collect();
        let t = 0.3;
        let (mut phi, mut jac) = (vec![0.0; m], vec![0.0; m * k]);
        con.jacobian(&x, t, &mut phi, &mut jac);
        let mut value = vec![0.0; m];
        con.value(&x, t, &mut value);
        assert_eq!(phi, value, "{}", con.name());
        let weights: Vec<f64> = (0..m).map(|i| 1.0 + 0.5 * i as f64).collect();
        let mut hess = vec![0.0; k * k];
        con.weighted_hessian(&x, t, &weights, &mut hess);
        let eps = 1e-6;
        for a in 0..k {
            let (mut xp, mut xm) = (x.clone(), x.clone());
            xp[a] += eps;
            xm[a] -= eps;
            let (mut fp, mut fm) = (vec![0.0; m], vec![0.0; m]);
            con.value(&xp, t, &mut fp);
            con.value(&xm, t, &mut fm);
            let (mut jp, mut jm) = (vec![0.0; m * k], vec![0.0; m * k]);
            con.jacobian(&xp, t, &mut fp.clone(), &mut jp);
            con.jacobian(&xm, t, &mut fm.clone(), &mut jm);
            for i in 0..m {
                let fd = (fp[i] - fm[i]) / (2.0 * eps);
                assert!(
                    (fd - jac[i * k + a]).abs() < 1e-8,
                    "{}: dΦ{i}/dx{a}: AD {} FD {fd}",
                    con.name(),
                    jac[i * k + a]
                );
            }
            for b in 0..k {
                let fd: f64 = (0..m)
                    .map(|i| weights[i] * (jp[i * k + b] - jm[i * k + b]) / (2.0 * eps))
                    .sum();
                assert!(
                    (fd - hess[a * k + b]).abs() < 1e-7,
                    "{}: H{a}{b}: AD {} FD {fd}",
                    con.name(),
                    hess[a * k + b]
                );
            }
        }
        if con.is_linear() {
            assert!(hess.iter().all(|&v| v == 0.0));
        }
    }
    // The distance constraint's Hessian is the non-zero one: I/L per equation weight.
    let d = &constraints[4];
    let mut hess = vec![0.0; 9];
    d.weighted_hessian(&[0.1, 0.2, 0.3], 0.0, &[2.0], &mut hess);
    let length = ((0.2f64 - 0.5).powi(2) + (0.2f64 + 0.3).powi(2) + 0.2f64.powi(2)).sqrt();
    assert!((hess[0] - 2.0 / length).abs() < 1e-14 && hess[1] == 0.0);
}

/// Bad constraints are refused with the cause: a missing nodal vector, a joint on a node
/// whose position is fully supported, a tie between vectors with different references.
#[test]
fn bad_constraints_are_refused_with_the_cause() {
    let text =
        "[geometry]\nkind = \"rectangle\"\nlx = 1.0\nly = 1.0\nthickness = 0.01\n[mesh]\nnx = 2\nny = 2\n\
                [element]\nvariant = \"shell8\"\n[material]\nyoung = 2.1e11\npoisson = 0.3\ndensity = 7800\n\
                [[support]]\nat = \"west\"\nkinds = [\"all\"]\n";
    let built = SceneFile::parse(Path::new("bad.toml"), text.to_string())
        .unwrap()
        .build()
        .unwrap();
    let model = &built.model;
    let p = &built.mesh.points;
    let e = RevoluteJoint::new(model, p["ne"], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]).unwrap_err();
    assert!(e.contains("r_y"), "{e}");
    let sw = SphericalJoint::new(model, p["sw"], [0.0, 0.0, 0.0]).unwrap();
    let e = ConstraintSet::new(model, vec![Box::new(sw)]).unwrap_err();
    assert!(e.contains("fixed by supports"), "{e}");
    let e = Tie::new(
        model,
        (p["ne"], Functional::new(0, 0, 0)),
        (p["se"], Functional::new(0, 0, 0)),
    )
    .unwrap_err();
    assert!(e.contains("reference values differ"), "{e}");
    // A tie between two directors on the clamped edge: equal references, but nothing left
    // to constrain; the message names the tie.
    let (a, b) = (p["sw"], p["west-mid"]);
    let tie = Tie::new(
        model,
        (a, Functional::new(0, 0, 1)),
        (b, Functional::new(0, 0, 1)),
    )
    .unwrap();
    let e = ConstraintSet::new(model, vec![Box::new(tie)]).unwrap_err();
    let name = format!("tie of r_z at node {a} to r_z at node {b}: ");
    assert!(e.starts_with(&name) && e.contains("fixed by supports"), "{e}");
    assert!(SphericalJoint::new(model, 10_000, [0.0; 3])
        .unwrap_err()
        .contains("does not exist"));
}

/// The nonlinear constraint in the dynamics: a plate hanging by a rigid link of length
/// `L_r` from a point above one corner (a distance constraint, whose Hessian `λ I/L`
/// enters the tangent) keeps `|Φ| ≤ 1e-8` while it swings in 3-D, and Newton converges
/// quadratically enough to stay within 6 iterations per step.
#[test]
fn plate_on_a_rigid_link_keeps_the_link_length() {
    let built = hanging_plate(1, 0.1, 0.1, 0.005);
    let model = &built.model;
    let corner = built.mesh.points["sw"];
    let r = model.node_reference_position(corner);
    let anchor = [r[0] - 0.15, r[1] + 0.05, r[2] + 0.02];
    let link = DistanceToPoint::new(model, corner, anchor).unwrap();
    let constraints = ConstraintSet::new(model, vec![Box::new(link)]).unwrap();
    let d0 = model.initial_unknowns();
    let v0 = vec![0.0; d0.len()];
    let options = DynamicsOptions {
        time_step: 2e-3,
        end_time: 0.3,
        spectral_radius: 0.8,
        ..Default::default()
    };
    let mut worst_phi = 0.0f64;
    let mut worst_iterations = 0;
    let solution = integrate_constrained(
        model,
        &constraints,
        RHO,
        &d0,
        &v0,
        &|_| 1.0,
        &options,
        &mut |s, e| {
            worst_phi = worst_phi.max(constraints.violation(&s.displacement, s.time));
            worst_iterations = worst_iterations.max(e.iterations);
            StepControl::Continue
        },
    )
    .unwrap();
    let moved = (0..3)
        .map(|c| (solution.state.displacement[unknown_of(model, corner, c)] - r[c]).powi(2))
        .sum::<f64>()
        .sqrt();
    eprintln!(
        "rigid link: max |Φ| = {worst_phi:.3e}, corner moved {moved:.4} m, worst {worst_iterations} iterations/step, \
         {} LU fallbacks, tension λ = {:?}",
        solution.lu_fallbacks, solution.multipliers
    );
    assert!(worst_phi <= 1e-8, "{worst_phi:e}");
    assert!(moved > 0.05, "the corner moved only {moved} m");
    assert!(worst_iterations <= 6, "{worst_iterations} iterations");
    assert_eq!(solution.lu_fallbacks, 0);
}

/// The bundled `scenes/pendulum.toml`: the plate released from the horizontal swings
/// through the vertical and back with the large-amplitude period of the compound pendulum,
/// `T = 4 √(I_O/(m g d)) K(sin(θ₀/2))` with `K(1/√2) = 1.854075` (complete elliptic
/// integral of the first kind) for `θ₀ = 90°`: `T = 0.864612 s`, within 0.5 %; the tip's
/// `x` crosses the hinge's at `T/4` and `3T/4`. `|Φ| ≤ 1e-8` at every step.
#[test]
fn bundled_pendulum_scene_has_the_large_amplitude_period() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/pendulum.toml");
    let file = SceneFile::parse(&path, std::fs::read_to_string(&path).unwrap()).unwrap();
    let built = file.build().unwrap();
    let model = &built.model;
    let constraints = ConstraintSet::new(model, file.constraints(&built).unwrap()).unwrap();
    let options = file.scene.analysis.dynamic.clone().unwrap();
    let d0 = model.initial_unknowns();
    let v0 = vec![0.0; d0.len()];
    let tip = unknown_of(model, built.mesh.points["east-mid"], 0);
    let mut history = Vec::new();
    let mut worst_phi = 0.0f64;
    integrate_constrained(
        model,
        &constraints,
        RHO,
        &d0,
        &v0,
        &|_| 1.0,
        &options,
        &mut |s, _| {
            history.push((s.time, s.displacement[tip]));
            worst_phi = worst_phi.max(constraints.violation(&s.displacement, s.time));
            StepControl::Continue
        },
    )
    .unwrap();
    let (measured, crossings) = period_from_crossings_min(&history, 2);
    let t0 = 2.0 * std::f64::consts::PI * (2.0 * 0.2 / (3.0 * G)).sqrt();
    let period = t0 * 2.0 / std::f64::consts::PI * 1.854_074_677_301_372;
    let error = measured / period - 1.0;
    eprintln!("large swing: T = {period:.6} s, measured {measured:.6} s ({crossings} crossings), error {error:+.3e}, max |Φ| = {worst_phi:.3e}");
    assert_eq!(crossings, 2);
    assert!(error.abs() < 5e-3, "period error {error:e}");
    assert!(worst_phi <= 1e-8, "{worst_phi:e}");
}

/// `[[constraint]]` in a scene: refused outside dynamic analyses, with an
/// `initial_state = "static"`, for an unknown kind or a field the kind does not use, each
/// with the cause.
#[test]
fn scene_constraints_are_checked() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/pendulum.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let build = |t: String| {
        SceneFile::parse(&path, t)
            .unwrap()
            .build()
            .map(|_| ())
            .unwrap_err()
            .message
    };
    let static_text = format!(
        "{}[analysis]\nkind = \"static\"\n",
        &text[..text.find("[analysis]").unwrap()]
    );
    let e = build(static_text);
    assert!(e.contains("needs analysis.kind = \"dynamic\""), "{e}");
    let e = build(text.replace(
        "kind = \"dynamic\"",
        "kind = \"dynamic\"\ninitial_state = \"static\"",
    ));
    assert!(e.contains("cannot be combined"), "{e}");
    let e = build(text.replace("kind = \"revolute\"", "kind = \"hinge\""));
    assert!(
        e.contains("must be spherical, revolute, tie, prescribed, distance"),
        "{e}"
    );
    let e = build(text.replace("kind = \"revolute\"", "kind = \"spherical\""));
    assert!(e.contains("has no field axis"), "{e}");
    let e = build(text.replace("axis = [0.0, 1.0, 0.0]", "axis = [0.0, 0.0, 1.0]"));
    assert!(e.contains("r_z"), "{e}");
}
