//! The lane-batched evaluation of a general density: any `ψ(I)` over dot and triple
//! products, not only a quadratic one.
//!
//! The thin plate's curvature `b_αβ = r_αβ · n |n₀|²/|n|³`, `n = r_x × r_y` (thesis
//! eq. 6.21) makes its density non-quadratic over invariants that include the triple
//! products `r_αβ · (r_x × r_y)`. Per block of eight integration points:
//!
//! ```text
//! g_c   = Σ_I b_cI q_I                                gather (lanes)
//! I_k   = Σ_t c_t p_t(g),  p_t ∈ { g_a·g_b, g_a·(g_b × g_c) }     (lanes)
//! ψ, ψ', ψ''  over the N invariants                   compact duals, point by point
//! ∂ψ/∂g = Σ_k ψ'_k ∂I_k/∂g,  ∂(g_a·(g_b×g_c)) = (g_b×g_c, g_c×g_a, g_a×g_b)     (lanes)
//! H_cd  = Σ_kl ψ''_kl (∂I_k/∂g_c)(∂I_l/∂g_d)ᵀ + Σ_k ψ'_k ∂²I_k/∂g_c∂g_d            (lanes)
//! K_ab  = B U_ab,  U_ab[(p, c), J] = w Σ_d H_cd[a, b] b_dJ     one GEMM over all points
//! ```
//!
//! The density is written once over generic scalars and evaluated on
//! [`Hyper`]/[`Grad`] seeded with the invariants of each real lane (padding lanes are not
//! evaluated); the triple products' second derivatives are the skew blocks `±[g]×` of the
//! primitive's rule ([`crate::invariant::add_hessian`]). Everything around the density is
//! the same instruction for eight points, as for the quadratic dot-product terms of the
//! parent module, whose gather, force rows and GEMM accumulation it shares.

use super::{
    layout, reduce_forces, splat_coordinates, Batch, Block, Fixed, GemmRows, Lane, LANES, LANE_POOL, WORK,
    ZERO,
};
use crate::density::Density;
use crate::point::TermPoint;
use crate::scratch;
use crate::smalldual::{Grad, Hyper};

/// Blocks of at most this many real points compute their GEMM rows point by point
/// (eight-lane arithmetic on one or two points costs more than the scalar rows).
const SCALAR_ROWS: usize = 2;

thread_local! {
    /// The packed GEMM rows `U` of the tangent, reused across evaluations on a thread.
    static ROWS: std::cell::RefCell<Vec<Vec<f64>>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// The lane-batched forces and tangents of a term with a general density (see the module
/// docs); the term's points are passed to every evaluation (the batch holds only the shape
/// rows by lane).
#[derive(Clone, Debug)]
pub struct DualBatch<const N: usize> {
    batch: Batch<N>,
    /// `B[I, r]` of the GEMM accumulation over the real lanes only, `r = (block, c, lane)`
    /// with the blocks' `n_vec · len` rows packed: at `I · rows + r` (a term of nine points
    /// in blocks of eight and one has 9 rows per vector, not 16).
    shape_rows: Vec<f64>,
    /// The first packed row of every block.
    offsets: Vec<usize>,
}

impl<const N: usize> DualBatch<N> {
    /// The batch of a term's points, if the density qualifies: no linear map of its
    /// invariants and no enhanced parameters (those stay on the point-by-point path).
    pub fn new<Den: Density<N>>(
        density: &Den,
        points: &[TermPoint<Den::Point>],
        n_vec: usize,
        ns: usize,
    ) -> Option<Self> {
        if points.is_empty()
            || density.n_enhanced() > 0
            || points.iter().any(|p| density.linear_map(&p.point).is_some())
        {
            return None;
        }
        let blocks = layout(points, n_vec, ns);
        let mut offsets = Vec::with_capacity(blocks.len() + 1);
        offsets.push(0);
        for block in &blocks {
            offsets.push(offsets.last().unwrap() + n_vec * block.len);
        }
        let rows = *offsets.last().unwrap();
        let mut shape_rows = vec![0.0; ns * rows];
        for (block, &off) in blocks.iter().zip(&offsets) {
            for c in 0..n_vec {
                for i in 0..ns {
                    let b = block.b[c * ns + i].to_array();
                    let at = i * rows + off + c * block.len;
                    shape_rows[at..at + block.len].copy_from_slice(&b[..block.len]);
                }
            }
        }
        let mut batch = Batch::of_blocks(ns, n_vec, 0, blocks, None);
        // (the lane-layout rows of the quadratic path are not used)
        batch.shape_rows = Vec::new();
        Some(Self {
            batch,
            shape_rows,
            offsets,
        })
    }

    /// `Q += ∂W/∂q` of the term with `density` and `points` (those the batch was built
    /// from), returning `W`.
    pub fn add_force<Den: Density<N>>(
        &self,
        density: &Den,
        points: &[TermPoint<Den::Point>],
        q: &[f64],
        f: &mut [f64],
    ) -> f64 {
        let b = &self.batch;
        let (ns, nv) = (b.ns, b.n_vec);
        let mut work = scratch::take(&WORK, 2 * ns + 2 * nv, [ZERO; 3]);
        let (qs, rest) = work.split_at_mut(ns);
        let (force, rest) = rest.split_at_mut(ns);
        let (grad, g) = rest.split_at_mut(nv);
        splat_coordinates(q, qs);
        let mut energy = 0.0;
        for block in &b.blocks {
            b.gather(block, qs, g);
            let (psi, d1) = block.dual_gradient(density, points, &block.invariants(g));
            energy += (block.weight * psi).reduce_add();
            b.accumulate(block, g, &d1, grad, force);
        }
        reduce_forces(force, f);
        scratch::give(&WORK, work);
        energy
    }

    /// `Q += ∂W/∂q` and the upper block triangle of `K += ∂²W/∂q²` (blocks `J ≥ I`) of the
    /// term with `density` and `points`, by the GEMM accumulation; returns `W`.
    pub fn add_force_tangent<Den: Density<N>>(
        &self,
        density: &Den,
        points: &[TermPoint<Den::Point>],
        q: &[f64],
        f: &mut [f64],
        k: &mut [f64],
    ) -> f64 {
        let b = &self.batch;
        let (ns, nv) = (b.ns, b.n_vec);
        let rows = *self.offsets.last().unwrap();
        // (every part but the force sums is overwritten before it is read)
        let mut work = scratch::take_overwritten(&WORK, 2 * ns + 2 * nv + 2 * N * nv, [ZERO; 3]);
        let (qs, rest) = work.split_at_mut(ns);
        let (force, rest) = rest.split_at_mut(ns);
        let (grad, rest) = rest.split_at_mut(nv);
        let (g, rest) = rest.split_at_mut(nv);
        let (jac, e_lc) = rest.split_at_mut(N * nv);
        force.iter_mut().for_each(|f| *f = [ZERO; 3]);
        splat_coordinates(q, qs);
        // one block's rows by lane, then the real lanes' packed into `right`
        // (overwritten entirely by the blocks' rows)
        let mut block_rows = scratch::take_overwritten(&LANE_POOL, nv * 6 * ns, ZERO);
        let mut right = scratch::take_overwritten(&ROWS, rows * 6 * ns, 0.0);
        let mut hcd = scratch::take_overwritten(&LANE_POOL, 6 * nv * nv, ZERO);
        let mut d2 = [[ZERO; N]; N];
        let mut energy = 0.0;
        for (block, &off) in b.blocks.iter().zip(&self.offsets) {
            b.gather(block, qs, g);
            let (psi, d1) = block.dual_hessian(density, points, &block.invariants(g), &mut d2);
            energy += (block.weight * psi).reduce_add();
            b.accumulate(block, g, &d1, grad, force);
            let at = GemmRows {
                block,
                bi: 0,
                rows: nv,
                g,
                d1: &d1,
                d2: &d2,
                sparse: true,
            };
            let scratch = (&mut *jac, &mut *e_lc, &mut hcd[..]);
            let len = block.len;
            if len <= SCALAR_ROWS {
                // a remainder of one or two points (nine points: eight and one): the
                // kinematic Hessian by lane, the rows U point by point
                block.kinematic_hessian(nv, g, &d1, &d2, scratch, true);
                let h: &[f64] = bytemuck::cast_slice(&hcd);
                for l in 0..len {
                    let bp = &points[block.first + l].b;
                    for c in 0..nv {
                        let col = off + c * len + l;
                        for j in 0..ns {
                            let mut acc = [0.0; 6];
                            for d in 0..nv {
                                let bdj = bp[d * ns + j];
                                for (ab, u) in acc.iter_mut().enumerate() {
                                    *u += h[((c * nv + d) * 6 + ab) * LANES + l] * bdj;
                                }
                            }
                            for (ab, u) in acc.iter().enumerate() {
                                right[(j * 6 + ab) * rows + col] = *u;
                            }
                        }
                    }
                }
                continue;
            }
            // (the thin plates' five vectors r_x, r_y, r_xx, r_yy, r_xy unrolled)
            if nv == 5 {
                b.gemm_rows(Fixed::<5>, at, scratch, &mut block_rows, None);
            } else {
                b.gemm_rows(nv, at, scratch, &mut block_rows, None);
            }
            for (r, lanes) in block_rows.chunks_exact(nv).enumerate() {
                let out = &mut right[r * rows + off..][..nv * len];
                if len == LANES {
                    // (fixed-size copies, inlined: not a library call per vector)
                    for (o, u) in out.chunks_exact_mut(LANES).zip(lanes) {
                        o.copy_from_slice(u.as_array());
                    }
                } else {
                    for (c, u) in lanes.iter().enumerate() {
                        out[c * len..(c + 1) * len].copy_from_slice(&u.as_array()[..len]);
                    }
                }
            }
        }
        reduce_forces(force, f);
        scratch::give(&WORK, work);
        b.add_gemm_product(&right, &self.shape_rows, rows, k);
        for v in [hcd, block_rows] {
            scratch::give(&LANE_POOL, v);
        }
        scratch::give(&ROWS, right);
        energy
    }
}

impl<const N: usize> Block<N> {
    /// The real lanes' invariants, one array per invariant.
    #[inline(always)]
    fn lane_arguments(&self, inv: &[Lane; N]) -> [[f64; LANES]; N] {
        inv.map(|x| x.to_array())
    }

    /// `ψ` and `ψ'` over the invariants in every real lane, on first-order compact duals
    /// (zero in padding lanes).
    #[inline]
    fn dual_gradient<Den: Density<N>>(
        &self,
        density: &Den,
        points: &[TermPoint<Den::Point>],
        inv: &[Lane; N],
    ) -> (Lane, [Lane; N]) {
        let x = self.lane_arguments(inv);
        let mut psi = [0.0; LANES];
        let mut d1 = [[0.0; LANES]; N];
        for l in 0..self.len {
            let v = density.density(
                &Grad::seed(std::array::from_fn(|k| x[k][l])),
                &points[self.first + l].point,
            );
            psi[l] = v.re;
            for k in 0..N {
                d1[k][l] = v.eps[k];
            }
        }
        (Lane::new(psi), d1.map(Lane::new))
    }

    /// `ψ`, `ψ'` and `ψ''` over the invariants in every real lane, on second-order compact
    /// duals (zero in padding lanes); `ψ''` written into `d2`.
    #[inline]
    fn dual_hessian<Den: Density<N>>(
        &self,
        density: &Den,
        points: &[TermPoint<Den::Point>],
        inv: &[Lane; N],
        d2: &mut [[Lane; N]; N],
    ) -> (Lane, [Lane; N]) {
        let x = self.lane_arguments(inv);
        let mut psi = [0.0; LANES];
        let mut d1 = [[0.0; LANES]; N];
        // ψ''_km in lane l at (k N + m) LANES + l (a lane is eight contiguous f64)
        let h2: &mut [f64] = bytemuck::cast_slice_mut(d2.as_flattened_mut());
        if self.len < LANES {
            h2.fill(0.0);
        }
        for l in 0..self.len {
            let v = density.density(
                &Hyper::seed(std::array::from_fn(|k| x[k][l])),
                &points[self.first + l].point,
            );
            psi[l] = v.re;
            for k in 0..N {
                d1[k][l] = v.grad[k];
                // (the stored upper triangle, mirrored)
                for m in 0..N {
                    h2[(k * N + m) * LANES + l] = if m >= k { v.hess[k][m] } else { v.hess[m][k] };
                }
            }
        }
        (Lane::new(psi), d1.map(Lane::new))
    }
}
