//! Forces and tangents of a quadratic dot-product term, eight integration points at a time.
//!
//! For a density that is exactly quadratic in its arguments ([`Density::quadratic`], with
//! its [`Expansion`] at every point) over invariants that are sums of dot products
//! `I_k = Σ_t c_t g_a·g_b` of kinematic vectors `g_c = Σ_I b_cI q_I`, the whole force
//! evaluation is a fixed sequence of small linear maps:
//!
//! ```text
//! g_c  = Σ_I b_cI q_I                      gather
//! I_k  = Σ_t c_t g_a · g_b                 invariants
//! a    = L I + Gᵀ α                        arguments (linear map, enhancement)
//! ψ'   = ψ̂' + ψ̂'' (a − â)                   the exact expansion about â
//! ∂ψ/∂g_a += c_t (Lᵀψ')_k g_b,  ∂ψ/∂g_b += c_t (Lᵀψ')_k g_a
//! Q_I += w Σ_c b_cI ∂ψ/∂g_c
//! ```
//!
//! with the same arithmetic as [`Term::density_derivatives`](crate::term::Term) (the
//! arguments are formed as `L I`, then the expansion's centre is subtracted, so the strain
//! is rounded as the oracle rounds it). The tangent needs only the constant `Lᵀψ̂''L` in
//! addition, by either accumulation of [`crate::term`]: the invariant gradients
//! (`Accumulation::Dense`, `K = Σ_p G_pᵀ (w Lᵀψ̂''L) G_p + S ⊗ I₃`) or the Kronecker rows of
//! the kinematic Hessian blocks (`Accumulation::Gemm`, `K_ab = B U_ab`), each finished by
//! one matrix product over all points (faer).
//!
//! [`Batch`] lays the points out *across the lanes* of an eight-wide SIMD vector
//! (`wide::f64x8`: one AVX-512 register, two AVX or four SSE2 ones): every step above is the
//! same instruction for eight points, and the lane sums are reduced once per element
//! instead of once per point and vector. (Plain `[f64; N]` arrays are not enough: after
//! unrolling the small fixed loops the compiler vectorizes across the matrix dimensions
//! instead, with gathers.) The last block of a term is padded with zero-weight lanes.
//!
//! **Enhanced strains.** With EAS the energy is quadratic in `α` too, so the element-level
//! condensation (thesis eq. 18.61–18.64, [`crate::eas`]) needs no local iteration: with
//! `h₀ = ∂W/∂α (q, 0)` and the constant `H = ∂²W/∂α² = Σ_p w G ψ̂'' Gᵀ` (factored once),
//! `α* = −H⁻¹ h₀` exactly, and `Q̃ = ∂W/∂q (q, α*)`, `K̃ = ∂²W/∂q² − Γ H⁻¹ Γᵀ` with
//! `Γ = Σ_p G_pᵀ (w Lᵀψ̂''Gᵀ)` from the same pass (one more pass over the points gathers
//! the kinematic vectors for `h₀`).

#![allow(clippy::needless_range_loop)]

use crate::density::Density;
use crate::invariant::Primitive;
use crate::kernels::{add_dense_upper, Accumulation};
use crate::linalg::{axpy, matmul};
use crate::point::TermPoint;
use crate::quadratic::Expansion;
use crate::scratch;
use faer::{Accum, MatMut, MatRef};
use nalgebra::{Cholesky, DMatrix, DVector, Dyn};
use wide::f64x8;

mod dual;
pub use dual::DualBatch;

/// Integration points per block.
pub const LANES: usize = 8;
/// One value per lane.
type Lane = f64x8;
const ZERO: Lane = f64x8::ZERO;

/// `c += a b` lane by lane (fused where the target has FMA).
#[inline(always)]
fn fma(a: &Lane, b: &Lane, c: &mut Lane) {
    *c = a.mul_add(*b, *c);
}

/// `a × b` lane by lane, with the arithmetic of [`crate::invariant::cross`].
#[inline(always)]
fn cross(a: &[Lane; 3], b: &[Lane; 3]) -> [Lane; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// A block of up to [`LANES`] points with the same invariant structure.
#[derive(Clone, Debug)]
struct Block<const N: usize> {
    /// The index of the block's first point in the term.
    first: usize,
    /// The number of real (not padding) lanes.
    len: usize,
    /// Quadrature weight times reference measure (zero in padding lanes).
    weight: Lane,
    /// `b[c · ns + I]`: the shape rows of the kinematic vectors.
    b: Vec<Lane>,
    /// The shape functions `I` with `b_cI ≠ 0` in some lane, for every vector `c`.
    support: Vec<Vec<usize>>,
    /// `(k, a, b)` of every invariant term `c_t g_a · g_b` of invariant `k`.
    terms: Vec<(usize, usize, usize)>,
    /// `c_t` by lane.
    coef: Vec<Lane>,
    /// `(k, [a, b, c])` of every invariant term `c_t g_a · (g_b × g_c)` of invariant `k`.
    triples: Vec<(usize, [usize; 3])>,
    /// Their `c_t` by lane.
    triple_coef: Vec<Lane>,
    /// For every vector `c`, the invariants `k` whose terms use it (ascending).
    touching: Vec<Vec<usize>>,
    /// The linear map `L` (none: the arguments are the invariants).
    map: Option<Box<[[Lane; N]; N]>>,
    /// The expansion: centre `â`, `ψ̂`, `ψ̂'`, `ψ̂''`.
    center: [Lane; N],
    value: Lane,
    gradient: [Lane; N],
    hessian: Box<[[Lane; N]; N]>,
    /// The enhancement `G` (row-major `A × N`).
    enhancement: Vec<Lane>,
    /// `Lᵀ ψ̂'' L`, the constant Hessian over the invariants.
    pulled: Box<[[Lane; N]; N]>,
    /// `∂²ψ/∂I∂α = Lᵀ ψ̂'' Gᵀ` (row-major `N × A`).
    invariant_alpha: Vec<Lane>,
}

/// The lane-batched evaluation of a term (see the module docs).
#[derive(Clone, Debug)]
pub struct Batch<const N: usize> {
    ns: usize,
    n_vec: usize,
    n_alpha: usize,
    blocks: Vec<Block<N>>,
    /// The factored `H = ∂²W/∂α²` (with enhanced parameters).
    alpha_alpha: Option<Cholesky<f64, Dyn>>,
    /// `B[I, r]` with the GEMM rows `r = (block, c, lane)`: at `I · rows + r`.
    shape_rows: Vec<Lane>,
}

thread_local! {
    /// The per-evaluation vectors (coordinates, forces, kinematics) and the tangent's work
    /// arrays, reused across evaluations on a thread ([`crate::scratch`]).
    static WORK: std::cell::RefCell<Vec<Vec<[Lane; 3]>>> = const { std::cell::RefCell::new(Vec::new()) };
    static LANE_POOL: std::cell::RefCell<Vec<Vec<Lane>>> = const { std::cell::RefCell::new(Vec::new()) };
    /// The GEMM accumulation's product `K_all`.
    static PRODUCT: std::cell::RefCell<Vec<Vec<f64>>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// `qs[I] = q_I` in every lane.
fn splat_coordinates(q: &[f64], qs: &mut [[Lane; 3]]) {
    for (i, qi) in qs.iter_mut().enumerate() {
        *qi = std::array::from_fn(|x| Lane::splat(q[3 * i + x]));
    }
}

/// `f_I += Σ_lanes force_I`.
fn reduce_forces(force: &[[Lane; 3]], f: &mut [f64]) {
    for (i, fi) in force.iter().enumerate() {
        for x in 0..3 {
            f[3 * i + x] += fi[x].reduce_add();
        }
    }
}

/// The invariant terms of a point: `(k, a, b)` of every dot product `g_a · g_b` and
/// `(k, [a, b, c])` of every triple product `g_a · (g_b × g_c)` of invariant `k`.
type Structure = (Vec<(usize, usize, usize)>, Vec<(usize, [usize; 3])>);

fn structure<P>(p: &TermPoint<P>) -> Structure {
    let (mut dots, mut triples) = (Vec::new(), Vec::new());
    for (k, tk) in p.layout.invariants.terms.iter().enumerate() {
        for t in tk {
            match t.prim {
                Primitive::Dot(a, b) => dots.push((k, a, b)),
                Primitive::Triple(a, b, c) => triples.push((k, [a, b, c])),
            }
        }
    }
    (dots, triples)
}

/// The coefficients of a point's dot-product and triple-product terms, in the order of
/// [`structure`].
fn coefficients<P>(p: &TermPoint<P>) -> (Vec<f64>, Vec<f64>) {
    let (mut dots, mut triples) = (Vec::new(), Vec::new());
    for t in p.layout.invariants.terms.iter().flatten() {
        match t.prim {
            Primitive::Dot(..) => dots.push(t.coef),
            Primitive::Triple(..) => triples.push(t.coef),
        }
    }
    (dots, triples)
}

/// The points in blocks of up to [`LANES`] consecutive points with the same invariant
/// structure: weights, shape rows and coefficients by lane (padding lanes repeat the last
/// point with zero weight and zero shape rows); the expansion data are left zero.
fn layout<P, const N: usize>(points: &[TermPoint<P>], n_vec: usize, ns: usize) -> Vec<Block<N>> {
    let mut blocks = Vec::new();
    let mut start = 0;
    while start < points.len() {
        let first = structure(&points[start]);
        let mut end = start + 1;
        while end < points.len() && end - start < LANES && structure(&points[end]) == first {
            end += 1;
        }
        let (dots, triples) = first;
        let pts = &points[start..end];
        let len = pts.len();
        let real = |l: usize| l < len;
        let pt = |l: usize| &pts[l.min(len - 1)];
        let by_lane = |v: &dyn Fn(usize) -> f64| Lane::new(std::array::from_fn(v));
        let coefs: Vec<(Vec<f64>, Vec<f64>)> = (0..LANES).map(|l| coefficients(pt(l))).collect();
        blocks.push(Block {
            first: start,
            len,
            weight: by_lane(&|l| if real(l) { pt(l).weight } else { 0.0 }),
            b: (0..n_vec * ns)
                .map(|i| by_lane(&|l| if real(l) { pt(l).b[i] } else { 0.0 }))
                .collect(),
            support: (0..n_vec)
                .map(|c| {
                    (0..ns)
                        .filter(|&i| (0..LANES).any(|l| real(l) && pt(l).b[c * ns + i] != 0.0))
                        .collect()
                })
                .collect(),
            coef: (0..dots.len()).map(|t| by_lane(&|l| coefs[l].0[t])).collect(),
            triple_coef: (0..triples.len()).map(|t| by_lane(&|l| coefs[l].1[t])).collect(),
            map: None,
            center: [ZERO; N],
            value: ZERO,
            gradient: [ZERO; N],
            hessian: Box::new([[ZERO; N]; N]),
            enhancement: Vec::new(),
            pulled: Box::new([[ZERO; N]; N]),
            invariant_alpha: Vec::new(),
            touching: (0..n_vec)
                .map(|c| {
                    (0..N)
                        .filter(|&k| {
                            dots.iter().any(|&(kk, a, b)| kk == k && (a == c || b == c))
                                || triples.iter().any(|&(kk, v)| kk == k && v.contains(&c))
                        })
                        .collect()
                })
                .collect(),
            terms: dots,
            triples,
        });
        start = end;
    }
    blocks
}

impl<const N: usize> Batch<N> {
    /// The batch of a term's points, if the term qualifies: a quadratic density (an
    /// expansion at every point) over dot-product invariants, and (with enhanced
    /// parameters) a positive definite `H`.
    pub fn new<Den: Density<N>>(
        density: &Den,
        points: &[TermPoint<Den::Point>],
        expansions: &[Expansion<N>],
        n_vec: usize,
        ns: usize,
    ) -> Option<Self> {
        if points.is_empty() || expansions.len() != points.len() {
            return None;
        }
        let mapped = density.linear_map(&points[0].point).is_some();
        let n_alpha = density.n_enhanced();
        let mut blocks = layout(points, n_vec, ns);
        for block in &mut blocks {
            if !block.triples.is_empty() {
                return None;
            }
            // padding lanes repeat the last point
            let lane_points = block.lane_points();
            let by_lane = |v: &dyn Fn(usize) -> f64| Lane::new(std::array::from_fn(v));
            let pt = |l: usize| &points[lane_points[l]];
            let ex = |l: usize| &expansions[lane_points[l]];
            if mapped
                != lane_points
                    .iter()
                    .all(|&i| density.linear_map(&points[i].point).is_some())
            {
                return None;
            }
            let map =
                |l: usize, r: usize, c: usize| density.linear_map(&pt(l).point).map_or(0.0, |m| m[r][c]);
            block.map = mapped.then(|| {
                Box::new(std::array::from_fn(|r| {
                    std::array::from_fn(|c| by_lane(&|l| map(l, r, c)))
                }))
            });
            block.center = std::array::from_fn(|r| by_lane(&|l| ex(l).center[r]));
            block.value = by_lane(&|l| ex(l).value);
            block.gradient = std::array::from_fn(|r| by_lane(&|l| ex(l).gradient[r]));
            *block.hessian =
                std::array::from_fn(|r| std::array::from_fn(|c| by_lane(&|l| ex(l).hessian[r][c])));
            block.enhancement = (0..n_alpha * N)
                .map(|jk| by_lane(&|l| density.enhancement(&pt(l).point)[jk]))
                .collect();
            *block.pulled = std::array::from_fn(|r| {
                std::array::from_fn(|c| {
                    by_lane(&|l| ex(l).pulled.as_deref().map_or(ex(l).hessian[r][c], |m| m[r][c]))
                })
            });
            block.invariant_alpha = (0..N * n_alpha)
                .map(|kj| by_lane(&|l| ex(l).invariant_alpha[kj]))
                .collect();
        }
        let alpha_alpha = if n_alpha == 0 {
            None
        } else {
            let mut hh = DMatrix::zeros(n_alpha, n_alpha);
            for (p, x) in points.iter().zip(expansions) {
                for i in 0..n_alpha {
                    for j in 0..n_alpha {
                        hh[(i, j)] += p.weight * x.alpha_alpha[i * n_alpha + j];
                    }
                }
            }
            Some(hh.cholesky()?)
        };
        Some(Self::of_blocks(ns, n_vec, n_alpha, blocks, alpha_alpha))
    }

    /// The batch of laid-out blocks, with the shape rows of the GEMM accumulation.
    fn of_blocks(
        ns: usize,
        n_vec: usize,
        n_alpha: usize,
        blocks: Vec<Block<N>>,
        alpha_alpha: Option<Cholesky<f64, Dyn>>,
    ) -> Self {
        // B[I, (block, c, lane)] of the GEMM accumulation
        let nr = blocks.len() * n_vec;
        let mut shape_rows = vec![ZERO; ns * nr];
        for (bi, block) in blocks.iter().enumerate() {
            for c in 0..n_vec {
                for i in 0..ns {
                    shape_rows[i * nr + bi * n_vec + c] = block.b[c * ns + i];
                }
            }
        }
        Self {
            ns,
            n_vec,
            n_alpha,
            blocks,
            alpha_alpha,
            shape_rows,
        }
    }

    /// Whether the enhanced parameters can be condensed ([`Batch::add_force`] with
    /// `condensed`): the density has some and `H` is positive definite.
    pub fn condenses(&self) -> bool {
        self.alpha_alpha.is_some()
    }

    /// `Q += ∂W/∂q`, returning `W`; `condensed`: the condensed `Q̃` at `α*(q)` and `W̃`
    /// (needs [`Batch::condenses`]), otherwise at `α = 0`.
    pub fn add_force(&self, q: &[f64], condensed: bool, f: &mut [f64]) -> f64 {
        let (ns, nv) = (self.ns, self.n_vec);
        let chol = self.alpha_alpha.as_ref().filter(|_| condensed);
        // the kinematic vectors of every block are kept for the second pass of EAS
        let kept = if chol.is_some() { self.blocks.len() } else { 1 };
        let mut work = scratch::take(&WORK, 2 * ns + nv * (1 + kept), [ZERO; 3]);
        let (qs, rest) = work.split_at_mut(ns);
        let (force, rest) = rest.split_at_mut(ns);
        let (grad, g_all) = rest.split_at_mut(nv);
        splat_coordinates(q, qs);
        let mut energy = 0.0;
        match chol {
            None => {
                for block in &self.blocks {
                    self.gather(block, qs, g_all);
                    let (psi, d1a) = block.arguments_gradient(g_all, &[]);
                    energy += (block.weight * psi).reduce_add();
                    self.accumulate(block, g_all, &block.pull_back(&d1a), grad, force);
                }
            }
            Some(chol) => {
                // α* = −H⁻¹ h(q, 0), then ψ, ψ' at α*
                for (block, g) in self.blocks.iter().zip(g_all.chunks_exact_mut(nv)) {
                    self.gather(block, qs, g);
                }
                let alpha = self.condensed_parameters(chol, g_all);
                for (block, g) in self.blocks.iter().zip(g_all.chunks_exact(nv)) {
                    let (psi, d1a) = block.arguments_gradient(g, alpha.as_slice());
                    energy += (block.weight * psi).reduce_add();
                    self.accumulate(block, g, &block.pull_back(&d1a), grad, force);
                }
            }
        }
        reduce_forces(force, f);
        scratch::give(&WORK, work);
        energy
    }

    /// `Q += ∂W/∂q` and the upper block triangle of `K += ∂²W/∂q²` (blocks `J ≥ I`, as
    /// [`Term::add_force_tangent_upper`](crate::term::Term::add_force_tangent_upper)) by the
    /// given accumulation, returning `W`; `condensed`: the condensed `Q̃`, `K̃ = K − Γ H⁻¹ Γᵀ`
    /// (thesis eq. 18.63–18.64) and `W̃` at `α*(q)`. `None` for the Kronecker accumulation,
    /// which stays point by point.
    pub fn add_force_tangent(
        &self,
        q: &[f64],
        condensed: bool,
        accumulation: Accumulation,
        f: &mut [f64],
        k: &mut [f64],
    ) -> Option<f64> {
        if accumulation == Accumulation::Kronecker {
            return None;
        }
        let (ns, nv, na) = (self.ns, self.n_vec, self.n_alpha);
        let ndof = 3 * ns;
        let nb = self.blocks.len();
        let chol = self.alpha_alpha.as_ref().filter(|_| condensed);
        // (every part but the force sums is overwritten before it is read)
        let gemm = accumulation == Accumulation::Gemm;
        let len = 2 * ns + nv * (1 + nb) + if gemm { 2 * N * nv } else { 0 };
        let mut work = scratch::take_overwritten(&WORK, len, [ZERO; 3]);
        let (qs, rest) = work.split_at_mut(ns);
        let (force, rest) = rest.split_at_mut(ns);
        let (grad, rest) = rest.split_at_mut(nv);
        let (g_all, rest) = rest.split_at_mut(nv * nb);
        let (jac, e_lc) = rest.split_at_mut(if gemm { N * nv } else { 0 });
        force.iter_mut().for_each(|f| *f = [ZERO; 3]);
        splat_coordinates(q, qs);
        for (block, g) in self.blocks.iter().zip(g_all.chunks_exact_mut(nv)) {
            self.gather(block, qs, g);
        }
        let alpha = match chol {
            None => DVector::zeros(0),
            Some(chol) => self.condensed_parameters(chol, g_all),
        };
        // GEMM operands as lanes: rows r = (block, k, lane) (dense) or (block, c, lane) (gemm)
        let rows = nb * if gemm { nv } else { N };
        // (both GEMM operands are overwritten entirely: not zeroed)
        let mut left = scratch::take_overwritten(&LANE_POOL, if gemm { 0 } else { ndof * rows }, ZERO); // G_k (dense)
        let mut right = scratch::take_overwritten(&LANE_POOL, rows * if gemm { 6 * ns } else { ndof }, ZERO); // U or P
        let mut smat = scratch::take(&LANE_POOL, if gemm { 0 } else { ns * ns }, ZERO);
        let mut gamma = scratch::take(&LANE_POOL, if chol.is_some() { ndof * na } else { 0 }, ZERO);
        let mut gk = scratch::take(&LANE_POOL, if gemm { 0 } else { N * ndof }, ZERO);
        let mut hcd = scratch::take(&LANE_POOL, if gemm { 6 * nv * nv } else { 0 }, ZERO);
        let mut energy = 0.0;
        for (bi, (block, g)) in self.blocks.iter().zip(g_all.chunks_exact(nv)).enumerate() {
            let (psi, d1a) = block.arguments_gradient(g, alpha.as_slice());
            energy += (block.weight * psi).reduce_add();
            let d1 = block.pull_back(&d1a);
            self.accumulate(block, g, &d1, grad, force);
            let w = block.weight;
            let d2 = &block.pulled;
            if gemm {
                let gamma = chol.is_some().then_some(&mut gamma[..]);
                let rows_of = GemmRows {
                    block,
                    bi,
                    rows,
                    g,
                    d1: &d1,
                    d2,
                    sparse: false,
                };
                let scratch = (&mut *jac, &mut *e_lc, &mut hcd[..]);
                if nv == 3 {
                    self.gemm_rows(Fixed::<3>, rows_of, scratch, &mut right, gamma);
                } else {
                    self.gemm_rows(nv, rows_of, scratch, &mut right, gamma);
                }
            } else {
                // G_k = ∂I_k/∂q, one term at a time: c_t (b_aI g_b + b_bI g_a)
                // (over the shape functions each vector touches: tying-point rows are sparse)
                gk.iter_mut().for_each(|v| *v = ZERO);
                for (t, &(kk, a, b)) in block.terms.iter().enumerate() {
                    let coef = block.coef[t];
                    let (ga, gb) = (g[a], g[b]);
                    let (sup_a, sup_b) = (&block.support[a], &block.support[b]);
                    let gkk = &mut gk[kk * ndof..(kk + 1) * ndof];
                    for (sup, gv, c) in [(sup_a, &gb, a), (sup_b, &ga, b)] {
                        for &i in sup {
                            let bci = coef * block.b[c * ns + i];
                            for x in 0..3 {
                                fma(&bci, &gv[x], &mut gkk[3 * i + x]);
                            }
                        }
                    }
                    // ∂²(g_a·g_b)/∂q_I∂q_J = (b_aI b_bJ + b_bI b_aJ) I₃
                    let s = w * d1[kk] * coef;
                    for (sup_i, ci, sup_j, cj) in [(sup_a, a, sup_b, b), (sup_b, b, sup_a, a)] {
                        for &i in sup_i {
                            let sci = s * block.b[ci * ns + i];
                            for &j in sup_j {
                                fma(&sci, &block.b[cj * ns + j], &mut smat[i * ns + j]);
                            }
                        }
                    }
                }
                for kk in 0..N {
                    for r in 0..ndof {
                        left[r * rows + bi * N + kk] = gk[kk * ndof + r];
                        let mut acc = ZERO;
                        for l in 0..N {
                            fma(&d2[kk][l], &gk[l * ndof + r], &mut acc);
                        }
                        right[r * rows + bi * N + kk] = w * acc;
                    }
                }
                if chol.is_some() {
                    // Γ += Σ_k G_kᵀ (w ∂²ψ/∂I_k∂α)
                    for (kk, gkk) in gk.chunks_exact(ndof).enumerate() {
                        for j in 0..na {
                            let wia = w * block.invariant_alpha[kk * na + j];
                            for (r, gr) in gkk.iter().enumerate() {
                                fma(gr, &wia, &mut gamma[r * na + j]);
                            }
                        }
                    }
                }
            }
        }
        reduce_forces(force, f);
        scratch::give(&WORK, work);
        let lanes_rows = LANES * rows;
        let right_f: &[f64] = bytemuck::cast_slice(&right);
        if gemm {
            self.add_gemm_product(right_f, bytemuck::cast_slice(&self.shape_rows), lanes_rows, k);
        } else {
            // K = Σ_p G_pᵀ P_p, one product over all points, plus S ⊗ I₃
            let mut kfull = vec![0.0; ndof * ndof];
            let left_f: &[f64] = bytemuck::cast_slice(&left);
            matmul(
                MatMut::from_row_major_slice_mut(&mut kfull, ndof, ndof),
                Accum::Replace,
                MatRef::from_row_major_slice(left_f, ndof, lanes_rows),
                MatRef::from_column_major_slice(right_f, lanes_rows, ndof),
            );
            add_dense_upper(k, &kfull, |i, j| smat[i * ns + j].reduce_add(), ns);
        }
        if let Some(chol) = chol {
            // K̃ = K − Γ H⁻¹ Γᵀ (upper block triangle); Q̃ and W̃ are already at α*
            // as M Mᵀ with Mᵀ = L⁻¹ Γᵀ (H = L Lᵀ): column r of Mᵀ is contiguous
            let mut mt = DMatrix::from_fn(na, ndof, |j, r| gamma[r * na + j].reduce_add());
            // (reads the lower triangle only; its diagonal is positive, so the solve succeeds)
            let solved = chol.l_dirty().solve_lower_triangular_mut(&mut mt);
            debug_assert!(solved);
            // the rows of Mᵀ (columns of M, contiguous): each row of K takes na axpys
            let m = mt.transpose();
            for r in 0..ndof {
                let c0 = 3 * (r / 3);
                let k_row = &mut k[r * ndof + c0..(r + 1) * ndof];
                for m_row in m.as_slice().chunks_exact(ndof) {
                    axpy(k_row, -m_row[r], &m_row[c0..]);
                }
            }
        }
        for v in [hcd, gk, gamma, smat, right, left] {
            scratch::give(&LANE_POOL, v);
        }
        Some(energy)
    }

    /// The GEMM accumulation's product and scatter: `K_all = B U` of the rows `U` of
    /// [`Batch::gemm_rows`] (row-major `6 ns × inner`) and the shape rows `B` (`b`,
    /// column-major `inner × ns`), added to the upper block triangle of `k`.
    fn add_gemm_product(&self, right_f: &[f64], b: &[f64], inner: usize, k: &mut [f64]) {
        let ns = self.ns;
        let ndof = 3 * ns;
        let lanes_rows = inner;
        // K_all = B U: K_ab[I, J] at I · 6ns + J · 6 + ab (both triangles: the
        // components a < b give K[3I + b, 3J + a] = K_ab[J, I])
        let width = 6 * ns;
        // (overwritten by the product)
        let mut kall = scratch::take_overwritten(&PRODUCT, ns * width, 0.0);
        // as K_allᵀ = Uᵀ Bᵀ (the same memory): the long dimension 6 ns is the rows of the
        // product, which the GEMM's kernels tile (few rows pad its panels)
        matmul(
            MatMut::from_column_major_slice_mut(&mut kall, width, ns),
            Accum::Replace,
            MatRef::from_row_major_slice(right_f, width, lanes_rows),
            MatRef::from_column_major_slice(b, lanes_rows, ns),
        );
        // K[3I + a, 3J + b] = K_ab[I, J] (a ≤ b), K[3I + b, 3J + a] = K_ab[J, I], row by
        // row of `k` (the upper block triangle J ≥ I)
        const INDEX: [[usize; 3]; 3] = [[0, 1, 2], [1, 3, 4], [2, 4, 5]];
        for i in 0..ns {
            for a in 0..3 {
                let row = &mut k[(3 * i + a) * ndof + 3 * i..(3 * i + a + 1) * ndof];
                for (j, kj) in (i..ns).zip(row.chunks_exact_mut(3)) {
                    let upper = &kall[i * width + j * 6..][..6];
                    let lower = &kall[j * width + i * 6..][..6];
                    for (b, v) in kj.iter_mut().enumerate() {
                        *v += if a <= b {
                            upper[INDEX[a][b]]
                        } else {
                            lower[INDEX[a][b]]
                        };
                    }
                }
            }
        }
        scratch::give(&PRODUCT, kall);
    }

    /// One block's rows of the GEMM accumulation: `U_ab[(p, c), J] = w Σ_d H_cd[a, b] b_dJ`
    /// at `(J · 6 + ab) · rows + (block, c)` (lanes), with the kinematic Hessian blocks
    /// `H_cd = Σ_kl ψ_kl (∂I_k/∂g_c)(∂I_l/∂g_d)ᵀ + Σ_k ψ'_k ∂²I_k/∂g_c∂g_d` (`S_cd I₃` of the
    /// dot products, the skew blocks `±[g]×` of the triple products);
    /// and (EAS) `Γ_{(I, x), j} += Σ_c b_cI w Σ_k (∂I_k/∂g_c)_x ∂²ψ/∂I_k∂α_j`. `nv` is the
    /// number of vectors, a compile-time constant for the common case of three.
    #[inline(always)]
    fn gemm_rows<V: Count>(
        &self,
        nv: V,
        at: GemmRows<'_, N>,
        (jac, e_lc, hcd): (&mut [[Lane; 3]], &mut [[Lane; 3]], &mut [Lane]),
        right: &mut [Lane],
        gamma: Option<&mut [Lane]>,
    ) {
        let GemmRows {
            block,
            bi,
            rows,
            g,
            d1,
            d2,
            sparse,
        } = at;
        let (ns, na) = (self.ns, self.n_alpha);
        let w = block.weight;
        block.kinematic_hessian(nv, g, d1, d2, (&mut *jac, &mut *e_lc, &mut *hcd), sparse);
        let nv = nv.n();
        // U: for each vector c, the components of a column J at once (the entries of w H_c·
        // stay in registers, each shape value is loaded once per group): all six with the
        // 32 registers of AVX-512, three at a time with the 16 of SSE2/AVX (an eight-lane
        // value takes two or four of them; six accumulators would spill)
        #[cfg(target_feature = "avx512f")]
        const GROUP: usize = 6;
        #[cfg(not(target_feature = "avx512f"))]
        const GROUP: usize = 3;
        let at = bi * nv;
        for c in 0..nv {
            let hc = &hcd[c * nv * 6..(c + 1) * nv * 6];
            for g0 in (0..6).step_by(GROUP) {
                for j in 0..ns {
                    let mut acc = [ZERO; GROUP];
                    for d in 0..nv {
                        let bdj = block.b[d * ns + j];
                        for (ab, u) in acc.iter_mut().enumerate() {
                            fma(&hc[d * 6 + g0 + ab], &bdj, u);
                        }
                    }
                    for (ab, u) in acc.iter().enumerate() {
                        right[(j * 6 + g0 + ab) * rows + at + c] = *u;
                    }
                }
            }
        }
        if let Some(gamma) = gamma {
            for c in 0..nv {
                for j in 0..na {
                    let mut v = [ZERO; 3];
                    for kk in 0..N {
                        let wia = w * block.invariant_alpha[kk * na + j];
                        for x in 0..3 {
                            fma(&jac[kk * nv + c][x], &wia, &mut v[x]);
                        }
                    }
                    for i in 0..ns {
                        let bci = &block.b[c * ns + i];
                        for x in 0..3 {
                            fma(bci, &v[x], &mut gamma[(3 * i + x) * na + j]);
                        }
                    }
                }
            }
        }
    }

    /// `α* = −H⁻¹ h(q, 0)` from the kinematic vectors of every block.
    fn condensed_parameters(&self, chol: &Cholesky<f64, Dyn>, g_all: &[[Lane; 3]]) -> DVector<f64> {
        let mut h = DVector::zeros(self.n_alpha);
        for (block, g) in self.blocks.iter().zip(g_all.chunks_exact(self.n_vec)) {
            let (_, d1a) = block.arguments_gradient(g, &[]);
            for j in 0..self.n_alpha {
                let mut s = ZERO;
                for k in 0..N {
                    fma(&block.enhancement[j * N + k], &d1a[k], &mut s);
                }
                h[j] += (block.weight * s).reduce_add();
            }
        }
        -chol.solve(&h)
    }

    /// `g_c = Σ_I b_cI q_I` in every lane.
    #[inline]
    fn gather(&self, block: &Block<N>, q: &[[Lane; 3]], g: &mut [[Lane; 3]]) {
        let ns = self.ns;
        // three vectors at a time, their nine sums in registers
        for (chunk, gc) in g.chunks_mut(3).enumerate() {
            let rows = &block.b[3 * chunk * ns..];
            match gc.len() {
                3 => gather_vectors::<3>(rows, ns, q, gc),
                2 => gather_vectors::<2>(rows, ns, q, gc),
                _ => gather_vectors::<1>(rows, ns, q, gc),
            }
        }
    }

    /// `Q_I += w Σ_c b_cI ∂ψ/∂g_c` into the lane partial sums, with
    /// `∂ψ/∂g_a += c_t d1_k g_b`, `∂ψ/∂g_b += c_t d1_k g_a` over the invariant terms.
    #[inline]
    fn accumulate(
        &self,
        block: &Block<N>,
        g: &[[Lane; 3]],
        d1: &[Lane; N],
        grad: &mut [[Lane; 3]],
        force: &mut [[Lane; 3]],
    ) {
        block.vector_gradient(g, d1, grad);
        self.add_rows(block, grad, force);
    }

    #[inline]
    fn add_rows(&self, block: &Block<N>, grad: &mut [[Lane; 3]], force: &mut [[Lane; 3]]) {
        let ns = self.ns;
        for gc in grad.iter_mut() {
            for gx in gc.iter_mut() {
                *gx *= block.weight;
            }
        }
        for (i, fi) in force.iter_mut().enumerate() {
            let mut acc = *fi;
            for (c, gc) in grad.iter().enumerate() {
                let bci = &block.b[c * ns + i];
                for x in 0..3 {
                    fma(bci, &gc[x], &mut acc[x]);
                }
            }
            *fi = acc;
        }
    }
}

/// `g_c = Σ_I b_cI q_I` for `M` consecutive vectors (rows `b[c · ns ..]`), accumulated in
/// registers.
#[inline(always)]
fn gather_vectors<const M: usize>(b: &[Lane], ns: usize, q: &[[Lane; 3]], g: &mut [[Lane; 3]]) {
    let mut acc = [[ZERO; 3]; M];
    for (i, qi) in q.iter().enumerate() {
        for (j, aj) in acc.iter_mut().enumerate() {
            let bci = &b[j * ns + i];
            for x in 0..3 {
                fma(bci, &qi[x], &mut aj[x]);
            }
        }
    }
    g.copy_from_slice(&acc);
}

/// A block's place in the GEMM rows and its kinematics at the evaluation.
struct GemmRows<'a, const N: usize> {
    block: &'a Block<N>,
    bi: usize,
    rows: usize,
    g: &'a [[Lane; 3]],
    d1: &'a [Lane; N],
    /// `∂²ψ/∂I∂I` (the block's constant `Lᵀψ̂''L` for a quadratic density).
    d2: &'a [[Lane; N]; N],
    /// Sum over the invariants touching each vector only ([`Block::kinematic_hessian`]).
    sparse: bool,
}

/// A loop count: a compile-time constant ([`Fixed`]) or a run-time `usize`, so that one
/// loop body serves both the common small case (unrolled) and the general one.
trait Count: Copy {
    fn n(self) -> usize;
}

#[derive(Clone, Copy)]
struct Fixed<const K: usize>;

impl<const K: usize> Count for Fixed<K> {
    #[inline(always)]
    fn n(self) -> usize {
        K
    }
}

impl Count for usize {
    #[inline(always)]
    fn n(self) -> usize {
        self
    }
}

/// The six components `(a, b)`, `a ≤ b`, of a symmetric 3×3 block.
const COMPONENTS: [(usize, usize); 6] = [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)];

impl<const N: usize> Block<N> {
    /// `w H_cd[a, b]` at `hcd[(c nv + d) 6 + ab]` (components `a ≤ b`): the kinematic
    /// Hessian blocks `H_cd = Σ_kl ψ''_kl (∂I_k/∂g_c)(∂I_l/∂g_d)ᵀ + Σ_k ψ'_k ∂²I_k/∂g_c∂g_d`
    /// in every lane, with `∂I_k/∂g_c` in `jac` and `E_lc = Σ_k ψ''_kl ∂I_k/∂g_c` in `e_lc`;
    /// `sparse`: the sums run over the invariants that touch each vector only (the same
    /// sums without their vanishing terms; the dense loops unroll better when all touch all).
    #[inline(always)]
    fn kinematic_hessian<V: Count>(
        &self,
        nv: V,
        g: &[[Lane; 3]],
        d1: &[Lane; N],
        d2: &[[Lane; N]; N],
        (jac, e_lc, hcd): (&mut [[Lane; 3]], &mut [[Lane; 3]], &mut [Lane]),
        sparse: bool,
    ) {
        let nv = nv.n();
        let w = self.weight;
        // ∂I_k/∂g_c, and E_lc = Σ_k ψ_kl ∂I_k/∂g_c
        self.invariant_jacobian(g, nv, jac);
        match sparse {
            false => {
                for l in 0..N {
                    for c in 0..nv {
                        let mut acc = [ZERO; 3];
                        for kk in 0..N {
                            for x in 0..3 {
                                fma(&d2[kk][l], &jac[kk * nv + c][x], &mut acc[x]);
                            }
                        }
                        e_lc[l * nv + c] = acc;
                    }
                }
                // w H_cd[a, b] at ((c nv + d) 6 + ab)
                for c in 0..nv {
                    for d in 0..nv {
                        for (ab, &(a, b)) in COMPONENTS.iter().enumerate() {
                            let mut acc = ZERO;
                            for l in 0..N {
                                fma(&e_lc[l * nv + c][a], &jac[l * nv + d][b], &mut acc);
                            }
                            hcd[(c * nv + d) * 6 + ab] = acc;
                        }
                    }
                }
            }
            true => {
                // the same sums over the invariants that touch the vector only (the others'
                // ∂I_k/∂g_c vanish): the thin plate's r_αβ enter one invariant each
                for l in 0..N {
                    for c in 0..nv {
                        let mut acc = [ZERO; 3];
                        for &kk in &self.touching[c] {
                            for x in 0..3 {
                                fma(&d2[kk][l], &jac[kk * nv + c][x], &mut acc[x]);
                            }
                        }
                        e_lc[l * nv + c] = acc;
                    }
                }
                for c in 0..nv {
                    for d in 0..nv {
                        let td = &self.touching[d];
                        for (ab, &(a, b)) in COMPONENTS.iter().enumerate() {
                            let mut acc = ZERO;
                            for &l in td {
                                fma(&e_lc[l * nv + c][a], &jac[l * nv + d][b], &mut acc);
                            }
                            hcd[(c * nv + d) * 6 + ab] = acc;
                        }
                    }
                }
            }
        }
        for (t, &(kk, a, b)) in self.terms.iter().enumerate() {
            let s = self.coef[t] * d1[kk];
            for (c, d) in [(a, b), (b, a)] {
                for ab in [0, 3, 5] {
                    hcd[(c * nv + d) * 6 + ab] += s;
                }
            }
        }
        // ∂²(g_a · (g_b × g_c)): the blocks (a, b) = −[g_c]×, (a, c) = [g_b]×,
        // (b, c) = −[g_a]× and their transposes (upper components (0,1), (0,2), (1,2) of
        // s [v]×: −s v₂, s v₁, −s v₀)
        for (t, &(kk, [a, b, c])) in self.triples.iter().enumerate() {
            let s = self.triple_coef[t] * d1[kk];
            let ms = -s;
            for (x, y, v, m) in [
                (a, b, c, ms),
                (b, a, c, s),
                (a, c, b, s),
                (c, a, b, ms),
                (b, c, a, ms),
                (c, b, a, s),
            ] {
                let h = &mut hcd[(x * nv + y) * 6..];
                fma(&m, &(-g[v][2]), &mut h[1]);
                fma(&m, &g[v][1], &mut h[2]);
                fma(&m, &(-g[v][0]), &mut h[4]);
            }
        }
        for h in hcd.iter_mut() {
            *h *= w;
        }
    }

    /// `∂I_k/∂g_c` at `jac[k · nv + c]`: `c_t g_b` for `g_a`, `c_t g_a` for `g_b`.
    #[inline]
    fn invariant_jacobian(&self, g: &[[Lane; 3]], nv: usize, jac: &mut [[Lane; 3]]) {
        jac.iter_mut().for_each(|j| *j = [ZERO; 3]);
        for (t, &(k, a, b)) in self.terms.iter().enumerate() {
            let coef = self.coef[t];
            for x in 0..3 {
                fma(&coef, &g[b][x], &mut jac[k * nv + a][x]);
                fma(&coef, &g[a][x], &mut jac[k * nv + b][x]);
            }
        }
        // ∂(g_a · (g_b × g_c)) = (g_b × g_c, g_c × g_a, g_a × g_b)
        for (t, &(k, v)) in self.triples.iter().enumerate() {
            let coef = self.triple_coef[t];
            for (i, &c) in v.iter().enumerate() {
                let e = cross(&g[v[(i + 1) % 3]], &g[v[(i + 2) % 3]]);
                for x in 0..3 {
                    fma(&coef, &e[x], &mut jac[k * nv + c][x]);
                }
            }
        }
    }

    /// The lane `l`'s point index (padding lanes repeat the last point).
    fn lane_points(&self) -> [usize; LANES] {
        std::array::from_fn(|l| self.first + l.min(self.len - 1))
    }

    /// The invariants `I_k = Σ_t c_t p_t(g)` in every lane, each primitive with the
    /// arithmetic of [`Primitive::eval`].
    #[inline]
    fn invariants(&self, g: &[[Lane; 3]]) -> [Lane; N] {
        let mut inv = [ZERO; N];
        for (t, &(k, a, b)) in self.terms.iter().enumerate() {
            let d = g[a][0] * g[b][0] + g[a][1] * g[b][1] + g[a][2] * g[b][2];
            inv[k] += d * self.coef[t];
        }
        for (t, &(k, [a, b, c])) in self.triples.iter().enumerate() {
            let e = cross(&g[b], &g[c]);
            let d = g[a][0] * e[0] + g[a][1] * e[1] + g[a][2] * e[2];
            inv[k] += d * self.triple_coef[t];
        }
        inv
    }

    /// `ψ` and `ψ'` over the arguments `L I (+ Gᵀ α)` by the expansion, in every lane.
    #[inline]
    fn arguments_gradient(&self, g: &[[Lane; 3]], alpha: &[f64]) -> (Lane, [Lane; N]) {
        let inv = self.invariants(g);
        let mut args = match &self.map {
            None => inv,
            Some(m) => {
                let mut args = [ZERO; N];
                for r in 0..N {
                    for c in 0..N {
                        args[r] += inv[c] * m[r][c];
                    }
                }
                args
            }
        };
        for (j, &aj) in alpha.iter().enumerate() {
            let aj = Lane::splat(aj);
            for k in 0..N {
                args[k] += aj * self.enhancement[j * N + k];
            }
        }
        // the expansion about the centre (as `quadratic::quadratic_at`)
        let mut d = [ZERO; N];
        for k in 0..N {
            d[k] = args[k] - self.center[k];
        }
        let mut grad = self.gradient;
        for r in 0..N {
            let mut s = ZERO;
            for c in 0..N {
                s += self.hessian[r][c] * d[c];
            }
            grad[r] += s;
        }
        let mut psi = ZERO;
        for k in 0..N {
            psi += (self.gradient[k] + grad[k]) * d[k];
        }
        (self.value + Lane::splat(0.5) * psi, grad)
    }

    /// `Lᵀ ψ'`: the gradient over the invariants.
    #[inline]
    fn pull_back(&self, d1a: &[Lane; N]) -> [Lane; N] {
        match &self.map {
            None => *d1a,
            Some(m) => {
                let mut d1 = [ZERO; N];
                for r in 0..N {
                    for c in 0..N {
                        fma(&m[r][c], &d1a[r], &mut d1[c]);
                    }
                }
                d1
            }
        }
    }

    /// `∂ψ/∂g_c` from the gradient over the invariants `d1`.
    #[inline]
    fn vector_gradient(&self, g: &[[Lane; 3]], d1: &[Lane; N], grad: &mut [[Lane; 3]]) {
        for gc in grad.iter_mut() {
            *gc = [ZERO; 3];
        }
        for (t, &(k, a, b)) in self.terms.iter().enumerate() {
            let s = self.coef[t] * d1[k];
            for x in 0..3 {
                let (ga, gb) = (g[a][x], g[b][x]);
                fma(&s, &gb, &mut grad[a][x]);
                fma(&s, &ga, &mut grad[b][x]);
            }
        }
        for (t, &(k, v)) in self.triples.iter().enumerate() {
            let s = self.triple_coef[t] * d1[k];
            for (i, &c) in v.iter().enumerate() {
                let e = cross(&g[v[(i + 1) % 3]], &g[v[(i + 2) % 3]]);
                for x in 0..3 {
                    fma(&s, &e[x], &mut grad[c][x]);
                }
            }
        }
    }
}
