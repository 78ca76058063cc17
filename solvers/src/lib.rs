//! `ancf-solvers`: nonlinear static solution of [`ancf_core::system::StaticSystem`]s, and
//! natural frequencies of [`ancf_core::system::InertialSystem`]s ([`eigen`]).
//!
//! # Algorithm
//!
//! [`solve_static`] solves `r(u, λ) = Q_e(u) − λ Q_f = 0` for `λ = 1` by Newton–Raphson
//! with the exact tangent `K_T = ∂r/∂u` (thesis eq. 6.22):
//!
//! ```text
//! q^{n+1} = q^n − K_T⁻¹ (Q_e − Q_f),
//! ```
//!
//! i.e. at each iterate the sparse symmetric system `K_T Δu = −r` is solved and
//! `u ← u + α Δu`, where `α ∈ (0, 1]` comes from an optional backtracking line search
//! (Armijo on the residual norm, or on the total potential estimated from residual
//! projections). With exact tangents the convergence is quadratic near the solution;
//! [`convergence_ratios`] returns `r_{k+1} / r_k²` to check it.
//!
//! A step converges when (configurably) the residual test
//! `‖W r‖ ≤ tol_r · (λ ‖W F_ext‖ + ‖W F₀‖)` and the increment test
//! `‖W⁻¹ Δu‖ ≤ tol_u · ‖W⁻¹ (u − u_ref)‖` hold, where `W = diag(|K⁰ᵢᵢ|^{-1/2})` weighs
//! each equation by the reference tangent's diagonal (equations in force and in
//! force × length units become comparable), `F₀` holds dead loads and the forces of
//! prescribed coordinates, and `Δu` is the Newton correction computed at the current
//! iterate (an estimate of its error). Both tests are invariant to the choice of units and
//! to a rigid translation of the model. Round-off is never substituted for the
//! tolerances: a step that stagnates at its round-off floor is reported
//! ([`RoundOffPolicy`], [`SolveReport::warnings`], [`ConvergenceSummary`]).
//!
//! # Load stepping
//!
//! The load is applied in steps `λ₀ = 0 < λ₁ < … < 1` (initially `1 / initial_steps`).
//! Each step starts from the last converged state. When a step fails — divergence,
//! too many iterations, a non-finite residual, or an element error from a degenerate
//! trial state — it is cut (halved by default) and retried from the last converged state;
//! after fast convergence (≤ `fast_iterations`) the next step grows (×1.5 by default,
//! capped to the remaining load), otherwise it is scaled by `√(target_iterations / k)`
//! (within `[cut_factor, growth_factor]`), so steps grow again once they converge easily. Below `min_step` the solve gives up and returns a
//! [`SolveError`] with the last converged load factor and unknowns. A singular tangent at
//! the converged starting state of a step cannot be cured by cutting and ends the solve.
//!
//! # Linear analysis
//!
//! [`solve_linear`] is the small-displacement solution about the reference state: the
//! first Newton iterate with the whole load and no line search, one factorization
//! ([`linear_static`]).
//!
//! # Linear solves
//!
//! [`linear::SparseSymmetricSolver`] performs the fill-reducing symbolic analysis of the
//! tangent's [`SparsityPattern`](ancf_core::system::SparsityPattern) **once** (nested
//! dissection on the node graph for large models, AMD for small ones, [`ordering`], and
//! faer's `factorize_symbolic_cholesky`)
//! and reuses it for every numeric `LDLᵀ` factorization, i.e. every Newton iteration of
//! every load step; the supernodal factorization runs independent subtrees of the
//! elimination tree in parallel ([`supernodal`]), with results bit-identical at any
//! thread count. Indefinite tangents
//! (near limit points, compressive prestress) are factorized as long as no pivot
//! collapses; a collapsed pivot switches to sparse `LU` with partial pivoting (its
//! symbolic analysis also computed once). Singular tangents are reported as errors naming
//! the unknown, never as NaN. [`LinearSolverStats`] counts symbolic analyses and numeric
//! factorizations.
//!
//! Near convergence Newton solves a correction with the previous iteration's factorization
//! ([`FactorizationReuseOptions`]): the new tangent's system by iterative refinement
//! preconditioned with the held factorization, to a stated relative error, so the
//! correction is still the exact tangent's ([`linear::SparseSymmetricSolver::solve_new_tangent`]).
//!
//! # Arc-length continuation
//!
//! [`solve_arc_length`] traces the equilibrium path `r(u, λ) = 0` past limit points with
//! `λ` as an unknown and a spherical/cylindrical arc-length constraint, Newton's method on
//! the bordered system (one `LDLᵀ` of the exact tangent, two solves per iteration) and
//! adaptive arc length; see [`arclength`].

#![warn(missing_docs)]

pub mod arclength;
pub mod dynamics;
pub mod eigen;
pub mod energy_momentum;
pub mod factor_timing;
pub mod lagrangian;
pub mod linear;
pub mod linear_static;
pub mod matrix_market;
pub mod newton;
pub mod ordering;
pub mod path;
pub mod supernodal;

pub use arclength::{
    solve_arc_length, ArcLengthError, ArcLengthOptions, EquilibriumPath, LimitPoint, PathPoint, StopReason,
};
pub use eigen::{solve_eigen, EigenError, EigenMethod, EigenOptions, EigenSolution, Mode};
pub use linear::{
    CorrectionPath, HeldFactorizationTolerance, LinearMethod, LinearSolverError, LinearSolverOptions,
    LinearSolverStats, NumericFactorization, SparseSymmetricSolver, SupernodalMode,
};
pub use linear_static::{
    solve_linear, solve_linear_with_solver, LinearStaticError, LinearStaticReport, LinearStaticSolution,
};
pub use newton::{
    convergence_orders, convergence_ratios, solve_static, solve_static_controlled, solve_static_with_solver,
    solve_static_with_solver_controlled, ConvergedCheck, ConvergenceCriterion, ConvergenceSummary,
    FactorizationReuseOptions, IterationRecord, LineSearchMethod, LineSearchOptions, LoadSteppingOptions,
    NewtonOptions, Progress, ProgressEvent, RoundOffPolicy, SolveControl, SolveError, SolveErrorKind,
    SolveReport, SolveWarning, StaticSolution, StepRecord, Timings, WarningKind, ROUND_OFF_ACCEPT_LIMIT,
};
pub use ordering::FillOrdering;
pub use path::{solve_load_levels, LevelState, LevelsError, LoadSegment};
