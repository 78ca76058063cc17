//! Timing of the sparse `LDLᵀ` factorization of one matrix, for comparisons with a
//! reference direct solver on the same matrix (`ancf factor-bench`,
//! `scripts/cholmod_factor.py`) and for the performance document.
//!
//! Timings on a shared machine are noisy upwards only (other work can slow a run, never
//! speed it), so the figure kept of each phase is the minimum over the repetitions.

use std::time::Instant;

use ancf_core::system::SparsityPattern;
use serde::{Deserialize, Serialize};

use crate::linear::{
    FactorStatistics, LinearSolverError, LinearSolverOptions, NumericFactorization, SparseSymmetricSolver,
};
use crate::ordering::FillOrdering;

/// The timings of [`time_factorization`], in seconds (minima over the repetitions).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FactorizationTiming {
    /// The fill-reducing ordering.
    pub ordering: FillOrdering,
    /// The numeric factorization.
    pub numeric: NumericFactorization,
    /// Threads of the rayon pool it ran on.
    pub threads: usize,
    /// Unknowns.
    pub n: usize,
    /// Stored entries of the matrix (both triangles).
    pub nnz: usize,
    /// Ordering and symbolic analysis (construction of the solver).
    pub analysis_seconds: f64,
    /// One numeric factorization (including the pivot check).
    pub numeric_seconds: f64,
    /// One solve (triangular solves, backward-error check).
    pub solve_seconds: f64,
    /// Repetitions of the numeric factorization and solve.
    pub repetitions: usize,
    /// The factor's structure.
    pub statistics: FactorStatistics,
    /// Whether faer's supernodal variant was chosen.
    pub supernodal: bool,
    /// `‖K x − b‖∞ / (‖K‖∞ ‖x‖∞ + ‖b‖∞)` of the solve with `b = K·1`, as a check.
    pub backward_error: f64,
}

/// Builds the solver for `pattern` (the analysis, timed over at most three repetitions),
/// then factorizes `values` and solves `K x = K·1` `repetitions` times on the current rayon
/// pool; returns the minimum time of each phase.
pub fn time_factorization(
    pattern: &SparsityPattern,
    values: &[f64],
    options: &LinearSolverOptions,
    repetitions: usize,
) -> Result<FactorizationTiming, LinearSolverError> {
    let repetitions = repetitions.max(1);
    let mut analysis = f64::INFINITY;
    let mut solver = None;
    for _ in 0..repetitions.min(3) {
        let t = Instant::now();
        let s = SparseSymmetricSolver::new(pattern, options.clone())?;
        analysis = analysis.min(t.elapsed().as_secs_f64());
        solver = Some(s);
    }
    let Some(mut solver) = solver else {
        return Err(LinearSolverError::NotFactorized);
    };
    let n = pattern.n;
    let mut b = vec![0.0; n];
    for (i, bi) in b.iter_mut().enumerate() {
        *bi = values[pattern.row_ptr[i]..pattern.row_ptr[i + 1]].iter().sum();
    }
    let mut x = vec![0.0; n];
    let (mut numeric, mut solve) = (f64::INFINITY, f64::INFINITY);
    for _ in 0..repetitions {
        let t = Instant::now();
        solver.factorize(values)?;
        numeric = numeric.min(t.elapsed().as_secs_f64());
        let t = Instant::now();
        solver.solve(&b, &mut x)?;
        solve = solve.min(t.elapsed().as_secs_f64());
    }
    let mut residual = 0.0_f64;
    let mut norm = 0.0_f64;
    for (i, bi) in b.iter().enumerate() {
        let (mut r, mut row) = (-bi, 0.0);
        let range = pattern.row_ptr[i]..pattern.row_ptr[i + 1];
        for (&v, &j) in values[range.clone()].iter().zip(&pattern.col_idx[range]) {
            r += v * x[j];
            row += v.abs();
        }
        residual = residual.max(r.abs());
        norm = norm.max(row);
    }
    let x_norm = x.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    let b_norm = b.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    Ok(FactorizationTiming {
        ordering: options.ordering,
        numeric: options.numeric,
        threads: rayon::current_num_threads(),
        n,
        nnz: pattern.nnz(),
        analysis_seconds: analysis,
        numeric_seconds: numeric,
        solve_seconds: solve,
        repetitions,
        statistics: solver.factor_statistics().unwrap_or_default(),
        supernodal: solver.is_supernodal(),
        backward_error: residual / (norm * x_norm + b_norm).max(f64::MIN_POSITIVE),
    })
}
