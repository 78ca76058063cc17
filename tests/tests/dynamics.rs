//! Implicit dynamics (generalized-α, Chung and Hulbert 1993) against closed forms and
//! conservation laws: (a) a cantilever plate released from a small static deflection
//! vibrates at its first eigenfrequency; (b) with ρ∞ = 1 and no damping its energy is
//! conserved over 100 periods; (c) a free plate given a spin and a translation moves as a
//! rigid body and conserves linear and angular momentum (ρ∞ = 1), and with ρ∞ = 0 its strain
//! energy is the physical centripetal stretch, below 1e-10 of its rotational kinetic energy;
//! the energy–momentum scheme does both at once and conserves the energy of a nonlinear
//! vibration to round-off.
use ancf::scene::{BuiltScene, SceneFile};
use ancf_core::interpolation::Functional;
use ancf_core::model::Model;
use ancf_core::system::StaticSystem;
use ancf_solvers::dynamics::{
    integrate, AdaptiveStepping, DynamicsError, DynamicsOptions, Scheme, StepControl,
};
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

/// A cantilever (clamped at x = 0) with a line load `force_per_length` (N/m, −z) on the
/// free edge.
fn cantilever(force_per_length: f64) -> BuiltScene {
    scene(
        2,
        &format!(
            "[[support]]\nat = \"west\"\nkinds = [\"all\"]\n[[load]]\nkind = \"line\"\nat = \"east\"\n\
             force_per_length = [0.0, 0.0, {}]\n",
            -force_per_length
        ),
    )
}

/// The first eigenfrequency (Hz) of `model` about its reference configuration.
fn first_frequency(model: &Model) -> f64 {
    solve_eigen(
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
        .frequency
}

/// The cantilever statically deflected by a line load `force_per_length` on its free edge:
/// its first eigenfrequency `f1` (Hz), the deflected state `d0`, the unknown `tip` of the
/// free corner's deflection and its reference value `w0`.
struct Deflected {
    built: BuiltScene,
    f1: f64,
    d0: Vec<f64>,
    tip: usize,
    w0: f64,
}

impl Deflected {
    fn new(force_per_length: f64) -> Self {
        let built = cantilever(force_per_length);
        let model = &built.model;
        let f1 = first_frequency(model);
        let newton = NewtonOptions {
            residual_tolerance: 1e-10,
            ..Default::default()
        };
        let d0 = solve_static(model, &newton, None).unwrap().unknowns;
        let tip = unknown_of(model, built.mesh.points["ne"], 2);
        let w0 = model.initial_unknowns()[tip];
        Self {
            built,
            f1,
            d0,
            tip,
            w0,
        }
    }
}

/// A release's first eigenfrequency, tip deflection history `(t, w)` and energies `T + W`.
type Release = (f64, Vec<(f64, f64)>, Vec<f64>);

/// A solution's steps, rejected steps and `(smallest, largest)` accepted step.
type Steps = (usize, usize, (f64, f64));

/// The first eigenfrequency, the tip deflection history `(t, w)` and the steps of a run.
type Motion = (f64, Vec<(f64, f64)>, Steps);

/// Static deflection under the load, released at t = 0 (λ(t) = 0), integrated by `scheme`
/// with `ρ∞ = 1`. Returns the first eigenfrequency, the tip deflection history (t, w) and
/// the energies `T + W` of every state.
fn release(
    scheme: Scheme,
    force_per_length: f64,
    steps_per_period: f64,
    periods: f64,
) -> Result<Release, DynamicsError> {
    release_with(scheme, force_per_length, steps_per_period, periods, &|_| {}).map(|(r, _)| r)
}

/// [`release`] with the options changed by `tweak` (after the step and end time are set),
/// also returning the solution's `(steps, rejected steps, step range)`.
fn release_with(
    scheme: Scheme,
    force_per_length: f64,
    steps_per_period: f64,
    periods: f64,
    tweak: &dyn Fn(&mut DynamicsOptions),
) -> Result<(Release, Steps), DynamicsError> {
    let Deflected {
        built,
        f1,
        d0,
        tip,
        w0,
    } = Deflected::new(force_per_length);
    let model = &built.model;
    let mut options = DynamicsOptions {
        scheme,
        time_step: 1.0 / (f1 * steps_per_period),
        end_time: periods / f1,
        spectral_radius: 1.0,
        ..Default::default()
    };
    tweak(&mut options);
    let mut history = Vec::new();
    let mut totals = Vec::new();
    let v0 = vec![0.0; d0.len()];
    let solution = integrate(model, RHO, &d0, &v0, &|_| 0.0, &options, &mut |s, e| {
        history.push((s.time, s.displacement[tip] - w0));
        totals.push(e.kinetic + e.strain);
        StepControl::Continue
    })?;
    let steps = (solution.steps, solution.rejected_steps, solution.step_range);
    Ok(((f1, history, totals), steps))
}

/// (a) Period from the zero crossings of the tip deflection (linear interpolation).
#[test]
fn released_cantilever_vibrates_at_its_first_eigenfrequency() {
    let (f1, history, _) = release(Scheme::GeneralizedAlpha, 1.0, 50.0, 10.0).unwrap();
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
    let (_, _, totals) = release(Scheme::GeneralizedAlpha, 1.0, 20.0, 100.0).unwrap();
    let e0 = totals[0];
    let worst = totals.iter().map(|e| (e - e0).abs() / e0).fold(0.0, f64::max);
    eprintln!(
        "{} steps, initial energy {e0:e} J, largest relative drift {worst:e}",
        totals.len() - 1
    );
    assert!(worst < 1e-3, "energy drift {worst:e}");
}

/// A free 2 × 2 plate with a spin `ω` about a skew axis through its centre and a
/// translation, and the initial momenta `P₀ = m v`, `L₀` and rotational kinetic energy.
struct SpinningPlate {
    built: BuiltScene,
    omega: [f64; 3],
    d0: Vec<f64>,
    v0: Vec<f64>,
    p0: [f64; 3],
    l0: [f64; 3],
    /// `|L₀ − c × P₀|`: the spin part of `L₀`.
    spin: f64,
    rotational: f64,
}

fn norm3(x: [f64; 3]) -> f64 {
    (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt()
}

impl SpinningPlate {
    fn new() -> Self {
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
        let mut plate = Self {
            built,
            omega,
            d0,
            v0,
            p0: [0.0; 3],
            l0: [0.0; 3],
            spin: 0.0,
            rotational: 0.0,
        };
        let model = &plate.built.model;
        let (p0, l0) = model.momentum(RHO, &model.coordinates(&plate.d0), &plate.global(&plate.v0));
        let mass = 1.0 * 1.0 * 0.01 * RHO;
        assert!(
            (norm3(p0) - mass * norm3(translation)).abs() < 1e-12 * norm3(p0),
            "P0 = m v"
        );
        let spin = [
            l0[0] - (centre[1] * p0[2] - centre[2] * p0[1]),
            l0[1] - (centre[2] * p0[0] - centre[0] * p0[2]),
            l0[2] - (centre[0] * p0[1] - centre[1] * p0[0]),
        ];
        plate.rotational = 0.5 * (spin[0] * omega[0] + spin[1] * omega[1] + spin[2] * omega[2]);
        (plate.p0, plate.l0, plate.spin) = (p0, l0, norm3(spin));
        plate
    }

    /// Unknowns to global coordinates (velocities of the supported-free model).
    fn global(&self, u: &[f64]) -> Vec<f64> {
        let model = &self.built.model;
        let mut g = vec![0.0; model.n_coordinates()];
        for (i, x) in u.iter().enumerate() {
            g[model.coordinate_of_unknown(i).unwrap()] = *x;
        }
        g
    }

    /// Integrates `steps` steps of `h` with spectral radius `rho`; returns the largest
    /// `|ΔP|/|P₀|`, `|ΔL|/|L₀|` and strain energy over rotational kinetic energy.
    fn run(&self, h: f64, steps: usize, rho: f64) -> (f64, f64, f64) {
        let (dp, dl, w, _) = self.run_with(Scheme::GeneralizedAlpha, h, steps, rho);
        (dp, dl, w)
    }

    /// [`SpinningPlate::run`] with the given scheme; also returns the largest change of the
    /// energy `T + W` relative to its initial value.
    fn run_with(&self, scheme: Scheme, h: f64, steps: usize, rho: f64) -> (f64, f64, f64, f64) {
        self.run_options(&DynamicsOptions {
            scheme,
            time_step: h,
            end_time: h * steps as f64,
            spectral_radius: rho,
            // Momentum changes by h times the translational and rotational projections of
            // the Newton residual: converge it well below the 1e-10 asserted.
            residual_tolerance: 1e-12,
            ..Default::default()
        })
    }

    /// [`SpinningPlate::run_with`] with all options given.
    fn run_options(&self, options: &DynamicsOptions) -> (f64, f64, f64, f64) {
        let model = &self.built.model;
        let (h, steps, rho, scheme) = (
            options.time_step,
            options.steps(),
            options.spectral_radius,
            options.scheme,
        );
        let (p0, l0) = (self.p0, self.l0);
        let (mut worst_p, mut worst_l, mut worst_w, mut count) = (0.0f64, 0.0f64, 0.0f64, 0);
        let (mut total0, mut worst_e) = (f64::NAN, 0.0f64);
        integrate(model, RHO, &self.d0, &self.v0, &|_| 0.0, options, &mut |s, e| {
            if count == 0 {
                total0 = e.kinetic + e.strain;
            }
            worst_e = worst_e.max((e.kinetic + e.strain - total0).abs() / total0);
            let (p, l) = model.momentum(
                RHO,
                &model.coordinates(&s.displacement),
                &self.global(&s.velocity),
            );
            worst_p = worst_p.max(norm3([p[0] - p0[0], p[1] - p0[1], p[2] - p0[2]]) / norm3(p0));
            worst_l = worst_l.max(norm3([l[0] - l0[0], l[1] - l0[1], l[2] - l0[2]]) / norm3(l0));
            worst_w = worst_w.max(e.strain / self.rotational);
            count += 1;
            StepControl::Continue
        })
        .unwrap();
        assert_eq!(count, steps + 1);
        eprintln!(
            "{scheme:?}, ρ∞ = {rho}, h = {h}: {steps} steps, rotation {:.3} rad: max |ΔP|/|P| = {worst_p:.2e}, \
             max |ΔL|/|L| = {worst_l:.2e} (|L| = {:.3e}, spin part {:.3e}), max W/T_rot = {worst_w:.2e}, \
             max |ΔE|/E = {worst_e:.2e}",
            norm3(self.omega) * h * steps as f64,
            norm3(l0),
            self.spin,
        );
        (worst_p, worst_l, worst_w, worst_e)
    }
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
    let plate = SpinningPlate::new();
    let (dp, dl, w_fine) = plate.run(1e-3, 1000, 1.0);
    assert!(dp < 1e-10, "linear momentum drift {dp:e}");
    assert!(dl < 1e-10, "angular momentum drift {dl:e}");
    assert!(
        w_fine < 1e-6,
        "strain energy / rotational kinetic energy {w_fine:e}"
    );
    let (_, _, w_coarse) = plate.run(2e-3, 500, 1.0);
    assert!(
        w_coarse / w_fine > 8.0,
        "strain energy ratio under step halving {}",
        w_coarse / w_fine
    );
}

/// (c), the strain energy: with ρ∞ = 0 the generalized-α method annihilates the stiff
/// membrane oscillation that the chord defect excites under ρ∞ = 1 (the membrane period of
/// a 0.5 m element of steel is 0.2 ms, below the step), and the strain energy falls to the
/// physical stretch of the spinning plate: below 1e-10 of the rotational kinetic energy
/// (the centripetal stretch gives `W/T ~ (ω R / c)² = 1.6e-10` with `R = 0.7 m`,
/// `c = √(E/ρ)`) and independent of the step (measured 5.1e-11 and 5.0e-11 at `h` = 0.5 and
/// 1 ms; with `ω` ten times larger, 5.0e-9 for steel and 5.0e-11 for `E` a hundred times
/// larger: `W/T = 0.31 (ω R / c)²` throughout).
/// Linear momentum is still conserved to 1e-10; angular momentum is not conserved by the
/// dissipative scheme (its force is evaluated at the α-instant, not at the midpoint of the
/// chord): the drift is second order in `h` (measured 2.0e-9, 4.9e-10 and 1.2e-10 at
/// `h` = 2, 1 and 0.5 ms), so 1e-10 for both needs a momentum-conserving, energy-decaying
/// scheme (Armero & Romero 2001), not generalized-α.
#[test]
fn free_plate_strain_energy_reaches_the_physical_stretch_with_numerical_dissipation() {
    let plate = SpinningPlate::new();
    let (dp, dl_fine, w_fine) = plate.run(5e-4, 1000, 0.0);
    let (_, dl_coarse, w_coarse) = plate.run(1e-3, 1000, 0.0);
    assert!(dp < 1e-10, "linear momentum drift {dp:e}");
    for w in [w_fine, w_coarse] {
        assert!(w < 1e-10, "strain energy / rotational kinetic energy {w:e}");
    }
    // The physical floor, not a discretization error: the same at both steps.
    assert!(
        (w_fine / w_coarse - 1.0).abs() < 0.1,
        "{w_fine:e} vs {w_coarse:e}"
    );
    // Second order in h: the drift falls by about 4 when the step is halved.
    assert!(
        dl_coarse / dl_fine > 3.0 && dl_fine < 2e-10,
        "angular momentum drift {dl_coarse:e} → {dl_fine:e}"
    );
}

/// (c) with the energy–momentum scheme (`scheme = "energy_momentum"`): linear and angular
/// momentum conserved to 1e-10 over 1000 steps *and* the strain energy at the physical
/// stretch, below 1e-10 of the rotational kinetic energy, at once, also at ten times the
/// step (a rotation of one radian): the scheme's force is the discrete gradient of the
/// invariants of the end states, orthogonal to the rotations of the midpoint (no net torque)
/// and free of the chord defect, and `ρ∞ = 0` annihilates the membrane oscillation the
/// spin-up excites. Measured: |ΔP|/|P| = 2.6e-12 and 8.6e-13, |ΔL|/|L| = 1.6e-12 and 4.6e-12,
/// W/T = 2.3e-11 and 2.2e-11 at h = 1 and 10 ms. With `ρ∞ = 1` (no dissipation) the
/// membrane mode keeps oscillating about the stretched state and W/T peaks near four times
/// the static stretch (8.8e-11, `W ∝ (2 u_eq)²`).
#[test]
fn energy_momentum_scheme_conserves_momenta_and_stays_strain_free() {
    let plate = SpinningPlate::new();
    let mut stretch = Vec::new();
    for h in [1e-3, 1e-2] {
        let (dp, dl, w, _) = plate.run_with(Scheme::EnergyMomentum, h, 1000, 0.0);
        assert!(dp < 1e-10, "h = {h}: linear momentum drift {dp:e}");
        assert!(dl < 1e-10, "h = {h}: angular momentum drift {dl:e}");
        assert!(
            w < 1e-10,
            "h = {h}: strain energy / rotational kinetic energy {w:e}"
        );
        stretch.push(w);
    }
    // The physical floor, not a discretization error: the same at both steps.
    assert!(
        (stretch[0] / stretch[1] - 1.0).abs() < 0.1,
        "{:e} vs {:e}",
        stretch[0],
        stretch[1]
    );
}

/// (b) with the energy–momentum scheme and `ρ∞ = 1`: a cantilever released from a large
/// static deflection (tip amplitude 0.30 m on a 1 m plate) vibrates nonlinearly, and `T + W`
/// is conserved to round-off over three periods at 20 steps per period (measured 1.2e-14:
/// the discrete gradient's energy statement `Q̄ · Δd = ΔW`). The midpoint rule of
/// generalized-α at `ρ∞ = 1`, energy conserving only for linear systems, does not survive
/// the same run: its energy grows until Newton fails (measured: in step 34 of 60); the
/// test accepts it either failing or drifting a hundred times more.
#[test]
fn energy_momentum_scheme_conserves_the_energy_of_a_nonlinear_vibration() {
    let (_, history, energies) = release(Scheme::EnergyMomentum, 2e4, 20.0, 3.0).unwrap();
    let drift = |energies: &[f64]| {
        let e0 = energies[0];
        energies.iter().map(|e| (e - e0).abs() / e0).fold(0.0, f64::max)
    };
    let tip = history.iter().fold(0.0f64, |m, (_, w)| m.max(w.abs()));
    let em = drift(&energies);
    eprintln!("energy–momentum: tip amplitude {tip:.3} m, largest relative change of T + W {em:.2e}");
    assert!(tip > 0.25, "the deflection is large: {tip} m");
    assert!(em < 1e-9, "energy–momentum: energy drift {em:e}");
    match release(Scheme::GeneralizedAlpha, 2e4, 20.0, 3.0) {
        Err(e) => eprintln!(
            "generalized-α, ρ∞ = 1: {}",
            &e.message[..e.message.len().min(120)]
        ),
        Ok((_, _, energies)) => {
            let ga = drift(&energies);
            eprintln!("generalized-α, ρ∞ = 1: largest relative change of T + W {ga:.2e}");
            assert!(ga > 100.0 * em, "generalized-α drift {ga:e} against {em:e}");
        }
    }
}

/// Kelvin–Voigt damping in the energy–momentum scheme is objective: its viscous stress acts
/// on the increments of the invariants (`η (∇ψ(A₁) − ∇ψ(A₀))/h`), so the damped spinning
/// plate still conserves angular momentum to 1e-10, where generalized-α's `η K(d) ḋ` (which
/// includes the geometric stiffness, and is not frame-indifferent) does not (measured with
/// `η = 1e-4 s`: |ΔL|/|L| = 1.4e-12 against 4.5e-6). The damping also removes the membrane
/// oscillation without numerical dissipation (`ρ∞ = 1`; W/T = 6.0e-11).
#[test]
fn energy_momentum_kelvin_voigt_damping_conserves_angular_momentum() {
    let plate = SpinningPlate::new();
    let options = |scheme| DynamicsOptions {
        scheme,
        time_step: 1e-3,
        end_time: 1.0,
        spectral_radius: 1.0,
        stiffness_damping: 1e-4,
        residual_tolerance: 1e-12,
        ..Default::default()
    };
    let (dp, dl, w, _) = plate.run_options(&options(Scheme::EnergyMomentum));
    assert!(dp < 1e-10, "linear momentum drift {dp:e}");
    assert!(dl < 1e-10, "angular momentum drift {dl:e}");
    assert!(w < 1e-10, "strain energy / rotational kinetic energy {w:e}");
    let (_, dl_ga, _, _) = plate.run_options(&options(Scheme::GeneralizedAlpha));
    assert!(
        dl_ga > 100.0 * dl,
        "generalized-α with η K ḋ: {dl_ga:e} against {dl:e}"
    );
}

/// The tip deflection of `history` at time `t` (linear interpolation between its states).
fn deflection_at(history: &[(f64, f64)], t: f64) -> f64 {
    let k = history
        .partition_point(|(s, _)| *s < t)
        .clamp(1, history.len() - 1);
    let ((t0, w0), (t1, w1)) = (history[k - 1], history[k]);
    w0 + (w1 - w0) * (t - t0) / (t1 - t0)
}

/// The largest deviation of the tip deflections of `history` from those of `reference` at
/// the same times, relative to the reference's largest deflection.
fn largest_deviation(history: &[(f64, f64)], reference: &[(f64, f64)]) -> f64 {
    let amplitude = reference.iter().fold(0.0f64, |m, (_, w)| m.max(w.abs()));
    history
        .iter()
        .map(|&(t, w)| (w - deflection_at(reference, t)).abs())
        .fold(0.0, f64::max)
        / amplitude
}

/// Adaptive steps (`DynamicsOptions::adaptive`, local error estimate
/// `(β − 1/6) h² (a_{n+1} − a_n)` against the tolerance times the largest excursion): the
/// released cantilever of (a) over three periods with `ρ∞ = 0.8`, against the same
/// integration with 2000 fixed steps per period (its own error `(ωh)²/12 ≈ 8e-7` of the
/// amplitude). A second-order method with `h ∝ tol^{1/3}` has a global error `∝ tol^{2/3}`:
/// a tenth of the tolerance must cut the error by at least 3 (4.6 expected) and take
/// 1.5–3.5 times the steps (`10^{1/3} = 2.15` expected). Measured: 768, 2569 and 5620
/// steps (97, 447 and 617 rejected) and tip errors 1.5e-2, 3.6e-3 and 3.9e-4 of the
/// amplitude for 1e-3, 1e-4 and 1e-5. The estimate also resolves the higher modes the
/// release excites, so it takes smaller steps than the first mode alone would need.
#[test]
fn adaptive_steps_follow_the_tolerance() {
    let rho = |o: &mut DynamicsOptions| o.spectral_radius = 0.8;
    let ((_, reference, _), _) = release_with(Scheme::GeneralizedAlpha, 1.0, 2000.0, 3.0, &rho).unwrap();
    let mut results = Vec::new();
    for tolerance in [1e-3, 1e-4, 1e-5] {
        let ((_, history, _), (steps, rejected, (h_min, h_max))) =
            release_with(Scheme::GeneralizedAlpha, 1.0, 50.0, 3.0, &|o| {
                rho(o);
                o.adaptive = Some(AdaptiveStepping {
                    tolerance,
                    absolute_tolerance: 0.0,
                    min_step: None,
                    max_step: None,
                });
            })
            .unwrap();
        let error = largest_deviation(&history, &reference);
        eprintln!(
            "tolerance {tolerance:e}: {steps} steps ({rejected} rejected), h {h_min:.3e} to {h_max:.3e} s, \
             largest tip error {error:.3e} of the amplitude"
        );
        results.push((steps, error));
    }
    for w in results.windows(2) {
        let ((s0, e0), (s1, e1)) = (w[0], w[1]);
        assert!(
            e1 < e0 / 3.0,
            "error {e0:e} -> {e1:e} for a tenth of the tolerance"
        );
        let more = s1 as f64 / s0 as f64;
        assert!((1.5..3.5).contains(&more), "steps {s0} -> {s1}");
    }
}

/// The cantilever of (a) at rest in its reference configuration under its load from
/// `t = 0` (it vibrates about the static deflection), two periods, `ρ∞ = 0.8`; returns the
/// first eigenfrequency, the tip deflection history and `(steps, rejected, step range)`.
fn suddenly_loaded(tweak: &dyn Fn(&mut DynamicsOptions)) -> Result<Motion, DynamicsError> {
    let built = cantilever(1.0);
    let model = &built.model;
    let f1 = first_frequency(model);
    let tip = unknown_of(model, built.mesh.points["ne"], 2);
    let d0 = model.initial_unknowns();
    let w0 = d0[tip];
    let mut options = DynamicsOptions {
        time_step: 1.0 / (f1 * 50.0),
        end_time: 2.0 / f1,
        spectral_radius: 0.8,
        ..Default::default()
    };
    tweak(&mut options);
    let mut history = Vec::new();
    let v0 = vec![0.0; d0.len()];
    let solution = integrate(model, RHO, &d0, &v0, &|_| 1.0, &options, &mut |s, _| {
        history.push((s.time, s.displacement[tip] - w0));
        StepControl::Continue
    })?;
    Ok((
        f1,
        history,
        (solution.steps, solution.rejected_steps, solution.step_range),
    ))
}

/// A body at rest in its reference configuration has no displacement to measure a relative
/// error against: with `absolute_tolerance = 0` the first step cannot meet the tolerance at
/// any step and the integration stops with an error that names `absolute_tolerance`; with
/// one (1e-10 m against a tip deflection of about 1.4e-5 m) the steps start small and
/// grow, and the motion agrees with 2000 fixed steps per period within 2 % of the amplitude
/// (measured: 1579 steps, 224 rejected, h from 6.7e-6 to 2.4e-4 s, deviation 1.7e-3).
#[test]
fn adaptive_steps_from_rest_need_an_absolute_tolerance() {
    let adaptive = |absolute_tolerance| {
        move |o: &mut DynamicsOptions| {
            o.adaptive = Some(AdaptiveStepping {
                tolerance: 1e-4,
                absolute_tolerance,
                min_step: None,
                max_step: None,
            })
        }
    };
    let error = suddenly_loaded(&adaptive(0.0)).unwrap_err();
    eprintln!("{}", error.message);
    assert!(error.message.contains("absolute_tolerance"), "{}", error.message);
    let (f1, history, (steps, rejected, (h_min, h_max))) = suddenly_loaded(&adaptive(1e-10)).unwrap();
    let (_, reference, _) = suddenly_loaded(&|o| o.time_step = 1.0 / (f1 * 2000.0)).unwrap();
    let deviation = largest_deviation(&history, &reference);
    eprintln!(
        "{steps} steps ({rejected} rejected), h {h_min:.3e} to {h_max:.3e} s, largest tip deviation {deviation:.3e}"
    );
    assert!(h_min < h_max / 4.0, "steps {h_min:e} to {h_max:e}");
    assert!(deviation < 0.02, "deviation {deviation:e}");
}

/// The adaptive options are checked, and each message names the option.
#[test]
fn adaptive_step_options_are_checked() {
    let with = |adaptive: AdaptiveStepping, scheme| DynamicsOptions {
        scheme,
        time_step: 1e-3,
        end_time: 1.0,
        adaptive: Some(adaptive),
        ..Default::default()
    };
    let base = AdaptiveStepping {
        tolerance: 1e-4,
        absolute_tolerance: 0.0,
        min_step: None,
        max_step: None,
    };
    assert!(with(base.clone(), Scheme::GeneralizedAlpha).validate().is_ok());
    for (adaptive, scheme, names) in [
        (base.clone(), Scheme::EnergyMomentum, "generalized_alpha"),
        (
            AdaptiveStepping {
                tolerance: 0.0,
                ..base.clone()
            },
            Scheme::GeneralizedAlpha,
            "adaptive.tolerance",
        ),
        (
            AdaptiveStepping {
                absolute_tolerance: -1.0,
                ..base.clone()
            },
            Scheme::GeneralizedAlpha,
            "absolute_tolerance",
        ),
        (
            AdaptiveStepping {
                min_step: Some(0.0),
                ..base.clone()
            },
            Scheme::GeneralizedAlpha,
            "min_step",
        ),
        (
            AdaptiveStepping {
                max_step: Some(1e-6),
                min_step: Some(1e-5),
                ..base.clone()
            },
            Scheme::GeneralizedAlpha,
            "max_step",
        ),
        (
            AdaptiveStepping {
                max_step: Some(1e-4),
                ..base.clone()
            },
            Scheme::GeneralizedAlpha,
            "time_step",
        ),
    ] {
        let message = with(adaptive, scheme).validate().unwrap_err();
        assert!(message.contains(names), "{message}");
    }
}

/// Generalized-α's corrections with the factorization of an earlier effective tangent
/// (`DynamicsOptions::factorization_reuse`, on by default) are the exact tangent's to 1e-8:
/// the released cantilever (`release_with`, 3 periods at 40 steps per period) takes the same
/// Newton iterations in every step with and without the reuse, its tip history agrees to
/// 1e-9 of the amplitude (the Newton tolerance is 1e-10 of the residual scale), and after
/// the first effective tangent almost every correction saves a factorization.
#[test]
fn factorization_reuse_keeps_the_motion() {
    let Deflected {
        built,
        f1,
        d0,
        tip,
        w0,
    } = Deflected::new(1.0);
    let model = &built.model;
    let v0 = vec![0.0; d0.len()];
    let run = |reuse: bool| {
        let mut options = DynamicsOptions {
            time_step: 1.0 / (f1 * 40.0),
            end_time: 3.0 / f1,
            spectral_radius: 1.0,
            ..Default::default()
        };
        options.factorization_reuse.enabled = reuse;
        let mut history = Vec::new();
        let mut iterations = Vec::new();
        let solution = integrate(model, RHO, &d0, &v0, &|_| 0.0, &options, &mut |s, e| {
            history.push(s.displacement[tip] - w0);
            iterations.push(e.iterations);
            StepControl::Continue
        })
        .unwrap();
        (solution, history, iterations)
    };
    let (with, h_with, it_with) = run(true);
    let (without, h_without, it_without) = run(false);
    assert_eq!(it_with, it_without);
    let amplitude = h_without.iter().fold(0.0_f64, |m, w| m.max(w.abs()));
    let deviation = h_with
        .iter()
        .zip(&h_without)
        .fold(0.0_f64, |m, (a, b)| m.max((a - b).abs()));
    eprintln!(
        "{} steps, {} iterations: {} factorizations without reuse, {} with and {} corrections \
         with an earlier one; tip deviation / amplitude {:.2e}",
        with.steps,
        with.iterations,
        without.factorizations,
        with.factorizations,
        with.held_factorization_solves,
        deviation / amplitude
    );
    assert!(deviation <= 1e-9 * amplitude, "{deviation:e} of {amplitude:e}");
    assert_eq!(without.held_factorization_solves, 0);
    assert_eq!(without.factorizations, 1 + without.iterations);
    assert_eq!(
        with.factorizations + with.held_factorization_solves,
        1 + with.iterations
    );
    assert!(
        with.held_factorization_solves * 10 >= with.iterations * 9,
        "{} of {} corrections reused a factorization",
        with.held_factorization_solves,
        with.iterations
    );
}
