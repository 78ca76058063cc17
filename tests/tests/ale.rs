//! The ALE-ANCF plate (thesis Section 7, issue 13 Done-when 4 and 5).
//!
//! * With its material coordinates held fixed, the ALE plate is the conventional 36-dof C¹
//!   plate: the same static equilibrium and the same motion (same integrator) to 1e-10.
//! * Its inertia force, written as `ρ h ∫ Ñᵀ r̈` with `r̈` from a second-order dual along
//!   the trajectory, satisfies Lagrange's equations of its kinetic energy, checked by
//!   finite differences of `T(q, q̇)`; its Jacobians and the elastic gradient and Hessian
//!   (two AD stages joined by the chain rule) agree with finite differences.
//! * The undeformed plate is strain-free and force-free for any material coordinates.
//! * B4 (thesis Section 7.3, Fig. 7–8): the centre node travels along the diagonal; its
//!   transverse displacement and the elastic energy follow the static solutions of the
//!   conventional model with the node placed there.
use ancf_core::interpolation::Functional;
use ancf_core::lagrangian::{LagrangianSystem, PrescribedCoordinate};
use ancf_core::material::Elastic;
use ancf_core::model::{Model, ModelBuilder};
use ancf_core::nalgebra::Vector3;
use ancf_core::system::StaticSystem;
use ancf_elements::ale::{AlePlate, AleSystem};
use ancf_elements::{thin_plate, Thin36C1, ThinPlateOptions};
use ancf_solvers::lagrangian::{boxed, integrate, solve_static, ConstantMass, LagrangianOptions};
use std::sync::Arc;

/// The plate of thesis Section 7.3: 1 m × 1 m × 0.01 m, E = 1e7 Pa, ν = 0.3, ρ = 1000 kg/m³.
fn material() -> Elastic {
    Elastic::new(1e7, 0.3, 1000.0).unwrap()
}
const H: f64 = 0.01;

/// The ALE system on material coordinates `cols`, `rows`, corner translations fixed, force
/// `force` at node `loaded`, and the interior material coordinates held at their values by
/// constraints (moving at `speed` m/s).
fn ale_system(cols: &[f64], rows: &[f64], loaded: usize, force: [f64; 3]) -> AleSystem {
    let plate = AlePlate::<Thin36C1>::new(cols.len() - 1, rows.len() - 1, H, material(), 3).unwrap();
    let (nx, ny) = plate.mesh();
    let mut s = AleSystem::new(plate, cols, rows).unwrap();
    for node in [0, nx, ny * (nx + 1), ny * (nx + 1) + nx] {
        s.fix_translation(node).unwrap();
    }
    s.add_nodal_force(loaded, force).unwrap();
    s
}

/// Constraints `n_i = n_i⁰ + speed t`, `m_j = m_j⁰ + speed t` on the interior material
/// coordinates (thesis eq. 7.37).
fn material_motion(s: &AleSystem, speed: f64) -> Vec<Box<dyn ancf_core::constraint::Constraint>> {
    let plate = s.plate();
    let (nx, ny) = plate.mesh();
    let q0 = s.coordinates(&s.initial_unknowns());
    let mut list = Vec::new();
    let motion: ancf_core::constraint::TimeFunction = Arc::new(move |t| speed * t);
    for i in 1..nx {
        let g = plate.column_coordinate(i);
        list.push(PrescribedCoordinate::new(
            format!("n{i}"),
            s.unknown_of(g).unwrap(),
            q0[g],
            motion.clone(),
        ));
    }
    for j in 1..ny {
        let g = plate.row_coordinate(j);
        list.push(PrescribedCoordinate::new(
            format!("m{j}"),
            s.unknown_of(g).unwrap(),
            q0[g],
            motion.clone(),
        ));
    }
    boxed(list)
}

/// The conventional 36-dof C¹ plate on the same (non-uniform) mesh, same supports and load,
/// assembled here independently of the ALE code (its node numbering and element coordinates).
fn conventional(cols: &[f64], rows: &[f64], loaded: usize, force: [f64; 3]) -> Model {
    let nx = cols.len() - 1;
    let ny = rows.len() - 1;
    let mut b = ModelBuilder::new();
    for y in rows {
        for x in cols {
            b.add_node([*x, *y, 0.0]);
        }
    }
    for j in 0..ny {
        for i in 0..nx {
            let nodes = vec![
                j * (nx + 1) + i,
                j * (nx + 1) + i + 1,
                (j + 1) * (nx + 1) + i + 1,
                (j + 1) * (nx + 1) + i,
            ];
            let mut q0 = Vec::new();
            for &n in &nodes {
                let (x, y) = (cols[n % (nx + 1)], rows[n / (nx + 1)]);
                q0.extend([x, y, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
            }
            let el = thin_plate::<Thin36C1>(
                material(),
                H,
                cols[i + 1] - cols[i],
                rows[j + 1] - rows[j],
                q0,
                ThinPlateOptions::gauss(3),
            )
            .unwrap();
            b.add_element(Box::new(el), nodes);
        }
    }
    for node in [0, nx, ny * (nx + 1), ny * (nx + 1) + nx] {
        b.fix(node, Functional::new(0, 0, 0), [true; 3]);
    }
    b.add_nodal_force(loaded, Vector3::from(force));
    b.build().unwrap()
}

/// The model's nodal vectors (node-major `r, r_x, r_y`) for unknowns `u`.
fn model_vectors(model: &Model, u: &[f64]) -> Vec<f64> {
    let q = model.coordinates(u);
    let mut out = Vec::new();
    for node in 0..model.n_nodes() {
        for f in [
            Functional::new(0, 0, 0),
            Functional::new(1, 0, 0),
            Functional::new(0, 1, 0),
        ] {
            let v = model.vector_index(node, f).unwrap();
            out.extend(&q[3 * v..3 * v + 3]);
        }
    }
    out
}

/// The ALE system's nodal vectors for unknowns `u` (its ANCF coordinates).
fn ale_vectors(s: &AleSystem, u: &[f64]) -> Vec<f64> {
    s.coordinates(u)[..s.plate().n_ancf()].to_vec()
}

fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

const COLS: [f64; 3] = [0.0, 0.4, 1.0];
const ROWS: [f64; 3] = [0.0, 0.4, 1.0];
/// A load large enough for a nonlinear response (deflection about twice the thickness).
const P: [f64; 3] = [0.0, 0.0, -1.0];

#[test]
fn fixed_material_coordinates_give_the_conventional_static_solution() {
    let ale = ale_system(&COLS, &ROWS, 4, P);
    let constraints = material_motion(&ale, 0.0);
    let options = LagrangianOptions {
        residual_tolerance: 1e-12,
        ..Default::default()
    };
    let a = solve_static(&ale, &constraints, 0.0, &options).unwrap();
    let model = conventional(&COLS, &ROWS, 4, P);
    let conv = ConstantMass::new(&model, 1000.0).unwrap();
    let c = solve_static(&conv, &[], 0.0, &options).unwrap();
    let (va, vc) = (ale_vectors(&ale, &a.position), model_vectors(&model, &c.position));
    let q0 = model_vectors(&model, &model.initial_unknowns());
    let displacement = max_abs_diff(&vc, &q0);
    let w = vc[2];
    let w_centre = vc[4 * 9 + 2];
    println!(
        "ALE {} iterations, conventional {}: centre deflection {w_centre:.9e} m, max |Δ| {:.3e} of max displacement {displacement:.3e}; energies {:.12e} / {:.12e}",
        a.iterations,
        c.iterations,
        max_abs_diff(&va, &vc),
        a.strain,
        c.strain
    );
    assert_eq!(w, 0.0, "corner fixed");
    assert!(w_centre < -H, "nonlinear regime: centre deflection {w_centre}");
    assert!(
        max_abs_diff(&va, &vc) <= 1e-10 * displacement,
        "nodal vectors differ"
    );
    assert!((a.strain - c.strain).abs() <= 1e-10 * c.strain, "energies differ");
    // The comparison model the ALE system builds for itself is this one.
    let own = ale.conventional_model(&COLS, &ROWS).unwrap();
    let o = solve_static(&ConstantMass::new(&own, 1000.0).unwrap(), &[], 0.0, &options).unwrap();
    assert!(max_abs_diff(&model_vectors(&own, &o.position), &vc) <= 1e-12 * displacement);
}

#[test]
fn fixed_material_coordinates_give_the_conventional_motion() {
    // A suddenly applied load, 40 steps of 0.05 s (the first period is about 3 s).
    let ale = ale_system(&COLS, &ROWS, 4, P);
    let constraints = material_motion(&ale, 0.0);
    let model = conventional(&COLS, &ROWS, 4, P);
    let conv = ConstantMass::new(&model, 1000.0).unwrap();
    let options = LagrangianOptions {
        time_step: 0.05,
        end_time: 2.0,
        residual_tolerance: 1e-12,
        ..Default::default()
    };
    let mut ale_states = Vec::new();
    let na = ale.n_unknowns();
    integrate(
        &ale,
        &constraints,
        ale.initial_unknowns(),
        vec![0.0; na],
        &options,
        |s| ale_states.push((ale_vectors(&ale, &s.position), s.kinetic, s.strain)),
    )
    .unwrap();
    let mut conv_states = Vec::new();
    let nc = conv.n_unknowns();
    integrate(
        &conv,
        &[],
        conv.initial_unknowns(),
        vec![0.0; nc],
        &options,
        |s| conv_states.push((model_vectors(&model, &s.position), s.kinetic, s.strain)),
    )
    .unwrap();
    assert_eq!(ale_states.len(), 41);
    let q0 = model_vectors(&model, &model.initial_unknowns());
    let mut worst: f64 = 0.0;
    let energy = conv_states.iter().fold(0.0_f64, |m, s| m.max(s.1 + s.2));
    for ((va, ta, ua), (vc, tc, uc)) in ale_states.iter().zip(&conv_states) {
        let scale = max_abs_diff(vc, &q0).max(1e-300);
        worst = worst.max(max_abs_diff(va, vc) / scale);
        assert!((ta - tc).abs() <= 1e-10 * energy, "kinetic energies {ta} / {tc}");
        assert!((ua - uc).abs() <= 1e-10 * energy, "strain energies {ua} / {uc}");
    }
    let w_end = conv_states.last().unwrap().0[4 * 9 + 2];
    println!("worst relative difference of the nodal vectors over 40 steps: {worst:.3e}; centre deflection at 2 s {w_end:.6e} m");
    assert!(w_end < -0.5 * H, "the plate moved");
    assert!(worst <= 1e-10, "ALE and conventional motions differ by {worst:e}");
}

/// A deformed state with moving interior material coordinates.
fn moving_state(s: &AleSystem) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let n = s.n_unknowns();
    let q0 = s.initial_unknowns();
    let wave = |k: usize, a: f64| a * ((k as f64) * 0.7 + 0.3).sin();
    let q: Vec<f64> = (0..n).map(|k| q0[k] + wave(k, 0.01)).collect();
    let v: Vec<f64> = (0..n).map(|k| wave(k + 3, 0.2)).collect();
    let a: Vec<f64> = (0..n).map(|k| wave(k + 7, 0.5)).collect();
    (q, v, a)
}

#[test]
fn inertia_satisfies_lagranges_equations_of_the_kinetic_energy() {
    let s = ale_system(&COLS, &ROWS, 4, [0.0; 3]);
    let (q, v, a) = moving_state(&s);
    let n = s.n_unknowns();
    // The AD inertia force: R at zero load minus the elastic part.
    let mut r = vec![0.0; n];
    s.residual(&q, &v, &a, 0.0, &mut r).unwrap();
    let mut elastic = vec![0.0; n];
    s.residual(&q, &vec![0.0; n], &vec![0.0; n], 0.0, &mut elastic)
        .unwrap();
    let inertia: Vec<f64> = (0..n).map(|i| r[i] - elastic[i]).collect();
    // Lagrange by central differences: d/dt ∂T/∂q̇ − ∂T/∂q.
    let t = |q: &[f64], v: &[f64]| s.kinetic_energy(q, v).unwrap();
    let dv = 1e-4;
    let p = |q: &[f64], v: &[f64], i: usize| {
        let (mut vp, mut vm) = (v.to_vec(), v.to_vec());
        vp[i] += dv;
        vm[i] -= dv;
        (t(q, &vp) - t(q, &vm)) / (2.0 * dv)
    };
    let eps = 1e-5;
    let mut worst: f64 = 0.0;
    let scale = inertia.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    for i in 0..n {
        let qp: Vec<f64> = (0..n).map(|k| q[k] + eps * v[k]).collect();
        let qm: Vec<f64> = (0..n).map(|k| q[k] - eps * v[k]).collect();
        let vp: Vec<f64> = (0..n).map(|k| v[k] + eps * a[k]).collect();
        let vm: Vec<f64> = (0..n).map(|k| v[k] - eps * a[k]).collect();
        let dpdt = (p(&qp, &vp, i) - p(&qm, &vm, i)) / (2.0 * eps);
        let (mut q1, mut q2) = (q.clone(), q.clone());
        q1[i] += eps;
        q2[i] -= eps;
        let dtdq = (t(&q1, &v) - t(&q2, &v)) / (2.0 * eps);
        let d = (dpdt - dtdq - inertia[i]).abs();
        if d > 1e-6 * scale {
            println!("row {i}: AD {:.6e}, Lagrange {:.6e}", inertia[i], dpdt - dtdq);
        }
        worst = worst.max(d);
    }
    println!("Lagrange's equations: worst |AD − FD| = {worst:.3e} of max |F| = {scale:.3e}");
    assert!(scale > 1e-3, "the inertia force is not trivial");
    assert!(
        worst <= 1e-6 * scale,
        "inertia force differs from Lagrange's equations by {worst:e}"
    );
}

#[test]
fn jacobians_agree_with_finite_differences() {
    let s = ale_system(&COLS, &ROWS, 4, P);
    let (q, v, a) = moving_state(&s);
    let n = s.n_unknowns();
    let (mut k, mut c, mut m) = (vec![0.0; n * n], vec![0.0; n * n], vec![0.0; n * n]);
    let mut r = vec![0.0; n];
    s.residual_jacobians(&q, &v, &a, 0.0, &mut r, &mut k, &mut c, &mut m)
        .unwrap();
    let mut r_only = vec![0.0; n];
    s.residual(&q, &v, &a, 0.0, &mut r_only).unwrap();
    assert!(max_abs_diff(&r, &r_only) <= 1e-12 * r.iter().fold(0.0_f64, |x, y| x.max(y.abs())));
    let h = 1e-6;
    for (label, jac, which) in [("∂R/∂q", &k, 0), ("∂R/∂q̇", &c, 1), ("∂R/∂q̈", &m, 2)] {
        let mut worst: f64 = 0.0;
        let scale = jac.iter().fold(0.0_f64, |x, y| x.max(y.abs()));
        for j in 0..n {
            let shifted = |d: f64| {
                let (mut qq, mut vv, mut aa) = (q.clone(), v.clone(), a.clone());
                [&mut qq, &mut vv, &mut aa][which][j] += d;
                let mut out = vec![0.0; n];
                s.residual(&qq, &vv, &aa, 0.0, &mut out).unwrap();
                out
            };
            let (rp, rm) = (shifted(h), shifted(-h));
            for i in 0..n {
                let fd = (rp[i] - rm[i]) / (2.0 * h);
                worst = worst.max((fd - jac[i * n + j]).abs());
            }
        }
        println!("{label}: worst |AD − FD| {worst:.3e} of max {scale:.3e}");
        assert!(scale > 0.0);
        assert!(
            worst <= 1e-5 * scale,
            "{label} differs from finite differences by {worst:e}"
        );
    }
    // The mass matrix is symmetric positive definite on the unknowns.
    for i in 0..n {
        for j in 0..n {
            assert!(
                (m[i * n + j] - m[j * n + i]).abs() <= 1e-14 * m[i * n + i].abs().max(m[j * n + j].abs())
            );
        }
    }
    let chol = ancf_core::nalgebra::DMatrix::from_row_slice(n, n, &m).cholesky();
    assert!(chol.is_some(), "M(q) is not positive definite");
}

#[test]
fn elastic_energy_gradient_and_hessian_agree_with_finite_differences_and_vanish_at_the_reference() {
    let s = ale_system(&COLS, &ROWS, 4, [0.0; 3]);
    let n = s.n_unknowns();
    let zero = vec![0.0; n];
    // The undeformed plate: strain-free and force-free for any interior material coordinates.
    for (cols, rows) in [
        ([0.0, 0.3, 1.0], [0.0, 0.55, 1.0]),
        ([0.0, 0.5, 1.0], [0.0, 0.5, 1.0]),
    ] {
        let t = ale_system(&cols, &rows, 4, [0.0; 3]);
        let u0 = t.initial_unknowns();
        let mut r = vec![0.0; n];
        t.residual(&u0, &zero, &zero, 0.0, &mut r).unwrap();
        let e = t.strain_energy(&u0).unwrap();
        let f = r.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
        println!("reference {cols:?} × {rows:?}: U = {e:.3e} J, max |Q_e| = {f:.3e} N");
        assert!(e <= 1e-20, "reference strain energy {e}");
        assert!(f <= 1e-9, "reference internal force {f}");
    }
    let (q, _, _) = moving_state(&s);
    let mut g = vec![0.0; n];
    s.residual(&q, &zero, &zero, 0.0, &mut g).unwrap();
    let h = 1e-6;
    let mut worst: f64 = 0.0;
    for i in 0..n {
        let (mut qp, mut qm) = (q.clone(), q.clone());
        qp[i] += h;
        qm[i] -= h;
        let fd = (s.strain_energy(&qp).unwrap() - s.strain_energy(&qm).unwrap()) / (2.0 * h);
        worst = worst.max((fd - g[i]).abs());
    }
    let scale = g.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
    println!("∂U/∂q: worst |AD − FD| {worst:.3e} of max {scale:.3e}");
    assert!(worst <= 1e-6 * scale);
}

/// B4 (thesis Section 7.3, Fig. 7–8; ../shared/references/thesis-benchmarks.md): 2 × 2
/// ALE-ANCF elements, corners held, 1e-3 N on the centre node, whose material coordinates
/// move from (0.4, 0.4) m to (0.6, 0.6) m at 0.01 m/s (eq. 7.37) starting from static
/// equilibrium. At five points of the path, the node's transverse displacement and the
/// elastic energy agree with static solutions of the conventional 36-dof C¹ model with the
/// node placed there.
#[test]
fn b4_moving_node_follows_the_static_solutions() {
    let force = [0.0, 0.0, -1e-3];
    let start = [0.0, 0.4, 1.0];
    let ale = ale_system(&start, &start, 4, force);
    let speed = 0.01;
    let constraints = material_motion(&ale, speed);
    let options = LagrangianOptions {
        time_step: 0.05,
        end_time: 20.0,
        spectral_radius: 0.9,
        // The load (1e-3 N) is small against the rounding of the membrane forces
        // (ε ‖|K| |q|‖ ≈ 1e-9 N): 1e-5 of the forces is the tolerance this scale allows.
        residual_tolerance: 1e-5,
        ..Default::default()
    };
    let equilibrium = solve_static(&ale, &constraints, 0.0, &options).unwrap();
    let w_unknown = ale.unknown_of(ale.plate().vector_coordinate(4, 0, 2)).unwrap();
    let mut samples = Vec::new();
    let mut worst_phi: f64 = 0.0;
    let mut round_off = 0;
    let mut iterations = 0;
    let n = ale.n_unknowns();
    let clock = std::time::Instant::now();
    integrate(
        &ale,
        &constraints,
        equilibrium.position.clone(),
        vec![0.0; n],
        &options,
        |s| {
            worst_phi = worst_phi.max(s.constraint_violation);
            round_off += usize::from(s.round_off_limited);
            iterations += s.iterations;
            let k = (s.time / 4.0).round();
            if (s.time - 4.0 * k).abs() < 1e-9 {
                samples.push((
                    0.4 + speed * s.time,
                    s.position[w_unknown],
                    s.strain,
                    s.iterations,
                ));
            }
        },
    )
    .unwrap();
    let seconds = clock.elapsed().as_secs_f64();
    assert_eq!(samples.len(), 6);
    println!(
        "B4: 400 steps, {iterations} Newton iterations in {seconds:.1} s, max |Φ| {worst_phi:.1e}, {round_off} steps at the round-off floor"
    );
    println!("  node    w ALE (m)      w static (m)   error    U ALE (J)      U static (J)   error");
    for (x, w, u, _) in &samples {
        let cols = [0.0, *x, 1.0];
        let model = conventional(&cols, &cols, 4, force);
        let conv = ConstantMass::new(&model, 1000.0).unwrap();
        let stat = solve_static(&conv, &[], 0.0, &LagrangianOptions::default()).unwrap();
        let ws = model_vectors(&model, &stat.position)[4 * 9 + 2];
        let (ew, eu) = ((w - ws) / ws, (u - stat.strain) / stat.strain);
        println!(
            "  {x:.2}  {w:.6e}  {ws:.6e}  {:+.3}%  {u:.6e}  {:.6e}  {:+.3}%",
            100.0 * ew,
            stat.strain,
            100.0 * eu
        );
        assert!(ew.abs() <= 0.01, "deflection at {x}: {w} against {ws}");
        assert!(eu.abs() <= 0.01, "energy at {x}: {u} against {}", stat.strain);
    }
    assert!(worst_phi <= 1e-10);
}
