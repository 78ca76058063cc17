//! An energy term: a density integrated over the element with its own quadrature rule.
//!
//! # The fast path
//!
//! At every integration point the kinematic vectors are linear in the element coordinates
//! with Kronecker structure, `g_c = Σ_I b_cI q_I` (`q_I ∈ R³`, `b_cI` scalar shape-function
//! derivatives, precomputed once). With `ψ` the density and `w` the integration weight,
//!
//! ```text
//! Q_I  += w Σ_c b_cI ∂ψ/∂g_c
//! K_IJ += w Σ_c Σ_d b_cI (∂²ψ/∂g_c∂g_d) b_dJ          (3×3 blocks)
//! ```
//!
//! `∂ψ/∂g` and `∂²ψ/∂g²` come from forward-mode AD of the density over its few invariants
//! (see [`crate::invariant`]); [`Term::drive`] does the Kronecker accumulation for any
//! kernel that supplies them, which is also how a benchmark compares a hand-derived kernel
//! on equal terms.
//!
//! # The oracle
//!
//! [`Term::energy_generic`] evaluates the total energy of the term on any scalar, with the
//! shape functions re-evaluated from the interpolation; second-order duals over all
//! element coordinates make it the reference for the fast path.

use crate::density::{Density, KinematicVector, Measure, Prepared, Site};
use crate::interpolation::{shape_derivatives, Interpolation, ShapeDerivatives};
use crate::invariant::{add_gradient, add_gradient_slots, add_hessian_upper, Invariants, Primitive};
use crate::lanes::Batch;
use crate::quadratic::Expansion;
use crate::quadrature::CellRule;
use crate::scalar::Scalar;
use crate::smalldual::{Grad, Hyper};
use nalgebra::{Matrix3, Vector3};
use std::marker::PhantomData;
use std::sync::Arc;

/// Reference data of a term at one integration point.
#[derive(Clone, Debug)]
pub struct TermPoint<P> {
    /// Index of the point in its term.
    pub index: usize,
    /// Reference coordinates of the point.
    pub xi: [f64; 3],
    /// Quadrature weight times the reference measure (`dA` or `dV` per `dξ dη (dζ)`).
    pub weight: f64,
    /// Row-major `n_vec × n_shape`: `b[c * n_shape + I]`.
    pub b: Vec<f64>,
    /// The nonzero entries of `b`, row by row (tying-point vectors touch few shape
    /// functions): the accumulation visits only these.
    pub b_sparse: SparseRows,
    /// The nonzero entries of `b`, column by column (`(c, b_cI)` for shape `I`).
    pub b_columns: SparseRows,
    /// The density's reference data at the point.
    pub point: P,
    /// The invariants and their sparsity, shared by all points of a term that have the
    /// same invariants (all of them, unless coefficients vary, as with ANS weights).
    pub layout: Arc<InvariantLayout>,
}

/// The nonzero pattern of a row-major matrix `b` (`rows × cols`), row by row or column by
/// column; the values stay in `b` (compact: two bytes per nonzero).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SparseRows {
    /// Line `c` (a row, or a column if `transposed`) is `index[offsets[c]..offsets[c + 1]]`.
    pub offsets: Vec<u32>,
    pub index: Vec<u16>,
    /// Lines are the columns of `b`.
    transposed: bool,
    /// `cols` of `b`.
    stride: usize,
}

impl SparseRows {
    fn pattern(lines: usize, len: usize, nonzero: impl Fn(usize, usize) -> bool) -> (Vec<u32>, Vec<u16>) {
        let mut offsets = vec![0];
        let mut index = Vec::new();
        for c in 0..lines {
            index.extend((0..len).filter(|&j| nonzero(c, j)).map(|j| j as u16));
            offsets.push(index.len() as u32);
        }
        (offsets, index)
    }

    /// The nonzeros of the rows of the row-major matrix `m` with `cols` columns.
    pub fn new(m: &[f64], cols: usize) -> Self {
        let rows = m.len() / cols;
        let (offsets, index) = Self::pattern(rows, cols, |c, j| m[c * cols + j] != 0.0);
        Self {
            offsets,
            index,
            transposed: false,
            stride: cols,
        }
    }

    /// The nonzeros of the columns of the row-major matrix `m` with `cols` columns (line
    /// `i` lists the rows `c` with `m[c, i] ≠ 0`).
    pub fn columns(m: &[f64], cols: usize) -> Self {
        let rows = m.len() / cols;
        let (offsets, index) = Self::pattern(cols, rows, |i, c| m[c * cols + i] != 0.0);
        Self {
            offsets,
            index,
            transposed: true,
            stride: cols,
        }
    }

    /// Number of nonzeros of line `c`.
    #[inline(always)]
    pub fn len_of(&self, c: usize) -> usize {
        (self.offsets[c + 1] - self.offsets[c]) as usize
    }

    /// The nonzeros `(index, value)` of line `c`, values read from `m` (the matrix the
    /// pattern was built from).
    #[inline(always)]
    pub fn row<'a>(&'a self, c: usize, m: &'a [f64]) -> impl Iterator<Item = (usize, f64)> + 'a {
        let r = self.offsets[c] as usize..self.offsets[c + 1] as usize;
        let (stride, transposed) = (self.stride, self.transposed);
        self.index[r].iter().map(move |&j| {
            let j = j as usize;
            let v = if transposed {
                m[j * stride + c]
            } else {
                m[c * stride + j]
            };
            (j, v)
        })
    }
}

/// The invariants of a density at a point and which kinematic vectors they touch.
#[derive(Clone, Debug, PartialEq)]
pub struct InvariantLayout {
    pub invariants: Invariants,
    pub support: InvariantSupport,
}

/// The sparsity of the invariants' gradients at a point, computed once in [`Term::new`]:
/// invariant `k` depends on the kinematic vectors `vector[offsets[k]..offsets[k + 1]]`
/// only. Its gradient `∂I_k/∂g` is stored compactly, one 3-vector per such *slot*, and the
/// chain rule of the fast path visits only these blocks.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct InvariantSupport {
    /// Slot range of each invariant (`N + 1` entries).
    pub offsets: Vec<usize>,
    /// Kinematic vector of each slot.
    pub vector: Vec<usize>,
    /// Position of each slot's vector in `union`.
    pub upos: Vec<usize>,
    /// For every invariant term (flattened over invariants, in order), the slots of its
    /// primitive's arguments.
    pub term_slots: Vec<[usize; 3]>,
    /// The kinematic vectors touched by any invariant, ascending.
    pub union: Vec<usize>,
    /// Invariant of each slot.
    pub invariant: Vec<usize>,
    /// The slots of union vector `u`: `by_union[by_union_offsets[u]..by_union_offsets[u + 1]]`.
    pub by_union: Vec<usize>,
    pub by_union_offsets: Vec<usize>,
}

impl InvariantSupport {
    /// The support of a set of invariants.
    pub fn new(inv: &Invariants) -> Self {
        let args = |p: &Primitive| -> Vec<usize> {
            match *p {
                Primitive::Dot(a, b) => vec![a, b],
                Primitive::Triple(a, b, c) => vec![a, b, c],
            }
        };
        let mut offsets = vec![0];
        let mut vector = Vec::new();
        let mut term_slots = Vec::new();
        for terms in &inv.terms {
            let start = vector.len();
            let mut touched: Vec<usize> = terms.iter().flat_map(|t| args(&t.prim)).collect();
            touched.sort_unstable();
            touched.dedup();
            vector.extend_from_slice(&touched);
            for t in terms {
                let mut ts = [0; 3];
                for (slot, a) in ts.iter_mut().zip(args(&t.prim)) {
                    *slot = start + touched.binary_search(&a).expect("touched vector");
                }
                term_slots.push(ts);
            }
            offsets.push(vector.len());
        }
        let mut union = vector.clone();
        union.sort_unstable();
        union.dedup();
        let upos: Vec<usize> = vector
            .iter()
            .map(|v| union.binary_search(v).expect("vector in union"))
            .collect();
        let invariant = (0..inv.terms.len())
            .flat_map(|k| std::iter::repeat_n(k, offsets[k + 1] - offsets[k]))
            .collect();
        let mut by_union = Vec::with_capacity(vector.len());
        let mut by_union_offsets = vec![0];
        for u in 0..union.len() {
            by_union.extend((0..vector.len()).filter(|&s| upos[s] == u));
            by_union_offsets.push(by_union.len());
        }
        Self {
            offsets,
            vector,
            upos,
            term_slots,
            union,
            invariant,
            by_union,
            by_union_offsets,
        }
    }

    /// Number of slots.
    pub fn n_slots(&self) -> usize {
        self.vector.len()
    }
}

/// Stack capacity (3-vectors) of the chain-rule scratch; larger supports use the heap.
const STACK_SLOTS: usize = 32;
const STACK_UNION: usize = 16;

/// `a bᵀ`.
#[inline(always)]
pub fn outer(a: &Vector3<f64>, b: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(
        a[0] * b[0],
        a[0] * b[1],
        a[0] * b[2],
        a[1] * b[0],
        a[1] * b[1],
        a[1] * b[2],
        a[2] * b[0],
        a[2] * b[1],
        a[2] * b[2],
    )
}

/// Derivatives of a density with respect to its enhanced parameters `α` at one point
/// (see [`Term::density_derivatives_enhanced`]).
#[derive(Clone, Debug)]
pub struct EnhancedPoint {
    /// `∂ψ/∂α_j`.
    pub d_alpha: Vec<f64>,
    /// `∂²ψ/∂α_i∂α_j`, row-major `A × A`.
    pub d_aa: Vec<f64>,
    /// `∂²ψ/∂g_c∂α_j` at index `c · A + j`.
    pub d_ga: Vec<Vector3<f64>>,
    /// `∂²ψ/∂I_k∂α_j` over the invariants, row-major `N × A`.
    pub d_ia: Vec<f64>,
    /// Scratch: `ψ'' Gᵀ` over the arguments, row-major `N × A`.
    args_alpha: Vec<f64>,
}

impl EnhancedPoint {
    pub fn new(n_vec: usize, n_alpha: usize) -> Self {
        Self {
            d_alpha: vec![0.0; n_alpha],
            d_aa: vec![0.0; n_alpha * n_alpha],
            d_ga: vec![Vector3::zeros(); n_vec * n_alpha],
            d_ia: Vec::new(),
            args_alpha: Vec::new(),
        }
    }

    /// The `α` derivatives at a point from `ψ'` over the arguments and the constant blocks
    /// `G ψ'' Gᵀ` (`d_aa`), `Lᵀ ψ'' Gᵀ` (`d_ia`) of a quadratic density
    /// ([`crate::quadratic::Expansion`]).
    pub fn from_constants<const N: usize>(
        &mut self,
        d1a: &[f64; N],
        genh: &[f64],
        d_aa: &[f64],
        d_ia: &[f64],
    ) {
        let na = self.d_alpha.len();
        for j in 0..na {
            self.d_alpha[j] = (0..N).map(|k| genh[j * N + k] * d1a[k]).sum();
        }
        self.d_aa.copy_from_slice(d_aa);
        self.d_ia.clear();
        self.d_ia.extend_from_slice(d_ia);
    }

    /// The `α` derivatives at a point from `ψ'`, `ψ''` over the arguments
    /// `args = L I + Gᵀα` (thesis eq. 18.58–18.59 in the density's arguments):
    /// `∂ψ/∂α = G ψ'`, `∂²ψ/∂α² = G ψ'' Gᵀ` and `∂²ψ/∂I∂α = Lᵀ ψ'' Gᵀ` (into
    /// [`EnhancedPoint::d_ia`]); `d_ga` is left to the caller.
    pub fn from_arguments<const N: usize>(
        &mut self,
        d1a: &[f64; N],
        d2a: &[[f64; N]; N],
        genh: &[f64],
        lmap: Option<&[[f64; N]; N]>,
    ) {
        let na = self.d_alpha.len();
        self.args_alpha.resize(N * na, 0.0);
        self.d_ia.resize(N * na, 0.0);
        let ma = &mut self.args_alpha;
        for r in 0..N {
            for j in 0..na {
                ma[r * na + j] = (0..N).map(|l| d2a[r][l] * genh[j * N + l]).sum();
            }
        }
        for j in 0..na {
            self.d_alpha[j] = (0..N).map(|k| genh[j * N + k] * d1a[k]).sum();
            for i in 0..na {
                self.d_aa[i * na + j] = (0..N).map(|k| genh[i * N + k] * ma[k * na + j]).sum();
            }
        }
        match lmap {
            None => self.d_ia.copy_from_slice(ma),
            Some(l) => {
                for (k, row) in self.d_ia.chunks_exact_mut(na.max(1)).enumerate().take(N) {
                    for (j, x) in row.iter_mut().enumerate() {
                        *x = (0..N).map(|r| l[r][k] * ma[r * na + j]).sum();
                    }
                }
            }
        }
    }
}

/// A point kernel of [`Term::drive`]: from the reference data of a point and its kinematic
/// vectors `g`, the density `ψ`, writing `∂ψ/∂g` and (if asked) the blocks of `∂²ψ/∂g∂g`.
pub trait PointKernel<P>:
    FnMut(&TermPoint<P>, &[Vector3<f64>], &mut [Vector3<f64>], Option<&mut [Matrix3<f64>]>) -> f64
{
}

impl<P, F> PointKernel<P> for F where
    F: FnMut(&TermPoint<P>, &[Vector3<f64>], &mut [Vector3<f64>], Option<&mut [Matrix3<f64>]>) -> f64
{
}

/// A density `Den` with `N` invariants integrated over an element of interpolation `I`.
#[derive(Clone, Debug)]
pub struct Term<I: Interpolation, Den: Density<N>, const N: usize> {
    density: Den,
    kinematics: Vec<KinematicVector>,
    rule: CellRule,
    half: [f64; 3],
    points: Vec<TermPoint<Den::Point>>,
    /// The tangent accumulation chosen for the term's layouts.
    accumulation: Accumulation,
    /// `B[I, (p, c)]` of [`Accumulation::Gemm`]: all points' rows of `b` side by side
    /// (at `(p n + c) ns + I`); empty for the other accumulations.
    b_all: Vec<f64>,
    /// The exact expansion of a quadratic density at every point ([`Density::quadratic`]);
    /// empty for other densities.
    expansions: Vec<Expansion<N>>,
    /// The lane-batched force evaluation, for a quadratic density over dot products
    /// ([`crate::lanes`]).
    batch: Option<Batch<N>>,
    _interp: PhantomData<I>,
}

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
    /// (`matrixmultiply`). Cheapest for elements with many shape functions.
    Gemm,
}

/// Gather `Σ_I b_I q_I` for one kinematic vector.
#[inline]
fn gather<D: Scalar>(b: &[f64], q: &[Vector3<D>]) -> Vector3<D> {
    let mut g = Vector3::new(D::zero(), D::zero(), D::zero());
    for (bi, qi) in b.iter().zip(q) {
        if *bi != 0.0 {
            g += qi * D::from(*bi);
        }
    }
    g
}

/// Reference measure factor at a point: `|r₀,x × r₀,y|` or `det[r₀,x r₀,y r₀,z]`, times
/// the half extents that turn `dξ dη (dζ)` into physical `dx dy (dz)`.
pub fn reference_measure(
    measure: Measure,
    sd: &ShapeDerivatives<f64>,
    q0: &[Vector3<f64>],
    half: [f64; 3],
) -> f64 {
    let rx = gather(&sd.n_x, q0);
    let ry = gather(&sd.n_y, q0);
    match measure {
        Measure::Area => rx.cross(&ry).norm() * half[0] * half[1],
        Measure::Volume => {
            let rz = gather(&sd.n_z, q0);
            rx.cross(&ry).dot(&rz) * half[0] * half[1] * half[2]
        }
    }
}

/// View a flat coordinate slice as nodal 3-vectors.
pub fn as_vectors<D: Scalar>(q: &[D]) -> Vec<Vector3<D>> {
    q.chunks_exact(3)
        .map(|c| Vector3::new(c[0], c[1], c[2]))
        .collect()
}

/// Element coordinates prepared for the gathers `g_c = Σ_I b_cI q_I`: the nodal vectors,
/// for sparse shape rows (tying points), and their three components side by side, for
/// dense rows (three dot products that vectorize).
#[derive(Clone, Debug)]
pub struct Coordinates {
    /// The nodal vectors `q_I`.
    pub vectors: Vec<Vector3<f64>>,
    /// `components[x][I] = (q_I)_x`.
    components: [Vec<f64>; 3],
}

impl Coordinates {
    /// From the flat coordinates (`3 · N_SHAPE`).
    pub fn new(q: &[f64]) -> Self {
        Self {
            vectors: as_vectors(q),
            components: std::array::from_fn(|x| q.iter().skip(x).step_by(3).copied().collect()),
        }
    }
}

/// Whether a shape row with `nonzeros` of `ns` entries is gathered densely.
#[inline(always)]
fn dense_row(nonzeros: usize, ns: usize) -> bool {
    4 * nonzeros >= 3 * ns
}

/// Forces of the dense shape rows by component (`f_x[I]`, ...), added to the flat force
/// vector once per evaluation ([`ForceComponents::flush`]).
struct ForceComponents([Vec<f64>; 3]);

impl ForceComponents {
    fn new(ns: usize) -> Self {
        Self(std::array::from_fn(|_| vec![0.0; ns]))
    }

    /// `Q_I += w Σ_c b_cI ∂ψ/∂g_c` over the touched vectors `union`: dense rows by
    /// component, sparse rows straight into `f`.
    fn accumulate(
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

    fn flush(&self, f: &mut [f64]) {
        for (x, fx) in self.0.iter().enumerate() {
            for (i, v) in fx.iter().enumerate() {
                f[3 * i + x] += v;
            }
        }
    }
}

/// `Σ_k a_k b_k` with four partial sums (vectorizes).
#[inline(always)]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let (ac, bc) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ar, br) = (ac.remainder(), bc.remainder());
    for (x, y) in ac.zip(bc) {
        for k in 0..4 {
            acc[k] = fused(x[k], y[k], acc[k]);
        }
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for (x, y) in ar.iter().zip(br) {
        s += x * y;
    }
    s
}

impl<I: Interpolation, Den: Density<N>, const N: usize> Term<I, Den, N> {
    /// Set up the term on the reference configuration `q0` (flat, `3 · N_SHAPE`) of an
    /// element with half extents `half = (L/2, W/2, h/2)`.
    pub fn new(density: Den, rule: CellRule, half: [f64; 3], q0: &[f64]) -> Result<Self, String> {
        if density.n_enhanced() > 0 {
            return Err(format!(
                "{}: the density has {} enhanced parameters; integrate it with an EasTerm, which \
                 condenses them",
                density.name(),
                density.n_enhanced()
            ));
        }
        Self::build(density, rule, half, q0)
    }

    /// [`Term::new`] for densities with enhanced parameters (used by [`crate::eas::EasTerm`]).
    pub(crate) fn build(density: Den, rule: CellRule, half: [f64; 3], q0: &[f64]) -> Result<Self, String> {
        let n_shape = I::N_SHAPE;
        if q0.len() != 3 * n_shape {
            return Err(format!(
                "{}: reference coordinates have length {}, expected {}",
                I::NAME,
                q0.len(),
                3 * n_shape
            ));
        }
        if half.iter().any(|s| !(s.is_finite() && *s > 0.0)) {
            return Err(format!(
                "{}: element dimensions must be positive and finite, got L/2, W/2, h/2 = {:?}",
                I::NAME,
                half
            ));
        }
        let q0v = as_vectors(q0);
        let kinematics = density.kinematics();
        let mut points: Vec<TermPoint<Den::Point>> = Vec::with_capacity(rule.len());
        let mut expansions = Vec::new();
        for (&xi, &w) in rule.points.iter().zip(&rule.weights) {
            let at_point = shape_derivatives::<I, f64>(xi, half);
            let mut b = Vec::with_capacity(kinematics.len() * n_shape);
            for kv in &kinematics {
                match kv.site {
                    Site::Point => b.extend_from_slice(at_point.derivative(kv.derivative)),
                    site => {
                        let sd = shape_derivatives::<I, f64>(site.resolve(xi), half);
                        b.extend_from_slice(sd.derivative(kv.derivative));
                    }
                }
            }
            let g0: Vec<Vector3<f64>> = b.chunks_exact(n_shape).map(|bc| gather(bc, &q0v)).collect();
            let measure = reference_measure(density.measure(), &at_point, &q0v, half);
            if !(measure.is_finite() && measure > 0.0) {
                return Err(format!(
                    "{}: degenerate or inverted reference geometry at (ξ, η, ζ) = ({:.3}, {:.3}, {:.3}): \
                     reference measure {:.3e} (zero-area element, collinear slopes, or a transverse slope \
                     pointing against the normal of the node ordering)",
                    I::NAME,
                    xi[0],
                    xi[1],
                    xi[2],
                    measure
                ));
            }
            let Prepared { point, invariants } = density
                .prepare(xi, &g0)
                .map_err(|e| format!("{} {}: {e}", I::NAME, density.name()))?;
            if invariants.len() != N {
                return Err(format!(
                    "{}: density declares {} invariants, Density<{N}> expects {N}",
                    density.name(),
                    invariants.len()
                ));
            }
            let na = density.n_enhanced();
            if density.enhancement(&point).len() != na * N {
                return Err(format!(
                    "{}: enhancement has {} entries, expected {na} × {N}",
                    density.name(),
                    density.enhancement(&point).len()
                ));
            }
            let layout = match points.last() {
                Some(last) if last.layout.invariants == invariants => Arc::clone(&last.layout),
                _ => Arc::new(InvariantLayout {
                    support: InvariantSupport::new(&invariants),
                    invariants,
                }),
            };
            let support = &layout.support;
            if let Some(&v) = support.union.last() {
                if v >= kinematics.len() {
                    return Err(format!(
                        "{}: an invariant uses kinematic vector {v}, the density declares {}",
                        density.name(),
                        kinematics.len()
                    ));
                }
            }
            if density.quadratic() {
                let inv = Self::invariant_values_of(&layout.invariants, &g0);
                let center = arguments(&density, &point, inv, &vec![0.0; na]);
                expansions
                    .push(Expansion::new(&density, &point, center).map_err(|e| format!("{} {e}", I::NAME))?);
            }
            points.push(TermPoint {
                index: points.len(),
                xi,
                weight: w * measure,
                b_sparse: SparseRows::new(&b, n_shape),
                b_columns: SparseRows::columns(&b, n_shape),
                b,
                point,
                layout,
            });
        }
        let accumulation = choose_accumulation(&points, 3 * n_shape);
        let mut term = Self {
            density,
            kinematics,
            rule,
            half,
            points,
            accumulation: Accumulation::Kronecker,
            b_all: Vec::new(),
            batch: None,
            expansions,
            _interp: PhantomData,
        };
        term.batch = Batch::new(
            &term.density,
            &term.points,
            &term.expansions,
            term.kinematics.len(),
            n_shape,
        );
        term.set_accumulation(accumulation);
        Ok(term)
    }

    /// The tangent accumulation of the term.
    pub fn accumulation(&self) -> Accumulation {
        self.accumulation
    }

    /// Use the given accumulation (for benchmarks and tests; `Dense` needs dot-product
    /// invariants).
    pub fn with_accumulation(mut self, a: Accumulation) -> Result<Self, String> {
        if a == Accumulation::Dense && !self.points.iter().all(|p| all_dots(&p.layout.invariants)) {
            return Err("the dense accumulation needs dot-product invariants".into());
        }
        self.set_accumulation(a);
        Ok(self)
    }

    fn set_accumulation(&mut self, a: Accumulation) {
        self.accumulation = a;
        self.b_all = if a == Accumulation::Gemm {
            self.points.iter().flat_map(|p| p.b.iter().copied()).collect()
        } else {
            Vec::new()
        };
    }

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
        // SAFETY: `g_all` is rows × ndof (strides ndof, 1), read as its transpose ndof × rows
        // (strides 1, ndof); `p_all` is rows × ndof (ndof, 1); `kfull` ndof × ndof (ndof, 1):
        // every index the GEMM touches is inside the three slices, which do not overlap.
        unsafe {
            matrixmultiply::dgemm(
                ndof,
                rows,
                ndof,
                1.0,
                g_all.as_ptr(),
                1,
                ndof as isize,
                p_all.as_ptr(),
                ndof as isize,
                1,
                0.0,
                kfull.as_mut_ptr(),
                ndof as isize,
                1,
            );
        }
        if let Some(e) = enhanced {
            if na > 0 {
                // SAFETY: as above, with `d_all` rows × na (na, 1) and `e.gamma` ndof × na
                // (na, 1), beta = 1 accumulating into it.
                assert_eq!(e.gamma.len(), ndof * na, "Γ has the wrong size");
                unsafe {
                    matrixmultiply::dgemm(
                        ndof,
                        rows,
                        na,
                        1.0,
                        g_all.as_ptr(),
                        1,
                        ndof as isize,
                        d_all.as_ptr(),
                        na as isize,
                        1,
                        1.0,
                        e.gamma.as_mut_ptr(),
                        na as isize,
                        1,
                    );
                }
            }
        }
        add_dense_upper(k, &kfull, |i, j| smat[i * ns + j], ns);
        give_back(g_all);
        give_back(p_all);
        give_back(kfull);
        energy
    }

    pub fn density(&self) -> &Den {
        &self.density
    }

    pub fn rule(&self) -> &CellRule {
        &self.rule
    }

    pub fn points(&self) -> &[TermPoint<Den::Point>] {
        &self.points
    }

    pub fn kinematics(&self) -> &[KinematicVector] {
        &self.kinematics
    }

    /// Number of kinematic vectors.
    pub fn n_vec(&self) -> usize {
        self.kinematics.len()
    }

    /// Half extents `(L/2, W/2, h/2)` of the element.
    pub fn half(&self) -> [f64; 3] {
        self.half
    }

    /// Kinematic vectors at a point on any scalar, shape functions re-evaluated from `I`
    /// (the oracle's gather).
    pub fn kinematic_vectors_generic<D: Scalar>(
        &self,
        p: &TermPoint<Den::Point>,
        q: &[Vector3<D>],
        half: [f64; 3],
        g: &mut [Vector3<D>],
    ) {
        let at_point = shape_derivatives::<I, f64>(p.xi, half);
        for (kv, gc) in self.kinematics.iter().zip(g.iter_mut()) {
            *gc = match kv.site {
                Site::Point => gather(at_point.derivative(kv.derivative), q),
                site => gather(
                    shape_derivatives::<I, f64>(site.resolve(p.xi), half).derivative(kv.derivative),
                    q,
                ),
            };
        }
    }

    /// Kinematic vectors at a point.
    #[inline]
    pub fn kinematic_vectors(&self, p: &TermPoint<Den::Point>, q: &[Vector3<f64>], g: &mut [Vector3<f64>]) {
        for (c, gc) in g.iter_mut().enumerate() {
            let mut acc = Vector3::zeros();
            for (i, bci) in p.b_sparse.row(c, &p.b) {
                acc += q[i] * bci;
            }
            *gc = acc;
        }
    }

    /// Kinematic vectors at a point from prepared coordinates: dense shape rows by three
    /// dot products, sparse rows over their nonzeros.
    #[inline]
    pub fn gather_kinematics(&self, p: &TermPoint<Den::Point>, q: &Coordinates, g: &mut [Vector3<f64>]) {
        let ns = I::N_SHAPE;
        for (c, gc) in g.iter_mut().enumerate() {
            if dense_row(p.b_sparse.len_of(c), ns) {
                let bc = &p.b[c * ns..(c + 1) * ns];
                let [x, y, z] = &q.components;
                *gc = Vector3::new(dot(bc, x), dot(bc, y), dot(bc, z));
            } else {
                let mut acc = Vector3::zeros();
                for (i, bci) in p.b_sparse.row(c, &p.b) {
                    acc += q.vectors[i] * bci;
                }
                *gc = acc;
            }
        }
    }

    /// Invariant values at a point.
    #[inline]
    fn invariant_values(p: &TermPoint<Den::Point>, g: &[Vector3<f64>]) -> [f64; N] {
        Self::invariant_values_of(&p.layout.invariants, g)
    }

    #[inline]
    fn invariant_values_of(invariants: &Invariants, g: &[Vector3<f64>]) -> [f64; N] {
        let mut inv = [0.0; N];
        invariants.eval(g, &mut inv);
        inv
    }

    /// The expansion of a quadratic density at a point, if the density is quadratic.
    #[inline]
    pub fn expansion(&self, p: &TermPoint<Den::Point>) -> Option<&Expansion<N>> {
        self.expansions.get(p.index)
    }

    /// `ψ` and `ψ'` over the arguments `args` at a point: the expansion of a quadratic
    /// density, first-order duals otherwise.
    #[inline]
    pub fn argument_gradient(&self, p: &TermPoint<Den::Point>, args: [f64; N]) -> (f64, [f64; N]) {
        match self.expansion(p) {
            Some(e) => e.value_gradient(&args),
            None => {
                let psi = self.density.density(&Grad::seed(args), &p.point);
                (psi.re, psi.eps)
            }
        }
    }

    /// `ψ`, `ψ'` and `ψ''` over the arguments `args` at a point: the expansion of a
    /// quadratic density, second-order duals otherwise.
    #[inline]
    pub fn argument_hessian(
        &self,
        p: &TermPoint<Den::Point>,
        args: [f64; N],
    ) -> (f64, [f64; N], [[f64; N]; N]) {
        match self.expansion(p) {
            Some(e) => {
                let (v, g) = e.value_gradient(&args);
                (v, g, e.hessian)
            }
            None => {
                let psi = self.density.density(&Hyper::seed(args), &p.point);
                (psi.re, psi.grad, psi.hessian())
            }
        }
    }

    /// The derivatives over the arguments pulled back to the invariants (`Lᵀ ψ'`,
    /// `Lᵀ ψ'' L`; the expansion's stored `Lᵀ ψ̂'' L` for a quadratic density).
    #[inline]
    fn invariant_derivatives(
        &self,
        p: &TermPoint<Den::Point>,
        d1a: &[f64; N],
        d2a: &[[f64; N]; N],
    ) -> ([f64; N], [[f64; N]; N]) {
        match self.density.linear_map(&p.point) {
            None => (*d1a, *d2a),
            Some(l) => match self.expansion(p).and_then(|e| e.pulled.as_deref()) {
                Some(pulled) => (pull_back_gradient(l, d1a), *pulled),
                None => pull_back(l, d1a, d2a),
            },
        }
    }

    /// The enhanced-parameter derivatives at a point from `ψ'`, `ψ''` over the arguments:
    /// the expansion's constant blocks for a quadratic density.
    #[inline]
    fn enhanced_derivatives(
        &self,
        p: &TermPoint<Den::Point>,
        e: &mut EnhancedPoint,
        d1a: &[f64; N],
        d2a: &[[f64; N]; N],
    ) {
        let genh = self.density.enhancement(&p.point);
        match self.expansion(p) {
            Some(x) => e.from_constants(d1a, genh, &x.alpha_alpha, &x.invariant_alpha),
            None => e.from_arguments(d1a, d2a, genh, self.density.linear_map(&p.point)),
        }
    }

    /// Total energy of the term.
    pub fn energy(&self, q: &[f64]) -> f64 {
        self.energy_with(q, &[])
    }

    /// Total energy with the enhanced parameters `alpha` (empty without).
    pub fn energy_with(&self, q: &[f64], alpha: &[f64]) -> f64 {
        let qv = as_vectors(q);
        let mut g = vec![Vector3::zeros(); self.n_vec()];
        let mut w = 0.0;
        for p in &self.points {
            self.kinematic_vectors(p, &qv, &mut g);
            let args = arguments(&self.density, &p.point, Self::invariant_values(p, &g), alpha);
            w += p.weight * self.density.density(&args, &p.point);
        }
        w
    }

    /// The energy density and its derivatives at every point: the fast-path kernel.
    ///
    /// Returns `ψ`; writes `∂ψ/∂g` into `grad` and, if asked, `∂²ψ/∂g∂g` into the
    /// row-major block array `hess` (`n_vec × n_vec` blocks of 3×3).
    ///
    /// `ψ` is evaluated on the compact duals of [`crate::smalldual`] seeded with the `N`
    /// invariants ([`Grad`] without, [`Hyper`] with the Hessian), or, for a quadratic density,
    /// by its exact expansion at the point ([`crate::quadratic`]); the chain rule through the
    /// invariants' primitive rules visits only the blocks in the point's [`InvariantSupport`].
    pub fn density_derivatives(
        &self,
        p: &TermPoint<Den::Point>,
        g: &[Vector3<f64>],
        grad: &mut [Vector3<f64>],
        hess: Option<&mut [Matrix3<f64>]>,
    ) -> f64 {
        self.density_derivatives_enhanced(p, g, &[], grad, hess, None)
    }

    /// [`Term::density_derivatives`] for a density with enhanced parameters `alpha` (the
    /// last `alpha.len()` arguments of the density): also returns, in `enhanced`, the
    /// derivatives `∂ψ/∂α`, `∂²ψ/∂α²` and (with `hess`) `∂²ψ/∂g∂α` at the point.
    pub fn density_derivatives_enhanced(
        &self,
        p: &TermPoint<Den::Point>,
        g: &[Vector3<f64>],
        alpha: &[f64],
        grad: &mut [Vector3<f64>],
        hess: Option<&mut [Matrix3<f64>]>,
        enhanced: Option<&mut EnhancedPoint>,
    ) -> f64 {
        let na = alpha.len();
        let lmap = self.density.linear_map(&p.point);
        let genh = self.density.enhancement(&p.point);
        // The density (or its expansion) is evaluated on the arguments `L I + Gᵀα`, computed
        // as the density's own reference strain was: evaluating a quadratic density in the
        // invariants directly would skip the linear map, but it rounds the strain `L (I − Î)`
        // differently from `L I − L Î`, and at strains of 1e-7 that is a 1e-9 relative
        // difference in Q from the oracle, which computes the latter.
        let args = arguments(&self.density, &p.point, Self::invariant_values(p, g), alpha);
        let terms = &p.layout.invariants.terms;
        for gr in grad.iter_mut() {
            *gr = Vector3::zeros();
        }
        let Some(h) = hess else {
            let (psi, d1a) = self.argument_gradient(p, args);
            let d1s = match lmap {
                None => d1a,
                Some(l) => pull_back_gradient(l, &d1a),
            };
            // ∂ψ/∂g = Σ_k ψ_k ∂I_k/∂g
            for (k, tk) in terms.iter().enumerate() {
                let d1 = d1s[k];
                for t in tk {
                    add_gradient(t.prim, t.coef * d1, g, grad);
                }
            }
            if let Some(e) = enhanced {
                for j in 0..na {
                    e.d_alpha[j] = (0..N).map(|k| genh[j * N + k] * d1a[k]).sum();
                }
            }
            return psi;
        };
        // derivatives with respect to the arguments, and pulled back to the invariants
        let (psi, d1a, d2a) = self.argument_hessian(p, args);
        let (d1, d2) = self.invariant_derivatives(p, &d1a, &d2a);
        let sup = &p.layout.support;
        let n_slots = sup.n_slots();
        let nu = sup.union.len();
        let mut j_stack = [Vector3::zeros(); STACK_SLOTS];
        let mut e_stack = [Vector3::zeros(); STACK_UNION];
        let (mut j_heap, mut e_heap);
        let jac: &mut [Vector3<f64>] = if n_slots <= STACK_SLOTS {
            &mut j_stack[..n_slots]
        } else {
            j_heap = vec![Vector3::zeros(); n_slots];
            &mut j_heap
        };
        let el: &mut [Vector3<f64>] = if nu <= STACK_UNION {
            &mut e_stack[..nu]
        } else {
            e_heap = vec![Vector3::zeros(); nu];
            &mut e_heap
        };
        // ∂I_k/∂g in slots.
        let mut ti = 0;
        for tk in terms {
            for t in tk {
                add_gradient_slots(t.prim, t.coef, g, sup.term_slots[ti], jac);
                ti += 1;
            }
        }
        for hb in h.iter_mut() {
            *hb = Matrix3::zeros();
        }
        let n = grad.len();
        let off = &sup.offsets;
        // Σ_k ψ_k ∂I_k/∂g and Σ_k ψ_k ∂²I_k/∂g² (upper blocks).
        for (k, tk) in terms.iter().enumerate() {
            for t in tk {
                add_hessian_upper(t.prim, t.coef * d1[k], g, n, h);
            }
            for s in off[k]..off[k + 1] {
                grad[sup.vector[s]] += jac[s] * d1[k];
            }
        }
        // Σ_kl ψ_kl (∂I_k/∂g_c)(∂I_l/∂g_d)ᵀ = Σ_l E_l[c] (∂I_l/∂g_d)ᵀ with
        // E_l = Σ_k ψ_kl ∂I_k/∂g, blocks c ≤ d only.
        let bo = &sup.by_union_offsets;
        for (l, d2l) in d2.iter().enumerate() {
            for (u, eu) in el.iter_mut().enumerate() {
                let mut acc = Vector3::zeros();
                for &s in &sup.by_union[bo[u]..bo[u + 1]] {
                    acc += jac[s] * d2l[sup.invariant[s]];
                }
                *eu = acc;
            }
            for s in off[l]..off[l + 1] {
                let d = sup.vector[s];
                let js = jac[s];
                for (&c, eu) in sup.union.iter().zip(&el[..=sup.upos[s]]) {
                    h[c * n + d] += outer(eu, &js);
                }
            }
        }
        // Mirror the upper blocks (only the touched vectors have nonzero blocks).
        for (u, &c) in sup.union.iter().enumerate() {
            for &d in &sup.union[u + 1..] {
                h[d * n + c] = h[c * n + d].transpose();
            }
        }
        if let Some(e) = enhanced {
            self.enhanced_derivatives(p, e, &d1a, &d2a);
            e.d_ga.iter_mut().for_each(|v| *v = Vector3::zeros());
            for (s, js) in jac.iter().enumerate() {
                let k = sup.invariant[s];
                let c = sup.vector[s];
                for j in 0..na {
                    e.d_ga[c * na + j] += js * e.d_ia[k * na + j];
                }
            }
        }
        psi
    }

    /// Accumulation of forces (and tangent, if `k` is given; Kronecker blocks, or one GEMM per
    /// component for [`Accumulation::Gemm`] terms) from any kernel that
    /// supplies `ψ, ∂ψ/∂g, ∂²ψ/∂g²` at a point. `f` has length `ndof`; `k` is row-major
    /// `ndof × ndof` and receives only its upper block triangle (blocks `J ≥ I`); call
    /// [`mirror_upper_blocks`] once after all terms. Returns the energy.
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
        // SAFETY: `bcat` is ns × rows with strides (1, ns), `u` rows × 6ns with strides
        // (6ns, 1) and `kall` ns × 6ns with strides (6ns, 1): every index the GEMM touches is
        // inside the three slices, which do not overlap.
        unsafe {
            matrixmultiply::dgemm(
                ns,
                rows,
                width,
                1.0,
                bcat.as_ptr(),
                1,
                ns as isize,
                u.as_ptr(),
                width as isize,
                1,
                0.0,
                kall.as_mut_ptr(),
                width as isize,
                1,
            );
        }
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

    /// Energy of the term on any scalar, shape functions re-evaluated from `I` (the oracle).
    pub fn energy_generic<D: Scalar>(&self, q: &[Vector3<D>]) -> D {
        self.energy_generic_with(q, &[])
    }

    /// [`Term::energy_generic`] with enhanced parameters `alpha` on any scalar.
    pub fn energy_generic_with<D: Scalar>(&self, q: &[Vector3<D>], alpha: &[D]) -> D {
        let half = self.half;
        let mut w = D::zero();
        let mut g = vec![Vector3::new(D::zero(), D::zero(), D::zero()); self.n_vec()];
        let mut inv = [D::zero(); N];
        for p in &self.points {
            self.kinematic_vectors_generic(p, q, half, &mut g);
            p.layout.invariants.eval(&g, &mut inv);
            let args = arguments(&self.density, &p.point, inv, alpha);
            w += self.density.density(&args, &p.point) * p.weight;
        }
        w
    }
}

/// The density's arguments from the invariants: `L I` (if the density declares a linear
/// map) plus the enhancement `Gᵀ α`.
#[inline]
pub fn arguments<D: Scalar, Den: Density<N>, const N: usize>(
    den: &Den,
    point: &Den::Point,
    inv: [D; N],
    alpha: &[D],
) -> [D; N] {
    let mut args = match den.linear_map(point) {
        None => inv,
        Some(l) => std::array::from_fn(|r| {
            let mut s = D::zero();
            for (c, &lrc) in l[r].iter().enumerate() {
                if lrc != 0.0 {
                    s += inv[c] * lrc;
                }
            }
            s
        }),
    };
    enhance(&mut args, den.enhancement(point), alpha);
    args
}

/// Pull a gradient with respect to the arguments back to the invariants: `Lᵀ d1`.
#[inline]
pub fn pull_back_gradient<const N: usize>(l: &[[f64; N]; N], d1: &[f64; N]) -> [f64; N] {
    let mut g1 = [0.0; N];
    for r in 0..N {
        for c in 0..N {
            g1[c] += l[r][c] * d1[r];
        }
    }
    g1
}

/// Pull derivatives with respect to the arguments back to the invariants: `Lᵀ d1`, `Lᵀ d2 L`.
#[inline]
pub fn pull_back<const N: usize>(
    l: &[[f64; N]; N],
    d1: &[f64; N],
    d2: &[[f64; N]; N],
) -> ([f64; N], [[f64; N]; N]) {
    let mut g1 = [0.0; N];
    let mut m = [[0.0; N]; N]; // d2 L
    for r in 0..N {
        for c in 0..N {
            if l[r][c] != 0.0 {
                g1[c] += l[r][c] * d1[r];
                for k in 0..N {
                    m[k][c] += d2[k][r] * l[r][c];
                }
            }
        }
    }
    let mut g2 = [[0.0; N]; N];
    for r in 0..N {
        for c in 0..N {
            if l[r][c] != 0.0 {
                for k in 0..N {
                    g2[c][k] += l[r][c] * m[r][k];
                }
            }
        }
    }
    (g1, g2)
}

/// Element sums of the enhanced-parameter derivatives (see [`Term::dense_accumulate`]).
#[derive(Clone, Debug)]
pub struct EnhancedTotals {
    pub h: Vec<f64>,
    pub hh: Vec<f64>,
    pub gamma: Vec<f64>,
}

fn all_dots(inv: &Invariants) -> bool {
    inv.terms
        .iter()
        .flatten()
        .all(|t| matches!(t.prim, Primitive::Dot(..)))
}

/// The cheaper tangent accumulation for the layouts of a term (estimated flop counts of
/// one point, the first): Kronecker `Σ_I |col I| |union| + Σ_J (J + 1) |col J|` 3×3 blocks
/// against dense `ndof² N / 2` plus the gradients.
fn choose_accumulation<P>(points: &[TermPoint<P>], ndof: usize) -> Accumulation {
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
fn take_zeroed(len: usize) -> Vec<f64> {
    crate::scratch::take(&SCRATCH, len, 0.0)
}

/// Return a work array to this thread's pool.
fn give_back(v: Vec<f64>) {
    crate::scratch::give(&SCRATCH, v)
}

/// `a b + c`: one fused multiply–add where the target has the instruction (built with
/// `-C target-cpu=native` on any recent x86-64), a multiply and an add otherwise (never
/// the slow software `fma` of the C library).
#[inline(always)]
fn fused(a: f64, b: f64, c: f64) -> f64 {
    #[cfg(target_feature = "fma")]
    {
        a.mul_add(b, c)
    }
    #[cfg(not(target_feature = "fma"))]
    {
        a * b + c
    }
}

/// `y += a x` in blocks of four (the shape-function rows have a constant length, which makes
/// the compiler unroll a plain loop into scalar code instead of vectorizing it).
#[inline(always)]
pub fn axpy(y: &mut [f64], a: f64, x: &[f64]) {
    let mut yc = y.chunks_exact_mut(4);
    let mut xc = x.chunks_exact(4);
    for (yb, xb) in (&mut yc).zip(&mut xc) {
        // whole blocks loaded before the store: vectorizes whether or not the compiler can
        // prove that `x` and `y` do not overlap
        let xv: [f64; 4] = xb.try_into().expect("a block of four");
        let mut yv: [f64; 4] = (&*yb).try_into().expect("a block of four");
        for k in 0..4 {
            yv[k] = fused(a, xv[k], yv[k]);
        }
        yb.copy_from_slice(&yv);
    }
    for (yi, xi) in yc.into_remainder().iter_mut().zip(xc.remainder()) {
        *yi += a * xi;
    }
}

/// `args_k += Σ_j G[j·N + k] α_j` (thesis eq. 18.58–18.59 in invariant space).
#[inline]
pub fn enhance<D: Scalar>(args: &mut [D], g: &[f64], alpha: &[D]) {
    let n = args.len();
    for (j, &a) in alpha.iter().enumerate() {
        for (k, x) in args.iter_mut().enumerate() {
            let gjk = g[j * n + k];
            if gjk != 0.0 {
                *x += a * gjk;
            }
        }
    }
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
