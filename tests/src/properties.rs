//! The property checks every element variant is held to, shared by the property tests of
//! all families: a rigid motion gives zero energy and forces and the reference is
//! strain-free; the fast path equals the oracle; kinematic Hessians are symmetric; forces
//! and tangents equal central finite differences of the energy and the forces.

use crate::{coordinate_scale, fd_gradient, fd_jacobian, rel_max_diff, rigid_motion};
use ancf_core::density::Density;
use ancf_core::element::{AncfElement, Element, EnergyModel};
use ancf_core::interpolation::Interpolation;
use ancf_core::nalgebra::allocator::Allocator;
use ancf_core::nalgebra::{DefaultAllocator, Matrix3, Rotation3, Unit, Vector3, U1};
use ancf_core::num_dual::Dual2Vec;
use ancf_core::oracle::oracle;
use ancf_core::scalar::Scalar;
use ancf_core::term::{as_vectors, Term};
use proptest::prelude::*;

/// The random motion of a property case: the deformation `amplitude · perturbation` (scaled
/// per coordinate, [`Subject::deformed`]) and a rigid motion.
#[derive(Clone, Debug)]
pub struct Motion {
    /// Random perturbation in [-1, 1] per coordinate.
    pub perturbation: Vec<f64>,
    pub amplitude: f64,
    /// Rotation axis (never zero) and angle.
    pub rotation: (Vector3<f64>, f64),
    pub translation: Vector3<f64>,
}

/// Random motions of an element with `ndof` coordinates: deformation amplitudes up to 0.08,
/// any rotation, translations up to 10.
pub fn motion(ndof: usize) -> impl Strategy<Value = Motion> {
    (
        prop::collection::vec(-1.0f64..1.0, ndof),
        0.0f64..0.08,
        (prop::array::uniform3(-1.0f64..1.0), -3.1f64..3.1),
        prop::array::uniform3(-10.0f64..10.0),
    )
        .prop_map(|(perturbation, amplitude, (axis, angle), t)| Motion {
            perturbation,
            amplitude,
            rotation: (Vector3::from(axis) + Vector3::new(1e-3, 0.0, 0.0), angle),
            translation: Vector3::from(t),
        })
}

impl Motion {
    /// The deformed coordinates of the subject.
    pub fn deformed<I: Interpolation, M: EnergyModel<I>>(&self, s: &Subject<I, M>) -> Vec<f64> {
        s.deformed(&self.perturbation, self.amplitude)
    }

    /// [`rigid_body`] with this motion's rotation and translation.
    pub fn rigid_body<I: Interpolation, M: EnergyModel<I>>(
        &self,
        s: &Subject<I, M>,
    ) -> Result<(), TestCaseError> {
        let rot = Rotation3::from_axis_angle(&Unit::new_normalize(self.rotation.0), self.rotation.1);
        rigid_body(s, &rot, &self.translation)
    }

    /// [`fast_equals_oracle`] at the deformed coordinates.
    pub fn fast_equals_oracle<I: Interpolation, M: EnergyModel<I>>(
        &self,
        s: &Subject<I, M>,
    ) -> Result<(), TestCaseError>
    where
        Dual2Vec<f64, I::Dofs>: Scalar,
        DefaultAllocator: Allocator<U1, I::Dofs> + Allocator<I::Dofs, I::Dofs>,
    {
        fast_equals_oracle(s, &self.deformed(s))
    }

    /// [`finite_differences`] at the deformed coordinates.
    pub fn finite_differences<I: Interpolation, M: EnergyModel<I>>(
        &self,
        s: &Subject<I, M>,
    ) -> Result<(), TestCaseError> {
        finite_differences(s, &self.deformed(s))
    }
}

/// An element under test with the scales its checks need.
pub struct Subject<'a, I: Interpolation, M: EnergyModel<I>> {
    pub element: &'a AncfElement<I, M>,
    pub young: f64,
    pub thickness: f64,
    /// Characteristic in-plane length (the smaller nominal side).
    pub length: f64,
    pub area: f64,
    /// Per coordinate `L^{1 − order}`: positions scale with `L`, slopes are dimensionless.
    pub scales: Vec<f64>,
    /// Per nodal vector: is it a position (translates under a rigid motion)?
    pub is_position: Vec<bool>,
}

impl<'a, I: Interpolation, M: EnergyModel<I>> Subject<'a, I, M> {
    pub fn new(element: &'a AncfElement<I, M>, young: f64, thickness: f64, length: f64, area: f64) -> Self {
        let mut scales = Vec::new();
        let mut is_position = Vec::new();
        for d in I::DOFS {
            let f = d.functional;
            let order = f.dx + f.dy + f.dz;
            scales.extend([coordinate_scale(order, length); 3]);
            is_position.push(order == 0);
        }
        Self {
            element,
            young,
            thickness,
            length,
            area,
            scales,
            is_position,
        }
    }

    /// The reference perturbed by `amplitude · p_i · scale_i`.
    pub fn deformed(&self, perturbation: &[f64], amplitude: f64) -> Vec<f64> {
        self.element
            .reference_coordinates()
            .iter()
            .zip(perturbation)
            .zip(&self.scales)
            .map(|((q, p), s)| q + amplitude * p * s)
            .collect()
    }

    /// A generalized force conjugate to a coordinate of scale `s` has scale `E h L² / s`.
    pub fn force_scale(&self, i: usize) -> f64 {
        self.young * self.thickness * self.length * self.length / self.scales[i]
    }
}

/// `|W| ≤ 1e-12 E h A` and `|Q_i| ≤ 1e-9` of its force scale under a rigid motion; the
/// reference configuration has zero energy and forces.
pub fn rigid_body<I: Interpolation, M: EnergyModel<I>>(
    s: &Subject<I, M>,
    rot: &Rotation3<f64>,
    translation: &Vector3<f64>,
) -> Result<(), TestCaseError> {
    let el = s.element;
    let q = rigid_motion(el.reference_coordinates(), &s.is_position, rot, translation);
    let w = el.energy(&q).unwrap();
    let bound_w = 1e-12 * s.young * s.thickness * s.area;
    prop_assert!(w.abs() <= bound_w, "rigid motion energy {w:e} > {bound_w:e}");
    let mut f = vec![0.0; el.n_dof()];
    el.internal_force(&q, &mut f).unwrap();
    for (i, fi) in f.iter().enumerate() {
        let scale = s.force_scale(i);
        prop_assert!(
            fi.abs() <= 1e-9 * scale,
            "rigid motion force Q[{i}] = {fi:e} (scale {scale:e})"
        );
    }
    let w0 = el.energy(el.reference_coordinates()).unwrap();
    prop_assert!(
        w0.abs() <= 1e-24 * s.young * s.thickness * s.area,
        "reference energy {w0:e}"
    );
    el.internal_force(el.reference_coordinates(), &mut f).unwrap();
    for (i, fi) in f.iter().enumerate() {
        prop_assert!(
            fi.abs() <= 1e-10 * s.force_scale(i),
            "reference force Q[{i}] = {fi:e}"
        );
    }
    Ok(())
}

/// The fast path equals the oracle for `W`, `Q` (force-only and force-and-tangent paths)
/// and `K` within 1e-10 relative; both `K` are symmetric within 1e-12 relative.
///
/// `Q` is compared relative to `max(max|Q_oracle|, 1e-4 F)`, with `F` the largest
/// [`Subject::force_scale`] (the generalized force of a unit strain), and `W` relative to
/// `max(|W_oracle|, 1e-8 E h A)` (about the energy of a 1e-4 strain). Both are computed from
/// strains whose absolute round-off is ~ε, so in a nearly strain-free state of strain `e`
/// (the reference itself and states 1e-7 from it are generated cases) their relative
/// round-off is ~ε/e, and the two paths round differently with the order of the operations
/// (fused multiply–adds where the target has them: measured 1.6e-16 F at the reference of a
/// shell9 case, 2.2e-9 relative in `W` at a strain of 6e-8 of a shell4 case). Below a strain
/// of 1e-4 the test therefore bounds the difference by 1e-14 F and 1e-18 E h A, the
/// round-off of that strain's force and energy, instead of comparing noise with noise.
pub fn fast_equals_oracle<I: Interpolation, M: EnergyModel<I>>(
    s: &Subject<I, M>,
    q: &[f64],
) -> Result<(), TestCaseError>
where
    Dual2Vec<f64, I::Dofs>: Scalar,
    DefaultAllocator: Allocator<U1, I::Dofs> + Allocator<I::Dofs, I::Dofs>,
{
    let el = s.element;
    let n = el.n_dof();
    let (w_or, q_or, k_or) = oracle(el, q);
    let mut f = vec![0.0; n];
    let mut k = vec![0.0; n * n];
    let w = el.force_and_tangent(q, &mut f, &mut k).unwrap();
    let w_scale = s.young * s.thickness * s.area;
    prop_assert!(
        (w - w_or).abs() <= 1e-10 * w_or.abs().max(1e-8 * w_scale),
        "W {w:e} vs oracle {w_or:e}"
    );
    let f_floor = 1e-4 * (0..n).map(|i| s.force_scale(i)).fold(0.0, f64::max);
    let e_f = rel_max_diff(&f, &q_or, f_floor);
    prop_assert!(e_f <= 1e-10, "Q differs from the oracle by {e_f:e}");
    let e_k = rel_max_diff(&k, &k_or, 1e-300);
    prop_assert!(e_k <= 1e-10, "K differs from the oracle by {e_k:e}");
    let mut f2 = vec![0.0; n];
    let w2 = el.internal_force(q, &mut f2).unwrap();
    prop_assert!(
        rel_max_diff(&f2, &q_or, f_floor) <= 1e-10,
        "force-only path differs from the oracle by {:e}",
        rel_max_diff(&f2, &q_or, f_floor)
    );
    prop_assert!(
        (w2 - w_or).abs() <= 1e-10 * w_or.abs().max(1e-8 * w_scale),
        "force-only W {w2:e} vs oracle {w_or:e}"
    );
    let transpose = |m: &[f64]| -> Vec<f64> { (0..n * n).map(|ij| m[(ij % n) * n + ij / n]).collect() };
    prop_assert!(
        rel_max_diff(&transpose(&k), &k, 1e-300) <= 1e-12,
        "K is not symmetric"
    );
    prop_assert!(
        rel_max_diff(&transpose(&k_or), &k_or, 1e-300) <= 1e-12,
        "oracle K is not symmetric"
    );
    Ok(())
}

/// The kinematic Hessians `∂²ψ/∂g∂g` of a term at every integration point are symmetric
/// and are the derivatives they claim to be, in both orders.
///
/// The term computes only the blocks `c ≤ d` and mirrors them (`H_dc = H_cdᵀ`), so
/// comparing its output with its own transpose could not fail off the diagonal. Instead
/// the gradient `∂ψ/∂g` the term computes (without the Hessian path) is differentiated by
/// central differences, `J_cd = ∂(∂ψ/∂g_c)/∂g_d`, and the test asserts
///
/// * `J_cd = J_dcᵀ` for every pair (symmetry of the second derivative of the computed
///   density: an asymmetric density or chain rule shows here), and
/// * every block of the term's Hessian, the computed upper ones and the mirrored lower
///   ones, equals `J` (so the mirroring is valid: the lower blocks are derivatives too).
///
/// Steps `1e-5 max(|g_d|, 1e-3 max|g|)`; the central-difference error of the cubic
/// gradient (dot-product invariants in a quadratic or rational density) is about
/// `step² |∂³|`, and agreement is required to `1e-6` of the largest block.
pub fn term_hessians_symmetric<I: Interpolation, Den: Density<N>, const N: usize>(
    term: &Term<I, Den, N>,
    q: &[f64],
) -> Result<(), TestCaseError> {
    let qv = as_vectors(q);
    let nv = term.kinematics().len();
    let mut g = vec![Vector3::zeros(); nv];
    let mut grad = vec![Vector3::zeros(); nv];
    let mut gp = vec![Vector3::zeros(); nv];
    let mut gm = vec![Vector3::zeros(); nv];
    let mut h = vec![Matrix3::zeros(); nv * nv];
    // jac[c * nv + d] = ∂(∂ψ/∂g_c)/∂g_d by central differences
    let mut jac = vec![Matrix3::zeros(); nv * nv];
    for p in term.points() {
        term.kinematic_vectors(p, &qv, &mut g);
        term.density_derivatives(p, &g, &mut grad, Some(&mut h));
        let g_scale = g.iter().map(|v| v.amax()).fold(0.0, f64::max);
        let mut x = g.clone();
        for d in 0..nv {
            let step = 1e-5 * g[d].amax().max(1e-3 * g_scale);
            for j in 0..3 {
                x[d][j] = g[d][j] + step;
                term.density_derivatives(p, &x, &mut gp, None);
                x[d][j] = g[d][j] - step;
                term.density_derivatives(p, &x, &mut gm, None);
                x[d][j] = g[d][j];
                for c in 0..nv {
                    let col = (gp[c] - gm[c]) / (2.0 * step);
                    jac[c * nv + d].set_column(j, &col);
                }
            }
        }
        let scale = h.iter().chain(&jac).map(|m| m.amax()).fold(0.0, f64::max);
        for c in 0..nv {
            for d in 0..nv {
                let asym = (jac[c * nv + d] - jac[d * nv + c].transpose()).amax();
                prop_assert!(
                    asym <= 1e-6 * scale,
                    "kinematic Hessian not symmetric: |J_{c}{d} − J_{d}{c}ᵀ| = {asym:e} (scale {scale:e})"
                );
                let diff = (h[c * nv + d] - jac[c * nv + d]).amax();
                prop_assert!(
                    diff <= 1e-6 * scale,
                    "kinematic Hessian block ({c}, {d}) differs from the derivative of the gradient by \
                     {diff:e} (scale {scale:e})"
                );
            }
        }
    }
    Ok(())
}

/// `Q` and `K` agree with central finite differences of `W` and `Q` within 1e-6
/// relative (steps `1e-6` of each coordinate's scale).
pub fn finite_differences<I: Interpolation, M: EnergyModel<I>>(
    s: &Subject<I, M>,
    q: &[f64],
) -> Result<(), TestCaseError> {
    let el = s.element;
    let n = el.n_dof();
    let steps: Vec<f64> = s.scales.iter().map(|x| 1e-6 * x).collect();
    let mut f = vec![0.0; n];
    let mut k = vec![0.0; n * n];
    el.force_and_tangent(q, &mut f, &mut k).unwrap();
    let f_fd = fd_gradient(|x| el.model().energy(x), q, &steps);
    // The central differences' truncation error in coordinate i is about
    // K_ii step_i² / scale_i = 1e-12 K_ii scale_i (step_i = 1e-6 scale_i), so agreement to
    // 1e-6 relative is asked of forces above 1e-6 of the largest K_ii scale_i (the force of a
    // displacement by the coordinate's own scale; the thickness stretch of a thin shell is
    // the stiffest). Below it — at the strain-free reference Q is zero up to rounding — the
    // floor makes it an absolute check at that 1e-12 level.
    let floor = 1e-6
        * (0..n)
            .map(|i| k[i * n + i].abs() * s.scales[i])
            .fold(0.0, f64::max);
    let e_f = rel_max_diff(&f_fd, &f, floor);
    prop_assert!(e_f <= 1e-6, "Q vs FD of W: {e_f:e}");
    let k_fd = fd_jacobian(
        |x| {
            let mut g = vec![0.0; n];
            el.model().add_force(x, &mut g);
            g
        },
        q,
        &steps,
    );
    let e_k = rel_max_diff(&k_fd, &k, 1e-300);
    prop_assert!(e_k <= 1e-6, "K vs FD of Q: {e_k:e}");
    Ok(())
}
