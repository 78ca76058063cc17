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
//!
//! **Damping.** Mass-proportional (Rayleigh) damping `C = c_M M`, and strain-rate
//! (Kelvin–Voigt) damping with the viscous stress proportional to the elastic one: the
//! damping force is `η` times the rate of the internal force,
//! `Q_d = η dQ_e/dt = η K(d) ḋ` with `K` the exact AD tangent (a directional derivative of
//! `Q_e` along `ḋ`), evaluated at the α-instant with `K(d_{n+1−α_f}) v_{n+1−α_f}`. For a
//! linear system this is stiffness-proportional damping `C = η K`, modal damping ratio
//! `ζ = η ω / 2`. Its Newton tangent is `η γ/(β h) K` (the term `η ∂(K v)/∂d`, a third
//! derivative of the energy, is left out: Newton then converges linearly at the rate
//! `η ‖v‖` relative to the step, and the converged state is exact because the residual is).
//!
//! **Constraints** ([`integrate_constrained`], thesis Section 7.3; Bauchau, Bottasso and
//! Cardona's scaled index-3 form, *Multibody System Dynamics* 2003/2007): equations
//! `Φ(d, t) = 0` with multipliers `λ` enter as forces `Φ_dᵀ(d_{n+1}) λ` in the balance and as
//! `Φ(d_{n+1}, t_{n+1}) = 0` at the end of the step. With the multiplier and the
//! constraint rows scaled by `s = (1 − α_m)/((1 − α_f) β h²) · m̄` (`m̄` the mean diagonal of
//! `M`: the size of the inertia block of `S`), `λ = (1 − α_f) s μ`, the Newton system is
//! symmetric,
//!
//! ```text
//! [ S + s Σ μ_i Φ_i,dd   s Φ_dᵀ ] [Δd]     [ R/(1 − α_f) ]
//! [ s Φ_d                0      ] [Δμ] = − [ s Φ         ],
//! ```
//!
//! and solved by the sparse `LDLᵀ` with the multipliers ordered after all displacements
//! ([`SparseSymmetricSolver::new_saddle`]): an ordering that eliminated a multiplier first
//! would meet its zero pivot. A step also requires `‖Φ‖∞ ≤ constraint_tolerance`.

use crate::eigen::sparse_matvec;
use crate::linear::{CorrectionPath, LinearSolverOptions, SparseSymmetricSolver};
use crate::newton::FactorizationReuseOptions;
use ancf_core::constraint::ConstraintSet;
use ancf_core::system::{InertialSystem, SparsityPattern};
use serde::{Deserialize, Serialize};
use std::fmt;
use std::time::Instant;

/// Options of [`integrate`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DynamicsOptions {
    /// The time integration scheme (default generalized-α).
    pub scheme: Scheme,
    /// Time step `h` (s).
    pub time_step: f64,
    /// End time (s) (the integration starts at `t = 0`).
    pub end_time: f64,
    /// Spectral radius at infinite frequency `ρ∞ ∈ [0, 1]` (1: no numerical dissipation,
    /// the midpoint rule; default 0.9). For the energy–momentum scheme it sets the
    /// dissipation `χ = (1 − ρ∞)/(2 (1 + ρ∞))` ([`crate::energy_momentum`]).
    pub spectral_radius: f64,
    /// Mass-proportional (Rayleigh) damping `C = c_M M` [1/s] (default 0).
    pub mass_damping: f64,
    /// Kelvin–Voigt (strain-rate) damping coefficient `η` (s): damping force
    /// `η K(d) ḋ` (default 0; see the module docs).
    pub stiffness_damping: f64,
    /// Largest accepted constraint violation `‖Φ‖∞` at the end of a step, in the units of
    /// the constraint equations (m for positions) (default 1e-10).
    pub constraint_tolerance: f64,
    /// Newton iterations per step before giving up (default 25).
    pub max_iterations: usize,
    /// Relative residual tolerance (default 1e-10).
    pub residual_tolerance: f64,
    /// Relative increment tolerance (default 1e-10).
    pub increment_tolerance: f64,
    /// Adaptive time steps with local error control ([`AdaptiveStepping`]; generalized-α
    /// only); `None` (default): fixed steps `time_step`.
    pub adaptive: Option<AdaptiveStepping>,
    /// Newton corrections with the factorization of an earlier effective tangent
    /// (`[analysis.dynamic.factorization_reuse]`, [`FactorizationReuseOptions`]; on by
    /// default; both schemes): the effective tangent (generalized-α's
    /// `S = K + (γ/(βh)) C + M/(βh²)`) is dominated by the mass term at the step sizes of a
    /// dynamic analysis and changes little from iteration to iteration and step to step, so
    /// every correction after the first effective factorization tries the refinement
    /// preconditioned with the held one (the exact `S`'s correction to `relative_error`),
    /// and factorizes `S` when it does not contract by `max_contraction`.
    /// `below_increment` applies to static Newton only.
    pub factorization_reuse: FactorizationReuseOptions,
}

/// Adaptive time stepping of generalized-α (`[analysis.dynamic.adaptive]`): `time_step` is
/// the first step; every step's local error is estimated and the step is accepted only if
/// the estimate meets `tolerance`, otherwise repeated with a smaller one.
///
/// **Estimate** (Zienkiewicz and Xie 1991, for the Newmark family, which the displacement
/// update of generalized-α is): the update `d_{n+1} = d_n + h v_n + h² ((½ − β) a_n +
/// β a_{n+1})` matches the Taylor series of the motion to `h² a/2` and its cubic term
/// `h³ d⃛/6` with `β h² (a_{n+1} − a_n) ≈ β h³ d⃛`, so its local error is
///
/// ```text
/// e_{n+1} ≈ (β − 1/6) h² (a_{n+1} − a_n),
/// ```
///
/// measured against the motion: `ε = ‖e‖ / (absolute_tolerance + tolerance · X)` with
/// `X = max_k ‖d_k − d̂‖` the largest displacement from the reference configuration `d̂`
/// so far (the initial state and `d_{n+1}` included), so `tolerance` has no units and does
/// not depend on the amplitude (Zienkiewicz and Xie measure against `‖d‖` likewise). A
/// body at rest in its reference configuration has no displacement yet, where a load that
/// sets in at once makes the relative error of order one at any step: `absolute_tolerance`
/// (in the units of the unknowns, default 0) is then the error accepted while the
/// displacement is smaller than `absolute_tolerance / tolerance`. A step is accepted when
/// `ε ≤ 1`; the next step is `h · min(2, max(0.2, 0.8 ε^{−1/3}))` (the local error is
/// `O(h³)`), within `[min_step, max_step]`, and `h` itself when that factor lies in
/// `[1, 1.5)` ([`AdaptiveStepping::next_step`]). A rejected step is repeated with that smaller step, and so is a
/// step whose Newton iterations do not converge (half the step). A step that cannot meet
/// the tolerance at `min_step` stops the integration with an error naming the time and
/// the estimate: no step is ever accepted above the tolerance. The norm runs over all
/// unknowns, as the Newton tests do. Unresolved high-frequency content of the
/// acceleration (undamped, `spectral_radius = 1`) counts as error and makes the steps
/// small: take `spectral_radius < 1` to damp it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AdaptiveStepping {
    /// Largest accepted local error per step, relative to the largest displacement from
    /// the reference configuration, in (0, 1) (e.g. 1e-4).
    pub tolerance: f64,
    /// Accepted local error when the motion is small, in the units of the unknowns
    /// (default 0: purely relative).
    #[serde(default)]
    pub absolute_tolerance: f64,
    /// Smallest step (s) (default `time_step / 1000`).
    #[serde(default)]
    pub min_step: Option<f64>,
    /// Largest step (s) (default `end_time / 10`).
    #[serde(default)]
    pub max_step: Option<f64>,
}

impl AdaptiveStepping {
    /// `(min_step, max_step)` of `options`, defaults filled in.
    pub fn bounds(&self, options: &DynamicsOptions) -> (f64, f64) {
        (
            self.min_step.unwrap_or(options.time_step / 1000.0),
            self.max_step.unwrap_or(options.end_time / 10.0),
        )
    }

    /// The step after one with `h` and error ratio `ε`, within the bounds.
    pub fn next_step(&self, options: &DynamicsOptions, h: f64, ratio: f64) -> f64 {
        let (lo, hi) = self.bounds(options);
        let factor = if ratio > 0.0 {
            (0.8 * ratio.powf(-1.0 / 3.0)).clamp(0.2, 2.0)
        } else {
            2.0
        };
        // A step that would grow by less than half is kept: every change of h disturbs the
        // algorithmic acceleration of the stiff components, which the estimate then sees.
        let factor = if (1.0..1.5).contains(&factor) { 1.0 } else { factor };
        (h * factor).clamp(lo, hi)
    }
}

/// A time integration scheme of [`integrate_constrained`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Scheme {
    /// Generalized-α (Chung and Hulbert 1993; the module docs): second order, controllable
    /// high-frequency dissipation; momenta conserved exactly only for `ρ∞ = 1`.
    #[default]
    GeneralizedAlpha,
    /// The energy–momentum scheme ([`crate::energy_momentum`]): linear and angular momentum
    /// conserved exactly at any `ρ∞`, the energy exactly for `ρ∞ = 1`, no chord defect in
    /// large rotations; no constraints, dead loads only.
    EnergyMomentum,
}

impl Default for DynamicsOptions {
    fn default() -> Self {
        Self {
            scheme: Scheme::GeneralizedAlpha,
            time_step: 1e-3,
            end_time: 1.0,
            spectral_radius: 0.9,
            mass_damping: 0.0,
            stiffness_damping: 0.0,
            constraint_tolerance: 1e-10,
            max_iterations: 25,
            residual_tolerance: 1e-10,
            increment_tolerance: 1e-10,
            adaptive: None,
            factorization_reuse: FactorizationReuseOptions::default(),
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
        if !(self.stiffness_damping.is_finite() && self.stiffness_damping >= 0.0) {
            return Err(format!(
                "stiffness_damping = {}: must be non-negative",
                self.stiffness_damping
            ));
        }
        if !(self.constraint_tolerance.is_finite() && self.constraint_tolerance > 0.0) {
            return Err(format!(
                "constraint_tolerance = {}: must be positive",
                self.constraint_tolerance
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
        if let Some(a) = &self.adaptive {
            if self.scheme != Scheme::GeneralizedAlpha {
                return Err(
                    "adaptive: adaptive time steps are available with scheme = \"generalized_alpha\" only"
                        .into(),
                );
            }
            if !(a.tolerance.is_finite() && a.tolerance > 0.0 && a.tolerance < 1.0) {
                return Err(format!(
                    "adaptive.tolerance = {}: must lie in (0, 1)",
                    a.tolerance
                ));
            }
            if !(a.absolute_tolerance.is_finite() && a.absolute_tolerance >= 0.0) {
                return Err(format!(
                    "adaptive.absolute_tolerance = {}: must be non-negative",
                    a.absolute_tolerance
                ));
            }
            let (lo, hi) = a.bounds(self);
            if !(lo.is_finite() && lo > 0.0) {
                return Err(format!("adaptive.min_step = {lo}: must be positive"));
            }
            if !(hi.is_finite() && hi >= lo) {
                return Err(format!(
                    "adaptive.max_step = {hi}: must be at least min_step = {lo}"
                ));
            }
            if !(lo..=hi).contains(&self.time_step) {
                return Err(format!(
                    "time_step = {} (the first step): must lie in [min_step, max_step] = [{lo}, {hi}]",
                    self.time_step
                ));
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
    /// Energy dissipated by the damping `∫ vᵀ C v dt` (midpoint per step; Kelvin–Voigt
    /// with `K` at the step's α-instant). With the energy–momentum scheme, the damping's
    /// and the numerical dissipation together, exactly `Q̄ · Δd − ΔW` per step (plus the
    /// mass damping's).
    pub dissipated: f64,
    /// `kinetic + strain − external_work + dissipated` (constant without numerical
    /// dissipation).
    pub total: f64,
    /// Newton iterations of the step (0 for the initial state).
    pub iterations: usize,
    /// Constraint violation `‖Φ(d, t)‖∞` (0 without constraints).
    pub constraint_violation: f64,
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
    /// Numeric factorizations (mass matrix once, then one per Newton iteration whose
    /// correction did not reuse an earlier one).
    pub factorizations: usize,
    /// Newton corrections solved with the factorization of an earlier effective tangent
    /// ([`DynamicsOptions::factorization_reuse`]).
    #[serde(default)]
    pub held_factorization_solves: usize,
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
    /// The Lagrange multipliers `λ` of the last step (the constraint forces are
    /// `−Φ_dᵀ λ`; empty without constraints).
    pub multipliers: Vec<f64>,
    /// The largest constraint violation `‖Φ‖∞` over all states.
    pub max_constraint_violation: f64,
    /// Factorizations that fell back from `LDLᵀ` to `LU` (a collapsed pivot; 0 when the
    /// `LDLᵀ`, also of the constrained saddle-point systems, was reliable).
    pub lu_fallbacks: usize,
    /// Steps rejected and repeated with a smaller step ([`AdaptiveStepping`]: local error
    /// above the tolerance, or Newton not converging); 0 with fixed steps.
    pub rejected_steps: usize,
    /// The smallest and largest accepted step (s).
    pub step_range: (f64, f64),
}

/// A step whose Newton correction is at round-off is accepted when its residual is within
/// this factor of the estimated round-off floor.
pub const ROUND_OFF_FACTOR: f64 = 10.0;

/// `‖ |A| |x| ‖₂`: the size of the rounding errors of `A x`, divided by `ε`.
pub(crate) fn abs_matvec_norm(
    pattern: &ancf_core::system::SparsityPattern,
    values: &[f64],
    x: &[f64],
) -> f64 {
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

pub(crate) fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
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
    integrate_constrained(
        system,
        &ConstraintSet::empty(),
        density,
        d0,
        v0,
        load_factor,
        options,
        observer,
    )
}

/// What every scheme does first: the options and the initial state checked (the message
/// names what is wrong), the mass matrix values in pattern order and the load vector
/// `Q_f = r(d₀, 0) − r(d₀, 1)` over the unknowns.
pub(crate) fn check_and_set_up<S: InertialSystem>(
    system: &S,
    density: f64,
    d0: &[f64],
    v0: &[f64],
    options: &DynamicsOptions,
) -> Result<(Vec<f64>, Vec<f64>), DynamicsError> {
    let fail = |message: String| DynamicsError { message, time: 0.0 };
    options.validate().map_err(fail)?;
    let n = system.n_unknowns();
    if d0.len() != n || v0.len() != n {
        return Err(fail(format!(
            "initial state has {} displacements and {} velocities for {n} unknowns",
            d0.len(),
            v0.len()
        )));
    }
    if let Some(i) = d0.iter().chain(v0).position(|x| !x.is_finite()) {
        return Err(fail(format!("initial state entry {i} is not finite")));
    }
    let mut m = vec![0.0; system.pattern().nnz()];
    system.mass_values(density, &mut m).map_err(|e| fail(e.message))?;
    let mut r0 = vec![0.0; n];
    let mut r1 = vec![0.0; n];
    system.residual(d0, 0.0, &mut r0).map_err(|e| fail(e.message))?;
    system.residual(d0, 1.0, &mut r1).map_err(|e| fail(e.message))?;
    let q_f = r0.iter().zip(&r1).map(|(a, b)| a - b).collect();
    Ok((m, q_f))
}

/// The Newton bookkeeping of one step, shared by the schemes: the convergence tests of the
/// module docs (residual against the sizes of its parts, increment against the step, the
/// round-off limits of the correction) and the failure message.
pub(crate) struct StepNewton {
    /// Newton iterations (corrections) so far.
    pub iterations: usize,
    /// `(‖d_{n+1} − d_n‖, ‖Δd‖)` after the last correction.
    pub last: (f64, f64),
    /// `(‖R‖, round-off floor, scale)` of the last round-off test.
    pub last_floor: (f64, f64, f64),
    previous_increment: f64,
    trace: Vec<(f64, f64)>,
}

/// The outcome of [`StepNewton::test`].
pub(crate) struct StepTests {
    /// `‖R‖ ≤ residual_tolerance · scale`.
    pub residual: bool,
    /// The increment test, or the correction at round-off.
    pub increment: bool,
    /// The correction is at the rounding level of `d`, or has stopped shrinking while
    /// negligible against the step.
    pub round_off: bool,
}

impl StepNewton {
    pub(crate) fn new() -> Self {
        Self {
            iterations: 0,
            last: (f64::NAN, f64::NAN),
            last_floor: (f64::NAN, f64::NAN, f64::NAN),
            previous_increment: f64::INFINITY,
            trace: Vec::new(),
        }
    }

    /// The tests at the current iterate `d1` with residual norm `res_norm` of size `scale`.
    pub(crate) fn test(
        &mut self,
        res_norm: f64,
        scale: f64,
        d1: &[f64],
        options: &DynamicsOptions,
    ) -> StepTests {
        let last = self.last;
        self.trace.push((res_norm / scale, last.1));
        let residual = res_norm <= options.residual_tolerance * scale || res_norm == 0.0;
        // Round-off: the correction is at the rounding level of d, or it has stopped
        // shrinking (Newton's quadratic convergence lost) while negligible against the step.
        let stagnant = last.1 >= 0.5 * self.previous_increment && last.1 <= 1e-8 * last.0;
        let round_off = last.1 <= 4.0 * f64::EPSILON * norm(d1) || last.1 <= 1e-13 * last.0 || stagnant;
        let increment = last.1 <= options.increment_tolerance * last.0 || round_off;
        StepTests {
            residual,
            increment,
            round_off,
        }
    }

    /// Records the correction `delta` that made `d1` from the step's start `d_n`; `false`
    /// when it is not finite.
    pub(crate) fn corrected(&mut self, d1: &[f64], d_n: &[f64], delta: &[f64]) -> bool {
        self.iterations += 1;
        self.previous_increment = self.last.1;
        let step_size = d1
            .iter()
            .zip(d_n)
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
            .sqrt();
        self.last = (step_size, norm(delta));
        self.last.1.is_finite()
    }

    /// The message of a step that did not converge.
    pub(crate) fn failure(&self, what: &str, t0: f64, t1: f64, options: &DynamicsOptions) -> String {
        format!(
            "Newton did not converge in {what} (t = {t0} → {t1}) within {} iterations \
             (last increment {:.3e} of a step of {:.3e}; residual {:.3e}, round-off floor {:.3e}, \
             scale {:.3e}; relative residual and increment per iteration {:?}); reduce time_step",
            options.max_iterations,
            self.last.1,
            self.last.0,
            self.last_floor.0,
            self.last_floor.1,
            self.last_floor.2,
            self.trace
        )
    }
}

/// The saddle-point matrix `[S + H, s Φ_dᵀ; s Φ_d, 0]` of a constrained step: its pattern
/// (the tangent's, the constraint Hessians' pairs, the multiplier rows and their zero
/// diagonal) and where each block's values go.
struct Saddle {
    pattern: SparsityPattern,
    of_tangent: Vec<usize>,
    of_jacobian: Vec<(usize, usize)>,
    of_hessian: Vec<usize>,
    values: Vec<f64>,
}

impl Saddle {
    fn new(tangent: &SparsityPattern, constraints: &ConstraintSet) -> Self {
        let n = tangent.n;
        let total = n + constraints.n_equations();
        let mut rows: Vec<Vec<usize>> = (0..total).map(|i| vec![i]).collect();
        for (i, row) in rows.iter_mut().enumerate().take(n) {
            row.extend_from_slice(&tangent.col_idx[tangent.row_ptr[i]..tangent.row_ptr[i + 1]]);
        }
        for &(i, j) in constraints.hessian_entries() {
            rows[i].push(j);
        }
        for &(e, i) in constraints.jacobian_entries() {
            rows[i].push(n + e);
            rows[n + e].push(i);
        }
        let mut row_ptr = vec![0];
        let mut col_idx = Vec::new();
        for row in &mut rows {
            row.sort_unstable();
            row.dedup();
            col_idx.extend_from_slice(row);
            row_ptr.push(col_idx.len());
        }
        let pattern = SparsityPattern {
            n: total,
            row_ptr,
            col_idx,
        };
        let at = |i: usize, j: usize| pattern.find(i, j).unwrap_or_else(|| unreachable!());
        let of_tangent = (0..n)
            .flat_map(|i| (tangent.row_ptr[i]..tangent.row_ptr[i + 1]).map(move |p| (i, p)))
            .map(|(i, p)| at(i, tangent.col_idx[p]))
            .collect();
        let of_jacobian = constraints
            .jacobian_entries()
            .iter()
            .map(|&(e, i)| (at(n + e, i), at(i, n + e)))
            .collect();
        let of_hessian = constraints
            .hessian_entries()
            .iter()
            .map(|&(i, j)| at(i, j))
            .collect();
        let values = vec![0.0; pattern.nnz()];
        Self {
            pattern,
            of_tangent,
            of_jacobian,
            of_hessian,
            values,
        }
    }

    /// The values for the block `a` (tangent pattern), Hessian values `h` and Jacobian
    /// values `jac` scaled by `s`.
    fn fill(&mut self, a: &[f64], h: &[f64], jac: &[f64], s: f64) {
        self.values.iter_mut().for_each(|x| *x = 0.0);
        for (&p, v) in self.of_tangent.iter().zip(a) {
            self.values[p] += v;
        }
        for (&p, v) in self.of_hessian.iter().zip(h) {
            self.values[p] += v;
        }
        for (&(p, q), v) in self.of_jacobian.iter().zip(jac) {
            self.values[p] += s * v;
            self.values[q] += s * v;
        }
    }
}

fn inf_norm(v: &[f64]) -> f64 {
    v.iter().fold(0.0, |m, x| m.max(x.abs()))
}

/// [`integrate`] with constraints `Φ(d, t) = 0` and their Lagrange multipliers (scaled
/// index-3 generalized-α, see the module docs). The initial state must satisfy the
/// constraints and their velocity form `Φ_d v0 = 0`; the initial acceleration solves
/// `[M Φ_dᵀ; Φ_d 0] [a0; λ0] = [−C v0 − r; −v0ᵀ Φ_dd v0]` (prescribed accelerations at
/// `t = 0` are not included).
#[allow(clippy::too_many_arguments)]
pub fn integrate_constrained<S: InertialSystem>(
    system: &S,
    constraints: &ConstraintSet,
    density: f64,
    d0: &[f64],
    v0: &[f64],
    load_factor: &dyn Fn(f64) -> f64,
    options: &DynamicsOptions,
    observer: &mut dyn FnMut(&DynamicState, &StepEnergy) -> StepControl,
) -> Result<DynamicSolution, DynamicsError> {
    if options.scheme == Scheme::EnergyMomentum {
        if constraints.n_equations() > 0 {
            return Err(DynamicsError {
                message: format!(
                    "the energy–momentum scheme does not take constraints ({:?}); use scheme = \"generalized_alpha\"",
                    constraints.names()
                ),
                time: 0.0,
            });
        }
        return crate::energy_momentum::integrate_energy_momentum(
            system,
            density,
            d0,
            v0,
            load_factor,
            options,
            observer,
        );
    }
    let start = Instant::now();
    let fail = |message: String, time: f64| DynamicsError { message, time };
    let (m, q_f) = check_and_set_up(system, density, d0, v0, options)?;
    let n = system.n_unknowns();
    let pattern = system.pattern();
    let c_m = options.mass_damping;
    let ga = GeneralizedAlpha::new(options.spectral_radius);
    let h = options.time_step;
    let sys_err = |e: ancf_core::system::SystemError, t: f64| fail(e.message, t);
    let mut r0 = vec![0.0; n];
    // Initial acceleration: M a0 = −C v0 − r(d0, λ(0)) (with constraints, the saddle-point
    // system of the module docs with M for S).
    let m_c = constraints.n_equations();
    let eta = options.stiffness_damping;
    let mut saddle = (m_c > 0).then(|| Saddle::new(pattern, constraints));
    let mut solver = match &saddle {
        None => SparseSymmetricSolver::new(pattern, LinearSolverOptions::default()),
        Some(sd) => SparseSymmetricSolver::new_saddle(&sd.pattern, LinearSolverOptions::default(), n),
    }
    .map_err(|e| fail(format!("the symbolic analysis: {e}"), 0.0))?;
    let mut phi = vec![0.0; m_c];
    let mut jac = vec![0.0; constraints.jacobian_entries().len()];
    let mut hess = vec![0.0; constraints.hessian_entries().len()];
    let mut mu = vec![0.0; m_c];
    let mut lambda_c = vec![0.0; m_c];
    let mut g = vec![0.0; n];
    // The mass scale m̄ of the multiplier scaling: the mean diagonal of M.
    let mass_scale = (0..n)
        .map(|i| pattern.find(i, i).map_or(0.0, |p| m[p].abs()))
        .sum::<f64>()
        / n.max(1) as f64;
    if m_c > 0 {
        constraints.jacobian(d0, 0.0, &mut phi, &mut jac);
        let violation = inf_norm(&phi);
        if violation > options.constraint_tolerance {
            return Err(fail(
                format!(
                    "the initial state violates the constraints: ‖Φ‖∞ = {violation:.3e} > constraint_tolerance = {:.3e}",
                    options.constraint_tolerance
                ),
                0.0,
            ));
        }
    }
    let lambda0 = load_factor(0.0);
    system
        .residual(d0, lambda0, &mut r0)
        .map_err(|e| sys_err(e, 0.0))?;
    let mut mv = vec![0.0; n];
    sparse_matvec(pattern, &m, v0, &mut mv);
    let rhs: Vec<f64> = r0.iter().zip(&mv).map(|(r, v)| -r - c_m * v).collect();
    let mut a0 = vec![0.0; n];
    match saddle.as_mut() {
        None => {
            solver
                .factorize(&m)
                .map_err(|e| fail(format!("factorizing the mass matrix: {e}"), 0.0))?;
            solver
                .solve(&rhs, &mut a0)
                .map_err(|e| fail(format!("the initial acceleration: {e}"), 0.0))?;
        }
        Some(sd) => {
            let mut curvature = vec![0.0; m_c];
            constraints.curvature(d0, v0, 0.0, &mut curvature);
            sd.fill(&m, &hess, &jac, mass_scale);
            solver.factorize(&sd.values).map_err(|e| {
                fail(
                    format!(
                        "factorizing the mass matrix with the constraints {:?}: {e} (redundant or conflicting constraints?)",
                        constraints.names()
                    ),
                    0.0,
                )
            })?;
            let mut rhs_aug = rhs.clone();
            rhs_aug.extend(curvature.iter().map(|c| -mass_scale * c));
            let mut x = vec![0.0; n + m_c];
            solver
                .solve(&rhs_aug, &mut x)
                .map_err(|e| fail(format!("the initial acceleration: {e}"), 0.0))?;
            a0.copy_from_slice(&x[..n]);
            for (l, x) in lambda_c.iter_mut().zip(&x[n..]) {
                *l = mass_scale * x;
            }
        }
    }
    let mut factorizations = 1;
    let mut held_factorization_solves = 0;
    // Whether the solver holds a factorization of an effective tangent (not the mass
    // matrix's) that a correction may refine with.
    let mut effective_held = false;
    let reuse_tolerance = options.factorization_reuse.tolerance();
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
    energy.constraint_violation = inf_norm(&phi);
    let mut max_violation = energy.constraint_violation;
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
            held_factorization_solves: 0,
            seconds: start.elapsed().as_secs_f64(),
            seconds_per_step: 0.0,
            round_off_limited_steps: 0,
            worst_round_off_residual: 0.0,
            multipliers: lambda_c,
            max_constraint_violation: max_violation,
            lu_fallbacks: solver.stats().lu_fallbacks,
            rejected_steps: 0,
            step_range: (0.0, 0.0),
        });
    }
    let mut k = vec![0.0; pattern.nnz()];
    let mut s = vec![0.0; pattern.nnz()];
    let mut r = vec![0.0; n];
    let mut res = vec![0.0; n];
    let mut delta = vec![0.0; n];
    let mut d_mid = vec![0.0; n];
    let mut cv = vec![0.0; n];
    let mut kv = vec![0.0; n];
    let mut steps_done = 0;
    let mut round_off_steps = 0;
    let mut worst_floor = 0.0f64;
    let adaptive = options.adaptive.as_ref();
    // The scales of the effective tangent for a step h: the inertia and damping factors
    // and the multiplier and constraint-row scale s (module docs).
    let factors = |h: f64| {
        let mass_factor = (1.0 - ga.alpha_m) / ((1.0 - ga.alpha_f) * ga.beta * h * h);
        (mass_factor, ga.gamma / (ga.beta * h), mass_factor * mass_scale)
    };
    let (mut mass_factor, mut damping_factor, mut s_scale) = factors(h);
    // The multipliers μ = λ/((1 − α_f) s).
    for (u, l) in mu.iter_mut().zip(&lambda_c) {
        *u = l / ((1.0 - ga.alpha_f) * s_scale);
    }
    // Adaptive steps: the next step to try, the rejected attempts, the largest displacement
    // max_k ‖d_k − d̂‖ from the reference so far, the accepted steps' range.
    let mut h_next = h;
    let mut rejected_steps = 0;
    let reference = if adaptive.is_some() {
        system.initial_unknowns()
    } else {
        Vec::new()
    };
    let distance = |d: &[f64]| {
        d.iter()
            .zip(&reference)
            .map(|(a, b)| (a - b) * (a - b))
            .sum::<f64>()
            .sqrt()
    };
    let mut excursion = if adaptive.is_some() { distance(d0) } else { 0.0 };
    let (mut smallest_step, mut largest_step) = (f64::INFINITY, 0.0f64);
    let end_time = options.end_time;
    let mut step = 0;
    loop {
        let t0 = state.time;
        let (h, t1) = match adaptive {
            None if step == steps => break,
            None => (h, (step + 1) as f64 * h),
            Some(_) if t0 >= end_time * (1.0 - 1e-12) => break,
            Some(_) => {
                // The last step ends at end_time (a remainder of less than a hundredth of a
                // step is taken with the step before it).
                let h = if t0 + 1.01 * h_next >= end_time {
                    end_time - t0
                } else {
                    h_next
                };
                (h, if h == end_time - t0 { end_time } else { t0 + h })
            }
        };
        if adaptive.is_some() {
            (mass_factor, damping_factor, s_scale) = factors(h);
            for (u, l) in mu.iter_mut().zip(&lambda_c) {
                *u = l / ((1.0 - ga.alpha_f) * s_scale);
            }
        }
        let lambda_saved = if adaptive.is_some() && m_c > 0 {
            lambda_c.clone()
        } else {
            Vec::new()
        };
        let mut at_floor = None;
        let lambda_mid = load_factor((1.0 - ga.alpha_f) * t1 + ga.alpha_f * t0);
        let (d_n, v_n, a_n) = (&state.displacement, &state.velocity, &state.acceleration);
        // Predictor: constant velocity, d_{n+1} = d_n + h v_n (the acceleration variable of
        // stiff, undamped components oscillates from step to step and predicts poorly).
        let mut d1: Vec<f64> = (0..n).map(|i| d_n[i] + h * v_n[i]).collect();
        let mut a1 = vec![0.0; n];
        let mut v1 = vec![0.0; n];
        let mut converged = false;
        let mut newton = StepNewton::new();
        while newton.iterations < options.max_iterations {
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
            // Kelvin–Voigt: η K(d_mid) v_mid.
            let mut extra_norm = 0.0;
            if eta > 0.0 {
                sparse_matvec(pattern, &k, &v_mid, &mut kv);
                for i in 0..n {
                    res[i] += eta * kv[i];
                }
                extra_norm += eta * norm(&kv);
            }
            // Constraint forces Φ_dᵀ(d1) λ and the violation Φ(d1, t1).
            let mut phi_ok = true;
            if m_c > 0 {
                constraints.jacobian(&d1, t1, &mut phi, &mut jac);
                for (l, u) in lambda_c.iter_mut().zip(&mu) {
                    *l = (1.0 - ga.alpha_f) * s_scale * u;
                }
                g.iter_mut().for_each(|x| *x = 0.0);
                constraints.add_transpose_product(&jac, &lambda_c, &mut g);
                for i in 0..n {
                    res[i] += g[i];
                }
                extra_norm += norm(&g);
                phi_ok = inf_norm(&phi) <= options.constraint_tolerance;
            }
            let scale = norm(&mv) + c_m * norm(&cv) + norm(&r) + lambda_mid.abs() * norm(&q_f) + extra_norm;
            let res_norm = norm(&res);
            let tests = newton.test(res_norm, scale, &d1, options);
            let (res_ok, increment_ok, at_round_off) = (tests.residual, tests.increment, tests.round_off);
            if res_ok && newton.iterations > 0 && increment_ok && phi_ok {
                converged = true;
                break;
            }
            // With constraints or damping, a stiff body in slow motion (a pendulum at its
            // turning point) has corrections at the round-off level of the linear solve,
            // ε cond(S) ‖d‖, rather than of d, and a step of almost zero length, which the
            // increment test measures against: an unconverged iteration's residual is then
            // tested against the round-off floor, not only once the correction has reached
            // the rounding level of d.
            let check_floor = at_round_off || ((m_c > 0 || eta > 0.0) && !(res_ok && increment_ok));
            if newton.iterations > 0 && check_floor {
                // The correction is at the round-off level of d: the residual cannot fall
                // further. Accepted (and counted) only when it is at its round-off floor
                // ε (‖|K| |d|‖ + ‖|M| |a|‖ + ‖|r|‖), never above.
                let floor = f64::EPSILON
                    * (abs_matvec_norm(pattern, &k, &d_mid)
                        + abs_matvec_norm(pattern, &m, &a_mid)
                        + norm(&r)
                        + extra_norm);
                newton.last_floor = (res_norm, floor, scale);
                if res_norm <= ROUND_OFF_FACTOR * floor && phi_ok {
                    at_floor = Some(res_norm / scale);
                    converged = true;
                    break;
                }
            }
            if res_norm == 0.0 && phi_ok {
                converged = true;
                break;
            }
            let stiffness_factor = 1.0 + eta * damping_factor;
            for (p, sv) in s.iter_mut().enumerate() {
                *sv = stiffness_factor * k[p] + (mass_factor + c_m * damping_factor) * m[p];
            }
            let mut rhs: Vec<f64> = res.iter().map(|x| -x / (1.0 - ga.alpha_f)).collect();
            let reuse = (options.factorization_reuse.enabled && effective_held).then_some(&reuse_tolerance);
            let path = match saddle.as_mut() {
                None => solver
                    .solve_new_tangent(&s, &rhs, &mut delta, reuse)
                    .map_err(|e| fail(format!("solving the effective system at t = {t1}: {e}"), t0))?,
                Some(sd) => {
                    hess.iter_mut().for_each(|x| *x = 0.0);
                    let weights: Vec<f64> = mu.iter().map(|u| s_scale * u).collect();
                    constraints.add_weighted_hessian(&d1, t1, &weights, &mut hess);
                    sd.fill(&s, &hess, &jac, s_scale);
                    rhs.extend(phi.iter().map(|p| -s_scale * p));
                    let mut x = vec![0.0; n + m_c];
                    let path = solver
                        .solve_new_tangent(&sd.values, &rhs, &mut x, reuse)
                        .map_err(|e| {
                            fail(
                                format!(
                                    "solving the constrained effective system at t = {t1}: {e} \
                                 (redundant or conflicting constraints?)"
                                ),
                                t0,
                            )
                        })?;
                    delta.copy_from_slice(&x[..n]);
                    for (u, dx) in mu.iter_mut().zip(&x[n..]) {
                        *u += dx;
                    }
                    path
                }
            };
            effective_held = true;
            if let CorrectionPath::Reused { .. } = path {
                held_factorization_solves += 1;
            } else {
                factorizations += 1;
            }
            for (d, x) in d1.iter_mut().zip(&delta) {
                *d += x;
            }
            if !newton.corrected(&d1, d_n, &delta) {
                break;
            }
            if newton.last.1 == 0.0 && res_ok && phi_ok {
                converged = true;
                break;
            }
        }
        // Adaptive steps: a step whose Newton iterations fail is repeated with half the
        // step, down to min_step.
        if let (false, Some(control)) = (converged, adaptive) {
            let (min_step, _) = control.bounds(options);
            if h > min_step {
                rejected_steps += 1;
                h_next = (0.5 * h).max(min_step);
                lambda_c.copy_from_slice(&lambda_saved);
                continue;
            }
        }
        if !converged {
            return Err(fail(
                newton.failure(&format!("step {}", step + 1), t0, t1, options),
                t0,
            ));
        }
        let iterations = newton.iterations;
        // Final kinematics at the converged d1.
        for i in 0..n {
            a1[i] = (d1[i] - d_n[i] - h * v_n[i]) / (ga.beta * h * h) - (0.5 / ga.beta - 1.0) * a_n[i];
            v1[i] = v_n[i] + h * ((1.0 - ga.gamma) * a_n[i] + ga.gamma * a1[i]);
        }
        // Adaptive steps: the local error estimate e ≈ (β − 1/6) h² (a_{n+1} − a_n)
        // against the tolerances and the largest displacement ([`AdaptiveStepping`]).
        if let Some(control) = adaptive {
            let excursion_now = excursion.max(distance(&d1));
            let error = (ga.beta - 1.0 / 6.0).abs()
                * h
                * h
                * a1.iter()
                    .zip(a_n)
                    .map(|(a, b)| (a - b) * (a - b))
                    .sum::<f64>()
                    .sqrt();
            let ratio = if error == 0.0 {
                0.0
            } else {
                error / (control.absolute_tolerance + control.tolerance * excursion_now)
            };
            if !ratio.is_finite() || ratio > 1.0 {
                let (min_step, _) = control.bounds(options);
                if h <= min_step {
                    return Err(fail(
                        format!(
                            "step {} from t = {t0} s: the local error estimate is {ratio:.3e} times the \
                             allowed error (adaptive.tolerance = {:e}, absolute_tolerance = {:e}) at \
                             min_step = {min_step:.3e} s: a load that sets in at once on a body at rest \
                             needs an absolute_tolerance, unresolved high frequencies a spectral_radius \
                             below 1, a discontinuity a smaller min_step",
                            step + 1,
                            control.tolerance,
                            control.absolute_tolerance
                        ),
                        t0,
                    ));
                }
                rejected_steps += 1;
                h_next = control.next_step(options, h, ratio).min(0.9 * h).max(min_step);
                lambda_c.copy_from_slice(&lambda_saved);
                continue;
            }
            excursion = excursion_now;
            h_next = control.next_step(options, h, ratio);
        }
        if let Some(residual) = at_floor {
            round_off_steps += 1;
            worst_floor = worst_floor.max(residual);
        }
        smallest_step = smallest_step.min(h);
        largest_step = largest_step.max(h);
        solution_iterations += iterations;
        let lambda0 = load_factor(t0);
        let lambda1 = load_factor(t1);
        let dd: Vec<f64> = d1.iter().zip(d_n).map(|(a, b)| a - b).collect();
        let work = 0.5 * (lambda0 + lambda1) * dot(&q_f, &dd);
        let v_half: Vec<f64> = v1.iter().zip(v_n).map(|(a, b)| 0.5 * (a + b)).collect();
        let mut dissipated = if c_m > 0.0 {
            2.0 * c_m * kinetic(&v_half, &mut mv) * h
        } else {
            0.0
        };
        if eta > 0.0 {
            // η v̄ᵀ K v̄ h with K of the last Newton iteration (the step's α-instant).
            sparse_matvec(pattern, &k, &v_half, &mut kv);
            dissipated += eta * dot(&v_half, &kv) * h;
        }
        let violation = if m_c > 0 {
            constraints.violation(&d1, t1)
        } else {
            0.0
        };
        max_violation = max_violation.max(violation);
        for (l, u) in lambda_c.iter_mut().zip(&mu) {
            *l = (1.0 - ga.alpha_f) * s_scale * u;
        }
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
            constraint_violation: violation,
        };
        e.total = e.kinetic + e.strain - e.external_work + e.dissipated;
        energies.push(e);
        steps_done += 1;
        step += 1;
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
        held_factorization_solves,
        seconds,
        seconds_per_step: seconds / steps_done.max(1) as f64,
        round_off_limited_steps: round_off_steps,
        worst_round_off_residual: worst_floor,
        multipliers: lambda_c,
        max_constraint_violation: max_violation,
        lu_fallbacks: solver.stats().lu_fallbacks,
        rejected_steps,
        step_range: if steps_done > 0 {
            (smallest_step, largest_step)
        } else {
            (0.0, 0.0)
        },
    })
}
