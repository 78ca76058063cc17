//! Constitutive checks, density by density: the small-strain stiffness of every energy
//! density equals the textbook one, for random materials (proptest).
//!
//! References (closed forms, derived here independently of `Elastic`'s moduli by
//! inverting the textbook compliance, e.g. Timoshenko & Goodier, thesis eq. 6.19 and 17.49):
//!
//! * plane stress `D_ps = S⁻¹`, `S = 1/E [[1, −ν, 0], [−ν, 1, 0], [0, 0, 2(1 + ν)]]`
//!   (Voigt `[ε₁₁, ε₂₂, γ₁₂]`); membrane `A = h D_ps`, bending `D = h³/12 D_ps`;
//! * transverse shear `G h κ`, `κ = 5/6`, `G = 1/S₃₃` (the inverse shear compliance
//!   `2(1 + ν)/E`); thickness stiffness `E h`;
//! * 3-D Hooke `C = S⁻¹` with the 6 × 6 isotropic compliance (Voigt
//!   `[E₁₁, E₂₂, E₃₃, 2E₁₂, 2E₁₃, 2E₂₃]`) for Saint Venant–Kirchhoff; the decoupled law by
//!   its definition (`D_ps` in the layer, `G κ` for the transverse shears, `E` for `E₃₃`).
//!
//! Two ways, both exact (no tolerance beyond round-off, 1e-10 relative):
//!
//! * **Density Hessians** (Kirchhoff thin plate and its membrane part, the midplane shell
//!   density with each of its parts, the ANS shear and ANS thickness densities): the
//!   density's Hessian with respect to the strains at the reference, by hyper-dual numbers
//!   through `Density::density`; the invariants are written as functions of the strains
//!   by the definitions of the strain measures (Green–Lagrange `r_α·r_β = R_α·R_β + 2E_αβ`,
//!   the curvature of eq. 6.21), not by the code's maps.
//! * **Element energies under homogeneous deformation** (every midplane shell variant and
//!   remedy, every continuum variant, law, ANS and EAS space): a flat rectangular element
//!   deformed by a random homogeneous `F`, whose Green–Lagrange strain `E = ½(FᵀF − I)` is
//!   constant, stores exactly `W = ½ εᵀ C ε · V` (the densities are quadratic in `E`; the
//!   quadrature of a constant is exact; the EAS parameters condense to zero because every
//!   space satisfies the patch condition `∫ G dV = 0`). This checks the whole chain, the
//!   strain maps, rules and the condensation included.

use ancf_core::density::Density;
use ancf_core::element::Element;
use ancf_core::geometry::{nodal_coordinates, BilinearQuad, Geometry};
use ancf_core::interpolation::Interpolation;
use ancf_core::material::Elastic;
use ancf_core::nalgebra::{Matrix3, Matrix6, Vector3};
use ancf_core::num_dual::{DualNum, HyperDual64};
use ancf_core::scalar::Scalar;
use ancf_elements::continuum::{continuum, ContinuumLaw, ContinuumOptions, EasSpace};
use ancf_elements::kirchhoff::{CurvatureMeasure, Kirchhoff, KirchhoffMembrane, Parts};
use ancf_elements::shell::{
    shell, AnsShear, AnsThickness, Remedy, ShearTyingScheme, ShellMidplane, ShellOptions, ShellParts,
};
use ancf_elements::{Shell4, Shell8, Shell8Q, Shell9, ShellFp48};
use proptest::prelude::*;

/// The shear correction factor of the midplane energy (thesis eq. 17.55).
const KAPPA: f64 = 5.0 / 6.0;

/// Plane-stress stiffness, the inverse of the textbook compliance (Voigt `[ε₁₁, ε₂₂, γ₁₂]`).
fn plane_stress(e: f64, nu: f64) -> Matrix3<f64> {
    let s = Matrix3::new(1.0, -nu, 0.0, -nu, 1.0, 0.0, 0.0, 0.0, 2.0 * (1.0 + nu)) / e;
    s.try_inverse().unwrap()
}

/// The shear modulus as the inverse shear compliance `γ = 2(1 + ν) τ / E`.
fn shear_modulus(e: f64, nu: f64) -> f64 {
    1.0 / (2.0 * (1.0 + nu) / e)
}

/// 3-D isotropic Hooke tensor, the inverse of the compliance (Voigt
/// `[E₁₁, E₂₂, E₃₃, 2E₁₂, 2E₁₃, 2E₂₃]`).
fn hooke(e: f64, nu: f64) -> Matrix6<f64> {
    let mut s = Matrix6::zeros();
    for i in 0..3 {
        for j in 0..3 {
            s[(i, j)] = if i == j { 1.0 / e } else { -nu / e };
        }
        s[(3 + i, 3 + i)] = 2.0 * (1.0 + nu) / e;
    }
    s.try_inverse().unwrap()
}

/// Hessian of `f` at `x` by hyper-dual numbers (one evaluation per pair).
fn hessian<const N: usize>(f: impl Fn(&[HyperDual64; N]) -> HyperDual64, x: [f64; N]) -> [[f64; N]; N] {
    let mut h = [[0.0; N]; N];
    for (i, row) in h.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            let args: [HyperDual64; N] = std::array::from_fn(|k| {
                HyperDual64::new(
                    x[k],
                    if k == i { 1.0 } else { 0.0 },
                    if k == j { 1.0 } else { 0.0 },
                    0.0,
                )
            });
            *v = f(&args).eps1eps2;
        }
    }
    h
}

/// `max |a − b| / max |b|`, with the expected matrix given by a closure over indices.
fn check_matrix<const N: usize>(
    what: &str,
    got: &[[f64; N]; N],
    expected: impl Fn(usize, usize) -> f64,
) -> Result<(), TestCaseError> {
    let scale = (0..N)
        .flat_map(|i| (0..N).map(move |j| (i, j)))
        .fold(0.0f64, |m, (i, j)| m.max(expected(i, j).abs()));
    for (i, row) in got.iter().enumerate() {
        for (j, &g) in row.iter().enumerate() {
            let e = expected(i, j);
            prop_assert!(
                (g - e).abs() <= 1e-10 * scale,
                "{what}: entry ({i}, {j}) = {g:.10e}, textbook {e:.10e}"
            );
        }
    }
    Ok(())
}

fn material() -> impl Strategy<Value = (Elastic, f64)> {
    (1e6f64..3e11, 0.0f64..0.49, 1e-3f64..0.3)
        .prop_map(|(e, nu, h)| (Elastic::new(e, nu, 1000.0).unwrap(), h))
}

/// Block-diagonal textbook stiffness from blocks `(offset, matrix)`.
fn block(blocks: &[(usize, Vec<Vec<f64>>)]) -> impl Fn(usize, usize) -> f64 + '_ {
    move |i, j| {
        for (o, b) in blocks {
            let n = b.len();
            if (*o..o + n).contains(&i) && (*o..o + n).contains(&j) {
                return b[i - o][j - o];
            }
        }
        0.0
    }
}

fn rows3(m: Matrix3<f64>, s: f64) -> Vec<Vec<f64>> {
    (0..3).map(|i| (0..3).map(|j| s * m[(i, j)]).collect()).collect()
}

fn diag(v: &[f64]) -> Vec<Vec<f64>> {
    (0..v.len())
        .map(|i| (0..v.len()).map(|j| if i == j { v[i] } else { 0.0 }).collect())
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    /// Kirchhoff thin plate (eq. 6.18–6.21), both curvature measures: Hessian in
    /// `[ε₁₁, ε₂₂, γ₁₂, κ₁₁, κ₂₂, 2κ₁₂]` at the flat reference is `diag(h D_ps, h³/12 D_ps)`;
    /// the membrane-only density gives `h D_ps`.
    #[test]
    fn kirchhoff_density_has_the_textbook_stiffness((m, h) in material()) {
        let d = plane_stress(m.young, m.poisson);
        let g0 = [Vector3::x(), Vector3::y(), Vector3::zeros(), Vector3::zeros(), Vector3::zeros()];
        for curvature in [CurvatureMeasure::Thesis, CurvatureMeasure::UnitNormal] {
            let k = Kirchhoff { material: m, thickness: h, curvature, parts: Parts { membrane: true, bending: true } };
            let p = k.prepare([0.1, -0.3, 0.0], &g0).unwrap().point;
            // Invariants of the strains: r_α·r_β = δ_αβ + 2E_αβ; r_αβ·(r_x × r_y) = b_αβ |n|^p
            // with b = κ and |n|² the metric determinant (p = 3 for eq. 6.21 with |n₀| = 1,
            // p = 1 for the unit normal).
            let power = match curvature { CurvatureMeasure::Thesis => 1.5, CurvatureMeasure::UnitNormal => 0.5 };
            let hess = hessian::<6>(|e| {
                let metric = [e[0] * 2.0 + 1.0, e[1] * 2.0 + 1.0, e[2]];
                let n_sq = metric[0] * metric[1] - metric[2] * metric[2];
                let s = n_sq.powf(power);
                let inv = [metric[0], metric[1], metric[2], e[3] * s, e[4] * s, e[5] * 0.5 * s];
                k.density(&inv, &p)
            }, [0.0; 6]);
            check_matrix(&format!("kirchhoff {curvature:?}"), &hess, block(&[(0, rows3(d, h)), (3, rows3(d, h * h * h / 12.0))]))?;
        }
        let km = KirchhoffMembrane { material: m, thickness: h };
        let p = km.prepare([0.0; 3], &g0[..2]).unwrap().point;
        let hess = hessian::<3>(|e| km.density(&[e[0] * 2.0 + 1.0, e[1] * 2.0 + 1.0, e[2]], &p), [0.0; 3]);
        check_matrix("kirchhoff membrane", &hess, block(&[(0, rows3(d, h))]))?;
    }

    /// The midplane shell density (eq. 17.49), all parts and each part alone: Hessian in
    /// `[ε₁₁, ε₂₂, γ₁₂, γ₁, γ₂, ε_zz, κ₁₁, κ₂₂, 2κ₁₂]` is
    /// `diag(h D_ps, κ G h I₂, E h, h³/12 D_ps)` (the parts present).
    #[test]
    fn midplane_shell_density_has_the_textbook_stiffness((m, h) in material()) {
        let d = plane_stress(m.young, m.poisson);
        let g = shear_modulus(m.young, m.poisson);
        let g0 = [Vector3::x(), Vector3::y(), Vector3::z(), Vector3::zeros(), Vector3::zeros()];
        let one = |membrane, shear, thickness, bending| ShellParts { membrane, shear, thickness, bending };
        for parts in [
            ShellParts::ALL,
            one(true, false, false, false),
            one(false, true, false, false),
            one(false, false, true, false),
            one(false, false, false, true),
        ] {
            let density = ShellMidplane { material: m, thickness: h, parts };
            let p = density.prepare([0.2, 0.4, 0.0], &g0).unwrap().point;
            // The density's arguments are the Cartesian strains with tensor shears E₁₂, K₁₂.
            let hess = hessian::<9>(|e| {
                let args: [HyperDual64; 9] = std::array::from_fn(|k| {
                    let v = if k == 2 || k == 8 { e[k] * 0.5 } else { e[k] };
                    v + p.strain0[k]
                });
                density.density(&args, &p)
            }, [0.0; 9]);
            let z3 = Matrix3::zeros();
            let pick = |on: bool, v: Matrix3<f64>| if on { v } else { z3 };
            let blocks = [
                (0, rows3(pick(parts.membrane, d), h)),
                (3, diag(&[if parts.shear { KAPPA * g * h } else { 0.0 }; 2])),
                (5, diag(&[if parts.thickness { m.young * h } else { 0.0 }])),
                (6, rows3(pick(parts.bending, d), h * h * h / 12.0)),
            ];
            check_matrix(&format!("midplane {parts:?}"), &hess, block(&blocks))?;
        }
    }

    /// The ANS transverse shear density (MITC8 and MITC9): on a flat unit-slope reference the
    /// assumed covariant shears are the engineering shears, Hessian `κ G h I₂`.
    #[test]
    fn ans_shear_density_has_the_textbook_stiffness((m, h) in material(), xi in -1.0f64..1.0, eta in -1.0f64..1.0) {
        let g = shear_modulus(m.young, m.poisson);
        let mut g0 = Vec::new();
        for _ in 0..6 {
            g0.extend([Vector3::x(), Vector3::z()]);
        }
        for _ in 0..6 {
            g0.extend([Vector3::y(), Vector3::z()]);
        }
        g0.extend([Vector3::x(), Vector3::y(), Vector3::z()]);
        for scheme in [ShearTyingScheme::Mitc8, ShearTyingScheme::Mitc9] {
            let density = AnsShear { material: m, thickness: h, scheme };
            let prepared = density.prepare([xi, eta, 0.0], &g0).unwrap();
            let p = prepared.point;
            let hess = hessian::<2>(|e| density.density(&[e[0] + p.gamma0[0], e[1] + p.gamma0[1]], &p), [0.0; 2]);
            check_matrix(&format!("ans shear {scheme:?}"), &hess, block(&[(0, diag(&[KAPPA * g * h; 2]))]))?;
        }
    }

    /// The ANS thickness density: `(r_z·r_z)^ANS = (R_z·R_z)^ANS (1 + 2ε_zz)`, Hessian `E h`.
    #[test]
    fn ans_thickness_density_has_the_textbook_stiffness((m, h) in material(), xi in -1.0f64..1.0, eta in -1.0f64..1.0) {
        fn check<I: Interpolation>(m: Elastic, h: f64, xi: [f64; 3]) -> Result<(), TestCaseError> {
            let density = AnsThickness::new::<I>(m, h).unwrap();
            let n = density.kinematics().len();
            let p = density.prepare(xi, &vec![Vector3::z(); n]).unwrap().point;
            let hess = hessian::<1>(|e| density.density(&[(e[0] * 2.0 + 1.0) * p.rzz0], &p), [0.0]);
            check_matrix(&format!("ans thickness {}", I::NAME), &hess, block(&[(0, diag(&[m.young * h]))]))
        }
        check::<Shell4>(m, h, [xi, eta, 0.0])?;
        check::<Shell8>(m, h, [xi, eta, 0.0])?;
        check::<Shell9>(m, h, [xi, eta, 0.0])?;
    }
}

/// A flat rectangle `[0, L] × [0, W]` (thickness `h`) deformed by the homogeneous `F`.
struct Homogeneous {
    reference: BilinearQuad,
    f: Matrix3<f64>,
}

impl Geometry for Homogeneous {
    fn point<D: Scalar>(&self, xi: [D; 3]) -> Vector3<D> {
        let x = self.reference.point(xi);
        let f = self.f.map(D::from);
        f * x
    }
}

const SIZE: (f64, f64) = (1.3, 0.7);

fn deformation() -> impl Strategy<Value = Matrix3<f64>> {
    (prop::array::uniform9(-1.0f64..1.0), 1e-4f64..0.05)
        .prop_map(|(a, s)| Matrix3::identity() + Matrix3::from_row_slice(&a) * s)
}

/// Green–Lagrange strain in Voigt order `[E₁₁, E₂₂, E₃₃, 2E₁₂, 2E₁₃, 2E₂₃]`.
fn green_lagrange(f: &Matrix3<f64>) -> [f64; 6] {
    let e = (f.transpose() * f - Matrix3::identity()) * 0.5;
    [
        e[(0, 0)],
        e[(1, 1)],
        e[(2, 2)],
        2.0 * e[(0, 1)],
        2.0 * e[(0, 2)],
        2.0 * e[(1, 2)],
    ]
}

/// Reference and deformed coordinates of the rectangle for interpolation `I`.
fn coordinates<I: Interpolation>(h: f64, f: &Matrix3<f64>) -> (Vec<f64>, Vec<f64>) {
    let reference = BilinearQuad::rectangle(SIZE.0, SIZE.1, h);
    let half = [0.5 * SIZE.0, 0.5 * SIZE.1, 0.5 * h];
    let q0 = nodal_coordinates::<I, _>(&reference, half);
    let q = nodal_coordinates::<I, _>(&Homogeneous { reference, f: *f }, half);
    (q0, q)
}

/// The decoupled energy per unit volume: plane stress, `κ G` shears, `E` thickness.
fn decoupled_density(m: &Elastic, e: &[f64; 6]) -> f64 {
    let d = plane_stress(m.young, m.poisson);
    let ep = Vector3::new(e[0], e[1], e[3]);
    let g = shear_modulus(m.young, m.poisson);
    0.5 * ep.dot(&(d * ep)) + 0.5 * KAPPA * g * (e[4] * e[4] + e[5] * e[5]) + 0.5 * m.young * e[2] * e[2]
}

/// `|W − W_textbook| ≤ 1e-10 W_textbook`, with a floor `1e-24 E V` (round-off of strains
/// of order 1e-16 when `F` shrinks to a rotation).
/// Every variant is checked and every failing one reported (not only the first).
fn check_energy(what: &str, w: f64, expected: f64, floor: f64, failures: &mut Vec<String>) {
    if (w - expected).abs() > 1e-10 * expected.abs() + floor || w.is_nan() {
        failures.push(format!(
            "{what}: W = {w:.12e}, textbook ½ εᵀCε V = {expected:.12e} (ratio {:.9})",
            w / expected
        ));
    }
}

fn shell_energies<I: Interpolation>(
    m: Elastic,
    h: f64,
    f: &Matrix3<f64>,
    failures: &mut Vec<String>,
) -> usize {
    let (q0, q) = coordinates::<I>(h, f);
    // A homogeneous F has no curvature change (r_zx = r_zy = 0): the textbook energy is
    // the membrane, transverse shear and thickness parts of eq. 17.49 (per unit area × h).
    let expected = decoupled_density(&m, &green_lagrange(f)) * h * SIZE.0 * SIZE.1;
    let mut built = 0;
    for remedy in Remedy::ALL {
        for thickness_ans in [false, true] {
            let options = ShellOptions {
                remedy,
                thickness_ans,
            };
            let Ok(element) = shell::<I>(m, h, SIZE.0, SIZE.1, q0.clone(), options) else {
                continue;
            };
            built += 1;
            let w = Element::energy(&element, &q).unwrap();
            check_energy(
                &format!("{} {}", I::NAME, options.name()),
                w,
                expected,
                1e-24 * m.young * h * SIZE.0 * SIZE.1,
                failures,
            );
        }
    }
    built
}

fn continuum_energies<I: Interpolation>(
    m: Elastic,
    h: f64,
    f: &Matrix3<f64>,
    failures: &mut Vec<String>,
) -> usize {
    let (q0, q) = coordinates::<I>(h, f);
    let e = green_lagrange(f);
    let ev = ancf_core::nalgebra::Vector6::from_row_slice(&e);
    let volume = h * SIZE.0 * SIZE.1;
    let mut built = 0;
    for law in [ContinuumLaw::Svk, ContinuumLaw::Decoupled] {
        let expected = match law {
            ContinuumLaw::Svk => 0.5 * ev.dot(&(hooke(m.young, m.poisson) * ev)) * volume,
            ContinuumLaw::Decoupled => decoupled_density(&m, &e) * volume,
        };
        for ans_shear in [false, true] {
            for thickness_ans in [false, true] {
                for eas in [
                    EasSpace::NONE,
                    EasSpace::THICKNESS_LINEAR,
                    EasSpace::YAMASHITA5,
                    EasSpace::SOLID_SHELL9,
                ] {
                    let options = ContinuumOptions::new(law, ans_shear, thickness_ans, eas);
                    // The 9-parameter thickness space needs the 3 × 3 in-plane rule of the
                    // quadratic elements: on the 4-node element (2 × 2) its condensation
                    // matrix is singular (the builder refuses it, naming the space).
                    if eas == EasSpace::SOLID_SHELL9 && I::NAME == <Shell4 as Interpolation>::NAME {
                        continue;
                    }
                    let Ok(element) = continuum::<I>(m, h, SIZE.0, SIZE.1, q0.clone(), options) else {
                        continue;
                    };
                    built += 1;
                    let w = element.energy(&q).unwrap();
                    check_energy(
                        &format!("{} {}", I::NAME, options.name()),
                        w,
                        expected,
                        1e-24 * m.young * volume,
                        failures,
                    );
                }
            }
        }
    }
    built
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]

    /// Every midplane shell variant (4/8/9-node, every remedy, with and without the
    /// thickness ANS) stores `A h (½ ε_mᵀ D_ps ε_m + ½ κ G γᵀγ + ½ E ε_zz²)` under a
    /// homogeneous deformation.
    #[test]
    fn shell_elements_store_the_textbook_energy((m, h) in material(), f in deformation()) {
        let h = h.min(0.1);
        let mut failures = Vec::new();
        let built = shell_energies::<Shell4>(m, h, &f, &mut failures)
            + shell_energies::<Shell8>(m, h, &f, &mut failures)
            + shell_energies::<Shell9>(m, h, &f, &mut failures);
        prop_assert!(failures.is_empty(), "{} of {built} variants:\n{}", failures.len(), failures.join("\n"));
        // 4-node: 3 RI remedies (ANS shear needs 8/9 nodes); 8/9-node: all 5; × thickness ANS.
        prop_assert!(built >= 2 * (3 + 5 + 5), "only {built} variants built");
    }

    /// Every continuum variant (4/8/9-node, 8-node with r_zz, fully parameterized; both
    /// laws; ANS shear and thickness; every EAS space) stores `½ EᵀCE V` with the 3-D Hooke
    /// tensor (SVK) or the decoupled law.
    #[test]
    fn continuum_elements_store_the_textbook_energy((m, h) in material(), f in deformation()) {
        let h = h.min(0.1);
        let mut failures = Vec::new();
        let built = continuum_energies::<Shell4>(m, h, &f, &mut failures)
            + continuum_energies::<Shell8>(m, h, &f, &mut failures)
            + continuum_energies::<Shell9>(m, h, &f, &mut failures)
            + continuum_energies::<Shell8Q>(m, h, &f, &mut failures)
            + continuum_energies::<ShellFp48>(m, h, &f, &mut failures);
        prop_assert!(failures.is_empty(), "{} of {built} variants:\n{}", failures.len(), failures.join("\n"));
        prop_assert!(built >= 2 * 4 * 5, "only {built} variants built");
    }
}
