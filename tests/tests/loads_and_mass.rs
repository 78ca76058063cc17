//! Mass matrices and external loads of every element family against closed forms
//! (thesis eq. 6.13, `Q_f = ∫ Nᵀ F`, `M = ρ ∫ Nᵀ N dV`):
//!
//! * the translational mass `Σ_{I,J position} m_IJ = ρ V = ρ h A` (the position shape
//!   functions sum to one: rigid translations), exact on straight-sided flat references
//!   (A by the shoelace formula), 1e-12 relative;
//! * the scalar mass matrix is symmetric and positive definite (Cholesky);
//! * gravity sums on the positions to the weight `ρ V g`, a uniform surface load to
//!   `p A`, a uniform edge load to `p ℓ` with `ℓ` the edge length (1e-12 relative);
//!
//! for the midplane shells (`shell`), every continuum variant (`continuum`), and, for the
//! edge loads, the thin plates (their mass, gravity and surface loads: `thin_mass.rs`).

use ancf_core::element::{Edge, Element, ElementLoad};
use ancf_core::geometry::{nodal_coordinates, BilinearQuad};
use ancf_core::interpolation::Interpolation;
use ancf_core::material::Elastic;
use ancf_core::nalgebra::{DMatrix, Vector3};
use ancf_elements::continuum::{continuum, ContinuumOptions, EasSpace};
use ancf_elements::shell::{shell, ShellOptions};
use ancf_elements::{
    thin_plate, Shell4, Shell8, Shell8Q, Shell9, ShellFp48, Thin36C0, Thin36C1, Thin48C1, ThinPlateOptions,
};

const RHO: f64 = 7800.0;
const H: f64 = 0.02;

/// A rectangle and a distorted (straight-sided) quadrilateral, tilted out of the xy plane.
fn references() -> Vec<[Vector3<f64>; 4]> {
    let tilt = ancf_core::nalgebra::Rotation3::from_euler_angles(0.3, -0.2, 0.5);
    let rect = [[0.0, 0.0], [1.2, 0.0], [1.2, 0.7], [0.0, 0.7]];
    let quad = [[0.0, 0.0], [1.1, 0.1], [1.0, 0.9], [-0.1, 1.0]];
    [rect, quad]
        .iter()
        .map(|c| std::array::from_fn(|k| tilt * Vector3::new(c[k][0], c[k][1], 0.0)))
        .collect()
}

/// Area by the shoelace formula in the plane of the quadrilateral.
fn area(c: &[Vector3<f64>; 4]) -> f64 {
    0.5 * ((c[1] - c[0]).cross(&(c[2] - c[0])).norm() + (c[2] - c[0]).cross(&(c[3] - c[0])).norm())
}

fn size(c: &[Vector3<f64>; 4]) -> (f64, f64) {
    (
        0.5 * ((c[1] - c[0]).norm() + (c[2] - c[3]).norm()),
        0.5 * ((c[3] - c[0]).norm() + (c[2] - c[1]).norm()),
    )
}

/// Edges with their end corners.
const EDGES: [(Edge, usize, usize); 4] = [
    (Edge::South, 0, 1),
    (Edge::East, 1, 2),
    (Edge::North, 3, 2),
    (Edge::West, 0, 3),
];

/// The position (value) shape functions of `I`.
fn positions<I: Interpolation>() -> Vec<usize> {
    (0..I::N_SHAPE)
        .filter(|&i| {
            let f = I::DOFS[i].functional;
            f.dx + f.dy + f.dz == 0
        })
        .collect()
}

/// Resultant of a generalized force on the positions.
fn resultant<I: Interpolation>(f: &[f64]) -> Vector3<f64> {
    positions::<I>()
        .iter()
        .map(|&i| Vector3::new(f[3 * i], f[3 * i + 1], f[3 * i + 2]))
        .sum()
}

fn close(what: &str, got: Vector3<f64>, expected: Vector3<f64>) {
    assert!(
        (got - expected).norm() <= 1e-12 * expected.norm(),
        "{what}: {got:?}, closed form {expected:?}"
    );
}

/// Edge loads sum to load × edge length.
fn edge_loads<I: Interpolation>(el: &dyn Element, corners: &[Vector3<f64>; 4]) {
    let p = Vector3::new(0.3, -1.7, 2.9);
    for (edge, a, b) in EDGES {
        let f = el.generalized_force(&ElementLoad::Edge {
            edge,
            force_per_length: p,
        });
        let length = (corners[b] - corners[a]).norm();
        close(
            &format!("{} {edge:?} edge load", el.name()),
            resultant::<I>(&f),
            p * length,
        );
    }
}

/// Mass, positive definiteness, gravity, surface and edge loads of one element.
fn check_element<I: Interpolation>(el: &dyn Element, corners: &[Vector3<f64>; 4]) {
    let name = el.name().to_string();
    let m = el.scalar_mass_matrix(RHO);
    let ns = I::N_SHAPE;
    let a = area(corners);
    let pos = positions::<I>();
    let total: f64 = pos
        .iter()
        .map(|&i| pos.iter().map(|&j| m[i * ns + j]).sum::<f64>())
        .sum();
    let mass = RHO * H * a;
    assert!(
        (total - mass).abs() <= 1e-12 * mass,
        "{name}: Σm = {total}, ρhA = {mass}"
    );
    let mm = DMatrix::from_row_slice(ns, ns, &m);
    assert!(
        (&mm - mm.transpose()).amax() <= 1e-15 * mm.amax(),
        "{name}: mass not symmetric"
    );
    assert!(
        mm.cholesky().is_some(),
        "{name}: mass matrix not positive definite"
    );
    let g = Vector3::new(1.0, -2.0, -9.81);
    let f = el.generalized_force(&ElementLoad::Gravity {
        acceleration: g,
        density: RHO,
    });
    close(&format!("{name} gravity"), resultant::<I>(&f), g * mass);
    let p = Vector3::new(-0.4, 1.1, 2.0);
    let f = el.generalized_force(&ElementLoad::Surface { force_per_area: p });
    close(&format!("{name} surface load"), resultant::<I>(&f), p * a);
    edge_loads::<I>(el, corners);
}

fn material() -> Elastic {
    Elastic::new(2.1e11, 0.3, RHO).unwrap()
}

fn shells<I: Interpolation>() {
    for corners in references() {
        let (l, w) = size(&corners);
        let q0 = nodal_coordinates::<I, _>(
            &BilinearQuad {
                corners,
                half_thickness: 0.5 * H,
            },
            [0.5 * l, 0.5 * w, 0.5 * H],
        );
        let el = shell::<I>(material(), H, l, w, q0, ShellOptions::default()).unwrap();
        check_element::<I>(&el, &corners);
    }
}

fn continua<I: Interpolation>(eas: EasSpace) {
    for corners in references() {
        let (l, w) = size(&corners);
        let q0 = nodal_coordinates::<I, _>(
            &BilinearQuad {
                corners,
                half_thickness: 0.5 * H,
            },
            [0.5 * l, 0.5 * w, 0.5 * H],
        );
        let options = ContinuumOptions {
            eas,
            ..Default::default()
        };
        let el = continuum::<I>(material(), H, l, w, q0, options).unwrap();
        check_element::<I>(el.as_ref(), &corners);
    }
}

#[test]
fn shell_mass_and_loads_match_closed_forms() {
    shells::<Shell4>();
    shells::<Shell8>();
    shells::<Shell9>();
}

#[test]
fn continuum_mass_and_loads_match_closed_forms() {
    continua::<Shell4>(EasSpace::YAMASHITA5);
    continua::<Shell8>(EasSpace::SOLID_SHELL9);
    continua::<Shell9>(EasSpace::NONE);
    continua::<Shell8Q>(EasSpace::NONE);
    continua::<ShellFp48>(EasSpace::THICKNESS_LINEAR);
}

fn thin_edges<I: Interpolation>() {
    // The thin elements take their slopes along the element axes: flat references in the
    // xy plane (a rectangle and a parallelogram-free distorted quad, as in thin_mass.rs).
    for c in [
        [[0.0, 0.0], [1.2, 0.0], [1.2, 0.7], [0.0, 0.7]],
        [[0.0, 0.0], [1.1, 0.1], [1.0, 0.9], [-0.1, 1.0]],
    ] {
        let corners: [Vector3<f64>; 4] = std::array::from_fn(|k| Vector3::new(c[k][0], c[k][1], 0.0));
        let (l, w) = size(&corners);
        let q0 = nodal_coordinates::<I, _>(
            &BilinearQuad {
                corners,
                half_thickness: 0.0,
            },
            [0.5 * l, 0.5 * w, 0.5 * H],
        );
        let el = thin_plate::<I>(material(), H, l, w, q0, ThinPlateOptions::default()).unwrap();
        edge_loads::<I>(&el, &corners);
    }
}

#[test]
fn thin_edge_loads_sum_to_load_times_length() {
    thin_edges::<Thin48C1>();
    thin_edges::<Thin36C1>();
    thin_edges::<Thin36C0>();
}
