//! Element kernel benchmark of the continuum-energy shells, among them the variants
//! equivalent to Project Chrono's ANCF shells:
//!
//! * `3423-like`: 4-node `r, r_z`, ANS transverse shear (Dvorkin–Bathe) and corner thickness
//!   ANS, 5-parameter EAS condensed on the element, 2×2×2 Gauss (`ChElementShellANCF_3423`);
//! * `3443-like`: fully parameterized 4-node `r, r_x, r_y, r_z`, 4×4×2 Gauss, no remedies
//!   (`ChElementShellANCF_3443`);
//! * `3833-like`: 8-node `r, r_z, r_zz`, 3×3×2 Gauss, no remedies (`ChElementShellANCF_3833`);
//!
//! and the other continuum options (8/9-node with ANS and the 9-parameter thickness EAS).
//! `fast/Q`, `fast/Q+K` per element on a mildly distorted flat reference (the fully
//! parameterized element on a rectangle) in a deformed configuration, Saint
//! Venant–Kirchhoff. Before timing, `Q+K` is checked against the oracle (1e-10).
//!
//! Run with `RUSTFLAGS="-C target-cpu=native" cargo bench -p ancf-elements --bench continuum_kernels`.

use ancf_core::element::{AncfElement, Element, EnergyModel};
use ancf_core::geometry::{nodal_coordinates, BilinearQuad};
use ancf_core::interpolation::Interpolation;
use ancf_core::material::Elastic;
use ancf_core::nalgebra::allocator::Allocator;
use ancf_core::nalgebra::{DefaultAllocator, Vector3, U1};
use ancf_core::num_dual::Dual2Vec;
use ancf_core::oracle::oracle;
use ancf_core::scalar::Scalar;
use ancf_elements::continuum::{continuum_eas, continuum_plain, ContinuumOptions, EasSpace};
use ancf_elements::{Shell4, Shell8, Shell8Q, Shell9, ShellFp48};
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use std::time::Duration;

mod common;

const E: f64 = 2.1e11;
const NU: f64 = 0.3;
const H: f64 = 0.05;

fn reference<I: Interpolation>(distorted: bool) -> (Vec<f64>, [f64; 3]) {
    let d = if distorted { 1.0 } else { 0.0 };
    let quad = BilinearQuad {
        corners: [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(0.96 - 0.03 * d, 0.04 * d, 0.0),
            Vector3::new(0.96 + 0.01 * d, 1.04 + 0.02 * d, 0.0),
            Vector3::new(-0.03 * d, 1.04 - 0.02 * d, 0.0),
        ],
        half_thickness: 0.5 * H,
    };
    let half = [0.48, 0.52, 0.5 * H];
    (nodal_coordinates::<I, _>(&quad, half), half)
}

fn deformed(q0: &[f64]) -> Vec<f64> {
    q0.iter()
        .enumerate()
        .map(|(i, x)| x + 0.02 * ((i as f64) * 0.7).sin())
        .collect()
}

fn options(ans_shear: bool, thickness_ans: bool, eas: EasSpace) -> ContinuumOptions {
    ContinuumOptions {
        ans_shear,
        thickness_ans,
        eas,
        ..Default::default()
    }
}

fn bench<I: Interpolation, M: EnergyModel<I>>(c: &mut Criterion, label: &str, el: AncfElement<I, M>)
where
    Dual2Vec<f64, I::Dofs>: Scalar,
    DefaultAllocator: Allocator<U1, I::Dofs> + Allocator<I::Dofs, I::Dofs>,
{
    let q = deformed(el.reference_coordinates());
    let n = el.n_dof();
    let mut f = vec![0.0; n];
    let mut k = vec![0.0; n * n];
    el.force_and_tangent(&q, &mut f, &mut k).unwrap();
    let (_, fo, ko) = oracle(&el, &q);
    let rel = |a: &[f64], b: &[f64]| {
        let s = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs())) / s
    };
    assert!(
        rel(&f, &fo) < 1e-10 && rel(&k, &ko) < 1e-10,
        "{label}: fast path differs from the oracle"
    );
    let mut g = c.benchmark_group(label);
    g.measurement_time(Duration::from_secs(2));
    g.warm_up_time(Duration::from_millis(500));
    g.bench_function("fast/Q", |b| {
        b.iter(|| el.internal_force(black_box(&q), &mut f).unwrap())
    });
    g.bench_function("fast/Q+K", |b| {
        b.iter(|| el.force_and_tangent(black_box(&q), &mut f, &mut k).unwrap())
    });
    common::bench_pointwise(&mut g, &el, &q);
    g.finish();
}

fn continuum_kernels(c: &mut Criterion) {
    let m = Elastic::new(E, NU, 0.0).unwrap();
    {
        let (q0, half) = reference::<Shell4>(true);
        let el = continuum_eas::<Shell4, 5>(
            m,
            H,
            2.0 * half[0],
            2.0 * half[1],
            q0,
            options(true, true, EasSpace::YAMASHITA5),
        )
        .unwrap();
        bench(c, "3423-like shell4 ans+eas5 2x2x2", el);
    }
    {
        let (q0, half) = reference::<ShellFp48>(false);
        let el = continuum_plain::<ShellFp48>(
            m,
            H,
            2.0 * half[0],
            2.0 * half[1],
            q0,
            options(false, false, EasSpace::NONE),
        )
        .unwrap();
        bench(c, "3443-like fp48 4x4x2", el);
    }
    {
        let (q0, half) = reference::<Shell8Q>(true);
        let el = continuum_plain::<Shell8Q>(
            m,
            H,
            2.0 * half[0],
            2.0 * half[1],
            q0,
            options(false, false, EasSpace::NONE),
        )
        .unwrap();
        bench(c, "3833-like shell8q 3x3x2", el);
    }
    {
        let (q0, half) = reference::<Shell4>(true);
        let el = continuum_plain::<Shell4>(
            m,
            H,
            2.0 * half[0],
            2.0 * half[1],
            q0,
            options(false, false, EasSpace::NONE),
        )
        .unwrap();
        bench(c, "shell4 continuum 2x2x2", el);
    }
    {
        let (q0, half) = reference::<Shell8>(true);
        let el = continuum_eas::<Shell8, 9>(
            m,
            H,
            2.0 * half[0],
            2.0 * half[1],
            q0,
            options(true, true, EasSpace::SOLID_SHELL9),
        )
        .unwrap();
        bench(c, "shell8 continuum ans+eas9 3x3x2", el);
    }
    {
        let (q0, half) = reference::<Shell9>(true);
        let el = continuum_eas::<Shell9, 9>(
            m,
            H,
            2.0 * half[0],
            2.0 * half[1],
            q0,
            options(false, true, EasSpace::SOLID_SHELL9),
        )
        .unwrap();
        bench(c, "shell9 continuum ans-thickness+eas9 3x3x2", el);
    }
}

criterion_group!(benches, continuum_kernels);
criterion_main!(benches);
