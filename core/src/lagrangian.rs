//! Systems whose kinetic energy depends on the coordinates (Lagrange's equations).
//!
//! Conventional ANCF elements have the constant mass matrix of [`crate::system::InertialSystem`].
//! Elements whose shape functions move with the generalized coordinates — the ALE-ANCF
//! plate of thesis Section 7, whose nodes travel through the material — have a
//! configuration-dependent mass matrix `M(q)` and an inertia force quadratic in the
//! velocities (thesis eq. 7.34–7.36):
//!
//! ```text
//! R(q, q̇, q̈, t) = M(q) q̈ + Q_p(q, q̇) + Q_e(q) − Q_f(t) = −Φ_qᵀ λ,     Φ(q, t) = 0   (7.35)
//! ```
//!
//! A [`LagrangianSystem`] gives `R` over its unknowns (fixed coordinates eliminated) and its
//! three Jacobians `∂R/∂q`, `∂R/∂q̇`, `∂R/∂q̈ = M(q)`, dense: such models are small (the
//! thesis's moving-node plate has 87 coordinates). The solvers crate integrates them
//! (`ancf_solvers::lagrangian`). Constraints are the library's
//! [`crate::constraint::ConstraintEquations`] over the unknowns' indices, e.g.
//! [`PrescribedCoordinate`] for the motion of a material coordinate (thesis eq. 7.37).

use crate::constraint::{ConstraintEquations, TimeFunction};
use crate::scalar::{c, Scalar};
use crate::system::SystemError;

/// Generalized forces `R(q, q̇, q̈, t)` of a system with coordinate-dependent inertia, over
/// its unknowns (see the module docs).
pub trait LagrangianSystem: Send + Sync {
    /// Number of unknowns.
    fn n_unknowns(&self) -> usize;
    /// The unknowns of the reference configuration.
    fn initial_unknowns(&self) -> Vec<f64>;
    /// `R(q, q̇, q̈, t)` (overwrites `r`). Returns the force scale `‖M q̈ + Q_p‖ + ‖Q_e‖ +
    /// ‖Q_f‖` a relative residual tolerance refers to.
    fn residual(&self, q: &[f64], v: &[f64], a: &[f64], t: f64, r: &mut [f64]) -> Result<f64, SystemError>;
    /// `R` and its Jacobians `k = ∂R/∂q`, `c = ∂R/∂q̇`, `m = ∂R/∂q̈` (row-major
    /// `n × n`, overwritten). Returns the force scale of [`LagrangianSystem::residual`].
    #[allow(clippy::too_many_arguments)]
    fn residual_jacobians(
        &self,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        t: f64,
        r: &mut [f64],
        k: &mut [f64],
        c: &mut [f64],
        m: &mut [f64],
    ) -> Result<f64, SystemError>;
    /// Kinetic energy `T(q, q̇)`.
    fn kinetic_energy(&self, q: &[f64], v: &[f64]) -> Result<f64, SystemError>;
    /// Elastic (strain) energy `U(q)`.
    fn strain_energy(&self, q: &[f64]) -> Result<f64, SystemError>;
}

/// One unknown follows a function of time: `Φ = q_k − (q_k⁰ + f(t))` (thesis eq. 7.37,
/// where `f(t) = v t` moves a material coordinate at the speed `v`).
pub struct PrescribedCoordinate {
    name: String,
    coords: [usize; 1],
    start: f64,
    motion: TimeFunction,
}

impl PrescribedCoordinate {
    /// Unknown `index` follows `start + motion(t)`; `name` says what it is (for messages).
    pub fn new(name: impl Into<String>, index: usize, start: f64, motion: TimeFunction) -> Self {
        Self {
            name: name.into(),
            coords: [index],
            start,
            motion,
        }
    }
}

impl ConstraintEquations for PrescribedCoordinate {
    fn name(&self) -> String {
        format!("prescribed motion of {}", self.name)
    }
    fn coordinates(&self) -> &[usize] {
        &self.coords
    }
    fn n_equations(&self) -> usize {
        1
    }
    fn is_linear(&self) -> bool {
        true
    }
    fn equations<D: Scalar>(&self, x: &[D], t: f64, phi: &mut [D]) {
        phi[0] = x[0] - c::<D>(self.start + (self.motion)(t));
    }
}
