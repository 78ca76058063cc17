//! Static Newton–Raphson with exact tangents, line search and adaptive load stepping.
//!
//! See the [crate docs](crate) for the algorithm. The entry point is [`solve_static`].

use std::fmt;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use rayon::prelude::*;

use ancf_core::system::{AssemblyTimings, StaticSystem};
use serde::{Deserialize, Serialize};

use crate::linear::{
    CorrectionPath, HeldFactorizationTolerance, LinearMethod, LinearSolverError, LinearSolverOptions,
    LinearSolverStats, SparseSymmetricSolver,
};

/// Which convergence tests must pass.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ConvergenceCriterion {
    /// Residual and increment tests must both hold (default).
    #[default]
    Both,
    /// The residual test alone.
    Residual,
    /// The increment test alone.
    Increment,
    /// Either test.
    Either,
}

/// How the increment test is made at an iterate that follows a very small correction
/// ([`NewtonOptions::converged_check`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ConvergedCheck {
    /// With the held factorization `P` and the residual alone (default). Once a
    /// correction's relative increment is at most `0.1 √increment_tolerance` (Newton's
    /// quadratic convergence then puts the next one far below the tolerance), the next
    /// iterate's increment test uses the held factorization's correction `P⁻¹ r` instead
    /// of assembling and solving the tangent there. With `q` the contraction estimated when
    /// `P` last solved the previous tangent (0 when it is that tangent's own
    /// factorization), the Newton correction obeys `‖K⁻¹ r‖ ≤ ‖P⁻¹ r‖ / (1 − q)` up to the
    /// change of the tangent over the last correction, and the test passes when that bound
    /// is at most **half** the tolerance (the half covers that change). Otherwise the
    /// iteration is made in full at the same state, so the iterates, and the returned
    /// state, are those of [`ConvergedCheck::Tangent`]. The step's negative pivots are
    /// then those of `P`, whose inertia is the previous tangent's.
    #[default]
    HeldFactorization,
    /// With the tangent assembled and solved at the iterate, as at every other one.
    Tangent,
}

/// How a line search judges a trial step `u + α Δu`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LineSearchMethod {
    /// Armijo on the residual norm: accept when `‖r(u + αΔu)‖ ≤ (1 − c α) ‖r(u)‖`.
    /// Misleading for thin shells: a good Newton step from the flat plate leaves membrane
    /// residuals (strains quadratic in the deflection, times the large membrane stiffness)
    /// that exceed the load, so the norm rises although the error fell.
    ResidualNorm,
    /// Armijo on the total potential `Π`, whose change along the step is estimated from
    /// the residual projections `s(α) = Δu · r(u + αΔu)` (trapezoidal rule,
    /// `Π(α) − Π(0) ≈ α (s(0) + s(α)) / 2`); accept when that is `≤ c α s(0)`. When
    /// `Δu` is not a descent direction of `Π` (indefinite tangent, `s(0) ≥ 0`) the
    /// residual-norm test is used for that iteration. ([`StaticSystem::energy`] holds
    /// the elastic energy only, so the external potential cannot be evaluated directly.)
    /// The default: it accepts the full Newton step whenever the potential decreases.
    #[default]
    Energy,
}

/// What a solve does when round-off keeps the requested residual tolerance out of reach
/// (the attainable floor of the relative residual is above `residual_tolerance`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RoundOffPolicy {
    /// Accept the round-off-limited state and report a [`WarningKind::RoundOffFloor`]
    /// warning with both numbers (default). A floor above [`ROUND_OFF_ACCEPT_LIMIT`] is
    /// never accepted.
    #[default]
    Warn,
    /// End the solve with [`SolveErrorKind::RoundOffFloor`].
    Error,
}

/// A round-off-limited state whose relative residual is above this is never accepted,
/// whatever [`RoundOffPolicy`]: the answer would be dominated by rounding errors.
pub const ROUND_OFF_ACCEPT_LIMIT: f64 = 1e-3;

/// Line search options.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LineSearchOptions {
    /// Whether to line-search at all (default `false`). Off by default because for thin
    /// plates and shells the first Newton step from the flat state predicts the deflection
    /// well but not the in-plane shortening, so its trial state carries large membrane
    /// energy and residuals; both merit functions then cut the step to a few percent and
    /// Newton crawls (B2 of the thesis: 145 iterations with, 16 without). Divergence is
    /// handled by adaptive load stepping instead.
    pub enabled: bool,
    /// Acceptance test.
    pub method: LineSearchMethod,
    /// Maximum number of halvings of `α` (default 8).
    pub max_halvings: usize,
    /// Armijo constant `c` (default `1e-4`).
    pub armijo: f64,
}

impl Default for LineSearchOptions {
    fn default() -> Self {
        Self {
            enabled: false,
            method: LineSearchMethod::Energy,
            max_halvings: 8,
            armijo: 1e-4,
        }
    }
}

/// Load stepping options (all load sizes are fractions of the full load, `λ ∈ [0, 1]`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LoadSteppingOptions {
    /// Initial number of equal load steps (default 1): the first step is `1 / initial_steps`.
    pub initial_steps: usize,
    /// Cut and grow steps adaptively (default `true`). Without it, the first failed step
    /// ends the solve.
    pub adaptive: bool,
    /// Factor applied to the step after fast convergence (default 1.5).
    pub growth_factor: f64,
    /// A step converging in at most this many iterations counts as fast and grows the
    /// next one by `growth_factor` (default 4).
    pub fast_iterations: usize,
    /// Iteration target of the adaptive stepping (default 16, about two thirds of the
    /// default `max_iterations`): after a step that needed `k > fast_iterations`
    /// iterations the next step is scaled by `√(target / k)`, kept within
    /// `[cut_factor, growth_factor]` — it grows again while steps converge in fewer
    /// iterations than the target and shrinks when they need more. (Thin shells need
    /// 7–12 iterations per step almost independently of the step size, so a lower target
    /// keeps the steps small: B5 with h = 1e-4, F = 1 N takes 53 steps with a target of
    /// 12, 35 with 16.)
    pub target_iterations: usize,
    /// Factor applied to a failed step (default 0.5).
    pub cut_factor: f64,
    /// Smallest load step (default `1e-6`); a cut below it ends the solve.
    pub min_step: f64,
    /// Largest load step (default 1).
    pub max_step: f64,
    /// Maximum number of step attempts, converged or not (default 1000).
    pub max_steps: usize,
}

impl Default for LoadSteppingOptions {
    fn default() -> Self {
        Self {
            initial_steps: 1,
            adaptive: true,
            growth_factor: 1.5,
            fast_iterations: 4,
            target_iterations: 16,
            cut_factor: 0.5,
            min_step: 1e-6,
            max_step: 1.0,
            max_steps: 1000,
        }
    }
}

/// Newton corrections with the previous iteration's factorization
/// ([`SparseSymmetricSolver::solve_new_tangent`], [`crate::linear`]): once the iterates
/// converge, the new tangent is assembled as always, but its system is solved by iterative
/// refinement preconditioned with the factorization held from the previous iteration
/// instead of a new factorization. The correction is the exact-tangent Newton correction
/// to `relative_error`, so Newton's quadratic convergence is kept (it is not the
/// modified-Newton chord step); when the refinement does not contract fast enough the new
/// tangent is factorized as without the option.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FactorizationReuseOptions {
    /// Whether to try at all (default `true`).
    pub enabled: bool,
    /// Tried at an iteration when the previous correction's relative increment
    /// (`‖W⁻¹ Δu‖₂ / ‖W⁻¹ (u − u_ref)‖₂`, as in the increment test) was at most this
    /// (default `1e-2`): the tangent has then changed little. After a try that did not
    /// contract fast enough, the next one in the same load step waits for an increment ten
    /// times below that try's.
    pub below_increment: f64,
    /// Largest estimated relative error of the correction (default `1e-8`).
    pub relative_error: f64,
    /// Largest estimated contraction of the refinement before the tangent is factorized
    /// instead (default `0.1`).
    pub max_contraction: f64,
    /// Most refinement corrections (default 4, at least 2).
    pub max_corrections: usize,
}

impl Default for FactorizationReuseOptions {
    fn default() -> Self {
        Self {
            enabled: true,
            below_increment: 1e-2,
            relative_error: 1e-8,
            max_contraction: 0.1,
            max_corrections: 4,
        }
    }
}

impl FactorizationReuseOptions {
    /// The tolerance of the linear solver's refinement.
    pub(crate) fn tolerance(&self) -> HeldFactorizationTolerance {
        HeldFactorizationTolerance {
            relative_error: self.relative_error,
            max_contraction: self.max_contraction,
            max_corrections: self.max_corrections,
        }
    }
}

/// Options of [`solve_static`]. Deserializable from scene files; unknown fields are
/// rejected and missing fields take their defaults.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NewtonOptions {
    /// Residual test: `‖W r‖₂ ≤ residual_tolerance · s(λ)` (default `1e-8`), where
    /// `W = diag(|K⁰ᵢᵢ|^{-1/2})` weighs each equation by the reference tangent's diagonal
    /// (so equations for positions, in force units, and for gradients, in force × length,
    /// are compared in the same units, √energy) and `s(λ) = λ ‖W F_ext‖₂ + ‖W F₀‖₂` is
    /// the scale of the applied loads (`F₀`: dead loads and the forces of prescribed
    /// coordinates at the reference, i.e. reactions of prescribed displacements). When
    /// both vanish, the internal-force scale `‖W K (u − u_ref)‖₂` is used. The test is
    /// invariant to the choice of units and to a rigid translation of the model.
    pub residual_tolerance: f64,
    /// Optional absolute alternative of the residual test: `‖r‖₂ ≤ absolute_residual_tolerance`
    /// (unweighted, in the model's force units; default 0 = off). Not unit-invariant.
    pub absolute_residual_tolerance: f64,
    /// Increment test: `‖W⁻¹ Δu‖₂ ≤ increment_tolerance · ‖W⁻¹ (u − u_ref)‖₂`, with `Δu`
    /// the Newton correction computed at the current iterate and `u − u_ref` the
    /// displacement from the reference configuration (default `1e-8`).
    ///
    /// Round-off is never substituted for these tolerances: when the residual stagnates
    /// at its round-off floor (about `ε ‖W |K| |u|‖₂`, which grows with the absolute
    /// coordinates) or the correction is at the rounding level of the coordinates before
    /// the tests hold, the step ends as round-off limited and [`NewtonOptions::round_off`]
    /// decides: a warning naming both numbers (default) or an error.
    pub increment_tolerance: f64,
    /// Optional absolute alternative of the increment test: `‖Δu‖₂ ≤
    /// absolute_increment_tolerance` (coordinate units; default 0 = off).
    pub absolute_increment_tolerance: f64,
    /// What to do when round-off keeps the tolerances out of reach (default: warn).
    pub round_off: RoundOffPolicy,
    /// Which tests must pass (default both).
    pub convergence: ConvergenceCriterion,
    /// Maximum Newton corrections per load step (default 25).
    pub max_iterations: usize,
    /// A residual above `divergence_factor · max(‖r₀‖, tolerance)` within a step counts as
    /// divergence (default `1e8`).
    pub divergence_factor: f64,
    /// Line search.
    pub line_search: LineSearchOptions,
    /// Load stepping.
    pub stepping: LoadSteppingOptions,
    /// Sparse linear solver.
    pub linear: LinearSolverOptions,
    /// Newton corrections with the previous iteration's factorization near convergence.
    pub factorization_reuse: FactorizationReuseOptions,
    /// The increment test after a very small correction: with the held factorization and
    /// the residual alone, or with a new tangent ([`ConvergedCheck`]; default
    /// `held_factorization`).
    pub converged_check: ConvergedCheck,
}

impl Default for NewtonOptions {
    fn default() -> Self {
        Self {
            residual_tolerance: 1e-8,
            absolute_residual_tolerance: 0.0,
            increment_tolerance: 1e-8,
            absolute_increment_tolerance: 0.0,
            round_off: RoundOffPolicy::Warn,
            convergence: ConvergenceCriterion::Both,
            max_iterations: 25,
            divergence_factor: 1e8,
            line_search: LineSearchOptions::default(),
            stepping: LoadSteppingOptions::default(),
            linear: LinearSolverOptions::default(),
            factorization_reuse: FactorizationReuseOptions::default(),
            converged_check: ConvergedCheck::HeldFactorization,
        }
    }
}

impl NewtonOptions {
    /// Checks the options for values that make no sense (negative tolerances, zero
    /// steps, …).
    pub fn validate(&self) -> Result<(), String> {
        let nonneg = [
            ("residual_tolerance", self.residual_tolerance),
            ("absolute_residual_tolerance", self.absolute_residual_tolerance),
            ("increment_tolerance", self.increment_tolerance),
            ("absolute_increment_tolerance", self.absolute_increment_tolerance),
            ("line_search.armijo", self.line_search.armijo),
            ("linear.pivot_tolerance", self.linear.pivot_tolerance),
        ];
        for (name, v) in nonneg {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("{name} must be finite and ≥ 0, got {v}"));
            }
        }
        let s = &self.stepping;
        if s.initial_steps == 0 {
            return Err("stepping.initial_steps must be ≥ 1".into());
        }
        if s.target_iterations == 0 {
            return Err("stepping.target_iterations must be ≥ 1".into());
        }
        if self.max_iterations == 0 {
            return Err("max_iterations must be ≥ 1".into());
        }
        if s.max_steps == 0 {
            return Err("stepping.max_steps must be ≥ 1".into());
        }
        if !(s.growth_factor.is_finite() && s.growth_factor >= 1.0) {
            return Err(format!(
                "stepping.growth_factor must be ≥ 1, got {}",
                s.growth_factor
            ));
        }
        if !(s.cut_factor > 0.0 && s.cut_factor < 1.0) {
            return Err(format!(
                "stepping.cut_factor must be in (0, 1), got {}",
                s.cut_factor
            ));
        }
        if !(s.min_step > 0.0 && s.min_step <= 1.0) {
            return Err(format!("stepping.min_step must be in (0, 1], got {}", s.min_step));
        }
        if !(s.max_step >= s.min_step && s.max_step.is_finite()) {
            return Err(format!(
                "stepping.max_step must be ≥ min_step, got {}",
                s.max_step
            ));
        }
        if self.divergence_factor.is_nan() || self.divergence_factor <= 1.0 {
            return Err(format!(
                "divergence_factor must be > 1, got {}",
                self.divergence_factor
            ));
        }
        if self.line_search.armijo >= 1.0 {
            return Err("line_search.armijo must be < 1".into());
        }
        let f = &self.factorization_reuse;
        if !(f.below_increment.is_finite() && f.below_increment >= 0.0) {
            return Err(format!(
                "factorization_reuse.below_increment must be finite and ≥ 0, got {}",
                f.below_increment
            ));
        }
        if !(f.relative_error > 0.0 && f.relative_error < 1.0) {
            return Err(format!(
                "factorization_reuse.relative_error must be in (0, 1), got {}",
                f.relative_error
            ));
        }
        if !(f.max_contraction > 0.0 && f.max_contraction < 1.0) {
            return Err(format!(
                "factorization_reuse.max_contraction must be in (0, 1), got {}",
                f.max_contraction
            ));
        }
        if f.max_corrections < 2 {
            return Err(format!(
                "factorization_reuse.max_corrections must be ≥ 2 (the contraction estimate needs two), got {}",
                f.max_corrections
            ));
        }
        Ok(())
    }
}

/// Seconds spent in one iteration (or summed over a solve).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Timings {
    /// Wall-clock total.
    pub total: f64,
    /// Element evaluation (forces and tangents), as reported by the system.
    pub element: f64,
    /// Scatter into the global residual and tangent, as reported by the system.
    pub scatter: f64,
    /// Numeric factorization and solve (including checks and refinement).
    pub linear: f64,
    /// Residual evaluations of the line search.
    pub line_search: f64,
}

impl Timings {
    fn add(&mut self, o: &Timings) {
        self.total += o.total;
        self.element += o.element;
        self.scatter += o.scatter;
        self.linear += o.linear;
        self.line_search += o.line_search;
    }
}

/// One Newton iteration: the state `u_k`, its residual and the correction computed there.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct IterationRecord {
    /// Index of the step attempt (0-based, counting cut attempts too).
    pub step: usize,
    /// Target load factor of the step.
    pub load_factor: f64,
    /// Iteration `k` within the step (0 = the step's starting state).
    pub iteration: usize,
    /// `‖r(u_k, λ)‖₂`.
    pub residual_norm: f64,
    /// `‖Δu_k‖₂` of the Newton correction `Δu_k = −K⁻¹ r` (0 when not computed).
    pub increment_norm: f64,
    /// `‖W r‖₂ / s(λ)`: the residual relative to the load scale (see
    /// [`NewtonOptions::residual_tolerance`]).
    #[serde(default)]
    pub relative_residual: f64,
    /// `‖W⁻¹ Δu‖₂ / ‖W⁻¹ (u − u_ref)‖₂` (0 when not computed, infinite at zero displacement).
    #[serde(default)]
    pub relative_increment: f64,
    /// Accepted line-search factor `α` (1 without line search; 0 when the correction was
    /// not applied: converged or failed).
    pub line_search_factor: f64,
    /// Whether the correction was solved with the previous iteration's factorization
    /// ([`FactorizationReuseOptions`]) instead of a factorization of this tangent.
    #[serde(default)]
    pub held_factorization: bool,
    /// Whether the iteration was the convergence check with the held factorization
    /// ([`NewtonOptions::converged_check`]): no tangent assembled at `u_k`,
    /// `increment_norm` is `‖P⁻¹ r‖₂` and `relative_increment` the bound of the test.
    #[serde(default)]
    pub held_check: bool,
    /// Time split of the iteration.
    pub seconds: Timings,
}

/// One load-step attempt.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepRecord {
    /// Index of the attempt (0-based).
    pub step: usize,
    /// Converged load factor the attempt started from.
    pub start_load_factor: f64,
    /// Target load factor.
    pub load_factor: f64,
    /// Whether it converged.
    pub converged: bool,
    /// Newton corrections applied (0 if the starting state already satisfied the tests).
    pub iterations: usize,
    /// Why it failed, if it did.
    pub failure: Option<String>,
    /// Negative pivots (= negative tangent eigenvalues) of the last `LDLᵀ` factorization
    /// in the step: at the converged state under [`ConvergenceCriterion::Both`] or
    /// [`ConvergenceCriterion::Increment`]. `None` if `LU` was used.
    pub negative_pivots: Option<usize>,
    /// Whether the step ended round-off limited (converged without meeting the
    /// tolerances, see [`RoundOffPolicy`]).
    #[serde(default)]
    pub round_off_limited: bool,
    /// Time split of the step.
    pub seconds: Timings,
    /// Its iterations.
    pub records: Vec<IterationRecord>,
}

impl StepRecord {
    /// `r_{k+1} / r_k²` over the step's iterations; bounded for quadratic convergence.
    pub fn convergence_ratios(&self) -> Vec<f64> {
        convergence_ratios(self)
    }
}

/// The ratios `r_{k+1} / r_k²` of consecutive residual norms of a step: bounded ratios
/// show quadratic convergence. Pairs with `r_k = 0` are skipped.
pub fn convergence_ratios(step: &StepRecord) -> Vec<f64> {
    step.records
        .windows(2)
        .filter(|w| w[0].residual_norm > 0.0)
        .map(|w| w[1].residual_norm / (w[0].residual_norm * w[0].residual_norm))
        .collect()
}

/// Estimated orders of convergence `p_k = ln(r_{k+1}/r_k) / ln(r_k/r_{k−1})` of a step
/// (→ 2 for quadratic convergence). Triples with a zero residual or `r_k = r_{k−1}` are
/// skipped.
pub fn convergence_orders(step: &StepRecord) -> Vec<f64> {
    step.records
        .windows(3)
        .filter_map(|w| {
            let (a, b, c) = (w[0].residual_norm, w[1].residual_norm, w[2].residual_norm);
            if a > 0.0 && b > 0.0 && c > 0.0 && a != b {
                Some((c / b).ln() / (b / a).ln())
            } else {
                None
            }
        })
        .collect()
}

/// Kinds of [`SolveWarning`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WarningKind {
    /// Round-off kept the residual (or increment) tolerance out of reach in some steps.
    RoundOffFloor,
    /// The tangent at the final converged state has negative eigenvalues.
    UnstableEquilibrium,
    /// `LDLᵀ` had a collapsed pivot or an inaccurate solution and `LU` was used.
    LuFallback,
    /// The tangent at the reference state is singular (a mechanism or rigid-body mode).
    SingularReference,
}

/// Something the user must know about a solve that nevertheless produced a state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SolveWarning {
    /// What kind.
    pub kind: WarningKind,
    /// A sentence for the user, with the numbers and what to do.
    pub message: String,
    /// Unknowns it concerns (e.g. collapsed pivots), for the caller to name.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub unknowns: Vec<usize>,
}

/// The convergence tests used and what the final state reached.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ConvergenceSummary {
    /// Which tests had to pass.
    pub criterion: ConvergenceCriterion,
    /// The requested relative residual tolerance.
    pub residual_tolerance: f64,
    /// The requested relative increment tolerance.
    pub increment_tolerance: f64,
    /// The absolute residual alternative (0 = off).
    pub absolute_residual_tolerance: f64,
    /// The absolute increment alternative (0 = off).
    pub absolute_increment_tolerance: f64,
    /// `‖r‖₂` at the last converged state (the model's force units).
    pub residual_norm: f64,
    /// `‖W r‖₂ / s(λ)` there (compare with `residual_tolerance`).
    pub relative_residual: f64,
    /// `‖W⁻¹ Δu‖₂ / ‖W⁻¹ (u − u_ref)‖₂` of the last correction computed there (compare
    /// with `increment_tolerance`; 0 when not computed).
    pub relative_increment: f64,
    /// The load scale `s(λ)` of the relative residual.
    pub load_scale: f64,
    /// Estimated round-off floor of the relative residual there, `ε ‖W |K| |u|‖₂ / s(λ)`.
    pub relative_round_off_floor: f64,
    /// Whether every converged step met the requested tests (false when some step was
    /// round-off limited).
    pub tolerance_met: bool,
    /// Round-off-limited steps.
    pub round_off_limited_steps: usize,
}

/// Totals of a solve.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SolveReport {
    /// All step attempts, in order.
    pub steps: Vec<StepRecord>,
    /// Newton corrections over all attempts.
    pub total_iterations: usize,
    /// Converged steps.
    pub converged_steps: usize,
    /// Failed attempts that were retried with a smaller load step.
    pub cutbacks: usize,
    /// Time split over the solve.
    pub seconds: Timings,
    /// Linear solver counters: symbolic analyses vs numeric factorizations, fallbacks.
    pub linear: LinearSolverStats,
    /// Load steps whose first iteration was solved with the factorization of the previous
    /// step's converged state instead of a new one (a tangent independent of the load
    /// factor, [`StaticSystem::tangent_depends_on_load_factor`]): each saved one tangent
    /// assembly and one numeric factorization.
    #[serde(default)]
    pub reused_factorizations: usize,
    /// The convergence tests and the final state's residual, increment and floor.
    #[serde(default)]
    pub convergence: ConvergenceSummary,
    /// Warnings: round-off floor, unstable equilibrium, LU fallbacks.
    #[serde(default)]
    pub warnings: Vec<SolveWarning>,
}

impl SolveReport {
    /// The converged steps.
    pub fn converged(&self) -> impl Iterator<Item = &StepRecord> {
        self.steps.iter().filter(|s| s.converged)
    }
}

/// The solution at `λ = 1`.
#[derive(Clone, Debug, PartialEq)]
pub struct StaticSolution {
    /// Unknowns at `λ = 1`.
    pub unknowns: Vec<f64>,
    /// Load factor reached (always 1).
    pub load_factor: f64,
    /// `‖r(u, 1)‖₂` at the returned unknowns.
    pub residual_norm: f64,
    /// Records and totals.
    pub report: SolveReport,
}

/// What went wrong.
#[derive(Clone, Debug, PartialEq)]
pub enum SolveErrorKind {
    /// Inconsistent options or system (dimensions).
    InvalidInput(String),
    /// The tangent is singular (message from the linear solver names the unknown).
    SingularTangent(String),
    /// Another linear solver failure (ill-conditioning, non-finite tangent).
    LinearSolver(String),
    /// The system returned an error (e.g. a degenerate element state).
    Element(String),
    /// A residual, increment or norm was NaN or infinite.
    NonFinite(String),
    /// The residual grew beyond `divergence_factor` times its initial value.
    Diverged {
        /// Residual norm reached.
        residual_norm: f64,
    },
    /// The step did not converge within `max_iterations`.
    MaxIterations {
        /// Iterations done.
        iterations: usize,
        /// Residual norm reached.
        residual_norm: f64,
    },
    /// Adaptive cutting went below `min_step`; `cause` is the last failure.
    StepBelowMinimum {
        /// The step that would have been tried next.
        step: f64,
        /// The last failure.
        cause: Box<SolveErrorKind>,
    },
    /// `max_steps` attempts were used up.
    MaxSteps {
        /// Attempts done.
        steps: usize,
    },
    /// Round-off keeps the requested tolerance out of reach ([`RoundOffPolicy::Error`],
    /// or a floor above [`ROUND_OFF_ACCEPT_LIMIT`]).
    RoundOffFloor {
        /// Relative residual reached.
        relative_residual: f64,
        /// Estimated relative round-off floor.
        relative_floor: f64,
        /// The requested relative tolerance.
        tolerance: f64,
        /// Load factor of the step.
        load_factor: f64,
    },
    /// The cancellation flag was raised (e.g. by SIGINT).
    Interrupted,
}

impl fmt::Display for SolveErrorKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::InvalidInput(m) => write!(f, "invalid input: {m}"),
            Self::SingularTangent(m) | Self::LinearSolver(m) => f.write_str(m),
            Self::Element(m) => write!(f, "element error: {m}"),
            Self::NonFinite(m) => write!(f, "non-finite value: {m}"),
            Self::Diverged { residual_norm } => {
                write!(f, "Newton iteration diverged (residual norm {residual_norm:.3e})")
            }
            Self::MaxIterations {
                iterations,
                residual_norm,
            } => write!(
                f,
                "no convergence within {iterations} iterations (residual norm {residual_norm:.3e})"
            ),
            Self::StepBelowMinimum { step, cause } => write!(
                f,
                "load step cut below the minimum ({step:.3e}); last failure: {cause}"
            ),
            Self::MaxSteps { steps } => write!(f, "maximum number of load steps ({steps}) used up"),
            Self::RoundOffFloor {
                relative_residual,
                relative_floor,
                tolerance,
                load_factor,
            } => write!(
                f,
                "{}",
                round_off_message(*relative_residual, *relative_floor, *tolerance, *load_factor)
            ),
            Self::Interrupted => f.write_str("interrupted"),
        }
    }
}

fn round_off_message(rel: f64, floor: f64, tol: f64, lambda: f64) -> String {
    format!(
        "round-off limits the relative residual to about {floor:.1e} (reached {rel:.1e} at load \
         factor {lambda}), above the requested residual_tolerance = {tol:.1e}; the floor grows with the \
         coordinates' magnitude relative to the displacements (a model far from the origin, or \
         a tiny load) and with the stiffness contrast: move the model closer to the origin, or \
         set residual_tolerance ≥ {:.0e}",
        suggest_tolerance(rel.max(floor)),
    )
}

/// A tolerance a little above `x` (twice it, rounded up to one significant digit).
fn suggest_tolerance(x: f64) -> f64 {
    let y = 2.0 * x;
    if y > 0.0 && y.is_finite() {
        let m = 10f64.powf(y.log10().floor());
        (y / m).ceil() * m
    } else {
        x
    }
}

/// A failed solve, with the last converged state so callers can report partial progress.
#[derive(Clone, Debug, PartialEq)]
pub struct SolveError {
    /// What happened.
    pub kind: SolveErrorKind,
    /// Last converged load factor (0 if no step converged).
    pub last_converged_load_factor: f64,
    /// Unknowns at that load factor.
    pub last_converged_unknowns: Vec<f64>,
    /// Records and totals up to the failure.
    pub report: SolveReport,
    /// Unknowns the failure is attributed to (collapsed pivots of a singular tangent),
    /// for the caller to name; empty otherwise.
    pub unknowns: Vec<usize>,
}

impl fmt::Display for SolveError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} (last converged load factor {})",
            self.kind, self.last_converged_load_factor
        )
    }
}

impl std::error::Error for SolveError {}

/// What a [`Progress`] report is about.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ProgressEvent {
    /// An iteration finished (residual evaluated, correction maybe applied).
    Iteration,
    /// A step converged.
    StepConverged,
    /// A step failed and will be retried with a smaller load increment.
    StepCut,
}

/// Progress report passed to the observer of [`solve_static`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Progress {
    /// What happened.
    pub event: ProgressEvent,
    /// Step attempt index (0-based).
    pub step: usize,
    /// Iteration within the step.
    pub iteration: usize,
    /// Target load factor of the current step.
    pub target_load_factor: f64,
    /// Load factor converged so far.
    pub converged_load_factor: f64,
    /// Current residual norm.
    pub residual_norm: f64,
}

pub(crate) fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// A failure inside one load step.
struct StepFailure {
    kind: SolveErrorKind,
    /// Retrying with a smaller step cannot help (e.g. singular tangent at the converged
    /// starting state).
    fatal: bool,
    /// Unknowns it is attributed to (collapsed pivots).
    unknowns: Vec<usize>,
}

impl StepFailure {
    /// A failure that a smaller load step may avoid, attributed to no unknown.
    fn retryable(kind: SolveErrorKind) -> Self {
        Self {
            kind,
            fatal: false,
            unknowns: Vec::new(),
        }
    }
}

pub(crate) fn linear_kind(e: LinearSolverError) -> SolveErrorKind {
    match e {
        LinearSolverError::SingularTangent { .. } => SolveErrorKind::SingularTangent(e.to_string()),
        _ => SolveErrorKind::LinearSolver(e.to_string()),
    }
}

struct Workspace {
    r: Vec<f64>,
    k: Vec<f64>,
    du: Vec<f64>,
    neg_r: Vec<f64>,
    trial: Vec<f64>,
    r_trial: Vec<f64>,
}

#[derive(Clone, Copy, Debug)]
struct StepOutcome {
    iterations: usize,
    residual_norm: f64,
    relative_residual: f64,
    relative_increment: f64,
    load_scale: f64,
    relative_floor: f64,
    /// The tests were not met but round-off prevents further progress.
    round_off_limited: bool,
    /// Whether the residual test held (false only when round-off limited).
    residual_met: bool,
    /// Whether the last factorization is at the returned state.
    factorized: bool,
    /// Whether the step ended with the convergence check with the held factorization: the
    /// solver holds the previous iterate's tangent, and its negative pivots are known.
    held_check: bool,
}

/// The residual test at an iterate (see [`NewtonOptions::residual_tolerance`]).
struct ResidualTest {
    /// `‖W r‖₂`.
    wr: f64,
    /// The load scale `s(λ)`.
    scale: f64,
    /// `residual_tolerance · s(λ)`.
    tol_w: f64,
    /// `‖W r‖₂ / s(λ)`.
    rel_r: f64,
    /// Whether the test holds.
    res_ok: bool,
}

/// Below this multiple of `√increment_tolerance` of the previous correction's relative
/// increment, the convergence check with the held factorization is tried
/// ([`NewtonOptions::converged_check`]).
const HELD_CHECK_FACTOR: f64 = 0.1;

/// The fixed scales of the convergence tests of one solve.
#[derive(Default)]
struct Scales {
    /// `Wᵢ = |K⁰ᵢᵢ|^{-1/2}` from the first tangent (at the reference state); empty until
    /// it is assembled.
    w: Vec<f64>,
    /// Position of each diagonal entry in the pattern's values.
    diag_pos: Vec<usize>,
    /// `‖W F_ext‖₂` (free rows).
    f_ext: Vec<f64>,
    /// `r(u_ref, 0)`: dead loads and forces of prescribed coordinates.
    f0: Vec<f64>,
    f_ext_w: f64,
    f0_w: f64,
}

pub(crate) fn wnorm(v: &[f64], w: &[f64]) -> f64 {
    v.iter()
        .zip(w)
        .map(|(x, s)| (x * s) * (x * s))
        .sum::<f64>()
        .sqrt()
}

pub(crate) fn wnorm_inv(v: &[f64], w: &[f64]) -> f64 {
    v.iter()
        .zip(w)
        .map(|(x, s)| (x / s) * (x / s))
        .sum::<f64>()
        .sqrt()
}

pub(crate) fn relative(x: f64, scale: f64) -> f64 {
    if scale > 0.0 {
        x / scale
    } else if x == 0.0 {
        0.0
    } else {
        f64::INFINITY
    }
}

struct Ctx<'a, 'o> {
    system: &'a dyn StaticSystem,
    options: &'a NewtonOptions,
    solver: &'a mut SparseSymmetricSolver,
    observer: Option<&'a mut (dyn FnMut(&Progress) + 'o)>,
    cancel: Option<&'a AtomicBool>,
    ws: Workspace,
    converged_lambda: f64,
    /// The unknowns of the reference configuration: increments are measured against the
    /// displacement `u − u_ref`, not against the absolute coordinates.
    u_ref: Vec<f64>,
    scales: Scales,
    /// Whether the next factorization is the first of the solve (at the reference state).
    first_factorization: bool,
    /// Whether the solver holds the factorization of the tangent at the last converged
    /// state (and `ws.k` its values), valid at any load factor
    /// ([`StaticSystem::tangent_depends_on_load_factor`] is false): the next step's first
    /// iteration then reuses it.
    start_factorized: bool,
    /// Whether the last step ended with the convergence check with the held factorization
    /// (valid at any load factor, as for `start_factorized`): the next step's first
    /// tangent is then close to the held factorization's, which is tried on it.
    start_near_factorized: bool,
    /// First iterations of a step solved with the previous step's last factorization.
    reused_factorizations: usize,
    /// Collapsed pivots of the first factorization that fell back to `LU`.
    lu_fallback_unknowns: Vec<usize>,
    /// Collapsed pivots of the tangent at the reference state.
    reference_collapsed: Vec<usize>,
}

impl Ctx<'_, '_> {
    fn notify(&mut self, p: Progress) {
        if let Some(obs) = self.observer.as_mut() {
            obs(&p);
        }
    }

    fn cancelled(&self) -> bool {
        self.cancel.is_some_and(|c| c.load(Ordering::Relaxed))
    }

    /// Weights from the diagonal of the tangent just assembled (the reference state).
    fn init_weights(&mut self) {
        let d: Vec<f64> = self.scales.diag_pos.iter().map(|&p| self.ws.k[p].abs()).collect();
        let good: Vec<f64> = d.iter().copied().filter(|x| *x > 0.0 && x.is_finite()).collect();
        // A zero diagonal (an unknown without stiffness) makes the tangent singular; its
        // weight only matters for the report, so any positive value will do.
        let fallback = if good.is_empty() {
            1.0
        } else {
            good.iter().sum::<f64>() / good.len() as f64
        };
        self.scales.w = d
            .iter()
            .map(|&x| 1.0 / if x > 0.0 && x.is_finite() { x } else { fallback }.sqrt())
            .collect();
        self.scales.f_ext_w = wnorm(&self.scales.f_ext, &self.scales.w);
        self.scales.f0_w = wnorm(&self.scales.f0, &self.scales.w);
    }

    /// `‖W K (u − u_ref)‖₂` with the tangent just assembled: the internal-force scale.
    fn internal_scale(&self, u: &[f64]) -> f64 {
        let p = self.system.pattern();
        let mut s = 0.0;
        for i in 0..p.n {
            let mut acc = 0.0;
            for q in p.row_ptr[i]..p.row_ptr[i + 1] {
                let j = p.col_idx[q];
                acc += self.ws.k[q] * (u[j] - self.u_ref[j]);
            }
            let v = acc * self.scales.w[i];
            s += v * v;
        }
        s.sqrt()
    }

    /// The residual test of the residual in `ws.r` at `u` (weights from the first tangent,
    /// taken now if this is it).
    fn residual_test(&mut self, u: &[f64], lambda: f64) -> ResidualTest {
        let opt = self.options;
        if self.scales.w.is_empty() {
            self.init_weights();
        }
        let wr = wnorm(&self.ws.r, &self.scales.w);
        let mut scale = lambda.abs() * self.scales.f_ext_w + self.scales.f0_w;
        if scale.is_nan() || scale <= 0.0 {
            scale = self.internal_scale(u);
        }
        let tol_w = opt.residual_tolerance * scale;
        let res_ok = wr <= tol_w
            || (opt.absolute_residual_tolerance > 0.0 && norm(&self.ws.r) <= opt.absolute_residual_tolerance);
        ResidualTest {
            wr,
            scale,
            tol_w,
            rel_r: relative(wr, scale),
            res_ok,
        }
    }

    /// `(‖W⁻¹ Δu‖₂, ‖W⁻¹ (u − u_ref)‖₂)` of the correction in `ws.du` at `u`: the two
    /// sides of the increment test.
    fn increment_norms(&self, u: &[f64]) -> (f64, f64) {
        let w = &self.scales.w;
        let disp_w = u
            .iter()
            .zip(&self.u_ref)
            .zip(w)
            .map(|((a, b), s)| ((a - b) / s) * ((a - b) / s))
            .sum::<f64>()
            .sqrt();
        (wnorm_inv(&self.ws.du, w), disp_w)
    }

    /// The convergence check with the held factorization at `u`
    /// ([`NewtonOptions::converged_check`]): the residual alone is assembled
    /// and the increment test applied to `P⁻¹ r` with half the tolerance. `Some` with the
    /// step's outcome when both tests hold; `None` when they do not (or the held
    /// factorization cannot tell), and the iteration is then done in full. Its time is
    /// added to `it`.
    fn held_check(
        &mut self,
        u: &[f64],
        lambda: f64,
        it: &mut IterationRecord,
    ) -> Result<Option<StepOutcome>, StepFailure> {
        let opt = self.options;
        let t = Instant::now();
        let assembled = self.system.residual(u, lambda, &mut self.ws.r);
        it.seconds.element += t.elapsed().as_secs_f64();
        if let Err(e) = assembled {
            return Err(StepFailure::retryable(SolveErrorKind::Element(e.message)));
        }
        let rnorm = norm(&self.ws.r);
        if !rnorm.is_finite() {
            // The full iteration reports it.
            return Ok(None);
        }
        let test = self.residual_test(u, lambda);
        if !test.res_ok && opt.convergence != ConvergenceCriterion::Increment {
            return Ok(None);
        }
        let t_lin = Instant::now();
        for (n, r) in self.ws.neg_r.iter_mut().zip(&self.ws.r) {
            *n = -r;
        }
        let contraction = self.solver.held_correction(&self.ws.neg_r, &mut self.ws.du);
        it.seconds.linear += t_lin.elapsed().as_secs_f64();
        let Ok(Some(q)) = contraction else {
            return Ok(None);
        };
        if q >= 0.5 {
            return Ok(None);
        }
        let (dnorm_w, disp_w) = self.increment_norms(u);
        let bound_w = dnorm_w / (1.0 - q);
        let dnorm = norm(&self.ws.du);
        let inc_ok = bound_w <= 0.5 * opt.increment_tolerance * disp_w
            || (opt.absolute_increment_tolerance > 0.0
                && dnorm / (1.0 - q) <= 0.5 * opt.absolute_increment_tolerance);
        if !inc_ok {
            return Ok(None);
        }
        let rel_inc = relative(bound_w, disp_w);
        it.residual_norm = rnorm;
        it.relative_residual = test.rel_r;
        it.increment_norm = dnorm;
        it.relative_increment = rel_inc;
        it.held_check = true;
        Ok(Some(StepOutcome {
            iterations: it.iteration,
            residual_norm: rnorm,
            relative_residual: test.rel_r,
            relative_increment: rel_inc,
            load_scale: test.scale,
            relative_floor: relative(self.round_off_floor(u), test.scale),
            round_off_limited: false,
            residual_met: test.res_ok,
            factorized: false,
            held_check: true,
        }))
    }

    /// Round-off floor of `‖W r‖₂`: the internal forces are computed from the absolute
    /// coordinates, so each equation carries an error of about `ε Σⱼ |Kᵢⱼ| |uⱼ|`. One pass
    /// over the tangent, so it is computed only where it is used: for a step's outcome and
    /// when the residual stagnates.
    fn round_off_floor(&self, u: &[f64]) -> f64 {
        let p = self.system.pattern();
        let (k, w) = (&self.ws.k, &self.scales.w);
        // Rows in parallel, summed in order afterwards: the same at any thread count.
        let rows: Vec<f64> = (0..p.n)
            .into_par_iter()
            .with_min_len(1024)
            .map(|i| {
                let acc: f64 = (p.row_ptr[i]..p.row_ptr[i + 1])
                    .map(|q| (k[q] * u[p.col_idx[q]]).abs())
                    .sum();
                let v = acc * w[i];
                v * v
            })
            .collect();
        f64::EPSILON * rows.iter().sum::<f64>().sqrt()
    }

    /// Newton iterations at load factor `lambda` from `u` (updated in place).
    fn newton_step(
        &mut self,
        step: usize,
        lambda: f64,
        u: &mut [f64],
        record: &mut StepRecord,
    ) -> Result<StepOutcome, StepFailure> {
        let opt = self.options;
        let system = self.system;
        let mut wr0 = f64::NAN;
        let mut wr_prev = f64::INFINITY;
        // Relative increment of the previous correction of this step, and the one below which
        // the held factorization is tried (tightened tenfold below the increment of a try that
        // was declined, so a step whose tangent keeps changing does not pay for many tries).
        let mut rel_inc_prev = f64::INFINITY;
        let mut held_below = opt.factorization_reuse.below_increment;
        // Converged checks with the held factorization that failed in this step: tried at
        // most twice (a residual still above its tolerance after a tiny correction usually
        // meets it one iteration later; one that stagnates at round-off would fail each
        // time, and each try costs a residual assembly).
        let mut held_check_failures = 0;
        let fail = StepFailure::retryable;
        for k in 0..=opt.max_iterations {
            if self.cancelled() {
                return Err(StepFailure {
                    kind: SolveErrorKind::Interrupted,
                    fatal: true,
                    unknowns: Vec::new(),
                });
            }
            let t_iter = Instant::now();
            let mut it = IterationRecord {
                step,
                load_factor: lambda,
                iteration: k,
                residual_norm: f64::NAN,
                increment_norm: 0.0,
                relative_residual: f64::NAN,
                relative_increment: 0.0,
                line_search_factor: 0.0,
                held_factorization: false,
                held_check: false,
                seconds: Timings::default(),
            };
            let finish = |it: &mut IterationRecord, record: &mut StepRecord| {
                it.seconds.total = t_iter.elapsed().as_secs_f64();
                record.seconds.add(&it.seconds);
                record.records.push(it.clone());
            };
            let held = &opt.factorization_reuse;
            // Converged by the check with the held factorization, without a new tangent.
            if k > 0
                && held_check_failures < 2
                && opt.converged_check == ConvergedCheck::HeldFactorization
                && matches!(
                    opt.convergence,
                    ConvergenceCriterion::Both | ConvergenceCriterion::Increment
                )
                && rel_inc_prev <= HELD_CHECK_FACTOR * opt.increment_tolerance.sqrt()
            {
                if let Some(out) = self.held_check(u, lambda, &mut it)? {
                    record.negative_pivots = self.solver.negative_pivots();
                    finish(&mut it, record);
                    self.progress_iteration(step, k, lambda, out.residual_norm);
                    return Ok(out);
                }
                held_check_failures += 1;
            }
            // The first iteration of a step that starts from a converged state whose tangent
            // is still factorized and does not depend on λ needs only the residual: its
            // tangent, and so its factorization, are the previous step's last ones.
            let reuse = k == 0 && std::mem::take(&mut self.start_factorized);
            let assembled = if reuse {
                let t = Instant::now();
                system
                    .residual(u, lambda, &mut self.ws.r)
                    .map(|_| AssemblyTimings {
                        element_seconds: t.elapsed().as_secs_f64(),
                        scatter_seconds: 0.0,
                    })
            } else {
                system.residual_and_tangent(u, lambda, &mut self.ws.r, &mut self.ws.k)
            };
            let timings = match assembled {
                Ok(t) => t,
                Err(e) => {
                    return Err(fail(SolveErrorKind::Element(e.message)));
                }
            };
            it.seconds.element += timings.element_seconds;
            it.seconds.scatter += timings.scatter_seconds;
            let rnorm = norm(&self.ws.r);
            it.residual_norm = rnorm;
            if !rnorm.is_finite() {
                finish(&mut it, record);
                return Err(fail(SolveErrorKind::NonFinite(format!(
                    "residual norm at iteration {k} of the step to λ = {lambda}"
                ))));
            }
            let ResidualTest {
                wr,
                scale,
                tol_w,
                rel_r,
                res_ok,
            } = self.residual_test(u, lambda);
            it.relative_residual = rel_r;
            let outcome =
                |iterations: usize, rel_inc: f64, floor: f64, limited: bool, factorized: bool| StepOutcome {
                    iterations,
                    residual_norm: rnorm,
                    relative_residual: rel_r,
                    relative_increment: rel_inc,
                    load_scale: scale,
                    relative_floor: relative(floor, scale),
                    round_off_limited: limited,
                    residual_met: res_ok,
                    factorized,
                    held_check: false,
                };
            if opt.convergence == ConvergenceCriterion::Residual && res_ok {
                finish(&mut it, record);
                self.progress_iteration(step, k, lambda, rnorm);
                return Ok(outcome(k, 0.0, self.round_off_floor(u), false, false));
            }
            if k == 0 {
                wr0 = wr;
            }
            if k > 0 && wr > opt.divergence_factor * wr0.max(tol_w) {
                finish(&mut it, record);
                return Err(fail(SolveErrorKind::Diverged { residual_norm: rnorm }));
            }

            // Newton correction: K Δu = −r.
            let t_lin = Instant::now();
            for (n, r) in self.ws.neg_r.iter_mut().zip(&self.ws.r) {
                *n = -r;
            }
            // Near convergence the previous iteration's factorization preconditions the
            // exact-tangent correction ([`FactorizationReuseOptions`]).
            let tolerance = held.tolerance();
            // At a step's start after a check with the held factorization, the tangent
            // is the checked state's, close to the held factorization's.
            let near = k == 0 && std::mem::take(&mut self.start_near_factorized);
            let try_held = !reuse && held.enabled && ((k > 0 && rel_inc_prev <= held_below) || near);
            let first = !reuse && !try_held && std::mem::replace(&mut self.first_factorization, false);
            let lin = if reuse {
                // The solver holds the converged state's tangent; its factorization is that
                // tangent's, or the previous iteration's when the last correction reused it.
                self.solver
                    .solve_held(
                        &self.ws.neg_r,
                        &mut self.ws.du,
                        held.enabled.then_some(&tolerance),
                    )
                    .map(|path| {
                        if path != CorrectionPath::Factorized {
                            self.reused_factorizations += 1;
                        }
                        it.held_factorization = matches!(path, CorrectionPath::Reused { .. });
                    })
            } else {
                self.solver
                    .solve_new_tangent(
                        &self.ws.k,
                        &self.ws.neg_r,
                        &mut self.ws.du,
                        try_held.then_some(&tolerance),
                    )
                    .map(|path| {
                        it.held_factorization = matches!(path, CorrectionPath::Reused { .. });
                        if try_held && !it.held_factorization {
                            held_below = 0.1 * rel_inc_prev;
                        }
                    })
            };
            let collapsed = self.solver.collapsed_unknowns().to_vec();
            if first && !collapsed.is_empty() && self.solver.options().method != LinearMethod::Lu {
                // A stress-free reference state with a singular tangent: a rigid-body mode
                // or a mechanism (e.g. a zero-energy mode of under-integrated elements).
                // The solve may still succeed when the load does not excite it; it is
                // reported either way.
                self.reference_collapsed = collapsed.clone();
            }
            if self.solver.uses_lu() && self.lu_fallback_unknowns.is_empty() {
                self.lu_fallback_unknowns = collapsed.clone();
            }
            it.seconds.linear = t_lin.elapsed().as_secs_f64();
            record.negative_pivots = self.solver.negative_pivots();
            if let Err(e) = lin {
                finish(&mut it, record);
                return Err(StepFailure {
                    kind: linear_kind(e),
                    // The tangent at the starting (converged) state does not depend on
                    // the load step: cutting cannot help.
                    fatal: k == 0,
                    unknowns: collapsed,
                });
            }
            let dnorm = norm(&self.ws.du);
            it.increment_norm = dnorm;
            if !dnorm.is_finite() {
                finish(&mut it, record);
                return Err(fail(SolveErrorKind::NonFinite(format!(
                    "Newton increment at iteration {k}"
                ))));
            }
            let w = &self.scales.w;
            let (dnorm_w, disp_w) = self.increment_norms(u);
            let rel_inc = relative(dnorm_w, disp_w);
            it.relative_increment = rel_inc;
            rel_inc_prev = rel_inc;
            let inc_ok = dnorm_w <= opt.increment_tolerance * disp_w
                || (opt.absolute_increment_tolerance > 0.0 && dnorm <= opt.absolute_increment_tolerance);
            let converged = match opt.convergence {
                ConvergenceCriterion::Both => res_ok && inc_ok,
                ConvergenceCriterion::Residual => res_ok,
                ConvergenceCriterion::Increment => inc_ok,
                ConvergenceCriterion::Either => res_ok || inc_ok,
            };
            if converged {
                finish(&mut it, record);
                self.progress_iteration(step, k, lambda, rnorm);
                return Ok(outcome(k, rel_inc, self.round_off_floor(u), false, true));
            }
            // Round-off: the residual stagnates at (or below) its estimated floor, or the
            // correction is at the rounding level of the coordinates themselves. Neither
            // can improve with more iterations; the tolerances are not met. (The floor is
            // needed only when the residual did not halve, or at the last iteration.)
            let floor = if (k > 0 && wr > 0.5 * wr_prev) || k == opt.max_iterations {
                self.round_off_floor(u)
            } else {
                f64::NAN
            };
            let stagnant = wr <= floor && wr > 0.5 * wr_prev;
            let at_rounding = dnorm_w <= 64.0 * f64::EPSILON * wnorm_inv(u, w);
            if (k > 0 && (stagnant || at_rounding)) || (k == opt.max_iterations && wr <= floor) {
                let floor = if floor.is_nan() {
                    self.round_off_floor(u)
                } else {
                    floor
                };
                let rel_floor = relative(floor, scale);
                finish(&mut it, record);
                self.progress_iteration(step, k, lambda, rnorm);
                if !res_ok && (opt.round_off == RoundOffPolicy::Error || rel_r > ROUND_OFF_ACCEPT_LIMIT) {
                    return Err(StepFailure {
                        kind: SolveErrorKind::RoundOffFloor {
                            relative_residual: rel_r,
                            relative_floor: rel_floor,
                            tolerance: opt.residual_tolerance,
                            load_factor: lambda,
                        },
                        // A smaller load step lowers the load scale: cutting cannot help.
                        fatal: true,
                        unknowns: Vec::new(),
                    });
                }
                return Ok(outcome(k, rel_inc, floor, true, true));
            }
            wr_prev = wr;
            if k == opt.max_iterations {
                finish(&mut it, record);
                return Err(fail(SolveErrorKind::MaxIterations {
                    iterations: k,
                    residual_norm: rnorm,
                }));
            }

            // Update, with line search.
            if opt.line_search.enabled {
                let t_ls = Instant::now();
                let alpha = self.line_search(u, lambda, rnorm);
                it.seconds.line_search = t_ls.elapsed().as_secs_f64();
                match alpha {
                    Some(a) => {
                        it.line_search_factor = a;
                        for (ui, d) in u.iter_mut().zip(&self.ws.du) {
                            *ui += a * d;
                        }
                    }
                    None => {
                        finish(&mut it, record);
                        return Err(fail(SolveErrorKind::Element(format!(
                            "every line-search trial state failed to evaluate at iteration {k} \
                             of the step to λ = {lambda}"
                        ))));
                    }
                }
            } else {
                it.line_search_factor = 1.0;
                for (ui, d) in u.iter_mut().zip(&self.ws.du) {
                    *ui += d;
                }
            }
            finish(&mut it, record);
            self.progress_iteration(step, k, lambda, rnorm);
        }
        // The loop always returns (k == max_iterations is handled inside).
        Err(fail(SolveErrorKind::MaxIterations {
            iterations: opt.max_iterations,
            residual_norm: f64::NAN,
        }))
    }

    fn progress_iteration(&mut self, step: usize, k: usize, lambda: f64, rnorm: f64) {
        let p = Progress {
            event: ProgressEvent::Iteration,
            step,
            iteration: k,
            target_load_factor: lambda,
            converged_load_factor: self.converged_lambda,
            residual_norm: rnorm,
        };
        self.notify(p);
    }
    /// Backtracking line search along `ws.du` from `u`. Returns the accepted `α`, or
    /// `None` if no trial state could be evaluated.
    fn line_search(&mut self, u: &[f64], lambda: f64, r_norm0: f64) -> Option<f64> {
        let ls = &self.options.line_search;
        let c = ls.armijo;
        let s0 = dot(&self.ws.du, &self.ws.r);
        let use_energy = ls.method == LineSearchMethod::Energy && s0 < 0.0;
        let mut alpha = 1.0;
        let mut best: Option<(f64, f64)> = None; // (merit, α)
        for _ in 0..=ls.max_halvings {
            for ((t, ui), d) in self.ws.trial.iter_mut().zip(u).zip(&self.ws.du) {
                *t = ui + alpha * d;
            }
            let ok = self
                .system
                .residual(&self.ws.trial, lambda, &mut self.ws.r_trial)
                .is_ok();
            if ok {
                let rn = norm(&self.ws.r_trial);
                if rn.is_finite() {
                    let (merit, accept) = if use_energy {
                        let s = dot(&self.ws.du, &self.ws.r_trial);
                        let change = 0.5 * alpha * (s0 + s);
                        (change, change <= c * alpha * s0)
                    } else {
                        (rn, rn <= (1.0 - c * alpha) * r_norm0)
                    };
                    if accept {
                        return Some(alpha);
                    }
                    let better = match best {
                        None => true,
                        Some((m, _)) => merit < m,
                    };
                    if better {
                        best = Some((merit, alpha));
                    }
                }
            }
            alpha *= 0.5;
        }
        best.map(|(_, a)| a)
    }
}

/// What a solve may be given besides the system and options: a progress observer and a
/// cancellation flag.
#[derive(Default)]
pub struct SolveControl<'a, 'o> {
    /// Called after every iteration, converged step and cut.
    pub observer: Option<&'a mut (dyn FnMut(&Progress) + 'o)>,
    /// When it becomes `true` (e.g. from a SIGINT handler) the solve stops at the next
    /// iteration and returns [`SolveErrorKind::Interrupted`] with the last converged state.
    pub cancel: Option<&'a AtomicBool>,
}

/// Solves `r(u, 1) = 0` by Newton–Raphson with exact tangents from the reference state,
/// with line search and adaptive load stepping. See the [crate docs](crate).
///
/// `observer`, if given, is called after every iteration, converged step and cut.
// The error deliberately carries the partial report and the last converged state; it is
// returned once per solve, so its size does not matter.
#[allow(clippy::result_large_err)]
pub fn solve_static(
    system: &dyn StaticSystem,
    options: &NewtonOptions,
    observer: Option<&mut dyn FnMut(&Progress)>,
) -> Result<StaticSolution, SolveError> {
    solve_static_controlled(
        system,
        options,
        SolveControl {
            observer,
            cancel: None,
        },
    )
}

/// [`solve_static`] with a [`SolveControl`] (observer and cancellation flag).
#[allow(clippy::result_large_err)]
pub fn solve_static_controlled(
    system: &dyn StaticSystem,
    options: &NewtonOptions,
    control: SolveControl<'_, '_>,
) -> Result<StaticSolution, SolveError> {
    let u0 = system.initial_unknowns();
    let early = |kind: SolveErrorKind, u: Vec<f64>| SolveError {
        kind,
        last_converged_load_factor: 0.0,
        last_converged_unknowns: u,
        report: SolveReport::default(),
        unknowns: Vec::new(),
    };
    if let Err(m) = options.validate() {
        return Err(early(SolveErrorKind::InvalidInput(m), u0));
    }
    let linear = crate::linear::options_for(system, &options.linear);
    let mut solver = match SparseSymmetricSolver::new(system.pattern(), linear) {
        Ok(s) => s,
        Err(e) => return Err(early(linear_kind(e), u0)),
    };
    solve_static_with_solver_controlled(system, options, &mut solver, control)
}

/// [`solve_static`] with a caller-owned linear solver (built for `system.pattern()`), so
/// that several solves of the same model share one symbolic analysis. The report's
/// linear statistics are the solver's cumulative counters.
#[allow(clippy::result_large_err)]
pub fn solve_static_with_solver(
    system: &dyn StaticSystem,
    options: &NewtonOptions,
    solver: &mut SparseSymmetricSolver,
    observer: Option<&mut dyn FnMut(&Progress)>,
) -> Result<StaticSolution, SolveError> {
    solve_static_with_solver_controlled(
        system,
        options,
        solver,
        SolveControl {
            observer,
            cancel: None,
        },
    )
}

/// Accumulates what the converged steps reached, for the [`ConvergenceSummary`] and the
/// round-off warning.
#[derive(Default)]
struct RoundOffTally {
    steps: usize,
    /// Worst limited step with the residual test unmet: (relative residual, floor, λ).
    residual: Option<(f64, f64, f64)>,
    /// Worst limited step with only the increment test unmet: (relative increment, λ).
    increment: Option<(f64, f64)>,
}

/// [`solve_static_with_solver`] with a [`SolveControl`].
#[allow(clippy::result_large_err)]
pub fn solve_static_with_solver_controlled(
    system: &dyn StaticSystem,
    options: &NewtonOptions,
    solver: &mut SparseSymmetricSolver,
    control: SolveControl<'_, '_>,
) -> Result<StaticSolution, SolveError> {
    let t_total = Instant::now();
    let n = system.n_unknowns();
    let mut u = system.initial_unknowns();
    let mut report = SolveReport::default();
    let err = |kind: SolveErrorKind, lambda: f64, u: Vec<f64>, report: SolveReport| SolveError {
        kind,
        last_converged_load_factor: lambda,
        last_converged_unknowns: u,
        report,
        unknowns: Vec::new(),
    };
    if let Err(m) = options.validate() {
        return Err(err(SolveErrorKind::InvalidInput(m), 0.0, u, report));
    }
    if u.len() != n || system.pattern().n != n || solver.n() != n {
        let m = format!(
            "n_unknowns = {n}, initial_unknowns has {}, pattern has {}, linear solver has {}",
            u.len(),
            system.pattern().n,
            solver.n()
        );
        return Err(err(SolveErrorKind::InvalidInput(m), 0.0, u, report));
    }
    if n == 0 {
        return Err(err(
            SolveErrorKind::InvalidInput("nothing to solve: the system has no unknowns".into()),
            0.0,
            u,
            report,
        ));
    }
    if let Some(i) = u.iter().position(|v| !v.is_finite()) {
        let m = format!("initial unknown {i} is not finite");
        return Err(err(SolveErrorKind::InvalidInput(m), 0.0, u, report));
    }
    // The load vectors at the reference: r(u_ref, λ) = Q_int(u_ref) − λ F_ext − F_dead.
    let mut f0 = vec![0.0; n];
    let mut f_ext = vec![0.0; n];
    if let Err(e) = system
        .residual(&u, 0.0, &mut f0)
        .and_then(|_| system.residual(&u, 1.0, &mut f_ext))
    {
        return Err(err(SolveErrorKind::Element(e.message), 0.0, u, report));
    }
    for (f, r0) in f_ext.iter_mut().zip(&f0) {
        *f = r0 - *f;
    }
    if let Some(i) = f0.iter().chain(&f_ext).position(|v| !v.is_finite()) {
        let m = format!(
            "the residual at the reference state is not finite (entry {})",
            i % n
        );
        return Err(err(SolveErrorKind::NonFinite(m), 0.0, u, report));
    }
    let pattern = system.pattern();
    let diag_pos: Vec<usize> = (0..n).map(|i| pattern.find(i, i).unwrap_or(usize::MAX)).collect();
    if diag_pos.contains(&usize::MAX) {
        let m = "the tangent's pattern lacks a diagonal entry".to_string();
        return Err(err(SolveErrorKind::InvalidInput(m), 0.0, u, report));
    }
    let nnz = pattern.nnz();
    let mut ctx = Ctx {
        system,
        options,
        solver,
        observer: control.observer,
        cancel: control.cancel,
        ws: Workspace {
            r: vec![0.0; n],
            k: vec![0.0; nnz],
            du: vec![0.0; n],
            neg_r: vec![0.0; n],
            trial: vec![0.0; n],
            r_trial: vec![0.0; n],
        },
        converged_lambda: 0.0,
        u_ref: u.clone(),
        scales: Scales {
            w: Vec::new(),
            diag_pos,
            f_ext,
            f0,
            f_ext_w: 0.0,
            f0_w: 0.0,
        },
        first_factorization: true,
        start_factorized: false,
        start_near_factorized: false,
        reused_factorizations: 0,
        lu_fallback_unknowns: Vec::new(),
        reference_collapsed: Vec::new(),
    };
    let st = &options.stepping;
    let mut lambda = 0.0_f64;
    let mut dl = (1.0 / st.initial_steps as f64).min(st.max_step);
    let mut attempt = 0usize;
    let mut trial_u = u.clone();
    let mut tally = RoundOffTally::default();
    let mut last: Option<StepOutcome> = None;
    let finalize =
        |report: &mut SolveReport, ctx: &mut Ctx, last: Option<StepOutcome>, tally: &RoundOffTally| {
            report.seconds.total = t_total.elapsed().as_secs_f64();
            report.linear = ctx.solver.stats().clone();
            report.reused_factorizations = ctx.reused_factorizations;
            let o = options;
            let mut c = ConvergenceSummary {
                criterion: o.convergence,
                residual_tolerance: o.residual_tolerance,
                increment_tolerance: o.increment_tolerance,
                absolute_residual_tolerance: o.absolute_residual_tolerance,
                absolute_increment_tolerance: o.absolute_increment_tolerance,
                residual_norm: f64::NAN,
                relative_residual: f64::NAN,
                relative_increment: f64::NAN,
                load_scale: f64::NAN,
                relative_round_off_floor: f64::NAN,
                tolerance_met: false,
                round_off_limited_steps: tally.steps,
            };
            if let Some(l) = last {
                c.residual_norm = l.residual_norm;
                c.relative_residual = l.relative_residual;
                c.relative_increment = l.relative_increment;
                c.load_scale = l.load_scale;
                c.relative_round_off_floor = l.relative_floor;
                c.tolerance_met = tally.steps == 0;
            }
            report.convergence = c;
            if let Some((rel, floor, lam)) = tally.residual {
                report.warnings.push(SolveWarning {
                    kind: WarningKind::RoundOffFloor,
                    message: format!(
                        "residual tolerance not met in {} load step(s): {}",
                        tally.steps,
                        round_off_message(rel, floor, o.residual_tolerance, lam)
                    ),
                    unknowns: Vec::new(),
                });
            } else if let Some((inc, lam)) = tally.increment {
                report.warnings.push(SolveWarning {
                    kind: WarningKind::RoundOffFloor,
                    message: format!(
                        "increment tolerance not met in {} load step(s): the Newton correction reached \
                     the rounding level of the coordinates at a relative increment of {inc:.1e} \
                     (load factor {lam}), above the requested increment_tolerance = {:.1e} (the \
                     residual tolerance was met); the displacements are tiny compared with the \
                     coordinates: move the model closer to the origin, or set \
                     increment_tolerance ≥ {:.0e}",
                        tally.steps,
                        o.increment_tolerance,
                        suggest_tolerance(inc)
                    ),
                    unknowns: Vec::new(),
                });
            }
            if !ctx.reference_collapsed.is_empty() {
                let m = ctx.reference_collapsed.len();
                report.warnings.push(SolveWarning {
                    kind: WarningKind::SingularReference,
                    message: format!(
                        "the tangent at the reference (unloaded) state is singular: {} pivot(s) of its \
                     LDLᵀ factorization collapsed — the model has a mechanism (a zero-energy mode of \
                     the elements, e.g. from reduced integration) or an unconstrained rigid-body \
                     mode; the result holds only if the load does not excite it",
                        if m >= crate::linear::MAX_COLLAPSED_REPORTED {
                            format!("at least {m}")
                        } else {
                            m.to_string()
                        }
                    ),
                    unknowns: ctx.reference_collapsed.clone(),
                });
            }
            if report.linear.lu_fallbacks > 0 && o.linear.method == LinearMethod::Auto {
                report.warnings.push(SolveWarning {
                    kind: WarningKind::LuFallback,
                    message: format!(
                        "the LDLᵀ factorization had a collapsed pivot or an inaccurate solution {} \
                     time(s) and sparse LU was used instead: the tangent was singular or nearly so \
                     (a mechanism, a missing support, or a bifurcation or limit point); check the \
                     supports and the equilibrium's stability",
                        report.linear.lu_fallbacks
                    ),
                    unknowns: ctx.lu_fallback_unknowns.clone(),
                });
            }
        };
    loop {
        if attempt >= st.max_steps {
            finalize(&mut report, &mut ctx, last, &tally);
            let kind = SolveErrorKind::MaxSteps { steps: attempt };
            return Err(err(kind, lambda, u, report));
        }
        let remaining = 1.0 - lambda;
        let step_dl = dl.min(remaining);
        // Snap to the full load when the rest would be negligible.
        let target = if remaining - step_dl <= 1e-12 {
            1.0
        } else {
            lambda + step_dl
        };
        trial_u.copy_from_slice(&u);
        let mut record = StepRecord {
            step: attempt,
            start_load_factor: lambda,
            load_factor: target,
            converged: false,
            iterations: 0,
            failure: None,
            negative_pivots: None,
            round_off_limited: false,
            seconds: Timings::default(),
            records: Vec::new(),
        };
        let t_step = Instant::now();
        let outcome = ctx.newton_step(attempt, target, &mut trial_u, &mut record);
        record.seconds.total = t_step.elapsed().as_secs_f64();
        let applied = record
            .records
            .iter()
            .filter(|r| r.line_search_factor > 0.0)
            .count();
        record.iterations = applied;
        report.total_iterations += applied;
        report.seconds.element += record.seconds.element;
        report.seconds.scatter += record.seconds.scatter;
        report.seconds.linear += record.seconds.linear;
        report.seconds.line_search += record.seconds.line_search;
        match outcome {
            Ok(out) => {
                record.converged = true;
                record.round_off_limited = out.round_off_limited;
                if out.round_off_limited {
                    tally.steps += 1;
                    if !out.residual_met {
                        if tally.residual.is_none_or(|(r, _, _)| out.relative_residual > r) {
                            tally.residual = Some((out.relative_residual, out.relative_floor, target));
                        }
                    } else if tally.increment.is_none_or(|(i, _)| out.relative_increment > i) {
                        tally.increment = Some((out.relative_increment, target));
                    }
                }
                report.steps.push(record);
                report.converged_steps += 1;
                lambda = target;
                u.copy_from_slice(&trial_u);
                // The last factorization (if the step ended with one) is the tangent's at the
                // returned state.
                ctx.start_factorized = out.factorized && !system.tangent_depends_on_load_factor();
                ctx.start_near_factorized = out.held_check && !system.tangent_depends_on_load_factor();
                ctx.converged_lambda = lambda;
                last = Some(out);
                ctx.notify(Progress {
                    event: ProgressEvent::StepConverged,
                    step: attempt,
                    iteration: out.iterations,
                    target_load_factor: target,
                    converged_load_factor: lambda,
                    residual_norm: out.residual_norm,
                });
                attempt += 1;
                if lambda >= 1.0 {
                    let mut negative = report.steps.last().and_then(|s| s.negative_pivots);
                    if !out.factorized && !out.held_check {
                        // The residual test ended the step before a factorization at the
                        // returned state: factorize once for its stability.
                        negative = ctx
                            .solver
                            .factorize(&ctx.ws.k)
                            .ok()
                            .and(ctx.solver.negative_pivots());
                    }
                    finalize(&mut report, &mut ctx, last, &tally);
                    if let Some(m) = negative.filter(|m| *m > 0) {
                        report.warnings.push(SolveWarning {
                            kind: WarningKind::UnstableEquilibrium,
                            message: format!(
                                "the converged equilibrium is unstable: the tangent has {m} negative \
                                 eigenvalue(s) (negative pivots of its LDLᵀ factorization) — the state \
                                 is past a bifurcation or limit point (e.g. buckling) and a real \
                                 structure would leave it; check the load, or add an imperfection to \
                                 follow the stable branch"
                            ),
                            unknowns: Vec::new(),
                        });
                    }
                    return Ok(StaticSolution {
                        unknowns: u,
                        load_factor: 1.0,
                        residual_norm: out.residual_norm,
                        report,
                    });
                }
                if st.adaptive {
                    let factor = if out.iterations <= st.fast_iterations {
                        st.growth_factor
                    } else {
                        (st.target_iterations as f64 / out.iterations as f64)
                            .sqrt()
                            .clamp(st.cut_factor, st.growth_factor)
                    };
                    dl = (dl * factor).clamp(st.min_step, st.max_step);
                }
            }
            Err(failure) => {
                record.failure = Some(failure.kind.to_string());
                let last_r = record.records.last().map(|r| r.residual_norm).unwrap_or(f64::NAN);
                report.steps.push(record);
                attempt += 1;
                if failure.fatal || !st.adaptive {
                    finalize(&mut report, &mut ctx, last, &tally);
                    let mut e = err(failure.kind, lambda, u, report);
                    e.unknowns = failure.unknowns;
                    return Err(e);
                }
                let next = step_dl * st.cut_factor;
                if next < st.min_step {
                    finalize(&mut report, &mut ctx, last, &tally);
                    let kind = SolveErrorKind::StepBelowMinimum {
                        step: next,
                        cause: Box::new(failure.kind),
                    };
                    let mut e = err(kind, lambda, u, report);
                    e.unknowns = failure.unknowns;
                    return Err(e);
                }
                dl = next;
                report.cutbacks += 1;
                ctx.notify(Progress {
                    event: ProgressEvent::StepCut,
                    step: attempt - 1,
                    iteration: 0,
                    target_load_factor: target,
                    converged_load_factor: lambda,
                    residual_norm: last_r,
                });
            }
        }
    }
}
