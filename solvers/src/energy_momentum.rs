//! The energy–momentum scheme: implicit dynamics that conserves linear and angular momentum
//! exactly, and the energy exactly or with a controlled objective dissipation (Simo and
//! Tarnow 1992; Gonzalez 2000; the dissipation in the spirit of Armero and Romero 2001).
//!
//! For `M d̈ + C ḋ + r(d, λ(t)) = 0` with the constant ANCF mass matrix a step `d_n → d_{n+1}`
//! is the midpoint kinematics with the *discrete gradient* `Q̄(d_n, d_{n+1})` of the strain
//! energy in place of the internal force:
//!
//! ```text
//! d_{n+1} − d_n = h v̄,          v̄ = ½ (v_n + v_{n+1}),
//! M (v_{n+1} − v_n)/h + c_M M v̄ + Q̄(d_n, d_{n+1}) − λ̄ Q_f − Q₀ = 0,   λ̄ = ½ (λ(t_n) + λ(t_{n+1})),
//! ```
//!
//! with `Q̄` built point by point from the invariants of every energy term
//! ([`ancf_core::system::InertialSystem::discrete_gradient`]): `Q̄ · Δd = W(d_{n+1}) −
//! W(d_n) + D` with the numerical dissipation `D ≥ 0` (for densities convex along the step),
//! and `Q̄` exerts no net force or torque. Hence, without supports, loads and mass damping,
//!
//! * the linear and angular momentum `Σ m_IJ q_I × q̇_J` are conserved *exactly* (to the
//!   Newton tolerance), at any step size and rotation per step;
//! * the energy `T + W` is conserved exactly for `χ = 0` and decreases by `D` per step
//!   otherwise;
//! * a rigid motion of an unstressed body is strain-free in every step (the stress is
//!   evaluated from the end states' strains, not at the midpoint configuration, whose chord
//!   shortens the slopes by `θ²/8` for a rotation `θ` per step).
//!
//! **Dissipation.** The user's `spectral_radius` `ρ∞ ∈ [0, 1]` sets
//! `χ = (1 − ρ∞) / (2 (1 + ρ∞))` (`ρ∞ = 1`: `χ = 0`, energy conserving; `ρ∞ = 0`: `χ = ½`).
//! On a linear mode of frequency `ω` the dissipation is stiffness-proportional damping
//! `χ h K`: the strain (position) component of a mode far above `1/h` is amplified by
//! `(1 − 2χ)/(1 + 2χ) = ρ∞` per step (annihilated for `ρ∞ = 0`), a resolved mode is damped
//! with the ratio `ζ ≈ χ ω h / 2` (first order in `h`: choose `ρ∞` near 1 for accurate
//! vibration), and the velocity component of a very stiff mode is amplified by
//! `≈ 1 − 4/(χ (ω h)²)` (slowly damped; it carries no strain). Kelvin–Voigt damping `η`
//! enters the same objective stress as `χ + η/h` (`η (∇ψ(A₁) − ∇ψ(A₀))/h → η ∇²ψ Ȧ`, the
//! viscous stress of the strain rate, frame-indifferent unlike `η K ḋ`).
//!
//! **Newton** on `d_{n+1}`: the tangent `S = ∂Q̄/∂d_{n+1} + (2/h² + c_M/h) M` is
//! non-symmetric and factored by the sparse `LU` (after the first correction, a correction
//! is solved with the held factorization of an earlier tangent when its refinement
//! contracts, [`DynamicsOptions::factorization_reuse`]); the convergence tests are those of
//! [`crate::dynamics`] (residual against the sizes of its parts, increment against the step,
//! steps limited by round-off accepted only at the residual's round-off floor and counted).
//! Constraints, configuration-dependent loads (moments) and enhanced-assumed-strain elements
//! are refused with an error naming them.

use crate::dynamics::{
    abs_matvec_norm, check_and_set_up, dot, norm, DynamicSolution, DynamicState, DynamicsError,
    DynamicsOptions, StepControl, StepEnergy, StepNewton, ROUND_OFF_FACTOR,
};
use crate::eigen::sparse_matvec;
use crate::linear::{CorrectionPath, LinearMethod, LinearSolverOptions, SparseSymmetricSolver};
use ancf_core::system::InertialSystem;
use std::time::Instant;

/// The dissipation `χ` of a spectral radius (module docs): `(1 − ρ∞) / (2 (1 + ρ∞))`.
pub fn dissipation_of(spectral_radius: f64) -> f64 {
    (1.0 - spectral_radius) / (2.0 * (1.0 + spectral_radius))
}

/// Integrate `M d̈ + C ḋ + r(d, λ(t)) = 0` by the energy–momentum scheme (module docs) from
/// `d(0) = d0`, `ḋ(0) = v0` to `options.end_time`; `observer` sees every state (the initial one
/// first) with its energies. The reported acceleration of a step is `(v_{n+1} − v_n)/h`.
pub fn integrate_energy_momentum<S: InertialSystem>(
    system: &S,
    density: f64,
    d0: &[f64],
    v0: &[f64],
    load_factor: &dyn Fn(f64) -> f64,
    options: &DynamicsOptions,
    observer: &mut dyn FnMut(&DynamicState, &StepEnergy) -> StepControl,
) -> Result<DynamicSolution, DynamicsError> {
    let start = Instant::now();
    let fail = |message: String, time: f64| DynamicsError { message, time };
    let sys_err = |e: ancf_core::system::SystemError, t: f64| fail(e.message, t);
    let (m, q_f) = check_and_set_up(system, density, d0, v0, options)?;
    let n = system.n_unknowns();
    let pattern = system.pattern();
    let h = options.time_step;
    let c_m = options.mass_damping;
    let chi = dissipation_of(options.spectral_radius) + options.stiffness_damping / h;
    // Q₀ = −r(d_ref, 0) (the reference is stress-free).
    let mut r0 = vec![0.0; n];
    system
        .residual(&system.initial_unknowns(), 0.0, &mut r0)
        .map_err(|e| sys_err(e, 0.0))?;
    let q_dead: Vec<f64> = r0.iter().map(|x| -x).collect();
    let mut solver = SparseSymmetricSolver::new(
        pattern,
        LinearSolverOptions {
            method: LinearMethod::Lu,
            ..Default::default()
        },
    )
    .map_err(|e| fail(format!("the symbolic analysis: {e}"), 0.0))?;
    let mut mv = vec![0.0; n];
    let kinetic = |v: &[f64], mv: &mut Vec<f64>| {
        sparse_matvec(pattern, &m, v, mv);
        0.5 * dot(v, mv)
    };
    let mut state = DynamicState {
        time: 0.0,
        displacement: d0.to_vec(),
        velocity: v0.to_vec(),
        acceleration: vec![0.0; n],
    };
    let mut energy = StepEnergy {
        time: 0.0,
        kinetic: kinetic(v0, &mut mv),
        strain: system.energy(d0).map_err(|e| sys_err(e, 0.0))?,
        ..Default::default()
    };
    energy.total = energy.kinetic + energy.strain;
    let mut energies = vec![energy];
    let mut factorizations = 0;
    let mut solution_iterations = 0;
    let mut steps_done = 0;
    let mut round_off_steps = 0;
    let mut worst_floor = 0.0f64;
    let steps = options.steps();
    let finish = |state: DynamicState,
                  energies: Vec<StepEnergy>,
                  steps: usize,
                  iterations: usize,
                  factorizations: usize,
                  round_off: (usize, f64),
                  solver: &SparseSymmetricSolver| {
        let seconds = start.elapsed().as_secs_f64();
        DynamicSolution {
            state,
            energies,
            steps,
            iterations,
            factorizations,
            held_factorization_solves: solver.stats().held_factorization_solves,
            seconds,
            seconds_per_step: seconds / steps.max(1) as f64,
            round_off_limited_steps: round_off.0,
            worst_round_off_residual: round_off.1,
            multipliers: Vec::new(),
            max_constraint_violation: 0.0,
            lu_fallbacks: solver.stats().lu_fallbacks,
            rejected_steps: 0,
            step_range: if steps > 0 {
                (options.time_step, options.time_step)
            } else {
                (0.0, 0.0)
            },
        }
    };
    if observer(&state, &energy) == StepControl::Stop {
        return Ok(finish(state, energies, 0, 0, 0, (0, 0.0), &solver));
    }
    let mut k = vec![0.0; pattern.nnz()];
    let mut s = vec![0.0; pattern.nnz()];
    let mut r = vec![0.0; n];
    let mut res = vec![0.0; n];
    let mut delta = vec![0.0; n];
    let mut v1 = vec![0.0; n];
    let mut cv = vec![0.0; n];
    let mass_factor = 2.0 / (h * h) + c_m / h;
    let reuse_tolerance = options.factorization_reuse.tolerance();
    for step in 0..steps {
        let t0 = state.time;
        let t1 = (step + 1) as f64 * h;
        let lambda_mean = 0.5 * (load_factor(t0) + load_factor(t1));
        let (d_n, v_n) = (&state.displacement, &state.velocity);
        let mut d1: Vec<f64> = (0..n).map(|i| d_n[i] + h * v_n[i]).collect();
        let mut converged = false;
        let mut newton = StepNewton::new();
        let mut inertia = vec![0.0; n];
        while newton.iterations < options.max_iterations {
            for i in 0..n {
                v1[i] = 2.0 * (d1[i] - d_n[i]) / h - v_n[i];
                inertia[i] = (v1[i] - v_n[i]) / h;
            }
            system
                .discrete_gradient(d_n, &d1, chi, lambda_mean, &mut r, Some(&mut k))
                .map_err(|e| sys_err(e, t0))?;
            sparse_matvec(pattern, &m, &inertia, &mut mv);
            let v_mean: Vec<f64> = (0..n).map(|i| 0.5 * (v1[i] + v_n[i])).collect();
            sparse_matvec(pattern, &m, &v_mean, &mut cv);
            for i in 0..n {
                res[i] = mv[i] + c_m * cv[i] + r[i];
            }
            let scale =
                norm(&mv) + c_m * norm(&cv) + norm(&r) + lambda_mean.abs() * norm(&q_f) + norm(&q_dead);
            let res_norm = norm(&res);
            let tests = newton.test(res_norm, scale, &d1, options);
            if tests.residual && newton.iterations > 0 && tests.increment {
                converged = true;
                break;
            }
            if newton.iterations > 0 && tests.round_off {
                // The correction is at the round-off level of d: accepted (and counted) only
                // when the residual is at its round-off floor ε (‖|K| |d|‖ + ‖|M| |a|‖ + ‖r‖).
                let floor = f64::EPSILON
                    * (abs_matvec_norm(pattern, &k, &d1) + abs_matvec_norm(pattern, &m, &inertia) + norm(&r));
                newton.last_floor = (res_norm, floor, scale);
                if res_norm <= ROUND_OFF_FACTOR * floor {
                    round_off_steps += 1;
                    worst_floor = worst_floor.max(res_norm / scale);
                    converged = true;
                    break;
                }
            }
            for (p, sv) in s.iter_mut().enumerate() {
                *sv = k[p] + mass_factor * m[p];
            }
            let rhs: Vec<f64> = res.iter().map(|x| -x).collect();
            // After the first, with the held factorization of an earlier tangent when the
            // refinement contracts ([`DynamicsOptions::factorization_reuse`]).
            let reuse =
                (options.factorization_reuse.enabled && factorizations > 0).then_some(&reuse_tolerance);
            let path = solver
                .solve_new_tangent(&s, &rhs, &mut delta, reuse)
                .map_err(|e| fail(format!("solving the effective system at t = {t1}: {e}"), t0))?;
            if !matches!(path, CorrectionPath::Reused { .. }) {
                factorizations += 1;
            }
            for (d, x) in d1.iter_mut().zip(&delta) {
                *d += x;
            }
            if !newton.corrected(&d1, d_n, &delta) {
                break;
            }
        }
        if !converged {
            return Err(fail(
                newton.failure(&format!("energy–momentum step {}", step + 1), t0, t1, options),
                t0,
            ));
        }
        let iterations = newton.iterations;
        for i in 0..n {
            v1[i] = 2.0 * (d1[i] - d_n[i]) / h - v_n[i];
        }
        solution_iterations += iterations;
        let dd: Vec<f64> = d1.iter().zip(d_n).map(|(a, b)| a - b).collect();
        let work = lambda_mean * dot(&q_f, &dd);
        let strain = system.energy(&d1).map_err(|e| sys_err(e, t1))?;
        // The scheme's dissipation: Q̄·Δd − ΔW, with Q̄ = r + λ̄ Q_f + Q₀ at the converged
        // state (`r` was last evaluated there).
        let prev = *energies.last().unwrap_or(&energy);
        let mut dissipated = (0..n)
            .map(|i| (r[i] + lambda_mean * q_f[i] + q_dead[i]) * dd[i])
            .sum::<f64>()
            - (strain - prev.strain);
        if c_m > 0.0 {
            let v_mean: Vec<f64> = (0..n).map(|i| 0.5 * (v1[i] + v_n[i])).collect();
            dissipated += 2.0 * c_m * kinetic(&v_mean, &mut mv) * h;
        }
        let acceleration: Vec<f64> = (0..n).map(|i| (v1[i] - v_n[i]) / h).collect();
        state = DynamicState {
            time: t1,
            displacement: d1,
            velocity: v1.clone(),
            acceleration,
        };
        let mut e = StepEnergy {
            time: t1,
            kinetic: kinetic(&state.velocity, &mut mv),
            strain,
            external_work: prev.external_work + work,
            dissipated: prev.dissipated + dissipated,
            total: 0.0,
            iterations,
            constraint_violation: 0.0,
        };
        e.total = e.kinetic + e.strain - e.external_work + e.dissipated;
        energies.push(e);
        steps_done += 1;
        if observer(&state, &e) == StepControl::Stop {
            break;
        }
    }
    Ok(finish(
        state,
        energies,
        steps_done,
        solution_iterations,
        factorizations,
        (round_off_steps, worst_floor),
        &solver,
    ))
}
