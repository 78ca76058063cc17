//! Load-controlled equilibrium paths: the states at given load levels, each solve starting
//! from the previous one.
//!
//! [`solve_static`](crate::solve_static) goes from the reference state to `λ = 1`, taking whatever load steps its
//! adaptive stepping chooses. A path through the levels `0 < λ₁ < λ₂ < … ≤ 1` (the tabulated
//! levels of a benchmark, say) is a sequence of such solves on [`LoadSegment`]s: the system
//! seen between two levels, starting from the state converged at the lower one, with
//! `r_seg(u, μ) = r(u, λ_a + μ (λ_b − λ_a))`. Each segment keeps the adaptive stepping,
//! exact tangents and convergence tests of [`NewtonOptions`]. Loads whose generalized forces
//! depend on the configuration (moments at large rotation) are evaluated in the current
//! state at every level, so the path is the same as one solve's converged steps would be.

use ancf_core::system::{AssemblyTimings, SparsityPattern, StaticSystem, SystemError};

use crate::linear::{options_for, SparseSymmetricSolver};
use crate::newton::{linear_kind, solve_static_with_solver, NewtonOptions, SolveError, SolveReport};

/// `system` between the load factors `from` and `to`, starting from `start` (see the
/// [module docs](self)): its load factor `μ ∈ [0, 1]` maps to `from + μ (to − from)`.
pub struct LoadSegment<'a> {
    /// The full system.
    pub system: &'a dyn StaticSystem,
    /// Converged unknowns at `from`.
    pub start: &'a [f64],
    /// Load factor at `μ = 0`.
    pub from: f64,
    /// Load factor at `μ = 1`.
    pub to: f64,
}

impl LoadSegment<'_> {
    fn lambda(&self, mu: f64) -> f64 {
        self.from + mu * (self.to - self.from)
    }
}

impl StaticSystem for LoadSegment<'_> {
    fn n_unknowns(&self) -> usize {
        self.system.n_unknowns()
    }
    fn pattern(&self) -> &SparsityPattern {
        self.system.pattern()
    }
    fn initial_unknowns(&self) -> Vec<f64> {
        self.start.to_vec()
    }
    fn residual(&self, u: &[f64], mu: f64, r: &mut [f64]) -> Result<(), SystemError> {
        self.system.residual(u, self.lambda(mu), r)
    }
    fn residual_and_tangent(
        &self,
        u: &[f64],
        mu: f64,
        r: &mut [f64],
        k_values: &mut [f64],
    ) -> Result<AssemblyTimings, SystemError> {
        self.system.residual_and_tangent(u, self.lambda(mu), r, k_values)
    }
    fn energy(&self, u: &[f64]) -> Result<f64, SystemError> {
        self.system.energy(u)
    }
    fn load_norm(&self) -> f64 {
        self.system.load_norm()
    }
    fn tangent_is_symmetric(&self) -> bool {
        self.system.tangent_is_symmetric()
    }
    fn tangent_depends_on_load_factor(&self) -> bool {
        self.system.tangent_depends_on_load_factor()
    }
}

/// One converged level of a path.
#[derive(Clone, Debug, PartialEq)]
pub struct LevelState {
    /// The load factor.
    pub load_factor: f64,
    /// The converged unknowns.
    pub unknowns: Vec<f64>,
    /// The solve from the previous level.
    pub report: SolveReport,
}

/// Why a path stopped, with the levels converged before.
#[derive(Clone, Debug, PartialEq)]
pub struct LevelsError {
    /// The converged levels.
    pub points: Vec<LevelState>,
    /// The failed solve (its load factors are those of the segment, `μ ∈ [0, 1]`).
    pub error: SolveError,
}

/// The equilibrium states at `levels` (increasing, in `(0, 1]`), each solved by
/// [`crate::solve_static`] on the [`LoadSegment`] from the previous level (the reference
/// state for the first), all with one linear solver (one symbolic analysis).
///
/// # Errors
/// Levels not increasing or outside `(0, 1]` (an `InvalidInput` error with no points), or
/// the first segment whose solve failed, with the levels converged before it.
#[allow(clippy::result_large_err)]
pub fn solve_load_levels(
    system: &dyn StaticSystem,
    options: &NewtonOptions,
    levels: &[f64],
) -> Result<Vec<LevelState>, LevelsError> {
    let mut points: Vec<LevelState> = Vec::with_capacity(levels.len());
    let early = |kind| LevelsError {
        points: Vec::new(),
        error: SolveError {
            kind,
            last_converged_load_factor: 0.0,
            last_converged_unknowns: system.initial_unknowns(),
            report: SolveReport::default(),
            unknowns: Vec::new(),
        },
    };
    let bad = levels
        .iter()
        .enumerate()
        .find(|(i, &l)| !(l > 0.0 && l <= 1.0) || (*i > 0 && l <= levels[i - 1]));
    if let Some((i, l)) = bad {
        return Err(early(crate::newton::SolveErrorKind::InvalidInput(format!(
            "load level {i} = {l}: levels must increase within (0, 1]"
        ))));
    }
    let mut solver = SparseSymmetricSolver::new(system.pattern(), options_for(system, &options.linear))
        .map_err(|e| early(linear_kind(e)))?;
    let mut u = system.initial_unknowns();
    let mut from = 0.0;
    for &to in levels {
        let segment = LoadSegment {
            system,
            start: &u,
            from,
            to,
        };
        match solve_static_with_solver(&segment, options, &mut solver, None) {
            Ok(s) => {
                u = s.unknowns.clone();
                points.push(LevelState {
                    load_factor: to,
                    unknowns: s.unknowns,
                    report: s.report,
                });
                from = to;
            }
            Err(error) => return Err(LevelsError { points, error }),
        }
    }
    Ok(points)
}
