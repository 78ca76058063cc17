//! Zero-energy modes of the shear and thickness deformable shells (thesis Section 18.1)
//! and the thin small-deformation case of benchmark B5 (thesis Section 19.1, Table 4).
//!
//! The modes are the eigenvalues of the tangent `K` at the reference state below
//! `1e-8 · max |λ|` (nalgebra `SymmetricEigen` on the dense matrix).

use ancf_core::element::Element;
use ancf_core::geometry::{nodal_coordinates, BilinearQuad};
use ancf_core::interpolation::Interpolation;
use ancf_core::material::Elastic;
use ancf_core::mesh::QuadMesh;
use ancf_core::nalgebra::{DMatrix, SymmetricEigen, Vector3};
use ancf_elements::shell::{shell, Remedy, ShellOptions};
use ancf_elements::{Shell4, Shell8, Shell8Q, Shell9};
use ancf_tests::scenes::{scene_with, solve_scene};

const H: f64 = 0.05;

fn material() -> Elastic {
    Elastic::new(2.1e11, 0.3, 7800.0).unwrap()
}

/// An element on the flat rectangle `[x0, x0 + l] × [y0, y0 + w]`.
fn element<I: Interpolation>(x0: f64, y0: f64, l: f64, w: f64, remedy: Remedy) -> Box<dyn Element> {
    let g = BilinearQuad {
        corners: [
            Vector3::new(x0, y0, 0.0),
            Vector3::new(x0 + l, y0, 0.0),
            Vector3::new(x0 + l, y0 + w, 0.0),
            Vector3::new(x0, y0 + w, 0.0),
        ],
        half_thickness: 0.5 * H,
    };
    let q0 = nodal_coordinates::<I, _>(&g, [0.5 * l, 0.5 * w, 0.5 * H]);
    Box::new(shell::<I>(material(), H, l, w, q0, ShellOptions::from(remedy)).unwrap())
}

fn zero_modes(k: DMatrix<f64>) -> usize {
    let eig = SymmetricEigen::new(k);
    let max = eig.eigenvalues.amax();
    eig.eigenvalues.iter().filter(|l| l.abs() < 1e-8 * max).count()
}

fn tangent(el: &dyn Element) -> DMatrix<f64> {
    let n = el.n_dof();
    let mut f = vec![0.0; n];
    let mut k = vec![0.0; n * n];
    el.force_and_tangent(el.reference_coordinates(), &mut f, &mut k)
        .unwrap();
    DMatrix::from_row_slice(n, n, &k)
}

/// Zero-energy modes of one 1.0 × 0.8 element.
fn single<I: Interpolation>(remedy: Remedy) -> usize {
    zero_modes(tangent(element::<I>(0.0, 0.0, 1.0, 0.8, remedy).as_ref()))
}

/// Zero-energy modes of a 2 × 2 mesh of 0.5 × 0.4 elements, assembled by hand.
fn mesh2x2<I: Interpolation>(remedy: Remedy) -> usize {
    let nodes = I::N_NODES;
    let mesh = match nodes {
        4 => QuadMesh::rectangle(1.0, 0.8, 2, 2),
        8 => QuadMesh::rectangle_quadratic(1.0, 0.8, 2, 2, false),
        _ => QuadMesh::rectangle_quadratic(1.0, 0.8, 2, 2, true),
    };
    let nf = I::N_SHAPE / I::N_NODES;
    let n = 3 * nf * mesh.nodes.len();
    let mut k = DMatrix::zeros(n, n);
    for e in 0..mesh.quads.len() {
        let c = mesh.nodes[mesh.quads[e][0]];
        let el = element::<I>(c[0], c[1], 0.5, 0.4, remedy);
        let ke = tangent(el.as_ref());
        let en = mesh.nodes_of(e);
        let global = |a: usize| {
            let shape = a / 3;
            let d = I::DOFS[shape];
            3 * (nf * en[d.node] + shape % nf) + a % 3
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
    assert_eq!(single::<Shell4>(Remedy::Unmodified), 6);
    assert_eq!(single::<Shell8>(Remedy::Unmodified), 6);
    assert_eq!(single::<Shell9>(Remedy::Unmodified), 6);
    // The midplane energy (eq. 17.49) samples the field at z = 0, where the r_zz
    // coordinates do not enter r_z: 3 × 8 = 24 further zero modes.
    assert_eq!(single::<Shell8Q>(Remedy::Unmodified), 6 + 24);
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
///   2 more (transverse hourglass).
#[test]
fn reduced_integration_modes_are_as_measured() {
    assert_eq!(single::<Shell8>(Remedy::RiMembrane), 7);
    assert_eq!(single::<Shell8>(Remedy::RiMembraneShear), 7);
    assert_eq!(single::<Shell8>(Remedy::AnsShear), 7);
    assert_eq!(mesh2x2::<Shell8>(Remedy::RiMembrane), 6);
    assert_eq!(mesh2x2::<Shell8>(Remedy::RiMembraneShear), 6);
    assert_eq!(mesh2x2::<Shell8>(Remedy::AnsShear), 6);
    assert_eq!(single::<Shell9>(Remedy::RiMembrane), 9);
    assert_eq!(single::<Shell9>(Remedy::RiMembraneShear), 10);
    assert_eq!(mesh2x2::<Shell9>(Remedy::RiMembraneShear), 10);
    assert_eq!(single::<Shell4>(Remedy::RiMembrane), 8);
    assert_eq!(single::<Shell4>(Remedy::RiMembraneShear), 10);
}

#[test]
fn fully_integrated_meshes_have_only_the_rigid_modes() {
    assert_eq!(mesh2x2::<Shell4>(Remedy::Unmodified), 6);
    assert_eq!(mesh2x2::<Shell8>(Remedy::Unmodified), 6);
    assert_eq!(mesh2x2::<Shell9>(Remedy::Unmodified), 6);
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
