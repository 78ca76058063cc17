//! Property tests of the thin plate elements on random rectangular, skew, distorted,
//! in-plane curved and cylindrical reference elements (proptest, 64 cases each):
//!
//! * a rigid motion gives `|W| ≤ 1e-12 E h A` and `|Q| ≤ 1e-9` of the force scale;
//! * the reference configuration is strain-free;
//! * the fast path equals the oracle for `W`, `Q`, `K` within 1e-10 relative;
//! * the kinematic Hessians and `K` are symmetric within 1e-12 relative;
//! * `Q` and `K` agree with central finite differences of `W` and `Q` within 1e-6.

use ancf_core::element::{AncfElement, Element, EnergyModel};
use ancf_core::geometry::BilinearQuad;
use ancf_core::interpolation::Interpolation;
use ancf_core::material::Elastic;
use ancf_core::nalgebra::allocator::Allocator;
use ancf_core::nalgebra::{DefaultAllocator, Matrix3, Rotation3, Unit, Vector3, U1};
use ancf_core::num_dual::Dual2Vec;
use ancf_core::oracle::oracle;
use ancf_core::quadrature::RuleKind;
use ancf_core::scalar::Scalar;
use ancf_elements::kirchhoff::CurvatureMeasure;
use ancf_elements::plate::KirchhoffModel;
use ancf_elements::{thin_plate, Thin36C0, Thin36C1, Thin48C1, ThinPlateOptions};
use ancf_tests::*;
use proptest::prelude::*;

/// A random reference element of every kind.
fn reference() -> impl Strategy<Value = Reference> {
    let rect = (0.2f64..2.0, 0.2f64..2.0).prop_map(|(length, width)| Reference::Rectangle { length, width });
    let skew = (0.3f64..2.0, 0.3f64..2.0, 50f64..130.0).prop_map(|(l, w, angle)| {
        let a = angle.to_radians();
        let e2 = Vector3::new(a.cos(), a.sin(), 0.0) * w;
        Reference::Quad(BilinearQuad {
            corners: [
                Vector3::zeros(),
                Vector3::new(l, 0.0, 0.0),
                Vector3::new(l, 0.0, 0.0) + e2,
                e2,
            ],
            half_thickness: 0.0,
        })
    });
    let distorted =
        (0.3f64..2.0, 0.3f64..2.0, prop::array::uniform8(-0.15f64..0.15)).prop_map(|(l, w, d)| {
            let base = [[0.0, 0.0], [l, 0.0], [l, w], [0.0, w]];
            let corners = std::array::from_fn(|k| {
                Vector3::new(base[k][0] + d[2 * k] * l, base[k][1] + d[2 * k + 1] * w, 0.0)
            });
            Reference::Quad(BilinearQuad {
                corners,
                half_thickness: 0.0,
            })
        });
    let sector =
        (1.0f64..3.0, 0.3f64..1.0, -1.0f64..1.0, 0.2f64..0.8).prop_map(|(r_in, width, theta0, span)| {
            Reference::Sector(AnnularSector {
                r_in,
                width,
                theta0,
                span,
            })
        });
    let cylinder = (0.3f64..1.5, 0.3f64..1.5, 1.5f64..5.0).prop_map(|(length, width, r)| {
        Reference::Cylinder(CylindricalPanel {
            length,
            width,
            radius: r * length,
        })
    });
    prop_oneof![rect, skew, distorted, sector, cylinder]
}

#[derive(Clone, Debug)]
struct Case {
    reference: Reference,
    material: Elastic,
    thickness_ratio: f64,
    options: ThinPlateOptions,
    /// Random perturbation in [-1, 1] per coordinate.
    perturbation: Vec<f64>,
    amplitude: f64,
    rotation: (Vector3<f64>, f64),
    translation: Vector3<f64>,
}

fn case(ndof: usize) -> impl Strategy<Value = Case> {
    (
        reference(),
        (1e6f64..1e11, 0.0f64..0.45),
        0.005f64..0.05,
        (
            prop_oneof![Just(2usize), Just(3), Just(4), Just(5)],
            prop_oneof![Just(2usize), Just(3), Just(5)],
        ),
        any::<bool>(),
        prop::collection::vec(-1.0f64..1.0, ndof),
        0.0f64..0.08,
        (prop::array::uniform3(-1.0f64..1.0), -3.1f64..3.1),
        prop::array::uniform3(-10.0f64..10.0),
    )
        .prop_map(
            |(reference, (e, nu), ratio, (nm, nb), unit, perturbation, amplitude, (axis, angle), t)| Case {
                reference,
                material: Elastic::new(e, nu, 1000.0).unwrap(),
                thickness_ratio: ratio,
                options: ThinPlateOptions {
                    membrane_rule: RuleKind::Gauss(nm),
                    bending_rule: RuleKind::Gauss(nb),
                    curvature: if unit {
                        CurvatureMeasure::UnitNormal
                    } else {
                        CurvatureMeasure::Thesis
                    },
                },
                perturbation,
                amplitude,
                rotation: (Vector3::from(axis) + Vector3::new(1e-3, 0.0, 0.0), angle),
                translation: Vector3::from(t),
            },
        )
}

struct Built<I: Interpolation> {
    element: AncfElement<I, KirchhoffModel<I>>,
    length: f64,
    thickness: f64,
    /// Per-coordinate scale `L^{1 − order}`.
    scales: Vec<f64>,
    is_position: Vec<bool>,
}

fn build<I: Interpolation>(c: &Case) -> Built<I> {
    let (l, w) = c.reference.size();
    let lc = l.min(w);
    let thickness = c.thickness_ratio * lc;
    let q0 = c.reference.nodal_coordinates::<I>(thickness);
    let element = thin_plate::<I>(c.material, thickness, l, w, q0, c.options).expect("valid element");
    let mut scales = Vec::new();
    let mut is_position = Vec::new();
    for d in I::DOFS {
        let order = d.functional.dx + d.functional.dy;
        for _ in 0..3 {
            scales.push(coordinate_scale(order, lc));
        }
        is_position.push(order == 0);
    }
    Built {
        element,
        length: lc,
        thickness,
        scales,
        is_position,
    }
}

fn deformed<I: Interpolation>(b: &Built<I>, c: &Case) -> Vec<f64> {
    b.element
        .reference_coordinates()
        .iter()
        .zip(&c.perturbation)
        .zip(&b.scales)
        .map(|((q, p), s)| q + c.amplitude * p * s)
        .collect()
}

fn rigid_body<I: Interpolation>(c: &Case) -> Result<(), TestCaseError> {
    let b = build::<I>(c);
    let el = &b.element;
    let rot = Rotation3::from_axis_angle(&Unit::new_normalize(c.rotation.0), c.rotation.1);
    let q = rigid_motion(el.reference_coordinates(), &b.is_position, &rot, &c.translation);
    let e = c.material.young;
    let w = el.energy(&q).unwrap();
    let bound_w = 1e-12 * e * b.thickness * c.reference.area();
    prop_assert!(w.abs() <= bound_w, "rigid motion energy {w:e} > {bound_w:e}");
    let mut f = vec![0.0; el.n_dof()];
    el.internal_force(&q, &mut f).unwrap();
    let force_scale = e * b.thickness * b.length;
    for (i, fi) in f.iter().enumerate() {
        // A generalized force conjugate to a coordinate of scale s has scale E h L² / s.
        let scale = force_scale * b.length / b.scales[i];
        prop_assert!(
            fi.abs() <= 1e-9 * scale,
            "rigid motion force Q[{i}] = {fi:e} (scale {scale:e})"
        );
    }
    // The reference configuration itself.
    let w0 = el.energy(el.reference_coordinates()).unwrap();
    prop_assert!(
        w0.abs() <= 1e-24 * e * b.thickness * c.reference.area(),
        "reference energy {w0:e}"
    );
    el.internal_force(el.reference_coordinates(), &mut f).unwrap();
    for (i, fi) in f.iter().enumerate() {
        let scale = force_scale * b.length / b.scales[i];
        prop_assert!(fi.abs() <= 1e-10 * scale, "reference force Q[{i}] = {fi:e}");
    }
    Ok(())
}

fn fast_equals_oracle<I: Interpolation>(c: &Case) -> Result<(), TestCaseError>
where
    Dual2Vec<f64, I::Dofs>: Scalar,
    DefaultAllocator: Allocator<U1, I::Dofs> + Allocator<I::Dofs, I::Dofs>,
{
    let b = build::<I>(c);
    let el = &b.element;
    let q = deformed(&b, c);
    let n = el.n_dof();
    let (w_or, q_or, k_or) = oracle(el, &q);
    let mut f = vec![0.0; n];
    let mut k = vec![0.0; n * n];
    let w = el.force_and_tangent(&q, &mut f, &mut k).unwrap();
    let w_scale = c.material.young * b.thickness * c.reference.area();
    prop_assert!(
        (w - w_or).abs() <= 1e-10 * w_or.abs().max(1e-30 * w_scale),
        "W {w:e} vs oracle {w_or:e}"
    );
    let e_f = rel_max_diff(&f, &q_or, 1e-300);
    prop_assert!(e_f <= 1e-10, "Q differs from the oracle by {e_f:e}");
    let e_k = rel_max_diff(&k, &k_or, 1e-300);
    prop_assert!(e_k <= 1e-10, "K differs from the oracle by {e_k:e}");
    // Force-only path agrees with the force of the tangent path.
    let mut f2 = vec![0.0; n];
    el.internal_force(&q, &mut f2).unwrap();
    prop_assert!(rel_max_diff(&f2, &q_or, 1e-300) <= 1e-10);
    // Symmetry: the oracle Hessian, and K (whose lower triangle FD checks independently).
    let kt: Vec<f64> = (0..n * n).map(|ij| k[(ij % n) * n + ij / n]).collect();
    prop_assert!(rel_max_diff(&kt, &k, 1e-300) <= 1e-12);
    let kot: Vec<f64> = (0..n * n).map(|ij| k_or[(ij % n) * n + ij / n]).collect();
    prop_assert!(rel_max_diff(&kot, &k_or, 1e-300) <= 1e-12);
    Ok(())
}

fn kinematic_hessian_symmetric<I: Interpolation>(c: &Case) -> Result<(), TestCaseError> {
    let b = build::<I>(c);
    let q = deformed(&b, c);
    let term = match b.element.model() {
        KirchhoffModel::Combined(t) => t,
        KirchhoffModel::Split(_, t) => t,
    };
    let qv = ancf_core::term::as_vectors(&q);
    let nv = term.kinematics().len();
    let mut g = vec![Vector3::zeros(); nv];
    let mut grad = vec![Vector3::zeros(); nv];
    let mut h = vec![Matrix3::zeros(); nv * nv];
    for p in term.points() {
        term.kinematic_vectors(p, &qv, &mut g);
        term.density_derivatives(p, &g, &mut grad, Some(&mut h));
        let scale = h.iter().map(|m| m.amax()).fold(0.0, f64::max);
        for cc in 0..nv {
            for d in 0..nv {
                let asym = (h[cc * nv + d] - h[d * nv + cc].transpose()).amax();
                prop_assert!(
                    asym <= 1e-12 * scale,
                    "kinematic Hessian asymmetry {asym:e} (scale {scale:e})"
                );
            }
        }
    }
    Ok(())
}

fn finite_differences<I: Interpolation>(c: &Case) -> Result<(), TestCaseError> {
    let b = build::<I>(c);
    let el = &b.element;
    let q = deformed(&b, c);
    let n = el.n_dof();
    let steps: Vec<f64> = b.scales.iter().map(|s| 1e-6 * s).collect();
    let mut f = vec![0.0; n];
    let mut k = vec![0.0; n * n];
    el.force_and_tangent(&q, &mut f, &mut k).unwrap();
    let f_fd = fd_gradient(|x| el.model().energy(x), &q, &steps);
    let e_f = rel_max_diff(&f_fd, &f, 1e-300);
    prop_assert!(e_f <= 1e-6, "Q vs FD of W: {e_f:e}");
    let k_fd = fd_jacobian(
        |x| {
            let mut g = vec![0.0; n];
            el.model().add_force(x, &mut g);
            g
        },
        &q,
        &steps,
    );
    let e_k = rel_max_diff(&k_fd, &k, 1e-300);
    prop_assert!(e_k <= 1e-6, "K vs FD of Q: {e_k:e}");
    Ok(())
}

macro_rules! thin_properties {
    ($modname:ident, $interp:ty) => {
        mod $modname {
            use super::*;
            proptest! {
                #![proptest_config(ProptestConfig::with_cases(64))]
                #[test]
                fn rigid_motion_is_strain_and_force_free(c in case(3 * <$interp>::N_SHAPE)) {
                    rigid_body::<$interp>(&c)?;
                }
                #[test]
                fn fast_path_equals_oracle(c in case(3 * <$interp>::N_SHAPE)) {
                    fast_equals_oracle::<$interp>(&c)?;
                }
                #[test]
                fn kinematic_hessians_are_symmetric(c in case(3 * <$interp>::N_SHAPE)) {
                    kinematic_hessian_symmetric::<$interp>(&c)?;
                }
                #[test]
                fn forces_and_tangent_match_finite_differences(c in case(3 * <$interp>::N_SHAPE)) {
                    finite_differences::<$interp>(&c)?;
                }
            }
        }
    };
}

thin_properties!(thin48_c1, Thin48C1);
thin_properties!(thin36_c1, Thin36C1);
thin_properties!(thin36_c0, Thin36C0);
