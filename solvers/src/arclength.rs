//! Arc-length continuation: equilibrium paths past limit points.
//!
//! Load control (`λ` prescribed, [`solve_static`](crate::solve_static)) cannot pass a
//! maximum of the load factor along the path: beyond it there is no nearby equilibrium at
//! a larger `λ`. Arc-length continuation makes `λ` an unknown and adds one constraint
//! that fixes the length of each step along the path (Riks 1979; Crisfield, *Non-linear
//! Finite Element Analysis of Solids and Structures*, vol. 1, 1991, ch. 9):
//!
//! ```text
//! r(u, λ) = Q_int(u) − λ F_ext − F_dead = 0,
//! g(Δu, Δλ) = ‖Δu‖²_D + ψ² Δλ² ‖F_ext‖²_W − Δs² = 0,
//! ```
//!
//! where `Δu = u − u_c`, `Δλ = λ − λ_c` are the increments from the last converged point,
//! `‖x‖²_D = Σᵢ K⁰ᵢᵢ xᵢ²` and `‖f‖²_W = Σᵢ fᵢ² / K⁰ᵢᵢ` weigh the unknowns by the
//! reference tangent's diagonal (the same unit-invariant weights `W = diag(|K⁰ᵢᵢ|^{-1/2})`
//! as the Newton tests of [`NewtonOptions`]; both terms are in energy units), and `ψ`
//! blends the cylindrical (`ψ = 0`) and the spherical (`ψ = 1`) constraint.
//!
//! `F_ext` is the load vector at the reference, `r(u_ref, 0) − r(u_ref, 1)`: exact for
//! constant loads. Under configuration-dependent loads (moments at large rotation,
//! `ancf_core::load`) `∂r/∂λ = −F_ext(u)` differs from it, so the border of the corrector
//! is approximate there (the equilibrium test still uses the exact residual).
//!
//! # Predictor
//!
//! At the converged point the tangent `K_T = ∂r/∂u` is factorized once (`LDLᵀ`) and
//! `K_T u_F = F_ext` solved (`∂r/∂λ = −F_ext`). The predictor `Δu = Δλ u_F` with
//! `Δλ = ± Δs / √(‖u_F‖²_D + ψ² ‖F_ext‖²_W)` satisfies the constraint; its sign is the
//! one whose increment `(Δu, Δλ)` points the same way as the previous step's (positive
//! `(Δu, Δλ)·(Δu_prev, Δλ_prev)` in the constraint's inner product), so the path goes on
//! past limit points; the first step goes towards [`ArcLengthOptions::target_load_factor`].
//!
//! # Corrector
//!
//! Newton's method on the bordered system (exact tangent of both equations):
//!
//! ```text
//! [ K_T        −F_ext      ] [δu]     [r]
//! [ 2 D Δu   2ψ²‖F‖²_W Δλ ] [δλ] = − [g],
//! ```
//!
//! solved by block elimination with **one** factorization of `K_T` and two solves,
//! `K_T a = −r` and `K_T b = F_ext`: `δu = a + δλ b`,
//! `δλ = −(g + 2 Δuᵀ D a) / (2 Δuᵀ D b + 2 ψ² ‖F‖²_W Δλ)`. The bordered matrix stays
//! regular at a limit point, where `K_T` alone is singular; the block elimination needs
//! `K_T` regular at the iterates themselves, which only fails when an iterate falls
//! exactly on the limit point (the linear solver then reports it and the step is cut).
//! Limit points are located afterwards from the path ([`EquilibriumPath::limit_points`]). A point is converged by the same tests as a Newton load step
//! ([`NewtonOptions::residual_tolerance`], [`NewtonOptions::increment_tolerance`],
//! [`NewtonOptions::convergence`]) applied to `r(u, λ)` and `δu`; the constraint itself
//! only parameterizes the path (every point satisfying the equilibrium tests lies on it)
//! and is not tested.
//!
//! # Step control
//!
//! `Δs₀` follows from [`ArcLengthOptions::initial_load_increment`] at the reference
//! state. After a step that converged in at most `stepping.fast_iterations` corrections
//! the next `Δs` grows by `stepping.growth_factor`, otherwise it is scaled by
//! `√(stepping.target_iterations / k)` (clamped to `[cut_factor, growth_factor]`); a
//! failed step (divergence, no convergence, element error, vanishing constraint
//! derivative) is cut by `stepping.cut_factor` and retried. The continuation stops at the
//! target load factor (the step that would cross it is replaced by a load-controlled
//! step landing on it), after [`ArcLengthOptions::max_points`] converged points, or when
//! the path length reaches [`ArcLengthOptions::max_path_length`].

use std::fmt;

use ancf_core::system::StaticSystem;
use serde::{Deserialize, Serialize};

use crate::linear::{LinearSolverStats, SparseSymmetricSolver};
use crate::newton::{
    linear_kind, norm, relative, wnorm, wnorm_inv, ConvergenceCriterion, NewtonOptions, SolveErrorKind,
};

/// Options of [`solve_arc_length`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ArcLengthOptions {
    /// Convergence tests, `max_iterations`, `divergence_factor` and the linear solver of
    /// each corrector, and the adaptive step factors `stepping.{growth_factor,
    /// fast_iterations, target_iterations, cut_factor}`; `stepping.max_steps` bounds the
    /// step attempts (converged or not). Line search is not used.
    pub newton: NewtonOptions,
    /// `ψ` of the constraint: 0 = cylindrical, 1 = spherical (default 1).
    pub psi: f64,
    /// Load-factor increment of the first predictor, which fixes `Δs₀` (default 0.1).
    pub initial_load_increment: f64,
    /// Smallest `Δs` as a fraction of `Δs₀` (default `1e-6`); a cut below it ends the
    /// continuation with an error.
    pub min_step_ratio: f64,
    /// Largest `Δs` as a multiple of `Δs₀` (default 10).
    pub max_step_ratio: f64,
    /// Stop on reaching this load factor (default `Some(1.0)`; `None`: never).
    pub target_load_factor: Option<f64>,
    /// Stop after this many converged points (default 200).
    pub max_points: usize,
    /// Stop when the summed arc length reaches this multiple of `Δs₀` (default ∞).
    pub max_path_length: f64,
    /// Unknowns recorded at every point (`None`: all).
    pub recorded_unknowns: Option<Vec<usize>>,
}

impl Default for ArcLengthOptions {
    fn default() -> Self {
        Self {
            newton: NewtonOptions::default(),
            psi: 1.0,
            initial_load_increment: 0.1,
            min_step_ratio: 1e-6,
            max_step_ratio: 10.0,
            target_load_factor: Some(1.0),
            max_points: 200,
            max_path_length: f64::INFINITY,
            recorded_unknowns: None,
        }
    }
}

impl ArcLengthOptions {
    /// Checks the options (those of `newton` included).
    pub fn validate(&self, n_unknowns: usize) -> Result<(), String> {
        self.newton.validate()?;
        if !(self.psi.is_finite() && self.psi >= 0.0) {
            return Err(format!("psi must be finite and ≥ 0, got {}", self.psi));
        }
        if !(self.initial_load_increment.is_finite() && self.initial_load_increment > 0.0) {
            return Err(format!(
                "initial_load_increment must be finite and > 0, got {}",
                self.initial_load_increment
            ));
        }
        if !(self.min_step_ratio > 0.0 && self.min_step_ratio <= 1.0) {
            return Err(format!(
                "min_step_ratio must be in (0, 1], got {}",
                self.min_step_ratio
            ));
        }
        if !(self.max_step_ratio.is_finite() && self.max_step_ratio >= 1.0) {
            return Err(format!(
                "max_step_ratio must be finite and ≥ 1, got {}",
                self.max_step_ratio
            ));
        }
        if let Some(t) = self.target_load_factor.filter(|t| !t.is_finite()) {
            return Err(format!("target_load_factor must be finite, got {t}"));
        }
        if self.max_points == 0 {
            return Err("max_points must be ≥ 1".into());
        }
        if self.max_path_length.is_nan() || self.max_path_length <= 0.0 {
            return Err(format!(
                "max_path_length must be > 0, got {}",
                self.max_path_length
            ));
        }
        if let Some(i) = self
            .recorded_unknowns
            .iter()
            .flatten()
            .find(|&&i| i >= n_unknowns)
        {
            return Err(format!(
                "recorded unknown {i} does not exist (the system has {n_unknowns} unknowns)"
            ));
        }
        Ok(())
    }
}

/// One converged point of the path.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PathPoint {
    /// Load factor `λ`.
    pub load_factor: f64,
    /// Summed arc length from the start (constraint units, `√energy`).
    pub arc_length: f64,
    /// `dλ/ds` of the path's unit tangent at the point (its sign gives the direction of
    /// travel; it vanishes at a limit point).
    pub load_slope: f64,
    /// The recorded unknowns ([`ArcLengthOptions::recorded_unknowns`]).
    pub unknowns: Vec<f64>,
    /// Corrections applied to reach it (0 for the start).
    pub iterations: usize,
    /// Negative pivots of the tangent's `LDLᵀ` at the point (= negative eigenvalues;
    /// `None` when `LU` was used).
    pub negative_pivots: Option<usize>,
    /// `‖W r‖₂ / s(λ)` at the point (at an unloaded reference start: `‖W r‖₂ / ‖W F_ext‖₂`,
    /// the round-off of the reference state against the load).
    pub relative_residual: f64,
}

/// A limit point (extremum of `λ` along the path), see [`EquilibriumPath::limit_points`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LimitPoint {
    /// Estimated extreme load factor.
    pub load_factor: f64,
    /// Estimated arc length at the extremum.
    pub arc_length: f64,
    /// Whether `λ` has a maximum (snap-through load) rather than a minimum there.
    pub maximum: bool,
}

/// Why a continuation stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// The target load factor was reached (the last point lies on it).
    TargetLoadFactor,
    /// [`ArcLengthOptions::max_points`] converged points.
    MaxPoints,
    /// [`ArcLengthOptions::max_path_length`] reached.
    MaxPathLength,
}

/// The traced equilibrium path.
#[derive(Clone, Debug, PartialEq)]
pub struct EquilibriumPath {
    /// The indices of [`PathPoint::unknowns`].
    pub recorded_unknowns: Vec<usize>,
    /// Converged points in order, the start (reference state, `λ = 0`) first.
    pub points: Vec<PathPoint>,
    /// All unknowns at the last point.
    pub unknowns: Vec<f64>,
    /// Why it stopped (`None` inside an error).
    pub stop: Option<StopReason>,
    /// `Δs₀`.
    pub initial_arc_length: f64,
    /// Step attempts, converged or not.
    pub attempts: usize,
    /// Failed attempts retried with a smaller `Δs`.
    pub cutbacks: usize,
    /// Corrections over all attempts.
    pub total_iterations: usize,
    /// Linear solver counters.
    pub linear: LinearSolverStats,
}

impl EquilibriumPath {
    /// The limit points along the path: wherever the load slope `dλ/ds` of the unit
    /// tangent changes sign between consecutive points, the extremum of the cubic Hermite
    /// interpolant of `λ(s)` through their values and slopes (error of fourth order in
    /// the step).
    pub fn limit_points(&self) -> Vec<LimitPoint> {
        self.points
            .windows(2)
            .filter(|w| w[0].load_slope * w[1].load_slope < 0.0)
            .map(|w| {
                let (s0, l0, m0) = (w[0].arc_length, w[0].load_factor, w[0].load_slope);
                let (l1, m1) = (w[1].load_factor, w[1].load_slope);
                let h = w[1].arc_length - s0;
                // λ(t) = h00 l0 + h10 h m0 + h01 l1 + h11 h m1, t = (s − s0) / h.
                let lam = |t: f64| {
                    let (t2, t3) = (t * t, t * t * t);
                    (2.0 * t3 - 3.0 * t2 + 1.0) * l0
                        + (t3 - 2.0 * t2 + t) * h * m0
                        + (3.0 * t2 - 2.0 * t3) * l1
                        + (t3 - t2) * h * m1
                };
                let slope = |t: f64| {
                    6.0 * (t * t - t) * (l0 - l1)
                        + (3.0 * t * t - 4.0 * t + 1.0) * h * m0
                        + (3.0 * t * t - 2.0 * t) * h * m1
                };
                // slope(0) = h m0 and slope(1) = h m1 have opposite signs: bisection.
                let (mut a, mut b) = (0.0, 1.0);
                for _ in 0..60 {
                    let c = 0.5 * (a + b);
                    if slope(c) * m0 > 0.0 {
                        a = c;
                    } else {
                        b = c;
                    }
                }
                let t = 0.5 * (a + b);
                LimitPoint {
                    load_factor: lam(t),
                    arc_length: s0 + t * h,
                    maximum: m0 > 0.0,
                }
            })
            .collect()
    }
}

/// A failed continuation, with the path traced so far.
#[derive(Clone, Debug, PartialEq)]
pub struct ArcLengthError {
    /// What happened (for a cut below the minimum: [`SolveErrorKind::StepBelowMinimum`]
    /// with the step as a fraction of `Δs₀`).
    pub kind: SolveErrorKind,
    /// The converged part of the path.
    pub path: EquilibriumPath,
}

impl fmt::Display for ArcLengthError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let lam = self.path.points.last().map_or(0.0, |p| p.load_factor);
        write!(
            f,
            "arc-length continuation: {} (after {} converged points, last load factor {lam})",
            self.kind,
            self.path.points.len()
        )
    }
}

impl std::error::Error for ArcLengthError {}

/// The constraint of one corrector.
#[derive(Clone, Copy)]
enum Constraint {
    /// `g = ‖Δu‖²_D + ψ² Δλ² ‖F‖²_W − Δs²`.
    Arc { ds: f64 },
    /// `λ = target` (the step landing on the target load factor).
    Load { target: f64 },
}

struct Converged {
    iterations: usize,
    relative_residual: f64,
}

struct Tracer<'a> {
    system: &'a dyn StaticSystem,
    opt: &'a ArcLengthOptions,
    solver: SparseSymmetricSolver,
    /// `Wᵢ = |K⁰ᵢᵢ|^{-1/2}`.
    w: Vec<f64>,
    /// `F_ext = r(u, 0) − r(u, 1)`.
    f_ext: Vec<f64>,
    f_ext_w: f64,
    f0_w: f64,
    u_ref: Vec<f64>,
    r: Vec<f64>,
    k: Vec<f64>,
    neg_r: Vec<f64>,
    a: Vec<f64>,
    b: Vec<f64>,
    total_iterations: usize,
}

impl Tracer<'_> {
    /// `‖x‖²_D = Σ xᵢ² / Wᵢ²`.
    fn d_dot(&self, x: &[f64], y: &[f64]) -> f64 {
        x.iter()
            .zip(y)
            .zip(&self.w)
            .map(|((a, b), s)| a * b / (s * s))
            .sum()
    }

    /// The unit tangent of the path at a converged point, with the tangent's current
    /// factorization there: `K_T b = F_ext`, `(tu, tl) = ±(b, 1) / √(‖b‖²_D + ψ² ‖F‖²_W)`,
    /// the sign making it point along the increment `previous = (Δu, Δλ)` that reached
    /// the point (or towards `direction` of `λ` at the start). Returns `tl = dλ/ds`.
    fn unit_tangent(
        &mut self,
        psi2f2: f64,
        previous: Option<(&[f64], f64)>,
        direction: f64,
        tu: &mut [f64],
    ) -> Result<f64, SolveErrorKind> {
        self.solver.solve(&self.f_ext, &mut self.b).map_err(linear_kind)?;
        let len = (self.d_dot(&self.b, &self.b) + psi2f2).sqrt();
        let along = match previous {
            None => direction,
            Some((du, dl)) => self.d_dot(&self.b, du) + psi2f2 * dl,
        };
        let tl = if along < 0.0 { -1.0 } else { 1.0 } / len;
        for (x, b) in tu.iter_mut().zip(&self.b) {
            *x = tl * b;
        }
        if !tl.is_finite() || tu.iter().any(|x| !x.is_finite()) {
            return Err(SolveErrorKind::NonFinite(
                "the path's tangent at a converged point".into(),
            ));
        }
        Ok(tl)
    }

    /// Corrector iterations from the predicted `(u, λ)` (updated in place), with the
    /// increments `(du, dl)` from the last converged point.
    fn correct(
        &mut self,
        constraint: Constraint,
        u: &mut [f64],
        lambda: &mut f64,
        du: &mut [f64],
        dl: &mut f64,
    ) -> Result<Converged, SolveErrorKind> {
        let nopt = &self.opt.newton;
        let psi2f2 = self.opt.psi * self.opt.psi * self.f_ext_w * self.f_ext_w;
        let mut wr0 = f64::NAN;
        for k in 0..=nopt.max_iterations {
            self.system
                .residual_and_tangent(u, *lambda, &mut self.r, &mut self.k)
                .map_err(|e| SolveErrorKind::Element(e.message))?;
            let rnorm = norm(&self.r);
            if !rnorm.is_finite() {
                return Err(SolveErrorKind::NonFinite(format!(
                    "residual norm at corrector iteration {k} (λ = {lambda})"
                )));
            }
            let wr = wnorm(&self.r, &self.w);
            let scale = lambda.abs() * self.f_ext_w + self.f0_w;
            let rel_r = relative(wr, scale);
            let res_ok = wr <= nopt.residual_tolerance * scale
                || (nopt.absolute_residual_tolerance > 0.0 && rnorm <= nopt.absolute_residual_tolerance);
            if k == 0 {
                wr0 = wr;
            } else if wr > nopt.divergence_factor * wr0.max(nopt.residual_tolerance * scale) {
                return Err(SolveErrorKind::Diverged { residual_norm: rnorm });
            }
            // Bordered solve: K a = −r, K b = F_ext, δu = a + δλ b.
            for (n, r) in self.neg_r.iter_mut().zip(&self.r) {
                *n = -r;
            }
            self.solver.factorize(&self.k).map_err(linear_kind)?;
            self.solver.solve(&self.neg_r, &mut self.a).map_err(linear_kind)?;
            let dlam = match constraint {
                Constraint::Load { .. } => 0.0,
                Constraint::Arc { ds } => {
                    self.solver.solve(&self.f_ext, &mut self.b).map_err(linear_kind)?;
                    let g = self.d_dot(du, du) + psi2f2 * *dl * *dl - ds * ds;
                    let den = 2.0 * self.d_dot(du, &self.b) + 2.0 * psi2f2 * *dl;
                    let num = g + 2.0 * self.d_dot(du, &self.a);
                    if den == 0.0 || !den.is_finite() {
                        return Err(SolveErrorKind::LinearSolver(format!(
                            "the arc-length constraint's derivative along the tangent vanishes at \
                             corrector iteration {k} (λ = {lambda})"
                        )));
                    }
                    -num / den
                }
            };
            for (ai, bi) in self.a.iter_mut().zip(&self.b) {
                if dlam != 0.0 {
                    *ai += dlam * bi;
                }
            }
            let dnorm = norm(&self.a);
            if !(dnorm.is_finite() && dlam.is_finite()) {
                return Err(SolveErrorKind::NonFinite(format!(
                    "correction at corrector iteration {k}"
                )));
            }
            let disp_w = u
                .iter()
                .zip(&self.u_ref)
                .zip(&self.w)
                .map(|((x, y), s)| ((x - y) / s) * ((x - y) / s))
                .sum::<f64>()
                .sqrt();
            let dnorm_w = wnorm_inv(&self.a, &self.w);
            let inc_ok = dnorm_w <= nopt.increment_tolerance * disp_w
                || (nopt.absolute_increment_tolerance > 0.0 && dnorm <= nopt.absolute_increment_tolerance);
            let converged = match nopt.convergence {
                ConvergenceCriterion::Both => res_ok && inc_ok,
                ConvergenceCriterion::Residual => res_ok,
                ConvergenceCriterion::Increment => inc_ok,
                ConvergenceCriterion::Either => res_ok || inc_ok,
            };
            if converged {
                return Ok(Converged {
                    iterations: k,
                    relative_residual: rel_r,
                });
            }
            if k == nopt.max_iterations {
                return Err(SolveErrorKind::MaxIterations {
                    iterations: k,
                    residual_norm: rnorm,
                });
            }
            self.total_iterations += 1;
            for ((ui, di), c) in u.iter_mut().zip(du.iter_mut()).zip(&self.a) {
                *ui += c;
                *di += c;
            }
            *lambda += dlam;
            *dl += dlam;
            if let Constraint::Load { target } = constraint {
                *lambda = target;
            }
        }
        unreachable!("the corrector loop returns at k == max_iterations")
    }
}

/// Traces the equilibrium path of `system` from its reference state (`λ = 0`) by
/// arc-length continuation. See the [module docs](self).
#[allow(clippy::result_large_err)]
pub fn solve_arc_length(
    system: &dyn StaticSystem,
    options: &ArcLengthOptions,
) -> Result<EquilibriumPath, ArcLengthError> {
    let n = system.n_unknowns();
    let mut u = system.initial_unknowns();
    let recorded: Vec<usize> = options
        .recorded_unknowns
        .clone()
        .unwrap_or_else(|| (0..n).collect());
    let mut path = EquilibriumPath {
        recorded_unknowns: recorded.clone(),
        points: Vec::new(),
        unknowns: u.clone(),
        stop: None,
        initial_arc_length: f64::NAN,
        attempts: 0,
        cutbacks: 0,
        total_iterations: 0,
        linear: LinearSolverStats::default(),
    };
    let fail = |kind: SolveErrorKind, path: EquilibriumPath| Err(ArcLengthError { kind, path });
    if let Err(m) = options.validate(n) {
        return fail(SolveErrorKind::InvalidInput(m), path);
    }
    if n == 0 || u.len() != n || system.pattern().n != n {
        let m = format!(
            "n_unknowns = {n}, initial_unknowns has {}, pattern has {} (and there must be unknowns)",
            u.len(),
            system.pattern().n
        );
        return fail(SolveErrorKind::InvalidInput(m), path);
    }
    if let Some(i) = u.iter().position(|v| !v.is_finite()) {
        return fail(
            SolveErrorKind::InvalidInput(format!("initial unknown {i} is not finite")),
            path,
        );
    }
    let pattern = system.pattern();
    let Some(diag_pos) = (0..n).map(|i| pattern.find(i, i)).collect::<Option<Vec<usize>>>() else {
        let m = "the tangent's pattern lacks a diagonal entry".to_string();
        return fail(SolveErrorKind::InvalidInput(m), path);
    };
    let solver = match SparseSymmetricSolver::new(
        pattern,
        crate::linear::options_for(system, &options.newton.linear),
    ) {
        Ok(s) => s,
        Err(e) => return fail(linear_kind(e), path),
    };
    // Loads at the reference: F₀ = −r(u_ref, 0), F_ext = r(u_ref, 0) − r(u_ref, 1).
    let mut f0 = vec![0.0; n];
    let mut f_ext = vec![0.0; n];
    if let Err(e) = system
        .residual(&u, 0.0, &mut f0)
        .and_then(|_| system.residual(&u, 1.0, &mut f_ext))
    {
        return fail(SolveErrorKind::Element(e.message), path);
    }
    for (f, r0) in f_ext.iter_mut().zip(&f0) {
        *f = r0 - *f;
    }
    if f0.iter().chain(&f_ext).any(|v| !v.is_finite()) {
        let m = "the residual at the reference state is not finite".to_string();
        return fail(SolveErrorKind::NonFinite(m), path);
    }
    let mut k = vec![0.0; pattern.nnz()];
    let mut r = vec![0.0; n];
    if let Err(e) = system.residual_and_tangent(&u, 0.0, &mut r, &mut k) {
        return fail(SolveErrorKind::Element(e.message), path);
    }
    let d: Vec<f64> = diag_pos.iter().map(|&p| k[p].abs()).collect();
    let good: Vec<f64> = d.iter().copied().filter(|x| *x > 0.0 && x.is_finite()).collect();
    let fallback = if good.is_empty() {
        1.0
    } else {
        good.iter().sum::<f64>() / good.len() as f64
    };
    let w: Vec<f64> = d
        .iter()
        .map(|&x| 1.0 / if x > 0.0 && x.is_finite() { x } else { fallback }.sqrt())
        .collect();
    let f_ext_w = wnorm(&f_ext, &w);
    if f_ext_w == 0.0 {
        let m = "the external load F_ext is zero: there is no load factor to continue in".to_string();
        return fail(SolveErrorKind::InvalidInput(m), path);
    }
    let mut t = Tracer {
        system,
        opt: options,
        solver,
        f0_w: wnorm(&f0, &w),
        f_ext_w,
        w,
        f_ext,
        u_ref: u.clone(),
        r,
        k,
        neg_r: vec![0.0; n],
        a: vec![0.0; n],
        b: vec![0.0; n],
        total_iterations: 0,
    };
    let record = |u: &[f64]| recorded.iter().map(|&i| u[i]).collect::<Vec<f64>>();
    let finish = |mut path: EquilibriumPath, t: &Tracer, u: &[f64]| {
        path.unknowns = u.to_vec();
        path.total_iterations = t.total_iterations;
        path.linear = t.solver.stats().clone();
        path
    };

    // The start: the reference state when it is in equilibrium at λ = 0 (its residual,
    // round-off of the reference geometry, is negligible against the external load);
    // otherwise (dead loads, prescribed motion) Newton's iterations from it at λ = 0.
    let mut lambda = 0.0;
    let start_residual = relative(wnorm(&t.r, &t.w), f_ext_w);
    let start = if start_residual <= options.newton.residual_tolerance {
        if let Err(e) = t.solver.factorize(&t.k) {
            return fail(linear_kind(e), finish(path, &t, &u));
        }
        Converged {
            iterations: 0,
            relative_residual: start_residual,
        }
    } else {
        let (mut du, mut dl) = (vec![0.0; n], 0.0);
        match t.correct(
            Constraint::Load { target: 0.0 },
            &mut u,
            &mut lambda,
            &mut du,
            &mut dl,
        ) {
            Ok(c) => c,
            Err(kind) => return fail(kind, finish(path, &t, &u)),
        }
    };
    path.points.push(PathPoint {
        load_factor: lambda,
        arc_length: 0.0,
        load_slope: f64::NAN,
        unknowns: record(&u),
        iterations: start.iterations,
        negative_pivots: t.solver.negative_pivots(),
        relative_residual: start.relative_residual,
    });
    let psi2f2 = options.psi * options.psi * f_ext_w * f_ext_w;
    let direction = options
        .target_load_factor
        .map_or(1.0, |x| if x < 0.0 { -1.0 } else { 1.0 });
    // The unit tangent (tu, tl) at the start, and Δs₀ from the first load increment.
    let mut tu = vec![0.0; n];
    let tl = match t.unit_tangent(psi2f2, None, direction, &mut tu) {
        Ok(v) => v,
        Err(kind) => return fail(kind, finish(path, &t, &u)),
    };
    path.points[0].load_slope = tl;
    let mut tl = tl;
    let ds0 = options.initial_load_increment / tl.abs();
    path.initial_arc_length = ds0;
    let mut ds = ds0;
    let mut s_total = 0.0;
    let st = &options.newton.stepping;
    let (mut u_trial, mut du_step) = (u.clone(), vec![0.0; n]);
    let mut land = false;
    loop {
        if path.attempts >= st.max_steps {
            let kind = SolveErrorKind::MaxSteps { steps: path.attempts };
            return fail(kind, finish(path, &t, &u));
        }
        path.attempts += 1;
        // Predictor along the unit tangent at the converged point.
        let mut dl_step = ds * tl;
        for (p, x) in du_step.iter_mut().zip(&tu) {
            *p = ds * x;
        }
        // Would the step cross the target load factor (predicted, or as the last attempt
        // converged)? Then land on it by a load-controlled step instead.
        let crosses = |tg: f64, dl: f64| tg != lambda && (tg - lambda) * (tg - lambda - dl) <= 0.0;
        let crossing = options
            .target_load_factor
            .filter(|&tg| dl_step != 0.0 && (land || crosses(tg, dl_step)));
        land = false;
        let constraint = match crossing {
            Some(target) => {
                let f = (target - lambda) / dl_step;
                du_step.iter_mut().for_each(|p| *p *= f);
                dl_step = target - lambda;
                Constraint::Load { target }
            }
            None => Constraint::Arc { ds },
        };
        for ((ut, uc), p) in u_trial.iter_mut().zip(&u).zip(&du_step) {
            *ut = uc + p;
        }
        let mut lam_trial = lambda + dl_step;
        match t.correct(
            constraint,
            &mut u_trial,
            &mut lam_trial,
            &mut du_step,
            &mut dl_step,
        ) {
            Ok(_)
                if crossing.is_none()
                    && options.target_load_factor.is_some_and(|tg| crosses(tg, dl_step)) =>
            {
                land = true;
            }
            Ok(c) => {
                // The corrector factorized at the converged state before testing it: the
                // tangent there costs one more solve.
                let negative_pivots = t.solver.negative_pivots();
                tl = match t.unit_tangent(psi2f2, Some((&du_step, dl_step)), direction, &mut tu) {
                    Ok(v) => v,
                    Err(kind) => return fail(kind, finish(path, &t, &u)),
                };
                s_total += (t.d_dot(&du_step, &du_step) + psi2f2 * dl_step * dl_step).sqrt();
                u.copy_from_slice(&u_trial);
                lambda = lam_trial;
                path.points.push(PathPoint {
                    load_factor: lambda,
                    arc_length: s_total,
                    load_slope: tl,
                    unknowns: record(&u),
                    iterations: c.iterations,
                    negative_pivots,
                    relative_residual: c.relative_residual,
                });
                let stop = if crossing.is_some() {
                    Some(StopReason::TargetLoadFactor)
                } else if path.points.len() > options.max_points {
                    Some(StopReason::MaxPoints)
                } else if s_total >= options.max_path_length * ds0 {
                    Some(StopReason::MaxPathLength)
                } else {
                    None
                };
                if stop.is_some() {
                    path.stop = stop;
                    return Ok(finish(path, &t, &u));
                }
                let factor = if c.iterations <= st.fast_iterations {
                    st.growth_factor
                } else {
                    (st.target_iterations as f64 / c.iterations as f64)
                        .sqrt()
                        .clamp(st.cut_factor, st.growth_factor)
                };
                ds = (ds * factor).clamp(options.min_step_ratio * ds0, options.max_step_ratio * ds0);
            }
            Err(kind) => {
                path.cutbacks += 1;
                let next = ds * st.cut_factor;
                if next < options.min_step_ratio * ds0 {
                    let kind = SolveErrorKind::StepBelowMinimum {
                        step: next / ds0,
                        cause: Box::new(kind),
                    };
                    return fail(kind, finish(path, &t, &u));
                }
                ds = next;
            }
        }
    }
}
