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
//!
//! # Modules
//!
//! The term is split by concern, each module importing only those below it:
//! [`crate::point`] (the reference data of an integration point and the gathers),
//! [`crate::arguments`] (the density's arguments `L I + Gᵀα` and their derivatives over
//! the enhanced parameters), [`crate::kernels`] (the Kronecker, dense and GEMM
//! accumulations of forces and tangents) and [`crate::linalg`] (the small dense products);
//! this module holds the term itself and, in `accumulate`, its fast-path drivers. The
//! items of those modules that the elements use are re-exported here.

pub use crate::arguments::{arguments, pull_back, pull_back_gradient, EnhancedPoint};
use crate::density::{Density, KinematicVector, Prepared, Site};
use crate::interpolation::{shape_derivatives, Interpolation};
use crate::invariant::{add_gradient, add_gradient_slots, add_hessian_upper, Invariants};
pub use crate::kernels::Accumulation;
use crate::kernels::{all_dots, choose_accumulation};
use crate::lanes::Batch;
pub use crate::linalg::outer;
use crate::point::gather;
pub use crate::point::{
    as_vectors, reference_measure, Coordinates, InvariantLayout, InvariantSupport, SparseRows, TermPoint,
};
use crate::quadratic::Expansion;
use crate::quadrature::CellRule;
use crate::scalar::Scalar;
use crate::smalldual::{Grad, Hyper};
use nalgebra::{Matrix3, Vector3};
use std::marker::PhantomData;
use std::sync::Arc;

mod accumulate;
pub mod discrete_gradient;

pub use crate::arguments::enhance;
pub use crate::arguments::EnhancedTotals;
pub use crate::kernels::{accumulate_tangent_upper, add_dense_upper, mirror_upper_blocks};
pub use crate::linalg::axpy;

/// Stack capacity (3-vectors) of the chain-rule scratch; larger supports use the heap.
const STACK_SLOTS: usize = 32;
const STACK_UNION: usize = 16;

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

    /// [`Term::new`] with element-specific lengths and widths (thesis Section 13,
    /// eq. 13.42): the shape functions at each point are those of the rectangle
    /// `L(η) × W(ξ)` of the material strips through it, `strips.half_at(ξ, h/2)`; `half` stays
    /// the element's nominal half extents.
    pub fn with_strips(
        density: Den,
        rule: CellRule,
        half: [f64; 3],
        strips: &crate::geometry::StripLengths,
        q0: &[f64],
    ) -> Result<Self, String> {
        if density.n_enhanced() > 0 {
            return Err(format!(
                "{}: element-specific lengths are not available with enhanced parameters",
                density.name()
            ));
        }
        Self::build_with(density, rule, half, &|xi| strips.half_at(xi, half[2]), q0)
    }

    /// [`Term::new`] for densities with enhanced parameters (used by [`crate::eas::EasTerm`]).
    pub(crate) fn build(density: Den, rule: CellRule, half: [f64; 3], q0: &[f64]) -> Result<Self, String> {
        Self::build_with(density, rule, half, &|_| half, q0)
    }

    /// [`Term::with_strips`] when `strips` is given, else [`Term::new`].
    pub fn with_strips_or_new(
        density: Den,
        rule: CellRule,
        half: [f64; 3],
        strips: Option<&crate::geometry::StripLengths>,
        q0: &[f64],
    ) -> Result<Self, String> {
        match strips {
            Some(s) => Self::with_strips(density, rule, half, s, q0),
            None => Self::new(density, rule, half, q0),
        }
    }

    /// [`Term::build`] with the half extents of each point given by `half_at(ξ)`.
    fn build_with(
        density: Den,
        rule: CellRule,
        half: [f64; 3],
        half_at: &dyn Fn([f64; 3]) -> [f64; 3],
        q0: &[f64],
    ) -> Result<Self, String> {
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
            let point_half = half_at(xi);
            if point_half.iter().any(|s| !(s.is_finite() && *s > 0.0)) {
                return Err(format!(
                    "{}: strip dimensions must be positive and finite, got L/2, W/2, h/2 = {:?} at {:?}",
                    I::NAME,
                    point_half,
                    xi
                ));
            }
            let half = point_half;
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
                half,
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

    /// The density.
    pub fn density(&self) -> &Den {
        &self.density
    }

    /// The quadrature rule.
    pub fn rule(&self) -> &CellRule {
        &self.rule
    }

    /// The reference data of every integration point.
    pub fn points(&self) -> &[TermPoint<Den::Point>] {
        &self.points
    }

    /// The kinematic vectors of the density.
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
        q.gather(p, I::N_SHAPE, g);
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

    /// Energy of the term on any scalar, shape functions re-evaluated from `I` (the oracle).
    pub fn energy_generic<D: Scalar>(&self, q: &[Vector3<D>]) -> D {
        self.energy_generic_with(q, &[])
    }

    /// [`Term::energy_generic`] with enhanced parameters `alpha` on any scalar.
    pub fn energy_generic_with<D: Scalar>(&self, q: &[Vector3<D>], alpha: &[D]) -> D {
        let mut w = D::zero();
        let mut g = vec![Vector3::new(D::zero(), D::zero(), D::zero()); self.n_vec()];
        let mut inv = [D::zero(); N];
        for p in &self.points {
            self.kinematic_vectors_generic(p, q, p.half, &mut g);
            p.layout.invariants.eval(&g, &mut inv);
            let args = arguments(&self.density, &p.point, inv, alpha);
            w += self.density.density(&args, &p.point) * p.weight;
        }
        w
    }
}
