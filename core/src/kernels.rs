//! The accumulation kernels of the fast path: forces and tangents from the point kernels
//! `∂ψ/∂g` and `∂²ψ/∂g∂g`.
//!
//! With `g_c = Σ_I b_cI q_I` the forces are `Q_I += w Σ_c b_cI ∂ψ/∂g_c`
//! (`ForceComponents`) and the tangent blocks `K_IJ += w Σ_cd b_cI H_cd b_dJ`, accumulated
//! by one of three schemes ([`Accumulation`]): Kronecker blocks
//! ([`accumulate_tangent_upper`]), invariant gradients (the dense accumulation,
//! [`add_dense_upper`]) or six matrix products over all points (GEMM). Only the upper block
//! triangle is accumulated; [`mirror_upper_blocks`] completes it once per element.

use crate::invariant::{Invariants, Primitive};
use crate::linalg::axpy;
use crate::point::{dense_row, SparseRows, TermPoint};
use nalgebra::{Matrix3, Vector3};

/// How the tangent is accumulated from the point kernels.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Accumulation {
    /// Kronecker blocks `b_cI H_cd b_dJ` over the kinematic vectors: cheapest for a few
    /// vectors (every term of the thin and midplane shell elements).
    Kronecker,
    /// Invariant gradients `G_k = ∂I_k/∂q`: `K = Σ w (Gᵀ ψ'' G + Σ_k ψ'_k ∂²I_k/∂q²)`, the
    /// first part one matrix product over all points, the second a scalar matrix `⊗ I₃` for
    /// dot-product invariants: cheapest when many kinematic vectors (tying points) feed few
    /// invariants. Dot products only.
    Dense,
    /// The Kronecker sum over all points at once as six matrix products: with
    /// `B[I, (p, c)] = b_pc,I` (all points' shape rows side by side) and
    /// `U_ab[(p, c), J] = w_p Σ_d H_p,cd[a, b] b_pd,J`, `K_ab = B U_ab` for the components
    /// `a ≤ b` (`K_ba = K_abᵀ` by the symmetry of the kinematic Hessian), by a blocked GEMM
    /// ([`crate::linalg::matmul`]). Cheapest for elements with many shape functions.
    Gemm,
}

/// Forces of the dense shape rows by component (`f_x[I]`, ...), added to the flat force
/// vector once per evaluation ([`ForceComponents::flush`]).
pub(crate) struct ForceComponents([Vec<f64>; 3]);

impl ForceComponents {
    pub(crate) fn new(ns: usize) -> Self {
        Self(std::array::from_fn(|_| vec![0.0; ns]))
    }

    /// `Q_I += w Σ_c b_cI ∂ψ/∂g_c` over the touched vectors `union`: dense rows by
    /// component, sparse rows straight into `f`.
    pub(crate) fn accumulate(
        &mut self,
        p_b: &SparseRows,
        bvals: &[f64],
        union: &[usize],
        w: f64,
        grad: &[Vector3<f64>],
        f: &mut [f64],
    ) {
        let ns = self.0[0].len();
        for &c in union {
            let gc = grad[c] * w;
            if dense_row(p_b.len_of(c), ns) {
                let bc = &bvals[c * ns..(c + 1) * ns];
                for (fx, &gx) in self.0.iter_mut().zip(gc.iter()) {
                    axpy(fx, gx, bc);
                }
            } else {
                add_sparse_row(p_b, bvals, c, &gc, f);
            }
        }
    }

    pub(crate) fn flush(&self, f: &mut [f64]) {
        for (x, fx) in self.0.iter().enumerate() {
            for (i, v) in fx.iter().enumerate() {
                f[3 * i + x] += v;
            }
        }
    }
}

pub(crate) fn all_dots(inv: &Invariants) -> bool {
    inv.terms
        .iter()
        .flatten()
        .all(|t| matches!(t.prim, Primitive::Dot(..)))
}

/// The cheaper tangent accumulation for the layouts of a term (estimated flop counts of
/// one point, the first): Kronecker `Σ_I |col I| |union| + Σ_J (J + 1) |col J|` 3×3 blocks
/// against dense `ndof² N / 2` plus the gradients.
pub(crate) fn choose_accumulation<P>(points: &[TermPoint<P>], ndof: usize) -> Accumulation {
    let Some(p) = points.first() else {
        return Accumulation::Kronecker;
    };
    if !points.iter().all(|p| all_dots(&p.layout.invariants)) {
        return Accumulation::Kronecker;
    }
    let ns = ndof / 3;
    let nu = p.layout.support.union.len();
    let cols = &p.b_columns;
    let mut kron = 0usize;
    for i in 0..ns {
        let ci = cols.len_of(i);
        kron += 9 * ci * nu + 9 * (i + 1) * ci;
    }
    let n = p.layout.invariants.len();
    let dense = ndof * ndof * n / 2 + n * n * ndof + 12 * ns * ns;
    // GEMM: the U rows (|union|² axpys of length ns per component, vectorized) plus the
    // point's share of the six products; it needs many shape functions and (point, vector)
    // rows to beat the blocks (measured: the 48-dof 4×4×2 and 72-dof 3×3×2 continuum
    // elements gain 35–40 %, the thin and midplane elements with ns · rows ≤ 810 do not).
    let nv = p.b_sparse.offsets.len().saturating_sub(1);
    let gemm = 3 * nu * nu * ns + 3 * ns * ns * nv / 2;
    let gemm_pays = ns * points.len() * nv >= 1000;
    if dense < kron && (dense < gemm || !gemm_pays) {
        Accumulation::Dense
    } else if gemm_pays && gemm < kron {
        Accumulation::Gemm
    } else {
        Accumulation::Kronecker
    }
}

thread_local! {
    /// Work arrays of the accumulations ([`crate::scratch`]).
    static SCRATCH: std::cell::RefCell<Vec<Vec<f64>>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// A zeroed work array of `len` entries from this thread's pool.
pub(crate) fn take_zeroed(len: usize) -> Vec<f64> {
    crate::scratch::take(&SCRATCH, len, 0.0)
}

/// Return a work array to this thread's pool.
pub(crate) fn give_back(v: Vec<f64>) {
    crate::scratch::give(&SCRATCH, v)
}

/// The upper block triangle of the dense accumulation: `K += K_full` (blocks `J ≥ I`) plus
/// `K_IJ += S_IJ I₃` with the scalar matrix `S` of the dot products' second derivatives.
pub fn add_dense_upper(k: &mut [f64], kfull: &[f64], s: impl Fn(usize, usize) -> f64, ns: usize) {
    let ndof = 3 * ns;
    for r in 0..ndof {
        let c0 = 3 * (r / 3);
        for (kc, v) in k[r * ndof + c0..(r + 1) * ndof]
            .iter_mut()
            .zip(&kfull[r * ndof + c0..(r + 1) * ndof])
        {
            *kc += v;
        }
    }
    for i in 0..ns {
        for j in i..ns {
            let v = s(i, j);
            for x in 0..3 {
                k[(3 * i + x) * ndof + 3 * j + x] += v;
            }
        }
    }
}

/// `Q_I += b_cI v` over the nonzeros of row `c` of `b`.
#[inline(always)]
fn add_sparse_row(b: &SparseRows, bvals: &[f64], c: usize, v: &Vector3<f64>, f: &mut [f64]) {
    for (i, bci) in b.row(c, bvals) {
        f[3 * i] += bci * v[0];
        f[3 * i + 1] += bci * v[1];
        f[3 * i + 2] += bci * v[2];
    }
}

/// `K_IJ += w Σ_cd b_cI H_cd b_dJ` for the blocks `J ≥ I`, via `T_Id = w Σ_c b_cI H_cd`,
/// over the touched vectors `union` and the nonzeros of `b` (given column by column:
/// `b_columns.row(I)` lists `(c, b_cI)`).
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn accumulate_tangent_upper(
    b_columns: &SparseRows,
    bvals: &[f64],
    union: &[usize],
    w: f64,
    n: usize,
    ns: usize,
    hess: &[Matrix3<f64>],
    t: &mut [Matrix3<f64>],
    k: &mut [f64],
) {
    let ndof = 3 * ns;
    if union.len() < n {
        // vectors outside the union (e.g. a frame-only vector) have zero Hessian blocks
        t.iter_mut().for_each(|x| *x = Matrix3::zeros());
    }
    for i in 0..ns {
        let row = &mut t[i * n..(i + 1) * n];
        for &d in union {
            let mut acc = Matrix3::zeros();
            for (c, bci) in b_columns.row(i, bvals) {
                acc += hess[c * n + d] * bci;
            }
            row[d] = acc * w;
        }
    }
    for j in 0..ns {
        for i in 0..=j {
            let mut acc = Matrix3::zeros();
            for (d, bdj) in b_columns.row(j, bvals) {
                acc += t[i * n + d] * bdj;
            }
            for a in 0..3 {
                let row = (3 * i + a) * ndof + 3 * j;
                for bb in 0..3 {
                    k[row + bb] += acc[(a, bb)];
                }
            }
        }
    }
}

/// Copy the upper block triangle (blocks `J ≥ I`, 3×3) of a row-major matrix into the lower.
pub fn mirror_upper_blocks(k: &mut [f64], ns: usize) {
    let ndof = 3 * ns;
    for i in 0..ns {
        for j in (i + 1)..ns {
            for a in 0..3 {
                for bb in 0..3 {
                    k[(3 * j + bb) * ndof + 3 * i + a] = k[(3 * i + a) * ndof + 3 * j + bb];
                }
            }
        }
        // diagonal block: symmetrize its own lower part from upper
        for a in 0..3 {
            for bb in (a + 1)..3 {
                let up = k[(3 * i + a) * ndof + 3 * i + bb];
                let lo = k[(3 * i + bb) * ndof + 3 * i + a];
                let s = 0.5 * (up + lo);
                k[(3 * i + a) * ndof + 3 * i + bb] = s;
                k[(3 * i + bb) * ndof + 3 * i + a] = s;
            }
        }
    }
}
