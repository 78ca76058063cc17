//! Element kernel benchmark of the shear and thickness deformable shells (thesis Part III).
//!
//! For Shell4 (2×2 Gauss), Shell8 and Shell9 (3×3 Gauss) with the remedies of thesis
//! Table 3, on a mildly distorted flat reference element in a deformed configuration:
//! `fast/Q` and `fast/Q+K` (the library's fast path) and `oracle/Q+K` (second-order duals
//! over all coordinates). For the unmodified 8-node element (one term, the whole elastic
//! midplane energy eq. 17.49–17.55, 3×3 Gauss) also `hand/Q+K`: the same `Term::drive`
//! accumulation fed by a kernel whose derivatives of ψ were derived by hand (ψ is a
//! quadratic form `½ dᵀ A d` in the nine invariant changes `d`; `A` and the invariants'
//! derivatives written out), the speed-of-light reference for the 8-node midplane element.
//! It lives only here; before timing, it is checked against the fast path (1e-10).
//!
//! Run with `RUSTFLAGS="-C target-cpu=native" cargo bench -p ancf-elements --bench shell_kernels`.

use ancf_core::element::Element;
use ancf_core::geometry::{nodal_coordinates, BilinearQuad};
use ancf_core::interpolation::Interpolation;
use ancf_core::material::Elastic;
use ancf_core::nalgebra::allocator::Allocator;
use ancf_core::nalgebra::{DefaultAllocator, Matrix3, SMatrix, Vector3, U1};
use ancf_core::num_dual::Dual2Vec;
use ancf_core::oracle::oracle;
use ancf_core::scalar::Scalar;
use ancf_core::term::{mirror_upper_blocks, outer, Term, TermPoint};
use ancf_elements::shell::{shell, Remedy, Shell, ShellMidplane, ShellPoint, SHEAR_CORRECTION};
use ancf_elements::{Shell4, Shell8, Shell9};
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use std::time::Duration;

mod common;

const E: f64 = 2.1e11;
const NU: f64 = 0.3;
const H: f64 = 0.05;

fn reference<I: Interpolation>() -> (Vec<f64>, [f64; 3]) {
    let quad = BilinearQuad {
        corners: [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(0.93, 0.04, 0.0),
            Vector3::new(0.97, 1.06, 0.0),
            Vector3::new(-0.03, 1.02, 0.0),
        ],
        half_thickness: 0.5 * H,
    };
    let half = [0.48, 0.52, 0.5 * H];
    (nodal_coordinates::<I, _>(&quad, half), half)
}

fn element<I: Interpolation>(remedy: Remedy) -> (Shell<I>, Vec<f64>) {
    let (q0, half) = reference::<I>();
    let material = Elastic::new(E, NU, 0.0).unwrap();
    let el = shell::<I>(
        material,
        H,
        2.0 * half[0],
        2.0 * half[1],
        q0.clone(),
        remedy.into(),
    )
    .unwrap();
    // Deformed: a smooth bending and stretching field applied to every coordinate.
    let q: Vec<f64> = q0
        .iter()
        .enumerate()
        .map(|(i, x)| x + 0.02 * ((i as f64) * 0.7).sin())
        .collect();
    (el, q)
}

/// `A` of `ψ = ½ dᵀ A d` for the midplane density at a point (membrane, shear,
/// thickness, bending blocks), derived by hand from eq. 17.49–17.55.
fn quadratic_form(den: &ShellMidplane, p: &ShellPoint) -> SMatrix<f64, 9, 9> {
    let m = &den.material;
    let h = den.thickness;
    let ep = m.young / (1.0 - m.poisson * m.poisson);
    let c = SMatrix::<f64, 3, 3>::new(
        ep,
        ep * m.poisson,
        0.0,
        ep * m.poisson,
        ep,
        0.0,
        0.0,
        0.0,
        ep * 0.5 * (1.0 - m.poisson),
    );
    let t = p.frame.surface.to_cartesian;
    let tm = SMatrix::<f64, 3, 3>::from_fn(|i, j| t[i][j]);
    let voigt = SMatrix::<f64, 3, 3>::from_diagonal(&Vector3::new(1.0, 1.0, 2.0));
    let lm = voigt * tm * 0.5;
    let lb = voigt * tm * SMatrix::<f64, 3, 3>::from_diagonal(&Vector3::new(-1.0, -1.0, -0.5));
    let am = lm.transpose() * c * lm * h;
    let ab = lb.transpose() * c * lb * (h * h * h / 12.0);
    let pv = SMatrix::<f64, 2, 2>::new(p.frame.p[0][0], p.frame.p[0][1], p.frame.p[1][0], p.frame.p[1][1]);
    let as_ = pv.transpose() * pv * (h * SHEAR_CORRECTION * m.shear_modulus() / (p.rz0 * p.rz0));
    let mut a = SMatrix::<f64, 9, 9>::zeros();
    a.fixed_view_mut::<3, 3>(0, 0).copy_from(&am);
    a.fixed_view_mut::<2, 2>(3, 3).copy_from(&as_);
    a[(5, 5)] = m.young * h / (4.0 * p.rz0.powi(4));
    a.fixed_view_mut::<3, 3>(6, 6).copy_from(&ab);
    a
}

/// The invariants' gradients by hand: for invariant `k`, the (vector, ∂I_k/∂g) pairs.
/// g = [r_x, r_y, r_z, r_zx, r_zy].
fn invariant_gradients(g: &[Vector3<f64>]) -> [[(usize, Vector3<f64>); 4]; 9] {
    let z = Vector3::zeros();
    let none = (usize::MAX, z);
    [
        [(0, g[0] * 2.0), none, none, none],
        [(1, g[1] * 2.0), none, none, none],
        [(0, g[1]), (1, g[0]), none, none],
        [(0, g[2]), (2, g[0]), none, none],
        [(1, g[2]), (2, g[1]), none, none],
        [(2, g[2] * 2.0), none, none, none],
        [(3, g[0]), (0, g[3]), none, none],
        [(4, g[1]), (1, g[4]), none, none],
        [(3, g[1]), (1, g[3]), (4, g[0]), (0, g[4])],
    ]
}

/// Blocks `(c, d, factor)` of the invariants' (constant, I₃-structured) Hessians.
const INVARIANT_HESSIANS: [&[(usize, usize, f64)]; 9] = [
    &[(0, 0, 2.0)],
    &[(1, 1, 2.0)],
    &[(0, 1, 1.0), (1, 0, 1.0)],
    &[(0, 2, 1.0), (2, 0, 1.0)],
    &[(1, 2, 1.0), (2, 1, 1.0)],
    &[(2, 2, 2.0)],
    &[(3, 0, 1.0), (0, 3, 1.0)],
    &[(4, 1, 1.0), (1, 4, 1.0)],
    &[(3, 1, 1.0), (1, 3, 1.0), (4, 0, 1.0), (0, 4, 1.0)],
];

/// The hand-derived kernel: ψ, ∂ψ/∂g and (if asked) ∂²ψ/∂g∂g, with `A` precomputed per point.
fn hand_kernel(
    a: &SMatrix<f64, 9, 9>,
    p: &ShellPoint,
    g: &[Vector3<f64>],
    grad: &mut [Vector3<f64>],
    hess: Option<&mut [Matrix3<f64>]>,
) -> f64 {
    let inv = [
        g[0].dot(&g[0]),
        g[1].dot(&g[1]),
        g[0].dot(&g[1]),
        g[0].dot(&g[2]),
        g[1].dot(&g[2]),
        g[2].dot(&g[2]),
        g[3].dot(&g[0]),
        g[4].dot(&g[1]),
        g[3].dot(&g[1]) + g[4].dot(&g[0]),
    ];
    let d = SMatrix::<f64, 9, 1>::from_fn(|k, _| inv[k] - p.inv0[k]);
    let y = a * d;
    let psi = 0.5 * d.dot(&y);
    let dg = invariant_gradients(g);
    for v in grad.iter_mut() {
        *v = Vector3::zeros();
    }
    for (k, row) in dg.iter().enumerate() {
        for &(c, v) in row.iter().filter(|(c, _)| *c != usize::MAX) {
            grad[c] += v * y[k];
        }
    }
    if let Some(h) = hess {
        let n = 5;
        for b in h.iter_mut() {
            *b = Matrix3::zeros();
        }
        // Σ_kl A_kl ∇I_k ∇I_lᵀ over the nonzero blocks of A.
        for k in 0..9 {
            for l in 0..9 {
                let akl = a[(k, l)];
                if akl == 0.0 {
                    continue;
                }
                for &(c, u) in dg[k].iter().filter(|(c, _)| *c != usize::MAX) {
                    for &(dd, v) in dg[l].iter().filter(|(c, _)| *c != usize::MAX) {
                        h[c * n + dd] += outer(&u, &v) * akl;
                    }
                }
            }
        }
        // Σ_k y_k ∇²I_k.
        for (k, blocks) in INVARIANT_HESSIANS.iter().enumerate() {
            for &(c, dd, f) in blocks.iter() {
                let s = y[k] * f;
                for i in 0..3 {
                    h[c * n + dd][(i, i)] += s;
                }
            }
        }
    }
    psi
}

fn hand_force_tangent(
    term: &Term<Shell8, ShellMidplane, 9>,
    forms: &[SMatrix<f64, 9, 9>],
    q: &[f64],
    f: &mut [f64],
    k: &mut [f64],
) -> f64 {
    f.fill(0.0);
    k.fill(0.0);
    // `drive` visits the points in order; `forms[i]` belongs to point `i`.
    let mut next = 0;
    let w = term.drive(q, f, Some(k), |p: &TermPoint<ShellPoint>, g, grad, h| {
        let psi = hand_kernel(&forms[next], &p.point, g, grad, h);
        next += 1;
        psi
    });
    mirror_upper_blocks(k, Shell8::N_SHAPE);
    w
}

fn rel(a: &[f64], b: &[f64]) -> f64 {
    let s = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs())) / s
}

fn bench_variant<I: Interpolation>(c: &mut Criterion, label: &str, remedy: Remedy)
where
    Dual2Vec<f64, I::Dofs>: Scalar,
    DefaultAllocator: Allocator<U1, I::Dofs> + Allocator<I::Dofs, I::Dofs>,
{
    let (el, q) = element::<I>(remedy);
    let n = el.n_dof();
    let (mut f, mut k) = (vec![0.0; n], vec![0.0; n * n]);
    el.force_and_tangent(&q, &mut f, &mut k).unwrap();
    let (_, fo, ko) = oracle(&el, &q);
    assert!(
        rel(&f, &fo) < 1e-10 && rel(&k, &ko) < 1e-10,
        "{label}: fast path differs from the oracle"
    );
    let mut g = c.benchmark_group(label);
    g.sample_size(20)
        .measurement_time(Duration::from_secs(1))
        .warm_up_time(Duration::from_millis(300));
    g.bench_function("fast/Q", |b| {
        b.iter(|| el.internal_force(black_box(&q), &mut f).unwrap())
    });
    g.bench_function("fast/Q+K", |b| {
        b.iter(|| el.force_and_tangent(black_box(&q), &mut f, &mut k).unwrap())
    });
    common::bench_pointwise(&mut g, &el, &q);
    g.sample_size(10).measurement_time(Duration::from_secs(2));
    g.bench_function("oracle/Q+K", |b| b.iter(|| oracle(&el, black_box(&q))));
    g.finish();
}

fn shell_kernels(c: &mut Criterion) {
    // The hand kernel for the unmodified 8-node element, verified first.
    let (el, q) = element::<Shell8>(Remedy::Unmodified);
    let terms = el.model().midplane_terms();
    assert_eq!(terms.len(), 1, "the unmodified 8-node element is one term");
    let term = terms[0];
    let forms: Vec<SMatrix<f64, 9, 9>> = term
        .points()
        .iter()
        .map(|p| quadratic_form(term.density(), &p.point))
        .collect();
    let n = el.n_dof();
    let (mut f, mut k) = (vec![0.0; n], vec![0.0; n * n]);
    let (mut fh, mut kh) = (vec![0.0; n], vec![0.0; n * n]);
    let w = el.force_and_tangent(&q, &mut f, &mut k).unwrap();
    let wh = hand_force_tangent(term, &forms, &q, &mut fh, &mut kh);
    let (ef, ek) = (rel(&fh, &f), rel(&kh, &k));
    assert!(
        (w - wh).abs() <= 1e-10 * w.abs() && ef < 1e-10 && ek < 1e-10,
        "hand kernel differs: W {w} vs {wh}, Q {ef:e}, K {ek:e}"
    );
    println!("verify shell8 unmodified: hand vs fast Q {ef:.1e}, K {ek:.1e}");
    let mut g = c.benchmark_group("shell8/unmodified");
    g.sample_size(20)
        .measurement_time(Duration::from_secs(1))
        .warm_up_time(Duration::from_millis(300));
    g.bench_function("hand/Q+K", |b| {
        b.iter(|| hand_force_tangent(term, &forms, black_box(&q), &mut fh, &mut kh))
    });
    g.finish();
    bench_variant::<Shell8>(c, "shell8/unmodified", Remedy::Unmodified);
    bench_variant::<Shell8>(c, "shell8/ri-membrane-shear", Remedy::RiMembraneShear);
    bench_variant::<Shell8>(c, "shell8/ans-shear", Remedy::AnsShear);
    bench_variant::<Shell9>(c, "shell9/unmodified", Remedy::Unmodified);
    bench_variant::<Shell4>(c, "shell4/ri-membrane-shear", Remedy::RiMembraneShear);
}

criterion_group!(benches, shell_kernels);
criterion_main!(benches);
