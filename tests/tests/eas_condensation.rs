//! Static condensation of the enhanced assumed strains (`ancf_core::eas`, thesis eq.
//! 18.58–18.64) on every EAS space and on both paths: the lane-batched closed form
//! (`α* = −H⁻¹ h(q, 0)`, `K̃ = K − M Mᵀ`, taken by `add_force` / `add_force_tangent_upper`
//! for these quadratic densities) and the local Newton iteration point by point
//! (`add_force_pointwise` / `add_force_tangent_pointwise`), on random deformed states of
//! flat and distorted references:
//!
//! * the batched path is taken, and it equals the iterated one (`W̃`, `Q̃`, `K̃`, 1e-10
//!   relative); every path returns the same `W̃`;
//! * it equals the oracle (hyper-dual numbers through the implicit `α*(q)`) along two
//!   directions;
//! * the condensed parameters make the energy stationary and minimal in `α`:
//!   `∂W/∂α (q, α*) = 0` by central differences of `W(q, α)` (`Term::energy_with`, the
//!   energy at given parameters, not the condensation) to 1e-6 of `|∂W/∂α (q, 0)|`, and
//!   `W(q, α* ± δ) ≥ W(q, α*)` (to round-off) for random `δ`; `W̃ = W(q, α*) ≤ W(q, 0)`.

use ancf_core::eas::EasTerm;
use ancf_core::element::AncfElement;
use ancf_core::geometry::{nodal_coordinates, BilinearQuad};
use ancf_core::interpolation::Interpolation;
use ancf_core::material::Elastic;
use ancf_core::nalgebra::Vector3;
use ancf_elements::continuum::{continuum_eas, Continuum, ContinuumLaw, ContinuumOptions, EasSpace};
use ancf_elements::{Shell4, Shell8, Shell9, ShellFp48};
use ancf_tests::rel_max_diff;
use proptest::prelude::*;

#[derive(Clone, Debug)]
struct Case {
    corners: [[f64; 2]; 4],
    young: f64,
    poisson: f64,
    ratio: f64,
    decoupled: bool,
    perturbation: Vec<f64>,
    amplitude: f64,
    delta: Vec<f64>,
}

fn case(ndof: usize) -> impl Strategy<Value = Case> {
    (
        (0.3f64..2.0, 0.3f64..2.0, prop::array::uniform8(-0.12f64..0.12)),
        (1e6f64..1e11, 0.0f64..0.45),
        0.01f64..0.2,
        any::<bool>(),
        prop::collection::vec(-1.0f64..1.0, ndof),
        0.001f64..0.05,
        prop::collection::vec(-1.0f64..1.0, 9),
    )
        .prop_map(
            |((l, w, d), (young, poisson), ratio, decoupled, perturbation, amplitude, delta)| {
                let base = [[0.0, 0.0], [l, 0.0], [l, w], [0.0, w]];
                Case {
                    corners: std::array::from_fn(|k| {
                        [base[k][0] + d[2 * k] * l, base[k][1] + d[2 * k + 1] * w]
                    }),
                    young,
                    poisson,
                    ratio,
                    decoupled,
                    perturbation,
                    amplitude,
                    delta,
                }
            },
        )
        // A deformed state: shrinking a failure towards the undeformed reference (W̃ = 0
        // up to round-off, where no relative comparison means anything) is not allowed.
        // (The smallest element, Shell4, uses the first 36 components.)
        .prop_filter("a deformed state", |c| {
            c.perturbation[..3 * Shell4::N_SHAPE]
                .iter()
                .any(|x| x.abs() > 0.1)
        })
}

/// Enough perturbation components for every interpolation used (9-node: 18 vectors).
const NDOF: usize = 3 * 18;

type Eas<I, const A: usize> = AncfElement<I, EasTerm<I, Continuum, 6, A>>;

fn build<I: Interpolation, const A: usize>(c: &Case, eas: EasSpace, ans: bool) -> (Eas<I, A>, Vec<f64>) {
    let corners = c.corners.map(|p| Vector3::new(p[0], p[1], 0.0));
    let l = 0.5 * ((corners[1] - corners[0]).norm() + (corners[2] - corners[3]).norm());
    let w = 0.5 * ((corners[3] - corners[0]).norm() + (corners[2] - corners[1]).norm());
    let h = c.ratio * l.min(w);
    let q0 = nodal_coordinates::<I, _>(
        &BilinearQuad {
            corners,
            half_thickness: 0.5 * h,
        },
        [0.5 * l, 0.5 * w, 0.5 * h],
    );
    let law = if c.decoupled {
        ContinuumLaw::Decoupled
    } else {
        ContinuumLaw::Svk
    };
    let m = Elastic::new(c.young, c.poisson, 0.0).unwrap();
    let el = continuum_eas::<I, A>(m, h, l, w, q0.clone(), ContinuumOptions::new(law, ans, ans, eas))
        .expect("valid element");
    // Deformed state: every coordinate perturbed relative to its scale (positions by the
    // element size, slopes by one).
    let scale = l.max(w);
    let q: Vec<f64> = q0
        .chunks_exact(3)
        .enumerate()
        .flat_map(|(k, v)| {
            let f = I::DOFS[k].functional;
            let s = if f.dx + f.dy + f.dz == 0 { scale } else { 1.0 };
            (0..3).map(move |a| v[a] + c.amplitude * s * c.perturbation[3 * k + a])
        })
        .collect();
    (el, q)
}

fn check<I: Interpolation, const A: usize>(c: &Case, eas: EasSpace, ans: bool) -> Result<(), TestCaseError> {
    let (el, q) = build::<I, A>(c, eas, ans);
    let model = el.model();
    let what = format!("{} {}", I::NAME, eas.name);
    prop_assert!(
        model.term().batch().is_some_and(|b| b.condenses()),
        "{what}: the batched closed-form condensation is not taken"
    );
    let n = q.len();
    let (mut fb, mut fp) = (vec![0.0; n], vec![0.0; n]);
    let wb = model.add_force(&q, &mut fb);
    let wp = model.add_force_pointwise(&q, &mut fp);
    prop_assert!(
        (wb - wp).abs() <= 1e-10 * wp.abs(),
        "{what}: W̃ batched {wb:e}, iterated {wp:e}"
    );
    prop_assert!(
        rel_max_diff(&fb, &fp, 0.0) <= 1e-10,
        "{what}: Q̃ batched vs iterated {:e}",
        rel_max_diff(&fb, &fp, 0.0)
    );
    let (mut kb, mut kp) = (vec![0.0; n * n], vec![0.0; n * n]);
    let (mut gb, mut gp) = (vec![0.0; n], vec![0.0; n]);
    let wbt = model.add_force_tangent_upper(&q, &mut gb, &mut kb);
    let wpt = model.add_force_tangent_pointwise(&q, &mut gp, &mut kp);
    // Every path returns the condensed energy it differentiated, called directly and
    // through the `EnergyModel` trait the element calls.
    let through_trait = {
        use ancf_core::element::EnergyModel;
        let (mut f, mut k) = (vec![0.0; n], vec![0.0; n * n]);
        [
            ("EnergyModel::energy", EnergyModel::<I>::energy(model, &q)),
            (
                "EnergyModel::add_force",
                EnergyModel::<I>::add_force(model, &q, &mut f),
            ),
            (
                "EnergyModel::add_force_pointwise",
                EnergyModel::<I>::add_force_pointwise(model, &q, &mut f),
            ),
            (
                "EnergyModel::add_force_tangent_upper",
                EnergyModel::<I>::add_force_tangent_upper(model, &q, &mut f, &mut k),
            ),
            (
                "EnergyModel::add_force_tangent_pointwise",
                EnergyModel::<I>::add_force_tangent_pointwise(model, &q, &mut f, &mut k),
            ),
        ]
    };
    for (path, w) in [
        ("add_force_tangent_upper", wbt),
        ("add_force_tangent_pointwise", wpt),
        ("energy", model.energy(&q)),
    ]
    .into_iter()
    .chain(through_trait)
    {
        prop_assert!(
            (w - wp).abs() <= 1e-10 * wp.abs(),
            "{what}: W̃ returned by {path} {w:e}, by add_force_pointwise {wp:e}"
        );
    }
    // The oracle (hyper-dual numbers through the condensation's implicit α*(q), one
    // Newton step of `H Δα = h` solved in the duals' arithmetic) along two random
    // directions: W̃, Q̃·v, Q̃·w and wᵀK̃v of the batched path.
    {
        use ancf_core::element::Element;
        let v: Vec<f64> = (0..n).map(|i| c.perturbation[i % c.perturbation.len()]).collect();
        let w: Vec<f64> = (0..n)
            .map(|i| c.perturbation[(7 * i + 3) % c.perturbation.len()])
            .collect();
        let o = el
            .oracle_directional(&q, &v, &w)
            .expect("the EAS element has an oracle");
        let mut k = kb.clone();
        ancf_core::term::mirror_upper_blocks(&mut k, n / 3);
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
        let kv: Vec<f64> = (0..n).map(|i| dot(&k[i * n..(i + 1) * n], &v)).collect();
        let scale_q = fb.iter().fold(0.0f64, |m, x| m.max(x.abs())) * n as f64;
        let scale_k = k.iter().fold(0.0f64, |m, x| m.max(x.abs())) * (n * n) as f64;
        prop_assert!(
            (o.energy - wb).abs() <= 1e-10 * wb.abs(),
            "{what}: oracle W̃ {:e} vs {wb:e}",
            o.energy
        );
        for (name, oracle, fast, scale) in [
            ("Q̃·v", o.along_v, dot(&fb, &v), scale_q),
            ("Q̃·w", o.along_w, dot(&fb, &w), scale_q),
            ("wᵀK̃v", o.mixed, dot(&w, &kv), scale_k),
        ] {
            prop_assert!(
                (oracle - fast).abs() <= 1e-9 * scale,
                "{what}: oracle {name} {oracle:e}, batched {fast:e} (scale {scale:e})"
            );
        }
    }
    prop_assert!(
        rel_max_diff(&gb, &gp, 0.0) <= 1e-10,
        "{what}: Q̃ (tangent pass) batched vs iterated"
    );
    prop_assert!(
        rel_max_diff(&kb, &kp, 0.0) <= 1e-10,
        "{what}: K̃ batched vs iterated {:e}",
        rel_max_diff(&kb, &kp, 0.0)
    );
    prop_assert!(
        rel_max_diff(&fb, &gb, 0.0) <= 1e-10,
        "{what}: Q̃ of the force and tangent passes"
    );

    // Stationarity and minimality in α of W(q, α), evaluated at given parameters.
    let alpha = model.condensed_parameters(&q).map_err(TestCaseError::fail)?;
    let term = model.term();
    let w_at = |a: &[f64; A]| term.energy_with(&q, a);
    let w_star = w_at(&alpha);
    prop_assert!(
        (w_star - wp).abs() <= 1e-10 * wp.abs(),
        "{what}: W̃ {wp:e} ≠ W(q, α*) {w_star:e}"
    );
    prop_assert!(
        w_star <= w_at(&[0.0; A]) * (1.0 + 1e-12),
        "{what}: W(q, α*) > W(q, 0)"
    );
    let amax = alpha.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let step = 1e-4 * amax.max(1e-8);
    let dw = |a: &[f64; A], i: usize| {
        let (mut p, mut m) = (*a, *a);
        p[i] += step;
        m[i] -= step;
        (w_at(&p) - w_at(&m)) / (2.0 * step)
    };
    let h0 = (0..A).map(|i| dw(&[0.0; A], i).abs()).fold(0.0, f64::max);
    for i in 0..A {
        let d = dw(&alpha, i);
        // round-off of the central difference: about 1e3 ε |W| / step
        prop_assert!(
            d.abs() <= 1e-6 * h0 + 1e3 * f64::EPSILON * w_star.abs() / step,
            "{what}: ∂W/∂α_{i} = {d:e} at α* (scale {h0:e})"
        );
    }
    for sign in [1.0, -1.0] {
        // W is quadratic in α (the strains are linear in α): W(α* + δ) − W(α*) = ½ δᵀHδ > 0,
        // resolved above the round-off of W (1e-12 |W|).
        let a: [f64; A] = std::array::from_fn(|i| alpha[i] + sign * 0.1 * amax.max(1e-6) * c.delta[i]);
        let wa = w_at(&a);
        prop_assert!(
            wa >= w_star - 1e-12 * w_star.abs(),
            "{what}: W(q, α* + δ) = {wa:e} < W(q, α*) = {w_star:e}"
        );
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn thickness_linear_condenses_on_both_paths(c in case(NDOF)) {
        check::<Shell4, 1>(&c, EasSpace::THICKNESS_LINEAR, false)?;
        check::<Shell8, 1>(&c, EasSpace::THICKNESS_LINEAR, true)?;
        check::<ShellFp48, 1>(&c, EasSpace::THICKNESS_LINEAR, false)?;
    }

    #[test]
    fn yamashita5_condenses_on_both_paths(c in case(NDOF)) {
        check::<Shell4, 5>(&c, EasSpace::YAMASHITA5, true)?;
        check::<Shell4, 5>(&c, EasSpace::YAMASHITA5, false)?;
        check::<Shell9, 5>(&c, EasSpace::YAMASHITA5, true)?;
    }

    #[test]
    fn solid_shell9_condenses_on_both_paths(c in case(NDOF)) {
        check::<Shell8, 9>(&c, EasSpace::SOLID_SHELL9, true)?;
        check::<Shell9, 9>(&c, EasSpace::SOLID_SHELL9, true)?;
        check::<Shell9, 9>(&c, EasSpace::SOLID_SHELL9, false)?;
    }
}
