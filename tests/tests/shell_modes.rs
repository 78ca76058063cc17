//! Zero-energy modes of the shear and thickness deformable shells (thesis Section 18.1)
//! and the thin small-deformation case of benchmark B5 (thesis Section 19.1, Table 4).
//!
//! The modes are the eigenvalues of the tangent `K` at the reference state below
//! `1e-8 · max |λ|` (nalgebra `SymmetricEigen` on the dense matrix), with the coordinates
//! scaled to lengths (see [`tangent`]). Both the midplane energy (eq. 17.49) and the
//! continuum energy (`ancf_elements::continuum`, condensed EAS tangent) are covered.

use ancf_core::element::Element;
use ancf_core::geometry::{nodal_coordinates, BilinearQuad};
use ancf_core::interpolation::Interpolation;
use ancf_core::material::Elastic;
use ancf_core::mesh::QuadMesh;
use ancf_core::nalgebra::{DMatrix, SymmetricEigen, Vector3};
use ancf_elements::continuum::{continuum, ContinuumLaw, ContinuumOptions, EasSpace};
use ancf_elements::shell::{shell, Remedy, ShellOptions};
use ancf_elements::{Shell4, Shell8, Shell8Q, Shell9, ShellFp48};
use ancf_tests::scenes::{scene_with, solve_scene};

const H: f64 = 0.05;

fn material() -> Elastic {
    Elastic::new(2.1e11, 0.3, 7800.0).unwrap()
}

/// Builds an element on a flat bilinear reference of nominal size `L × W`.
type Builder = dyn Fn(&BilinearQuad, f64, f64) -> Box<dyn Element>;

/// An element on the flat rectangle `[x0, x0 + l] × [y0, y0 + w]`.
fn element(x0: f64, y0: f64, l: f64, w: f64, make: &Builder) -> Box<dyn Element> {
    let g = BilinearQuad {
        corners: [
            Vector3::new(x0, y0, 0.0),
            Vector3::new(x0 + l, y0, 0.0),
            Vector3::new(x0 + l, y0 + w, 0.0),
            Vector3::new(x0, y0 + w, 0.0),
        ],
        half_thickness: 0.5 * H,
    };
    make(&g, l, w)
}

/// The midplane-energy shell (eq. 17.49) of interpolation `I` with a remedy.
fn midplane<I: Interpolation>(remedy: Remedy) -> Box<Builder> {
    Box::new(move |g, l, w| {
        let q0 = nodal_coordinates::<I, _>(g, [0.5 * l, 0.5 * w, 0.5 * H]);
        Box::new(shell::<I>(material(), H, l, w, q0, ShellOptions::from(remedy)).unwrap())
    })
}

/// The continuum-energy shell of interpolation `I`.
fn solid<I: Interpolation>(options: ContinuumOptions) -> Box<Builder> {
    Box::new(move |g, l, w| {
        let q0 = nodal_coordinates::<I, _>(g, [0.5 * l, 0.5 * w, 0.5 * H]);
        continuum::<I>(material(), H, l, w, q0, options).unwrap()
    })
}

fn zero_modes(k: DMatrix<f64>) -> usize {
    let eig = SymmetricEigen::new(k);
    let max = eig.eigenvalues.amax();
    eig.eigenvalues.iter().filter(|l| l.abs() < 1e-8 * max).count()
}

/// The tangent at the reference in coordinates of length units: each nodal vector times
/// `(L/2)^dx (W/2)^dy (h/2)^dz` (the slope along the reference coordinate, e.g.
/// `∂r/∂ξ = (L/2) r_x`), i.e. `D⁻¹ K D⁻¹`. A congruence keeps the number of zero eigenvalues
/// (Sylvester's law of inertia), and the scaling makes the threshold independent of the
/// units of the slopes: unscaled, the stiffness of the `r_zz` coordinates (which enter the
/// strains with the factor `z ≤ h/2`) puts the smallest deformation mode of the continuum
/// 8-node `r_zz` mesh at 2e-8 of the largest eigenvalue, next to the threshold; scaled, every
/// deformation mode of every element here is ≥ 1e-6 and every rigid one ≤ 1e-16.
fn tangent(el: &dyn Element) -> DMatrix<f64> {
    let n = el.n_dof();
    let mut f = vec![0.0; n];
    let mut k = vec![0.0; n * n];
    el.force_and_tangent(el.reference_coordinates(), &mut f, &mut k)
        .unwrap();
    let half = el.half_extents();
    let scale: Vec<f64> = el
        .dofs()
        .iter()
        .flat_map(|d| {
            let f = d.functional;
            let s = half[0].powi(f.dx as i32) * half[1].powi(f.dy as i32) * half[2].powi(f.dz as i32);
            [s; 3]
        })
        .collect();
    DMatrix::from_fn(n, n, |a, b| k[a * n + b] / (scale[a] * scale[b]))
}

/// Zero-energy modes of one 1.0 × 0.8 element.
fn single(make: Box<Builder>) -> usize {
    zero_modes(tangent(element(0.0, 0.0, 1.0, 0.8, &*make).as_ref()))
}

/// Zero-energy modes of a 2 × 2 mesh of 0.5 × 0.4 elements, assembled by hand. The nodal
/// vectors of an element are node-major with the same functionals at every node (true of
/// every interpolation here); all elements come from the same flat geometry, so the
/// shared nodal vectors agree (also the in-plane slopes `r_x, r_y` of the fully
/// parameterized element: the mesh is rectangular).
fn mesh2x2(make: Box<Builder>) -> usize {
    let probe = element(0.0, 0.0, 0.5, 0.4, &*make);
    let mesh = match probe.n_nodes() {
        4 => QuadMesh::rectangle(1.0, 0.8, 2, 2),
        8 => QuadMesh::rectangle_quadratic(1.0, 0.8, 2, 2, false),
        _ => QuadMesh::rectangle_quadratic(1.0, 0.8, 2, 2, true),
    };
    let nf = probe.dofs().len() / probe.n_nodes();
    let n = 3 * nf * mesh.nodes.len();
    let mut k = DMatrix::zeros(n, n);
    for e in 0..mesh.quads.len() {
        let c = mesh.nodes[mesh.quads[e][0]];
        let el = element(c[0], c[1], 0.5, 0.4, &*make);
        let ke = tangent(el.as_ref());
        let en = mesh.nodes_of(e);
        let dofs = el.dofs();
        let global = |a: usize| {
            let shape = a / 3;
            3 * (nf * en[dofs[shape].node] + shape % nf) + a % 3
        };
        for a in 0..el.n_dof() {
            for b in 0..el.n_dof() {
                k[(global(a), global(b))] += ke[(a, b)];
            }
        }
    }
    zero_modes(k)
}

#[test]
fn fully_integrated_elements_have_only_the_rigid_modes() {
    assert_eq!(single(midplane::<Shell4>(Remedy::Unmodified)), 6);
    assert_eq!(single(midplane::<Shell8>(Remedy::Unmodified)), 6);
    assert_eq!(single(midplane::<Shell9>(Remedy::Unmodified)), 6);
    // The midplane energy (eq. 17.49) samples the field at z = 0, where the r_zz
    // coordinates do not enter r_z: 3 × 8 = 24 further zero modes.
    assert_eq!(single(midplane::<Shell8Q>(Remedy::Unmodified)), 6 + 24);
}

/// The counts measured with the reduced (one order lower) rules, thesis Section 18.1:
///
/// * 8-node, 2×2 on the membrane (also with 2×2 or ANS shear): one extra mode, the
///   non-communicating mechanism of the serendipity element [101, 48]; it is gone on a
///   2×2 mesh, which has exactly the 6 rigid modes;
/// * 9-node, 2×2 on the membrane: 3 extra modes, with 2×2 shear too: 4; they
///   communicate, a 2×2 mesh keeps all 4 (the spurious mechanisms that made the thesis
///   prefer the 8-node topology);
/// * 4-node, 1×1 on the membrane: the 2 in-plane hourglass modes, with 1×1 shear too
///   2 more (transverse hourglass);
/// * 9-node RI ε_m + MITC9 γ_t: the 3 spurious modes are those of the reduced membrane
///   rule (the same 9 as RI ε_m alone), and they communicate: still 9 on the 2 × 2 mesh.
///   The MITC9 shear itself adds none (`ans-shear-full`: 6).

#[test]
fn reduced_integration_modes_are_as_measured() {
    assert_eq!(single(midplane::<Shell8>(Remedy::RiMembrane)), 7);
    assert_eq!(single(midplane::<Shell8>(Remedy::RiMembraneShear)), 7);
    assert_eq!(single(midplane::<Shell8>(Remedy::AnsShear)), 7);
    assert_eq!(mesh2x2(midplane::<Shell8>(Remedy::RiMembrane)), 6);
    assert_eq!(mesh2x2(midplane::<Shell8>(Remedy::RiMembraneShear)), 6);
    assert_eq!(mesh2x2(midplane::<Shell8>(Remedy::AnsShear)), 6);
    assert_eq!(single(midplane::<Shell9>(Remedy::RiMembrane)), 9);
    assert_eq!(single(midplane::<Shell9>(Remedy::RiMembraneShear)), 10);
    assert_eq!(mesh2x2(midplane::<Shell9>(Remedy::RiMembraneShear)), 10);
    assert_eq!(single(midplane::<Shell9>(Remedy::AnsShear)), 9);
    assert_eq!(mesh2x2(midplane::<Shell9>(Remedy::AnsShear)), 9);
    // With the full membrane rule MITC9 has only the rigid modes.
    assert_eq!(single(midplane::<Shell9>(Remedy::AnsShearFull)), 6);
    assert_eq!(mesh2x2(midplane::<Shell9>(Remedy::AnsShearFull)), 6);
    assert_eq!(single(midplane::<Shell8>(Remedy::AnsShearFull)), 6);
    assert_eq!(single(midplane::<Shell4>(Remedy::RiMembrane)), 8);
    assert_eq!(single(midplane::<Shell4>(Remedy::RiMembraneShear)), 10);
}

#[test]
fn fully_integrated_meshes_have_only_the_rigid_modes() {
    assert_eq!(mesh2x2(midplane::<Shell4>(Remedy::Unmodified)), 6);
    assert_eq!(mesh2x2(midplane::<Shell8>(Remedy::Unmodified)), 6);
    assert_eq!(mesh2x2(midplane::<Shell9>(Remedy::Unmodified)), 6);
}

/// The continuum-energy variants: the peer-equivalent ones (thesis Section 17, Chrono's
/// `ChElementShellANCF_3423/3443/3833`) and the remedies offered for the 4-, 8- and
/// 9-node elements, each with its default (full) rule: in-plane nodes per side (4 for the
/// quartic fully parameterized element), 2 through the thickness.
fn continuum_variants() -> Vec<(&'static str, Box<Builder>)> {
    use ContinuumLaw::{Decoupled, Svk};
    let (solid_shell9, thickness_linear, yamashita5) = (
        EasSpace::SOLID_SHELL9,
        EasSpace::THICKNESS_LINEAR,
        EasSpace::YAMASHITA5,
    );
    let none = EasSpace::NONE;
    vec![
        // 3423-like: Dvorkin–Bathe shear, corner-tied thickness strain, 5-parameter EAS, 2×2×2.
        (
            "shell4 ans-shear + ans-thickness + eas-yamashita5",
            solid::<Shell4>(ContinuumOptions::new(Svk, true, true, yamashita5)),
        ),
        // 3443-like: fully parameterized 4-node, 4×4×2.
        (
            "fp48",
            solid::<ShellFp48>(ContinuumOptions::new(Svk, false, false, none)),
        ),
        // 3833-like: 8-node r, r_z, r_zz, 3×3×2.
        (
            "shell8q",
            solid::<Shell8Q>(ContinuumOptions::new(Svk, false, false, none)),
        ),
        (
            "shell4",
            solid::<Shell4>(ContinuumOptions::new(Svk, false, false, none)),
        ),
        (
            "shell4 eas-thickness-linear",
            solid::<Shell4>(ContinuumOptions::new(Svk, false, false, thickness_linear)),
        ),
        (
            "shell8",
            solid::<Shell8>(ContinuumOptions::new(Svk, false, false, none)),
        ),
        (
            "shell8 ans-shear + ans-thickness + eas-solid-shell9",
            solid::<Shell8>(ContinuumOptions::new(Svk, true, true, solid_shell9)),
        ),
        (
            "shell9",
            solid::<Shell9>(ContinuumOptions::new(Svk, false, false, none)),
        ),
        (
            "shell9 ans-thickness + eas-solid-shell9",
            solid::<Shell9>(ContinuumOptions::new(Svk, false, true, solid_shell9)),
        ),
        (
            "shell9 ans-shear (MITC9) + ans-thickness + eas-solid-shell9",
            solid::<Shell9>(ContinuumOptions::new(Svk, true, true, solid_shell9)),
        ),
        (
            "shell8 decoupled",
            solid::<Shell8>(ContinuumOptions::new(Decoupled, false, false, none)),
        ),
        (
            "fp48 eas-thickness-linear",
            solid::<ShellFp48>(ContinuumOptions::new(Svk, false, false, thickness_linear)),
        ),
    ]
}

/// Every continuum variant has exactly the 6 rigid modes, on one element and on a 2 × 2
/// mesh (the fully parameterized element's in-plane slopes shared at the nodes). With the
/// coordinates scaled to lengths the gap is wide: the rigid eigenvalues are ≤ 1e-16 of the
/// largest, the smallest deformation mode ≥ 1e-6 (measured). The full in-plane rule
/// integrates every strain exactly enough; the ANS tyings (Dvorkin–Bathe, MITC8, nodal
/// thickness strain) and the EAS spaces (condensed with a positive definite `H`) add no
/// mechanism: unlike the midplane 8-node element with the reduced membrane rule (7 modes
/// above), the continuum MITC8 variant keeps the full 3×3 rule for the membrane strains.
#[test]
fn continuum_variants_have_only_the_rigid_modes() {
    for (name, make) in continuum_variants() {
        assert_eq!(single(make), 6, "{name}, one element");
    }
}

#[test]
fn continuum_meshes_have_only_the_rigid_modes() {
    for (name, make) in continuum_variants() {
        assert_eq!(mesh2x2(make), 6, "{name}, 2 × 2 mesh");
    }
}

#[test]
fn b5_thin_small_deformation_matches_s8r() {
    // Thesis Table 4, thin SD: Abaqus S8R on 50 × 50 gives −2.5637e-3 m.
    let file = scene_with("b5-thin-sd.toml", &[]);
    let r = solve_scene(&file);
    assert!(r.converged, "{:?}", r.error);
    let w = r.points["ne"].displacement[2];
    eprintln!("B5 thin SD, shell8 ri-membrane-shear 8x8: {w:e}");
    assert!((w / -2.5637e-3 - 1.0).abs() < 0.01, "w = {w:e}");
}
