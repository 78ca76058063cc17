//! Natural frequencies and mode shapes: the generalized symmetric eigenproblem
//!
//! ```text
//! K(u) φ = ω² M φ,        f = ω / 2π,
//! ```
//!
//! about a state `u` (the reference configuration, or a loaded equilibrium for prestress),
//! with `K = ∂²W/∂u²` the exact tangent (forward-mode AD) and `M = m ⊗ I₃` the constant
//! ANCF mass matrix (thesis eq. 6.13), both over the free unknowns. These are the
//! eigenfrequencies of the linearized equations of motion `M ü + K u = 0` (thesis Section
//! 19.2, Tables 6–8).
//!
//! Both paths use the **spectral transformation** (shift-invert): for a shift `σ`, the
//! eigenvalues `θ = 1/(λ − σ)` of `(K − σ M)⁻¹ M` are largest for the `λ = ω²` nearest
//! `σ`, and a low eigenvalue computed this way has an absolute error of about
//! `ε (λ − σ)² / |σ|` instead of `ε λ_max` — which is what lets rigid-body modes come out
//! at `|f| ≈ 0` next to the stiff thickness modes of a shell.
//!
//! - [`EigenMethod::Dense`]: `K − σ_a M = L Lᵀ` (dense Cholesky, `σ_a` below the spectrum),
//!   the symmetric eigenproblem of `L⁻¹ M L⁻ᵀ` (faer), `φ = L⁻ᵀ y`; every mode, from which
//!   the `modes` nearest the shift are returned. For small models.
//! - [`EigenMethod::Sparse`]: block Lanczos with full `M`-orthogonalization on
//!   `(K − σ M)⁻¹ M`, the operator applied by the sparse `LDLᵀ` of
//!   [`SparseSymmetricSolver`] (one numeric factorization), Rayleigh–Ritz on the Krylov
//!   basis, a Ritz pair accepted when its residual `‖(K − σM)⁻¹ M y − θ y‖_M ≤ tol |θ|`.
//!   The converged set is then verified by Sylvester's law of inertia: the negative pivots
//!   of `K − τ M` count the eigenvalues below `τ`, so a missed (e.g. repeated) eigenvalue
//!   is detected and the iteration continued; an unverifiable or unconverged result is an
//!   error naming the cause.
//!
//! A mode with `|λ| ≤ rigid_tolerance · max_i K_ii / M_ii` is reported as a rigid-body
//! mode (`rigid = true`, frequency shown as computed, near zero).

use crate::linear::{LinearSolverError, LinearSolverOptions, SparseSymmetricSolver};
use ancf_core::system::{InertialSystem, SparsityPattern, SystemError};
use faer::{Mat, Par, Side};
use serde::{Deserialize, Serialize};
use std::fmt;
use std::time::Instant;

/// Which eigensolver to use.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EigenMethod {
    /// Dense up to `dense_limit` unknowns, sparse above (default).
    #[default]
    Auto,
    /// Dense Cholesky + symmetric eigensolver: all modes.
    Dense,
    /// Shift-invert block Lanczos on the sparse `LDLᵀ`: the modes nearest the shift.
    Sparse,
}

/// Options of [`solve_eigen`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EigenOptions {
    /// Number of modes, rigid-body modes included (a free body has six; default 10).
    pub modes: usize,
    /// Frequency (Hz) around which the modes are sought (`ω² = (2π shift)²`); omitted: the
    /// lowest modes (a shift below the spectrum is chosen automatically).
    pub shift: Option<f64>,
    /// `auto` (default), `dense` or `sparse`.
    pub method: EigenMethod,
    /// `auto` uses the dense path up to this many unknowns (default 2000).
    pub dense_limit: usize,
    /// Sparse path: relative Ritz residual `‖OP y − θ y‖_M / |θ|` accepted (default 1e-10).
    pub tolerance: f64,
    /// Sparse path: Lanczos block size (default 8; at least the largest expected
    /// multiplicity is safest, e.g. 6 rigid-body modes).
    pub block_size: usize,
    /// Sparse path: largest Krylov basis (0: automatic, `max(4 modes, modes + 20 block)`).
    pub max_subspace: usize,
    /// A mode is rigid when `|ω²| ≤ rigid_tolerance · max_i K_ii / M_ii` (default 1e-12).
    pub rigid_tolerance: f64,
}

impl Default for EigenOptions {
    fn default() -> Self {
        Self {
            modes: 10,
            shift: None,
            method: EigenMethod::Auto,
            dense_limit: 2000,
            tolerance: 1e-10,
            block_size: 8,
            max_subspace: 0,
            rigid_tolerance: 1e-12,
        }
    }
}

impl EigenOptions {
    /// Checks the values; the message names the option.
    pub fn validate(&self) -> Result<(), String> {
        if self.modes == 0 {
            return Err("modes = 0: ask for at least one mode".into());
        }
        if let Some(s) = self.shift {
            if !s.is_finite() {
                return Err(format!("shift = {s}: must be a finite frequency in Hz"));
            }
        }
        if !(self.tolerance.is_finite() && self.tolerance > 0.0 && self.tolerance < 1e-2) {
            return Err(format!("tolerance = {}: must lie in (0, 1e-2)", self.tolerance));
        }
        if self.block_size == 0 {
            return Err("block_size = 0: must be at least 1".into());
        }
        if !(self.rigid_tolerance.is_finite() && self.rigid_tolerance >= 0.0) {
            return Err(format!(
                "rigid_tolerance = {}: must be non-negative",
                self.rigid_tolerance
            ));
        }
        Ok(())
    }
}

/// One eigenpair.
#[derive(Clone, Debug, Serialize)]
pub struct Mode {
    /// `λ = ω²` [1/s²] (negative: an unstable direction of a prestressed state).
    pub omega_squared: f64,
    /// `f = sign(λ) √|λ| / 2π` (Hz).
    pub frequency: f64,
    /// Whether this is a zero-energy mode — a rigid-body mode, or a spurious mode of an
    /// under-integrated element (`|λ|` at round-off level, see
    /// [`EigenOptions::rigid_tolerance`]).
    pub rigid: bool,
    /// The normwise backward error `‖K φ − λ M φ‖₂ / ((‖K‖_∞ + |λ| ‖M‖_∞) ‖φ‖₂)`.
    pub relative_residual: f64,
    /// The mode shape over the unknowns, `φᵀ M φ = 1`.
    #[serde(skip)]
    pub shape: Vec<f64>,
}

/// The result of [`solve_eigen`].
#[derive(Clone, Debug, Serialize)]
pub struct EigenSolution {
    /// The modes, by increasing distance of `λ` from the shift (by increasing `λ` for the
    /// lowest modes).
    pub modes: Vec<Mode>,
    /// `dense` or `sparse`.
    pub method: EigenMethod,
    /// The shift `σ` of the spectral transformation [1/s²].
    pub sigma: f64,
    /// Sparse path: Krylov basis size at convergence (0 for dense).
    pub subspace: usize,
    /// Sparse path: applications of `(K − σM)⁻¹ M`.
    pub operator_applications: usize,
    /// Sparse path: whether the Sturm (inertia) count confirmed that no eigenvalue in the
    /// range of the returned ones was missed.
    pub sturm_verified: bool,
    /// Assembly of `K` and `M` (s).
    pub assembly_seconds: f64,
    /// Factorization and eigensolution (s).
    pub solve_seconds: f64,
}

/// An eigensolver failure.
#[derive(Clone, Debug, PartialEq)]
pub struct EigenError {
    /// What failed and why.
    pub message: String,
}

impl fmt::Display for EigenError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for EigenError {}

impl From<SystemError> for EigenError {
    fn from(e: SystemError) -> Self {
        Self { message: e.message }
    }
}

fn err<T>(message: impl Into<String>) -> Result<T, EigenError> {
    Err(EigenError {
        message: message.into(),
    })
}

fn linear_err(what: &str, e: LinearSolverError) -> EigenError {
    EigenError {
        message: format!("{what}: {e}"),
    }
}

/// `y = A x` for a symmetric matrix stored with both triangles in `pattern`.
pub fn sparse_matvec(pattern: &SparsityPattern, values: &[f64], x: &[f64], y: &mut [f64]) {
    for (i, yi) in y.iter_mut().enumerate().take(pattern.n) {
        let (a, b) = (pattern.row_ptr[i], pattern.row_ptr[i + 1]);
        *yi = pattern.col_idx[a..b]
            .iter()
            .zip(&values[a..b])
            .map(|(j, v)| v * x[*j])
            .sum();
    }
}

/// `‖A‖_∞` (largest absolute row sum).
fn inf_norm(pattern: &SparsityPattern, values: &[f64]) -> f64 {
    (0..pattern.n)
        .map(|i| {
            values[pattern.row_ptr[i]..pattern.row_ptr[i + 1]]
                .iter()
                .map(|v| v.abs())
                .sum::<f64>()
        })
        .fold(0.0, f64::max)
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

/// `λ = ω²` to a signed frequency in Hz.
pub fn frequency_of(omega_squared: f64) -> f64 {
    omega_squared.signum() * omega_squared.abs().sqrt() / (2.0 * std::f64::consts::PI)
}

/// The spectral scale `max_i K_ii / M_ii` [1/s²] of a pencil: an upper estimate of the
/// largest eigenvalue's order.
fn spectral_scale(pattern: &SparsityPattern, k: &[f64], m: &[f64]) -> Result<f64, EigenError> {
    let mut scale = 0.0f64;
    for i in 0..pattern.n {
        let p = pattern.find(i, i).ok_or_else(|| EigenError {
            message: format!("the pattern has no diagonal entry in row {i}"),
        })?;
        if m[p].is_nan() || m[p] <= 0.0 {
            return err(format!(
                "the mass matrix has a non-positive diagonal entry at unknown {i} ({}): every unknown \
                 needs mass",
                m[p]
            ));
        }
        scale = scale.max(k[p].abs() / m[p]);
    }
    if !(scale.is_finite() && scale > 0.0) {
        return err("the stiffness matrix is zero or not finite");
    }
    Ok(scale)
}

/// Modes of `K φ = λ M φ` for `K` and `M` given in pattern order (see the module docs).
pub fn eigen_pencil(
    pattern: &SparsityPattern,
    k: &[f64],
    m: &[f64],
    options: &EigenOptions,
) -> Result<EigenSolution, EigenError> {
    options.validate().map_err(|message| EigenError { message })?;
    let n = pattern.n;
    if n == 0 {
        return err("no unknowns: nothing to solve");
    }
    if let Some(p) = k.iter().chain(m).position(|x| !x.is_finite()) {
        return err(format!("non-finite matrix entry (value {p} in pattern order)"));
    }
    let scale = spectral_scale(pattern, k, m)?;
    let sigma_auto = -1e-8 * scale;
    let target = options.shift.map(|f| {
        let w = 2.0 * std::f64::consts::PI * f;
        w * w
    });
    let nev = options.modes.min(n);
    let method = match options.method {
        EigenMethod::Auto if n <= options.dense_limit => EigenMethod::Dense,
        EigenMethod::Auto => EigenMethod::Sparse,
        other => other,
    };
    let t = Instant::now();
    let mut solution = match method {
        EigenMethod::Dense => dense(pattern, k, m, sigma_auto, target, nev)?,
        _ => lanczos(pattern, k, m, target.unwrap_or(sigma_auto), nev, options)?,
    };
    solution.solve_seconds = t.elapsed().as_secs_f64();
    let center = target.unwrap_or(sigma_auto);
    let k_norm = inf_norm(pattern, k);
    let m_norm = inf_norm(pattern, m);
    let mut kx = vec![0.0; n];
    let mut mx = vec![0.0; n];
    for mode in &mut solution.modes {
        mode.rigid = mode.omega_squared.abs() <= options.rigid_tolerance * scale;
        sparse_matvec(pattern, k, &mode.shape, &mut kx);
        sparse_matvec(pattern, m, &mode.shape, &mut mx);
        let r: f64 = kx
            .iter()
            .zip(&mx)
            .map(|(a, b)| (a - mode.omega_squared * b).powi(2))
            .sum::<f64>()
            .sqrt();
        mode.relative_residual =
            r / ((k_norm + mode.omega_squared.abs() * m_norm) * norm(&mode.shape)).max(f64::MIN_POSITIVE);
    }
    solution.modes.sort_by(|a, b| {
        (a.omega_squared - center)
            .abs()
            .total_cmp(&(b.omega_squared - center).abs())
    });
    if target.is_none() {
        solution
            .modes
            .sort_by(|a, b| a.omega_squared.total_cmp(&b.omega_squared));
    }
    Ok(solution)
}

fn new_mode(omega_squared: f64, shape: Vec<f64>) -> Mode {
    Mode {
        omega_squared,
        frequency: frequency_of(omega_squared),
        rigid: false,
        relative_residual: f64::NAN,
        shape,
    }
}

fn dense(
    pattern: &SparsityPattern,
    k: &[f64],
    m: &[f64],
    sigma: f64,
    target: Option<f64>,
    nev: usize,
) -> Result<EigenSolution, EigenError> {
    let n = pattern.n;
    let mut a = Mat::<f64>::zeros(n, n);
    let mut mm = Mat::<f64>::zeros(n, n);
    for i in 0..n {
        for p in pattern.row_ptr[i]..pattern.row_ptr[i + 1] {
            let j = pattern.col_idx[p];
            a[(i, j)] = k[p] - sigma * m[p];
            mm[(i, j)] = m[p];
        }
    }
    let llt = a.llt(Side::Lower).map_err(|_| EigenError {
        message: format!(
            "K − σM (σ = {sigma:.3e} 1/s²) is not positive definite: the state has eigenvalues \
             below σ (an unstable prestressed state?); use method = \"sparse\" with a shift"
        ),
    })?;
    let l = llt.L();
    let par = Par::Seq;
    // B = L⁻¹ M L⁻ᵀ: X = L⁻¹ M, then B = L⁻¹ Xᵀ (M symmetric).
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(l, mm.as_mut(), par);
    let mut b = mm.transpose().to_owned();
    faer::linalg::triangular_solve::solve_lower_triangular_in_place(l, b.as_mut(), par);
    for i in 0..n {
        for j in 0..i {
            let s = 0.5 * (b[(i, j)] + b[(j, i)]);
            b[(i, j)] = s;
            b[(j, i)] = s;
        }
    }
    let evd = b.self_adjoint_eigen(Side::Lower).map_err(|e| EigenError {
        message: format!("the dense symmetric eigensolver failed: {e:?}"),
    })?;
    let s = evd.S();
    let u = evd.U();
    // θ = 1/(λ − σ) > 0; the largest θ are the lowest λ.
    let mut candidates: Vec<(f64, usize)> = (0..n)
        .filter(|&i| s[i] > 0.0)
        .map(|i| (sigma + 1.0 / s[i], i))
        .collect();
    let center = target.unwrap_or(sigma);
    candidates.sort_by(|x, y| (x.0 - center).abs().total_cmp(&(y.0 - center).abs()));
    candidates.truncate(nev);
    let mut y = Mat::<f64>::zeros(n, candidates.len());
    for (c, &(_, i)) in candidates.iter().enumerate() {
        for r in 0..n {
            y[(r, c)] = u[(r, i)];
        }
    }
    faer::linalg::triangular_solve::solve_upper_triangular_in_place(l.transpose(), y.as_mut(), par);
    let modes = candidates
        .iter()
        .enumerate()
        .map(|(c, &(lambda, _))| new_mode(lambda, (0..n).map(|r| y[(r, c)]).collect()))
        .collect();
    Ok(EigenSolution {
        modes,
        method: EigenMethod::Dense,
        sigma,
        subspace: 0,
        operator_applications: 0,
        sturm_verified: false,
        assembly_seconds: 0.0,
        solve_seconds: 0.0,
    })
}

/// A deterministic pseudo-random vector (xorshift), for Lanczos start blocks.
fn random_vector(n: usize, seed: &mut u64) -> Vec<f64> {
    (0..n)
        .map(|_| {
            *seed ^= *seed << 13;
            *seed ^= *seed >> 7;
            *seed ^= *seed << 17;
            (*seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        })
        .collect()
}

/// The sparse shift-invert operator `(K − σM)⁻¹ M` and the `M`-inner product.
struct ShiftInvert<'a> {
    pattern: &'a SparsityPattern,
    m: &'a [f64],
    solver: SparseSymmetricSolver,
    applications: usize,
    mx: Vec<f64>,
    /// `K − σM` in pattern order.
    shifted: Vec<f64>,
    /// Whether the factorization currently holds a Sturm probe instead of `K − σM`.
    probed: bool,
}

impl ShiftInvert<'_> {
    fn apply(&mut self, x: &[f64], y: &mut [f64]) -> Result<(), EigenError> {
        if self.probed {
            // A Sturm count re-used the factorization: restore K − σM.
            self.solver
                .factorize(&self.shifted)
                .map_err(|e| linear_err("re-factorizing K − σM", e))?;
            self.probed = false;
        }
        sparse_matvec(self.pattern, self.m, x, &mut self.mx);
        self.applications += 1;
        self.solver
            .solve(&self.mx, y)
            .map_err(|e| linear_err("solving with K − σM", e))
    }

    /// `M`-orthogonalizes `w` against `basis` (two classical Gram–Schmidt passes); returns
    /// the coefficients and `‖w‖_M` after.
    fn orthogonalize(&mut self, basis: &[Vec<f64>], w: &mut [f64]) -> (Vec<f64>, f64) {
        let mut coef = vec![0.0; basis.len()];
        for _ in 0..2 {
            sparse_matvec(self.pattern, self.m, w, &mut self.mx);
            let c: Vec<f64> = basis.iter().map(|v| dot(v, &self.mx)).collect();
            for (v, ci) in basis.iter().zip(&c) {
                for (wi, vi) in w.iter_mut().zip(v) {
                    *wi -= ci * vi;
                }
            }
            for (a, b) in coef.iter_mut().zip(&c) {
                *a += b;
            }
        }
        sparse_matvec(self.pattern, self.m, w, &mut self.mx);
        let nrm = dot(w, &self.mx).max(0.0).sqrt();
        (coef, nrm)
    }

    /// Eigenvalues below `tau` by the inertia of `K − τ M`, if an `LDLᵀ` was accepted (the
    /// same symbolic analysis, one numeric factorization).
    fn count_below(&mut self, k: &[f64], tau: f64) -> Option<usize> {
        let values: Vec<f64> = k.iter().zip(self.m).map(|(a, b)| a - tau * b).collect();
        self.probed = true;
        self.solver.factorize(&values).ok()?;
        if self.solver.uses_lu() {
            return None;
        }
        self.solver.negative_pivots()
    }
}

fn lanczos(
    pattern: &SparsityPattern,
    k: &[f64],
    m: &[f64],
    sigma: f64,
    nev: usize,
    options: &EigenOptions,
) -> Result<EigenSolution, EigenError> {
    let n = pattern.n;
    let shifted: Vec<f64> = k.iter().zip(m).map(|(a, b)| a - sigma * b).collect();
    let mut solver = SparseSymmetricSolver::new(pattern, LinearSolverOptions::default())
        .map_err(|e| linear_err("the symbolic analysis of K − σM", e))?;
    solver.factorize(&shifted).map_err(|e| {
        linear_err(
            &format!("factorizing K − σM (σ = {sigma:.6e} 1/s²; choose another shift)"),
            e,
        )
    })?;
    let below_sigma = solver.negative_pivots();
    let mut op = ShiftInvert {
        pattern,
        m,
        solver,
        applications: 0,
        mx: vec![0.0; n],
        shifted,
        probed: false,
    };
    let b = options.block_size.min(n);
    let max_dim = if options.max_subspace > 0 {
        options.max_subspace
    } else {
        (4 * nev).max(nev + 20 * b)
    }
    .min(n);
    if max_dim < nev + b && max_dim < n {
        return err(format!(
            "max_subspace = {max_dim} is too small for {nev} modes with block size {b} (needs at least {})",
            nev + b
        ));
    }
    let mut seed = 0x9E37_79B9_7F4A_7C15u64;
    let mut basis: Vec<Vec<f64>> = Vec::with_capacity(max_dim + b);
    // Start block: OP applied to random vectors (components in the wanted range), M-orthonormal.
    while basis.len() < b {
        let r = random_vector(n, &mut seed);
        let mut w = vec![0.0; n];
        op.apply(&r, &mut w)?;
        let (_, nrm) = op.orthogonalize(&basis, &mut w);
        if nrm > 0.0 {
            w.iter_mut().for_each(|x| *x /= nrm);
            basis.push(w);
        }
    }
    // h[j] holds column j of the banded relation OP V_J = V_{J+b} H.
    let mut h: Vec<Vec<f64>> = Vec::new();
    let mut wanted = nev;
    let mut j = 0;
    let mut w = vec![0.0; n];
    loop {
        // Expand by one block.
        let block_end = (j + b).min(n);
        while j < block_end {
            op.apply(&basis[j], &mut w)?;
            let before = {
                sparse_matvec(pattern, m, &w, &mut op.mx);
                dot(&w, &op.mx).max(0.0).sqrt()
            };
            let (mut coef, mut nrm) = op.orthogonalize(&basis, &mut w);
            if basis.len() < n {
                if nrm <= 1e-10 * before {
                    // An invariant subspace: continue with a fresh direction.
                    coef.push(0.0);
                    let mut tries = 0;
                    loop {
                        let r = random_vector(n, &mut seed);
                        op.apply(&r, &mut w)?;
                        let (_, nr) = op.orthogonalize(&basis, &mut w);
                        nrm = nr;
                        tries += 1;
                        if nr > 0.0 || tries > 5 {
                            break;
                        }
                    }
                } else {
                    coef.push(nrm);
                }
                if nrm > 0.0 {
                    w.iter_mut().for_each(|x| *x /= nrm);
                    basis.push(w.clone());
                }
            }
            h.push(coef);
            j += 1;
        }
        // Rayleigh–Ritz on V_J.
        let dim = j;
        let mut t = nalgebra::DMatrix::<f64>::zeros(dim, dim);
        for (c, col) in h.iter().enumerate() {
            for (r, v) in col.iter().enumerate().take(dim) {
                t[(r, c)] = *v;
            }
        }
        let t = (&t + t.transpose()) * 0.5;
        let eig = nalgebra::SymmetricEigen::new(t);
        let mut order: Vec<usize> = (0..dim).collect();
        order.sort_by(|&x, &y| eig.eigenvalues[y].abs().total_cmp(&eig.eigenvalues[x].abs()));
        let take = wanted.min(dim);
        // Residual of Ritz pair i: ‖H[J.., :] s_i‖ (the rows of the vectors past V_J).
        let residual = |i: usize| -> f64 {
            let s = eig.eigenvectors.column(i);
            let mut sum = 0.0;
            for r in dim..basis.len() {
                let v: f64 = h
                    .iter()
                    .enumerate()
                    .map(|(c, col)| col.get(r).copied().unwrap_or(0.0) * s[c])
                    .sum();
                sum += v * v;
            }
            sum.sqrt()
        };
        let converged = dim >= take
            && order[..take]
                .iter()
                .all(|&i| residual(i) <= options.tolerance * eig.eigenvalues[i].abs());
        let exhausted = dim >= max_dim || dim >= n;
        if converged || exhausted {
            if !converged && dim < n {
                let worst = order[..take]
                    .iter()
                    .map(|&i| residual(i) / eig.eigenvalues[i].abs())
                    .fold(0.0f64, f64::max);
                return err(format!(
                    "shift-invert Lanczos did not converge: {take} modes need a relative Ritz residual \
                     ≤ {:.1e}, reached {worst:.1e} with a basis of {dim} vectors (max_subspace); raise \
                     max_subspace or block_size, or move the shift closer to the wanted modes",
                    options.tolerance
                ));
            }
            let modes: Vec<Mode> = order[..nev.min(dim)]
                .iter()
                .map(|&i| {
                    let s = eig.eigenvectors.column(i);
                    let mut phi = vec![0.0; n];
                    for (c, v) in basis[..dim].iter().enumerate() {
                        for (p, vi) in phi.iter_mut().zip(v) {
                            *p += s[c] * vi;
                        }
                    }
                    new_mode(sigma + 1.0 / eig.eigenvalues[i], phi)
                })
                .collect();
            // Sturm check: no eigenvalue in [lo, hi] missed.
            let lo = modes
                .iter()
                .map(|x| x.omega_squared)
                .fold(f64::INFINITY, f64::min);
            let hi = modes
                .iter()
                .map(|x| x.omega_squared)
                .fold(f64::NEG_INFINITY, f64::max);
            let gap = 1e-6 * (hi - lo).abs().max(hi.abs()).max(sigma.abs());
            let count_lo = if lo >= sigma {
                below_sigma
            } else {
                op.count_below(k, lo - gap)
            };
            let count_hi = op.count_below(k, hi + gap);
            let verified = match (count_lo, count_hi) {
                (Some(a), Some(c)) => {
                    let found = c.saturating_sub(a);
                    if found > modes.len() && !exhausted {
                        // Missed eigenvalues in the range (e.g. a repeated one): continue.
                        wanted = nev + (found - modes.len());
                        continue;
                    }
                    if found != modes.len() {
                        return err(format!(
                            "shift-invert Lanczos returned {} modes with ω² in [{lo:.6e}, {hi:.6e}] but the \
                             inertia of K − τM counts {found} there; raise block_size or max_subspace",
                            modes.len()
                        ));
                    }
                    true
                }
                _ => false,
            };
            return Ok(EigenSolution {
                modes,
                method: EigenMethod::Sparse,
                sigma,
                subspace: dim,
                operator_applications: op.applications,
                sturm_verified: verified,
                assembly_seconds: 0.0,
                solve_seconds: 0.0,
            });
        }
    }
}

/// Modes of a model about the state `u` (unknowns; the reference state from
/// [`ancf_core::system::StaticSystem::initial_unknowns`], or a loaded equilibrium for the
/// prestressed frequencies) at load factor `lambda`, with mass density `density`.
pub fn solve_eigen<S: InertialSystem>(
    system: &S,
    u: &[f64],
    lambda: f64,
    density: f64,
    options: &EigenOptions,
) -> Result<EigenSolution, EigenError> {
    let t = Instant::now();
    let pattern = system.pattern();
    let mut r = vec![0.0; system.n_unknowns()];
    let mut k = vec![0.0; pattern.nnz()];
    system.residual_and_tangent(u, lambda, &mut r, &mut k)?;
    let mut m = vec![0.0; pattern.nnz()];
    system.mass_values(density, &mut m)?;
    let assembly = t.elapsed().as_secs_f64();
    let mut s = eigen_pencil(pattern, &k, &m, options)?;
    s.assembly_seconds = assembly;
    Ok(s)
}
