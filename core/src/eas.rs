//! Enhanced assumed strains with element-level static condensation (thesis Section 18.3).
//!
//! An enhanced density declares `A` element-wide *enhanced parameters* `α`
//! ([`Density::n_enhanced`]) and, at every point, the enhancement `G` that adds the enhanced
//! strain `ε^EAS = G α` (eq. 18.59) to its invariants, i.e. to the compatible strain
//! (eq. 18.58): `ψ(I + Gᵀα)`. The
//! element energy `W(q, α)` is stationary in `α` at equilibrium of the element, so `α` is
//! condensed out *on the element*: for coordinates `q`,
//!
//! ```text
//! α*(q):  ∂W/∂α (q, α*) = 0                        (solved by Newton on the element)
//! W̃(q) = W(q, α*(q))
//! Q̃    = ∂W/∂q − Γᵀ H⁻¹ h                          (eq. 18.64, h = ∂W/∂α, zero at α*)
//! K̃    = ∂²W/∂q² − Γᵀ H⁻¹ Γ,   H = ∂²W/∂α²,  Γ = ∂²W/∂α∂q   (eq. 18.63–18.64)
//! ```
//!
//! `H`, `Γ`, `h` come from the same fast-path AD as every other term: the density is
//! differentiated over its `N` invariants only and the chain rule through the linear map
//! `G` gives the `α` derivatives (`∂ψ/∂α = G ψ'`, `∂²ψ/∂α² = G ψ'' Gᵀ`, see
//! [`Term::density_derivatives_enhanced`]); nothing is derived by hand.
//!
//! **State.** The thesis (eq. 18.61) keeps `α` and the matrices `H, Γ, h` of every element
//! between global iterations and updates `α` with the linearized increment. Here the local
//! problem is solved *to convergence at every evaluation* instead, starting from `α = 0`:
//! for energies quadratic in `α` (every density of this library: the strain is additive and
//! the material quadratic) one local Newton step is exact, and a second evaluation confirms
//! it. The element is then a pure function of `q` — the condensed energy `W̃(q)` is a true
//! potential, global Newton converges quadratically, results do not depend on the history
//! of iterates, and the property tests (oracle, finite differences) apply unchanged. The
//! cost is one extra pass over the integration points for `h` and `H`. For a density
//! declared quadratic over dot products ([`crate::lanes`]) `H` is constant and factored
//! once; the one exact step is then taken in closed form, `α* = −H⁻¹ h(q, 0)`, with no
//! confirming evaluation (the iteration here remains for other densities and as the
//! reference, [`EasTerm::add_force_pointwise`]).
//!
//! **Oracle.** [`EasTerm::energy_generic`] evaluates `W̃(q)` on any scalar with the implicit
//! function taken into account: with `α*` from the value part of `q`, one Newton step in
//! the scalar's own arithmetic, `α = α* − H(q)⁻¹ h(q, α*)` (with `h, H` from num-dual's
//! second-order duals over `α` nested over the scalar), carries the exact first derivative
//! of `α*(q)`; since `h = 0` at `α*`, `W(q, α)` then has the exact first and second
//! derivatives of `W̃`.

use crate::arguments::{arguments, EnhancedPoint, EnhancedTotals};
use crate::density::Density;
use crate::interpolation::Interpolation;
use crate::kernels::Accumulation;
use crate::point::{Coordinates, TermPoint};
use crate::quadrature::CellRule;
use crate::scalar::Scalar;
use crate::term::Term;
use nalgebra::{Const, Matrix3, SMatrix, SVector, Vector3};
use num_dual::Dual2SVec;

/// Most local Newton iterations for the enhanced parameters.
const MAX_LOCAL_ITERATIONS: usize = 25;

/// A density with `A` enhanced parameters among its `N` arguments, integrated over an
/// element of interpolation `I` with its parameters condensed out.
#[derive(Clone, Debug)]
pub struct EasTerm<I: Interpolation, Den: Density<N>, const N: usize, const A: usize> {
    term: Term<I, Den, N>,
}

/// The element-level system of the enhanced parameters at `(q, α)`.
#[derive(Clone, Debug)]
struct LocalSystem<const A: usize> {
    /// `h = ∂W/∂α`.
    h: SVector<f64, A>,
    /// `H = ∂²W/∂α²`.
    hh: SMatrix<f64, A, A>,
}

impl<I: Interpolation, Den: Density<N>, const N: usize, const A: usize> EasTerm<I, Den, N, A> {
    /// Set up the term; the density must declare exactly `A` enhanced parameters.
    pub fn new(density: Den, rule: CellRule, half: [f64; 3], q0: &[f64]) -> Result<Self, String> {
        if density.n_enhanced() != A || A == 0 {
            return Err(format!(
                "{}: EasTerm<{A}> needs a density with {A} enhanced parameters, the density declares {}",
                density.name(),
                density.n_enhanced()
            ));
        }
        Ok(Self {
            term: Term::build(density, rule, half, q0)?,
        })
    }

    /// Use the given tangent accumulation (see [`Term::with_accumulation`]).
    pub fn with_accumulation(self, a: Accumulation) -> Result<Self, String> {
        Ok(Self {
            term: self.term.with_accumulation(a)?,
        })
    }

    /// The underlying term (energy with explicit `α`, points, rule).
    pub fn term(&self) -> &Term<I, Den, N> {
        &self.term
    }

    /// `h = ∂W/∂α` and `H = ∂²W/∂α²` at `(q, α)`: the density on second-order duals over all
    /// its arguments (or its exact expansion, for a quadratic density), without the chain
    /// rule to the kinematic vectors.
    fn local_system(&self, qv: &Coordinates, alpha: &[f64; A]) -> LocalSystem<A> {
        let mut g = vec![Vector3::zeros(); self.term.n_vec()];
        let mut sys = LocalSystem {
            h: SVector::zeros(),
            hh: SMatrix::zeros(),
        };
        let den = self.term.density();
        let mut ep = EnhancedPoint::new(0, A);
        for p in self.term.points() {
            self.term.gather_kinematics(p, qv, &mut g);
            let mut inv = [0.0; N];
            p.layout.invariants.eval(&g, &mut inv);
            let args = arguments(den, &p.point, inv, alpha);
            // A quadratic density needs only ψ' here: its α blocks are constant.
            match self.term.expansion(p) {
                Some(x) => {
                    let (_, d1a) = x.value_gradient(&args);
                    ep.from_constants(
                        &d1a,
                        den.enhancement(&p.point),
                        &x.alpha_alpha,
                        &x.invariant_alpha,
                    )
                }
                None => {
                    let (_, d1a, d2a) = self.term.argument_hessian(p, args);
                    ep.from_arguments(&d1a, &d2a, den.enhancement(&p.point), None)
                }
            }
            for i in 0..A {
                sys.h[i] += p.weight * ep.d_alpha[i];
                for j in 0..A {
                    sys.hh[(i, j)] += p.weight * ep.d_aa[i * A + j];
                }
            }
        }
        sys
    }

    /// The Newton step `−H⁻¹ h`; `None` if `H` is not positive definite.
    fn step(sys: &LocalSystem<A>) -> Option<SVector<f64, A>> {
        let chol = sys.hh.cholesky()?;
        let d = -chol.solve(&sys.h);
        d.iter().all(|x| x.is_finite()).then_some(d)
    }

    fn converged(step: &SVector<f64, A>, alpha: &[f64; A]) -> bool {
        let amax = alpha.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        step.amax() <= 1e-10 * amax + 1e-15
    }

    /// The condensed enhanced parameters `α*(q)` (`∂W/∂α = 0`), by Newton on the element
    /// from `α = 0`.
    pub fn condensed_parameters(&self, q: &[f64]) -> Result<[f64; A], String> {
        let qv = Coordinates::new(q);
        let mut alpha = [0.0; A];
        for _ in 0..MAX_LOCAL_ITERATIONS {
            let sys = self.local_system(&qv, &alpha);
            let d = Self::step(&sys).ok_or_else(|| self.indefinite())?;
            for (a, x) in alpha.iter_mut().zip(d.iter()) {
                *a += x;
            }
            if Self::converged(&d, &alpha) {
                return Ok(alpha);
            }
        }
        Err(format!(
            "{}: the enhanced parameters did not converge in {MAX_LOCAL_ITERATIONS} local Newton iterations",
            self.term.density().name()
        ))
    }

    fn indefinite(&self) -> String {
        format!(
            "{}: the EAS matrix H = ∂²W/∂α² is not positive definite (degenerate element or an EAS \
             space the strain energy does not control)",
            self.term.density().name()
        )
    }

    /// Condensed energy `W̃(q)`; NaN (reported as an element error) if the local problem fails.
    pub fn energy(&self, q: &[f64]) -> f64 {
        match self.condensed_parameters(q) {
            Ok(alpha) => self.term.energy_with(q, &alpha),
            Err(_) => f64::NAN,
        }
    }

    /// Condensed forces `Q̃` accumulated into `f`; returns `W̃`.
    ///
    /// A quadratic density over dot products condenses in closed form, eight points at a
    /// time ([`crate::lanes`]): `α* = −H⁻¹ h(q, 0)` with the constant `H`.
    pub fn add_force(&self, q: &[f64], f: &mut [f64]) -> f64 {
        match self.term.batch().filter(|b| b.condenses()) {
            Some(batch) => batch.add_force(q, true, f),
            None => self.evaluate(q, f, None),
        }
    }

    /// [`EasTerm::add_force`] by the local Newton iteration, point by point.
    pub fn add_force_pointwise(&self, q: &[f64], f: &mut [f64]) -> f64 {
        self.evaluate(q, f, None)
    }

    /// Condensed forces and the upper block triangle of the condensed tangent `K̃`; batched
    /// and condensed in closed form like [`EasTerm::add_force`] for the dense and GEMM
    /// accumulations.
    pub fn add_force_tangent_upper(&self, q: &[f64], f: &mut [f64], k: &mut [f64]) -> f64 {
        let accumulation = self.term.accumulation();
        if let Some(w) = self
            .term
            .batch()
            .filter(|b| b.condenses())
            .and_then(|b| b.add_force_tangent(q, true, accumulation, f, k))
        {
            return w;
        }
        self.evaluate(q, f, Some(k))
    }

    /// [`EasTerm::add_force_tangent_upper`] by the local Newton iteration, point by point.
    pub fn add_force_tangent_pointwise(&self, q: &[f64], f: &mut [f64], k: &mut [f64]) -> f64 {
        self.evaluate(q, f, Some(k))
    }

    /// One local solve from `α = 0` (exact for energies quadratic in `α`), then passes that
    /// give `W, Q, (K, Γ)` and `h, H` at `α` until the local step is negligible.
    fn evaluate(&self, q: &[f64], f: &mut [f64], mut k: Option<&mut [f64]>) -> f64 {
        let qv = Coordinates::new(q);
        let mut alpha = [0.0; A];
        let sys0 = self.local_system(&qv, &alpha);
        let Some(d0) = Self::step(&sys0) else {
            f.iter_mut().for_each(|x| *x = f64::NAN);
            return f64::NAN;
        };
        let mut first = true;
        alpha.iter_mut().zip(d0.iter()).for_each(|(a, x)| *a += x);
        let ndof = f.len();
        let n = self.term.n_vec();
        let mut fe = vec![0.0; ndof];
        let mut ke = vec![0.0; if k.is_some() { ndof * ndof } else { 0 }];
        let mut gamma = vec![0.0; ndof * A];
        for _ in 0..MAX_LOCAL_ITERATIONS {
            fe.iter_mut().for_each(|x| *x = 0.0);
            ke.iter_mut().for_each(|x| *x = 0.0);
            gamma.iter_mut().for_each(|x| *x = 0.0);
            let mut sys = LocalSystem::<A> {
                h: SVector::zeros(),
                hh: SMatrix::zeros(),
            };
            let mut ep = EnhancedPoint::new(n, A);
            let with_tangent = k.is_some();
            let dense = with_tangent && self.term.accumulation() == Accumulation::Dense;
            let kk = if with_tangent { Some(&mut ke[..]) } else { None };
            let w = if dense {
                let mut totals = EnhancedTotals {
                    h: vec![0.0; A],
                    hh: vec![0.0; A * A],
                    gamma: vec![0.0; ndof * A],
                };
                let w = self
                    .term
                    .dense_accumulate(q, &alpha, &mut fe, &mut ke, Some(&mut totals));
                for i in 0..A {
                    sys.h[i] = totals.h[i];
                    for j in 0..A {
                        sys.hh[(i, j)] = totals.hh[i * A + j];
                    }
                }
                gamma.copy_from_slice(&totals.gamma);
                w
            } else {
                let mut kernel = |p: &TermPoint<Den::Point>,
                                  g: &[Vector3<f64>],
                                  grad: &mut [Vector3<f64>],
                                  hess: Option<&mut [Matrix3<f64>]>| {
                    let psi = self
                        .term
                        .density_derivatives_enhanced(p, g, &alpha, grad, hess, Some(&mut ep));
                    let wt = p.weight;
                    for i in 0..A {
                        sys.h[i] += wt * ep.d_alpha[i];
                    }
                    if with_tangent {
                        for i in 0..A {
                            for j in 0..A {
                                sys.hh[(i, j)] += wt * ep.d_aa[i * A + j];
                            }
                        }
                        // Γ_{(I,a), j} += w Σ_c b_cI (∂²ψ/∂g_c∂α_j)_a over the nonzeros of b
                        for &c in &p.layout.support.union {
                            for j in 0..A {
                                let v = ep.d_ga[c * A + j] * wt;
                                if v == Vector3::zeros() {
                                    continue;
                                }
                                for (i, bci) in p.b_sparse.row(c, &p.b) {
                                    for a in 0..3 {
                                        gamma[(3 * i + a) * A + j] += bci * v[a];
                                    }
                                }
                            }
                        }
                    }
                    psi
                };
                self.term.drive(q, &mut fe, kk, &mut kernel)
            };
            if !with_tangent {
                // Q only: h at α; H of the first local system (H does not depend on α for
                // energies quadratic in α), re-evaluated if the local problem needs more steps.
                sys.hh = if first {
                    sys0.hh
                } else {
                    self.local_system(&qv, &alpha).hh
                };
            }
            first = false;
            let Some(chol) = sys.hh.cholesky() else {
                f.iter_mut().for_each(|x| *x = f64::NAN);
                return f64::NAN;
            };
            let d = -chol.solve(&sys.h);
            if !Self::converged(&d, &alpha) {
                alpha.iter_mut().zip(d.iter()).for_each(|(a, x)| *a += x);
                continue;
            }
            // Condense: Q̃ = Q − Γ H⁻¹ h = Q + Γ d, W̃ = W + ½ hᵀ d, K̃ = K − Γ H⁻¹ Γᵀ.
            let g_mat = nalgebra::DMatrix::from_row_slice(ndof, A, &gamma);
            if let Some(kout) = k.as_deref_mut() {
                let hinv_gt = chol.solve(&g_mat.transpose()); // A × ndof
                for r in 0..ndof {
                    for cidx in 0..ndof {
                        // upper block triangle (block column ≥ block row) only
                        if cidx / 3 < r / 3 {
                            continue;
                        }
                        let mut s = 0.0;
                        for j in 0..A {
                            s += g_mat[(r, j)] * hinv_gt[(j, cidx)];
                        }
                        kout[r * ndof + cidx] += ke[r * ndof + cidx] - s;
                    }
                }
                for r in 0..ndof {
                    let mut s = 0.0;
                    for j in 0..A {
                        s += g_mat[(r, j)] * d[j];
                    }
                    f[r] += fe[r] + s;
                }
            } else {
                // Without the tangent Γ is not formed: the step d is below the tolerance and
                // the first-order correction Γ d is dropped.
                for r in 0..ndof {
                    f[r] += fe[r];
                }
            }
            return w + 0.5 * sys.h.dot(&d);
        }
        f.iter_mut().for_each(|x| *x = f64::NAN);
        f64::NAN
    }

    /// The condensed energy `W̃(q)` on any scalar, with the implicit dependence `α*(q)`
    /// carried by one Newton step in the scalar's arithmetic (see the module docs).
    pub fn energy_generic<D: Scalar>(&self, q: &[Vector3<D>]) -> D {
        let q_re: Vec<f64> = q.iter().flat_map(|v| [v[0].re(), v[1].re(), v[2].re()]).collect();
        let Ok(alpha) = self.condensed_parameters(&q_re) else {
            return D::from(f64::NAN);
        };
        // h(q, α*) and H(q, α*) on D: the density on second-order duals over α nested over D.
        type X<D, const A: usize> = Dual2SVec<D, A>;
        let alpha_x: [X<D, A>; A] =
            std::array::from_fn(|j| X::<D, A>::from_re(D::from(alpha[j])).derivative(j));
        let alpha_d: [D; A] = std::array::from_fn(|j| D::from(alpha[j]));
        let mut h = vec![D::zero(); A];
        let mut hh = vec![D::zero(); A * A];
        let den = self.term.density();
        let mut g = vec![Vector3::new(D::zero(), D::zero(), D::zero()); self.term.n_vec()];
        for p in self.term.points() {
            self.term.kinematic_vectors_generic(p, q, p.half, &mut g);
            let mut inv = [D::zero(); N];
            p.layout.invariants.eval(&g, &mut inv);
            let inv_x: [X<D, A>; N] = std::array::from_fn(|k| X::<D, A>::from_re(inv[k]));
            let args = arguments(den, &p.point, inv_x, &alpha_x);
            let psi = self.term.density().density(&args, &p.point);
            let v1 = psi.v1.unwrap_generic(nalgebra::U1, Const::<A>);
            let v2 = psi.v2.unwrap_generic(Const::<A>, Const::<A>);
            for i in 0..A {
                h[i] += v1[i] * p.weight;
                for j in 0..A {
                    hh[i * A + j] += v2[(i, j)] * p.weight;
                }
            }
        }
        let step = solve_spd(hh, h);
        let alpha_q: Vec<D> = alpha_d.iter().zip(&step).map(|(a, s)| *a - *s).collect();
        self.term.energy_generic_with(q, &alpha_q)
    }
}

/// Solve `H x = b` for a symmetric positive definite `H` (row-major `n × n`) on any scalar,
/// by Gaussian elimination without pivoting.
fn solve_spd<D: Scalar>(mut h: Vec<D>, mut b: Vec<D>) -> Vec<D> {
    let n = b.len();
    for c in 0..n {
        let pivot = h[c * n + c];
        for r in c + 1..n {
            let f = h[r * n + c] / pivot;
            for k in c..n {
                let v = h[c * n + k];
                h[r * n + k] -= f * v;
            }
            let v = b[c];
            b[r] -= f * v;
        }
    }
    let mut x = vec![D::zero(); n];
    for r in (0..n).rev() {
        let mut s = b[r];
        for k in r + 1..n {
            s -= h[r * n + k] * x[k];
        }
        x[r] = s / h[r * n + r];
    }
    x
}
