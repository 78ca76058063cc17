//! Element kernel benchmark of the thin Kirchhoff plate elements (Thin48C1, Thin36C1,
//! Thin36C0) with 3×3 and 5×5 Gauss rules.
//!
//! # What is measured
//!
//! One element: a mildly distorted flat quadrilateral (nominal `L = 0.9`, `W = 1.1`, corners
//! perturbed by a few percent; `h = 0.01`, `E = 1e7`, `ν = 0.3`) in a deformed configuration
//! (`q₀` plus the nodal functionals of a smooth displacement field of a few percent, with an
//! out-of-plane part so that bending is active). For each element and rule, benchmark ids
//! are `<element>/gauss<n>/<path>/<what>`:
//!
//! * `fast/Q`, `fast/Q+K`: the library's fast path, [`Element::internal_force`] and
//!   [`Element::force_and_tangent`]: the lane-batched evaluation of `ancf_core::lanes`
//!   (`DualBatch`: kinematic vectors, invariants with their triple products, the chain rule
//!   and the kinematic Hessian blocks eight points at a time, the density on compact duals
//!   over its six invariants per point, the tangent as one GEMM over all points);
//! * `hand/Q`, `hand/Q+K`: the speed-of-light reference, the *same* [`Term::drive`]
//!   accumulation (and the same zeroing, block mirroring and finiteness checks as the
//!   element) fed by a kernel whose gradient and Hessian of `ψ` with respect to the kinematic
//!   vectors `g = [r_x, r_y, r_xx, r_yy, r_xy]` were derived by hand (see [`hand_kernel`]).
//!   `fast/hand` compares the generic AD path, batched, with the best one can do for this
//!   density point by point (the element's point-by-point AD path is
//!   `EnergyModel::add_force_tangent_pointwise`, through the same [`Term::drive`] as `hand`);
//! * `oracle/Q+K`: [`ancf_core::oracle::oracle`] (second-order duals over all element
//!   coordinates; energy, gradient and Hessian in one call, including its big-stack thread
//!   spawn). The oracle has no force-only entry: `oracle/Q` is its gradient-only analogue,
//!   first-order duals over all coordinates on the same `energy_generic`;
//! * sub-steps, to see where the time goes: `kernel/ad` and `kernel/hand` (the derivative
//!   kernel alone, `ψ, ∂ψ/∂g, ∂²ψ/∂g²` at every point, no accumulation; `-grad` variants
//!   without the Hessian) and `drive/null` (the accumulation alone: [`Term::drive`] with a
//!   kernel that copies precomputed derivatives).
//!
//! Before the criterion groups of each element and rule, a `summary` line gives the same
//! paths timed *interleaved* (short alternating batches, minimum per path), which keeps the
//! fast/hand ratios meaningful on a loaded machine; `ANCF_BENCH_PROFILE=kernel|kernel-grad|
//! q|qk|hand-qk` runs one path of Thin36C1 (3×3 Gauss) in a loop for a profiler instead.
//!
//! # Why the hand kernel is here
//!
//! It is the reference the fast path is judged against (target: `fast/Q+K` at most
//! `hand/Q+K`, issue 16, and ≥ 50× faster than `oracle/Q+K` with 3×3 Gauss). It lives only in this
//! benchmark, never in the library: the library's energies are written once over dual
//! numbers. Before anything is timed, the setup checks that the hand kernel's `Q` and `K`
//! agree with the fast path (and the fast path with the oracle) within `1e-10` relative
//! (max-abs difference over max-abs entry) and panics otherwise, so the benchmark doubles as
//! a correctness check of both.
//!
//! Run with
//! `RUSTFLAGS="-C target-cpu=native" CARGO_TARGET_DIR=/work/target-bench cargo bench -p ancf-elements --bench element_kernels`.

use ancf_core::element::{Element, EnergyModel};
use ancf_core::geometry::{nodal_coordinates, BilinearQuad, Geometry};
use ancf_core::interpolation::Interpolation;
use ancf_core::material::Elastic;
use ancf_core::nalgebra::allocator::Allocator;
use ancf_core::nalgebra::{DefaultAllocator, DimName, Matrix3, Vector3, U1};
use ancf_core::num_dual::{Derivative, Dual2Vec, DualVec};
use ancf_core::oracle::oracle;
use ancf_core::scalar::Scalar;
use ancf_core::term::outer;
use ancf_core::term::{as_vectors, mirror_upper_blocks, Term};
use ancf_elements::kirchhoff::{CurvatureMeasure, Kirchhoff, KirchhoffPoint};
use ancf_elements::plate::KirchhoffModel;
use ancf_elements::{thin_plate, Thin36C0, Thin36C1, Thin48C1, ThinPlate, ThinPlateOptions};
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;
use std::time::Duration;

const LENGTH: f64 = 0.9;
const WIDTH: f64 = 1.1;
const THICKNESS: f64 = 0.01;
const YOUNG: f64 = 1e7;
const POISSON: f64 = 0.3;
/// Thickness of the extra verification-only element, where bending is not negligible.
const THICK_CHECK: f64 = 0.3;
/// Agreement required between the hand kernel, the fast path and the oracle.
const TOLERANCE: f64 = 1e-10;

// ---------------------------------------------------------------------------------------
// The hand-derived kernel.
// ---------------------------------------------------------------------------------------

/// `[w]× X`: the cross product of `w` with each column of `X`.
#[inline(always)]
fn cross_cols(w: &Vector3<f64>, x: &Matrix3<f64>) -> Matrix3<f64> {
    let col = |j: usize| w.cross(&Vector3::new(x[(0, j)], x[(1, j)], x[(2, j)]));
    Matrix3::from_columns(&[col(0), col(1), col(2)])
}

/// The cross-product matrix `[v]×`.
#[inline(always)]
fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v[2], v[1], v[2], 0.0, -v[0], -v[1], v[0], 0.0)
}

/// `ψ`, `∂ψ/∂g` and (if asked) `∂²ψ/∂g∂g` of the combined Kirchhoff density (membrane and
/// bending, [`CurvatureMeasure::Thesis`]), derived by hand; the signature of the kernel that
/// [`Term::drive`] accepts.
///
/// With `u = r_x`, `w = r_y`, `c_k = r_xx, r_yy, r_xy`, `n = u × w`, `f = |n₀|² / |n|³`,
/// `A = diag(1, 1, 2) T` (`T` the covariant→Cartesian map of the frame, the 2 the Voigt
/// factor) and `D` the plane-stress matrix (eq. 6.19):
///
/// ```text
/// ε = ½ A (m − m₀),  m = [u·u, w·w, u·w]          σ = h D ε,        s = ∂ψ/∂m = ½ Aᵀσ
/// κ = A (b − B),     b_k = f c_k·n                 μ = h³/12 D κ,    p = ∂ψ/∂b = Aᵀμ
/// ∂b_k/∂n = v_k = f (c_k − 3 (c_k·n) n/|n|²),      ∂b_k/∂c_k = f n,  δn = δu × w + u × δw
/// ```
///
/// so `∂ψ/∂u = 2s₀u + s₂w + w × V`, `∂ψ/∂w = 2s₁w + s₂u + V × u`, `∂ψ/∂c_k = p_k f n` with
/// `V = Σ p_k v_k`. The Hessian is `JᵀCJ + Σ σ ∂²(strain)`: `C_m = h/4 AᵀDA` on the metric
/// (whose own Hessian is the constant `2I, 2I, I` pattern), `C_b = h³/12 AᵀDA` on `b`, whose
/// second derivatives go through `n` (`∂²b_k/∂n²` from the `|n|⁻³` factor, `∂²b_k/∂n∂c_k`,
/// and the bilinear `δu × δw` of the triple product).
#[inline]
fn hand_kernel(
    den: &Kirchhoff,
    p: &KirchhoffPoint,
    g: &[Vector3<f64>],
    grad: &mut [Vector3<f64>],
    hess: Option<&mut [Matrix3<f64>]>,
) -> f64 {
    let (u, w) = (g[0], g[1]);
    let c = [g[2], g[3], g[4]];
    let h = den.thickness;
    let nu = den.material.poisson;
    let eb = den.material.plane_stress_modulus();
    let gs = 0.5 * (1.0 - nu);
    // D v for the plane-stress matrix D = eb [[1, ν, 0], [ν, 1, 0], [0, 0, (1 − ν)/2]].
    let dmul = |v: [f64; 3]| [eb * (v[0] + nu * v[1]), eb * (nu * v[0] + v[1]), eb * gs * v[2]];
    let t = &p.frame.to_cartesian;
    let a = [t[0], t[1], [2.0 * t[2][0], 2.0 * t[2][1], 2.0 * t[2][2]]];
    // A v and Aᵀ v.
    let amul = |v: [f64; 3]| {
        [
            a[0][0] * v[0] + a[0][1] * v[1] + a[0][2] * v[2],
            a[1][0] * v[0] + a[1][1] * v[1] + a[1][2] * v[2],
            a[2][0] * v[0] + a[2][1] * v[1] + a[2][2] * v[2],
        ]
    };
    let atmul = |v: [f64; 3]| {
        [
            a[0][0] * v[0] + a[1][0] * v[1] + a[2][0] * v[2],
            a[0][1] * v[0] + a[1][1] * v[1] + a[2][1] * v[2],
            a[0][2] * v[0] + a[1][2] * v[1] + a[2][2] * v[2],
        ]
    };

    // Membrane.
    let m0 = &p.metric0;
    let dm = [u.dot(&u) - m0[0], w.dot(&w) - m0[1], u.dot(&w) - m0[2]];
    let ae = amul(dm);
    let eps = [0.5 * ae[0], 0.5 * ae[1], 0.5 * ae[2]];
    let ds = dmul(eps);
    let sig = [h * ds[0], h * ds[1], h * ds[2]];
    let st = atmul(sig);
    let s = [0.5 * st[0], 0.5 * st[1], 0.5 * st[2]];

    // Bending.
    let n = u.cross(&w);
    let n2 = n.dot(&n);
    let inv_n2 = 1.0 / n2;
    let f = p.area0_sq * inv_n2 * inv_n2.sqrt();
    let tk = [c[0].dot(&n), c[1].dot(&n), c[2].dot(&n)];
    let b0 = &p.curvature0;
    let kap = amul([f * tk[0] - b0[0], f * tk[1] - b0[1], f * tk[2] - b0[2]]);
    let d3 = h * h * h / 12.0;
    let dk = dmul(kap);
    let mu = [d3 * dk[0], d3 * dk[1], d3 * dk[2]];
    let pk = atmul(mu);

    let psi = 0.5 * (eps[0] * sig[0] + eps[1] * sig[1] + eps[2] * sig[2])
        + 0.5 * (kap[0] * mu[0] + kap[1] * mu[1] + kap[2] * mu[2]);

    // V = Σ p_k v_k = f (Σ p_k c_k − 3 (Σ p_k t_k) n/|n|²).
    let cv = c[0] * pk[0] + c[1] * pk[1] + c[2] * pk[2];
    let tsum = pk[0] * tk[0] + pk[1] * tk[1] + pk[2] * tk[2];
    let vv = (cv - n * (3.0 * tsum * inv_n2)) * f;
    let fnv = n * f;

    grad[0] = u * (2.0 * s[0]) + w * s[2] + w.cross(&vv);
    grad[1] = w * (2.0 * s[1]) + u * s[2] + vv.cross(&u);
    grad[2] = fnv * pk[0];
    grad[3] = fnv * pk[1];
    grad[4] = fnv * pk[2];

    let Some(hb) = hess else {
        return psi;
    };

    // AᵀDA (symmetric): C_m = h/4 AᵀDA, C_b = h³/12 AᵀDA.
    let da: [[f64; 3]; 3] = {
        let col = |j: usize| dmul([a[0][j], a[1][j], a[2][j]]);
        let (c0, c1, c2) = (col(0), col(1), col(2));
        [
            [c0[0], c1[0], c2[0]],
            [c0[1], c1[1], c2[1]],
            [c0[2], c1[2], c2[2]],
        ]
    };
    let mut q3 = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in i..3 {
            let v = a[0][i] * da[0][j] + a[1][i] * da[1][j] + a[2][i] * da[2][j];
            q3[i][j] = v;
            q3[j][i] = v;
        }
    }
    let cm = |i: usize, j: usize| 0.25 * h * q3[i][j];
    let cb = |i: usize, j: usize| d3 * q3[i][j];

    // Membrane blocks: (2s₀I, s₂I, 2s₁I) + Xᵀ C_m X with ∂m/∂u = [2u, 0, w], ∂m/∂w = [0, 2w, u].
    let uu = outer(&u, &u);
    let uw = outer(&u, &w);
    let wu = uw.transpose();
    let ww = outer(&w, &w);
    let sym_uw = uw + wu;
    let mut h_uu = uu * (4.0 * cm(0, 0)) + sym_uw * (2.0 * cm(0, 2)) + ww * cm(2, 2);
    let mut h_uw = uu * (2.0 * cm(0, 2)) + uw * (4.0 * cm(0, 1)) + wu * cm(2, 2) + ww * (2.0 * cm(1, 2));
    let mut h_ww = ww * (4.0 * cm(1, 1)) + sym_uw * (2.0 * cm(1, 2)) + uu * cm(2, 2);
    for i in 0..3 {
        h_uu[(i, i)] += 2.0 * s[0];
        h_uw[(i, i)] += s[2];
        h_ww[(i, i)] += 2.0 * s[1];
    }

    // Bending: v_k, z_k = Σ_l C_b,kl v_l.
    let vk = [
        (c[0] - n * (3.0 * tk[0] * inv_n2)) * f,
        (c[1] - n * (3.0 * tk[1] * inv_n2)) * f,
        (c[2] - n * (3.0 * tk[2] * inv_n2)) * f,
    ];
    let zk = [
        vk[0] * cb(0, 0) + vk[1] * cb(0, 1) + vk[2] * cb(0, 2),
        vk[0] * cb(1, 0) + vk[1] * cb(1, 1) + vk[2] * cb(1, 2),
        vk[0] * cb(2, 0) + vk[1] * cb(2, 1) + vk[2] * cb(2, 2),
    ];
    // ∂²ψ_b/∂n² = Σ p_k ∂²b_k/∂n² + Σ_kl C_b,kl v_k v_lᵀ.
    let cvn = outer(&cv, &n);
    let nn = outer(&n, &n);
    let mut hnn = (cvn + cvn.transpose()) * (-3.0 * f * inv_n2)
        + nn * (15.0 * f * tsum * inv_n2 * inv_n2)
        + outer(&vk[0], &zk[0])
        + outer(&vk[1], &zk[1])
        + outer(&vk[2], &zk[2]);
    let diag = -3.0 * f * tsum * inv_n2;
    for i in 0..3 {
        hnn[(i, i)] += diag;
    }
    // ∂n/∂u = −[w]×, ∂n/∂w = [u]×; Hnn symmetric, so Hnn [x]× = −([x]× Hnn)ᵀ.
    let wh = cross_cols(&w, &hnn).transpose();
    let uh = cross_cols(&u, &hnn).transpose();
    h_uu += cross_cols(&w, &wh);
    h_ww += cross_cols(&u, &uh);
    // [w]× Hnn [u]× − [V]× (the bilinear δu × δw of n).
    h_uw -= cross_cols(&w, &uh) + skew(&vv);

    // ∂²ψ/∂n∂c_k = p_k G + z_k (f n)ᵀ, G = f (I − 3 n nᵀ/|n|²); then [w]× and −[u]× of it.
    let wn = w.cross(&n);
    let un = u.cross(&n);
    let k3 = 3.0 * f * inv_n2;
    let wg = skew(&w) * f - outer(&wn, &n) * k3;
    let ug = skew(&u) * f - outer(&un, &n) * k3;
    let nn_f2 = nn * (f * f);

    hb[0] = h_uu;
    hb[1] = h_uw;
    hb[5] = h_uw.transpose();
    hb[6] = h_ww;
    for k in 0..3 {
        let h_uc = wg * pk[k] + outer(&w.cross(&zk[k]), &fnv);
        let h_wc = -(ug * pk[k] + outer(&u.cross(&zk[k]), &fnv));
        hb[2 + k] = h_uc;
        hb[(2 + k) * 5] = h_uc.transpose();
        hb[5 + 2 + k] = h_wc;
        hb[(2 + k) * 5 + 1] = h_wc.transpose();
        for l in k..3 {
            let blk = nn_f2 * cb(k, l);
            hb[(2 + k) * 5 + 2 + l] = blk;
            hb[(2 + l) * 5 + 2 + k] = blk;
        }
    }
    psi
}

// ---------------------------------------------------------------------------------------
// Paths driven the way the element drives the fast path.
// ---------------------------------------------------------------------------------------

fn all_finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// `Q` with the hand kernel: same zeroing, accumulation and checks as `internal_force`.
fn hand_force<I: Interpolation>(term: &Term<I, Kirchhoff, 6>, q: &[f64], f: &mut [f64]) -> f64 {
    assert!(all_finite(q));
    f.fill(0.0);
    let den = term.density();
    let w = term.drive(q, f, None, |p, g, grad, h| hand_kernel(den, &p.point, g, grad, h));
    assert!(all_finite(f));
    w
}

/// `Q` and `K` with the hand kernel: same as `force_and_tangent`.
fn hand_force_tangent<I: Interpolation>(
    term: &Term<I, Kirchhoff, 6>,
    q: &[f64],
    f: &mut [f64],
    k: &mut [f64],
) -> f64 {
    assert!(all_finite(q));
    f.fill(0.0);
    k.fill(0.0);
    let den = term.density();
    let w = term.drive(q, f, Some(k), |p, g, grad, h| {
        hand_kernel(den, &p.point, g, grad, h)
    });
    mirror_upper_blocks(k, I::N_SHAPE);
    assert!(all_finite(f) && all_finite(k));
    w
}

/// The oracle's gradient-only analogue: first-order duals over all coordinates.
fn oracle_gradient<I: Interpolation>(el: &ThinPlate<I>, q: &[f64]) -> (f64, Vec<f64>)
where
    DualVec<f64, I::Dofs>: Scalar,
    DefaultAllocator: Allocator<I::Dofs>,
{
    let x: Vec<Vector3<DualVec<f64, I::Dofs>>> = q
        .chunks_exact(3)
        .enumerate()
        .map(|(j, c)| {
            let d = |a: usize| {
                DualVec::new(
                    c[a],
                    Derivative::derivative_generic(I::Dofs::name(), U1, 3 * j + a),
                )
            };
            Vector3::new(d(0), d(1), d(2))
        })
        .collect();
    let w = el.model().energy_generic(&x);
    let g = w.eps.unwrap_generic(I::Dofs::name(), U1);
    (w.re, g.iter().copied().collect())
}

// ---------------------------------------------------------------------------------------
// Fixture.
// ---------------------------------------------------------------------------------------

/// The mildly distorted flat reference quadrilateral.
fn reference_quad() -> BilinearQuad {
    BilinearQuad {
        corners: [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(LENGTH * 1.03, WIDTH * 0.02, 0.0),
            Vector3::new(LENGTH * 0.98, WIDTH * 1.04, 0.0),
            Vector3::new(-LENGTH * 0.02, WIDTH * 0.97, 0.0),
        ],
        half_thickness: 0.5 * THICKNESS,
    }
}

/// The reference map plus a smooth displacement of a few percent (in and out of plane).
struct Deformed(BilinearQuad);

impl Geometry for Deformed {
    fn point<D: Scalar>(&self, xi: [D; 3]) -> Vector3<D> {
        let (x, y) = (xi[0], xi[1]);
        let d = Vector3::new(
            (x * 0.7 + y * 0.3).sin() * (0.02 * LENGTH),
            (x * 0.4 - y * 0.6).cos() * (0.015 * WIDTH),
            (x * x * 0.5 + x * y * 0.3 - y * y * 0.4 + (y * 1.3).sin() * 0.2) * (0.04 * LENGTH),
        );
        self.0.point(xi) + d
    }
}

/// `max |a − b| / max |b|`.
fn rel_max_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let scale = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs())) / scale
}

fn fixture<I: Interpolation>(gauss: usize, thickness: f64) -> (ThinPlate<I>, Vec<f64>) {
    let half = [0.5 * LENGTH, 0.5 * WIDTH, 0.5 * thickness];
    let quad = BilinearQuad {
        half_thickness: 0.5 * thickness,
        ..reference_quad()
    };
    let q0 = nodal_coordinates::<I, _>(&quad, half);
    let q = nodal_coordinates::<I, _>(&Deformed(quad), half);
    let material = Elastic::new(YOUNG, POISSON, 0.0).expect("material");
    let el = thin_plate::<I>(
        material,
        thickness,
        LENGTH,
        WIDTH,
        q0,
        ThinPlateOptions::gauss(gauss),
    )
    .expect("thin plate element");
    (el, q)
}

fn combined_term<I: Interpolation>(el: &ThinPlate<I>) -> &Term<I, Kirchhoff, 6> {
    match el.model() {
        KirchhoffModel::Combined(t) => {
            let d = t.density();
            assert!(
                d.parts.membrane && d.parts.bending && d.curvature == CurvatureMeasure::Thesis,
                "the hand kernel implements membrane + bending with CurvatureMeasure::Thesis"
            );
            t
        }
        KirchhoffModel::Split(..) => panic!("{}: expected one combined Kirchhoff term", el.name()),
    }
}

/// Check hand kernel vs fast path, and fast path vs oracle, before timing anything.
fn verify<I: Interpolation>(label: &str, el: &ThinPlate<I>, q: &[f64])
where
    Dual2Vec<f64, I::Dofs>: Scalar,
    DualVec<f64, I::Dofs>: Scalar,
    DefaultAllocator: Allocator<U1, I::Dofs> + Allocator<I::Dofs, I::Dofs> + Allocator<I::Dofs>,
{
    let term = combined_term(el);
    let n = el.n_dof();
    let (mut f_fast, mut k_fast) = (vec![0.0; n], vec![0.0; n * n]);
    let w_fast = el
        .force_and_tangent(q, &mut f_fast, &mut k_fast)
        .expect("fast path");
    let mut f_fast_only = vec![0.0; n];
    el.internal_force(q, &mut f_fast_only).expect("fast path");
    let (mut f_hand, mut k_hand) = (vec![0.0; n], vec![0.0; n * n]);
    let w_hand = hand_force_tangent(term, q, &mut f_hand, &mut k_hand);
    let mut f_hand_only = vec![0.0; n];
    hand_force(term, q, &mut f_hand_only);
    // the element's point-by-point AD path (what the batched fast path replaces)
    let (mut f_pw, mut k_pw) = (vec![0.0; n], vec![0.0; n * n]);
    let w_pw = el.model().add_force_tangent_pointwise(q, &mut f_pw, &mut k_pw);
    mirror_upper_blocks(&mut k_pw, I::N_SHAPE);
    let (w_or, f_or, k_or) = oracle(el, q);
    let (w_org, f_org) = oracle_gradient(el, q);

    let checks = [
        ("hand W vs fast", (w_hand - w_fast).abs() / w_fast.abs()),
        ("hand Q vs fast", rel_max_diff(&f_hand, &f_fast)),
        ("hand K vs fast", rel_max_diff(&k_hand, &k_fast)),
        (
            "hand Q (force only) vs fast",
            rel_max_diff(&f_hand_only, &f_fast_only),
        ),
        ("fast W vs pointwise", (w_fast - w_pw).abs() / w_pw.abs()),
        ("fast Q vs pointwise", rel_max_diff(&f_fast, &f_pw)),
        ("fast K vs pointwise", rel_max_diff(&k_fast, &k_pw)),
        ("fast W vs oracle", (w_fast - w_or).abs() / w_or.abs()),
        ("fast Q vs oracle", rel_max_diff(&f_fast, &f_or)),
        ("fast K vs oracle", rel_max_diff(&k_fast, &k_or)),
        ("fast Q (force only) vs oracle", rel_max_diff(&f_fast_only, &f_or)),
        ("oracle gradient-only Q vs oracle", rel_max_diff(&f_org, &f_or)),
        (
            "oracle gradient-only W vs oracle",
            (w_org - w_or).abs() / w_or.abs(),
        ),
    ];
    let summary: Vec<String> = checks.iter().map(|(what, e)| format!("{what} {e:.1e}")).collect();
    eprintln!("verify {label}: W = {w_fast:.6e}; {}", summary.join(", "));
    for (what, e) in checks {
        assert!(
            e <= TOLERANCE,
            "{label}: {what} differ by {e:e} relative (max-abs difference over max-abs entry), \
             above the tolerance {TOLERANCE:e}"
        );
    }
}

// ---------------------------------------------------------------------------------------
// Benchmarks.
// ---------------------------------------------------------------------------------------

/// Seconds per call of `f`: the minimum over `rounds` of the mean over a batch of `iters`.
fn batch_time(f: &mut dyn FnMut(), iters: usize) -> f64 {
    let t = std::time::Instant::now();
    for _ in 0..iters {
        f();
    }
    t.elapsed().as_secs_f64() / iters as f64
}

/// An interleaved, load-robust summary printed before the criterion groups: each path is
/// timed in short batches, the paths alternating round by round, and the *minimum* batch
/// mean per path is reported (on a loaded machine, sequential criterion groups see
/// different load; the alternating minimum compares the paths under the same conditions).
fn interleaved_summary<I: Interpolation>(prefix: &str, el: &ThinPlate<I>, q: &[f64])
where
    Dual2Vec<f64, I::Dofs>: Scalar,
    DualVec<f64, I::Dofs>: Scalar,
    DefaultAllocator: Allocator<U1, I::Dofs> + Allocator<I::Dofs, I::Dofs> + Allocator<I::Dofs>,
{
    let term = combined_term(el);
    let n = el.n_dof();
    let mut f = vec![0.0; n];
    let mut k = vec![0.0; n * n];
    let mut best = [f64::INFINITY; 4];
    let target = 2e-3;
    let mut iters = [0usize; 4];
    for round in 0..40 {
        for (path, b) in best.iter_mut().enumerate() {
            let mut run = || match path {
                0 => {
                    black_box(el.internal_force(black_box(q), &mut f).unwrap());
                }
                1 => {
                    black_box(hand_force(term, black_box(q), &mut f));
                }
                2 => {
                    black_box(el.force_and_tangent(black_box(q), &mut f, &mut k).unwrap());
                }
                _ => {
                    black_box(hand_force_tangent(term, black_box(q), &mut f, &mut k));
                }
            };
            if round == 0 {
                let t1 = batch_time(&mut run, 20);
                iters[path] = ((target / t1) as usize).clamp(10, 100_000);
            }
            *b = b.min(batch_time(&mut run, iters[path]));
        }
    }
    let mut or = [f64::INFINITY; 2];
    for _ in 0..5 {
        or[0] = or[0].min(batch_time(
            &mut || drop(black_box(oracle_gradient(el, black_box(q)))),
            1,
        ));
        or[1] = or[1].min(batch_time(&mut || drop(black_box(oracle(el, black_box(q)))), 1));
    }
    let us = |t: f64| t * 1e6;
    eprintln!(
        "summary {prefix} (µs, interleaved min): Q fast {:.2} hand {:.2} oracle {:.1} fast/hand {:.2} oracle/fast {:.0} | \
         Q+K fast {:.2} hand {:.2} oracle {:.1} fast/hand {:.2} oracle/fast {:.0}",
        us(best[0]),
        us(best[1]),
        us(or[0]),
        best[0] / best[1],
        or[0] / best[0],
        us(best[2]),
        us(best[3]),
        us(or[1]),
        best[2] / best[3],
        or[1] / best[2],
    );
}

fn bench_element<I: Interpolation>(c: &mut Criterion, gauss: usize)
where
    Dual2Vec<f64, I::Dofs>: Scalar,
    DualVec<f64, I::Dofs>: Scalar,
    DefaultAllocator: Allocator<U1, I::Dofs> + Allocator<I::Dofs, I::Dofs> + Allocator<I::Dofs>,
{
    let prefix = format!("{}/gauss{gauss}", I::NAME);
    // With h = 0.01 the membrane part dominates Q and K by orders of magnitude; a thick
    // variant makes the bending part visible to the 1e-10 check as well.
    let (thick, q_thick) = fixture::<I>(gauss, THICK_CHECK);
    verify(&format!("{prefix} (h = {THICK_CHECK})"), &thick, &q_thick);
    let (el, q) = fixture::<I>(gauss, THICKNESS);
    verify(&prefix, &el, &q);
    interleaved_summary(&prefix, &el, &q);
    let term = combined_term(&el);
    let n = el.n_dof();
    let nv = term.kinematics().len();
    let mut f = vec![0.0; n];
    let mut k = vec![0.0; n * n];

    let mut group = c.benchmark_group(format!("{prefix}/fast"));
    group.bench_function("Q", |b| {
        b.iter(|| el.internal_force(black_box(&q), &mut f).unwrap())
    });
    group.bench_function("Q+K", |b| {
        b.iter(|| el.force_and_tangent(black_box(&q), &mut f, &mut k).unwrap())
    });
    group.finish();

    let mut group = c.benchmark_group(format!("{prefix}/hand"));
    group.bench_function("Q", |b| b.iter(|| hand_force(term, black_box(&q), &mut f)));
    group.bench_function("Q+K", |b| {
        b.iter(|| hand_force_tangent(term, black_box(&q), &mut f, &mut k))
    });
    group.finish();

    // Sub-steps: the kernels alone on precomputed kinematic vectors, and the accumulation
    // alone with precomputed derivatives.
    let qv = as_vectors(&q);
    let gs: Vec<Vec<Vector3<f64>>> = term
        .points()
        .iter()
        .map(|p| {
            let mut g = vec![Vector3::zeros(); nv];
            term.kinematic_vectors(p, &qv, &mut g);
            g
        })
        .collect();
    let mut grad = vec![Vector3::zeros(); nv];
    let mut hess = vec![Matrix3::zeros(); nv * nv];
    let (mut psis, mut grads, mut hesses) = (Vec::new(), Vec::new(), Vec::new());
    for (p, g) in term.points().iter().zip(&gs) {
        psis.push(term.density_derivatives(p, g, &mut grad, Some(&mut hess)));
        grads.push(grad.clone());
        hesses.push(hess.clone());
    }
    let den = term.density();
    let mut group = c.benchmark_group(format!("{prefix}/kernel"));
    group.bench_function("ad", |b| {
        b.iter(|| {
            let mut e = 0.0;
            for (p, g) in term.points().iter().zip(&gs) {
                e += term.density_derivatives(p, black_box(g), &mut grad, Some(&mut hess));
                black_box((&mut grad, &mut hess));
            }
            e
        })
    });
    group.bench_function("hand", |b| {
        b.iter(|| {
            let mut e = 0.0;
            for (p, g) in term.points().iter().zip(&gs) {
                e += hand_kernel(den, &p.point, black_box(g), &mut grad, Some(&mut hess));
                black_box((&mut grad, &mut hess));
            }
            e
        })
    });
    group.bench_function("ad-grad", |b| {
        b.iter(|| {
            let mut e = 0.0;
            for (p, g) in term.points().iter().zip(&gs) {
                e += term.density_derivatives(p, black_box(g), &mut grad, None);
                black_box(&mut grad);
            }
            e
        })
    });
    group.bench_function("hand-grad", |b| {
        b.iter(|| {
            let mut e = 0.0;
            for (p, g) in term.points().iter().zip(&gs) {
                e += hand_kernel(den, &p.point, black_box(g), &mut grad, None);
                black_box(&mut grad);
            }
            e
        })
    });
    group.finish();

    let mut group = c.benchmark_group(format!("{prefix}/drive"));
    group.bench_function("null/Q", |b| {
        b.iter(|| {
            f.fill(0.0);
            let mut idx = 0;
            term.drive(black_box(&q), &mut f, None, |_, _, gr, _| {
                gr.copy_from_slice(&grads[idx]);
                idx += 1;
                psis[idx - 1]
            })
        })
    });
    group.bench_function("null/Q+K", |b| {
        b.iter(|| {
            f.fill(0.0);
            k.fill(0.0);
            let mut idx = 0;
            let e = term.drive(black_box(&q), &mut f, Some(&mut k), |_, _, gr, h| {
                gr.copy_from_slice(&grads[idx]);
                if let Some(h) = h {
                    h.copy_from_slice(&hesses[idx]);
                }
                idx += 1;
                psis[idx - 1]
            });
            mirror_upper_blocks(&mut k, I::N_SHAPE);
            e
        })
    });
    group.finish();

    let mut group = c.benchmark_group(format!("{prefix}/oracle"));
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_millis(1500));
    group.bench_function("Q", |b| b.iter(|| oracle_gradient(&el, black_box(&q))));
    group.bench_function("Q+K", |b| b.iter(|| oracle(&el, black_box(&q))));
    group.finish();
}

/// `ANCF_BENCH_PROFILE=<path>` (`kernel`, `kernel-grad`, `qk`, `q`, `hand-qk`): run only
/// that path of Thin36C1 with 3×3 Gauss in a loop for ~5 s, for a profiler.
fn profile(path: &str) {
    let (el, q) = fixture::<Thin36C1>(3, THICKNESS);
    let term = combined_term(&el);
    let n = el.n_dof();
    let nv = term.kinematics().len();
    let (mut f, mut k) = (vec![0.0; n], vec![0.0; n * n]);
    let qv = as_vectors(&q);
    let gs: Vec<Vec<Vector3<f64>>> = term
        .points()
        .iter()
        .map(|p| {
            let mut g = vec![Vector3::zeros(); nv];
            term.kinematic_vectors(p, &qv, &mut g);
            g
        })
        .collect();
    let mut grad = vec![Vector3::zeros(); nv];
    let mut hess = vec![Matrix3::zeros(); nv * nv];
    let t = std::time::Instant::now();
    let mut calls = 0u64;
    while t.elapsed().as_secs_f64() < 5.0 {
        for _ in 0..100 {
            match path {
                "kernel" | "kernel-grad" => {
                    for (p, g) in term.points().iter().zip(&gs) {
                        let h = (path == "kernel").then_some(&mut hess[..]);
                        black_box(term.density_derivatives(p, black_box(g), &mut grad, h));
                    }
                }
                "q" => drop(black_box(el.internal_force(black_box(&q), &mut f))),
                "hand-qk" => drop(black_box(hand_force_tangent(term, black_box(&q), &mut f, &mut k))),
                _ => drop(black_box(el.force_and_tangent(black_box(&q), &mut f, &mut k))),
            }
            calls += 1;
        }
    }
    eprintln!(
        "profile {path}: {:.3} µs per call",
        t.elapsed().as_secs_f64() * 1e6 / calls as f64
    );
}

fn benches(c: &mut Criterion) {
    if let Ok(path) = std::env::var("ANCF_BENCH_PROFILE") {
        profile(&path);
        return;
    }
    for gauss in [3, 5] {
        bench_element::<Thin48C1>(c, gauss);
        bench_element::<Thin36C1>(c, gauss);
        bench_element::<Thin36C0>(c, gauss);
    }
}

criterion_group! {
    name = element_kernels;
    config = Criterion::default()
        .sample_size(20)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_millis(1000));
    targets = benches
}
criterion_main!(element_kernels);
