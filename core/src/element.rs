//! The element trait surface used by solvers, and the generic ANCF element.
//!
//! [`Element`] is object-safe and works on `f64` coordinate slices: it is all a solver
//! crate needs (energy, internal forces, exact tangent, mass matrix, generalized external
//! forces). [`AncfElement`] implements it for any interpolation `I` and any energy model
//! `M` (a [`Term`] or a tuple of terms, each with its own quadrature rule).

use crate::density::Density;
use crate::density::Measure;
use crate::eas::EasTerm;
use crate::interpolation::{shape_derivatives, Interpolation, NodalDof};
use crate::quadrature::{gauss_legendre, CellRule};
use crate::scalar::Scalar;
use crate::stress::{ElementRecovery, RecoveryContext};
use crate::term::{as_vectors, mirror_upper_blocks, reference_measure, Term};
use nalgebra::Vector3;
use num_dual::HyperDual64;
use std::fmt;

/// A failure to evaluate an element, naming the cause.
#[derive(Clone, Debug, PartialEq)]
pub struct ElementError {
    /// What is wrong, naming the element.
    pub message: String,
}

impl fmt::Display for ElementError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for ElementError {}

/// An edge of the reference cell.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Edge {
    /// `η = −1`
    South,
    /// `ξ = +1`
    East,
    /// `η = +1`
    North,
    /// `ξ = −1`
    West,
}

impl Edge {
    /// The point on the edge at parameter `t ∈ [−1, 1]` and the index of the reference
    /// coordinate that varies along it.
    fn point(&self, t: f64) -> ([f64; 3], usize) {
        match self {
            Edge::South => ([t, -1.0, 0.0], 0),
            Edge::East => ([1.0, t, 0.0], 1),
            Edge::North => ([t, 1.0, 0.0], 0),
            Edge::West => ([-1.0, t, 0.0], 1),
        }
    }
}

/// A load on one element, turned into generalized forces `Q_f = ∫ Nᵀ F` (thesis eq. 6.13).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ElementLoad {
    /// A force at the reference point `(ξ, η)`.
    Point {
        /// Reference coordinates `(ξ, η)` of the point on the midplane.
        xi: [f64; 2],
        /// The force, in newtons.
        force: Vector3<f64>,
    },
    /// A force per unit reference length along an edge.
    Edge {
        /// The loaded edge.
        edge: Edge,
        /// Force per unit reference length [N/m].
        force_per_length: Vector3<f64>,
    },
    /// A force per unit reference midplane area.
    Surface {
        /// Force per unit reference area [N/m²].
        force_per_area: Vector3<f64>,
    },
    /// Gravity: acceleration `g` acting on mass density `ρ` over the volume.
    Gravity {
        /// The acceleration of gravity [m/s²].
        acceleration: Vector3<f64>,
        /// Mass density [kg/m³].
        density: f64,
    },
}

/// The element surface a solver uses. All slices are flat element coordinate vectors in
/// the node-major order of [`Element::dofs`], three components per nodal vector.
pub trait Element: Send + Sync {
    /// Name of the variant, e.g. `"thin48-c1 kirchhoff gauss3"`.
    fn name(&self) -> &str;
    /// The nodal vectors of the element (node and functional of each).
    fn dofs(&self) -> &'static [NodalDof];
    /// Number of nodes.
    fn n_nodes(&self) -> usize;
    /// Number of element coordinates (three per nodal vector).
    fn n_dof(&self) -> usize {
        3 * self.dofs().len()
    }
    /// Reference coordinates `q₀`.
    fn reference_coordinates(&self) -> &[f64];
    /// Half extents `(L/2, W/2, h/2)`.
    fn half_extents(&self) -> [f64; 3];
    /// Elastic energy `W(q)`.
    fn energy(&self, q: &[f64]) -> Result<f64, ElementError>;
    /// Internal forces `Q = ∂W/∂q` (overwrites `f`). Returns `W`.
    fn internal_force(&self, q: &[f64], f: &mut [f64]) -> Result<f64, ElementError>;
    /// Internal forces and the exact tangent `K = ∂²W/∂q²`, row-major `n_dof × n_dof`
    /// (overwrites both). Returns `W`.
    fn force_and_tangent(&self, q: &[f64], f: &mut [f64], k: &mut [f64]) -> Result<f64, ElementError>;
    /// Scalar shape functions at a reference point: `r(ξ) = Σ_I N_I q_I`.
    fn shape_values(&self, xi: [f64; 3]) -> Vec<f64>;
    /// Position `r(ξ)` for coordinates `q`.
    fn position(&self, q: &[f64], xi: [f64; 3]) -> Vector3<f64> {
        let n = self.shape_values(xi);
        let mut r = Vector3::zeros();
        for (i, ni) in n.iter().enumerate() {
            r += Vector3::new(q[3 * i], q[3 * i + 1], q[3 * i + 2]) * *ni;
        }
        r
    }
    /// The scalar mass matrix `m_IJ = ρ ∫_V N_I N_J dV`; the element mass matrix is
    /// `m ⊗ I₃` (thesis eq. 6.13). Row-major `N_SHAPE × N_SHAPE`.
    fn scalar_mass_matrix(&self, density: f64) -> Vec<f64>;
    /// Generalized external forces of a load (length `n_dof`).
    fn generalized_force(&self, load: &ElementLoad) -> Vec<f64>;
    /// The quadrature of an edge that edge loads use: reference points and weights times
    /// the reference length element (`Σ w = ` the edge's reference length). Empty for
    /// elements without edge loads.
    fn edge_rule(&self, edge: Edge) -> Vec<([f64; 3], f64)> {
        let _ = edge;
        Vec::new()
    }
    /// The first derivatives of the scalar shape functions along the element's axes at a
    /// reference point, `[∂N_I/∂x, ∂N_I/∂y, ∂N_I/∂z]`, so that `r_x(ξ) = Σ_I ∂N_I/∂x q_I`
    /// (distributed moments act on these fields, [`crate::moments::EdgeMoment`]). `None`
    /// for elements that do not provide them.
    fn shape_gradients(&self, xi: [f64; 3]) -> Option<[Vec<f64>; 3]> {
        let _ = xi;
        None
    }
    /// The oracle in directional form: the total element energy at `q + s v + t w`
    /// differentiated by second-order forward AD (hyper-dual numbers) over all coordinates,
    /// giving `W`, `∇W·v`, `∇W·w` and `wᵀ ∇²W v` of the same energy the fast path
    /// differentiates. `None` for elements without a generic energy.
    /// [`crate::oracle::oracle_dense`] assembles `Q` and `K` from it for any `dyn Element`.
    fn oracle_directional(&self, q: &[f64], v: &[f64], w: &[f64]) -> Option<Directional> {
        let _ = (q, v, w);
        None
    }
    /// The energy–momentum discrete gradient of the step `q₀ → q₁` with numerical dissipation
    /// `chi` (overwrites `f`, and `k` with the full `n_dof × n_dof` tangent `∂Q/∂q₁` if
    /// given): `Q · (q₁ − q₀) = W(q₁) − W(q₀) + dissipation`, no net force or torque (see
    /// `Term::add_discrete_gradient`). Returns `W(q₁)`. The default: an error naming the
    /// element.
    fn discrete_gradient(
        &self,
        q0: &[f64],
        q1: &[f64],
        chi: f64,
        f: &mut [f64],
        k: Option<&mut [f64]>,
    ) -> Result<f64, ElementError> {
        let _ = (q0, q1, chi, f, k);
        Err(ElementError {
            message: format!("{}: no energy–momentum discrete gradient", self.name()),
        })
    }
    /// Strain and stress recovery at coordinates `q` ([`crate::stress`]): Green–Lagrange
    /// strain, second Piola–Kirchhoff stress, deformation gradient and energy density at the
    /// in-plane integration points and requested stations, and section forces. `None` for
    /// elements whose energy does not support it.
    fn recover(
        &self,
        q: &[f64],
        request: &crate::stress::RecoveryRequest,
    ) -> Option<Result<crate::stress::ElementRecovery, ElementError>> {
        let _ = (q, request);
        None
    }
}

/// Energy and directional derivatives at one state ([`Element::oracle_directional`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Directional {
    /// `W(q)`.
    pub energy: f64,
    /// `∇W · v`.
    pub along_v: f64,
    /// `∇W · w`.
    pub along_w: f64,
    /// `wᵀ ∇²W v`.
    pub mixed: f64,
}

/// An energy model: a term or a tuple of terms.
pub trait EnergyModel<I: Interpolation>: Send + Sync + Clone + fmt::Debug + 'static {
    /// The strain energy `W(q)`.
    fn energy(&self, q: &[f64]) -> f64;
    /// Add `Q = ∂W/∂q` to `f`; returns `W`.
    fn add_force(&self, q: &[f64], f: &mut [f64]) -> f64;
    /// Accumulate forces and the *upper block triangle* of the tangent.
    fn add_force_tangent_upper(&self, q: &[f64], f: &mut [f64], k: &mut [f64]) -> f64;
    /// Energy on any scalar (the oracle).
    fn energy_generic<D: Scalar>(&self, q: &[Vector3<D>]) -> D;
    /// [`EnergyModel::add_force`] with every term evaluated point by point, without the
    /// lane batching of [`crate::lanes`] (and, with EAS, by the local Newton iteration):
    /// the reference for tests and benchmarks of the batched path. (No default: a model
    /// that forwarded it to `add_force` would compare the batched path with itself.)
    fn add_force_pointwise(&self, q: &[f64], f: &mut [f64]) -> f64;
    /// [`EnergyModel::add_force_tangent_upper`] point by point (see
    /// [`EnergyModel::add_force_pointwise`]).
    fn add_force_tangent_pointwise(&self, q: &[f64], f: &mut [f64], k: &mut [f64]) -> f64;
    /// Strain and stress recovery of the model at `q` ([`crate::stress`]); `None` (the
    /// default) if the model does not support it.
    fn recover(&self, ctx: &RecoveryContext<'_>, q: &[f64]) -> Option<Result<ElementRecovery, String>> {
        let _ = (ctx, q);
        None
    }
    /// Add the energy–momentum discrete gradient `Q(q₀, q₁)` of the step `q₀ → q₁` with
    /// numerical dissipation `chi` (Simo–Tarnow / Gonzalez; see `Term::add_discrete_gradient`)
    /// to `f` and, if asked, its tangent `∂Q/∂q₁` (all entries, row-major) to `k`. Returns
    /// `W(q₁)`. The default: an error, the model has no discrete gradient.
    fn add_discrete_gradient(
        &self,
        q0: &[f64],
        q1: &[f64],
        chi: f64,
        f: &mut [f64],
        k: Option<&mut [f64]>,
    ) -> Result<f64, String> {
        let _ = (q0, q1, chi, f, k);
        Err("the energy model has no energy–momentum discrete gradient".into())
    }
}

impl<I: Interpolation, Den: Density<N>, const N: usize, const A: usize> EnergyModel<I>
    for EasTerm<I, Den, N, A>
{
    fn energy(&self, q: &[f64]) -> f64 {
        EasTerm::energy(self, q)
    }
    fn add_force(&self, q: &[f64], f: &mut [f64]) -> f64 {
        EasTerm::add_force(self, q, f)
    }
    fn add_force_tangent_upper(&self, q: &[f64], f: &mut [f64], k: &mut [f64]) -> f64 {
        EasTerm::add_force_tangent_upper(self, q, f, k)
    }
    fn energy_generic<D: Scalar>(&self, q: &[Vector3<D>]) -> D {
        EasTerm::energy_generic(self, q)
    }
    fn add_force_pointwise(&self, q: &[f64], f: &mut [f64]) -> f64 {
        EasTerm::add_force_pointwise(self, q, f)
    }
    fn add_force_tangent_pointwise(&self, q: &[f64], f: &mut [f64], k: &mut [f64]) -> f64 {
        EasTerm::add_force_tangent_pointwise(self, q, f, k)
    }
    fn add_discrete_gradient(
        &self,
        _q0: &[f64],
        _q1: &[f64],
        _chi: f64,
        _f: &mut [f64],
        _k: Option<&mut [f64]>,
    ) -> Result<f64, String> {
        Err(format!(
            "{}: the energy–momentum discrete gradient is not available with enhanced assumed strains \
             (the condensed parameters α(q) are not a function of the step's end states)",
            self.term().density().name()
        ))
    }
    /// The enhanced strains at the condensed parameters `α*(q)` included (thesis eq. 18.58).
    fn recover(&self, ctx: &RecoveryContext<'_>, q: &[f64]) -> Option<Result<ElementRecovery, String>> {
        let alpha = match self.condensed_parameters(q) {
            Ok(a) => a,
            Err(e) => return Some(Err(e)),
        };
        let term = self.term();
        let inplane = crate::stress::inplane_points(&term.rule().points);
        crate::stress::recover_density::<I, Den, N>(term.density(), &inplane, ctx, q, &alpha, None)
    }
}

impl<I: Interpolation, Den: Density<N>, const N: usize> EnergyModel<I> for Term<I, Den, N> {
    fn energy(&self, q: &[f64]) -> f64 {
        Term::energy(self, q)
    }
    fn add_force(&self, q: &[f64], f: &mut [f64]) -> f64 {
        Term::add_force(self, q, f)
    }
    fn add_force_tangent_upper(&self, q: &[f64], f: &mut [f64], k: &mut [f64]) -> f64 {
        Term::add_force_tangent_upper(self, q, f, k)
    }
    fn energy_generic<D: Scalar>(&self, q: &[Vector3<D>]) -> D {
        Term::energy_generic(self, q)
    }
    fn add_force_pointwise(&self, q: &[f64], f: &mut [f64]) -> f64 {
        Term::add_force_pointwise(self, q, f)
    }
    fn add_force_tangent_pointwise(&self, q: &[f64], f: &mut [f64], k: &mut [f64]) -> f64 {
        Term::add_force_tangent_pointwise(self, q, f, k)
    }
    fn add_discrete_gradient(
        &self,
        q0: &[f64],
        q1: &[f64],
        chi: f64,
        f: &mut [f64],
        k: Option<&mut [f64]>,
    ) -> Result<f64, String> {
        Ok(Term::add_discrete_gradient(self, q0, q1, chi, f, k))
    }
    fn recover(&self, ctx: &RecoveryContext<'_>, q: &[f64]) -> Option<Result<ElementRecovery, String>> {
        let inplane = crate::stress::inplane_points(&self.rule().points);
        crate::stress::recover_density::<I, Den, N>(self.density(), &inplane, ctx, q, &[], None)
    }
}

macro_rules! tuple_model {
    ($($t:ident $i:tt),+) => {
        impl<I: Interpolation, $($t: EnergyModel<I>),+> EnergyModel<I> for ($($t,)+) {
            fn energy(&self, q: &[f64]) -> f64 {
                0.0 $(+ self.$i.energy(q))+
            }
            fn add_force(&self, q: &[f64], f: &mut [f64]) -> f64 {
                0.0 $(+ self.$i.add_force(q, f))+
            }
            fn add_force_tangent_upper(&self, q: &[f64], f: &mut [f64], k: &mut [f64]) -> f64 {
                0.0 $(+ self.$i.add_force_tangent_upper(q, f, k))+
            }
            fn energy_generic<D: Scalar>(&self, q: &[Vector3<D>]) -> D {
                D::zero() $(+ self.$i.energy_generic(q))+
            }
            fn add_force_pointwise(&self, q: &[f64], f: &mut [f64]) -> f64 {
                0.0 $(+ self.$i.add_force_pointwise(q, f))+
            }
            fn add_force_tangent_pointwise(&self, q: &[f64], f: &mut [f64], k: &mut [f64]) -> f64 {
                0.0 $(+ self.$i.add_force_tangent_pointwise(q, f, k))+
            }
            fn add_discrete_gradient(
                &self,
                q0: &[f64],
                q1: &[f64],
                chi: f64,
                f: &mut [f64],
                mut k: Option<&mut [f64]>,
            ) -> Result<f64, String> {
                Ok(0.0 $(+ self.$i.add_discrete_gradient(q0, q1, chi, f, k.as_deref_mut())?)+)
            }
            /// The first part that supports recovery.
            fn recover(&self, ctx: &RecoveryContext<'_>, q: &[f64]) -> Option<Result<ElementRecovery, String>> {
                None $(.or_else(|| self.$i.recover(ctx, q)))+
            }
        }
    };
}
tuple_model!(A 0);
tuple_model!(A 0, B 1);
tuple_model!(A 0, B 1, C 2);
tuple_model!(A 0, B 1, C 2, E 3);
tuple_model!(A 0, B 1, C 2, E 3, F 4);

/// A generic ANCF element: interpolation `I`, energy model `M`.
#[derive(Clone, Debug)]
pub struct AncfElement<I: Interpolation, M: EnergyModel<I>> {
    name: String,
    model: M,
    half: [f64; 3],
    q0: Vec<f64>,
    /// Element-specific strip lengths (thesis eq. 13.42), when the kinematics uses them.
    strips: Option<crate::geometry::StripLengths>,
    _interp: std::marker::PhantomData<I>,
}

/// Whether every entry is finite: `x · 0` is zero for a finite `x` and NaN otherwise, summed
/// in eight independent lanes (vectorizes; the tangent of a 72-dof element has 5184 entries).
fn all_finite(v: &[f64]) -> bool {
    let mut acc = [0.0f64; 8];
    let chunks = v.chunks_exact(8);
    let rest = chunks.remainder().iter().fold(0.0, |a, x| a + x * 0.0);
    for c in chunks {
        for (a, x) in acc.iter_mut().zip(c) {
            *a += x * 0.0;
        }
    }
    acc.iter().sum::<f64>() + rest == 0.0
}

fn check_finite(what: &str, name: &str, v: &[f64]) -> Result<(), ElementError> {
    if all_finite(v) {
        return Ok(());
    }
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(ElementError {
            message: format!(
                "{name}: non-finite {what} (entry {i} = {}); the element is degenerate in the current \
                 configuration (e.g. collapsed midplane with vanishing normal, or an EAS condensation whose matrix \
                 ∂²W/∂α² is not positive definite) or the coordinates are not finite",
                v[i]
            ),
        });
    }
    Ok(())
}

impl<I: Interpolation, M: EnergyModel<I>> AncfElement<I, M> {
    /// An element of energy model `model`, half extents `(L/2, W/2, h/2)` and reference
    /// coordinates `q0`.
    pub fn new(name: impl Into<String>, model: M, half: [f64; 3], q0: Vec<f64>) -> Self {
        Self {
            name: name.into(),
            model,
            half,
            q0,
            strips: None,
            _interp: std::marker::PhantomData,
        }
    }

    /// The element with element-specific lengths and widths (thesis Section 13,
    /// eq. 13.42): its shape functions at `(ξ, η)` are those of the rectangle
    /// `L(η) × W(ξ)` of the material strips through the point, for positions, loads and mass
    /// alike (the energy model's terms must be built with the same strips,
    /// [`crate::term::Term::with_strips`]).
    pub fn with_strips(mut self, strips: crate::geometry::StripLengths) -> Self {
        self.strips = Some(strips);
        self
    }

    /// The half extents the shape functions use at `xi`: the nominal ones, or those of the
    /// strips through `xi`.
    pub fn half_at(&self, xi: [f64; 3]) -> [f64; 3] {
        match &self.strips {
            Some(s) => s.half_at(xi, self.half[2]),
            None => self.half,
        }
    }

    /// The energy model.
    pub fn model(&self) -> &M {
        &self.model
    }

    fn has_thickness_field() -> bool {
        I::MONOMIALS.iter().any(|m| m[2] > 0)
    }

    fn max_degree(axis: usize) -> usize {
        I::MONOMIALS.iter().map(|m| m[axis] as usize).max().unwrap_or(0)
    }

    /// A rule exact for products of two shape functions on an affine reference, with one
    /// extra point for distorted references.
    fn product_rule(&self) -> CellRule {
        let rx = gauss_legendre(Self::max_degree(0) + 2);
        let ry = gauss_legendre(Self::max_degree(1) + 2);
        let rz = gauss_legendre(Self::max_degree(2) + 1);
        CellRule::volume(&rx, &ry, &rz)
    }

    /// Reference volume measure per `dξ dη dζ` at a point.
    fn volume_measure(&self, xi: [f64; 3]) -> f64 {
        let q0 = as_vectors(&self.q0);
        let half = self.half_at(xi);
        let sd = shape_derivatives::<I, f64>(xi, half);
        if Self::has_thickness_field() {
            reference_measure(Measure::Volume, &sd, &q0, half)
        } else {
            reference_measure(Measure::Area, &sd, &q0, half) * half[2]
        }
    }
}

impl<I: Interpolation, M: EnergyModel<I>> Element for AncfElement<I, M> {
    fn name(&self) -> &str {
        &self.name
    }
    fn dofs(&self) -> &'static [NodalDof] {
        I::DOFS
    }
    fn n_nodes(&self) -> usize {
        I::N_NODES
    }
    fn reference_coordinates(&self) -> &[f64] {
        &self.q0
    }
    fn half_extents(&self) -> [f64; 3] {
        self.half
    }
    fn energy(&self, q: &[f64]) -> Result<f64, ElementError> {
        check_finite("coordinates", &self.name, q)?;
        let w = self.model.energy(q);
        check_finite("energy", &self.name, &[w])?;
        Ok(w)
    }
    fn internal_force(&self, q: &[f64], f: &mut [f64]) -> Result<f64, ElementError> {
        check_finite("coordinates", &self.name, q)?;
        f.iter_mut().for_each(|x| *x = 0.0);
        let w = self.model.add_force(q, f);
        check_finite("internal force", &self.name, f)?;
        Ok(w)
    }
    fn force_and_tangent(&self, q: &[f64], f: &mut [f64], k: &mut [f64]) -> Result<f64, ElementError> {
        check_finite("coordinates", &self.name, q)?;
        f.iter_mut().for_each(|x| *x = 0.0);
        k.iter_mut().for_each(|x| *x = 0.0);
        let w = self.model.add_force_tangent_upper(q, f, k);
        mirror_upper_blocks(k, I::N_SHAPE);
        check_finite("internal force", &self.name, f)?;
        check_finite("tangent stiffness", &self.name, k)?;
        Ok(w)
    }
    fn discrete_gradient(
        &self,
        q0: &[f64],
        q1: &[f64],
        chi: f64,
        f: &mut [f64],
        mut k: Option<&mut [f64]>,
    ) -> Result<f64, ElementError> {
        check_finite("coordinates", &self.name, q0)?;
        check_finite("coordinates", &self.name, q1)?;
        f.iter_mut().for_each(|x| *x = 0.0);
        if let Some(k) = k.as_deref_mut() {
            k.iter_mut().for_each(|x| *x = 0.0);
        }
        let w = self
            .model
            .add_discrete_gradient(q0, q1, chi, f, k.as_deref_mut())
            .map_err(|message| ElementError {
                message: format!("{}: {message}", self.name),
            })?;
        check_finite("discrete gradient", &self.name, f)?;
        if let Some(k) = k {
            check_finite("discrete-gradient tangent", &self.name, k)?;
        }
        Ok(w)
    }
    fn shape_values(&self, xi: [f64; 3]) -> Vec<f64> {
        shape_derivatives::<I, f64>(xi, self.half_at(xi)).n
    }
    fn scalar_mass_matrix(&self, density: f64) -> Vec<f64> {
        let ns = I::N_SHAPE;
        let mut m = vec![0.0; ns * ns];
        let rule = self.product_rule();
        for (&xi, &w) in rule.points.iter().zip(&rule.weights) {
            let n = self.shape_values(xi);
            let wm = w * density * self.volume_measure(xi);
            for i in 0..ns {
                for j in 0..ns {
                    m[i * ns + j] += wm * n[i] * n[j];
                }
            }
        }
        m
    }
    fn edge_rule(&self, edge: Edge) -> Vec<([f64; 3], f64)> {
        let r = gauss_legendre(Self::max_degree(0).max(Self::max_degree(1)) + 2);
        let q0 = as_vectors(&self.q0);
        r.points
            .iter()
            .zip(&r.weights)
            .map(|(&t, &w)| {
                let (xi, axis) = edge.point(t);
                let half = self.half_at(xi);
                let sd = shape_derivatives::<I, f64>(xi, half);
                let tangent = if axis == 0 { &sd.n_x } else { &sd.n_y };
                let mut rt = Vector3::zeros();
                for (b, qi) in tangent.iter().zip(&q0) {
                    rt += qi * *b;
                }
                (xi, w * rt.norm() * half[axis])
            })
            .collect()
    }
    fn shape_gradients(&self, xi: [f64; 3]) -> Option<[Vec<f64>; 3]> {
        let sd = shape_derivatives::<I, f64>(xi, self.half_at(xi));
        Some([sd.n_x, sd.n_y, sd.n_z])
    }
    fn recover(
        &self,
        q: &[f64],
        request: &crate::stress::RecoveryRequest,
    ) -> Option<Result<ElementRecovery, ElementError>> {
        if q.len() != self.q0.len() {
            return Some(Err(ElementError {
                message: format!(
                    "{}: recovery needs {} coordinates, got {}",
                    self.name,
                    self.q0.len(),
                    q.len()
                ),
            }));
        }
        if let Err(e) = check_finite("coordinates", &self.name, q) {
            return Some(Err(e));
        }
        let half_at = |xi: [f64; 3]| self.half_at(xi);
        let ctx = RecoveryContext {
            request,
            half_at: &half_at,
            q0: &self.q0,
        };
        let name = &self.name;
        self.model.recover(&ctx, q).map(|r| {
            r.map_err(|e| ElementError {
                message: format!("{name}: stress recovery: {e}"),
            })
        })
    }
    fn oracle_directional(&self, q: &[f64], v: &[f64], w: &[f64]) -> Option<Directional> {
        let n = 3 * I::N_SHAPE;
        if q.len() != n || v.len() != n || w.len() != n {
            return None;
        }
        let x: Vec<Vector3<HyperDual64>> = (0..I::N_SHAPE)
            .map(|i| Vector3::from_fn(|a, _| HyperDual64::new(q[3 * i + a], v[3 * i + a], w[3 * i + a], 0.0)))
            .collect();
        let e = self.model.energy_generic(&x);
        Some(Directional {
            energy: e.re,
            along_v: e.eps1,
            along_w: e.eps2,
            mixed: e.eps1eps2,
        })
    }
    fn generalized_force(&self, load: &ElementLoad) -> Vec<f64> {
        let ns = I::N_SHAPE;
        let mut f = vec![0.0; 3 * ns];
        let mut add = |n: &[f64], force: Vector3<f64>| {
            for i in 0..ns {
                for a in 0..3 {
                    f[3 * i + a] += n[i] * force[a];
                }
            }
        };
        match *load {
            ElementLoad::Point { xi, force } => add(&self.shape_values([xi[0], xi[1], 0.0]), force),
            ElementLoad::Edge {
                edge,
                force_per_length,
            } => {
                for (xi, wds) in self.edge_rule(edge) {
                    add(&self.shape_values(xi), force_per_length * wds);
                }
            }
            ElementLoad::Surface { force_per_area } => {
                let rx = gauss_legendre(Self::max_degree(0) + 2);
                let ry = gauss_legendre(Self::max_degree(1) + 2);
                let rule = CellRule::surface(&rx, &ry);
                let q0 = as_vectors(&self.q0);
                for (&xi, &w) in rule.points.iter().zip(&rule.weights) {
                    let half = self.half_at(xi);
                    let sd = shape_derivatives::<I, f64>(xi, half);
                    let da = reference_measure(Measure::Area, &sd, &q0, half);
                    add(&sd.n, force_per_area * (w * da));
                }
            }
            ElementLoad::Gravity {
                acceleration,
                density,
            } => {
                let rule = self.product_rule();
                for (&xi, &w) in rule.points.iter().zip(&rule.weights) {
                    let n = self.shape_values(xi);
                    add(&n, acceleration * (w * density * self.volume_measure(xi)));
                }
            }
        }
        f
    }
}

#[cfg(test)]
mod tests {
    use super::all_finite;

    #[test]
    fn all_finite_finds_every_non_finite_entry() {
        let base: Vec<f64> = (0..21).map(|i| (i as f64 - 10.0) * 1e300).collect();
        assert!(all_finite(&base));
        assert!(all_finite(&[]));
        for bad in [f64::INFINITY, f64::NEG_INFINITY, f64::NAN] {
            // in the vectorized chunks and in the remainder
            for i in 0..base.len() {
                let mut v = base.clone();
                v[i] = bad;
                assert!(!all_finite(&v), "entry {i} = {bad} not found");
            }
        }
    }
}
