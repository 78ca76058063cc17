//! Statics and implicit dynamics of systems with coordinate-dependent inertia
//! ([`LagrangianSystem`]: the ALE-ANCF plate of thesis Section 7), with constraints.
//!
//! **Dynamics.** The generalized-α method in the form of Arnold and Brüls (*Multibody
//! System Dynamics* 18, 2007) for `R(q, q̇, q̈, t) + Φ_qᵀ λ = 0`, `Φ(q, t) = 0` (thesis
//! eq. 7.35, 7.37): the equations hold at `t_{n+1}` with the true acceleration `q̈`, and an
//! acceleration-like variable `a` carries the method,
//!
//! ```text
//! (1 − α_m) a_{n+1} + α_m a_n = (1 − α_f) q̈_{n+1} + α_f q̈_n,
//! q_{n+1} = q_n + h q̇_n + h² ((½ − β) a_n + β a_{n+1}),
//! q̇_{n+1} = q̇_n + h ((1 − γ) a_n + γ a_{n+1}),
//! ```
//!
//! with the parameters of [`GeneralizedAlpha`] for the user's `ρ∞` (second order,
//! unconditionally stable for linear problems; `ρ∞ = 1` conserves the energy of linear
//! systems). Newton on `q_{n+1}` with the exact Jacobians of `R` (by AD, from the system)
//! and the constraint Jacobian (by AD, [`ConstraintEquations`]):
//!
//! ```text
//! S = ∂R/∂q + γ/(β h) ∂R/∂q̇ + (1 − α_m)/((1 − α_f) β h²) ∂R/∂q̈ + Σ λ_i Φ_i,qq,
//! [ S     s Φ_qᵀ ] [Δq]     [ R + Φ_qᵀ λ ]
//! [ s Φ_q  0     ] [Δμ] = − [ s Φ        ],    λ = s μ,
//! ```
//!
//! scaled by `s` (the mean diagonal of `S`) so that the saddle-point matrix is balanced
//! (index-3, Bauchau–Bottasso–Cardona scaling), solved densely by LU with partial pivoting
//! (these systems have a few hundred unknowns). A step converges when
//! `‖R + Φ_qᵀ λ‖ ≤ residual_tolerance · (force scale + ‖Φ_qᵀ λ‖)` or the residual is at its
//! round-off floor (counted), and `‖Φ‖∞ ≤ constraint_tolerance`.
//!
//! **Statics** ([`solve_static`]): the same Newton iteration with `q̇ = q̈ = 0`.
//!
//! The initial acceleration solves `M q̈₀ = −R(q₀, q̇₀, 0)` with `Φ_q q̈₀ = −Φ_qq[q̇₀, q̇₀]`
//! (constraints whose second time derivative vanishes at `t = 0`, as for motions at
//! constant speed).

use crate::dynamics::GeneralizedAlpha;
use ancf_core::constraint::{Constraint, ConstraintEquations};
use ancf_core::lagrangian::LagrangianSystem;
use nalgebra::{DMatrix, DVector};
use serde::{Deserialize, Serialize};
use std::fmt;

/// Options of [`integrate`] and [`solve_static`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LagrangianOptions {
    /// Time step `h` (s).
    pub time_step: f64,
    /// End time (s).
    pub end_time: f64,
    /// Spectral radius at infinite frequency `ρ∞ ∈ [0, 1]` (default 0.9).
    pub spectral_radius: f64,
    /// Newton iterations per step before giving up (default 25).
    pub max_iterations: usize,
    /// Relative residual tolerance (default 1e-8).
    pub residual_tolerance: f64,
    /// Largest accepted `‖Φ‖∞` (default 1e-10, in the constraints' units).
    pub constraint_tolerance: f64,
}

impl Default for LagrangianOptions {
    fn default() -> Self {
        Self {
            time_step: 1e-2,
            end_time: 1.0,
            spectral_radius: 0.9,
            max_iterations: 25,
            residual_tolerance: 1e-8,
            constraint_tolerance: 1e-10,
        }
    }
}

impl LagrangianOptions {
    /// Checks the values; the message names the option.
    pub fn validate(&self) -> Result<(), String> {
        let positive = |name: &str, x: f64| {
            if x.is_finite() && x > 0.0 {
                Ok(())
            } else {
                Err(format!("{name} = {x}: must be positive"))
            }
        };
        positive("time_step", self.time_step)?;
        positive("end_time", self.end_time)?;
        positive("residual_tolerance", self.residual_tolerance)?;
        positive("constraint_tolerance", self.constraint_tolerance)?;
        if !(0.0..=1.0).contains(&self.spectral_radius) {
            return Err(format!(
                "spectral_radius = {}: must lie in [0, 1]",
                self.spectral_radius
            ));
        }
        if self.max_iterations == 0 {
            return Err("max_iterations must be at least 1".into());
        }
        Ok(())
    }
}

/// A state of the integration.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LagrangianState {
    /// Time (s).
    pub time: f64,
    /// Unknowns `q`.
    pub position: Vec<f64>,
    /// Velocities `q̇`.
    pub velocity: Vec<f64>,
    /// Accelerations `q̈`.
    pub acceleration: Vec<f64>,
    /// Lagrange multipliers `λ` (constraint forces `−Φ_qᵀ λ`).
    pub multipliers: Vec<f64>,
    /// Kinetic energy.
    pub kinetic: f64,
    /// Strain energy.
    pub strain: f64,
    /// `‖Φ(q, t)‖∞`.
    pub constraint_violation: f64,
    /// Newton iterations of the step (or of the static solve).
    pub iterations: usize,
    /// Relative residual at acceptance.
    pub residual: f64,
    /// Whether the step was accepted at its round-off floor above the tolerance.
    pub round_off_limited: bool,
}

/// A failure, naming the cause and the time.
#[derive(Clone, Debug, PartialEq)]
pub struct LagrangianError {
    /// What failed.
    pub message: String,
    /// Time of the last completed state (s).
    pub time: f64,
}

impl fmt::Display for LagrangianError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} (last completed state at t = {} s)",
            self.message, self.time
        )
    }
}

impl std::error::Error for LagrangianError {}

fn norm(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum::<f64>().sqrt()
}

/// Constraint values, Jacobian (dense `n_eq × n`) and weighted Hessian.
struct Constraints<'a> {
    list: &'a [Box<dyn Constraint>],
    n_eq: usize,
}

impl<'a> Constraints<'a> {
    fn new(list: &'a [Box<dyn Constraint>], n: usize) -> Result<Self, String> {
        for c in list {
            if let Some(&k) = c.coordinates().iter().find(|&&k| k >= n) {
                return Err(format!("{}: unknown {k} does not exist ({n} unknowns)", c.name()));
            }
        }
        Ok(Self {
            list,
            n_eq: list.iter().map(|c| c.n_equations()).sum(),
        })
    }

    /// `Φ`, dense `Φ_q`.
    fn evaluate(&self, q: &[f64], t: f64) -> (Vec<f64>, DMatrix<f64>) {
        let n = q.len();
        let mut phi = vec![0.0; self.n_eq];
        let mut jac = DMatrix::zeros(self.n_eq, n);
        let mut row = 0;
        for c in self.list {
            let coords = c.coordinates();
            let x: Vec<f64> = coords.iter().map(|&k| q[k]).collect();
            let ne = c.n_equations();
            let mut p = vec![0.0; ne];
            let mut j = vec![0.0; ne * coords.len()];
            c.jacobian(&x, t, &mut p, &mut j);
            for e in 0..ne {
                phi[row + e] = p[e];
                for (a, &k) in coords.iter().enumerate() {
                    jac[(row + e, k)] += j[e * coords.len() + a];
                }
            }
            row += ne;
        }
        (phi, jac)
    }

    /// Adds `Σ_i w_i ∂²Φ_i/∂q²` to `s`.
    fn add_hessian(&self, q: &[f64], t: f64, w: &[f64], s: &mut DMatrix<f64>) {
        let mut row = 0;
        for c in self.list {
            let ne = c.n_equations();
            if !c.is_linear() {
                let coords = c.coordinates();
                let x: Vec<f64> = coords.iter().map(|&k| q[k]).collect();
                let mut h = vec![0.0; coords.len() * coords.len()];
                c.weighted_hessian(&x, t, &w[row..row + ne], &mut h);
                for (a, &ka) in coords.iter().enumerate() {
                    for (b, &kb) in coords.iter().enumerate() {
                        s[(ka, kb)] += h[a * coords.len() + b];
                    }
                }
            }
            row += ne;
        }
    }
}

fn inf_norm(x: &[f64]) -> f64 {
    x.iter().fold(0.0_f64, |m, v| m.max(v.abs()))
}

/// The round-off floor of a residual `R(q)` with stiffness `k` (dense `n × n`):
/// `10 ε ‖|K| |q|‖ √n`, the size of the rounding errors of the internal forces.
fn round_off_floor(k: &[f64], q: &[f64]) -> f64 {
    let n = q.len();
    10.0 * f64::EPSILON
        * (0..n)
            .map(|i| (0..n).map(|j| (k[i * n + j] * q[j]).abs()).sum::<f64>().powi(2))
            .sum::<f64>()
            .sqrt()
        * (n as f64).sqrt()
}

/// One Newton solve of `R(q, v(q), q̈(q), t) + Φ_qᵀ λ = 0`, `Φ(q, t) = 0`, where the
/// velocity and acceleration follow `q` linearly with slopes `dv` and `da` (0 for statics).
struct Stage<'a> {
    velocity: &'a dyn Fn(&[f64]) -> Vec<f64>,
    acceleration: &'a dyn Fn(&[f64]) -> Vec<f64>,
    dv: f64,
    da: f64,
}

/// Newton's result: `q`, `λ`, iterations, relative residual, round-off limited.
type NewtonOutcome = (Vec<f64>, Vec<f64>, usize, f64, bool);

fn newton<S: LagrangianSystem + ?Sized>(
    system: &S,
    constraints: &Constraints,
    stage: &Stage,
    mut q: Vec<f64>,
    mut lambda: Vec<f64>,
    t: f64,
    options: &LagrangianOptions,
) -> Result<NewtonOutcome, String> {
    let n = q.len();
    let ne = constraints.n_eq;
    let (mut k, mut c, mut m) = (vec![0.0; n * n], vec![0.0; n * n], vec![0.0; n * n]);
    let mut r = vec![0.0; n];
    let mut last = f64::INFINITY;
    let mut floor = f64::INFINITY;
    let mut jacobians_stale = false;
    for iteration in 0..=options.max_iterations {
        let v = (stage.velocity)(&q);
        let a = (stage.acceleration)(&q);
        // The residual alone first: the Jacobians only when another correction is needed
        // (and at the start, for the round-off floor).
        let scale = if jacobians_stale {
            system.residual(&q, &v, &a, t, &mut r).map_err(|e| e.message)?
        } else {
            system
                .residual_jacobians(&q, &v, &a, t, &mut r, &mut k, &mut c, &mut m)
                .map_err(|e| e.message)?
        };
        let (phi, jac) = constraints.evaluate(&q, t);
        let reaction = jac.transpose() * DVector::from_column_slice(&lambda);
        let total: Vec<f64> = (0..n).map(|i| r[i] + reaction[i]).collect();
        let residual = norm(&total);
        let reference = scale + reaction.norm();
        if !jacobians_stale {
            floor = round_off_floor(&k, &q);
        }
        let relative = if reference > 0.0 {
            residual / reference
        } else {
            residual
        };
        let violation = inf_norm(&phi);
        let within = residual <= options.residual_tolerance * reference;
        let at_floor = residual <= floor && residual >= 0.5 * last;
        if (within || at_floor) && violation <= options.constraint_tolerance {
            return Ok((q, lambda, iteration, relative, !within));
        }
        if iteration == options.max_iterations {
            return Err(format!(
                "Newton did not converge in {} iterations: relative residual {relative:.3e} (tolerance {:.1e}), ‖Φ‖∞ = {violation:.3e} (tolerance {:.1e})",
                options.max_iterations, options.residual_tolerance, options.constraint_tolerance
            ));
        }
        last = residual;
        if jacobians_stale {
            system
                .residual_jacobians(&q, &v, &a, t, &mut r, &mut k, &mut c, &mut m)
                .map_err(|e| e.message)?;
            floor = round_off_floor(&k, &q);
        }
        let mut s = DMatrix::from_row_slice(n, n, &k);
        s += DMatrix::from_row_slice(n, n, &c) * stage.dv + DMatrix::from_row_slice(n, n, &m) * stage.da;
        constraints.add_hessian(&q, t, &lambda, &mut s);
        let diag = (0..n).map(|i| s[(i, i)].abs()).sum::<f64>() / n.max(1) as f64;
        let sc = if diag > 0.0 { diag } else { 1.0 };
        let mut big = DMatrix::zeros(n + ne, n + ne);
        big.view_mut((0, 0), (n, n)).copy_from(&s);
        big.view_mut((0, n), (n, ne)).copy_from(&(jac.transpose() * sc));
        big.view_mut((n, 0), (ne, n)).copy_from(&(&jac * sc));
        let mut rhs = DVector::zeros(n + ne);
        for i in 0..n {
            rhs[i] = -total[i];
        }
        for e in 0..ne {
            rhs[n + e] = -sc * phi[e];
        }
        let x = big.lu().solve(&rhs).ok_or_else(|| {
            "singular Newton matrix: an unsupported rigid-body or mesh motion (an interior material coordinate without a constraint?), or redundant constraints".to_string()
        })?;
        if x.iter().any(|v| !v.is_finite()) {
            return Err("the Newton correction is not finite".into());
        }
        for i in 0..n {
            q[i] += x[i];
        }
        for e in 0..ne {
            lambda[e] += sc * x[n + e];
        }
        jacobians_stale = true;
    }
    unreachable!("the loop returns")
}

/// The equilibrium `R(q, 0, 0, t) + Φ_qᵀ λ = 0`, `Φ(q, t) = 0` from the initial unknowns.
pub fn solve_static<S: LagrangianSystem + ?Sized>(
    system: &S,
    constraints: &[Box<dyn Constraint>],
    t: f64,
    options: &LagrangianOptions,
) -> Result<LagrangianState, LagrangianError> {
    let fail = |message: String| LagrangianError { message, time: t };
    options.validate().map_err(fail)?;
    let n = system.n_unknowns();
    let cons = Constraints::new(constraints, n).map_err(fail)?;
    let zero = vec![0.0; n];
    let stage = Stage {
        velocity: &|_| vec![0.0; n],
        acceleration: &|_| vec![0.0; n],
        dv: 0.0,
        da: 0.0,
    };
    let (q, lambda, iterations, residual, round_off_limited) = newton(
        system,
        &cons,
        &stage,
        system.initial_unknowns(),
        vec![0.0; cons.n_eq],
        t,
        options,
    )
    .map_err(|m| fail(format!("static solve: {m}")))?;
    let (phi, _) = cons.evaluate(&q, t);
    Ok(LagrangianState {
        time: t,
        kinetic: 0.0,
        strain: system.strain_energy(&q).map_err(|e| fail(e.message))?,
        position: q,
        velocity: zero.clone(),
        acceleration: zero,
        multipliers: lambda,
        constraint_violation: inf_norm(&phi),
        iterations,
        residual,
        round_off_limited,
    })
}

/// Integrate from `q₀`, `q̇₀` at `t = 0` to `options.end_time` (see the module docs).
/// `observer` sees every state, the initial one first; the final state is returned.
pub fn integrate<S: LagrangianSystem + ?Sized>(
    system: &S,
    constraints: &[Box<dyn Constraint>],
    q0: Vec<f64>,
    v0: Vec<f64>,
    options: &LagrangianOptions,
    mut observer: impl FnMut(&LagrangianState),
) -> Result<LagrangianState, LagrangianError> {
    let fail = |message: String, time: f64| LagrangianError { message, time };
    options.validate().map_err(|m| fail(m, 0.0))?;
    let n = system.n_unknowns();
    if q0.len() != n || v0.len() != n {
        return Err(fail(
            format!(
                "initial state: {} and {} values for {n} unknowns",
                q0.len(),
                v0.len()
            ),
            0.0,
        ));
    }
    let cons = Constraints::new(constraints, n).map_err(|m| fail(m, 0.0))?;
    let ne = cons.n_eq;
    // Consistent initial acceleration.
    let zero = vec![0.0; n];
    let (mut k, mut c, mut m) = (vec![0.0; n * n], vec![0.0; n * n], vec![0.0; n * n]);
    let mut r = vec![0.0; n];
    system
        .residual_jacobians(&q0, &v0, &zero, 0.0, &mut r, &mut k, &mut c, &mut m)
        .map_err(|e| fail(e.message, 0.0))?;
    let (phi0, jac0) = cons.evaluate(&q0, 0.0);
    let mut big = DMatrix::zeros(n + ne, n + ne);
    big.view_mut((0, 0), (n, n))
        .copy_from(&DMatrix::from_row_slice(n, n, &m));
    big.view_mut((0, n), (n, ne)).copy_from(&jac0.transpose());
    big.view_mut((n, 0), (ne, n)).copy_from(&jac0);
    let mut rhs = DVector::zeros(n + ne);
    for i in 0..n {
        rhs[i] = -r[i];
    }
    for (e, row) in (0..ne).zip(curvatures(&cons, &q0, &v0)) {
        rhs[n + e] = -row;
    }
    let x = big.lu().solve(&rhs).ok_or_else(|| {
        fail(
            "singular mass matrix with the constraints: the initial acceleration is undetermined".into(),
            0.0,
        )
    })?;
    let mut state = LagrangianState {
        time: 0.0,
        kinetic: system
            .kinetic_energy(&q0, &v0)
            .map_err(|e| fail(e.message, 0.0))?,
        strain: system.strain_energy(&q0).map_err(|e| fail(e.message, 0.0))?,
        acceleration: x.rows(0, n).iter().copied().collect(),
        multipliers: x.rows(n, ne).iter().copied().collect(),
        constraint_violation: inf_norm(&phi0),
        position: q0,
        velocity: v0,
        iterations: 0,
        residual: 0.0,
        round_off_limited: false,
    };
    observer(&state);
    let ga = GeneralizedAlpha::new(options.spectral_radius);
    let h = options.time_step;
    let steps = (options.end_time / h - 1e-9).ceil() as usize;
    let mut a_var = state.acceleration.clone();
    for step in 1..=steps {
        let t = (step as f64 * h).min(options.end_time);
        let (qn, vn, accn) = (
            state.position.clone(),
            state.velocity.clone(),
            state.acceleration.clone(),
        );
        let an = a_var.clone();
        let base: Vec<f64> = (0..n)
            .map(|i| qn[i] + h * vn[i] + h * h * (0.5 - ga.beta) * an[i])
            .collect();
        let a_of = |q: &[f64]| -> Vec<f64> { (0..n).map(|i| (q[i] - base[i]) / (h * h * ga.beta)).collect() };
        let velocity = |q: &[f64]| -> Vec<f64> {
            let a = a_of(q);
            (0..n)
                .map(|i| vn[i] + h * ((1.0 - ga.gamma) * an[i] + ga.gamma * a[i]))
                .collect()
        };
        let acceleration = |q: &[f64]| -> Vec<f64> {
            let a = a_of(q);
            (0..n)
                .map(|i| {
                    ((1.0 - ga.alpha_m) * a[i] + ga.alpha_m * an[i] - ga.alpha_f * accn[i])
                        / (1.0 - ga.alpha_f)
                })
                .collect()
        };
        let stage = Stage {
            velocity: &velocity,
            acceleration: &acceleration,
            dv: ga.gamma / (ga.beta * h),
            da: (1.0 - ga.alpha_m) / ((1.0 - ga.alpha_f) * ga.beta * h * h),
        };
        // Predictor: the pseudo-acceleration kept.
        let predictor: Vec<f64> = (0..n).map(|i| base[i] + h * h * ga.beta * an[i]).collect();
        let (q, lambda, iterations, residual, round_off_limited) = newton(
            system,
            &cons,
            &stage,
            predictor,
            state.multipliers.clone(),
            t,
            options,
        )
        .map_err(|m| fail(format!("step to t = {t} s: {m}"), state.time))?;
        a_var = a_of(&q);
        let v = velocity(&q);
        let acc = acceleration(&q);
        let (phi, _) = cons.evaluate(&q, t);
        state = LagrangianState {
            time: t,
            kinetic: system.kinetic_energy(&q, &v).map_err(|e| fail(e.message, t))?,
            strain: system.strain_energy(&q).map_err(|e| fail(e.message, t))?,
            position: q,
            velocity: v,
            acceleration: acc,
            multipliers: lambda,
            constraint_violation: inf_norm(&phi),
            iterations,
            residual,
            round_off_limited,
        };
        observer(&state);
    }
    Ok(state)
}

/// `Φ_qq[q̇, q̇]` per equation (zero for linear constraints).
fn curvatures(cons: &Constraints, q: &[f64], v: &[f64]) -> Vec<f64> {
    let mut out = Vec::with_capacity(cons.n_eq);
    for c in cons.list {
        let ne = c.n_equations();
        if c.is_linear() {
            out.extend(std::iter::repeat_n(0.0, ne));
            continue;
        }
        let coords = c.coordinates();
        let x: Vec<f64> = coords.iter().map(|&k| q[k]).collect();
        let vx: Vec<f64> = coords.iter().map(|&k| v[k]).collect();
        for e in 0..ne {
            let mut w = vec![0.0; ne];
            w[e] = 1.0;
            let mut hm = vec![0.0; coords.len() * coords.len()];
            c.weighted_hessian(&x, 0.0, &w, &mut hm);
            let mut s = 0.0;
            for a in 0..coords.len() {
                for b in 0..coords.len() {
                    s += vx[a] * hm[a * coords.len() + b] * vx[b];
                }
            }
            out.push(s);
        }
    }
    out
}

/// A constraint list from concrete constraint equations.
pub fn boxed<C: ConstraintEquations + 'static>(list: Vec<C>) -> Vec<Box<dyn Constraint>> {
    list.into_iter()
        .map(|c| Box::new(c) as Box<dyn Constraint>)
        .collect()
}

/// A model with the constant ANCF mass matrix as a [`LagrangianSystem`]:
/// `R = M q̈ + r(q, 1)` (loads at their full value, no damping), so a conventional model
/// and an ALE model integrate with the same method (the consistency tests of the ALE plate
/// compare the two).
pub struct ConstantMass<'a, S: ancf_core::system::InertialSystem> {
    system: &'a S,
    mass: DMatrix<f64>,
}

impl<'a, S: ancf_core::system::InertialSystem> ConstantMass<'a, S> {
    /// The system with the mass matrix of mass density `density` (kg/m³).
    pub fn new(system: &'a S, density: f64) -> Result<Self, String> {
        let pattern = system.pattern();
        let mut values = vec![0.0; pattern.nnz()];
        system.mass_values(density, &mut values).map_err(|e| e.message)?;
        Ok(Self {
            system,
            mass: dense(pattern, &values),
        })
    }
}

fn dense(pattern: &ancf_core::system::SparsityPattern, values: &[f64]) -> DMatrix<f64> {
    let mut m = DMatrix::zeros(pattern.n, pattern.n);
    for i in 0..pattern.n {
        for p in pattern.row_ptr[i]..pattern.row_ptr[i + 1] {
            m[(i, pattern.col_idx[p])] = values[p];
        }
    }
    m
}

impl<S: ancf_core::system::InertialSystem> LagrangianSystem for ConstantMass<'_, S> {
    fn n_unknowns(&self) -> usize {
        self.system.n_unknowns()
    }
    fn initial_unknowns(&self) -> Vec<f64> {
        self.system.initial_unknowns()
    }
    fn residual(
        &self,
        q: &[f64],
        _v: &[f64],
        a: &[f64],
        _t: f64,
        r: &mut [f64],
    ) -> Result<f64, ancf_core::system::SystemError> {
        self.system.residual(q, 1.0, r)?;
        let internal = norm(r);
        let inertia = &self.mass * DVector::from_column_slice(a);
        for (ri, mi) in r.iter_mut().zip(inertia.iter()) {
            *ri += mi;
        }
        Ok(inertia.norm() + internal + self.system.load_norm())
    }
    fn residual_jacobians(
        &self,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        t: f64,
        r: &mut [f64],
        k: &mut [f64],
        c: &mut [f64],
        m: &mut [f64],
    ) -> Result<f64, ancf_core::system::SystemError> {
        let pattern = self.system.pattern();
        let mut values = vec![0.0; pattern.nnz()];
        self.system.residual_and_tangent(q, 1.0, r, &mut values)?;
        let kd = dense(pattern, &values);
        let n = pattern.n;
        for i in 0..n {
            for j in 0..n {
                k[i * n + j] = kd[(i, j)];
                m[i * n + j] = self.mass[(i, j)];
                c[i * n + j] = 0.0;
            }
        }
        self.residual(q, v, a, t, r)
    }
    fn kinetic_energy(&self, _q: &[f64], v: &[f64]) -> Result<f64, ancf_core::system::SystemError> {
        let v = DVector::from_column_slice(v);
        Ok(0.5 * v.dot(&(&self.mass * &v)))
    }
    fn strain_energy(&self, q: &[f64]) -> Result<f64, ancf_core::system::SystemError> {
        self.system.energy(q)
    }
}
