//! Implicit dynamics: the generalized-α method (Chung and Hulbert 1993) with Newton
//! iterations on the exact tangent.
//!
//! The equations of motion of an ANCF model over its unknowns `d` (thesis eq. 6.22 with
//! inertia) are
//!
//! ```text
//! M d̈ + C ḋ + r(d, λ(t)) = 0,      r(d, λ) = Q_e(d) − λ Q_f − Q_0,
//! ```
//!
//! with the **constant** mass matrix `M = m ⊗ I₃` (thesis eq. 6.13; no centrifugal or
//! Coriolis terms), mass-proportional damping `C = c_M M`, and the load factor `λ(t)` a
//! time function. Generalized-α enforces them at the intermediate instants
//! `x_{n+1−α} = (1 − α) x_{n+1} + α x_n`:
//!
//! ```text
//! M a_{n+1−α_m} + C v_{n+1−α_f} + r(d_{n+1−α_f}, λ(t_{n+1−α_f})) = 0,
//! d_{n+1} = d_n + h v_n + h² ((½ − β) a_n + β a_{n+1}),
//! v_{n+1} = v_n + h ((1 − γ) a_n + γ a_{n+1}),
//! ```
//!
//! with, for the user's spectral radius at infinite frequency `ρ∞ ∈ [0, 1]`,
//! `α_m = (2ρ∞ − 1)/(ρ∞ + 1)`, `α_f = ρ∞/(ρ∞ + 1)`, `γ = ½ − α_m + α_f`,
//! `β = ¼ (1 − α_m + α_f)²` (second order, unconditionally stable, high frequencies damped
//! to `ρ∞`). For `ρ∞ = 1` this is the implicit midpoint rule, which conserves linear and
//! angular momentum exactly (they are linear and quadratic invariants) and the energy of
//! linear systems.
//!
//! Newton on `d_{n+1}`: the tangent of the equations divided by `1 − α_f` is
//!
//! ```text
//! S = K(d_{n+1−α_f}) + γ/(β h) C + (1 − α_m)/((1 − α_f) β h²) M,
//! ```
//!
//! with `K` the exact AD tangent; `S` has the tangent's sparsity pattern, its symbolic
//! analysis is done once. A step converges when both the residual
//! `‖R‖ ≤ residual_tolerance · (‖M a‖ + ‖C v‖ + ‖r‖ + ‖λ Q_f‖)` (all at the α-instants) and
//! the increment `‖Δd‖ ≤ increment_tolerance · ‖d_{n+1} − d_n‖` hold; a step whose
//! correction has reached round-off (`‖Δd‖ ≤ 4 ε ‖d‖` or `≤ 1e-13 ‖d_{n+1} − d_n‖`, or no
//! longer shrinking while below `1e-8 ‖d_{n+1} − d_n‖`) is accepted only if its residual is at its round-off floor, and
//! counted ([`DynamicSolution::round_off_limited_steps`]);
//! otherwise the integration stops with an error naming the time.

use crate::eigen::sparse_matvec;
use crate::linear::{LinearSolverOptions, SparseSymmetricSolver};
use ancf_core::system::InertialSystem;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::time::Instant;

/// Options of [`integrate`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DynamicsOptions {
    /// Time step `h` (s).
    pub time_step: f64,
    /// End time (s) (the integration starts at `t = 0`).
    pub end_time: f64,
    /// Spectral radius at infinite frequency `ρ∞ ∈ [0, 1]` (1: no numerical dissipation,
    /// the midpoint rule; default 0.9).
    pub spectral_radius: f64,
    /// Mass-proportional (Rayleigh) damping `C = c_M M` [1/s] (default 0).
    pub mass_damping: f64,
    /// Newton iterations per step before giving up (default 25).
    pub max_iterations: usize,
    /// Relative residual tolerance (default 1e-10).
    pub residual_tolerance: f64,
    /// Relative increment tolerance (default 1e-10).
    pub increment_tolerance: f64,
}

impl Default for DynamicsOptions {
    fn default() -> Self {
        Self {
            time_step: 1e-3,
            end_time: 1.0,
            spectral_radius: 0.9,
            mass_damping: 0.0,
            max_iterations: 25,
            residual_tolerance: 1e-10,
            increment_tolerance: 1e-10,
        }
    }
}

impl DynamicsOptions {
    /// Checks the values; the message names the option.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.time_step.is_finite() && self.time_step > 0.0) {
            return Err(format!("time_step = {}: must be positive", self.time_step));
        }
        if !(self.end_time.is_finite() && self.end_time > 0.0) {
            return Err(format!("end_time = {}: must be positive", self.end_time));
        }
        if !(0.0..=1.0).contains(&self.spectral_radius) {
            return Err(format!(
                "spectral_radius = {}: must lie in [0, 1]",
                self.spectral_radius
            ));
        }
        if !(self.mass_damping.is_finite() && self.mass_damping >= 0.0) {
            return Err(format!(
                "mass_damping = {}: must be non-negative",
                self.mass_damping
            ));
        }
        if self.max_iterations == 0 {
            return Err("max_iterations = 0: must be at least 1".into());
        }
        for (name, v) in [
            ("residual_tolerance", self.residual_tolerance),
            ("increment_tolerance", self.increment_tolerance),
        ] {
            if !(v.is_finite() && v > 0.0 && v < 1.0) {
                return Err(format!("{name} = {v}: must lie in (0, 1)"));
            }
        }
        Ok(())
    }

    /// Number of steps: `⌈end_time / time_step⌉` (fixed steps `h`; the last one ends at
    /// `steps · h ≥ end_time`).
    pub fn steps(&self) -> usize {
        (self.end_time / self.time_step - 1e-9).ceil().max(1.0) as usize
    }
}

/// The generalized-α parameters of a spectral radius (Chung and Hulbert 1993, eq. 25).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GeneralizedAlpha {
    /// `α_m = (2ρ∞ − 1)/(ρ∞ + 1)`.
    pub alpha_m: f64,
    /// `α_f = ρ∞/(ρ∞ + 1)`.
    pub alpha_f: f64,
    /// `γ = ½ − α_m + α_f`.
    pub gamma: f64,
    /// `β = ¼ (1 − α_m + α_f)²`.
    pub beta: f64,
}

impl GeneralizedAlpha {
    /// The parameters for `ρ∞`.
    pub fn new(rho_inf: f64) -> Self {
        let alpha_m = (2.0 * rho_inf - 1.0) / (rho_inf + 1.0);
        let alpha_f = rho_inf / (rho_inf + 1.0);
        Self {
            alpha_m,
            alpha_f,
            gamma: 0.5 - alpha_m + alpha_f,
            beta: 0.25 * (1.0 - alpha_m + alpha_f).powi(2),
        }
    }
}

/// The state at one instant.
#[derive(Clone, Debug, Default, Serialize)]
pub struct DynamicState {
    /// Time (s).
    pub time: f64,
    /// Unknowns `d`.
    #[serde(skip)]
    pub displacement: Vec<f64>,
    /// Velocities `ḋ`.
    #[serde(skip)]
    pub velocity: Vec<f64>,
    /// Accelerations `d̈` (the generalized-α acceleration variable).
    #[serde(skip)]
    pub acceleration: Vec<f64>,
}

/// Energies and iteration count after a step.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct StepEnergy {
    /// Time (s).
    pub time: f64,
    /// Kinetic energy `½ vᵀ M v`.
    pub kinetic: f64,
    /// Strain energy `W(d)`.
    pub strain: f64,
    /// Work of the loads `∫ λ Q_f · dd` (trapezoidal per step).
    pub external_work: f64,
    /// Energy dissipated by the damping `∫ vᵀ C v dt` (midpoint per step).
    pub dissipated: f64,
    /// `kinetic + strain − external_work + dissipated` (constant without numerical
    /// dissipation).
    pub total: f64,
    /// Newton iterations of the step (0 for the initial state).
    pub iterations: usize,
}

/// The outcome of [`integrate`].
#[derive(Clone, Debug, Serialize)]
pub struct DynamicSolution {
    /// The final state.
    #[serde(skip)]
    pub state: DynamicState,
    /// Energies of the initial state and after every step.
    pub energies: Vec<StepEnergy>,
    /// Steps taken.
    pub steps: usize,
    /// Newton iterations, all steps.
    pub iterations: usize,
    /// Numeric factorizations (mass matrix once, then one per Newton iteration).
    pub factorizations: usize,
    /// Wall time (s).
    pub seconds: f64,
    /// Wall time per step (s).
    pub seconds_per_step: f64,
    /// Steps accepted at the residual's round-off floor (the Newton correction at the
    /// round-off level of `d`, the residual within [`ROUND_OFF_FACTOR`] of
    /// `ε (‖|K| |d|‖ + ‖|M| |a|‖ + ‖r‖)`) above `residual_tolerance`.
    pub round_off_limited_steps: usize,
    /// The largest relative residual of those steps.
    pub worst_round_off_residual: f64,
}

/// A step whose Newton correction is at round-off is accepted when its residual is within
/// this factor of the estimated round-off floor.
pub const ROUND_OFF_FACTOR: f64 = 10.0;

/// `‖ |A| |x| ‖₂`: the size of the rounding errors of `A x`, divided by `ε`.
fn abs_matvec_norm(pattern: &ancf_core::system::SparsityPattern, values: &[f64], x: &[f64]) -> f64 {
    (0..pattern.n)
        .map(|i| {
            (pattern.row_ptr[i]..pattern.row_ptr[i + 1])
                .map(|p| (values[p] * x[pattern.col_idx[p]]).abs())
                .sum::<f64>()
                .powi(2)
        })
        .sum::<f64>()
        .sqrt()
}

/// A dynamics failure: what, and at which time.
#[derive(Clone, Debug, PartialEq)]
pub struct DynamicsError {
    /// What failed and why.
    pub message: String,
    /// The time of the last completed step (s).
    pub time: f64,
}

impl fmt::Display for DynamicsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} (last completed step at t = {} s)", self.message, self.time)
    }
}

impl std::error::Error for DynamicsError {}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// What the observer may answer after each step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StepControl {
    /// Go on.
    Continue,
    /// Stop after this step (e.g. on Ctrl-C); the solution ends at this state.
    Stop,
}

/// Integrate `M d̈ + C ḋ + r(d, λ(t)) = 0` from `d(0) = d0`, `ḋ(0) = v0` to
/// `options.end_time` (see the module docs). `load_factor` gives `λ(t)`; `observer` sees
/// every state (the initial one first) with its energies.
pub fn integrate<S: InertialSystem>(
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
    options.validate().map_err(|m| fail(m, 0.0))?;
    let n = system.n_unknowns();
    if d0.len() != n || v0.len() != n {
        return Err(fail(
            format!(
                "initial state has {} displacements and {} velocities for {n} unknowns",
                d0.len(),
                v0.len()
            ),
            0.0,
        ));
    }
    if let Some(i) = d0.iter().chain(v0).position(|x| !x.is_finite()) {
        return Err(fail(format!("initial state entry {i} is not finite"), 0.0));
    }
    let pattern = system.pattern();
    let mut m = vec![0.0; pattern.nnz()];
    system
        .mass_values(density, &mut m)
        .map_err(|e| fail(e.message, 0.0))?;
    let c_m = options.mass_damping;
    let ga = GeneralizedAlpha::new(options.spectral_radius);
    let h = options.time_step;
    let sys_err = |e: ancf_core::system::SystemError, t: f64| fail(e.message, t);
    // Load vector Q_f = r(d, 0) − r(d, 1) over the unknowns.
    let mut r0 = vec![0.0; n];
    let mut r1 = vec![0.0; n];
    system.residual(d0, 0.0, &mut r0).map_err(|e| sys_err(e, 0.0))?;
    system.residual(d0, 1.0, &mut r1).map_err(|e| sys_err(e, 0.0))?;
    let q_f: Vec<f64> = r0.iter().zip(&r1).map(|(a, b)| a - b).collect();
    // Initial acceleration: M a0 = −C v0 − r(d0, λ(0)).
    let mut solver = SparseSymmetricSolver::new(pattern, LinearSolverOptions::default())
        .map_err(|e| fail(format!("the symbolic analysis: {e}"), 0.0))?;
    solver
        .factorize(&m)
        .map_err(|e| fail(format!("factorizing the mass matrix: {e}"), 0.0))?;
    let mut factorizations = 1;
    let lambda0 = load_factor(0.0);
    system
        .residual(d0, lambda0, &mut r0)
        .map_err(|e| sys_err(e, 0.0))?;
    let mut mv = vec![0.0; n];
    sparse_matvec(pattern, &m, v0, &mut mv);
    let rhs: Vec<f64> = r0.iter().zip(&mv).map(|(r, v)| -r - c_m * v).collect();
    let mut a0 = vec![0.0; n];
    solver
        .solve(&rhs, &mut a0)
        .map_err(|e| fail(format!("the initial acceleration: {e}"), 0.0))?;
    let kinetic = |v: &[f64], mv: &mut Vec<f64>| {
        sparse_matvec(pattern, &m, v, mv);
        0.5 * dot(v, mv)
    };
    let mut state = DynamicState {
        time: 0.0,
        displacement: d0.to_vec(),
        velocity: v0.to_vec(),
        acceleration: a0,
    };
    let mut energy = StepEnergy {
        time: 0.0,
        kinetic: kinetic(v0, &mut mv),
        strain: system.energy(d0).map_err(|e| sys_err(e, 0.0))?,
        ..Default::default()
    };
    energy.total = energy.kinetic + energy.strain;
    let mut energies = vec![energy];
    let mut solution_iterations = 0;
    let steps = options.steps();
    if observer(&state, &energy) == StepControl::Stop {
        return Ok(DynamicSolution {
            state,
            energies,
            steps: 0,
            iterations: 0,
            factorizations,
            seconds: start.elapsed().as_secs_f64(),
            seconds_per_step: 0.0,
            round_off_limited_steps: 0,
            worst_round_off_residual: 0.0,
        });
    }
    let mut k = vec![0.0; pattern.nnz()];
    let mut s = vec![0.0; pattern.nnz()];
    let mut r = vec![0.0; n];
    let mut res = vec![0.0; n];
    let mut delta = vec![0.0; n];
    let mut d_mid = vec![0.0; n];
    let mut cv = vec![0.0; n];
    let mut steps_done = 0;
    let mut round_off_steps = 0;
    let mut worst_floor = 0.0f64;
    let mass_factor = (1.0 - ga.alpha_m) / ((1.0 - ga.alpha_f) * ga.beta * h * h);
    let damping_factor = ga.gamma / (ga.beta * h);
    for step in 0..steps {
        let t0 = state.time;
        let t1 = (step + 1) as f64 * h;
        let lambda_mid = load_factor((1.0 - ga.alpha_f) * t1 + ga.alpha_f * t0);
        let (d_n, v_n, a_n) = (&state.displacement, &state.velocity, &state.acceleration);
        // Predictor: constant velocity, d_{n+1} = d_n + h v_n (the acceleration variable of
        // stiff, undamped components oscillates from step to step and predicts poorly).
        let mut d1: Vec<f64> = (0..n).map(|i| d_n[i] + h * v_n[i]).collect();
        let mut a1 = vec![0.0; n];
        let mut v1 = vec![0.0; n];
        let mut converged = false;
        let mut iterations = 0;
        let mut last = (f64::NAN, f64::NAN);
        let mut last_floor = (f64::NAN, f64::NAN, f64::NAN);
        let mut previous_increment = f64::INFINITY;
        let mut trace: Vec<(f64, f64)> = Vec::new();
        while iterations < options.max_iterations {
            for i in 0..n {
                a1[i] = (d1[i] - d_n[i] - h * v_n[i]) / (ga.beta * h * h) - (0.5 / ga.beta - 1.0) * a_n[i];
                v1[i] = v_n[i] + h * ((1.0 - ga.gamma) * a_n[i] + ga.gamma * a1[i]);
                d_mid[i] = (1.0 - ga.alpha_f) * d1[i] + ga.alpha_f * d_n[i];
            }
            system
                .residual_and_tangent(&d_mid, lambda_mid, &mut r, &mut k)
                .map_err(|e| sys_err(e, t0))?;
            let a_mid: Vec<f64> = (0..n)
                .map(|i| (1.0 - ga.alpha_m) * a1[i] + ga.alpha_m * a_n[i])
                .collect();
            let v_mid: Vec<f64> = (0..n)
                .map(|i| (1.0 - ga.alpha_f) * v1[i] + ga.alpha_f * v_n[i])
                .collect();
            sparse_matvec(pattern, &m, &a_mid, &mut mv);
            sparse_matvec(pattern, &m, &v_mid, &mut cv);
            for i in 0..n {
                res[i] = mv[i] + c_m * cv[i] + r[i];
            }
            let scale = norm(&mv) + c_m * norm(&cv) + norm(&r) + lambda_mid.abs() * norm(&q_f);
            let res_norm = norm(&res);
            trace.push((res_norm / scale, last.1));
            let res_ok = res_norm <= options.residual_tolerance * scale || res_norm == 0.0;
            // Round-off: the correction is at the rounding level of d, or it has stopped
            // shrinking (Newton's quadratic convergence lost) while negligible against the step.
            let stagnant = last.1 >= 0.5 * previous_increment && last.1 <= 1e-8 * last.0;
            let at_round_off =
                last.1 <= 4.0 * f64::EPSILON * norm(&d1) || last.1 <= 1e-13 * last.0 || stagnant;
            let increment_ok = last.1 <= options.increment_tolerance * last.0 || at_round_off;
            if res_ok && iterations > 0 && increment_ok {
                converged = true;
                break;
            }
            if iterations > 0 && at_round_off {
                // The correction is at the round-off level of d: the residual cannot fall
                // further. Accepted (and counted) only when it is at its round-off floor
                // ε (‖|K| |d|‖ + ‖|M| |a|‖ + ‖|r|‖), never above.
                let floor = f64::EPSILON
                    * (abs_matvec_norm(pattern, &k, &d_mid)
                        + abs_matvec_norm(pattern, &m, &a_mid)
                        + norm(&r));
                last_floor = (res_norm, floor, scale);
                if res_norm <= ROUND_OFF_FACTOR * floor {
                    round_off_steps += 1;
                    worst_floor = worst_floor.max(res_norm / scale);
                    converged = true;
                    break;
                }
            }
            if res_norm == 0.0 {
                converged = true;
                break;
            }
            for (p, sv) in s.iter_mut().enumerate() {
                *sv = k[p] + (mass_factor + c_m * damping_factor) * m[p];
            }
            solver
                .factorize(&s)
                .map_err(|e| fail(format!("factorizing the effective tangent at t = {t1}: {e}"), t0))?;
            factorizations += 1;
            let rhs: Vec<f64> = res.iter().map(|x| -x / (1.0 - ga.alpha_f)).collect();
            solver
                .solve(&rhs, &mut delta)
                .map_err(|e| fail(format!("solving the effective system at t = {t1}: {e}"), t0))?;
            for (d, x) in d1.iter_mut().zip(&delta) {
                *d += x;
            }
            iterations += 1;
            previous_increment = last.1;
            let step_size: f64 = d1
                .iter()
                .zip(d_n)
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f64>()
                .sqrt();
            last = (step_size, norm(&delta));
            if !last.1.is_finite() {
                break;
            }
            if last.1 == 0.0 && res_ok {
                converged = true;
                break;
            }
        }
        if !converged {
            return Err(fail(
                format!(
                    "Newton did not converge in step {} (t = {t0} → {t1}) within {} iterations \
                     (last increment {:.3e} of a step of {:.3e}; residual {:.3e}, round-off floor {:.3e}, \
                     scale {:.3e}; relative residual and increment per iteration {:?}); reduce time_step",
                    step + 1,
                    options.max_iterations,
                    last.1,
                    last.0,
                    last_floor.0,
                    last_floor.1,
                    last_floor.2,
                    trace
                ),
                t0,
            ));
        }
        // Final kinematics at the converged d1.
        for i in 0..n {
            a1[i] = (d1[i] - d_n[i] - h * v_n[i]) / (ga.beta * h * h) - (0.5 / ga.beta - 1.0) * a_n[i];
            v1[i] = v_n[i] + h * ((1.0 - ga.gamma) * a_n[i] + ga.gamma * a1[i]);
        }
        solution_iterations += iterations;
        let lambda0 = load_factor(t0);
        let lambda1 = load_factor(t1);
        let dd: Vec<f64> = d1.iter().zip(d_n).map(|(a, b)| a - b).collect();
        let work = 0.5 * (lambda0 + lambda1) * dot(&q_f, &dd);
        let v_half: Vec<f64> = v1.iter().zip(v_n).map(|(a, b)| 0.5 * (a + b)).collect();
        let dissipated = if c_m > 0.0 {
            2.0 * c_m * kinetic(&v_half, &mut mv) * h
        } else {
            0.0
        };
        state = DynamicState {
            time: t1,
            displacement: d1,
            velocity: v1,
            acceleration: a1,
        };
        let prev = *energies.last().unwrap_or(&energy);
        let mut e = StepEnergy {
            time: t1,
            kinetic: kinetic(&state.velocity, &mut mv),
            strain: system.energy(&state.displacement).map_err(|e| sys_err(e, t1))?,
            external_work: prev.external_work + work,
            dissipated: prev.dissipated + dissipated,
            total: 0.0,
            iterations,
        };
        e.total = e.kinetic + e.strain - e.external_work + e.dissipated;
        energies.push(e);
        steps_done += 1;
        if observer(&state, &e) == StepControl::Stop {
            break;
        }
    }
    let seconds = start.elapsed().as_secs_f64();
    Ok(DynamicSolution {
        state,
        energies,
        steps: steps_done,
        iterations: solution_iterations,
        factorizations,
        seconds,
        seconds_per_step: seconds / steps_done.max(1) as f64,
        round_off_limited_steps: round_off_steps,
        worst_round_off_residual: worst_floor,
    })
}
