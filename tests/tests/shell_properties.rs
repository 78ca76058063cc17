//! Property tests of the shear and thickness deformable shell elements (thesis Part III,
//! eq. 16.44–18.57) on random flat rectangular, skew and distorted references and on
//! cylindrical panels, with the transverse slope `r_z` of the reference the unit normal
//! of the geometry (proptest, 64 cases each, every applicable locking remedy, each with and
//! without the assumed natural thickness strain of thesis Section 19.3):
//!
//! * a rigid motion gives `|W| ≤ 1e-12 E h A` and `|Q| ≤ 1e-9` of the force scale;
//! * the reference configuration is strain-free;
//! * the fast path equals the oracle for `W`, `Q`, `K` within 1e-10 relative;
//! * the kinematic Hessians are symmetric and equal the derivatives of the gradient in both
//!   orders (central differences, 1e-6), `K` is symmetric within 1e-12 relative;
//! * `Q` and `K` agree with central finite differences of `W` and `Q` within 1e-6.

use ancf_core::element::AncfElement;
use ancf_core::geometry::{nodal_coordinates, Geometry};
use ancf_core::interpolation::Interpolation;
use ancf_core::material::Elastic;
use ancf_core::nalgebra::Vector3;
use ancf_elements::shell::{shell, Remedy, ShellModel, ShellOptions};
use ancf_elements::{Shell4, Shell8, Shell8Q, Shell9};
use ancf_tests::properties::{self, Subject};
use ancf_tests::*;
use proptest::prelude::*;

#[derive(Clone, Debug)]
struct Case {
    reference: ShellReference,
    material: Elastic,
    thickness_ratio: f64,
    remedy: Remedy,
    /// The assumed natural thickness strain of thesis Section 19.3.
    thickness_ans: bool,
    motion: properties::Motion,
}

fn case(ndof: usize, remedies: &'static [Remedy]) -> impl Strategy<Value = Case> {
    (
        shell_reference(),
        (1e6f64..1e11, 0.0f64..0.45),
        0.005f64..0.2,
        (prop::sample::select(remedies), any::<bool>()),
        properties::motion(ndof),
    )
        .prop_map(
            |(reference, (e, nu), ratio, (remedy, thickness_ans), motion)| Case {
                reference,
                material: Elastic::new(e, nu, 1000.0).unwrap(),
                thickness_ratio: ratio,
                remedy,
                thickness_ans,
                motion,
            },
        )
}

const RI: &[Remedy] = &[Remedy::Unmodified, Remedy::RiMembrane, Remedy::RiMembraneShear];
const RI_ANS: &[Remedy] = &[
    Remedy::Unmodified,
    Remedy::RiMembrane,
    Remedy::RiMembraneShear,
    Remedy::AnsShear,
    Remedy::AnsShearFull,
];

/// Build the element of a case; returns it with its thickness and characteristic length.
fn build<I: Interpolation>(c: &Case) -> (AncfElement<I, ShellModel<I>>, f64, f64) {
    let (l, w) = c.reference.size();
    let lc = l.min(w);
    let thickness = c.thickness_ratio * lc;
    let q0 = c.reference.nodal_coordinates::<I>(thickness);
    // The reference transverse slopes are unit normals of the geometry.
    for d in I::DOFS.iter().enumerate().filter(|(_, d)| d.functional.dz == 1) {
        let k = d.0;
        let n = Vector3::new(q0[3 * k], q0[3 * k + 1], q0[3 * k + 2]).norm();
        assert!((n - 1.0).abs() < 1e-12, "reference r_z of length {n}");
    }
    let options = ShellOptions {
        remedy: c.remedy,
        thickness_ans: c.thickness_ans,
    };
    let element = shell::<I>(c.material, thickness, l, w, q0, options).expect("valid element");
    (element, thickness, lc)
}

/// Run a shared property check on the element of a case.
fn with_subject<I: Interpolation>(
    c: &Case,
    check: impl FnOnce(&Subject<I, ShellModel<I>>) -> Result<(), TestCaseError>,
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
        let model = s.element.model();
        for term in model.midplane_terms() {
            properties::term_hessians_symmetric(term, &q)?;
        }
        if let Some(term) = model.ans_term() {
            properties::term_hessians_symmetric(term, &q)?;
        }
        if let Some(term) = model.ans_thickness_term() {
            properties::term_hessians_symmetric(term, &q)?;
        }
        Ok(())
    })
}

macro_rules! shell_properties {
    ($modname:ident, $interp:ty, $remedies:expr) => {
        mod $modname {
            use super::*;
            proptest! {
                #![proptest_config(ProptestConfig::with_cases(64))]
                #[test]
                fn rigid_motion_is_strain_and_force_free(c in case(3 * <$interp>::N_SHAPE, $remedies)) {
                    with_subject::<$interp>(&c, |s| c.motion.rigid_body(s))?;
                }
                #[test]
                fn fast_path_equals_oracle(c in case(3 * <$interp>::N_SHAPE, $remedies)) {
                    with_subject::<$interp>(&c, |s| c.motion.fast_equals_oracle(s))?;
                }
                #[test]
                fn kinematic_hessians_are_symmetric(c in case(3 * <$interp>::N_SHAPE, $remedies)) {
                    kinematic_hessian_symmetric::<$interp>(&c)?;
                }
                #[test]
                fn forces_and_tangent_match_finite_differences(c in case(3 * <$interp>::N_SHAPE, $remedies)) {
                    with_subject::<$interp>(&c, |s| c.motion.finite_differences(s))?;
                }
            }
        }
    };
}

shell_properties!(shell4, Shell4, RI);
shell_properties!(shell8, Shell8, RI_ANS);
shell_properties!(shell9, Shell9, RI_ANS);
shell_properties!(shell8q, Shell8Q, RI);

/// The cylindrical fixture really has the unit normal as `∂r/∂z`.
#[test]
fn cylindrical_shell_slope_is_the_unit_normal() {
    let g = CylindricalShell {
        panel: CylindricalPanel {
            length: 1.0,
            width: 0.5,
            radius: 2.0,
        },
        half_thickness: 0.05,
    };
    let q0 = nodal_coordinates::<Shell8, _>(&g, [0.5, 0.25, 0.05]);
    for (k, d) in Shell8::DOFS.iter().enumerate() {
        if d.functional.dz == 1 {
            let node = Shell8::NODES[d.node];
            let phi = node[0] * 0.25;
            let n = Vector3::new(-phi.sin(), 0.0, phi.cos());
            let rz = Vector3::new(q0[3 * k], q0[3 * k + 1], q0[3 * k + 2]);
            assert!((rz - n).norm() < 1e-14);
            let p = g.point([node[0], node[1], 0.0]);
            assert!((Vector3::new(q0[3 * k - 3], q0[3 * k - 2], q0[3 * k - 1]) - p).norm() < 1e-14);
        }
    }
}
