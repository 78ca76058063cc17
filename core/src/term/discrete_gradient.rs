//! The energy–momentum discrete gradient of a term: the internal force of a time step
//! `q₀ → q₁` that changes the strain energy by exactly `W(q₁) − W(q₀)` and exerts no net
//! force or torque (Simo & Tarnow 1992, *ZAMP* 43; Gonzalez 2000, *CMAME* 190), with an
//! optional objective numerical dissipation (in the spirit of Armero & Romero 2001,
//! *CMAME* 190).
//!
//! # The construction
//!
//! At an integration point the density is `ψ(A)` with arguments `A = L I(g)` linear in the
//! invariants `I`, each a combination of dot and triple products of the kinematic vectors
//! `g_c = Σ_I b_cI q_I` ([`crate::invariant`]). Over a step, with `ḡ = ½ (g₀ + g₁)`,
//! `Δg = g₁ − g₀`, `Ā = ½ (A₀ + A₁)` and `ΔA = A₁ − A₀`:
//!
//! 1. **The algorithmic stress** over the arguments, Gonzalez's discrete derivative plus the
//!    dissipation:
//!    ```text
//!    σ = ∇ψ(Ā) + (ψ(A₁) − ψ(A₀) − ∇ψ(Ā)·ΔA) / |ΔA|² ΔA + χ (∇ψ(A₁) − ∇ψ(A₀)),
//!    ```
//!    so that `σ·ΔA = ψ(A₁) − ψ(A₀) + χ ΔA·(∇ψ(A₁) − ∇ψ(A₀))`. For a quadratic density
//!    ([`crate::density::Density::quadratic`]: Saint Venant–Kirchhoff in a strain measure)
//!    the correction vanishes and `σ = ∇ψ(Ā)`, the stress at the *mean strain* of Simo and
//!    Tarnow; otherwise it is taken when `|ΔA|` exceeds `1e-7 (|A₀| + |A₁|)`, below which
//!    its round-off would exceed its size. The dissipation is non-negative for a density
//!    convex along the step (it is a numerical Kelvin–Voigt stress on the objective strain
//!    increment); `χ = 0` conserves the energy.
//! 2. **The discrete derivative of the invariants** at `ḡ`: a dot product changes by exactly
//!    `Δ(g_a·g_b) = ḡ_b·Δg_a + ḡ_a·Δg_b`; a triple product by its derivative at `ḡ` plus the
//!    remainder `r = ¼ Δg_a·(Δg_b × Δg_c)`. The remainders' work `ρ = Σ_k (Lᵀσ)_k r_k` is
//!    carried along `P Δg`, the part of the step orthogonal to the rotations of `ḡ`:
//!    `(P x)_c = x_c − y × ḡ_c`, `y = G⁻¹ Σ_c ḡ_c × x_c`, `G = Σ_c (|ḡ_c|² 1 − ḡ_c ḡ_cᵀ)`.
//! 3. **The force** on the kinematic vectors,
//!    `F_c = Σ_k (Lᵀσ)_k ∂I_k/∂g_c (ḡ) + ρ (P Δg)_c / |P Δg|²`, carried to the element
//!    coordinates by `Q_I = Σ_p w_p Σ_c b_cI F_c`.
//!
//! Then `Σ_c F_c·Δg_c = σ·ΔA` (the energy statement), and `Σ_c ḡ_c × F_c = 0`: every part of
//! `F` is orthogonal to the infinitesimal rotations of `ḡ` (the midpoint derivative of a
//! rotation invariant is; `P` projects them out), so with the midpoint kinematics
//! `q₁ − q₀ = h v̄` the angular momentum `Σ m_IJ q_I × q̇_J` is conserved exactly; a
//! translation does not change `g` (derivatives of the position field), so `Σ Q` over the
//! position vectors vanishes and the linear momentum is conserved. A rigid motion of an
//! unstressed body leaves `A₀ = A₁` stress-free and gives `F = 0` at any rotation per step:
//! no chord defect, unlike a force evaluated at the midpoint configuration.
//!
//! The tangent `∂Q/∂q₁` (non-symmetric) is the forward-mode derivative of the same point
//! force over the components of `g₁`, one direction at a time.

use super::Term;
use crate::arguments::arguments;
use crate::density::Density;
use crate::interpolation::Interpolation;
use crate::invariant::{cross, dot, Primitive};
use crate::point::{as_vectors, TermPoint};
use crate::scalar::Scalar;
use nalgebra::Vector3;
use num_dual::{Dual, Dual64};

/// Relative size of `|ΔA|` below which Gonzalez's correction of a non-quadratic density is
/// left out (its numerator is a difference of nearly equal energies).
const GONZALEZ_THRESHOLD: f64 = 1e-7;

impl<I: Interpolation, Den: Density<N>, const N: usize> Term<I, Den, N> {
    /// Add the discrete gradient `Q(q₀, q₁)` of the term (see the [module docs](self)) with
    /// dissipation `chi` to `f`, and if asked its tangent `∂Q/∂q₁` to `k` (row-major
    /// `n_dof × n_dof`, all entries). Returns `W(q₁)`.
    pub fn add_discrete_gradient(
        &self,
        q0: &[f64],
        q1: &[f64],
        chi: f64,
        f: &mut [f64],
        mut k: Option<&mut [f64]>,
    ) -> f64 {
        let n_dof = 3 * I::N_SHAPE;
        let (v0, v1) = (as_vectors(q0), as_vectors(q1));
        let m = self.n_vec();
        let mut g0 = vec![Vector3::zeros(); m];
        let mut g1 = vec![Vector3::zeros(); m];
        let mut w1 = 0.0;
        for p in &self.points {
            self.kinematic_vectors(p, &v0, &mut g0);
            self.kinematic_vectors(p, &v1, &mut g1);
            let (force, psi1) = self.point_discrete_gradient::<f64>(p, &g0, &g1, chi);
            w1 += p.weight * psi1;
            for (cc, fc) in force.iter().enumerate() {
                for (i, bci) in p.b_sparse.row(cc, &p.b) {
                    for a in 0..3 {
                        f[3 * i + a] += p.weight * bci * fc[a];
                    }
                }
            }
            let Some(k) = k.as_deref_mut() else {
                continue;
            };
            // One direction of g₁ at a time: column (d, b) of D = ∂F/∂g₁ (3m × 3m), then
            // K_IJ += w Σ_c b_cI Σ_d D_cd b_dJ in two contractions.
            let mut jac = vec![0.0; 9 * m * m];
            for d in 0..m {
                for b in 0..3 {
                    let mut g1d: Vec<Vector3<Dual64>> = g1.iter().map(|v| v.map(Dual64::from_re)).collect();
                    g1d[d][b].eps = 1.0;
                    let (df, _) = self.point_discrete_gradient::<Dual64>(p, &g0, &g1d, chi);
                    for (cc, dfc) in df.iter().enumerate() {
                        for a in 0..3 {
                            jac[(3 * cc + a) * 3 * m + 3 * d + b] = dfc[a].eps;
                        }
                    }
                }
            }
            add_congruence(&jac, m, p, I::N_SHAPE, n_dof, k);
        }
        w1
    }

    /// The point force `F_c` of the [module docs](self) on any scalar (`g₁` carries the
    /// derivative directions; `g₀` is fixed), and `ψ(A₁)`'s real part.
    fn point_discrete_gradient<D: Scalar>(
        &self,
        p: &TermPoint<Den::Point>,
        g0: &[Vector3<f64>],
        g1: &[Vector3<D>],
        chi: f64,
    ) -> (Vec<Vector3<D>>, f64) {
        let den = &self.density;
        let m = g0.len();
        let g0d: Vec<Vector3<D>> = g0.iter().map(|v| v.map(D::from)).collect();
        let mid: Vec<Vector3<D>> = (0..m)
            .map(|cc| Vector3::from_fn(|a, _| (g0d[cc][a] + g1[cc][a]) * 0.5))
            .collect();
        let step: Vec<Vector3<D>> = (0..m)
            .map(|cc| Vector3::from_fn(|a, _| g1[cc][a] - g0d[cc][a]))
            .collect();
        let mut inv0 = [D::zero(); N];
        let mut inv1 = [D::zero(); N];
        p.layout.invariants.eval(&g0d, &mut inv0);
        p.layout.invariants.eval(g1, &mut inv1);
        let a0 = arguments(den, &p.point, inv0, &[]);
        let a1 = arguments(den, &p.point, inv1, &[]);
        let abar: [D; N] = std::array::from_fn(|i| (a0[i] + a1[i]) * 0.5);
        let da: [D; N] = std::array::from_fn(|i| a1[i] - a0[i]);
        let mut sigma = self.argument_gradient_generic(p, &abar);
        let psi1_re = den.density(&a1.map(|x| x.re()), &p.point);
        if !den.quadratic() {
            let psi1 = den.density(&a1, &p.point);
            let da2 = da.iter().fold(D::zero(), |s, x| s + *x * *x);
            let scale: f64 = a0.iter().chain(&a1).map(|x| x.re().abs()).sum();
            if da2.re().sqrt() > GONZALEZ_THRESHOLD * scale {
                let psi0 = den.density(&a0, &p.point);
                let along = sigma.iter().zip(&da).fold(D::zero(), |s, (g, x)| s + *g * *x);
                let factor = (psi1 - psi0 - along) / da2;
                for (s, x) in sigma.iter_mut().zip(&da) {
                    *s += factor * *x;
                }
            }
        }
        if chi > 0.0 {
            let grad1 = self.argument_gradient_generic(p, &a1);
            let grad0 = self.argument_gradient_generic(p, &a0);
            for ((s, x1), x0) in sigma.iter_mut().zip(&grad1).zip(&grad0) {
                *s += (*x1 - *x0) * chi;
            }
        }
        // σ over the invariants: Lᵀ σ.
        let sigma_inv: [D; N] = match den.linear_map(&p.point) {
            None => sigma,
            Some(l) => std::array::from_fn(|col| {
                (0..N).fold(D::zero(), |s, row| {
                    if l[row][col] != 0.0 {
                        s + sigma[row] * l[row][col]
                    } else {
                        s
                    }
                })
            }),
        };
        let zero = Vector3::from_fn(|_, _| D::zero());
        let mut force = vec![zero; m];
        let mut rho = D::zero();
        let add = |force: &mut Vec<Vector3<D>>, cc: usize, v: Vector3<D>, s: D| {
            for a in 0..3 {
                force[cc][a] += v[a] * s;
            }
        };
        for (terms, s) in p.layout.invariants.terms.iter().zip(&sigma_inv) {
            for t in terms {
                let s = *s * t.coef;
                match t.prim {
                    Primitive::Dot(a, b) => {
                        add(&mut force, a, mid[b], s);
                        add(&mut force, b, mid[a], s);
                    }
                    Primitive::Triple(a, b, cc) => {
                        add(&mut force, a, cross(&mid[b], &mid[cc]), s);
                        add(&mut force, b, cross(&mid[cc], &mid[a]), s);
                        add(&mut force, cc, cross(&mid[a], &mid[b]), s);
                        rho += s * dot(&step[a], &cross(&step[b], &step[cc])) * 0.25;
                    }
                }
            }
        }
        if rho.re() != 0.0 {
            if let Some(projected) = orthogonal_to_rotations(&mid, &step) {
                let norm2 = projected.iter().fold(D::zero(), |s, v| s + dot(v, v));
                let step2: f64 = step.iter().map(|v| dot(v, v).re()).sum();
                if norm2.re() > 1e-24 * step2 {
                    let factor = rho / norm2;
                    for (cc, v) in projected.into_iter().enumerate() {
                        add(&mut force, cc, v, factor);
                    }
                }
            }
        }
        (force, psi1_re)
    }

    /// `∇ψ(A)` over the arguments on any scalar: from the exact expansion of a quadratic
    /// density (`∇ψ = g + H (A − A_c)`), else by nested first-order duals, one argument at a
    /// time.
    fn argument_gradient_generic<D: Scalar>(&self, p: &TermPoint<Den::Point>, args: &[D; N]) -> [D; N] {
        if let Some(e) = self.expansion(p) {
            return std::array::from_fn(|i| {
                let mut s = D::from(e.gradient[i]);
                for (j, &hij) in e.hessian[i].iter().enumerate() {
                    if hij != 0.0 {
                        s += (args[j] - e.center[j]) * hij;
                    }
                }
                s
            });
        }
        std::array::from_fn(|i| {
            let seeded: [Dual<D>; N] =
                std::array::from_fn(|j| Dual::new(args[j], if i == j { D::one() } else { D::zero() }));
            self.density.density(&seeded, &p.point).eps
        })
    }
}

/// `K_IJ += w Σ_c Σ_d b_cI D_cd b_dJ` (3 × 3 blocks `D_cd` of the row-major `3m × 3m`
/// matrix `jac`) into the row-major `n_dof × n_dof` tangent `k`: first `T_cJ = Σ_d D_cd b_dJ`,
/// then `K_IJ += w Σ_c b_cI T_cJ`.
fn add_congruence<P>(jac: &[f64], m: usize, p: &TermPoint<P>, n_shape: usize, n_dof: usize, k: &mut [f64]) {
    // t[(3c + a) · n_dof + 3J + b]
    let mut t = vec![0.0; 3 * m * n_dof];
    for d in 0..m {
        for (j, bdj) in p.b_sparse.row(d, &p.b) {
            for row in 0..3 * m {
                for b in 0..3 {
                    t[row * n_dof + 3 * j + b] += jac[row * 3 * m + 3 * d + b] * bdj;
                }
            }
        }
    }
    debug_assert_eq!(n_dof, 3 * n_shape);
    for cc in 0..m {
        for (i, bci) in p.b_sparse.row(cc, &p.b) {
            let s = p.weight * bci;
            for a in 0..3 {
                let src = &t[(3 * cc + a) * n_dof..(3 * cc + a + 1) * n_dof];
                let dst = &mut k[(3 * i + a) * n_dof..(3 * i + a + 1) * n_dof];
                for (x, y) in dst.iter_mut().zip(src) {
                    *x += s * y;
                }
            }
        }
    }
}

/// `P Δg`: the step with the infinitesimal rotations of `ḡ` projected out (see the
/// [module docs](self)); `None` when `G` is singular (all kinematic vectors parallel).
fn orthogonal_to_rotations<D: Scalar>(mid: &[Vector3<D>], step: &[Vector3<D>]) -> Option<Vec<Vector3<D>>> {
    let mut gram = [[D::zero(); 3]; 3];
    let mut torque = Vector3::from_fn(|_, _| D::zero());
    for (g, x) in mid.iter().zip(step) {
        let g2 = dot(g, g);
        for a in 0..3 {
            for b in 0..3 {
                gram[a][b] -= g[a] * g[b];
            }
            gram[a][a] += g2;
        }
        let t = cross(g, x);
        for a in 0..3 {
            torque[a] += t[a];
        }
    }
    let cof = |r0: usize, r1: usize, c0: usize, c1: usize| {
        gram[r0][c0] * gram[r1][c1] - gram[r0][c1] * gram[r1][c0]
    };
    let adj = [
        [cof(1, 2, 1, 2), -cof(0, 2, 1, 2), cof(0, 1, 1, 2)],
        [-cof(1, 2, 0, 2), cof(0, 2, 0, 2), -cof(0, 1, 0, 2)],
        [cof(1, 2, 0, 1), -cof(0, 2, 0, 1), cof(0, 1, 0, 1)],
    ];
    let det = gram[0][0] * adj[0][0] + gram[0][1] * adj[1][0] + gram[0][2] * adj[2][0];
    let trace = (gram[0][0] + gram[1][1] + gram[2][2]).re();
    // Also refuses a non-finite determinant (the comparison is then false).
    let regular = det.re().abs() > 1e-12 * trace.powi(3);
    if !regular {
        return None;
    }
    let y = Vector3::from_fn(|a, _| (0..3).fold(D::zero(), |s, b| s + adj[a][b] * torque[b]) / det);
    Some(
        mid.iter()
            .zip(step)
            .map(|(g, x)| {
                let r = cross(&y, g);
                Vector3::from_fn(|a, _| x[a] - r[a])
            })
            .collect(),
    )
}

#[cfg(test)]
mod tests {
    use super::orthogonal_to_rotations;
    use crate::invariant::cross;
    use nalgebra::Vector3;

    /// `P Δg` is orthogonal to every infinitesimal rotation of `ḡ`, `Σ_c ḡ_c × (P Δg)_c = 0`,
    /// and `P` leaves a step that is already orthogonal unchanged (a projector).
    #[test]
    fn projection_removes_the_rotations_of_the_midpoint() {
        let mid = [
            Vector3::new(1.0, 0.2, -0.1),
            Vector3::new(-0.3, 0.9, 0.05),
            Vector3::new(0.1, 0.0, 0.02),
        ];
        let step = [
            Vector3::new(0.3, -0.7, 0.2),
            Vector3::new(0.1, 0.4, -0.5),
            Vector3::new(0.9, 0.2, 0.1),
        ];
        let p = orthogonal_to_rotations(&mid, &step).unwrap();
        let torque: Vector3<f64> = mid.iter().zip(&p).map(|(g, x)| cross(g, x)).sum();
        assert!(torque.norm() < 1e-14, "{torque}");
        let pp = orthogonal_to_rotations(&mid, &p).unwrap();
        for (a, b) in p.iter().zip(&pp) {
            assert!((a - b).norm() < 1e-14);
        }
        // A pure rotation step is removed entirely.
        let w = Vector3::new(0.2, -0.4, 0.7);
        let rotation: Vec<Vector3<f64>> = mid.iter().map(|g| w.cross(g)).collect();
        let removed = orthogonal_to_rotations(&mid, &rotation).unwrap();
        assert!(removed.iter().map(|v| v.norm()).sum::<f64>() < 1e-14);
    }
}
