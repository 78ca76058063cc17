//! Energy densities and their integration points.

use crate::interpolation::DerivativeIndex;
use crate::invariant::Invariants;
use crate::scalar::Scalar;
use nalgebra::Vector3;

/// Where a kinematic vector is sampled.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Site {
    /// At the integration point itself.
    Point,
    /// At a fixed reference point `(ξ, η, ζ)`, e.g. an ANS tying point (thesis Section 18.2).
    Fixed([f64; 3]),
    /// At the in-plane point `(ξ, η)` in the layer `ζ` of the integration point: the tying
    /// points of continuum shells, whose assumed strains are tied layer by layer.
    Layer([f64; 2]),
}

impl Site {
    /// The reference point of the site for an integration point `xi`.
    #[inline]
    pub fn resolve(&self, xi: [f64; 3]) -> [f64; 3] {
        match *self {
            Site::Point => xi,
            Site::Fixed(p) => p,
            Site::Layer([a, b]) => [a, b, xi[2]],
        }
    }
}

/// A kinematic vector: a partial derivative of the position field at a site.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KinematicVector {
    /// Which partial derivative `∂^(i+j+k) r / ∂x^i ∂y^j ∂z^k` of the position field.
    pub derivative: DerivativeIndex,
    /// Where it is sampled.
    pub site: Site,
}

impl KinematicVector {
    /// The derivative `derivative` of the position field at the integration point.
    pub const fn at_point(derivative: DerivativeIndex) -> Self {
        Self {
            derivative,
            site: Site::Point,
        }
    }
}

/// The integration domain of a density.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Measure {
    /// Per unit reference midplane area (`dA = |r₀,x × r₀,y| dx dy`).
    Area,
    /// Per unit reference volume (`dV = det[r₀,x r₀,y r₀,z] dx dy dz`).
    Volume,
}

/// Reference data of a density at one integration point.
#[derive(Clone, Debug)]
pub struct Prepared<P> {
    /// Data the density needs (reference metric, frame, constants).
    pub point: P,
    /// The invariants at this point (coefficients may depend on the point, e.g. ANS weights).
    pub invariants: Invariants,
}

/// An energy density written once over any scalar, as a function of `N` invariants.
///
/// This is the one place an energy is defined: the fast path differentiates
/// [`Density::density`] with second-order duals over its `N` arguments, the oracle evaluates
/// it on duals over all element coordinates.
pub trait Density<const N: usize>: Send + Sync + Clone + std::fmt::Debug + 'static {
    /// Reference data at an integration point.
    type Point: Send + Sync + Clone + std::fmt::Debug;

    /// A short name (`"kirchhoff"`, `"membrane"`, ...), used in messages.
    fn name(&self) -> &'static str;

    /// Integration domain.
    fn measure(&self) -> Measure {
        Measure::Area
    }

    /// The kinematic vectors the invariants are built from.
    fn kinematics(&self) -> Vec<KinematicVector>;

    /// Reference data at the point `xi`, from the reference kinematic vectors `g0`.
    /// An error names the degeneracy (vanishing normal, left-handed slopes, ...).
    fn prepare(&self, xi: [f64; 3], g0: &[Vector3<f64>]) -> Result<Prepared<Self::Point>, String>;

    /// The number `A` of *enhanced parameters* `α` (enhanced assumed strains, thesis
    /// eq. 18.58–18.59): element-wide parameters whose enhanced strains `G α` are *added to
    /// the invariants*, `args = I(g) + Gᵀ α` (see [`Density::enhancement`]). Densities with
    /// enhanced parameters are integrated by [`crate::eas::EasTerm`], which condenses `α`
    /// out statically.
    fn n_enhanced(&self) -> usize {
        0
    }

    /// The enhancement `G` at a point, row-major `A × N`: the density is evaluated on
    /// `args_k = (L I)_k + Σ_j G[j·N + k] α_j` ([`Density::linear_map`]). Empty without
    /// enhanced parameters.
    fn enhancement<'a>(&self, _point: &'a Self::Point) -> &'a [f64] {
        &[]
    }

    /// An optional linear map `L` at a point (`args = L I`, then the enhancement): a density
    /// whose natural arguments are fixed linear combinations of a few simple invariants (local
    /// strain components of dot products, say) declares the combination here instead of in
    /// its invariants, so that each invariant keeps few terms; the fast path pulls the
    /// derivatives back with `Lᵀ` (exact).
    fn linear_map<'a>(&self, _point: &'a Self::Point) -> Option<&'a [[f64; N]; N]> {
        None
    }

    /// Whether `ψ` is a polynomial of degree at most two in its arguments (linear
    /// elasticity in a strain measure). The fast path then expands it exactly once per
    /// integration point and evaluates the expansion instead of second-order duals
    /// ([`crate::quadratic`]); the declaration is checked when the term is built.
    fn quadratic(&self) -> bool {
        false
    }

    /// The energy per unit reference measure as a function of the (enhanced) invariants.
    fn density<D: Scalar>(&self, args: &[D; N], point: &Self::Point) -> D;

    /// Strain and stress recovery ([`crate::stress`]): the local Green–Lagrange strain, the
    /// second Piola–Kirchhoff stress conjugate to it (from this density by AD) and the
    /// energy per unit volume at the arguments `args` the energy is evaluated on (assumed
    /// and enhanced strains included), at the thickness coordinate `zeta` (for an area
    /// density, the station through the thickness; a volume density is prepared at its own
    /// point and ignores it). `None` (the default) if the density does not support it.
    fn local_state(
        &self,
        args: &[f64; N],
        point: &Self::Point,
        zeta: f64,
    ) -> Option<crate::stress::LocalState> {
        let _ = (args, point, zeta);
        None
    }

    /// The layer interfaces in `ζ`, from −1 to 1 (`[−1, 1]` for one layer), for the
    /// through-thickness stations and integration of [`crate::stress`].
    fn layer_interfaces(&self) -> Vec<f64> {
        vec![-1.0, 1.0]
    }
}
