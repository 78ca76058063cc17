//! Static Newton–Raphson with exact tangents, line search and adaptive load stepping.
//!
//! See the [crate docs](crate) for the algorithm. The entry point is [`solve_static`].

use std::fmt;
use std::time::Instant;

use ancf_core::system::StaticSystem;
use serde::{Deserialize, Serialize};

use crate::linear::{LinearSolverError, LinearSolverOptions, LinearSolverStats, SparseSymmetricSolver};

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
    /// A step converging in at most this many iterations counts as fast (default 4).
    pub fast_iterations: usize,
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
            cut_factor: 0.5,
            min_step: 1e-6,
            max_step: 1.0,
            max_steps: 1000,
        }
    }
}

/// Options of [`solve_static`]. Deserializable from scene files; unknown fields are
/// rejected and missing fields take their defaults.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NewtonOptions {
    /// Residual test: `‖r‖₂ ≤ max(residual_tolerance · λ · load_norm,
    /// absolute_residual_tolerance)` (default `1e-8`).
    pub residual_tolerance: f64,
    /// Absolute floor of the residual test (default `1e-10`).
    pub absolute_residual_tolerance: f64,
    /// Increment test: `‖Δu‖₂ ≤ increment_tolerance · ‖u − u_ref‖₂ + absolute_increment_tolerance`,
    /// with `Δu` the Newton correction computed at the current iterate and `u − u_ref` the
    /// displacement from the reference configuration (default `1e-8`). A correction at the
    /// rounding level of the coordinates (`‖Δu‖ ≤ 64 ε ‖u‖`) ends the step as converged
    /// whatever the criterion: the residual's floor is set by round-off in the internal
    /// forces, which no tolerance on the load can anticipate. For the same reason a residual
    /// at its round-off floor `ε ‖K‖_max ‖u‖_max √n` ends the step as converged.
    pub increment_tolerance: f64,
    /// Absolute part of the increment test (default 0).
    pub absolute_increment_tolerance: f64,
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
}

impl Default for NewtonOptions {
    fn default() -> Self {
        Self {
            residual_tolerance: 1e-8,
            absolute_residual_tolerance: 1e-10,
            increment_tolerance: 1e-8,
            absolute_increment_tolerance: 0.0,
            convergence: ConvergenceCriterion::Both,
            max_iterations: 25,
            divergence_factor: 1e8,
            line_search: LineSearchOptions::default(),
            stepping: LoadSteppingOptions::default(),
            linear: LinearSolverOptions::default(),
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
    /// Accepted line-search factor `α` (1 without line search; 0 when the correction was
    /// not applied: converged or failed).
    pub line_search_factor: f64,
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
        }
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

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// A failure inside one load step.
struct StepFailure {
    kind: SolveErrorKind,
    /// Retrying with a smaller step cannot help (e.g. singular tangent at the converged
    /// starting state).
    fatal: bool,
}

fn linear_kind(e: LinearSolverError) -> SolveErrorKind {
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

struct StepOutcome {
    iterations: usize,
    residual_norm: f64,
}

struct Ctx<'a, 'o> {
    system: &'a dyn StaticSystem,
    options: &'a NewtonOptions,
    solver: &'a mut SparseSymmetricSolver,
    observer: Option<&'a mut (dyn FnMut(&Progress) + 'o)>,
    ws: Workspace,
    converged_lambda: f64,
    /// The unknowns of the reference configuration: increments are measured against the
    /// displacement `u − u_ref`, not against the absolute coordinates.
    u_ref: Vec<f64>,
}

impl Ctx<'_, '_> {
    fn notify(&mut self, p: Progress) {
        if let Some(obs) = self.observer.as_mut() {
            obs(&p);
        }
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
        let tol_r =
            (opt.residual_tolerance * lambda.abs() * system.load_norm()).max(opt.absolute_residual_tolerance);
        let mut r0 = f64::NAN;
        let fail = |kind: SolveErrorKind| StepFailure { kind, fatal: false };
        for k in 0..=opt.max_iterations {
            let t_iter = Instant::now();
            let mut it = IterationRecord {
                step,
                load_factor: lambda,
                iteration: k,
                residual_norm: f64::NAN,
                increment_norm: 0.0,
                line_search_factor: 0.0,
                seconds: Timings::default(),
            };
            let assembled = system.residual_and_tangent(u, lambda, &mut self.ws.r, &mut self.ws.k);
            let timings = match assembled {
                Ok(t) => t,
                Err(e) => {
                    return Err(fail(SolveErrorKind::Element(e.message)));
                }
            };
            it.seconds.element = timings.element_seconds;
            it.seconds.scatter = timings.scatter_seconds;
            let rnorm = norm(&self.ws.r);
            it.residual_norm = rnorm;
            let finish = |it: &mut IterationRecord, record: &mut StepRecord| {
                it.seconds.total = t_iter.elapsed().as_secs_f64();
                record.seconds.add(&it.seconds);
                record.records.push(it.clone());
            };
            if !rnorm.is_finite() {
                finish(&mut it, record);
                return Err(fail(SolveErrorKind::NonFinite(format!(
                    "residual norm at iteration {k} of the step to λ = {lambda}"
                ))));
            }
            if k == 0 {
                r0 = rnorm;
            }
            // Round-off floor of the residual: forces are computed from absolute
            // coordinates, so ‖r‖ cannot be resolved below about ε ‖K‖ ‖u‖ (a backward-error
            // bound, with ‖K‖ the largest tangent entry and ‖u‖ the largest coordinate).
            let k_max = self.ws.k.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let u_max = u.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let floor = f64::EPSILON * k_max * u_max * (u.len() as f64).sqrt();
            let at_floor = k > 0 && rnorm <= floor;
            let res_ok = rnorm <= tol_r || at_floor;
            if opt.convergence == ConvergenceCriterion::Residual && res_ok {
                finish(&mut it, record);
                self.progress_iteration(step, k, lambda, rnorm);
                return Ok(StepOutcome {
                    iterations: k,
                    residual_norm: rnorm,
                });
            }
            if k > 0 && rnorm > opt.divergence_factor * r0.max(tol_r) {
                finish(&mut it, record);
                return Err(fail(SolveErrorKind::Diverged { residual_norm: rnorm }));
            }

            // Newton correction: K Δu = −r.
            let t_lin = Instant::now();
            for (n, r) in self.ws.neg_r.iter_mut().zip(&self.ws.r) {
                *n = -r;
            }
            let lin = self
                .solver
                .factorize(&self.ws.k)
                .and_then(|_| self.solver.solve(&self.ws.neg_r, &mut self.ws.du));
            it.seconds.linear = t_lin.elapsed().as_secs_f64();
            record.negative_pivots = self.solver.negative_pivots();
            if let Err(e) = lin {
                finish(&mut it, record);
                return Err(StepFailure {
                    kind: linear_kind(e),
                    // The tangent at the starting (converged) state does not depend on
                    // the load step: cutting cannot help.
                    fatal: k == 0,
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
            let displacement = u
                .iter()
                .zip(&self.u_ref)
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
                .sqrt();
            let inc_ok = dnorm <= opt.increment_tolerance * displacement + opt.absolute_increment_tolerance;
            // A correction at the rounding level of the coordinates themselves means the
            // iteration has reached machine precision: the residual cannot fall further
            // (its floor is set by the internal force magnitudes, not by the load).
            let at_round_off = at_floor || (k > 0 && dnorm <= 64.0 * f64::EPSILON * norm(u));
            let converged = at_round_off
                || match opt.convergence {
                    ConvergenceCriterion::Both => res_ok && inc_ok,
                    ConvergenceCriterion::Residual => res_ok,
                    ConvergenceCriterion::Increment => inc_ok,
                    ConvergenceCriterion::Either => res_ok || inc_ok,
                };
            if converged {
                finish(&mut it, record);
                self.progress_iteration(step, k, lambda, rnorm);
                return Ok(StepOutcome {
                    iterations: k,
                    residual_norm: rnorm,
                });
            }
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
    let u0 = system.initial_unknowns();
    let early = |kind: SolveErrorKind, u: Vec<f64>| SolveError {
        kind,
        last_converged_load_factor: 0.0,
        last_converged_unknowns: u,
        report: SolveReport::default(),
    };
    if let Err(m) = options.validate() {
        return Err(early(SolveErrorKind::InvalidInput(m), u0));
    }
    let mut solver = match SparseSymmetricSolver::new(system.pattern(), options.linear.clone()) {
        Ok(s) => s,
        Err(e) => return Err(early(linear_kind(e), u0)),
    };
    solve_static_with_solver(system, options, &mut solver, observer)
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
    let t_total = Instant::now();
    let n = system.n_unknowns();
    let mut u = system.initial_unknowns();
    let mut report = SolveReport::default();
    let err = |kind: SolveErrorKind, lambda: f64, u: Vec<f64>, report: SolveReport| SolveError {
        kind,
        last_converged_load_factor: lambda,
        last_converged_unknowns: u,
        report,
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
    if let Some(i) = u.iter().position(|v| !v.is_finite()) {
        let m = format!("initial unknown {i} is not finite");
        return Err(err(SolveErrorKind::InvalidInput(m), 0.0, u, report));
    }
    let nnz = system.pattern().nnz();
    let mut ctx = Ctx {
        system,
        options,
        solver,
        observer,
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
    };
    let st = &options.stepping;
    let mut lambda = 0.0_f64;
    let mut dl = (1.0 / st.initial_steps as f64).min(st.max_step);
    let mut attempt = 0usize;
    let mut trial_u = u.clone();
    let finalize = |report: &mut SolveReport, solver: &SparseSymmetricSolver| {
        report.seconds.total = t_total.elapsed().as_secs_f64();
        report.linear = solver.stats().clone();
    };
    loop {
        if attempt >= st.max_steps {
            finalize(&mut report, ctx.solver);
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
                report.steps.push(record);
                report.converged_steps += 1;
                lambda = target;
                u.copy_from_slice(&trial_u);
                ctx.converged_lambda = lambda;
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
                    finalize(&mut report, ctx.solver);
                    return Ok(StaticSolution {
                        unknowns: u,
                        load_factor: 1.0,
                        residual_norm: out.residual_norm,
                        report,
                    });
                }
                if st.adaptive && out.iterations <= st.fast_iterations {
                    dl = (dl * st.growth_factor).min(st.max_step);
                }
            }
            Err(failure) => {
                record.failure = Some(failure.kind.to_string());
                let last_r = record.records.last().map(|r| r.residual_norm).unwrap_or(f64::NAN);
                report.steps.push(record);
                attempt += 1;
                if failure.fatal || !st.adaptive {
                    finalize(&mut report, ctx.solver);
                    return Err(err(failure.kind, lambda, u, report));
                }
                let next = step_dl * st.cut_factor;
                if next < st.min_step {
                    finalize(&mut report, ctx.solver);
                    let kind = SolveErrorKind::StepBelowMinimum {
                        step: next,
                        cause: Box::new(failure.kind),
                    };
                    return Err(err(kind, lambda, u, report));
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
