//! The property harness over the variant registry: every registered variant, with every
//! option set of its family that applies to it, is held to the invariants through
//! `dyn Element` alone, so a newly registered variant is tested with no extra code:
//!
//! * the reference configuration is strain-free: `|W(q₀)| ≤ 1e-12 E h A`,
//!   `|Q(q₀)| ≤ 1e-9 E h L`;
//! * a rigid motion gives the same: zero energy and zero force;
//! * the fast path equals the oracle (second-order AD over all coordinates,
//!   [`oracle_dense`]) for `W`, `Q` and `K` within 1e-10 relative;
//! * `K` is symmetric within 1e-12 relative;
//! * `Q` and `K` agree with central differences of `W` and `Q` within 1e-6 relative;
//! * the energy–momentum discrete gradient `Q̄(q₀, q₁)` changes the energy by exactly
//!   `W(q₁) − W(q₀)`, exerts no net force or torque, equals `Q` at coinciding states and
//!   vanishes over a rigid step, and its tangent agrees with central differences
//!   ([`check_discrete_gradient`]; the EAS variants refuse it by name).
//!
//! References are random distorted quadrilaterals in random orientations; deformations are
//! random perturbations of up to 5 % of each coordinate's scale.

use ancf_core::element::Element;
use ancf_core::geometry::BilinearQuad;
use ancf_core::material::Elastic;
use ancf_core::nalgebra::{Rotation3, Unit, Vector3};
use ancf_core::oracle::oracle_dense;
use ancf_elements::registry::{ReferenceElement, Registry, Variant};
use proptest::prelude::*;
use proptest::strategy::ValueTree;
use serde_json::json;

/// The option sets tried on every variant of a family; those its family rejects for a
/// variant (e.g. MITC8 on a 4-node element) are skipped.
fn option_sets(family: &str) -> Vec<serde_json::Value> {
    match family {
        "thin-plate" => vec![
            json!({}),
            json!({"membrane_rule": {"gauss": 2}, "bending_rule": {"gauss": 3}}),
            json!({"membrane_rule": {"lobatto": 4}, "bending_rule": {"lobatto": 4}, "curvature": "unit-normal"}),
        ],
        "shell" => vec![
            json!({}),
            json!({"remedy": "ri-membrane-shear", "thickness_ans": true}),
            json!({"remedy": "ans-shear"}),
            json!({"energy": "continuum"}),
            json!({"energy": "continuum", "ans_shear": true, "thickness_ans": true, "eas": "yamashita5"}),
        ],
        _ => vec![json!({})],
    }
}

#[derive(Clone, Debug)]
struct Case {
    corners: [[f64; 2]; 4],
    size: (f64, f64),
    thickness_ratio: f64,
    rotation: (Vector3<f64>, f64),
    translation: Vector3<f64>,
    young: f64,
    poisson: f64,
    perturbation: Vec<f64>,
    amplitude: f64,
}

fn case() -> impl Strategy<Value = Case> {
    (
        prop::array::uniform4(prop::array::uniform2(-0.1f64..0.1)),
        (0.5f64..2.0, 0.5f64..2.0),
        0.01f64..0.1,
        (prop::array::uniform3(-1.0f64..1.0), -3.1f64..3.1),
        prop::array::uniform3(-5.0f64..5.0),
        (1e6f64..1e11, 0.0f64..0.45),
        prop::collection::vec(-1.0f64..1.0, 300),
        0.005f64..0.05,
    )
        .prop_map(
            |(
                corners,
                size,
                thickness_ratio,
                (axis, angle),
                t,
                (young, poisson),
                perturbation,
                amplitude,
            )| Case {
                corners,
                size,
                thickness_ratio,
                rotation: (Vector3::from(axis) + Vector3::new(1e-3, 0.0, 0.0), angle),
                translation: Vector3::from(t),
                young,
                poisson,
                perturbation,
                amplitude,
            },
        )
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

fn rel_diff(a: &[f64], b: &[f64]) -> f64 {
    let d = a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    d / max_abs(b).max(1e-300)
}

struct Subject {
    element: Box<dyn Element>,
    /// Per coordinate: `L` for positions, 1 for slopes, `1/L` for second derivatives.
    scales: Vec<f64>,
    is_position: Vec<bool>,
    young: f64,
    thickness: f64,
    length: f64,
    area: f64,
    rotation: Rotation3<f64>,
    translation: Vector3<f64>,
}

fn subject(
    variant: &dyn Variant,
    options: &serde_json::Value,
    c: &Case,
    registry: &Registry,
) -> Option<Subject> {
    let parsed = variant.parse_options(options.clone(), registry).ok()?;
    let (l, w) = c.size;
    let length = l.min(w);
    let thickness = c.thickness_ratio * length;
    let rotation = Rotation3::from_axis_angle(&Unit::new_normalize(c.rotation.0), c.rotation.1);
    let base = [[0.0, 0.0], [l, 0.0], [l, w], [0.0, w]];
    let corners: [Vector3<f64>; 4] = std::array::from_fn(|k| {
        let p = Vector3::new(
            base[k][0] + c.corners[k][0] * l,
            base[k][1] + c.corners[k][1] * w,
            0.0,
        );
        rotation * p + c.translation
    });
    let map = BilinearQuad {
        corners,
        half_thickness: 0.5 * thickness,
    };
    let material = Elastic::new(c.young, c.poisson, 1000.0).unwrap();
    let reference = ReferenceElement {
        map: &map,
        material,
        section: None,
    };
    let element = variant
        .build(&reference, &parsed, registry)
        .unwrap_or_else(|e| panic!("{} {options}: {e}", variant.name()));
    let mut scales = Vec::new();
    let mut is_position = Vec::new();
    for d in variant.dofs() {
        let f = d.functional;
        let order = (f.dx + f.dy + f.dz) as i32;
        scales.extend([length.powi(1 - order); 3]);
        is_position.push(order == 0);
    }
    let area = 0.5 * ((corners[2] - corners[0]).cross(&(corners[3] - corners[1]))).norm();
    Some(Subject {
        element,
        scales,
        is_position,
        young: c.young,
        thickness,
        length,
        area,
        rotation: Rotation3::from_axis_angle(&Unit::new_normalize(Vector3::new(0.3, -0.7, 0.2)), 1.1),
        translation: Vector3::new(0.4, -2.0, 1.5),
    })
}

impl Subject {
    fn force(&self, q: &[f64]) -> (f64, Vec<f64>) {
        let mut f = vec![0.0; q.len()];
        let w = self.element.internal_force(q, &mut f).unwrap();
        (w, f)
    }
    fn tangent(&self, q: &[f64]) -> (f64, Vec<f64>, Vec<f64>) {
        let n = q.len();
        let (mut f, mut k) = (vec![0.0; n], vec![0.0; n * n]);
        let w = self.element.force_and_tangent(q, &mut f, &mut k).unwrap();
        (w, f, k)
    }
    fn deformed(&self, c: &Case) -> Vec<f64> {
        let q0 = self.element.reference_coordinates();
        (0..q0.len())
            .map(|i| q0[i] + c.amplitude * self.scales[i] * c.perturbation[i % c.perturbation.len()])
            .collect()
    }
    fn rigid(&self) -> Vec<f64> {
        self.rotate(self.element.reference_coordinates())
    }
    /// `q` moved by the subject's rigid motion (positions rotated and translated, slopes
    /// rotated).
    fn rotate(&self, q0: &[f64]) -> Vec<f64> {
        let mut q = Vec::with_capacity(q0.len());
        for (k, v) in q0.chunks_exact(3).enumerate() {
            let r = self.rotation * Vector3::new(v[0], v[1], v[2]);
            let r = if self.is_position[k] {
                r + self.translation
            } else {
                r
            };
            q.extend(r.iter());
        }
        q
    }
    fn energy_scale(&self) -> f64 {
        self.young * self.thickness * self.area
    }
    fn force_scale(&self) -> f64 {
        self.young * self.thickness * self.length
    }
}

fn check_variant(variant: &dyn Variant, c: &Case, registry: &Registry) -> Result<usize, TestCaseError> {
    let mut built = 0;
    for options in option_sets(variant.family()) {
        let Some(s) = subject(variant, &options, c, registry) else {
            continue;
        };
        built += 1;
        let what = format!("{} {options}", variant.name());
        // Strain-free reference and rigid motion.
        for (label, q) in [
            ("reference", s.element.reference_coordinates().to_vec()),
            ("rigid", s.rigid()),
        ] {
            let (w, f) = s.force(&q);
            prop_assert!(w.abs() <= 1e-12 * s.energy_scale(), "{what} {label}: W = {w:e}");
            prop_assert!(
                max_abs(&f) <= 1e-9 * s.force_scale(),
                "{what} {label}: |Q| = {:e} (scale {:e})",
                max_abs(&f),
                s.force_scale()
            );
        }
        // Fast path against the oracle, and symmetry.
        let q = s.deformed(c);
        let n = q.len();
        let (w, f, k) = s.tangent(&q);
        let (wo, fo, ko) = oracle_dense(s.element.as_ref(), &q).expect("registered elements have an oracle");
        prop_assert!(
            (w - wo).abs() <= 1e-10 * wo.abs().max(1e-300),
            "{what}: W {w:e} vs oracle {wo:e}"
        );
        prop_assert!(
            rel_diff(&f, &fo) <= 1e-10,
            "{what}: Q vs oracle {:e}",
            rel_diff(&f, &fo)
        );
        prop_assert!(
            rel_diff(&k, &ko) <= 1e-10,
            "{what}: K vs oracle {:e}",
            rel_diff(&k, &ko)
        );
        let kmax = max_abs(&k);
        for i in 0..n {
            for j in 0..i {
                prop_assert!(
                    (k[i * n + j] - k[j * n + i]).abs() <= 1e-12 * kmax,
                    "{what}: K not symmetric at ({i}, {j})"
                );
            }
        }
        // Central differences: Q of W and K of Q, step 1e-6 of each coordinate's scale.
        let mut fd_f = vec![0.0; n];
        let mut fd_k = vec![0.0; n * n];
        for j in 0..n {
            let h = 1e-6 * s.scales[j];
            let (mut qp, mut qm) = (q.clone(), q.clone());
            qp[j] += h;
            qm[j] -= h;
            let (wp, fp) = s.force(&qp);
            let (wm, fm) = s.force(&qm);
            fd_f[j] = (wp - wm) / (2.0 * h);
            for i in 0..n {
                fd_k[i * n + j] = (fp[i] - fm[i]) / (2.0 * h);
            }
        }
        // Truncation floor: the stiffest coordinate's K_ii · scale_i · 1e-6 (see the
        // per-family finite-difference tests in `properties.rs`).
        let floor = (0..n).fold(0.0f64, |m, i| m.max(k[i * n + i].abs() * s.scales[i])) * 1e-6;
        let err_f = f.iter().zip(&fd_f).fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
        prop_assert!(
            err_f <= 1e-6 * max_abs(&f).max(floor),
            "{what}: Q vs FD {err_f:e}"
        );
        let err_k = rel_diff(&fd_k, &k);
        prop_assert!(err_k <= 1e-6, "{what}: K vs FD {err_k:e}");
        check_discrete_gradient(&s, c, &what)?;
    }
    Ok(built)
}

/// The energy–momentum discrete gradient `Q̄(q₀, q₁)` (`ancf_core::term`'s
/// discrete-gradient module) of every variant that has one (the EAS variants refuse it with
/// an error naming the reason), over a step from a deformed state to another deformed state
/// in a rotated position (a large rotation per step):
///
/// * the energy statement `Q̄ · (q₁ − q₀) = W(q₁) − W(q₀)` (`χ = 0`) within 1e-9 of the
///   energies and the work;
/// * no net torque `Σ_I q̄_I × Q̄_I` and no net force `Σ_positions Q̄_I`, within 1e-10 of
///   `Σ |q̄_I| |Q̄_I|` and `Σ |Q̄_I|`;
/// * at coinciding states it is the internal force, `Q̄(q, q) = Q(q)`, within 1e-10;
/// * a rigid motion of the stress-free reference gives zero, as the static force does;
/// * its tangent `∂Q̄/∂q₁` (with dissipation `χ = 0.3`) agrees with central differences
///   within 1e-6 relative.
fn check_discrete_gradient(s: &Subject, c: &Case, what: &str) -> Result<(), TestCaseError> {
    let el = s.element.as_ref();
    let n = el.n_dof();
    let q0 = s.deformed(c);
    let mut f = vec![0.0; n];
    match el.discrete_gradient(&q0, &q0, 0.0, &mut f, None) {
        Ok(_) => {}
        Err(e) if e.message.contains("enhanced assumed strains") => return Ok(()),
        Err(e) => return Err(TestCaseError::fail(format!("{what}: discrete gradient: {e}"))),
    }
    let (_, fq) = s.force(&q0);
    prop_assert!(
        rel_diff(&f, &fq) <= 1e-10,
        "{what}: Q̄(q, q) vs Q(q) {:e}",
        rel_diff(&f, &fq)
    );
    // q₁: the reference deformed by the reversed perturbation, rotated and translated.
    let reversed = Case {
        perturbation: c.perturbation.iter().rev().copied().collect(),
        ..c.clone()
    };
    let q1 = s.rotate(&s.deformed(&reversed));
    let w0 = el.energy(&q0).unwrap();
    let w1 = el.discrete_gradient(&q0, &q1, 0.0, &mut f, None).unwrap();
    prop_assert!((w1 - el.energy(&q1).unwrap()).abs() <= 1e-12 * w1.abs().max(1e-300));
    let work: f64 = f
        .iter()
        .zip(q1.iter().zip(&q0))
        .map(|(fi, (a, b))| fi * (a - b))
        .sum();
    let size: f64 = f
        .iter()
        .zip(q1.iter().zip(&q0))
        .map(|(fi, (a, b))| (fi * (a - b)).abs())
        .sum::<f64>()
        + w0.abs()
        + w1.abs();
    prop_assert!(
        (work - (w1 - w0)).abs() <= 1e-9 * size,
        "{what}: Q̄·Δq = {work:e} vs ΔW = {:e}",
        w1 - w0
    );
    let (mut torque, mut torque_size) = (Vector3::zeros(), 0.0);
    let (mut net, mut net_size) = (Vector3::zeros(), 0.0);
    for (k, (fv, (a, b))) in f
        .chunks_exact(3)
        .zip(q0.chunks_exact(3).zip(q1.chunks_exact(3)))
        .enumerate()
    {
        let fv = Vector3::new(fv[0], fv[1], fv[2]);
        let mid = 0.5 * (Vector3::new(a[0], a[1], a[2]) + Vector3::new(b[0], b[1], b[2]));
        torque += mid.cross(&fv);
        torque_size += mid.norm() * fv.norm();
        if s.is_position[k] {
            net += fv;
            net_size += fv.norm();
        }
    }
    prop_assert!(
        torque.norm() <= 1e-10 * torque_size,
        "{what}: net torque {:e} of {torque_size:e}",
        torque.norm()
    );
    prop_assert!(
        net.norm() <= 1e-10 * net_size,
        "{what}: net force {:e} of {net_size:e}",
        net.norm()
    );
    let reference = el.reference_coordinates().to_vec();
    el.discrete_gradient(&reference, &s.rigid(), 0.0, &mut f, None)
        .unwrap();
    prop_assert!(
        max_abs(&f) <= 1e-9 * s.force_scale(),
        "{what}: rigid step |Q̄| = {:e}",
        max_abs(&f)
    );
    // The tangent against central differences over q₁.
    let chi = 0.3;
    let mut k = vec![0.0; n * n];
    el.discrete_gradient(&q0, &q1, chi, &mut f, Some(&mut k)).unwrap();
    let mut fd_k = vec![0.0; n * n];
    let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
    for j in 0..n {
        let h = 1e-6 * s.scales[j];
        let (mut qp, mut qm) = (q1.clone(), q1.clone());
        qp[j] += h;
        qm[j] -= h;
        el.discrete_gradient(&q0, &qp, chi, &mut fp, None).unwrap();
        el.discrete_gradient(&q0, &qm, chi, &mut fm, None).unwrap();
        for i in 0..n {
            fd_k[i * n + j] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
    let err_k = rel_diff(&fd_k, &k);
    prop_assert!(err_k <= 1e-6, "{what}: ∂Q̄/∂q₁ vs FD {err_k:e}");
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2))]
    #[test]
    fn every_registered_variant_satisfies_the_invariants(c in case()) {
        let registry = Registry::standard();
        for variant in registry.variants() {
            check_variant(variant, &c, &registry)?;
        }
    }
}

/// The harness covers exactly the registry: every registered variant is built with at
/// least one option set of its family (so no variant escapes the checks above), and the
/// list of tested variants is the registry's list.
#[test]
fn the_property_harness_covers_the_registry() {
    let registry = Registry::standard();
    let c = case()
        .new_tree(&mut proptest::test_runner::TestRunner::deterministic())
        .unwrap()
        .current();
    let mut tested = Vec::new();
    for v in registry.variants() {
        let built = option_sets(v.family())
            .iter()
            .filter(|o| subject(v, o, &c, &registry).is_some())
            .count();
        assert!(built > 0, "no option set builds {}", v.name());
        tested.push(v.name());
    }
    assert_eq!(tested, registry.names().collect::<Vec<_>>());
    assert!(tested.contains(&"shell12") && tested.contains(&"shell16"));
}
