//! The reference data of an energy term at one integration point.
//!
//! At every integration point the kinematic vectors are linear in the element coordinates,
//! `g_c = Σ_I b_cI q_I` (see [`crate::term`]): a [`TermPoint`] holds the shape rows `b_cI`
//! (dense and as their nonzero pattern, [`SparseRows`]), the weight and the density's
//! reference data; [`InvariantLayout`] the invariants and the blocks of `∂I/∂g` they touch;
//! [`Coordinates`] the element coordinates laid out for the gathers.

use crate::density::Measure;
use crate::interpolation::ShapeDerivatives;
use crate::invariant::{Invariants, Primitive};
use crate::linalg::dot;
use crate::scalar::Scalar;
use nalgebra::Vector3;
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
    /// The half extents `(L/2, W/2, h/2)` the shape rows of the point are scaled with: the
    /// element's, or the strip lengths of the point ([`crate::geometry::StripLengths`],
    /// thesis eq. 13.42).
    pub half: [f64; 3],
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
    /// The column (row, if transposed) index of every nonzero, line by line.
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
    /// The invariants of the density at the point.
    pub invariants: Invariants,
    /// The kinematic vectors each invariant touches.
    pub support: InvariantSupport,
}

/// The sparsity of the invariants' gradients at a point, computed once in [`Term::new`](crate::term::Term::new):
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
    /// Range of each union vector's slots in `by_union` (`union.len() + 1` entries).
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

/// Gather `Σ_I b_I q_I` for one kinematic vector.
#[inline]
pub(crate) fn gather<D: Scalar>(b: &[f64], q: &[Vector3<D>]) -> Vector3<D> {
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

    /// The kinematic vectors `g_c = Σ_I b_cI q_I` of point `p` (`ns` shape functions):
    /// dense shape rows by three dot products, sparse rows over their nonzeros.
    #[inline(always)]
    pub fn gather<P>(&self, p: &TermPoint<P>, ns: usize, g: &mut [Vector3<f64>]) {
        for (c, gc) in g.iter_mut().enumerate() {
            if dense_row(p.b_sparse.len_of(c), ns) {
                let bc = &p.b[c * ns..(c + 1) * ns];
                let [x, y, z] = &self.components;
                *gc = Vector3::new(dot(bc, x), dot(bc, y), dot(bc, z));
            } else {
                let mut acc = Vector3::zeros();
                for (i, bci) in p.b_sparse.row(c, &p.b) {
                    acc += self.vectors[i] * bci;
                }
                *gc = acc;
            }
        }
    }
}

/// Whether a shape row with `nonzeros` of `ns` entries is gathered densely.
#[inline(always)]
pub(crate) fn dense_row(nonzeros: usize, ns: usize) -> bool {
    4 * nonzeros >= 3 * ns
}
