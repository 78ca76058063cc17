//! Sparse symmetric linear solves with one symbolic analysis and many numeric
//! factorizations.
//!
//! [`SparseSymmetricSolver`] is built once from the tangent's [`SparsityPattern`]. At
//! construction it validates the pattern, computes the fill-reducing ordering
//! ([`FillOrdering`], by default METIS nested dissection on the graph of node blocks for
//! large models and AMD for small ones, [`crate::ordering`]) and runs faer's symbolic Cholesky analysis (elimination tree,
//! supernode partition) — `faer::sparse::linalg::cholesky::factorize_symbolic_cholesky`,
//! giving a [`SymbolicCholesky`]. Every numeric factorization afterwards reuses it and
//! only recomputes the values of `L` and `D` in `K = P L D Lᵀ Pᵀ`: supernodal ones by the
//! tree-parallel factorization of [`crate::supernodal`] (independent subtrees on different
//! threads, bit-identical at any thread count), simplicial ones (small matrices) by
//! `SymbolicCholesky::factorize_numeric_ldlt`.
//!
//! The `LDLᵀ` factorization has no numerical pivoting, which handles the indefinite
//! tangents met near limit points or under large compressive stress as long as no pivot
//! collapses. Every pivot is compared with the diagonal entry it came from: a pivot with
//! `|dₖ| ≤ pivot_tolerance · |aₖₖ|` means the Schur complement lost (almost) all of that
//! unknown's stiffness — a singular or nearly singular tangent, or an unlucky pivot of an
//! indefinite but regular matrix. The solver then falls back to a sparse `LU`
//! factorization with partial pivoting (faer's supernodal `faer::sparse::linalg::lu`,
//! analysed lazily once and reused for every later `LU` factorization). If `LU` also
//! produces a non-finite solution, or a solution whose size proves the tangent
//! numerically singular (a lower bound of its condition number above
//! `max_condition_estimate`), the solver reports [`LinearSolverError::SingularTangent`].
//!
//! Every solution is checked: finite, and a small normwise backward error
//! `‖b − K x‖∞ / (‖K‖∞ ‖x‖∞ + ‖b‖∞)` (with up to `max_refinement_steps` steps of
//! iterative refinement).
//!
//! The number of negative pivots of an accepted `LDLᵀ` factorization equals the number of
//! negative eigenvalues of `K` (Sylvester's law of inertia); it is exposed by
//! [`SparseSymmetricSolver::negative_pivots`] to detect loss of stability.

use std::cmp::Ordering;
use std::fmt;
use std::time::Instant;

mod held_factorization;
pub use held_factorization::{CorrectionPath, HeldFactorizationTolerance};

use crate::ordering::{fill_reducing_permutation, FillOrdering};
use crate::supernodal::{self, PermutedMatrix, SupernodalTree};
use ancf_core::system::{SparsityPattern, StaticSystem};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::ldlt::factor::LdltRegularization;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, supernodal::SupernodalLdltRef, CholeskySymbolicParams, LdltRef,
    SymbolicCholesky, SymbolicCholeskyRaw, SymmetricOrdering,
};
use faer::sparse::linalg::lu::{factorize_symbolic_lu, LuRef, LuSymbolicParams, NumericLu, SymbolicLu};
use faer::sparse::linalg::{LuError, SupernodalThreshold};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Which factorization the solver uses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LinearMethod {
    /// `LDLᵀ` without pivoting; `LU` with partial pivoting when a pivot collapses or the
    /// solution is inaccurate (default).
    #[default]
    Auto,
    /// `LDLᵀ` only: a collapsed pivot is reported as a singular tangent.
    Ldlt,
    /// Sparse `LU` with partial pivoting only.
    Lu,
}

/// Choice between faer's simplicial and supernodal `LDLᵀ` variants.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SupernodalMode {
    /// faer decides from the flop count per factor entry (default).
    #[default]
    Auto,
    /// Always the supernodal (blocked, dense-kernel) variant.
    Always,
    /// Always the simplicial variant.
    Never,
}

/// Which implementation computes the numeric supernodal `LDLᵀ` factorization.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NumericFactorization {
    /// Independent subtrees of the supernodal elimination tree in parallel
    /// ([`crate::supernodal`]; default).
    #[default]
    TreeParallel,
    /// faer's sequential supernodal loop (parallel only inside dense kernels).
    Faer,
}

/// Options of [`SparseSymmetricSolver`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LinearSolverOptions {
    /// Factorization to use.
    pub method: LinearMethod,
    /// Simplicial or supernodal `LDLᵀ`.
    pub supernodal: SupernodalMode,
    /// The fill-reducing ordering of `LDLᵀ` ([`crate::ordering`]).
    pub ordering: FillOrdering,
    /// The implementation of the supernodal numeric factorization.
    pub numeric: NumericFactorization,
    /// A pivot `dₖ` of `LDLᵀ` with `|dₖ| ≤ pivot_tolerance · |aₖₖ|` counts as collapsed.
    pub pivot_tolerance: f64,
    /// Largest accepted normwise backward error `‖b − K x‖∞ / (‖K‖∞ ‖x‖∞ + ‖b‖∞)`.
    pub backward_error_tolerance: f64,
    /// Iterative refinement steps tried when the backward error exceeds
    /// `refinement_threshold`.
    pub max_refinement_steps: usize,
    /// Backward error above which iterative refinement is tried.
    pub refinement_threshold: f64,
    /// A lower bound of the (diagonally scaled) condition number,
    /// `‖S K S‖∞ ‖S⁻¹ x‖∞ / ‖S b‖∞` with `S = diag(|aᵢᵢ|^{-1/2})`, above which the tangent
    /// is reported singular.
    pub max_condition_estimate: f64,
}

impl Default for LinearSolverOptions {
    fn default() -> Self {
        Self {
            method: LinearMethod::Auto,
            supernodal: SupernodalMode::Auto,
            ordering: FillOrdering::default(),
            numeric: NumericFactorization::default(),
            pivot_tolerance: 1e-12,
            backward_error_tolerance: 1e-10,
            max_refinement_steps: 2,
            refinement_threshold: 1e-14,
            max_condition_estimate: 1e14,
        }
    }
}

/// Counters and timings of a [`SparseSymmetricSolver`].
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct LinearSolverStats {
    /// Symbolic `LDLᵀ` analyses (ordering + elimination tree): 1 per solver.
    pub symbolic_analyses: usize,
    /// Symbolic `LU` analyses: 0, or 1 once the `LU` fallback was first needed.
    pub lu_symbolic_analyses: usize,
    /// Numeric factorizations of either kind, all reusing the symbolic analyses.
    pub numeric_factorizations: usize,
    /// Numeric `LDLᵀ` factorizations.
    pub ldlt_factorizations: usize,
    /// Numeric `LU` factorizations.
    pub lu_factorizations: usize,
    /// Calls of [`SparseSymmetricSolver::factorize`] that ended with `LU` after `LDLᵀ`
    /// had a collapsed pivot or was inaccurate.
    pub lu_fallbacks: usize,
    /// Solves (right-hand sides).
    pub solves: usize,
    /// Iterative refinement steps over all solves.
    pub refinement_steps: usize,
    /// Solves of a new tangent with the held factorization of an earlier one
    /// ([`SparseSymmetricSolver::solve_new_tangent`]) that met their tolerance: each saved
    /// one numeric factorization.
    pub held_factorization_solves: usize,
    /// Preconditioned corrections of those solves.
    pub held_factorization_corrections: usize,
    /// Tries with the held factorization that did not contract fast enough and ended with
    /// a factorization of the new tangent.
    pub held_factorization_declined: usize,
    /// Corrections `P⁻¹ b` with the held factorization alone, without refinement
    /// ([`SparseSymmetricSolver::held_correction`]: the convergence checks of
    /// [`crate::newton::NewtonOptions::converged_check`]).
    pub held_checks: usize,
    /// Seconds in symbolic analyses.
    pub symbolic_seconds: f64,
    /// Seconds in numeric factorizations (including pivot checks).
    pub factorization_seconds: f64,
    /// Seconds in triangular solves, refinement and checks.
    pub solve_seconds: f64,
}

/// The structure of an `LDLᵀ` factor ([`SparseSymmetricSolver::factor_statistics`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FactorStatistics {
    /// Entries of `L` strictly below the diagonal.
    pub factor_nonzeros: f64,
    /// Floating-point operations of one numeric factorization.
    pub flops: f64,
    /// Supernodes (columns of the simplicial variant).
    pub supernodes: usize,
    /// Columns of the widest supernode.
    pub largest_supernode: usize,
    /// Flops on the longest path of dependent work in the supernodal elimination tree (the
    /// work no schedule can overlap; `flops / critical_path_flops` bounds the speedup of
    /// the tree-parallel factorization). Equal to `flops` without the tree.
    pub critical_path_flops: f64,
}

/// An error of the sparse linear solver.
#[derive(Clone, Debug, PartialEq)]
pub enum LinearSolverError {
    /// The sparsity pattern is malformed (not square CSR, unsorted, missing diagonal,
    /// not structurally symmetric).
    InvalidPattern(String),
    /// A vector has the wrong length.
    DimensionMismatch {
        /// What was passed.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Actual length.
        found: usize,
    },
    /// The matrix has a NaN or infinite entry.
    NonFiniteMatrix {
        /// Row of the entry.
        row: usize,
        /// Column of the entry.
        col: usize,
    },
    /// The tangent is (numerically) singular.
    SingularTangent {
        /// The unknown whose pivot collapsed, when known.
        unknown: Option<usize>,
        /// `|pivot| / |diagonal|` of that unknown, when known.
        pivot_ratio: Option<f64>,
        /// What detected it.
        detail: String,
    },
    /// The solution's backward error stays above the tolerance.
    IllConditioned {
        /// Normwise backward error reached.
        backward_error: f64,
    },
    /// [`SparseSymmetricSolver::solve`] was called before a successful factorization.
    NotFactorized,
    /// faer reported a non-numerical failure (e.g. out of memory).
    Backend(String),
}

impl fmt::Display for LinearSolverError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::InvalidPattern(m) => write!(f, "invalid tangent sparsity pattern: {m}"),
            Self::DimensionMismatch {
                what,
                expected,
                found,
            } => write!(f, "{what} has length {found}, expected {expected}"),
            Self::NonFiniteMatrix { row, col } => write!(
                f,
                "non-finite tangent entry at ({row}, {col}): the model evaluation produced NaN or infinity"
            ),
            Self::SingularTangent {
                unknown,
                pivot_ratio,
                detail,
            } => {
                write!(f, "singular tangent: {detail}")?;
                if let Some(i) = unknown {
                    write!(f, " at unknown {i}")?;
                }
                if let Some(r) = pivot_ratio {
                    write!(f, " (|pivot| / |diagonal| = {r:.3e})")?;
                }
                write!(
                    f,
                    " — the model has an unconstrained rigid-body mode or a mechanism, or is at a \
                     bifurcation/limit point; check supports"
                )
            }
            Self::IllConditioned { backward_error } => write!(
                f,
                "ill-conditioned tangent: the linear solve reached only a backward error of \
                 {backward_error:.3e}"
            ),
            Self::NotFactorized => write!(f, "solve called before a successful factorization"),
            Self::Backend(m) => write!(f, "sparse factorization failed: {m}"),
        }
    }
}

impl std::error::Error for LinearSolverError {}

/// Where the pivot check of an `LDLᵀ` factorization failed.
#[derive(Clone, Copy, Debug, PartialEq)]
struct CollapsedPivot {
    unknown: Option<usize>,
    ratio: Option<f64>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Active {
    None,
    Ldlt,
    Lu,
}

/// The solver options for `system`: [`LinearMethod::Auto`] becomes [`LinearMethod::Lu`] when
/// the system's tangent is not symmetric ([`StaticSystem::tangent_is_symmetric`], e.g. under
/// a follower moment), since `LDLᵀ` reads one triangle only; other choices are kept.
pub fn options_for(system: &dyn StaticSystem, options: &LinearSolverOptions) -> LinearSolverOptions {
    let mut o = options.clone();
    if o.method == LinearMethod::Auto && !system.tangent_is_symmetric() {
        o.method = LinearMethod::Lu;
    }
    o
}

/// The degree of parallelism the factorizations and solves are split for, whatever the
/// number of threads: faer partitions its dense kernels by this degree, and a partition
/// changes the order of the floating-point sums, so a degree following the thread count
/// (faer's default) made results differ in the last bits between 1 and 2 threads (from
/// 32 × 32 thin elements on). With a fixed degree the partition, hence every result, is
/// the same at any thread count; rayon runs the parts on however many threads it has.
pub const FACTORIZATION_PARALLELISM: usize = 8;

/// A sparse symmetric solver for a fixed pattern: one symbolic analysis, any number of
/// numeric factorizations and solves. See the [module docs](self).
pub struct SparseSymmetricSolver {
    n: usize,
    row_ptr: Vec<usize>,
    col_idx: Vec<usize>,
    diag_pos: Vec<usize>,
    options: LinearSolverOptions,
    par: Par,
    ldlt_symbolic: Option<SymbolicCholesky<usize>>,
    /// The tree-parallel numeric factorization's analysis
    /// ([`NumericFactorization::TreeParallel`]).
    ldlt_tree: Option<TreeLdlt>,
    ldlt_values: Vec<f64>,
    /// The pivots of the last `LDLᵀ` factorization (the diagonal of `D`), in elimination
    /// order.
    ldlt_pivots: Vec<f64>,
    ldlt_factor_buffer: Option<MemBuffer>,
    ldlt_solve_buffer: Option<MemBuffer>,
    lu_symbolic: Option<SymbolicLu<usize>>,
    /// The numeric `LU` factors, valid when `active` is [`Active::Lu`].
    lu: NumericLu<usize, f64>,
    /// Scratch of the `LU` factorization and solves.
    lu_buffer: Option<MemBuffer>,
    values: Vec<f64>,
    /// `|K_ii|` of the loaded values, by unknown.
    diag_abs: Vec<f64>,
    scale: Vec<f64>,
    scaled_norm: f64,
    matrix_norm: f64,
    active: Active,
    /// Whether the active factorization is of the loaded values (false after
    /// [`Self::solve_new_tangent`] solved with the factorization of an earlier tangent).
    factor_is_current: bool,
    /// The estimated contraction `q ≈ ρ(I − P⁻¹ K)` of the held factorization `P` for the
    /// loaded matrix `K`: 0 when `P` is `K`'s own, the estimate of the refinement that last
    /// solved `K` with an earlier `P`, `None` when unknown (values loaded since).
    held_contraction: Option<f64>,
    collapsed: Option<CollapsedPivot>,
    negative_pivots: Option<usize>,
    /// Unknowns whose `LDLᵀ` pivot collapsed in the last factorization (at most
    /// [`MAX_COLLAPSED_REPORTED`]), in elimination order.
    collapsed_unknowns: Vec<usize>,
    stats: LinearSolverStats,
}

/// What the tree-parallel factorization ([`crate::supernodal`]) keeps from the analysis.
struct TreeLdlt {
    tree: SupernodalTree,
    /// The elimination order: `forward[k]` is the unknown eliminated `k`-th.
    forward: Vec<usize>,
    inverse: Vec<usize>,
}

/// Rows per rayon task in the row-parallel passes over the matrix (norms, residuals).
const ROWS_PER_TASK: usize = 4096;

/// Entries per rayon task in the entry-parallel passes over the matrix values (check, copy).
const ENTRIES_PER_TASK: usize = 1 << 15;

/// `len` zeros whose memory is committed now, by all threads: a zeroed allocation of
/// tens of megabytes (the factor's values, the tangent's) is otherwise mapped page by page
/// at its first write, which made the first numeric factorization of a 64 × 64 plate
/// 40 ms slower than the others. Paid once per solver, with its symbolic analysis.
fn committed(len: usize) -> Vec<f64> {
    let mut v = vec![0.0; len];
    v.par_chunks_mut(ENTRIES_PER_TASK).for_each(|c| c.fill(0.0));
    v
}

/// How many collapsed pivots [`SparseSymmetricSolver::collapsed_unknowns`] lists at most.
pub const MAX_COLLAPSED_REPORTED: usize = 16;

impl fmt::Debug for SparseSymmetricSolver {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("SparseSymmetricSolver")
            .field("n", &self.n)
            .field("nnz", &self.col_idx.len())
            .field("options", &self.options)
            .field("active", &self.active)
            .field("stats", &self.stats)
            .finish_non_exhaustive()
    }
}

fn validate_pattern(p: &SparsityPattern) -> Result<Vec<usize>, LinearSolverError> {
    let n = p.n;
    let bad = |m: String| Err(LinearSolverError::InvalidPattern(m));
    if p.row_ptr.len() != n + 1 {
        return bad(format!(
            "row_ptr has length {}, expected n + 1 = {}",
            p.row_ptr.len(),
            n + 1
        ));
    }
    if p.row_ptr[0] != 0 || p.row_ptr[n] != p.col_idx.len() {
        return bad("row_ptr must start at 0 and end at nnz".into());
    }
    let mut diag_pos = vec![usize::MAX; n];
    for (i, dp) in diag_pos.iter_mut().enumerate() {
        let (a, b) = (p.row_ptr[i], p.row_ptr[i + 1]);
        if a > b || b > p.col_idx.len() {
            return bad(format!("row_ptr decreasing or out of range at row {i}"));
        }
        let row = &p.col_idx[a..b];
        for (k, &j) in row.iter().enumerate() {
            if j >= n {
                return bad(format!("column index {j} out of range in row {i}"));
            }
            if k > 0 && row[k - 1] >= j {
                return bad(format!("columns of row {i} not strictly increasing"));
            }
            if j == i {
                *dp = a + k;
            }
        }
        if *dp == usize::MAX {
            return bad(format!("row {i} has no diagonal entry"));
        }
    }
    // Rows in parallel (millions of entries on large models); the first asymmetric row
    // is reported, whatever the thread count.
    let asymmetric = (0..n)
        .into_par_iter()
        .with_min_len(ROWS_PER_TASK)
        .find_map_first(|i| {
            p.col_idx[p.row_ptr[i]..p.row_ptr[i + 1]]
                .iter()
                .find(|&&j| {
                    p.col_idx[p.row_ptr[j]..p.row_ptr[j + 1]]
                        .binary_search(&i)
                        .is_err()
                })
                .map(|&j| (i, j))
        });
    if let Some((i, j)) = asymmetric {
        return bad(format!(
            "not structurally symmetric: ({i}, {j}) present, ({j}, {i}) missing"
        ));
    }
    Ok(diag_pos)
}

fn inf_norm(v: &[f64]) -> f64 {
    v.iter().fold(0.0_f64, |m, x| m.max(x.abs()))
}

impl SparseSymmetricSolver {
    /// Validates the pattern and performs the symbolic analysis (fill-reducing ordering),
    /// once. `LU`'s symbolic analysis is done lazily on the first fallback (or here, for
    /// [`LinearMethod::Lu`]).
    pub fn new(pattern: &SparsityPattern, options: LinearSolverOptions) -> Result<Self, LinearSolverError> {
        Self::with_ordering(pattern, options, None)
    }

    /// A solver for a saddle-point matrix `[A Bᵀ; B 0]` whose last `pattern.n − n_leading`
    /// unknowns (Lagrange multipliers, zero diagonal) are eliminated after all the leading
    /// ones: the leading block gets the fill-reducing ordering of the options, the trailing
    /// unknowns follow in their order. `LDLᵀ` without pivoting then meets the
    /// multipliers' pivots only in the Schur complement `−B A⁻¹ Bᵀ`, which is negative
    /// definite when `A` is positive definite and `B` has full row rank; an ordering that
    /// eliminated a multiplier first would meet its zero diagonal.
    pub fn new_saddle(
        pattern: &SparsityPattern,
        options: LinearSolverOptions,
        n_leading: usize,
    ) -> Result<Self, LinearSolverError> {
        validate_pattern(pattern)?;
        if n_leading > pattern.n {
            return Err(LinearSolverError::InvalidPattern(format!(
                "{n_leading} leading unknowns of {}",
                pattern.n
            )));
        }
        // The leading block's pattern.
        let mut row_ptr = vec![0usize];
        let mut col_idx = Vec::new();
        for i in 0..n_leading {
            col_idx.extend(
                pattern.col_idx[pattern.row_ptr[i]..pattern.row_ptr[i + 1]]
                    .iter()
                    .filter(|&&j| j < n_leading),
            );
            row_ptr.push(col_idx.len());
        }
        let leading = SparsityPattern {
            n: n_leading,
            row_ptr,
            col_idx,
        };
        let order =
            fill_reducing_permutation(&leading, options.ordering).map_err(LinearSolverError::Backend)?;
        let mut perm = order.forward;
        let mut perm_inv = order.inverse;
        perm.extend(n_leading..pattern.n);
        perm_inv.extend(n_leading..pattern.n);
        Self::with_ordering(pattern, options, Some((perm, perm_inv)))
    }

    /// [`SparseSymmetricSolver::new`] with the `LDLᵀ` ordering given (forward and inverse
    /// permutation) or, for `None`, the fill-reducing ordering of the options.
    pub(crate) fn with_ordering(
        pattern: &SparsityPattern,
        options: LinearSolverOptions,
        ordering: Option<(Vec<usize>, Vec<usize>)>,
    ) -> Result<Self, LinearSolverError> {
        let diag_pos = validate_pattern(pattern)?;
        let n = pattern.n;
        let mut this = Self {
            n,
            row_ptr: pattern.row_ptr.clone(),
            col_idx: pattern.col_idx.clone(),
            diag_pos,
            options,
            par: Par::rayon(FACTORIZATION_PARALLELISM),
            ldlt_symbolic: None,
            ldlt_tree: None,
            ldlt_values: Vec::new(),
            ldlt_pivots: vec![0.0; n],
            ldlt_factor_buffer: None,
            ldlt_solve_buffer: None,
            lu_symbolic: None,
            lu: NumericLu::new(),
            lu_buffer: None,
            values: committed(pattern.nnz()),
            diag_abs: vec![0.0; n],
            scale: vec![1.0; n],
            scaled_norm: 0.0,
            matrix_norm: 0.0,
            active: Active::None,
            factor_is_current: false,
            held_contraction: None,
            collapsed: None,
            negative_pivots: None,
            collapsed_unknowns: Vec::new(),
            stats: LinearSolverStats::default(),
        };
        if this.options.method == LinearMethod::Lu {
            this.ensure_lu_symbolic()?;
        } else {
            let start = Instant::now();
            let params = CholeskySymbolicParams {
                supernodal_flop_ratio_threshold: match this.options.supernodal {
                    SupernodalMode::Auto => SupernodalThreshold::AUTO,
                    SupernodalMode::Always => SupernodalThreshold::FORCE_SUPERNODAL,
                    SupernodalMode::Never => SupernodalThreshold::FORCE_SIMPLICIAL,
                },
                ..Default::default()
            };
            let method = this.options.ordering.resolve(pattern);
            let ordering = match (ordering, method) {
                (Some(o), _) => Some(o),
                (None, FillOrdering::ScalarAmd) => None,
                (None, method) => {
                    let p = fill_reducing_permutation(pattern, method).map_err(LinearSolverError::Backend)?;
                    Some((p.forward, p.inverse))
                }
            };
            let sym = {
                let a = this.symbolic_ref();
                let ordering = match &ordering {
                    None => SymmetricOrdering::Amd,
                    Some((forward, inverse)) => {
                        SymmetricOrdering::Custom(faer::perm::PermRef::new_checked(forward, inverse, n))
                    }
                };
                factorize_symbolic_cholesky(a, Side::Upper, ordering, params)
                    .map_err(|e| LinearSolverError::Backend(format!("{e:?}")))?
            };
            let par = this.par;
            let factor_req = sym.factorize_numeric_ldlt_scratch::<f64>(par, Default::default());
            let solve_req = sym.solve_in_place_scratch::<f64>(1, Par::Seq);
            this.ldlt_factor_buffer = Some(
                MemBuffer::try_new(factor_req).map_err(|e| LinearSolverError::Backend(format!("{e:?}")))?,
            );
            this.ldlt_solve_buffer = Some(
                MemBuffer::try_new(solve_req).map_err(|e| LinearSolverError::Backend(format!("{e:?}")))?,
            );
            this.ldlt_values = committed(sym.len_val());
            if this.options.numeric == NumericFactorization::TreeParallel {
                if let SymbolicCholeskyRaw::Supernodal(s) = sym.raw() {
                    if let Some(tree) = SupernodalTree::new(s) {
                        let (forward, inverse) = match sym.perm() {
                            Some(p) => (p.arrays().0.to_vec(), p.arrays().1.to_vec()),
                            None => ((0..n).collect(), (0..n).collect()),
                        };
                        this.ldlt_tree = Some(TreeLdlt {
                            tree,
                            forward,
                            inverse,
                        });
                    }
                }
            }
            this.ldlt_symbolic = Some(sym);
            this.stats.symbolic_analyses += 1;
            this.stats.symbolic_seconds += start.elapsed().as_secs_f64();
        }
        Ok(this)
    }

    /// Number of unknowns.
    pub fn n(&self) -> usize {
        self.n
    }

    /// Counters (symbolic analyses vs numeric factorizations) and timings.
    pub fn stats(&self) -> &LinearSolverStats {
        &self.stats
    }

    /// The options.
    pub fn options(&self) -> &LinearSolverOptions {
        &self.options
    }

    /// Number of negative pivots of the last factorization when it was an accepted
    /// `LDLᵀ` (= number of negative eigenvalues of the tangent); `None` after an `LU`.
    pub fn negative_pivots(&self) -> Option<usize> {
        self.negative_pivots
    }

    /// The unknowns whose `LDLᵀ` pivots collapsed in the last factorization (the first
    /// [`MAX_COLLAPSED_REPORTED`], in elimination order; empty when none collapsed or the
    /// factorization stopped at a non-finite pivot). A collapsed pivot at a stress-free
    /// reference state is a rigid-body mode or a mechanism; these are the unknowns it
    /// involves (the first is the cause, later ones may be its consequences).
    pub fn collapsed_unknowns(&self) -> &[usize] {
        &self.collapsed_unknowns
    }

    /// Entries of the `LDLᵀ` factor's storage after the fill-reducing ordering (faer's
    /// symbolic analysis, so exact before any numeric factorization); `None` without an
    /// `LDLᵀ` analysis ([`LinearMethod::Lu`]).
    pub fn factor_entries(&self) -> Option<usize> {
        self.ldlt_symbolic.as_ref().map(|s| s.len_val())
    }

    /// The structure of the `LDLᵀ` factor after the fill-reducing ordering: entries of `L`
    /// (strictly below the diagonal), the operation count of the numeric factorization
    /// `Σⱼ cⱼ (cⱼ + 3)` with `cⱼ` the subdiagonal entries of column `j` (one multiply-add
    /// counted as two flops, as CHOLMOD's `fl` statistic does for `LLᵀ`), and the number of
    /// supernodes (columns for the simplicial variant); `None` without an `LDLᵀ` analysis.
    pub fn factor_statistics(&self) -> Option<FactorStatistics> {
        let sym = self.ldlt_symbolic.as_ref()?;
        let mut stats = FactorStatistics::default();
        let mut column = |c: usize| {
            let c = c as f64;
            stats.factor_nonzeros += c;
            stats.flops += c * (c + 3.0);
        };
        match sym.raw() {
            SymbolicCholeskyRaw::Simplicial(s) => {
                for j in 0..self.n {
                    column(s.col_ptr()[j + 1] - s.col_ptr()[j] - 1);
                }
                stats.supernodes = self.n;
                stats.largest_supernode = 1;
            }
            SymbolicCholeskyRaw::Supernodal(s) => {
                for sn in 0..s.n_supernodes() {
                    let (begin, end) = (s.supernode_begin()[sn], s.supernode_end()[sn]);
                    let below = s.supernode(sn).pattern().len();
                    let width = end - begin;
                    for t in 0..width {
                        column(width - t - 1 + below);
                    }
                    stats.largest_supernode = stats.largest_supernode.max(width);
                }
                stats.supernodes = s.n_supernodes();
            }
        }
        stats.critical_path_flops = match &self.ldlt_tree {
            Some(t) => t.tree.critical_path_flops,
            None => stats.flops,
        };
        Some(stats)
    }

    /// Whether the symbolic `LDLᵀ` analysis chose faer's supernodal (blocked) variant
    /// rather than the simplicial one (`false` for [`LinearMethod::Lu`]).
    pub fn is_supernodal(&self) -> bool {
        matches!(
            self.ldlt_symbolic.as_ref().map(|s| s.raw()),
            Some(SymbolicCholeskyRaw::Supernodal(_))
        )
    }

    /// Whether the numeric `LDLᵀ` factorizations run tree-parallel
    /// ([`NumericFactorization::TreeParallel`] with a supernodal analysis whose supernodes
    /// are postordered) rather than by faer's sequential loop.
    pub fn has_tree_parallel_factorization(&self) -> bool {
        self.ldlt_tree.is_some()
    }

    /// Whether the last factorization is `LU` (the fallback) rather than `LDLᵀ`.
    pub fn uses_lu(&self) -> bool {
        self.active == Active::Lu
    }

    /// The pattern viewed as CSC: the matrix is symmetric, so its CSR arrays are the CSC
    /// arrays of the same matrix.
    fn symbolic_ref(&self) -> SymbolicSparseColMatRef<'_, usize> {
        SymbolicSparseColMatRef::new_checked(self.n, self.n, &self.row_ptr, None, &self.col_idx)
    }

    fn ensure_lu_symbolic(&mut self) -> Result<(), LinearSolverError> {
        if self.lu_symbolic.is_none() {
            let start = Instant::now();
            // Always the supernodal variant: faer's heuristic picks the simplicial one for
            // small tangents, whose column-by-column scalar loops took 4–5 times as long
            // (the 119 factorizations of `scenes/strip-end-moment.toml`, 384 unknowns:
            // 0.40–0.58 s against 0.10–0.11 s); large tangents get it anyway.
            let params = LuSymbolicParams {
                supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SUPERNODAL,
                ..Default::default()
            };
            let sym = factorize_symbolic_lu(self.symbolic_ref(), params)
                .map_err(|e| LinearSolverError::Backend(format!("{e:?}")))?;
            let scratch = sym
                .factorize_numeric_lu_scratch::<f64>(Par::Seq, Default::default())
                .or(sym.solve_in_place_scratch::<f64>(1, Par::Seq));
            self.lu_buffer =
                Some(MemBuffer::try_new(scratch).map_err(|e| LinearSolverError::Backend(format!("{e:?}")))?);
            self.lu_symbolic = Some(sym);
            self.stats.lu_symbolic_analyses += 1;
            self.stats.symbolic_seconds += start.elapsed().as_secs_f64();
        }
        Ok(())
    }

    /// Numeric factorization of the matrix with `values` in pattern order, reusing the
    /// symbolic analysis. On success, [`solve`](Self::solve) may be called any number of
    /// times.
    pub fn factorize(&mut self, values: &[f64]) -> Result<(), LinearSolverError> {
        let start = Instant::now();
        let result = self.factorize_inner(values);
        self.stats.factorization_seconds += start.elapsed().as_secs_f64();
        if result.is_err() {
            self.active = Active::None;
        }
        result
    }

    fn factorize_inner(&mut self, values: &[f64]) -> Result<(), LinearSolverError> {
        self.active = Active::None;
        self.load_values(values)?;
        self.factorize_loaded()
    }

    /// Checks (same length as the pattern, every entry finite) and copies new tangent
    /// values, and updates the scaling and norms of the checks. The factorization held
    /// (if any) is left as it is: it is then the factorization of an earlier matrix.
    fn load_values(&mut self, values: &[f64]) -> Result<(), LinearSolverError> {
        if values.len() != self.col_idx.len() {
            return Err(LinearSolverError::DimensionMismatch {
                what: "tangent values",
                expected: self.col_idx.len(),
                found: values.len(),
            });
        }
        // Millions of entries on large models: checked and copied by all threads (the
        // first non-finite entry is reported, whatever the thread count).
        let finite = values
            .par_chunks(ENTRIES_PER_TASK)
            .all(|c| c.iter().fold(true, |all, v| all & v.is_finite()));
        if let Some(k) = (!finite)
            .then(|| values.iter().position(|v| !v.is_finite()))
            .flatten()
        {
            let row = self.row_ptr.partition_point(|&p| p <= k).saturating_sub(1);
            return Err(LinearSolverError::NonFiniteMatrix {
                row,
                col: self.col_idx[k],
            });
        }
        self.values
            .par_chunks_mut(ENTRIES_PER_TASK)
            .zip(values.par_chunks(ENTRIES_PER_TASK))
            .for_each(|(to, from)| to.copy_from_slice(from));
        self.update_norms();
        self.factor_is_current = false;
        self.held_contraction = None;
        Ok(())
    }

    /// Numeric factorization of the loaded values ([`Self::load_values`]).
    fn factorize_loaded(&mut self) -> Result<(), LinearSolverError> {
        self.active = Active::None;
        self.collapsed = None;
        self.negative_pivots = None;
        self.collapsed_unknowns.clear();
        let result = self.factorize_method();
        self.factor_is_current = self.active != Active::None;
        self.held_contraction = self.factor_is_current.then_some(0.0);
        result
    }

    /// The numeric factorization of [`LinearSolverOptions::method`] of the loaded values.
    fn factorize_method(&mut self) -> Result<(), LinearSolverError> {
        match self.options.method {
            LinearMethod::Lu => self.factorize_lu(),
            LinearMethod::Ldlt => {
                self.factorize_ldlt()?;
                match self.collapsed {
                    None => Ok(()),
                    Some(c) => Err(LinearSolverError::SingularTangent {
                        unknown: c.unknown,
                        pivot_ratio: c.ratio,
                        detail: "collapsed pivot in the LDLᵀ factorization".into(),
                    }),
                }
            }
            LinearMethod::Auto => {
                self.factorize_ldlt()?;
                if self.collapsed.is_some() {
                    self.stats.lu_fallbacks += 1;
                    self.factorize_lu()
                } else {
                    Ok(())
                }
            }
        }
    }

    /// The diagonal scaling and the norms of the new values. Rows in parallel: each row's
    /// sums run in their order and the maxima do not depend on the grouping, so the result
    /// is the same at any thread count.
    fn update_norms(&mut self) {
        let (values, diag_pos) = (&self.values, &self.diag_pos);
        self.scale
            .par_iter_mut()
            .zip(self.diag_abs.par_iter_mut())
            .enumerate()
            .with_min_len(ROWS_PER_TASK)
            .for_each(|(i, (s, diag))| {
                let d = values[diag_pos[i]].abs();
                *diag = d;
                *s = if d > 0.0 && d.is_finite() {
                    1.0 / d.sqrt()
                } else {
                    1.0
                };
            });
        let (row_ptr, col_idx, scale) = (&self.row_ptr, &self.col_idx, &self.scale);
        let (scaled, plain) = (0..self.n)
            .into_par_iter()
            .with_min_len(ROWS_PER_TASK)
            .map(|i| {
                let (mut s, mut p) = (0.0_f64, 0.0_f64);
                for k in row_ptr[i]..row_ptr[i + 1] {
                    let a = values[k].abs();
                    p += a;
                    s += a * scale[i] * scale[col_idx[k]];
                }
                (s, p)
            })
            .reduce(|| (0.0, 0.0), |a, b| (a.0.max(b.0), a.1.max(b.1)));
        self.scaled_norm = scaled;
        self.matrix_norm = plain;
    }

    /// `LDLᵀ` numeric factorization and pivot check. Sets `active = Ldlt` when accepted,
    /// `collapsed` when a pivot collapsed.
    fn factorize_ldlt(&mut self) -> Result<(), LinearSolverError> {
        let (Some(sym), Some(buf)) = (self.ldlt_symbolic.as_ref(), self.ldlt_factor_buffer.as_mut()) else {
            return Err(LinearSolverError::Backend(
                "LDLᵀ symbolic analysis missing".into(),
            ));
        };
        self.stats.numeric_factorizations += 1;
        self.stats.ldlt_factorizations += 1;
        let fwd: Option<Vec<usize>> = sym.perm().map(|p| p.arrays().0.to_vec());
        let unknown_of = |k: usize| -> usize {
            match &fwd {
                Some(f) => f.get(k).copied().unwrap_or(k),
                None => k,
            }
        };
        // Exactly zero pivots are replaced by a sentinel (the smallest normal number)
        // instead of stopping the factorization, so the pivot check below finds and names
        // them.
        let regularization = LdltRegularization {
            dynamic_regularization_signs: None,
            dynamic_regularization_delta: f64::MIN_POSITIVE,
            dynamic_regularization_epsilon: f64::MIN_POSITIVE,
        };
        let result = match &self.ldlt_tree {
            Some(t) => {
                let permuted = PermutedMatrix {
                    row_ptr: &self.row_ptr,
                    col_idx: &self.col_idx,
                    values: &self.values,
                    forward: &t.forward,
                    inverse: &t.inverse,
                };
                supernodal::factorize(
                    &t.tree,
                    &permuted,
                    &regularization,
                    &mut self.ldlt_values,
                    &mut self.ldlt_pivots,
                )
                .map_err(|_| ())
            }
            None => sym
                .factorize_numeric_ldlt::<f64>(
                    &mut self.ldlt_values,
                    // (checked here only: the tree path reads the CSR arrays directly)
                    SparseColMatRef::new(
                        SymbolicSparseColMatRef::new_checked(
                            self.n,
                            self.n,
                            &self.row_ptr,
                            None,
                            &self.col_idx,
                        ),
                        &self.values,
                    ),
                    Side::Upper,
                    regularization,
                    self.par,
                    MemStack::new(buf),
                    Default::default(),
                )
                .map(|_| ())
                .map_err(|_| ()),
        };
        match result {
            Err(_) => {
                // faer stops at a non-finite pivot (overflow after a collapsed one); its
                // index is not reliable across faer's variants.
                self.collapsed = Some(CollapsedPivot {
                    unknown: None,
                    ratio: None,
                });
                Ok(())
            }
            Ok(_) => {
                // The tree-parallel factorization wrote its pivots; faer's are read from
                // its factor.
                let pivots = &mut self.ldlt_pivots;
                match sym.raw() {
                    _ if self.ldlt_tree.is_some() => {}
                    SymbolicCholeskyRaw::Simplicial(s) => {
                        for (k, p) in pivots.iter_mut().enumerate() {
                            *p = self.ldlt_values[s.col_ptr()[k]];
                        }
                    }
                    SymbolicCholeskyRaw::Supernodal(s) => {
                        let l = SupernodalLdltRef::new(s, &self.ldlt_values);
                        for sn in 0..s.n_supernodes() {
                            let node = l.supernode(sn);
                            let start = node.start();
                            let m = node.val();
                            for j in 0..m.ncols() {
                                pivots[start + j] = m[(j, j)];
                            }
                        }
                    }
                }
                let tol = self.options.pivot_tolerance;
                let mut negative = 0;
                // The first collapsed pivot in elimination order is the cause; later
                // ones may be its consequences.
                let mut first: Option<(usize, f64)> = None;
                for (k, &d) in self.ldlt_pivots.iter().enumerate() {
                    let i = unknown_of(k);
                    let diag = self.diag_abs[i];
                    let ratio = if diag > 0.0 { d.abs() / diag } else { d.abs() };
                    let collapsed = !d.is_finite() || d.abs() <= f64::MIN_POSITIVE || ratio <= tol;
                    if collapsed && self.collapsed_unknowns.len() < MAX_COLLAPSED_REPORTED {
                        self.collapsed_unknowns.push(i);
                    }
                    if collapsed && first.is_none() {
                        let r = if d.abs() <= f64::MIN_POSITIVE {
                            0.0
                        } else if d.is_finite() {
                            ratio
                        } else {
                            f64::NAN
                        };
                        first = Some((i, r));
                    }
                    if d < 0.0 {
                        negative += 1;
                    }
                }
                match first {
                    Some((i, r)) => {
                        self.collapsed = Some(CollapsedPivot {
                            unknown: Some(i),
                            ratio: if r.is_nan() { None } else { Some(r) },
                        });
                    }
                    None => {
                        self.active = Active::Ldlt;
                        self.negative_pivots = Some(negative);
                    }
                }
                Ok(())
            }
        }
    }

    /// `LU` numeric factorization (symbolic analysis reused). Sets `active = Lu`.
    fn factorize_lu(&mut self) -> Result<(), LinearSolverError> {
        self.ensure_lu_symbolic()?;
        let (Some(sym), Some(buffer)) = (self.lu_symbolic.as_ref(), self.lu_buffer.as_mut()) else {
            return Err(LinearSolverError::Backend("LU symbolic analysis missing".into()));
        };
        self.stats.numeric_factorizations += 1;
        self.stats.lu_factorizations += 1;
        let a_sym = SymbolicSparseColMatRef::new_checked(self.n, self.n, &self.row_ptr, None, &self.col_idx);
        // The CSR arrays read as CSC describe Kᵀ; `solve` uses the transposed solve, so
        // the result is exact even for a slightly unsymmetric tangent.
        let a = SparseColMatRef::new(a_sym, &self.values);
        let factored = sym
            .factorize_numeric_lu(
                &mut self.lu,
                a,
                Par::Seq,
                MemStack::new(buffer),
                Default::default(),
            )
            .map(|_| ());
        match factored {
            Ok(()) => {
                self.active = Active::Lu;
                self.negative_pivots = None;
                Ok(())
            }
            Err(LuError::SymbolicSingular { index }) => Err(LinearSolverError::SingularTangent {
                unknown: self.collapsed.and_then(|c| c.unknown),
                pivot_ratio: self.collapsed.and_then(|c| c.ratio),
                detail: format!("LU found no nonzero pivot at elimination step {index}"),
            }),
            Err(LuError::Generic(e)) => Err(LinearSolverError::Backend(format!("{e:?}"))),
        }
    }

    /// Applies the active factorization to `x` in place.
    fn apply(&mut self, x: &mut [f64]) -> Result<(), LinearSolverError> {
        let n = self.n;
        match self.active {
            Active::None => Err(LinearSolverError::NotFactorized),
            Active::Ldlt => {
                let (Some(sym), Some(buf)) = (self.ldlt_symbolic.as_ref(), self.ldlt_solve_buffer.as_mut())
                else {
                    return Err(LinearSolverError::NotFactorized);
                };
                // The tree-parallel factor is solved over its tree (subtrees in parallel).
                if let Some(t) = &self.ldlt_tree {
                    let factor = supernodal::Factor {
                        tree: &t.tree,
                        values: &self.ldlt_values,
                        forward: &t.forward,
                    };
                    factor.solve_in_place(x);
                    return Ok(());
                }
                let rhs = MatMut::from_column_major_slice_mut(x, n, 1);
                // One right-hand side: the triangular solves are memory bound, and splitting
                // their small per-supernode kernels between threads cost more than it gained.
                LdltRef::new(sym, &self.ldlt_values).solve_in_place_with_conj(
                    Conj::No,
                    rhs,
                    Par::Seq,
                    MemStack::new(buf),
                );
                Ok(())
            }
            Active::Lu => {
                let (Some(sym), Some(buffer)) = (self.lu_symbolic.as_ref(), self.lu_buffer.as_mut()) else {
                    return Err(LinearSolverError::NotFactorized);
                };
                let rhs = MatMut::from_column_major_slice_mut(x, n, 1);
                // `active == Lu` only after `factorize_numeric_lu` succeeded on this
                // symbolic analysis.
                LuRef::new_unchecked(sym, &self.lu).solve_transpose_in_place_with_conj(
                    Conj::No,
                    rhs,
                    Par::Seq,
                    MemStack::new(buffer),
                );
                Ok(())
            }
        }
    }

    /// `r = b − K x`, returns the normwise backward error.
    fn backward_error(&self, b: &[f64], x: &[f64], r: &mut [f64]) -> f64 {
        // Rows in parallel, each summed in its order: the same at any thread count.
        let (row_ptr, col_idx, values) = (&self.row_ptr, &self.col_idx, &self.values);
        r.par_iter_mut()
            .enumerate()
            .with_min_len(ROWS_PER_TASK)
            .for_each(|(i, ri)| {
                let mut s = b[i];
                for k in row_ptr[i]..row_ptr[i + 1] {
                    s -= values[k] * x[col_idx[k]];
                }
                *ri = s;
            });
        let denom = self.matrix_norm * inf_norm(x) + inf_norm(b);
        if denom > 0.0 {
            inf_norm(r) / denom
        } else {
            0.0
        }
    }

    /// One solve with the active factorization, refinement and checks.
    fn solve_checked(&mut self, b: &[f64], x: &mut [f64]) -> Result<(), LinearSolverError> {
        x.copy_from_slice(b);
        self.apply(x)?;
        let is_lu = self.active == Active::Lu;
        let singular = |detail: &str, collapsed: Option<CollapsedPivot>| LinearSolverError::SingularTangent {
            unknown: collapsed.and_then(|c| c.unknown),
            pivot_ratio: collapsed.and_then(|c| c.ratio),
            detail: detail.into(),
        };
        if x.iter().any(|v| !v.is_finite()) {
            return Err(if is_lu {
                singular("LU produced a non-finite solution (zero pivot)", self.collapsed)
            } else {
                LinearSolverError::IllConditioned {
                    backward_error: f64::INFINITY,
                }
            });
        }
        let mut r = vec![0.0; self.n];
        let mut dx = vec![0.0; self.n];
        let mut eta = self.backward_error(b, x, &mut r);
        let mut steps = 0;
        while eta.is_finite()
            && eta > self.options.refinement_threshold
            && steps < self.options.max_refinement_steps
        {
            dx.copy_from_slice(&r);
            self.apply(&mut dx)?;
            if dx.iter().any(|v| !v.is_finite()) {
                break;
            }
            let old: Vec<f64> = x.to_vec();
            for (xi, d) in x.iter_mut().zip(&dx) {
                *xi += d;
            }
            steps += 1;
            self.stats.refinement_steps += 1;
            let new_eta = self.backward_error(b, x, &mut r);
            if new_eta.partial_cmp(&eta) != Some(Ordering::Less) {
                x.copy_from_slice(&old);
                break;
            }
            eta = new_eta;
        }
        // Condition estimate: a solution much larger than the scaled right-hand side
        // proves the (scaled) tangent numerically singular.
        let sb = b
            .iter()
            .zip(&self.scale)
            .fold(0.0_f64, |m, (bi, s)| m.max((bi * s).abs()));
        let sx = x
            .iter()
            .zip(&self.scale)
            .fold(0.0_f64, |m, (xi, s)| m.max((xi / s).abs()));
        if sb > 0.0 {
            let estimate = self.scaled_norm * sx / sb;
            if estimate.is_nan() || estimate > self.options.max_condition_estimate {
                return Err(singular(
                    &format!("condition number estimate {estimate:.3e} (numerically singular)"),
                    self.collapsed,
                ));
            }
        }
        if eta.is_nan() || eta > self.options.backward_error_tolerance {
            return Err(LinearSolverError::IllConditioned { backward_error: eta });
        }
        Ok(())
    }

    /// The right-hand side and the solution have the solver's dimension, and the
    /// right-hand side is finite.
    fn check_right_hand_side(&self, b: &[f64], x: &[f64]) -> Result<(), LinearSolverError> {
        for (what, len) in [("right-hand side", b.len()), ("solution", x.len())] {
            if len != self.n {
                return Err(LinearSolverError::DimensionMismatch {
                    what,
                    expected: self.n,
                    found: len,
                });
            }
        }
        if let Some(i) = b.iter().position(|v| !v.is_finite()) {
            return Err(LinearSolverError::Backend(format!(
                "right-hand side entry {i} is not finite"
            )));
        }
        Ok(())
    }

    /// Solves `K x = b` with the current factorization; `x` is overwritten. The solution
    /// is checked (finite, backward error, condition estimate). In [`LinearMethod::Auto`],
    /// an inaccurate `LDLᵀ` solution triggers a re-factorization with `LU`.
    pub fn solve(&mut self, b: &[f64], x: &mut [f64]) -> Result<(), LinearSolverError> {
        self.check_right_hand_side(b, x)?;
        if self.active != Active::None && !self.factor_is_current {
            // The held factorization is of an earlier tangent: the loaded one is
            // factorized first, so a solve is always with the matrix it is checked against.
            let t = Instant::now();
            let factorized = self.factorize_loaded();
            self.stats.factorization_seconds += t.elapsed().as_secs_f64();
            factorized?;
        }
        let start = Instant::now();
        self.stats.solves += 1;
        let mut result = self.solve_checked(b, x);
        if result.is_err() && self.active == Active::Ldlt && self.options.method == LinearMethod::Auto {
            let t = Instant::now();
            self.stats.lu_fallbacks += 1;
            let f = self.factorize_lu();
            self.stats.factorization_seconds += t.elapsed().as_secs_f64();
            result = f.and_then(|_| self.solve_checked(b, x));
        }
        self.stats.solve_seconds += start.elapsed().as_secs_f64();
        result
    }
}
