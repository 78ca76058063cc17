//! Kinematic invariants: the layer between the interpolated field and an energy density.
//!
//! Every strain measure of this library is *objective*: it depends on the kinematic vectors
//! `g_c` (position derivatives such as `r_x`, `r_y`, `r_z`, `r_xx`, possibly sampled at
//! tying points) only through rotation-invariant scalars. An energy density is therefore
//! written once as a function `ψ(I)` of a few invariants
//!
//! ```text
//! I_k = Σ_t c_kt · p_t(g),    p_t ∈ { g_a · g_b ,  g_a · (g_b × g_c) }
//! ```
//!
//! (dot products give metrics, shear and thickness strains, Green–Lagrange tensors; triple
//! products give the curvatures `r_αβ · n` of thesis eq. 6.21). Rigid motions leave every
//! invariant unchanged, so they give zero strain and zero force by construction.
//!
//! The fast path differentiates `ψ` by forward-mode AD over the few invariants only, and
//! carries the result to the kinematic vectors with the exact derivative rules of the two
//! primitives below — the AD rules of this layer, like `d(ab) = a db + b da` inside an AD
//! library, not derivatives of any energy. The oracle evaluates the same primitives and the
//! same `ψ` on dual numbers over all element coordinates, so the two paths share no
//! derivative code.

use crate::scalar::Scalar;
use nalgebra::{Matrix3, Vector3};

/// A primitive invariant of kinematic vectors, indices into the kinematic list.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Primitive {
    /// `g_a · g_b`
    Dot(usize, usize),
    /// `g_a · (g_b × g_c)`
    Triple(usize, usize, usize),
}

impl Primitive {
    /// Evaluate on any scalar (`f64` or dual numbers).
    #[inline]
    pub fn eval<D: Scalar>(&self, g: &[Vector3<D>]) -> D {
        match *self {
            Primitive::Dot(a, b) => dot(&g[a], &g[b]),
            Primitive::Triple(a, b, c) => dot(&g[a], &cross(&g[b], &g[c])),
        }
    }
}

/// `a · b` on any scalar.
#[inline(always)]
pub fn dot<D: Scalar>(a: &Vector3<D>, b: &Vector3<D>) -> D {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// `a × b` on any scalar.
#[inline(always)]
pub fn cross<D: Scalar>(a: &Vector3<D>, b: &Vector3<D>) -> Vector3<D> {
    Vector3::new(
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    )
}

/// One term `c · p` of an invariant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InvariantTerm {
    /// The coefficient `c`.
    pub coef: f64,
    /// The primitive `p`.
    pub prim: Primitive,
}

/// The invariants of an energy term at one integration point: `terms[k]` lists the terms
/// of invariant `k`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Invariants {
    /// `terms[k]`: the terms `c · p` whose sum is invariant `k`.
    pub terms: Vec<Vec<InvariantTerm>>,
}

impl Invariants {
    /// Invariants that are single primitives with coefficient one.
    pub fn simple(prims: &[Primitive]) -> Self {
        Self {
            terms: prims
                .iter()
                .map(|&prim| vec![InvariantTerm { coef: 1.0, prim }])
                .collect(),
        }
    }

    /// Number of invariants.
    pub fn len(&self) -> usize {
        self.terms.len()
    }

    /// Whether there are no invariants.
    pub fn is_empty(&self) -> bool {
        self.terms.is_empty()
    }

    /// Evaluate all invariants on any scalar.
    pub fn eval<D: Scalar>(&self, g: &[Vector3<D>], out: &mut [D]) {
        for (o, terms) in out.iter_mut().zip(&self.terms) {
            let mut s = D::zero();
            for t in terms {
                s += t.prim.eval(g) * t.coef;
            }
            *o = s;
        }
    }
}

/// The cross-product matrix `[c]×` with `[c]× v = c × v`.
#[inline(always)]
fn skew(c: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -c[2], c[1], c[2], 0.0, -c[0], -c[1], c[0], 0.0)
}

/// Scatter `coef · ∂p/∂g` of a primitive into the gradient rows `grad[c]` (one 3-vector
/// per kinematic vector).
#[inline(always)]
pub fn add_gradient(prim: Primitive, coef: f64, g: &[Vector3<f64>], grad: &mut [Vector3<f64>]) {
    match prim {
        Primitive::Dot(a, b) => {
            grad[a] += g[b] * coef;
            grad[b] += g[a] * coef;
        }
        Primitive::Triple(a, b, c) => {
            grad[a] += g[b].cross(&g[c]) * coef;
            grad[b] += g[c].cross(&g[a]) * coef;
            grad[c] += g[a].cross(&g[b]) * coef;
        }
    }
}

/// Add `coef · ∂²p/∂g∂g` of a primitive to the kinematic Hessian, stored as 3×3 blocks
/// `h[(c, d)]` in a row-major `n × n` block array.
#[inline]
pub fn add_hessian(prim: Primitive, coef: f64, g: &[Vector3<f64>], n: usize, h: &mut [Matrix3<f64>]) {
    match prim {
        Primitive::Dot(a, b) => {
            let i = Matrix3::identity() * coef;
            h[a * n + b] += i;
            h[b * n + a] += i;
        }
        Primitive::Triple(a, b, c) => {
            // δa·(δb × g_c) + δa·(g_b × δc) + g_a·(δb × δc), each counted in both orders.
            let hab = -skew(&g[c]) * coef;
            let hac = skew(&g[b]) * coef;
            let hbc = -skew(&g[a]) * coef;
            h[a * n + b] += hab;
            h[b * n + a] += hab.transpose();
            h[a * n + c] += hac;
            h[c * n + a] += hac.transpose();
            h[b * n + c] += hbc;
            h[c * n + b] += hbc.transpose();
        }
    }
}

/// Add `block` at `(x, y)` and `blockᵀ` at `(y, x)`, writing only the upper block
/// triangle (`column ≥ row`) of a row-major `n × n` block array.
#[inline(always)]
fn add_pair_upper(h: &mut [Matrix3<f64>], n: usize, x: usize, y: usize, block: Matrix3<f64>) {
    match x.cmp(&y) {
        std::cmp::Ordering::Less => h[x * n + y] += block,
        std::cmp::Ordering::Greater => h[y * n + x] += block.transpose(),
        std::cmp::Ordering::Equal => h[x * n + x] += block + block.transpose(),
    }
}

/// [`add_hessian`] restricted to the upper block triangle (blocks `(c, d)`, `d ≥ c`): the
/// lower blocks are left untouched, for a caller that mirrors once at the end.
#[inline(always)]
pub fn add_hessian_upper(prim: Primitive, coef: f64, g: &[Vector3<f64>], n: usize, h: &mut [Matrix3<f64>]) {
    match prim {
        Primitive::Dot(a, b) => {
            let (x, y) = (a.min(b), a.max(b));
            let s = if a == b { 2.0 * coef } else { coef };
            let blk = &mut h[x * n + y];
            blk[(0, 0)] += s;
            blk[(1, 1)] += s;
            blk[(2, 2)] += s;
        }
        Primitive::Triple(a, b, c) => {
            add_pair_upper(h, n, a, b, -skew(&g[c]) * coef);
            add_pair_upper(h, n, a, c, skew(&g[b]) * coef);
            add_pair_upper(h, n, b, c, -skew(&g[a]) * coef);
        }
    }
}

/// Scatter `coef · ∂p/∂g` of a primitive into compact slots: `slots[i]` is the slot of the
/// primitive's `i`-th argument (see [`crate::term::InvariantSupport`]).
#[inline(always)]
pub fn add_gradient_slots(
    prim: Primitive,
    coef: f64,
    g: &[Vector3<f64>],
    slots: [usize; 3],
    out: &mut [Vector3<f64>],
) {
    match prim {
        Primitive::Dot(a, b) => {
            out[slots[0]] += g[b] * coef;
            out[slots[1]] += g[a] * coef;
        }
        Primitive::Triple(a, b, c) => {
            out[slots[0]] += g[b].cross(&g[c]) * coef;
            out[slots[1]] += g[c].cross(&g[a]) * coef;
            out[slots[2]] += g[a].cross(&g[b]) * coef;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::SVector;
    use num_dual::{hessian, Dual2SVec64};

    fn vecs(x: &[f64]) -> Vec<Vector3<f64>> {
        x.chunks(3).map(|c| Vector3::new(c[0], c[1], c[2])).collect()
    }

    #[test]
    fn primitive_rules_match_ad() {
        let x = [0.3, -1.2, 0.7, 1.1, 0.4, -0.5, -0.8, 0.9, 1.3];
        for prim in [
            Primitive::Dot(0, 1),
            Primitive::Dot(2, 2),
            Primitive::Triple(0, 1, 2),
            Primitive::Triple(2, 0, 1),
        ] {
            let (_, grad_ad, hess_ad) = hessian(
                |v: SVector<Dual2SVec64<9>, 9>| {
                    let g: Vec<Vector3<Dual2SVec64<9>>> = (0..3)
                        .map(|k| Vector3::new(v[3 * k], v[3 * k + 1], v[3 * k + 2]))
                        .collect();
                    prim.eval(&g)
                },
                &SVector::<f64, 9>::from_column_slice(&x),
            );
            let g = vecs(&x);
            let mut grad = vec![Vector3::zeros(); 3];
            add_gradient(prim, 1.0, &g, &mut grad);
            let mut h = vec![Matrix3::zeros(); 9];
            add_hessian(prim, 1.0, &g, 3, &mut h);
            let mut hu = vec![Matrix3::zeros(); 9];
            add_hessian_upper(prim, 1.0, &g, 3, &mut hu);
            for c in 0..3 {
                for d in 0..3 {
                    let want = if d >= c { h[c * 3 + d] } else { Matrix3::zeros() };
                    assert!((hu[c * 3 + d] - want).norm() < 1e-15, "{prim:?} upper ({c}, {d})");
                }
            }
            for c in 0..3 {
                for i in 0..3 {
                    assert!((grad[c][i] - grad_ad[3 * c + i]).abs() < 1e-14);
                    for d in 0..3 {
                        for j in 0..3 {
                            assert!(
                                (h[c * 3 + d][(i, j)] - hess_ad[(3 * c + i, 3 * d + j)]).abs() < 1e-14,
                                "{prim:?}"
                            );
                        }
                    }
                }
            }
        }
    }
}
