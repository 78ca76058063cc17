//! The interface between assembled models and solvers.
//!
//! A solver crate sees a model only through [`StaticSystem`]: unknowns `u` (the free
//! coordinates), the residual `r(u, λ) = Q_int(u) − λ F_ext − F_dead` at load factor `λ`
//! (`F_ext` depends on `u` for configuration-dependent loads, [`crate::load`], and is
//! constant otherwise), and its exact tangent `K(u) = ∂r/∂u` on a sparsity pattern built once. Prescribed and
//! fixed coordinates are eliminated by the model, so `K` is square in the unknowns.

use std::fmt;

/// A compressed sparse row pattern of a square symmetric matrix (both triangles stored,
/// column indices sorted within each row).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct SparsityPattern {
    /// Matrix dimension.
    pub n: usize,
    /// Start of each row in `col_idx` (`n + 1` entries).
    pub row_ptr: Vec<usize>,
    /// Column indices, sorted within each row.
    pub col_idx: Vec<usize>,
}

impl SparsityPattern {
    /// Number of stored entries.
    pub fn nnz(&self) -> usize {
        self.col_idx.len()
    }

    /// Position of entry `(i, j)` in the value array, if it is in the pattern.
    pub fn find(&self, i: usize, j: usize) -> Option<usize> {
        let row = &self.col_idx[self.row_ptr[i]..self.row_ptr[i + 1]];
        row.binary_search(&j).ok().map(|k| self.row_ptr[i] + k)
    }
}

/// An error evaluating a model, naming the element and the cause.
#[derive(Clone, Debug, PartialEq)]
pub struct SystemError {
    /// What failed, and in which element.
    pub message: String,
}

impl fmt::Display for SystemError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for SystemError {}

/// Timings of one assembly, in seconds.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AssemblyTimings {
    /// Element evaluation (forces and tangents), summed over threads and divided by the
    /// number of threads: wall-clock share.
    pub element_seconds: f64,
    /// Scatter into the global vectors and matrix.
    pub scatter_seconds: f64,
}

/// A nonlinear static problem in the unknowns `u`.
pub trait StaticSystem: Sync {
    /// Number of unknowns.
    fn n_unknowns(&self) -> usize;

    /// The tangent's sparsity pattern (built once).
    fn pattern(&self) -> &SparsityPattern;

    /// The unknowns of the reference (undeformed) configuration: Newton's start at `λ = 0`.
    fn initial_unknowns(&self) -> Vec<f64>;

    /// Residual `r(u, λ)` (overwrites `r`).
    fn residual(&self, u: &[f64], lambda: f64, r: &mut [f64]) -> Result<(), SystemError>;

    /// Residual and tangent values in pattern order (overwrites both).
    fn residual_and_tangent(
        &self,
        u: &[f64],
        lambda: f64,
        r: &mut [f64],
        k_values: &mut [f64],
    ) -> Result<AssemblyTimings, SystemError>;

    /// Elastic energy at `u`.
    fn energy(&self, u: &[f64]) -> Result<f64, SystemError>;

    /// A norm of the external load at `λ = 1`, for relative residual tolerances.
    fn load_norm(&self) -> f64;

    /// Whether the tangent is symmetric (default `true`). A load without a potential (a
    /// follower moment, [`crate::load::ConfigurationLoad`]) makes it non-symmetric: solvers
    /// must then not factorize one triangle only.
    fn tangent_is_symmetric(&self) -> bool {
        true
    }

    /// Whether the tangent `∂r/∂u (u, λ)` depends on the load factor `λ` (default `true`,
    /// the safe answer). It does not when every load is dead (`r = Q_int(u) − λ F − F₀`):
    /// then the tangent at a converged state is also the tangent of the next load step's
    /// first iteration, and a Newton solver may reuse its factorization.
    fn tangent_depends_on_load_factor(&self) -> bool {
        true
    }
}

/// A model with inertia: the constant ANCF mass matrix in the unknowns.
///
/// In the absolute nodal coordinate formulation the kinetic energy is
/// `T = ½ q̇ᵀ M q̇` with the constant element mass matrix `M = m ⊗ I₃`,
/// `m_IJ = ρ ∫_V N_I N_J dV` (thesis eq. 6.13), so a dynamic or modal solver needs `M`
/// once; a static solver never asks for it. `M` couples unknowns of the same element only,
/// so its entries lie in the tangent's [`SparsityPattern`].
pub trait InertialSystem: StaticSystem {
    /// Mass matrix values in pattern order (overwrites `m_values`), for mass density
    /// `density` [kg/m³]: the rows and columns of the unknowns of `M = m ⊗ I₃`.
    fn mass_values(&self, density: f64, m_values: &mut [f64]) -> Result<(), SystemError>;

    /// The residual of the energy–momentum scheme's step `u₀ → u₁`: the discrete gradient
    /// `Q̄(u₀, u₁)` of the strain energy with numerical dissipation `chi`
    /// (`Q̄ · (u₁ − u₀) = W(u₁) − W(u₀) + chi ΔA·(∇ψ(A₁) − ∇ψ(A₀))` summed over the
    /// integration points, no net force or torque; `ancf_core::term`'s discrete-gradient
    /// module) minus the dead loads at `lambda` (`r = Q̄ − λ Q_f − Q₀`, overwritten), and if
    /// asked its tangent `∂r/∂u₁` in pattern order (overwritten; non-symmetric). The default:
    /// an error, the system has no discrete gradient.
    fn discrete_gradient(
        &self,
        u0: &[f64],
        u1: &[f64],
        chi: f64,
        lambda: f64,
        r: &mut [f64],
        k_values: Option<&mut [f64]>,
    ) -> Result<(), SystemError> {
        let _ = (u0, u1, chi, lambda, r, k_values);
        Err(SystemError {
            message: "the system has no energy–momentum discrete gradient".into(),
        })
    }
}
