//! Reference configurations from geometric maps.
//!
//! The reference coordinates `q₀` of an ANCF element are the declared functionals applied
//! to a map `ξ ↦ r₀(ξ)` of the reference cell: positions at the nodes, and slopes as
//! derivatives of the map, obtained here by second-order AD (no hand derivatives, any
//! map: flat, skew, distorted, curved).

use crate::interpolation::Interpolation;
use crate::scalar::Scalar;
use nalgebra::{Const, SMatrix, Vector3};
use num_dual::{Derivative, Dual2SVec64};

/// A map from the reference cell `(ξ, η, ζ) ∈ [-1, 1]³` to physical space.
pub trait Geometry {
    fn point<D: Scalar>(&self, xi: [D; 3]) -> Vector3<D>;
}

/// A flat or warped quadrilateral: the bilinear map of four corners (counter-clockwise
/// from `(ξ, η) = (−1, −1)`), with straight normals through the thickness.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BilinearQuad {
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

impl Geometry for BilinearQuad {
    fn point<D: Scalar>(&self, xi: [D; 3]) -> Vector3<D> {
        let one = D::one();
        let n = [
            (one - xi[0]) * (one - xi[1]) * 0.25,
            (one + xi[0]) * (one - xi[1]) * 0.25,
            (one + xi[0]) * (one + xi[1]) * 0.25,
            (one - xi[0]) * (one + xi[1]) * 0.25,
        ];
        let mut mid = Vector3::new(D::zero(), D::zero(), D::zero());
        let mut dxi = mid;
        let mut deta = mid;
        let dn_dxi = [-(one - xi[1]), one - xi[1], one + xi[1], -(one + xi[1])];
        let dn_deta = [-(one - xi[0]), -(one + xi[0]), one + xi[0], one - xi[0]];
        for k in 0..4 {
            let p = self.corners[k].map(D::from);
            mid += p * n[k];
            dxi += p * (dn_dxi[k] * 0.25);
            deta += p * (dn_deta[k] * 0.25);
        }
        let normal = dxi.cross(&deta);
        let len = normal.dot(&normal).sqrt();
        mid + normal * (xi[2] * self.half_thickness / len)
    }
}

/// Apply the nodal functionals of `I` to a geometric map: the reference coordinates `q₀`
/// (flat, node-major, three per nodal vector) for half extents `half = (L/2, W/2, h/2)`:
/// a physical derivative is the reference derivative divided by the half extents,
/// `∂r/∂x = (∂r/∂ξ) / (L/2)`.
pub fn nodal_coordinates<I: Interpolation, G: Geometry>(geometry: &G, half: [f64; 3]) -> Vec<f64> {
    let mut q = Vec::with_capacity(3 * I::N_SHAPE);
    for dof in I::DOFS {
        let node = I::NODES[dof.node];
        let x: [Dual2SVec64<3>; 3] = std::array::from_fn(|k| {
            let mut e = SMatrix::<f64, 1, 3>::zeros();
            e[k] = 1.0;
            Dual2SVec64::new(node[k], Derivative::some(e), Derivative::none())
        });
        let r = geometry.point(x);
        let f = dof.functional;
        let order = (f.dx + f.dy + f.dz) as usize;
        assert!(order <= 2, "functionals of order > 2 are not supported");
        let idx: Vec<usize> = std::iter::repeat_n(0, f.dx as usize)
            .chain(std::iter::repeat_n(1, f.dy as usize))
            .chain(std::iter::repeat_n(2, f.dz as usize))
            .collect();
        let scale: f64 = idx.iter().map(|&k| half[k]).product();
        for comp in r.iter() {
            let v = match order {
                0 => comp.re,
                1 => comp.v1.unwrap_generic(Const::<1>, Const::<3>)[idx[0]],
                _ => comp.v2.unwrap_generic(Const::<3>, Const::<3>)[(idx[0], idx[1])],
            };
            q.push(v / scale);
        }
    }
    q
}
