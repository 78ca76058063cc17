//! Reference configurations from geometric maps.
//!
//! The reference coordinates `q₀` of an ANCF element are the declared functionals applied
//! to a map `ξ ↦ r₀(ξ)` of the reference cell: positions at the nodes, and slopes as
//! derivatives of the map, obtained here by second-order AD (no hand derivatives, any
//! map: flat, skew, distorted, curved).

use crate::interpolation::{Interpolation, NodalDof};
use crate::scalar::Scalar;
use nalgebra::{Const, SMatrix, Vector3};
use num_dual::{Derivative, Dual2SVec64};

/// A map from the reference cell `(ξ, η, ζ) ∈ [-1, 1]³` to physical space.
pub trait Geometry {
    /// The point `r₀(ξ, η, ζ)`, generic over dual numbers so that its derivatives come by AD.
    fn point<D: Scalar>(&self, xi: [D; 3]) -> Vector3<D>;
    /// The thickness `h` where it is a parameter of the map (see [`ReferenceMap::thickness`]).
    fn thickness(&self) -> Option<f64> {
        None
    }
    /// Whether the thickness varies over the element (see [`ReferenceMap::varies_in_thickness`]).
    fn varies_in_thickness(&self) -> bool {
        false
    }
}

/// A flat or warped quadrilateral: the bilinear map of four corners (counter-clockwise
/// from `(ξ, η) = (−1, −1)`), with straight normals through the thickness.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BilinearQuad {
    /// The corners, counter-clockwise from `(ξ, η) = (−1, −1)`.
    pub corners: [Vector3<f64>; 4],
    /// Half thickness `h/2`: `ζ` moves along the unit normal of the bilinear surface.
    pub half_thickness: f64,
}

impl BilinearQuad {
    /// The flat rectangle `[0, length] × [0, width]` in the `xy` plane, counterclockwise
    /// (normal `+z`), of thickness `thickness`.
    pub fn rectangle(length: f64, width: f64, thickness: f64) -> Self {
        Self {
            corners: [
                Vector3::new(0.0, 0.0, 0.0),
                Vector3::new(length, 0.0, 0.0),
                Vector3::new(length, width, 0.0),
                Vector3::new(0.0, width, 0.0),
            ],
            half_thickness: 0.5 * thickness,
        }
    }
}

/// A [`BilinearQuad`] of variable thickness: the half thickness given at the corners and
/// interpolated bilinearly, `h(ξ, η)/2 = Σ N_k(ξ, η) h_k/2`, along the unit normal of the
/// bilinear surface. The nodal transverse slopes an element takes from it are
/// `r_z = (h(node)/h̄) n` with `h̄` the nominal thickness (the extent of the physical `z`,
/// one value for the whole mesh so that neighbours share their nodal slopes), so the
/// element's own shape functions interpolate the thickness.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TaperedQuad {
    /// The corners, counter-clockwise from `(ξ, η) = (−1, −1)`.
    pub corners: [Vector3<f64>; 4],
    /// Half thickness at each corner.
    pub half_thickness: [f64; 4],
    /// The nominal thickness `h̄` (the same for every element of a mesh).
    pub nominal_thickness: f64,
}

/// The bilinear shape functions of the corners and their `ξ`, `η` derivatives (times 4).
fn bilinear<D: Scalar>(xi: [D; 3]) -> ([D; 4], [D; 4], [D; 4]) {
    let one = D::one();
    (
        [
            (one - xi[0]) * (one - xi[1]) * 0.25,
            (one + xi[0]) * (one - xi[1]) * 0.25,
            (one + xi[0]) * (one + xi[1]) * 0.25,
            (one - xi[0]) * (one + xi[1]) * 0.25,
        ],
        [-(one - xi[1]), one - xi[1], one + xi[1], -(one + xi[1])],
        [-(one - xi[0]), -(one + xi[0]), one + xi[0], one - xi[0]],
    )
}

/// The midsurface point, the normal `r,ξ × r,η` and its length of the bilinear surface of
/// `corners`, and the shape functions at the point.
fn bilinear_surface<D: Scalar>(
    corners: &[Vector3<f64>; 4],
    xi: [D; 3],
) -> (Vector3<D>, Vector3<D>, D, [D; 4]) {
    let (n, dn_dxi, dn_deta) = bilinear(xi);
    let mut mid = Vector3::new(D::zero(), D::zero(), D::zero());
    let mut dxi = mid;
    let mut deta = mid;
    for k in 0..4 {
        let p = corners[k].map(D::from);
        mid += p * n[k];
        dxi += p * (dn_dxi[k] * 0.25);
        deta += p * (dn_deta[k] * 0.25);
    }
    let normal = dxi.cross(&deta);
    let len = normal.dot(&normal).sqrt();
    (mid, normal, len, n)
}

impl Geometry for TaperedQuad {
    fn thickness(&self) -> Option<f64> {
        Some(self.nominal_thickness)
    }
    fn varies_in_thickness(&self) -> bool {
        self.half_thickness.iter().any(|h| *h != self.half_thickness[0])
    }
    fn point<D: Scalar>(&self, xi: [D; 3]) -> Vector3<D> {
        let (mid, normal, len, n) = bilinear_surface(&self.corners, xi);
        let mut half = D::zero();
        for (nk, hk) in n.iter().zip(&self.half_thickness) {
            half += *nk * *hk;
        }
        mid + normal * (xi[2] * half / len)
    }
}

impl Geometry for BilinearQuad {
    fn thickness(&self) -> Option<f64> {
        Some(2.0 * self.half_thickness)
    }
    fn point<D: Scalar>(&self, xi: [D; 3]) -> Vector3<D> {
        let (mid, normal, len, _) = bilinear_surface(&self.corners, xi);
        mid + normal * (xi[2] * self.half_thickness / len)
    }
}

/// The value and the first and second reference derivatives of a map at one point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Jet {
    /// `r₀(ξ)`.
    pub value: Vector3<f64>,
    /// `∂r₀/∂ξ_k`, `k` over `ξ, η, ζ`.
    pub first: [Vector3<f64>; 3],
    /// `∂²r₀/∂ξ_k∂ξ_l`.
    pub second: [[Vector3<f64>; 3]; 3],
}

impl Jet {
    /// The reference derivative `∂^{a+b+c} r₀ / ∂ξ^a ∂η^b ∂ζ^c` of order ≤ 2, or `None`
    /// for higher orders.
    pub fn derivative(&self, orders: [u8; 3]) -> Option<Vector3<f64>> {
        let idx: Vec<usize> = (0..3)
            .flat_map(|k| std::iter::repeat_n(k, orders[k] as usize))
            .collect();
        match idx.as_slice() {
            [] => Some(self.value),
            [k] => Some(self.first[*k]),
            [k, l] => Some(self.second[*k][*l]),
            _ => None,
        }
    }
}

/// A reference map behind `dyn`: its jet at a point, evaluated by second-order AD of a
/// [`Geometry`] (every `Geometry` is one). Element builders that are chosen at run time
/// (the variant registry) take their reference geometry as a `&dyn ReferenceMap`.
pub trait ReferenceMap: Send + Sync {
    /// Value and derivatives up to second order at `xi`.
    fn jet(&self, xi: [f64; 3]) -> Jet;
    /// The shell thickness `h` where it is a parameter of the map (`ζ = ±1` at `±h/2`
    /// along a unit director); `None` where it must be measured ([`extents`]).
    fn thickness(&self) -> Option<f64> {
        None
    }
    /// Whether the thickness varies over the element ([`TaperedQuad`]): the energies that
    /// take the thickness as one constant (thin plates, the midplane shells) refuse it.
    fn varies_in_thickness(&self) -> bool {
        false
    }
}

impl<G: Geometry + Send + Sync> ReferenceMap for G {
    fn jet(&self, xi: [f64; 3]) -> Jet {
        let x: [Dual2SVec64<3>; 3] = std::array::from_fn(|k| {
            let mut e = SMatrix::<f64, 1, 3>::zeros();
            e[k] = 1.0;
            Dual2SVec64::new(xi[k], Derivative::some(e), Derivative::none())
        });
        let r = self.point(x);
        let value = r.map(|c| c.re);
        let d1: Vec<_> = r
            .iter()
            .map(|c| c.v1.unwrap_generic(Const::<1>, Const::<3>))
            .collect();
        let d2: Vec<_> = r
            .iter()
            .map(|c| c.v2.unwrap_generic(Const::<3>, Const::<3>))
            .collect();
        Jet {
            value,
            first: std::array::from_fn(|k| Vector3::new(d1[0][k], d1[1][k], d1[2][k])),
            second: std::array::from_fn(|k| {
                std::array::from_fn(|l| Vector3::new(d2[0][(k, l)], d2[1][(k, l)], d2[2][(k, l)]))
            }),
        }
    }
    fn thickness(&self) -> Option<f64> {
        Geometry::thickness(self)
    }
    fn varies_in_thickness(&self) -> bool {
        Geometry::varies_in_thickness(self)
    }
}

/// The nominal extents `(L, W, h)` of an element on a reference map: `L` and `W` the mean
/// chord lengths of its `ξ` and `η` edges (the parametric scaling of the slopes, thesis
/// eq. 8.38), `h` the map's own thickness parameter or else the distance between
/// `ζ = ±1` at the centre.
pub fn extents(map: &dyn ReferenceMap) -> [f64; 3] {
    let c = [[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]].map(|p| map.jet([p[0], p[1], 0.0]).value);
    let d = |a: Vector3<f64>, b: Vector3<f64>| (a - b).norm();
    let thickness = map
        .thickness()
        .unwrap_or_else(|| d(map.jet([0.0, 0.0, 1.0]).value, map.jet([0.0, 0.0, -1.0]).value));
    [
        0.5 * (d(c[0], c[1]) + d(c[3], c[2])),
        0.5 * (d(c[0], c[3]) + d(c[1], c[2])),
        thickness,
    ]
}

/// Apply nodal functionals to a reference map: the reference coordinates `q₀` (flat,
/// dof-major, three per nodal vector) of the degrees of freedom `dofs` at the nodes
/// `nodes`, for half extents `half = (L/2, W/2, h/2)`: a physical derivative is the
/// reference derivative divided by the half extents, `∂r/∂x = (∂r/∂ξ) / (L/2)`.
///
/// # Panics
/// On a functional of order above two (no declared interpolation has one).
pub fn apply_functionals(
    map: &dyn ReferenceMap,
    dofs: &[NodalDof],
    nodes: &[[f64; 3]],
    half: [f64; 3],
) -> Vec<f64> {
    let mut q = Vec::with_capacity(3 * dofs.len());
    for dof in dofs {
        let jet = map.jet(nodes[dof.node]);
        let f = dof.functional;
        let orders = [f.dx, f.dy, f.dz];
        let v = jet
            .derivative(orders)
            .expect("functionals of order > 2 are not supported");
        let scale: f64 = (0..3)
            .flat_map(|k| std::iter::repeat_n(half[k], orders[k] as usize))
            .product();
        q.extend(v.iter().map(|c| c / scale));
    }
    q
}

/// Apply the nodal functionals of `I` to a geometric map ([`apply_functionals`] with the
/// declared dofs and nodes of `I`).
pub fn nodal_coordinates<I: Interpolation, G: Geometry + Send + Sync>(
    geometry: &G,
    half: [f64; 3],
) -> Vec<f64> {
    apply_functionals(geometry, I::DOFS, I::NODES, half)
}

/// The length of the parameter line of a map through `(ξ, η)` along axis `axis` (0: the
/// `ξ` line at fixed `η`, 1: the `η` line at fixed `ξ`), on the midsurface `ζ = 0`:
/// `L(η) = ∫₋₁¹ |∂r₀/∂ξ| dξ` (24-point Gauss–Legendre; exact to round-off for the smooth
/// maps of [`crate::surfaces`]).
pub fn line_length(map: &dyn ReferenceMap, axis: usize, at: f64) -> f64 {
    let rule = crate::quadrature::gauss_legendre(24);
    rule.points
        .iter()
        .zip(&rule.weights)
        .map(|(&t, &w)| {
            let xi = if axis == 0 { [t, at, 0.0] } else { [at, t, 0.0] };
            w * map.jet(xi).first[axis].norm()
        })
        .sum()
}

/// Element-specific lengths and widths (thesis Section 13, eq. 13.42): the physical length
/// `L(η)` of the material strip of an element along `ξ` at height `η`, and the width `W(ξ)`
/// of the strip along `η` at `ξ`, instead of one nominal `L`, `W` for the whole element.
///
/// Both are sampled once from the reference map at the 17 Chebyshev–Lobatto points of
/// `[-1, 1]` and evaluated by barycentric interpolation (exact for the linear `L(η)` of an
/// annulus sector, spectrally accurate for any smooth map), so an element keeps no
/// reference to its map.
#[derive(Clone, Debug, PartialEq)]
pub struct StripLengths {
    length: [f64; STRIP_SAMPLES],
    width: [f64; STRIP_SAMPLES],
}

const STRIP_SAMPLES: usize = 17;

fn chebyshev_lobatto(k: usize) -> f64 {
    -(std::f64::consts::PI * k as f64 / (STRIP_SAMPLES - 1) as f64).cos()
}

fn barycentric(values: &[f64; STRIP_SAMPLES], t: f64) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for (k, v) in values.iter().enumerate() {
        let x = chebyshev_lobatto(k);
        let d = t - x;
        if d == 0.0 {
            return *v;
        }
        let mut w = if k % 2 == 0 { 1.0 } else { -1.0 };
        if k == 0 || k == STRIP_SAMPLES - 1 {
            w *= 0.5;
        }
        num += w / d * v;
        den += w / d;
    }
    num / den
}

impl StripLengths {
    /// The strip lengths and widths of an element on its reference map.
    pub fn of(map: &dyn ReferenceMap) -> Self {
        Self {
            length: std::array::from_fn(|k| line_length(map, 0, chebyshev_lobatto(k))),
            width: std::array::from_fn(|k| line_length(map, 1, chebyshev_lobatto(k))),
        }
    }

    /// `L(η)`: the length of the strip along `ξ` through height `η`.
    pub fn length(&self, eta: f64) -> f64 {
        barycentric(&self.length, eta)
    }

    /// `W(ξ)`: the width of the strip along `η` through `ξ`.
    pub fn width(&self, xi: f64) -> f64 {
        barycentric(&self.width, xi)
    }

    /// The half extents `(L(η)/2, W(ξ)/2, h/2)` at a reference point.
    pub fn half_at(&self, xi: [f64; 3], half_thickness: f64) -> [f64; 3] {
        [0.5 * self.length(xi[1]), 0.5 * self.width(xi[0]), half_thickness]
    }

    /// Whether every strip has the nominal length and width `(L, W)` to `tol` relative (a
    /// rectangle or parallelogram: the element-specific kinematics is then the standard
    /// one).
    pub fn is_uniform(&self, length: f64, width: f64, tol: f64) -> bool {
        self.length.iter().all(|l| (l - length).abs() <= tol * length)
            && self.width.iter().all(|w| (w - width).abs() <= tol * width)
    }
}

/// [`apply_functionals`] with the in-plane slopes of each node scaled by the lengths of the
/// element's parameter lines through that node (`L(η_n)/2`, `W(ξ_n)/2`,
/// [`line_length`]) instead of the element's nominal half extents: the nodal slopes are
/// then the physical derivatives along the surface (unit tangents for a map of uniform
/// speed along its lines, thesis Fig. 14), the same for every element sharing the node on a
/// uniform parameter mesh of a curved surface. Where a line length agrees with the nominal
/// one to 1e-12 relative the nominal value is used, so flat rectangular meshes give
/// [`apply_functionals`] bit for bit.
pub fn apply_functionals_node_local(
    map: &dyn ReferenceMap,
    dofs: &[NodalDof],
    nodes: &[[f64; 3]],
    half: [f64; 3],
) -> Vec<f64> {
    let snap = |local: f64, nominal: f64| {
        if (local - nominal).abs() <= 1e-12 * nominal {
            nominal
        } else {
            local
        }
    };
    let mut q = Vec::with_capacity(3 * dofs.len());
    for dof in dofs {
        let node = nodes[dof.node];
        let local = [
            snap(0.5 * line_length(map, 0, node[1]), half[0]),
            snap(0.5 * line_length(map, 1, node[0]), half[1]),
            half[2],
        ];
        q.extend(apply_functionals(map, std::slice::from_ref(dof), nodes, local));
    }
    q
}

#[cfg(test)]
mod tests {
    use super::{barycentric, chebyshev_lobatto, STRIP_SAMPLES};

    /// The barycentric formula on the Chebyshev–Lobatto samples reproduces every polynomial
    /// of degree below `STRIP_SAMPLES` exactly, at the samples and between them.
    #[test]
    fn barycentric_interpolation_reproduces_polynomials() {
        let p = |t: f64| 1.5 - 0.3 * t + 0.7 * t.powi(3) - 0.2 * t.powi(8) + 0.05 * t.powi(16);
        let values: [f64; STRIP_SAMPLES] = std::array::from_fn(|k| p(chebyshev_lobatto(k)));
        for i in 0..=200 {
            let t = -1.0 + 0.01 * i as f64;
            let (got, want) = (barycentric(&values, t), p(t));
            assert!((got - want).abs() <= 1e-13, "at t = {t}: {got} against {want}");
        }
    }
}
