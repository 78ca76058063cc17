//! Exact-tangent Newton corrections with the factorization of an earlier tangent.
//!
//! Near a solution the tangent changes little from one Newton iteration to the next, and
//! its numeric factorization is most of an iteration's cost. [`SparseSymmetricSolver::solve_new_tangent`]
//! solves the *new* tangent's system `K x = b` by iterative refinement with the held
//! factorization `P = L D Lᵀ` of an earlier tangent as the approximate inverse
//! (preconditioned Richardson iteration):
//!
//! ```text
//! x₀ = P⁻¹ b,   x_{j+1} = x_j + δx_j,   δx_j = P⁻¹ (b − K x_j).
//! ```
//!
//! The residuals are those of the new tangent, so the result is the exact-tangent Newton
//! correction to the stated accuracy, not the chord (modified-Newton) step `P⁻¹ b`: the
//! quadratic convergence of Newton's method is kept. The corrections obey
//! `δx_{j+1} = E δx_j` with `E = I − P⁻¹ K`, so they contract by the spectral radius
//! `q = ρ(E)`; it is estimated as `q ≈ ‖δx_j‖ / ‖δx_{j−1}‖` (at least two corrections),
//! and the error of `x_{j+1}` as `q / (1 − q) ‖δx_j‖` (the geometric tail). All norms
//! are the diagonally scaled `‖S⁻¹ ·‖₂`, `S = diag(|kᵢᵢ|^{-1/2})`, the same as the Newton
//! increment test, so the test is unit-invariant. The solution is accepted when that
//! error is at most `relative_error · ‖S⁻¹ x‖₂` and the normwise backward error with
//! respect to `K` meets `backward_error_tolerance`, as for a direct solve. When the first
//! correction exceeds `max_contraction · ‖S⁻¹ x‖₂` (`δx₀ ≈ E x*`: `E` is that large along
//! the solution), the estimated `q` exceeds `max_contraction`, or the corrections run out,
//! the new tangent is factorized and solved directly: a try costs two to a few triangular
//! solves, never a wrong answer.
//!
//! Inertia: `ρ(E) < 1` makes `(1 − t) P + t K = P (I − t E)` nonsingular for every
//! `t ∈ [0, 1]`, so no eigenvalue of the symmetric path crosses zero and `K` has the
//! inertia of `P`: the negative-pivot count of the held factorization stays the new
//! tangent's (as far as the estimated contraction shows `ρ(E) < 1`).

use std::time::Instant;

use super::{Active, LinearSolverError, SparseSymmetricSolver};

/// When a solve with the held factorization is accepted
/// ([`SparseSymmetricSolver::solve_new_tangent`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HeldFactorizationTolerance {
    /// Largest estimated relative error of the solution, in the diagonally scaled norm.
    pub relative_error: f64,
    /// Largest estimated contraction `q` of the corrections; above it the new tangent is
    /// factorized.
    pub max_contraction: f64,
    /// Most corrections tried (at least 2: the contraction estimate needs two).
    pub max_corrections: usize,
}

/// How [`SparseSymmetricSolver::solve_new_tangent`] solved.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CorrectionPath {
    /// The tangent was factorized (no factorization was held, none was to be reused, or
    /// the held one did not contract fast enough).
    Factorized,
    /// The held factorization was the tangent's own ([`SparseSymmetricSolver::solve_held`]).
    Current,
    /// The held factorization of an earlier tangent, with this many corrections.
    Reused {
        /// Preconditioned corrections applied.
        corrections: usize,
    },
}

/// `‖S⁻¹ v‖₂` with the solver's diagonal scaling `S`.
fn scaled_norm(v: &[f64], scale: &[f64]) -> f64 {
    v.iter()
        .zip(scale)
        .map(|(x, s)| (x / s) * (x / s))
        .sum::<f64>()
        .sqrt()
}

impl SparseSymmetricSolver {
    /// Solves `K x = b` for the new tangent values `values` (same pattern): with the held
    /// factorization of an earlier tangent when `reuse` is given and it contracts fast
    /// enough (see the [module docs](self)), otherwise by factorizing `values` and solving.
    /// Afterwards the solver holds `values` as its matrix either way; after a reuse its
    /// factorization is still the earlier tangent's, and [`Self::solve`] factorizes the
    /// held values before it solves.
    pub fn solve_new_tangent(
        &mut self,
        values: &[f64],
        b: &[f64],
        x: &mut [f64],
        reuse: Option<&HeldFactorizationTolerance>,
    ) -> Result<CorrectionPath, LinearSolverError> {
        if self.active == Active::None || reuse.is_none() {
            self.factorize(values)?;
            self.solve(b, x)?;
            return Ok(CorrectionPath::Factorized);
        }
        self.load_values(values)?;
        self.solve_held(b, x, reuse)
    }

    /// Solves `K x = b` with the matrix the solver holds (the values of the last
    /// [`Self::factorize`] or [`Self::solve_new_tangent`]): with its factorization when it
    /// is current, by the refinement of the [module docs](self) when the factorization is
    /// an earlier tangent's and `reuse` is given (factorizing when that does not contract
    /// fast enough), by a factorization otherwise.
    pub fn solve_held(
        &mut self,
        b: &[f64],
        x: &mut [f64],
        reuse: Option<&HeldFactorizationTolerance>,
    ) -> Result<CorrectionPath, LinearSolverError> {
        let stale = self.active != Active::None && !self.factor_is_current;
        let Some(tolerance) = reuse.filter(|_| stale) else {
            let factorizations = self.stats.numeric_factorizations;
            self.solve(b, x)?;
            return Ok(if self.stats.numeric_factorizations > factorizations {
                CorrectionPath::Factorized
            } else {
                CorrectionPath::Current
            });
        };
        self.check_right_hand_side(b, x)?;
        let start = Instant::now();
        let reused = self.refine_with_held_factorization(b, x, tolerance)?;
        self.stats.solve_seconds += start.elapsed().as_secs_f64();
        match reused {
            Some(corrections) => {
                self.stats.solves += 1;
                self.stats.held_factorization_solves += 1;
                self.stats.held_factorization_corrections += corrections;
                Ok(CorrectionPath::Reused { corrections })
            }
            None => {
                self.stats.held_factorization_declined += 1;
                // `solve` factorizes the held values first (the factorization is stale).
                self.solve(b, x)?;
                Ok(CorrectionPath::Factorized)
            }
        }
    }

    /// The held factorization's correction `x = P⁻¹ b` alone, without refinement and
    /// without factorizing the loaded matrix `K` when `P` is an earlier tangent's, and the
    /// estimated contraction `q ≈ ρ(I − P⁻¹ K)` that bounds its distance from `K⁻¹ b`:
    /// `‖K⁻¹ b‖ ≤ ‖P⁻¹ b‖ / (1 − q)` (from `K⁻¹ = (I − E)⁻¹ P⁻¹`, `E = I − P⁻¹ K`). `q` is 0
    /// when `P` is `K`'s own factorization, the estimate of the refinement that last solved
    /// `K` with `P` otherwise, and `None` when unknown (then `x` is `P⁻¹ b` all the same).
    /// An error when no factorization is held or `b` is not finite.
    pub fn held_correction(&mut self, b: &[f64], x: &mut [f64]) -> Result<Option<f64>, LinearSolverError> {
        self.check_right_hand_side(b, x)?;
        let start = Instant::now();
        x.copy_from_slice(b);
        let applied = self.apply(x);
        self.stats.solve_seconds += start.elapsed().as_secs_f64();
        applied?;
        self.stats.held_checks += 1;
        Ok(self.held_contraction)
    }

    /// The preconditioned Richardson iteration of the [module docs](self): `Some(number of
    /// corrections)` when `x` met the tolerance, `None` when it did not (then `x` is
    /// meaningless).
    fn refine_with_held_factorization(
        &mut self,
        b: &[f64],
        x: &mut [f64],
        tolerance: &HeldFactorizationTolerance,
    ) -> Result<Option<usize>, LinearSolverError> {
        let n = self.n;
        let mut r = vec![0.0; n];
        let mut dx = vec![0.0; n];
        x.copy_from_slice(b);
        self.apply(x)?;
        let mut previous = f64::NAN;
        for j in 0..tolerance.max_corrections.max(2) {
            self.backward_error(b, x, &mut r);
            dx.copy_from_slice(&r);
            self.apply(&mut dx)?;
            if dx.iter().any(|v| !v.is_finite()) {
                return Ok(None);
            }
            for (xi, d) in x.iter_mut().zip(&dx) {
                *xi += d;
            }
            let correction = scaled_norm(&dx, &self.scale);
            if j == 0 {
                // δx₀ = E x* to first order: a first correction above `max_contraction`
                // times the solution means E is at least that large along it, and the
                // refinement would not contract fast enough. Declined after two solves.
                if correction > tolerance.max_contraction * scaled_norm(x, &self.scale) {
                    return Ok(None);
                }
                previous = correction;
                continue;
            }
            let q = if previous > 0.0 {
                correction / previous
            } else {
                0.0
            };
            if q > tolerance.max_contraction {
                return Ok(None);
            }
            previous = correction;
            let error = q / (1.0 - q) * correction;
            if error <= tolerance.relative_error * scaled_norm(x, &self.scale) {
                let eta = self.backward_error(b, x, &mut r);
                if eta.is_nan() || eta > self.options.backward_error_tolerance {
                    return Ok(None);
                }
                self.held_contraction = Some(q);
                return Ok(Some(j + 1));
            }
        }
        Ok(None)
    }
}
