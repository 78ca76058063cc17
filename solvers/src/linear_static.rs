//! Linear static analysis: the small-displacement response about the reference state.
//!
//! The linear solution is the first Newton iterate of [`solve_static`](crate::solve_static)
//! taken with the whole load in one step and no line search (thesis eq. 6.22 with `q⁰` the
//! reference configuration):
//!
//! ```text
//! K(u_ref) Δu = −r(u_ref, 1),     u = u_ref + Δu,
//! ```
//!
//! one assembly, one factorization and one solve. It is exact when the problem is linear
//! and the tangent (linearized) response otherwise, the limit of the nonlinear solution as
//! the load goes to zero. The nonlinear residual at `u` is evaluated and reported, so the
//! caller sees how far the linear answer is from nonlinear equilibrium; it is information,
//! not a convergence claim: the only tolerance a linear analysis promises is the accuracy
//! of its linear solve (the solver's backward-error check,
//! [`LinearSolverOptions::backward_error_tolerance`]).

use std::time::Instant;

use ancf_core::system::StaticSystem;
use serde::{Deserialize, Serialize};

use crate::linear::{LinearSolverError, LinearSolverOptions, LinearSolverStats, SparseSymmetricSolver};
use crate::newton::{SolveWarning, Timings, WarningKind};

/// What a linear analysis computed, besides the unknowns.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LinearStaticReport {
    /// `‖r(u_ref, 1)‖₂`: the out-of-balance load at the reference that the solve removes.
    pub load_norm: f64,
    /// `‖K Δu + r(u_ref, 1)‖₂ / ‖r(u_ref, 1)‖₂`: the accuracy of the linear solve.
    pub linear_residual: f64,
    /// `‖r(u, 1)‖₂` at the linear solution: how far it is from nonlinear equilibrium
    /// (information only).
    pub nonlinear_residual_norm: f64,
    /// `‖r(u, 1)‖₂ / ‖r(u_ref, 1)‖₂`.
    pub relative_nonlinear_residual: f64,
    /// Negative pivots of the reference tangent's `LDLᵀ` (its negative eigenvalues);
    /// `None` if `LU` was used.
    pub negative_pivots: Option<usize>,
    /// Time split (one assembly, one factorization and solve, one residual).
    pub seconds: Timings,
    /// Linear solver counters.
    pub linear: LinearSolverStats,
    /// What the user must know: an indefinite reference tangent, an `LU` fallback.
    pub warnings: Vec<SolveWarning>,
}

/// The linear solution.
#[derive(Clone, Debug, PartialEq)]
pub struct LinearStaticSolution {
    /// `u_ref + Δu`.
    pub unknowns: Vec<f64>,
    /// Norms, pivots, timings and warnings.
    pub report: LinearStaticReport,
}

/// Why a linear analysis produced no solution.
#[derive(Clone, Debug, PartialEq)]
pub enum LinearStaticError {
    /// The system has no unknowns, or inconsistent dimensions.
    InvalidInput(String),
    /// An element could not be evaluated at the reference, or a value is not finite.
    Element(String),
    /// The reference tangent could not be factorized or the solve was inaccurate (the
    /// message names the unknown of a collapsed pivot: a mechanism or missing support).
    Linear(LinearSolverError),
}

impl std::fmt::Display for LinearStaticError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::InvalidInput(m) => write!(f, "invalid input: {m}"),
            Self::Element(m) => write!(f, "element error at the reference state: {m}"),
            Self::Linear(e) => write!(f, "linear analysis: {e}"),
        }
    }
}

impl std::error::Error for LinearStaticError {}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// Solves the linear static problem with a new [`SparseSymmetricSolver`] (see the
/// [module docs](self)).
pub fn solve_linear(
    system: &dyn StaticSystem,
    options: &LinearSolverOptions,
) -> Result<LinearStaticSolution, LinearStaticError> {
    let options = crate::linear::options_for(system, options);
    let mut solver =
        SparseSymmetricSolver::new(system.pattern(), options).map_err(LinearStaticError::Linear)?;
    solve_linear_with_solver(system, &mut solver)
}

/// [`solve_linear`] with a caller-owned solver built for `system.pattern()`.
pub fn solve_linear_with_solver(
    system: &dyn StaticSystem,
    solver: &mut SparseSymmetricSolver,
) -> Result<LinearStaticSolution, LinearStaticError> {
    let t_total = Instant::now();
    let n = system.n_unknowns();
    if n == 0 {
        return Err(LinearStaticError::InvalidInput(
            "nothing to solve: the system has no unknowns".into(),
        ));
    }
    if system.pattern().n != n || solver.n() != n {
        return Err(LinearStaticError::InvalidInput(format!(
            "n_unknowns = {n}, pattern has {}, linear solver has {}",
            system.pattern().n,
            solver.n()
        )));
    }
    let u_ref = system.initial_unknowns();
    let mut r0 = vec![0.0; n];
    let mut k = vec![0.0; system.pattern().nnz()];
    // A non-symmetric tangent comes from configuration-dependent loads (moments at large
    // rotation), whose load stiffness `−λ ∂F/∂u` is a large-rotation effect: the linear
    // tangent is taken at λ = 0 without it, the load at λ = 1 from a second residual.
    let tangent_lambda = if system.tangent_is_symmetric() { 1.0 } else { 0.0 };
    let assembly = system
        .residual_and_tangent(&u_ref, tangent_lambda, &mut r0, &mut k)
        .and_then(|a| {
            if tangent_lambda != 1.0 {
                system.residual(&u_ref, 1.0, &mut r0)?;
            }
            Ok(a)
        })
        .map_err(|e| LinearStaticError::Element(e.message))?;
    if let Some(i) = r0.iter().position(|v| !v.is_finite()) {
        return Err(LinearStaticError::Element(format!(
            "the residual at the reference state is not finite (unknown {i})"
        )));
    }
    let t_linear = Instant::now();
    solver.factorize(&k).map_err(LinearStaticError::Linear)?;
    let negative_pivots = solver.negative_pivots();
    let lu_before = solver.stats().lu_fallbacks;
    let neg_r: Vec<f64> = r0.iter().map(|v| -v).collect();
    let mut du = vec![0.0; n];
    solver.solve(&neg_r, &mut du).map_err(LinearStaticError::Linear)?;
    let linear_seconds = t_linear.elapsed().as_secs_f64();

    // ‖K Δu + r₀‖ with the assembled tangent (both triangles are stored).
    let p = system.pattern();
    let mut kdu_r = r0.clone();
    for (i, out) in kdu_r.iter_mut().enumerate() {
        for q in p.row_ptr[i]..p.row_ptr[i + 1] {
            *out += k[q] * du[p.col_idx[q]];
        }
    }
    let load_norm = norm(&r0);
    let unknowns: Vec<f64> = u_ref.iter().zip(&du).map(|(a, b)| a + b).collect();
    let mut r = vec![0.0; n];
    let nonlinear_residual_norm = match system.residual(&unknowns, 1.0, &mut r) {
        Ok(()) => norm(&r),
        // The linear state may be far outside what the elements accept (a huge load):
        // the linear answer stands, its nonlinear residual is unknown.
        Err(_) => f64::NAN,
    };
    let relative = |x: f64| if load_norm > 0.0 { x / load_norm } else { x };
    let mut warnings = Vec::new();
    if let Some(neg) = negative_pivots.filter(|&m| m > 0) {
        warnings.push(SolveWarning {
            kind: WarningKind::UnstableEquilibrium,
            message: format!(
                "the reference tangent has {neg} negative eigenvalue(s) (negative LDLᵀ pivots): \
                 the reference state is not a stable equilibrium (prestress or a dead load), so \
                 the linear response is not a minimum of the energy"
            ),
            unknowns: Vec::new(),
        });
    }
    if solver.stats().lu_fallbacks > lu_before || solver.uses_lu() {
        warnings.push(SolveWarning {
            kind: WarningKind::LuFallback,
            message: "LDLᵀ of the reference tangent had a collapsed pivot or an inaccurate \
                      solution; sparse LU was used"
                .into(),
            unknowns: solver.collapsed_unknowns().to_vec(),
        });
    }
    let report = LinearStaticReport {
        load_norm,
        linear_residual: relative(norm(&kdu_r)),
        nonlinear_residual_norm,
        relative_nonlinear_residual: relative(nonlinear_residual_norm),
        negative_pivots,
        seconds: Timings {
            total: t_total.elapsed().as_secs_f64(),
            element: assembly.element_seconds,
            scatter: assembly.scatter_seconds,
            linear: linear_seconds,
            line_search: 0.0,
        },
        linear: solver.stats().clone(),
        warnings,
    };
    Ok(LinearStaticSolution { unknowns, report })
}
