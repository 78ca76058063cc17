//! The fast-path drivers of a [`Term`]: forces and tangents accumulated from its point
//! kernels by the Kronecker blocks, the invariant gradients or the GEMM
//! ([`Accumulation`]), and the dispatch to the lane-batched evaluation ([`crate::lanes`]).

use super::{PointKernel, Term};
use crate::arguments::{arguments, EnhancedPoint, EnhancedTotals};
use crate::density::Density;
use crate::interpolation::Interpolation;
use crate::invariant::Primitive;
use crate::kernels::{
    accumulate_tangent_upper, add_dense_upper, give_back, take_zeroed, Accumulation, ForceComponents,
};
use crate::lanes::Batch;
use crate::linalg::{axpy, matmul};
use crate::point::Coordinates;
use faer::{Accum, MatMut, MatRef};
use nalgebra::{Matrix3, Vector3};

impl<I: Interpolation, Den: Density<N>, const N: usize> Term<I, Den, N> {
    /// Forces and the upper block triangle of the tangent by the invariant-gradient
    /// accumulation ([`Accumulation::Dense`]), with the enhanced parameters `alpha`; with
    /// `enhanced`, also the element sums `h = ∂W/∂α`, `H = ∂²W/∂α²` and
    /// `Γ = ∂²W/∂q∂α` (row-major `ndof × A`). Returns `W`.
    pub fn dense_accumulate(
        &self,
        q: &[f64],
        alpha: &[f64],
        f: &mut [f64],
        k: &mut [f64],
        mut enhanced: Option<&mut EnhancedTotals>,
    ) -> f64 {
        let ns = I::N_SHAPE;
        let ndof = 3 * ns;
        let na = alpha.len();
        let np = self.points.len();
        let qc = Coordinates::new(q);
        let mut g = vec![Vector3::zeros(); self.n_vec()];
        // G_k of every point, rows (p, k): G[(p N + k) ndof + r]; P = w ψ'' G likewise.
        let mut g_all = take_zeroed(np * N * ndof);
        let mut p_all = take_zeroed(np * N * ndof);
        let mut smat = vec![0.0; ns * ns]; // Σ w ψ'_k ∂²I_k/∂q∂q / I₃, both triangles
        let mut d_all = vec![0.0; if enhanced.is_some() { np * N * na } else { 0 }];
        let mut ep = EnhancedPoint::new(0, na);
        let mut energy = 0.0;
        for (pi, p) in self.points.iter().enumerate() {
            self.gather_kinematics(p, &qc, &mut g);
            let w = p.weight;
            let args = arguments(&self.density, &p.point, Self::invariant_values(p, &g), alpha);
            let (psi, d1a, d2a) = self.argument_hessian(p, args);
            energy += w * psi;
            let (d1, d2) = self.invariant_derivatives(p, &d1a, &d2a);
            let gk = &mut g_all[pi * N * ndof..(pi + 1) * N * ndof];
            // G_k and the scalar second-derivative matrix of the dot products.
            let rows = &p.b_sparse;
            for (kk, tk) in p.layout.invariants.terms.iter().enumerate() {
                let gkk = &mut gk[kk * ndof..(kk + 1) * ndof];
                for t in tk {
                    let Primitive::Dot(a, b) = t.prim else {
                        unreachable!("dense accumulation with a non-dot invariant")
                    };
                    let (ga, gb) = (g[a] * t.coef, g[b] * t.coef);
                    for (i, bai) in rows.row(a, &p.b) {
                        for x in 0..3 {
                            gkk[3 * i + x] += bai * gb[x];
                        }
                    }
                    for (i, bbi) in rows.row(b, &p.b) {
                        for x in 0..3 {
                            gkk[3 * i + x] += bbi * ga[x];
                        }
                    }
                    // ∂²(g_a·g_b)/∂q_I∂q_J = (b_aI b_bJ + b_bI b_aJ) I₃ (tying vectors have
                    // few nonzeros: over the sparse rows)
                    let c = w * d1[kk] * t.coef;
                    if c != 0.0 {
                        for (i, bai) in rows.row(a, &p.b) {
                            let cai = c * bai;
                            for (j, bbj) in rows.row(b, &p.b) {
                                let v = cai * bbj;
                                smat[i * ns + j] += v;
                                smat[j * ns + i] += v;
                            }
                        }
                    }
                }
            }
            // Q += w Σ_k ψ'_k G_k
            for kk in 0..N {
                axpy(f, w * d1[kk], &gk[kk * ndof..(kk + 1) * ndof]);
            }
            // P = w ψ'' G
            let pk = &mut p_all[pi * N * ndof..(pi + 1) * N * ndof];
            for kk in 0..N {
                let pkk = &mut pk[kk * ndof..(kk + 1) * ndof];
                for l in 0..N {
                    let c = w * d2[kk][l];
                    if c != 0.0 {
                        axpy(pkk, c, &gk[l * ndof..(l + 1) * ndof]);
                    }
                }
            }
            if let Some(e) = enhanced.as_deref_mut() {
                // h, H, Γ with args = L I + Gᵀα (ψ', ψ'' over the arguments)
                self.enhanced_derivatives(p, &mut ep, &d1a, &d2a);
                for j in 0..na {
                    e.h[j] += w * ep.d_alpha[j];
                    for i in 0..na {
                        e.hh[i * na + j] += w * ep.d_aa[i * na + j];
                    }
                }
                // Γ = Σ_p G_pᵀ (w ∂²ψ/∂I∂α)_p: its right factor, rows (p, k)
                for (x, y) in d_all[pi * N * na..(pi + 1) * N * na].iter_mut().zip(&ep.d_ia) {
                    *x = w * y;
                }
            }
        }
        // K = Σ_p G_pᵀ P_p = G_allᵀ P_all, one matrix product over all points.
        let mut kfull = take_zeroed(ndof * ndof);
        let rows = np * N;
        // `g_all` is rows × ndof row-major, i.e. G_allᵀ (ndof × rows) column-major.
        let g_all_t = MatRef::from_column_major_slice(&g_all, ndof, rows);
        matmul(
            MatMut::from_row_major_slice_mut(&mut kfull, ndof, ndof),
            Accum::Replace,
            g_all_t,
            MatRef::from_row_major_slice(&p_all, rows, ndof),
        );
        if let Some(e) = enhanced {
            if na > 0 {
                // Γ += G_allᵀ D_all
                matmul(
                    MatMut::from_row_major_slice_mut(&mut e.gamma, ndof, na),
                    Accum::Add,
                    g_all_t,
                    MatRef::from_row_major_slice(&d_all, rows, na),
                );
            }
        }
        add_dense_upper(k, &kfull, |i, j| smat[i * ns + j], ns);
        give_back(g_all);
        give_back(p_all);
        give_back(kfull);
        energy
    }

    /// Accumulation of forces (and tangent, if `k` is given; Kronecker blocks, or one GEMM per
    /// component for [`Accumulation::Gemm`] terms) from any kernel that
    /// supplies `ψ, ∂ψ/∂g, ∂²ψ/∂g²` at a point. `f` has length `ndof`; `k` is row-major
    /// `ndof × ndof` and receives only its upper block triangle (blocks `J ≥ I`); call
    /// [`mirror_upper_blocks`](crate::kernels::mirror_upper_blocks) once after all terms. Returns the energy.
    pub fn drive<F>(&self, q: &[f64], f: &mut [f64], mut k: Option<&mut [f64]>, mut kernel: F) -> f64
    where
        F: PointKernel<Den::Point>,
    {
        if self.accumulation == Accumulation::Gemm {
            if let Some(kk) = k {
                return self.gemm_accumulate(q, f, kk, kernel);
            }
        }
        let n = self.n_vec();
        let ns = I::N_SHAPE;
        let qc = Coordinates::new(q);
        let mut g = vec![Vector3::zeros(); n];
        let mut grad = vec![Vector3::zeros(); n];
        let mut hess = vec![Matrix3::zeros(); n * n];
        let mut t = vec![Matrix3::zeros(); ns * n];
        let mut fc = ForceComponents::new(ns);
        let mut energy = 0.0;
        for p in &self.points {
            self.gather_kinematics(p, &qc, &mut g);
            let w = p.weight;
            let union = &p.layout.support.union;
            match k.as_deref_mut() {
                None => {
                    energy += w * kernel(p, &g, &mut grad, None);
                    fc.accumulate(&p.b_sparse, &p.b, union, w, &grad, f);
                }
                Some(kk) => {
                    energy += w * kernel(p, &g, &mut grad, Some(&mut hess));
                    fc.accumulate(&p.b_sparse, &p.b, union, w, &grad, f);
                    accumulate_tangent_upper(&p.b_columns, &p.b, union, w, n, ns, &hess, &mut t, kk);
                }
            }
        }
        fc.flush(f);
        energy
    }

    /// [`Term::drive`] with the tangent by [`Accumulation::Gemm`] (any kernel).
    pub fn gemm_accumulate<F>(&self, q: &[f64], f: &mut [f64], k: &mut [f64], mut kernel: F) -> f64
    where
        F: PointKernel<Den::Point>,
    {
        const COMPONENTS: [(usize, usize); 6] = [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)];
        let n = self.n_vec();
        let ns = I::N_SHAPE;
        let ndof = 3 * ns;
        let np = self.points.len();
        let rows = np * n; // rows (p, c) of U, columns (p, c) of B
        let qc = Coordinates::new(q);
        let mut fc = ForceComponents::new(ns);
        let mut g = vec![Vector3::zeros(); n];
        let mut grad = vec![Vector3::zeros(); n];
        let mut hess = vec![Matrix3::zeros(); n * n];
        let width = 6 * ns; // U = [U_00 U_01 U_02 U_11 U_12 U_22]: U[r, (ab, J)] at r · 6ns + ab · ns + J
        let mut u = take_zeroed(rows * width);
        let bcat = &self.b_all; // B[I, r] at r ns + I
        assert_eq!(bcat.len(), rows * ns, "gemm accumulation without its B matrix");
        let mut energy = 0.0;
        for (pi, p) in self.points.iter().enumerate() {
            self.gather_kinematics(p, &qc, &mut g);
            let w = p.weight;
            let union = &p.layout.support.union;
            energy += w * kernel(p, &g, &mut grad, Some(&mut hess));
            fc.accumulate(&p.b_sparse, &p.b, union, w, &grad, f);
            // U_ab[(p, c), :] = w Σ_d H_cd[a, b] b_d, one row segment at a time
            for &c in union {
                let r = pi * n + c;
                let row = &mut u[r * width..(r + 1) * width];
                for (seg, &(a, b)) in row.chunks_exact_mut(ns).zip(&COMPONENTS) {
                    for &d in union {
                        let v = w * hess[c * n + d][(a, b)];
                        if v != 0.0 {
                            axpy(seg, v, &p.b[d * ns..(d + 1) * ns]);
                        }
                    }
                }
            }
        }
        fc.flush(f);
        // K_all = B U: all six components in one product, K_ab[I, J] at I · 6ns + ab · ns + J
        let mut kall = take_zeroed(ns * width);
        // `bcat` is B (ns × rows) column-major; `u` and `kall` are row-major.
        matmul(
            MatMut::from_row_major_slice_mut(&mut kall, ns, width),
            Accum::Replace,
            MatRef::from_column_major_slice(bcat, ns, rows),
            MatRef::from_row_major_slice(&u, rows, width),
        );
        // Scatter the upper block triangle: K[3I + a, 3J + b] = K_ab[I, J] (a ≤ b), K_ba[J, I].
        for i in 0..ns {
            for j in i..ns {
                for (ab, &(a, b)) in COMPONENTS.iter().enumerate() {
                    k[(3 * i + a) * ndof + 3 * j + b] += kall[i * width + ab * ns + j];
                    if a != b {
                        k[(3 * i + b) * ndof + 3 * j + a] += kall[j * width + ab * ns + i];
                    }
                }
            }
        }
        give_back(u);
        give_back(kall);
        energy
    }

    /// Internal forces `Q = ∂W/∂q` by the fast path, accumulated into `f`. Returns `W`.
    ///
    /// A quadratic density over dot-product invariants is evaluated eight points at a time
    /// ([`crate::lanes`]), any other point by point.
    pub fn add_force(&self, q: &[f64], f: &mut [f64]) -> f64 {
        match &self.batch {
            Some(batch) => batch.add_force(q, false, f),
            None => self.add_force_pointwise(q, f),
        }
    }

    /// [`Term::add_force`] point by point (the kernel of [`Term::density_derivatives`]).
    pub fn add_force_pointwise(&self, q: &[f64], f: &mut [f64]) -> f64 {
        self.drive(q, f, None, |p, g, grad, _| {
            self.density_derivatives(p, g, grad, None)
        })
    }

    /// The lane-batched force evaluation, if the term has one.
    pub fn batch(&self) -> Option<&Batch<N>> {
        self.batch.as_ref()
    }

    /// Forces and the upper block triangle of the tangent `K = ∂²W/∂q²` by the fast path,
    /// accumulated. Returns `W`. The dense and GEMM accumulations of a quadratic density
    /// over dot products are batched ([`crate::lanes`]); the Kronecker blocks stay point by
    /// point.
    pub fn add_force_tangent_upper(&self, q: &[f64], f: &mut [f64], k: &mut [f64]) -> f64 {
        if let Some(w) = self
            .batch
            .as_ref()
            .and_then(|b| b.add_force_tangent(q, false, self.accumulation, f, k))
        {
            return w;
        }
        self.add_force_tangent_pointwise(q, f, k)
    }

    /// [`Term::add_force_tangent_upper`] point by point.
    pub fn add_force_tangent_pointwise(&self, q: &[f64], f: &mut [f64], k: &mut [f64]) -> f64 {
        match self.accumulation {
            Accumulation::Dense => self.dense_accumulate(q, &[], f, k, None),
            Accumulation::Kronecker | Accumulation::Gemm => self.drive(q, f, Some(k), |p, g, grad, h| {
                self.density_derivatives(p, g, grad, h)
            }),
        }
    }
}
