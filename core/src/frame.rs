//! Local orthonormal frames of the reference midsurface.
//!
//! Strains are measured relative to the reference configuration and expressed in a local
//! orthonormal frame `(e₁, e₂, e₃)` of the reference midsurface at each integration point:
//! `e₁ = A₁/|A₁|`, `e₃ = (A₁ × A₂)/|A₁ × A₂|`, `e₂ = e₃ × e₁` with `A_α = ∂r₀/∂x_α`.
//! A covariant surface tensor `T_αβ` (metric change, curvature change) has the Cartesian
//! components `T_cart = P T Pᵀ` with `P = J⁻¹`, `J_αβ = A_α · e_β`. This is what makes skew,
//! distorted and curved reference elements strain-free and their strains physical.

use nalgebra::{Matrix2, Vector3};

/// The reference surface frame at a point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceFrame {
    /// First in-plane unit vector (along `A₁`).
    pub e1: Vector3<f64>,
    /// Second in-plane unit vector, orthogonal to `e1`.
    pub e2: Vector3<f64>,
    /// Unit normal `e1 × e2`.
    pub e3: Vector3<f64>,
    /// `|A₁ × A₂|`, the area stretch of the parametrization.
    pub area_factor: f64,
    /// Maps covariant components `[T₁₁, T₂₂, T₁₂]` to Cartesian `[T₁₁, T₂₂, T₁₂]`.
    pub to_cartesian: [[f64; 3]; 3],
}

impl SurfaceFrame {
    /// The frame spanned by the reference tangents `a1 = r₀,x`, `a2 = r₀,y`.
    pub fn new(a1: &Vector3<f64>, a2: &Vector3<f64>) -> Result<Self, String> {
        let n = a1.cross(a2);
        let area = n.norm();
        let l1 = a1.norm();
        let scale = l1 * a2.norm();
        if !(area.is_finite() && scale.is_finite()) || area <= 1e-12 * scale || scale == 0.0 {
            return Err(format!(
                "degenerate reference midplane: tangents r0_x = {:?}, r0_y = {:?} are (nearly) parallel or zero",
                a1.as_slice(),
                a2.as_slice()
            ));
        }
        let e1 = a1 / l1;
        let e3 = n / area;
        let e2 = e3.cross(&e1);
        let j = Matrix2::new(a1.dot(&e1), a1.dot(&e2), a2.dot(&e1), a2.dot(&e2));
        let p = j.try_inverse().ok_or("singular reference surface Jacobian")?;
        let (p11, p12, p21, p22) = (p[(0, 0)], p[(0, 1)], p[(1, 0)], p[(1, 1)]);
        let to_cartesian = [
            [p11 * p11, p12 * p12, 2.0 * p11 * p12],
            [p21 * p21, p22 * p22, 2.0 * p21 * p22],
            [p11 * p21, p12 * p22, p11 * p22 + p12 * p21],
        ];
        Ok(Self {
            e1,
            e2,
            e3,
            area_factor: area,
            to_cartesian,
        })
    }

    /// Cartesian components of a covariant surface tensor `[T₁₁, T₂₂, T₁₂]`.
    #[inline]
    pub fn cartesian<D: crate::scalar::Scalar>(&self, t: [D; 3]) -> [D; 3] {
        let m = &self.to_cartesian;
        std::array::from_fn(|i| t[0] * m[i][0] + t[1] * m[i][1] + t[2] * m[i][2])
    }
}
