//! Densities quadratic in their arguments, expanded once per integration point.
//!
//! Linear elasticity in a strain measure — Saint Venant–Kirchhoff in the Green–Lagrange
//! strain, the midplane energies of thesis eq. 17.49–17.55 in their strain components — is a
//! polynomial of degree two in the density's arguments `a`. At an integration point its
//! second-order Taylor expansion about the reference arguments `â` is then *exact*:
//!
//! ```text
//! ψ(a)   = ψ̂ + ψ̂'·(a − â) + ½ (a − â)ᵀ ψ̂'' (a − â)
//! ψ'(a)  = ψ̂' + ψ̂'' (a − â)
//! ψ''(a) = ψ̂''                                       (constant at the point)
//! ```
//!
//! A density that declares itself quadratic ([`Density::quadratic`]) is expanded when its
//! term is built, by the same second-order AD ([`Hyper`]) that differentiates every other
//! density, and every later evaluation is a matrix–vector product instead of a dual
//! evaluation. The constant parts of the chain rule are stored with it: the Hessian pulled
//! back through the density's linear map, `Lᵀ ψ̂'' L`, and for enhanced parameters
//! (thesis eq. 18.58–18.59, `a = L I + Gᵀ α`) the blocks `G ψ̂'' Gᵀ` and `Lᵀ ψ̂'' Gᵀ`.
//!
//! The declaration is checked, not trusted: [`Expansion::new`] also evaluates the density
//! on second-order duals at a second, distant argument and rejects the density if value,
//! gradient or Hessian there differ from the expansion (a density of higher degree cannot
//! pass, up to a coincidence in every one of its `1 + N + N²` derivatives).

// Index loops over `0..N` are deliberate: with `N` a constant they unroll completely.
#![allow(clippy::needless_range_loop)]

use crate::arguments::{pull_back, EnhancedPoint};
use crate::density::Density;
use crate::smalldual::Hyper;

/// Relative tolerance of the check of a density's quadratic declaration.
const CHECK_TOLERANCE: f64 = 1e-8;

/// The exact second-order expansion of a quadratic density at one integration point.
#[derive(Clone, Debug)]
pub struct Expansion<const N: usize> {
    /// The expansion point `â`: the density's arguments in the reference configuration.
    pub center: [f64; N],
    /// `ψ̂ = ψ(â)`.
    pub value: f64,
    /// `ψ̂' = ∂ψ/∂a (â)`.
    pub gradient: [f64; N],
    /// `ψ̂'' = ∂²ψ/∂a²`, both triangles.
    pub hessian: [[f64; N]; N],
    /// `Lᵀ ψ̂'' L`, the Hessian over the invariants, if the density declares a linear map `L`.
    pub pulled: Option<Box<[[f64; N]; N]>>,
    /// `G ψ̂'' Gᵀ`, row-major `A × A` (empty without enhanced parameters).
    pub alpha_alpha: Vec<f64>,
    /// `Lᵀ ψ̂'' Gᵀ` (`ψ̂'' Gᵀ` without a linear map), row-major `N × A`.
    pub invariant_alpha: Vec<f64>,
}

impl<const N: usize> Expansion<N> {
    /// Expand `density` at `point` about the reference arguments `center` (computed from
    /// the reference invariants as at every evaluation, so that the expansion's `a − â`
    /// rounds as the density's own reference strain does), and check that the density is
    /// quadratic.
    pub fn new<Den: Density<N>>(density: &Den, point: &Den::Point, center: [f64; N]) -> Result<Self, String> {
        let at = |a: [f64; N]| density.density(&Hyper::seed(a), point);
        let psi = at(center);
        let hessian = psi.hessian();
        let lmap = density.linear_map(point);
        // The constant blocks of the chain rule, by the same rules as at every evaluation of
        // a general density: `Lᵀ ψ̂'' L`, and `G ψ̂'' Gᵀ`, `Lᵀ ψ̂'' Gᵀ` for enhanced parameters.
        let genh = density.enhancement(point);
        let mut enhanced = EnhancedPoint::new(0, genh.len() / N);
        enhanced.from_arguments(&psi.grad, &hessian, genh, lmap);
        let expansion = Self {
            center,
            value: psi.re,
            gradient: psi.grad,
            hessian,
            pulled: lmap.map(|l| Box::new(pull_back(l, &psi.grad, &hessian).1)),
            alpha_alpha: enhanced.d_aa,
            invariant_alpha: enhanced.d_ia,
        };
        // The check at a second argument, away from the centre by more than any strain.
        let probe: [f64; N] =
            std::array::from_fn(|k| center[k] + 0.25 * (1.0 + center[k].abs()) * (1.0 + k as f64));
        let far = at(probe);
        let (value, gradient) = expansion.value_gradient(&probe);
        let scale_h = max_abs(hessian.iter().flatten()).max(f64::MIN_POSITIVE);
        let scale_g = max_abs(gradient.iter().chain(&far.grad)).max(f64::MIN_POSITIVE);
        let far_h = far.hessian();
        let dh = max_abs(
            hessian
                .iter()
                .flatten()
                .zip(far_h.iter().flatten())
                .map(|(a, b)| a - b)
                .collect::<Vec<_>>()
                .iter(),
        );
        let dg = max_abs(
            gradient
                .iter()
                .zip(&far.grad)
                .map(|(a, b)| a - b)
                .collect::<Vec<_>>()
                .iter(),
        );
        let dv = (value - far.re).abs();
        let scale_v = value.abs().max(far.re.abs()).max(f64::MIN_POSITIVE);
        let finite = far.re.is_finite() && psi.re.is_finite();
        if !finite
            || dh > CHECK_TOLERANCE * scale_h
            || dg > CHECK_TOLERANCE * scale_g
            || dv > CHECK_TOLERANCE * scale_v
        {
            return Err(format!(
                "{}: the density is declared quadratic in its arguments but is not (at a second \
                 argument its Hessian differs by {dh:.3e}, its gradient by {dg:.3e}, its value by \
                 {dv:.3e} from the expansion)",
                density.name()
            ));
        }
        Ok(expansion)
    }

    /// `ψ(a)` and `ψ'(a)`: one matrix–vector product.
    #[inline]
    pub fn value_gradient(&self, a: &[f64; N]) -> (f64, [f64; N]) {
        quadratic_at(self.value, &self.center, &self.gradient, &self.hessian, a)
    }
}

/// Value and gradient at `x` of the quadratic with value `v`, gradient `g` and Hessian `h`
/// at `x0`: `ψ' = g + h (x − x0)`, `ψ = v + ½ (g + ψ')·(x − x0)`.
#[inline(always)]
fn quadratic_at<const N: usize>(
    v: f64,
    x0: &[f64; N],
    g: &[f64; N],
    h: &[[f64; N]; N],
    x: &[f64; N],
) -> (f64, [f64; N]) {
    let mut d = [0.0; N];
    for k in 0..N {
        d[k] = x[k] - x0[k];
    }
    let mut grad = *g;
    for r in 0..N {
        let mut s = 0.0;
        for c in 0..N {
            s += h[r][c] * d[c];
        }
        grad[r] += s;
    }
    let mut dv = 0.0;
    for k in 0..N {
        dv += (g[k] + grad[k]) * d[k];
    }
    (v + 0.5 * dv, grad)
}

fn max_abs<'a>(x: impl Iterator<Item = &'a f64>) -> f64 {
    x.fold(0.0f64, |m, v| m.max(v.abs()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::density::{KinematicVector, Prepared};
    use crate::scalar::Scalar;
    use nalgebra::Vector3;

    /// `ψ = a₀² + 3 a₀ a₁ + c a₁³ − 2 a₁`: quadratic for `c = 0`.
    #[derive(Clone, Debug)]
    struct Poly {
        cubic: f64,
    }

    impl Density<2> for Poly {
        type Point = ();
        fn name(&self) -> &'static str {
            "poly"
        }
        fn kinematics(&self) -> Vec<KinematicVector> {
            Vec::new()
        }
        fn prepare(&self, _: [f64; 3], _: &[Vector3<f64>]) -> Result<Prepared<()>, String> {
            Err("not used".into())
        }
        fn quadratic(&self) -> bool {
            true
        }
        fn density<D: Scalar>(&self, a: &[D; 2], _: &()) -> D {
            a[0] * a[0] + a[0] * a[1] * 3.0 + a[1] * a[1] * a[1] * self.cubic - a[1] * 2.0
        }
    }

    #[test]
    fn the_expansion_reproduces_a_quadratic_density() {
        let den = Poly { cubic: 0.0 };
        let e = Expansion::new(&den, &(), [0.3, -0.7]).unwrap();
        let a = [1.9, 4.2];
        let (v, g) = e.value_gradient(&a);
        let exact = den.density(&a, &());
        assert!((v - exact).abs() < 1e-13 * exact.abs(), "{v} vs {exact}");
        assert!((g[0] - (2.0 * a[0] + 3.0 * a[1])).abs() < 1e-13);
        assert!((g[1] - (3.0 * a[0] - 2.0)).abs() < 1e-13);
        assert_eq!(e.hessian, [[2.0, 3.0], [3.0, 0.0]]);
    }

    #[test]
    fn a_false_quadratic_declaration_is_rejected() {
        let err = Expansion::new(&Poly { cubic: 1e-3 }, &(), [0.3, -0.7]).unwrap_err();
        assert!(err.contains("declared quadratic"), "{err}");
    }
}
