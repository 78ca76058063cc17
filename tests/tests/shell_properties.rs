//! Property tests of the shear and thickness deformable shell elements (thesis Part III,
//! eq. 16.44–18.57) on random flat rectangular, skew and distorted references and on
//! cylindrical panels, with the transverse slope `r_z` of the reference the unit normal
//! of the geometry (proptest, 64 cases each, every applicable locking remedy, each with and
//! without the assumed natural thickness strain of thesis Section 19.3):
//!
//! * a rigid motion gives `|W| ≤ 1e-12 E h A` and `|Q| ≤ 1e-9` of the force scale;
//! * the reference configuration is strain-free;
//! * the fast path equals the oracle for `W`, `Q`, `K` within 1e-10 relative;
//! * the kinematic Hessians and `K` are symmetric within 1e-12 relative;
//! * `Q` and `K` agree with central finite differences of `W` and `Q` within 1e-6.

use ancf_core::element::{Element, EnergyModel};
use ancf_core::geometry::{nodal_coordinates, BilinearQuad, Geometry};
use ancf_core::interpolation::Interpolation;
use ancf_core::material::Elastic;
use ancf_core::nalgebra::allocator::Allocator;
use ancf_core::nalgebra::{DefaultAllocator, Matrix3, Rotation3, Unit, Vector3, U1};
use ancf_core::num_dual::Dual2Vec;
use ancf_core::oracle::oracle;
use ancf_core::scalar::Scalar;
use ancf_core::term::{as_vectors, Term};
use ancf_elements::shell::{shell, Remedy, Shell, ShellOptions};
use ancf_elements::{Shell4, Shell8, Shell8Q, Shell9};
use ancf_tests::*;
use proptest::prelude::*;

/// A reference shell geometry.
#[derive(Clone, Copy, Debug)]
enum ShellReference {
    /// Corners of a flat (rectangular, skew or distorted) quadrilateral.
    Quad([Vector3<f64>; 4]),
    Cylinder(CylindricalPanel),
}

impl ShellReference {
    fn size(&self) -> (f64, f64) {
        match self {
            ShellReference::Quad(c) => (
                0.5 * ((c[1] - c[0]).norm() + (c[2] - c[3]).norm()),
                0.5 * ((c[3] - c[0]).norm() + (c[2] - c[1]).norm()),
            ),
            ShellReference::Cylinder(c) => (c.length, c.width),
        }
    }

    fn area(&self) -> f64 {
        let (l, w) = self.size();
        l * w
    }

    fn nodal_coordinates<I: Interpolation>(&self, thickness: f64) -> Vec<f64> {
        let (l, w) = self.size();
        let half = [0.5 * l, 0.5 * w, 0.5 * thickness];
        match *self {
            ShellReference::Quad(corners) => nodal_coordinates::<I, _>(
                &BilinearQuad {
                    corners,
                    half_thickness: 0.5 * thickness,
                },
                half,
            ),
            ShellReference::Cylinder(panel) => nodal_coordinates::<I, _>(
                &CylindricalShell {
                    panel,
                    half_thickness: 0.5 * thickness,
                },
                half,
            ),
        }
    }
}

fn reference() -> impl Strategy<Value = ShellReference> {
    let rect = (0.2f64..2.0, 0.2f64..2.0).prop_map(|(l, w)| {
        ShellReference::Quad([
            Vector3::zeros(),
            Vector3::new(l, 0.0, 0.0),
            Vector3::new(l, w, 0.0),
            Vector3::new(0.0, w, 0.0),
        ])
    });
    let skew = (0.3f64..2.0, 0.3f64..2.0, 50f64..130.0).prop_map(|(l, w, angle)| {
        let a = angle.to_radians();
        let e2 = Vector3::new(a.cos(), a.sin(), 0.0) * w;
        ShellReference::Quad([
            Vector3::zeros(),
            Vector3::new(l, 0.0, 0.0),
            Vector3::new(l, 0.0, 0.0) + e2,
            e2,
        ])
    });
    let distorted =
        (0.3f64..2.0, 0.3f64..2.0, prop::array::uniform8(-0.15f64..0.15)).prop_map(|(l, w, d)| {
            let base = [[0.0, 0.0], [l, 0.0], [l, w], [0.0, w]];
            ShellReference::Quad(std::array::from_fn(|k| {
                Vector3::new(base[k][0] + d[2 * k] * l, base[k][1] + d[2 * k + 1] * w, 0.0)
            }))
        });
    let cylinder = (0.3f64..1.5, 0.3f64..1.5, 1.5f64..5.0).prop_map(|(length, width, r)| {
        ShellReference::Cylinder(CylindricalPanel {
            length,
            width,
            radius: r * length,
        })
    });
    prop_oneof![rect, skew, distorted, cylinder]
}

#[derive(Clone, Debug)]
struct Case {
    reference: ShellReference,
    material: Elastic,
    thickness_ratio: f64,
    remedy: Remedy,
    /// The assumed natural thickness strain of thesis Section 19.3.
    thickness_ans: bool,
    /// Random perturbation in [-1, 1] per coordinate.
    perturbation: Vec<f64>,
    amplitude: f64,
    rotation: (Vector3<f64>, f64),
    translation: Vector3<f64>,
}

fn case(ndof: usize, remedies: &'static [Remedy]) -> impl Strategy<Value = Case> {
    (
        reference(),
        (1e6f64..1e11, 0.0f64..0.45),
        0.005f64..0.2,
        (prop::sample::select(remedies), any::<bool>()),
        prop::collection::vec(-1.0f64..1.0, ndof),
        0.0f64..0.08,
        (prop::array::uniform3(-1.0f64..1.0), -3.1f64..3.1),
        prop::array::uniform3(-10.0f64..10.0),
    )
        .prop_map(
            |(
                reference,
                (e, nu),
                ratio,
                (remedy, thickness_ans),
                perturbation,
                amplitude,
                (axis, angle),
                t,
            )| Case {
                reference,
                material: Elastic::new(e, nu, 1000.0).unwrap(),
                thickness_ratio: ratio,
                remedy,
                thickness_ans,
                perturbation,
                amplitude,
                rotation: (Vector3::from(axis) + Vector3::new(1e-3, 0.0, 0.0), angle),
                translation: Vector3::from(t),
            },
        )
}

const RI: &[Remedy] = &[Remedy::Unmodified, Remedy::RiMembrane, Remedy::RiMembraneShear];
const RI_ANS: &[Remedy] = &[
    Remedy::Unmodified,
    Remedy::RiMembrane,
    Remedy::RiMembraneShear,
    Remedy::AnsShear,
];

struct Built<I: Interpolation> {
    element: Shell<I>,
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
    let mut scales = Vec::new();
    let mut is_position = Vec::new();
    for d in I::DOFS {
        let f = d.functional;
        let order = f.dx + f.dy + f.dz;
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
    let mut f2 = vec![0.0; n];
    el.internal_force(&q, &mut f2).unwrap();
    prop_assert!(rel_max_diff(&f2, &q_or, 1e-300) <= 1e-10);
    let kt: Vec<f64> = (0..n * n).map(|ij| k[(ij % n) * n + ij / n]).collect();
    prop_assert!(rel_max_diff(&kt, &k, 1e-300) <= 1e-12);
    let kot: Vec<f64> = (0..n * n).map(|ij| k_or[(ij % n) * n + ij / n]).collect();
    prop_assert!(rel_max_diff(&kot, &k_or, 1e-300) <= 1e-12);
    Ok(())
}

fn term_hessians_symmetric<I: Interpolation, Den, const N: usize>(
    term: &Term<I, Den, N>,
    q: &[f64],
) -> Result<(), TestCaseError>
where
    Den: ancf_core::density::Density<N>,
{
    let qv = as_vectors(q);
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

fn kinematic_hessian_symmetric<I: Interpolation>(c: &Case) -> Result<(), TestCaseError> {
    let b = build::<I>(c);
    let q = deformed(&b, c);
    for term in b.element.model().midplane_terms() {
        term_hessians_symmetric(term, &q)?;
    }
    if let Some(term) = b.element.model().ans_term() {
        term_hessians_symmetric(term, &q)?;
    }
    if let Some(term) = b.element.model().ans_thickness_term() {
        term_hessians_symmetric(term, &q)?;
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

macro_rules! shell_properties {
    ($modname:ident, $interp:ty, $remedies:expr) => {
        mod $modname {
            use super::*;
            proptest! {
                #![proptest_config(ProptestConfig::with_cases(64))]
                #[test]
                fn rigid_motion_is_strain_and_force_free(c in case(3 * <$interp>::N_SHAPE, $remedies)) {
                    rigid_body::<$interp>(&c)?;
                }
                #[test]
                fn fast_path_equals_oracle(c in case(3 * <$interp>::N_SHAPE, $remedies)) {
                    fast_equals_oracle::<$interp>(&c)?;
                }
                #[test]
                fn kinematic_hessians_are_symmetric(c in case(3 * <$interp>::N_SHAPE, $remedies)) {
                    kinematic_hessian_symmetric::<$interp>(&c)?;
                }
                #[test]
                fn forces_and_tangent_match_finite_differences(c in case(3 * <$interp>::N_SHAPE, $remedies)) {
                    finite_differences::<$interp>(&c)?;
                }
            }
        }
    };
}

shell_properties!(shell4, Shell4, RI);
shell_properties!(shell8, Shell8, RI_ANS);
shell_properties!(shell9, Shell9, RI);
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
