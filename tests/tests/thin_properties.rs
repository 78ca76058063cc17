//! Property tests of the thin plate elements on random rectangular, skew, distorted,
//! in-plane curved and cylindrical reference elements (proptest, 64 cases each):
//!
//! * a rigid motion gives `|W| ≤ 1e-12 E h A` and `|Q| ≤ 1e-9` of the force scale;
//! * the reference configuration is strain-free;
//! * the fast path equals the oracle for `W`, `Q`, `K` within 1e-10 relative;
//! * the kinematic Hessians are symmetric and equal the derivatives of the gradient in both
//!   orders (central differences, 1e-6), `K` is symmetric within 1e-12 relative;
//! * membrane and bending rules: Gauss 2–5 and Gauss–Lobatto 2–5 (bending 3–5);
//! * `Q` and `K` agree with central finite differences of `W` and `Q` within 1e-6.

use ancf_core::element::AncfElement;
use ancf_core::geometry::BilinearQuad;
use ancf_core::interpolation::Interpolation;
use ancf_core::material::Elastic;
use ancf_core::nalgebra::Vector3;
use ancf_core::quadrature::RuleKind;
use ancf_elements::kirchhoff::CurvatureMeasure;
use ancf_elements::plate::KirchhoffModel;
use ancf_elements::{thin_plate, Thin36C0, Thin36C1, Thin48C1, ThinPlateOptions};
use ancf_tests::properties::{self, Subject};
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
    motion: properties::Motion,
}

fn case(ndof: usize) -> impl Strategy<Value = Case> {
    (
        reference(),
        (1e6f64..1e11, 0.0f64..0.45),
        0.005f64..0.05,
        // Gauss and Gauss–Lobatto rules (the Lobatto points lie on the element boundary,
        // where the shape functions' derivatives are largest).
        (
            prop_oneof![
                (2usize..=5).prop_map(RuleKind::Gauss),
                (2usize..=5).prop_map(RuleKind::Lobatto)
            ],
            prop_oneof![
                prop_oneof![Just(2usize), Just(3), Just(5)].prop_map(RuleKind::Gauss),
                (3usize..=5).prop_map(RuleKind::Lobatto)
            ],
        ),
        any::<bool>(),
        properties::motion(ndof),
    )
        .prop_map(|(reference, (e, nu), ratio, (nm, nb), unit, motion)| Case {
            reference,
            material: Elastic::new(e, nu, 1000.0).unwrap(),
            thickness_ratio: ratio,
            options: ThinPlateOptions {
                membrane_rule: nm,
                bending_rule: nb,
                curvature: if unit {
                    CurvatureMeasure::UnitNormal
                } else {
                    CurvatureMeasure::Thesis
                },
                ..ThinPlateOptions::default()
            },
            motion,
        })
}

/// Build the element of a case; returns it with its thickness and characteristic length.
fn build<I: Interpolation>(c: &Case) -> (AncfElement<I, KirchhoffModel<I>>, f64, f64) {
    let (l, w) = c.reference.size();
    let lc = l.min(w);
    let thickness = c.thickness_ratio * lc;
    let q0 = c.reference.nodal_coordinates::<I>(thickness);
    let element = thin_plate::<I>(c.material, thickness, l, w, q0, c.options).expect("valid element");
    (element, thickness, lc)
}

/// Run a shared property check on the element of a case.
fn with_subject<I: Interpolation>(
    c: &Case,
    check: impl FnOnce(&Subject<I, KirchhoffModel<I>>) -> Result<(), TestCaseError>,
) -> Result<(), TestCaseError> {
    let (element, thickness, lc) = build::<I>(c);
    check(&Subject::new(
        &element,
        c.material.young,
        thickness,
        lc,
        c.reference.area(),
    ))
}

fn kinematic_hessian_symmetric<I: Interpolation>(c: &Case) -> Result<(), TestCaseError> {
    with_subject::<I>(c, |s| {
        let q = c.motion.deformed(s);
        match s.element.model() {
            KirchhoffModel::Combined(t) => properties::term_hessians_symmetric(t, &q),
            KirchhoffModel::Split(m, b) => {
                properties::term_hessians_symmetric(m, &q)?;
                properties::term_hessians_symmetric(b, &q)
            }
        }
    })
}

macro_rules! thin_properties {
    ($modname:ident, $interp:ty) => {
        mod $modname {
            use super::*;
            proptest! {
                #![proptest_config(ProptestConfig::with_cases(64))]
                #[test]
                fn rigid_motion_is_strain_and_force_free(c in case(3 * <$interp>::N_SHAPE)) {
                    with_subject::<$interp>(&c, |s| c.motion.rigid_body(s))?;
                }
                #[test]
                fn fast_path_equals_oracle(c in case(3 * <$interp>::N_SHAPE)) {
                    with_subject::<$interp>(&c, |s| c.motion.fast_equals_oracle(s))?;
                }
                #[test]
                fn kinematic_hessians_are_symmetric(c in case(3 * <$interp>::N_SHAPE)) {
                    kinematic_hessian_symmetric::<$interp>(&c)?;
                }
                #[test]
                fn forces_and_tangent_match_finite_differences(c in case(3 * <$interp>::N_SHAPE)) {
                    with_subject::<$interp>(&c, |s| c.motion.finite_differences(s))?;
                }
            }
        }
    };
}

thin_properties!(thin48_c1, Thin48C1);
thin_properties!(thin36_c1, Thin36C1);
thin_properties!(thin36_c0, Thin36C0);
