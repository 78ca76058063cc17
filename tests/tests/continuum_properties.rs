//! Property tests of the continuum-mechanics shell energy (Saint Venant–Kirchhoff and the
//! decoupled law, ANS for transverse shear and thickness, EAS condensed on the element) on
//! random flat rectangular, skew and distorted references and cylindrical panels:
//!
//! * a rigid motion gives `|W| ≤ 1e-12 E h A` and `|Q| ≤ 1e-9` of the force scale, and the
//!   reference is strain-free;
//! * the fast path equals the oracle for `W`, `Q`, `K` within 1e-10 relative — for EAS
//!   variants the *condensed* `W̃, Q̃, K̃` against the oracle of the condensed energy (one
//!   Newton step for `α` in nested dual arithmetic, see `ancf_core::eas`);
//! * `Q` and `K` agree with central finite differences of `W` and `Q` within 1e-6.
//!
//! The variants are the peer-equivalent ones (3423-like: 4-node ANS + 5-parameter EAS;
//! 3443-like: fully parameterized 4×4×2; 3833-like: 8-node `r, r_z, r_zz` 3×3×2) and the
//! remedies offered for the 4-, 8- and 9-node elements.

use ancf_core::element::{AncfElement, EnergyModel};
use ancf_core::interpolation::Interpolation;
use ancf_core::material::Elastic;
use ancf_core::nalgebra::allocator::Allocator;
use ancf_core::nalgebra::{DefaultAllocator, Rotation3, Unit, Vector3, U1};
use ancf_core::num_dual::Dual2Vec;
use ancf_core::scalar::Scalar;
use ancf_elements::continuum::{continuum_eas, continuum_plain, ContinuumLaw, ContinuumOptions, EasSpace};
use ancf_elements::{Shell4, Shell8, Shell8Q, Shell9, ShellFp48};
use ancf_tests::properties::{self, Subject};
use ancf_tests::*;
use proptest::prelude::*;

#[derive(Clone, Debug)]
struct Case {
    reference: ShellReference,
    material: Elastic,
    thickness_ratio: f64,
    law: ContinuumLaw,
    perturbation: Vec<f64>,
    amplitude: f64,
    rotation: (Vector3<f64>, f64),
    translation: Vector3<f64>,
}

fn case(ndof: usize, flat_only: bool) -> impl Strategy<Value = Case> {
    (
        shell_reference(),
        (1e6f64..1e11, 0.0f64..0.45),
        0.005f64..0.2,
        any::<bool>(),
        prop::collection::vec(-1.0f64..1.0, ndof),
        0.0f64..0.08,
        (prop::array::uniform3(-1.0f64..1.0), -3.1f64..3.1),
        prop::array::uniform3(-10.0f64..10.0),
    )
        .prop_filter("flat references only", move |t| {
            !flat_only || matches!(t.0, ShellReference::Quad(_))
        })
        .prop_map(
            |(reference, (e, nu), ratio, decoupled, perturbation, amplitude, (axis, angle), t)| Case {
                reference,
                material: Elastic::new(e, nu, 1000.0).unwrap(),
                thickness_ratio: ratio,
                law: if decoupled {
                    ContinuumLaw::Decoupled
                } else {
                    ContinuumLaw::Svk
                },
                perturbation,
                amplitude,
                rotation: (Vector3::from(axis) + Vector3::new(1e-3, 0.0, 0.0), angle),
                translation: Vector3::from(t),
            },
        )
}

/// Run the shared checks on an element built by `make` for the case.
fn check<I: Interpolation, M: EnergyModel<I>>(
    c: &Case,
    make: impl Fn(Elastic, f64, f64, f64, Vec<f64>, ContinuumLaw) -> Result<AncfElement<I, M>, String>,
) -> Result<(), TestCaseError>
where
    Dual2Vec<f64, I::Dofs>: Scalar,
    DefaultAllocator: Allocator<U1, I::Dofs> + Allocator<I::Dofs, I::Dofs>,
{
    let (l, w) = c.reference.size();
    let lc = l.min(w);
    let thickness = c.thickness_ratio * lc;
    let q0 = c.reference.nodal_coordinates::<I>(thickness);
    let element = make(c.material, thickness, l, w, q0, c.law).expect("valid element");
    let s = Subject::new(&element, c.material.young, thickness, lc, c.reference.area());
    let rot = Rotation3::from_axis_angle(&Unit::new_normalize(c.rotation.0), c.rotation.1);
    properties::rigid_body(&s, &rot, &c.translation)?;
    let q = s.deformed(&c.perturbation, c.amplitude);
    properties::fast_equals_oracle(&s, &q)?;
    properties::finite_differences(&s, &q)?;
    Ok(())
}

macro_rules! continuum_properties {
    ($name:ident, $interp:ty, $cases:expr, $flat:expr, |$m:ident, $h:ident, $l:ident, $w:ident, $q0:ident, $law:ident| $make:expr) => {
        proptest! {
            #![proptest_config(ProptestConfig::with_cases($cases))]
            #[test]
            fn $name(c in case(3 * <$interp>::N_SHAPE, $flat)) {
                check::<$interp, _>(&c, |$m, $h, $l, $w, $q0, $law| $make)?;
            }
        }
    };
}

// 4-node r, r_z
continuum_properties!(shell4_plain, Shell4, 32, false, |m, h, l, w, q0, law| {
    continuum_plain::<Shell4>(
        m,
        h,
        l,
        w,
        q0,
        ContinuumOptions::new(law, false, false, EasSpace::NONE),
    )
});
continuum_properties!(shell4_ans, Shell4, 32, false, |m, h, l, w, q0, law| {
    continuum_plain::<Shell4>(
        m,
        h,
        l,
        w,
        q0,
        ContinuumOptions::new(law, true, true, EasSpace::NONE),
    )
});
// 3423-like: ANS shear + corner thickness ANS + 5-parameter EAS
continuum_properties!(
    shell4_ans_eas5_3423_like,
    Shell4,
    32,
    false,
    |m, h, l, w, q0, law| {
        continuum_eas::<Shell4, 5>(
            m,
            h,
            l,
            w,
            q0,
            ContinuumOptions::new(law, true, true, EasSpace::YAMASHITA5),
        )
    }
);
continuum_properties!(shell4_eas1, Shell4, 16, false, |m, h, l, w, q0, law| {
    continuum_eas::<Shell4, 1>(
        m,
        h,
        l,
        w,
        q0,
        ContinuumOptions::new(law, false, false, EasSpace::THICKNESS_LINEAR),
    )
});
// 8-node r, r_z
continuum_properties!(shell8_plain, Shell8, 16, false, |m, h, l, w, q0, law| {
    continuum_plain::<Shell8>(
        m,
        h,
        l,
        w,
        q0,
        ContinuumOptions::new(law, false, false, EasSpace::NONE),
    )
});
continuum_properties!(shell8_ans_eas9, Shell8, 12, false, |m, h, l, w, q0, law| {
    continuum_eas::<Shell8, 9>(
        m,
        h,
        l,
        w,
        q0,
        ContinuumOptions::new(law, true, true, EasSpace::SOLID_SHELL9),
    )
});
// 9-node r, r_z with MITC9 shear
continuum_properties!(shell9_ans_eas9, Shell9, 12, false, |m, h, l, w, q0, law| {
    continuum_eas::<Shell9, 9>(
        m,
        h,
        l,
        w,
        q0,
        ContinuumOptions::new(law, true, true, EasSpace::SOLID_SHELL9),
    )
});
// 3833-like: 8-node r, r_z, r_zz, 3×3×2
continuum_properties!(shell8q_3833_like, Shell8Q, 12, false, |m, h, l, w, q0, law| {
    continuum_plain::<Shell8Q>(
        m,
        h,
        l,
        w,
        q0,
        ContinuumOptions::new(law, false, false, EasSpace::NONE),
    )
});
// 3443-like: fully parameterized, 4×4×2 (a single element: its in-plane slopes are its own)
continuum_properties!(fp48_3443_like, ShellFp48, 16, false, |m, h, l, w, q0, law| {
    continuum_plain::<ShellFp48>(
        m,
        h,
        l,
        w,
        q0,
        ContinuumOptions::new(law, false, false, EasSpace::NONE),
    )
});
continuum_properties!(fp48_eas1, ShellFp48, 12, true, |m, h, l, w, q0, law| {
    continuum_eas::<ShellFp48, 1>(
        m,
        h,
        l,
        w,
        q0,
        ContinuumOptions::new(law, false, false, EasSpace::THICKNESS_LINEAR),
    )
});

/// The three tangent accumulations (Kronecker blocks, invariant gradients, one GEMM per
/// component) give the same forces and tangent, whichever the term would choose.
fn accumulations_agree<I: Interpolation>(c: &Case, o: ContinuumOptions) -> Result<(), TestCaseError> {
    use ancf_core::term::{Accumulation, Term};
    use ancf_elements::continuum::{continuum_rule, Continuum};
    let (l, w) = c.reference.size();
    let thickness = c.thickness_ratio * l.min(w);
    let q0 = c.reference.nodal_coordinates::<I>(thickness);
    let half = [0.5 * l, 0.5 * w, 0.5 * thickness];
    let o = ContinuumOptions { law: c.law, ..o };
    let make = |a| {
        let den = Continuum::new::<I>(c.material, &o, half, &q0).unwrap();
        Term::<I, Continuum, 6>::new(den, continuum_rule::<I>(&o).unwrap(), half, &q0)
            .unwrap()
            .with_accumulation(a)
            .unwrap()
    };
    let (kron, dense, gemm) = (
        make(Accumulation::Kronecker),
        make(Accumulation::Dense),
        make(Accumulation::Gemm),
    );
    let q: Vec<f64> = q0
        .iter()
        .zip(&c.perturbation)
        .map(|(x, p)| x + c.amplitude * p * l.min(w))
        .collect();
    let n = q.len();
    let (mut f1, mut k1, mut f2, mut k2) = (vec![0.0; n], vec![0.0; n * n], vec![0.0; n], vec![0.0; n * n]);
    kron.add_force_tangent_upper(&q, &mut f1, &mut k1);
    ancf_core::term::mirror_upper_blocks(&mut k1, n / 3);
    for other in [&dense, &gemm] {
        f2.iter_mut().for_each(|x| *x = 0.0);
        k2.iter_mut().for_each(|x| *x = 0.0);
        other.add_force_tangent_upper(&q, &mut f2, &mut k2);
        ancf_core::term::mirror_upper_blocks(&mut k2, n / 3);
        // Q is small where the perturbation is small, but every path computes it from a
        // Green–Lagrange strain ½(FᵀF − I) formed at the full deformation gradient, so
        // its round-off is absolute: about ε·|K|·|q| (the force of a strain of one ulp),
        // whichever the accumulation order. Near the reference (amplitudes ~1e-5) that is
        // 1e-11 of |Q|, so the force comparison is floored at 64 ε |K|_max |q|_max;
        // far from it the 1e-12 relative bound governs.
        let k_max = k1.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let q_max = q.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let f_max = f1.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let f_diff = f1.iter().zip(&f2).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        let f_bound = (1e-12 * f_max).max(64.0 * f64::EPSILON * k_max * q_max);
        let ek = rel_max_diff(&k1, &k2, 1e-300);
        prop_assert!(
            f_diff <= f_bound && ek <= 1e-12,
            "{:?}: Q differ by {f_diff:e} (bound {f_bound:e}, |Q| {f_max:e}), K by {ek:e} relative",
            other.accumulation(),
        );
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(16))]
    #[test]
    fn kronecker_and_dense_accumulations_agree(c in case(3 * Shell8::N_SHAPE, false)) {
        accumulations_agree::<Shell8>(&c, ContinuumOptions::new(c.law, true, true, EasSpace::NONE))?;
        accumulations_agree::<Shell8>(&c, ContinuumOptions::new(c.law, false, false, EasSpace::NONE))?;
    }
    #[test]
    fn kronecker_and_dense_accumulations_agree_bilinear(c in case(3 * Shell4::N_SHAPE, false)) {
        accumulations_agree::<Shell4>(&c, ContinuumOptions::new(c.law, true, true, EasSpace::NONE))?;
    }
}

/// A random admissible orthotropic material (moduli up to `e_max`).
fn orthotropic() -> impl Strategy<Value = ancf_core::laminate::Orthotropic> {
    (
        (1e6f64..1e11, 0.05f64..1.0, 0.05f64..1.0),
        prop::array::uniform3(-0.1f64..0.45),
        prop::array::uniform3(0.02f64..0.5),
    )
        .prop_map(|((e1, r2, r3), nu, g)| ancf_core::laminate::Orthotropic {
            young: [e1, r2 * e1, r3 * e1],
            poisson: nu,
            shear: g.map(|x| x * e1),
        })
        .prop_filter("admissible", |m| m.validate().is_ok())
}

/// A random layered section of 1 to 4 layers (thickness fractions, angles in ±π).
fn section() -> impl Strategy<Value = ancf_core::laminate::Section> {
    prop::collection::vec((0.1f64..1.0, -3.2f64..3.2, orthotropic()), 1..5).prop_map(|layers| {
        ancf_core::laminate::Section::new(
            layers
                .into_iter()
                .map(|(thickness, angle, material)| ancf_core::laminate::Layer {
                    thickness,
                    angle,
                    material,
                })
                .collect(),
        )
        .expect("valid section")
    })
}

/// Layered orthotropic sections: the same checks (rigid motion, fast path = oracle, finite
/// differences) with the layer-by-layer rule and the rotated layer stiffnesses; the force
/// scale is the largest modulus of the section.
macro_rules! layered_properties {
    ($name:ident, $interp:ty, $cases:expr, $options:expr, $make:ident $(, $a:literal)?) => {
        proptest! {
            #![proptest_config(ProptestConfig::with_cases($cases))]
            #[test]
            fn $name(c in case(3 * <$interp>::N_SHAPE, false), s in section()) {
                let e_max = s.layers.iter().flat_map(|l| l.material.young).fold(0.0f64, f64::max);
                let c = Case { material: Elastic::new(e_max, 0.0, 0.0).unwrap(), ..c };
                check::<$interp, _>(&c, |_, h, l, w, q0, law| {
                    $make::<$interp $(, $a)?>(&s, h, l, w, q0, ContinuumOptions { law, ..$options })
                })?;
            }
        }
    };
}

layered_properties!(
    layered_shell4_ans_eas5,
    Shell4,
    24,
    ContinuumOptions::new(ContinuumLaw::Svk, true, true, EasSpace::YAMASHITA5),
    continuum_eas,
    5
);
layered_properties!(
    layered_shell9_ans_eas9,
    Shell9,
    8,
    ContinuumOptions::new(ContinuumLaw::Svk, true, true, EasSpace::SOLID_SHELL9),
    continuum_eas,
    9
);
layered_properties!(
    layered_shell8q_3833_like,
    Shell8Q,
    8,
    ContinuumOptions::new(ContinuumLaw::Svk, false, false, EasSpace::NONE),
    continuum_plain
);
layered_properties!(
    layered_fp48_3443_like,
    ShellFp48,
    12,
    ContinuumOptions::new(ContinuumLaw::Svk, false, false, EasSpace::NONE),
    continuum_plain
);
