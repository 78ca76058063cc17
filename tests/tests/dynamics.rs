//! Implicit dynamics (generalized-α, Chung and Hulbert 1993) against closed forms and
//! conservation laws: (a) a cantilever plate released from a small static deflection
//! vibrates at its first eigenfrequency; (b) with ρ∞ = 1 and no damping its energy is
//! conserved over 100 periods; (c) a free plate given a spin and a translation moves as a
//! rigid body and conserves linear and angular momentum.
use ancf::scene::{BuiltScene, SceneFile};
use ancf_core::interpolation::Functional;
use ancf_core::model::Model;
use ancf_core::system::StaticSystem;
use ancf_solvers::dynamics::{integrate, DynamicsOptions, StepControl};
use ancf_solvers::eigen::{solve_eigen, EigenOptions};
use ancf_solvers::{solve_static, NewtonOptions};
use std::path::Path;

const RHO: f64 = 7200.0;

fn scene(n: usize, extra: &str) -> BuiltScene {
    let text = format!(
        "[geometry]\nkind = \"rectangle\"\nlx = 1.0\nly = 1.0\nthickness = 0.01\n[mesh]\nnx = {n}\nny = {n}\n\
         [element]\nvariant = \"shell8\"\nremedy = \"ri-membrane-shear\"\n[material]\nyoung = 2.1e11\npoisson = 0.3\n\
         density = {RHO}\n{extra}"
    );
    SceneFile::parse(Path::new("dynamics.toml"), text)
        .unwrap()
        .build()
        .unwrap()
}

/// The unknown holding component `c` of the position of `node`.
fn unknown_of(model: &Model, node: usize, c: usize) -> usize {
    let v = model.vector_index(node, Functional::new(0, 0, 0)).unwrap();
    (0..model.n_unknowns())
        .find(|&i| model.coordinate_of_unknown(i) == Some(3 * v + c))
        .unwrap()
}

/// A cantilever (clamped at x = 0) with a small line load on the free edge.
fn cantilever() -> BuiltScene {
    scene(
        2,
        "[[support]]\nat = \"west\"\nkinds = [\"all\"]\n[[load]]\nkind = \"line\"\nat = \"east\"\n\
         force_per_length = [0.0, 0.0, -1.0]\n",
    )
}

/// Static deflection under the load, released at t = 0 (λ(t) = 0), integrated with `ρ∞ = 1`.
/// Returns the tip deflection history (t, w) and the energies' totals.
fn release(steps_per_period: f64, periods: f64) -> (f64, Vec<(f64, f64)>, Vec<f64>) {
    let built = cantilever();
    let model = &built.model;
    let f1 = solve_eigen(
        model,
        &model.initial_unknowns(),
        0.0,
        RHO,
        &EigenOptions {
            modes: 1,
            ..Default::default()
        },
    )
    .unwrap()
    .modes[0]
        .frequency;
    let newton = NewtonOptions {
        residual_tolerance: 1e-10,
        ..Default::default()
    };
    let d0 = solve_static(model, &newton, None).unwrap().unknowns;
    let tip = unknown_of(model, built.mesh.points["ne"], 2);
    let w0 = model.initial_unknowns()[tip];
    let options = DynamicsOptions {
        time_step: 1.0 / (f1 * steps_per_period),
        end_time: periods / f1,
        spectral_radius: 1.0,
        ..Default::default()
    };
    let mut history = Vec::new();
    let mut totals = Vec::new();
    let v0 = vec![0.0; d0.len()];
    integrate(model, RHO, &d0, &v0, &|_| 0.0, &options, &mut |s, e| {
        history.push((s.time, s.displacement[tip] - w0));
        totals.push(e.total);
        StepControl::Continue
    })
    .unwrap();
    (f1, history, totals)
}

/// (a) Period from the zero crossings of the tip deflection (linear interpolation).
#[test]
fn released_cantilever_vibrates_at_its_first_eigenfrequency() {
    let (f1, history, _) = release(50.0, 10.0);
    let crossings: Vec<f64> = history
        .windows(2)
        .filter(|w| w[0].1 * w[1].1 < 0.0)
        .map(|w| w[0].0 - w[0].1 * (w[1].0 - w[0].0) / (w[1].1 - w[0].1))
        .collect();
    assert!(crossings.len() >= 19, "{} zero crossings", crossings.len());
    let half_periods = (crossings.len() - 1) as f64;
    let period = 2.0 * (crossings[crossings.len() - 1] - crossings[0]) / half_periods;
    let error = period * f1 - 1.0;
    eprintln!(
        "f1 = {f1} Hz, measured period {period} s, 1/f1 = {} s, error {error:+.3e}",
        1.0 / f1
    );
    // Midpoint-rule period elongation (ωh)²/12 = 1.3e-3 at 50 steps per period.
    assert!(error.abs() < 5e-3, "period error {error:e}");
}

/// (b) Total energy (kinetic + strain) of the free vibration, ρ∞ = 1, no damping.
#[test]
fn undamped_energy_is_conserved_over_100_periods() {
    let (_, _, totals) = release(20.0, 100.0);
    let e0 = totals[0];
    let worst = totals.iter().map(|e| (e - e0).abs() / e0).fold(0.0, f64::max);
    eprintln!(
        "{} steps, initial energy {e0:e} J, largest relative drift {worst:e}",
        totals.len() - 1
    );
    assert!(worst < 1e-3, "energy drift {worst:e}");
}

/// (c) A free plate with a spin about a skew axis and a translation, ρ∞ = 1 (the implicit
/// midpoint rule): linear and angular momentum conserved to 1e-10 over 1000 steps, and the
/// strain energy is the time-discretization defect only. A time-discrete ANCF body cannot
/// stay exactly strain-free while it rotates: every material point moves along a chord
/// within a step, so slopes shorten by `θ²/8` (`θ = |ω| h`), and the spinning body also
/// stretches physically (`(ω R / c)²`); the strain energy is therefore asserted to fall at
/// the fourth order of the chord defect under step halving (ratio ≥ 8 of 16), and to stay
/// below 1e-6 of the rotational kinetic energy at `θ = 1e-4`.
#[test]
fn free_plate_spins_and_translates_rigidly_and_conserves_momentum() {
    let built = scene(2, "");
    let model = &built.model;
    let n = model.n_unknowns();
    let d0 = model.initial_unknowns();
    let q0 = model.reference_coordinates();
    let omega = [0.03, -0.05, 0.08];
    let translation = [0.4, -0.2, 0.3];
    let centre = [0.5, 0.5, 0.0];
    let mut v0 = vec![0.0; n];
    for (i, v) in v0.iter_mut().enumerate() {
        let c = model.coordinate_of_unknown(i).unwrap();
        let (k, a) = (c / 3, c % 3);
        let position = model.nodal_vectors()[k].functional == (0, 0, 0);
        let g: Vec<f64> = (0..3)
            .map(|b| q0[3 * k + b] - if position { centre[b] } else { 0.0 })
            .collect();
        let cross = [
            omega[1] * g[2] - omega[2] * g[1],
            omega[2] * g[0] - omega[0] * g[2],
            omega[0] * g[1] - omega[1] * g[0],
        ];
        *v = cross[a] + if position { translation[a] } else { 0.0 };
    }
    let global = |u: &[f64]| {
        let mut g = vec![0.0; model.n_coordinates()];
        for (i, x) in u.iter().enumerate() {
            g[model.coordinate_of_unknown(i).unwrap()] = *x;
        }
        g
    };
    let (p0, l0) = model.momentum(RHO, &model.coordinates(&d0), &global(&v0));
    let mass = 1.0 * 1.0 * 0.01 * RHO;
    // Spin part of L0: L0 − c × P0.
    let spin = [
        l0[0] - (centre[1] * p0[2] - centre[2] * p0[1]),
        l0[1] - (centre[2] * p0[0] - centre[0] * p0[2]),
        l0[2] - (centre[0] * p0[1] - centre[1] * p0[0]),
    ];
    let norm = |x: [f64; 3]| (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
    let rotational = 0.5 * (spin[0] * omega[0] + spin[1] * omega[1] + spin[2] * omega[2]);
    assert!(
        (norm(p0) - mass * norm(translation)).abs() < 1e-12 * norm(p0),
        "P0 = m v"
    );
    let run = |h: f64, steps: usize| {
        let options = DynamicsOptions {
            time_step: h,
            end_time: h * steps as f64,
            spectral_radius: 1.0,
            // Momentum changes by h times the translational and rotational projections of
            // the Newton residual: converge it well below the 1e-10 asserted.
            residual_tolerance: 1e-12,
            ..Default::default()
        };
        let (mut worst_p, mut worst_l, mut worst_w, mut count) = (0.0f64, 0.0f64, 0.0f64, 0);
        let mut worst_spin = 0.0f64;
        integrate(model, RHO, &d0, &v0, &|_| 0.0, &options, &mut |s, e| {
            let (p, l) = model.momentum(RHO, &model.coordinates(&s.displacement), &global(&s.velocity));
            worst_p = worst_p.max(norm([p[0] - p0[0], p[1] - p0[1], p[2] - p0[2]]) / norm(p0));
            let dl = norm([l[0] - l0[0], l[1] - l0[1], l[2] - l0[2]]);
            worst_l = worst_l.max(dl / norm(l0));
            worst_spin = worst_spin.max(dl / norm(spin));
            worst_w = worst_w.max(e.strain / rotational);
            count += 1;
            StepControl::Continue
        })
        .unwrap();
        assert_eq!(count, steps + 1);
        eprintln!(
            "h = {h}: {steps} steps, rotation {:.3} rad, translation {:.3} m: max |ΔP|/|P| = {worst_p:.2e}, \
             max |ΔL|/|L| = {worst_l:.2e} (|L| = {:.3e}; against the spin part |L − c × P| = {:.3e}: \
             {worst_spin:.2e}), max W/T_rot = {worst_w:.2e}",
            norm(omega) * h * steps as f64,
            norm(translation) * h * steps as f64,
            norm(l0),
            norm(spin),
        );
        (worst_p, worst_l, worst_w)
    };
    let (dp, dl, w_fine) = run(1e-3, 1000);
    assert!(dp < 1e-10, "linear momentum drift {dp:e}");
    assert!(dl < 1e-10, "angular momentum drift {dl:e}");
    assert!(
        w_fine < 1e-6,
        "strain energy / rotational kinetic energy {w_fine:e}"
    );
    let (_, _, w_coarse) = run(2e-3, 500);
    assert!(
        w_coarse / w_fine > 8.0,
        "strain energy ratio under step halving {}",
        w_coarse / w_fine
    );
}
