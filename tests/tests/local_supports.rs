//! Supports in a local frame (issue 12, Done-when 6; `ancf_core::local_supports`):
//!
//! * a quarter model of a cylindrical roof with two symmetry planes — the mid-section
//!   `x = L/2` and a plane through the axis at 25° from the vertical, a skew plane — gives
//!   the full model's nonlinear solution to 1e-8 relative at every common node;
//! * a simply supported plate rotated by an arbitrary rigid rotation `Q`, with its rollers
//!   fixed in the rotated frame and its load rotated, gives `Q` times the original
//!   displacement field (every nodal vector) to 1e-8 relative, nonlinear static.
//!
//! Both are exact statements about the continuous and the discrete problem (the reflection
//! and the rotation map the mesh onto itself and the energies are objective), so the only
//! error is the solver's tolerance and round-off: the Newton tolerances are tightened to
//! 1e-10 (residual) and 1e-12 (increment).

use ancf::run::solve;
use ancf::scene::SceneFile;
use ancf_core::interpolation::Functional;
use ancf_core::local_supports::LocalFrame;
use ancf_core::material::Elastic;
use ancf_core::mesh::QuadMesh;
use ancf_core::model::{Model, ModelBuilder};
use ancf_core::nalgebra::{Rotation3, Vector3};
use ancf_core::system::StaticSystem;
use ancf_elements::registry::{ReferenceElement, Registry};
use std::path::Path;

/// The symmetry plane's angle from the `z` axis (degrees).
const THETA0: f64 = 25.0;

/// A Scordelis–Lo-like roof (R = 25, L = 50, 80° opening, h = 0.25, E = 4.32e8, ν = 0,
/// rigid diaphragms at both ends, free straight edges; MacNeal & Harder 1985) turned by
/// `THETA0` about its axis, under a uniform load of 1350 per unit area along the turned
/// vertical (fifteen times the benchmark's, so the response is nonlinear). The full roof spans
/// `φ ∈ [θ₀ − 40°, θ₀ + 40°]`, `x ∈ [0, 50]`; the quarter `φ ∈ [θ₀, θ₀ + 40°]`, `x ∈ [0, 25]`
/// with symmetry planes at `x = 25` and `φ = θ₀`.
fn roof(variant: &str, full: bool, n: usize) -> String {
    let t = THETA0.to_radians();
    let (length, start, nx) = if full {
        (50.0, THETA0 - 40.0, 2 * n)
    } else {
        (25.0, THETA0, n)
    };
    let extra = if full {
        // The axial rigid motion: u_x = 0 on the mid-section by symmetry, so holding it at
        // the two free-edge mid-points costs no reaction.
        "[[support]]\nat = \"arc-start-mid\"\nkinds = [\"r\"]\ncomponents = [\"x\"]\n\n\
         [[support]]\nat = \"arc-end-mid\"\nkinds = [\"r\"]\ncomponents = [\"x\"]\n\n\
         [[support]]\nat = \"axial-end\"\nkinds = [\"r\"]\ncomponents = [\"y\", \"z\"]\n"
            .to_string()
    } else {
        format!(
            "[[support]]\nat = \"axial-end\"\nkinds = [\"all\"]\nnormal = [1.0, 0.0, 0.0]\n\n\
             [[support]]\nat = \"arc-start\"\nkinds = [\"all\"]\nnormal = [0.0, {}, {}]\n",
            t.cos(),
            -t.sin()
        )
    };
    format!(
        r#"
[geometry]
kind = "cylinder"
radius = 25.0
length = {length}
angle_start = {start}
angle_end = {end}
thickness = 0.25

[mesh]
nx = {nx}
ny = {nx}

[element]
variant = "{variant}"

[material]
young = 4.32e8
poisson = 0.0

[[support]]
at = "axial-start"
kinds = ["r"]
components = ["y", "z"]

{extra}
[[load]]
kind = "surface"
force_per_area = [0.0, {fy}, {fz}]

[analysis.newton]
residual_tolerance = 1e-10
increment_tolerance = 1e-12

[output]
points = ["axial-start-arc-end"]
vtu = false
"#,
        end = THETA0 + 40.0,
        fy = -1350.0 * t.sin(),
        fz = -1350.0 * t.cos(),
    )
}

/// Solve a roof; the parameters `(x, φ)` and the displacement of every node's `r`.
fn solve_roof(variant: &str, full: bool, n: usize) -> Vec<([f64; 2], Vector3<f64>)> {
    let file =
        SceneFile::parse(Path::new("roof.toml"), roof(variant, full, n)).unwrap_or_else(|e| panic!("{e}"));
    let built = file.build().unwrap_or_else(|e| panic!("{e}"));
    let (result, q) = solve(&file, &built, 0.0, None);
    assert!(result.converged, "{variant} full = {full}: {:?}", result.error);
    let model = &built.model;
    let q0 = model.reference_coordinates();
    (0..built.mesh.nodes.len())
        .filter_map(|node| {
            let r = model.node_position(&q, node)?;
            let r0 = model.node_position(q0, node)?;
            Some((built.mesh.nodes[node], r - r0))
        })
        .collect()
}

#[test]
fn quarter_roof_with_a_skew_symmetry_plane_matches_the_full_roof() {
    for (variant, n) in [("shell9", 2), ("thin48-c1", 3)] {
        let full = solve_roof(variant, true, n);
        let quarter = solve_roof(variant, false, n);
        let scale = full.iter().fold(0.0f64, |m, (_, u)| m.max(u.norm()));
        let mut worst = 0.0f64;
        for (p, u) in &quarter {
            let (_, uf) = full
                .iter()
                .find(|(pf, _)| (pf[0] - p[0]).abs() < 1e-9 && (pf[1] - p[1]).abs() < 1e-9)
                .unwrap_or_else(|| panic!("{variant}: no full-model node at {p:?}"));
            worst = worst.max((u - uf).norm() / scale);
        }
        println!(
            "{variant}: {} common nodes, largest displacement {scale:.4e}, largest difference {worst:.2e} relative",
            quarter.len()
        );
        // Nonlinear: the largest displacement is several times the thickness.
        assert!(scale > 0.5, "{variant}: displacement {scale:.3e} is not large");
        assert!(
            worst <= 1e-8,
            "{variant}: quarter differs from full by {worst:.3e} relative"
        );
    }
}

/// A simply supported square plate (1 × 1, h = 0.01, E = 1e7, ν = 0.3) on `n × n` elements of
/// `variant`, rotated by `rotation`: rollers hold the normal component of `r` (and, for the
/// thin elements, of the slope along each edge) on all four edges, the corner `sw` holds
/// `r` in the plane and `se` its `y`, and a centre load of 2 N acts along the normal (about
/// two thicknesses of deflection: membrane action makes it nonlinear). With `in_frame` the
/// supports are given in the frame of the rotated axes (`ModelBuilder::fix_in_frame`),
/// else as global components (only meaningful for the identity).
fn rotated_plate(variant: &str, n: usize, rotation: &Rotation3<f64>, in_frame: bool) -> (Model, QuadMesh) {
    let registry = Registry::standard();
    let v = registry.get(variant).unwrap_or_else(|e| panic!("{e}"));
    let xs: Vec<f64> = (0..=n).map(|i| i as f64 / n as f64).collect();
    let mesh = QuadMesh::tensor(&xs, &xs).with_layout(v.nodes()).unwrap();
    let material = Elastic::new(1e7, 0.3, 0.0).unwrap();
    let q = |x: [f64; 2]| rotation * Vector3::new(x[0], x[1], 0.0);
    let mut b = ModelBuilder::new();
    for p in &mesh.nodes {
        b.add_node(q(*p).into());
    }
    for (e, quad) in mesh.quads.iter().enumerate() {
        let map = ancf_core::geometry::BilinearQuad {
            corners: quad.map(|c| q(mesh.nodes[c])),
            half_thickness: 0.005,
        };
        let reference = ReferenceElement {
            map: &map,
            material,
            section: None,
        };
        let element = registry
            .build(variant, serde_json::json!({}), &reference)
            .unwrap_or_else(|e| panic!("{e}"));
        b.add_element(element, mesh.nodes_of(e));
    }
    let m = rotation.matrix();
    let frame = LocalFrame::new([0, 1, 2].map(|a| [m[(0, a)], m[(1, a)], m[(2, a)]])).unwrap();
    let mut hold = |node: usize, f: Functional, comps: [bool; 3]| {
        if in_frame {
            b.fix_in_frame(node, f, &frame, comps)
        } else {
            b.fix(node, f, comps)
        }
    };
    let thin = v.has_in_plane_slopes();
    let z = [false, false, true];
    for (edge, along) in [
        ("west", (0, 1, 0)),
        ("east", (0, 1, 0)),
        ("south", (1, 0, 0)),
        ("north", (1, 0, 0)),
    ] {
        for &node in &mesh.node_sets[edge] {
            hold(node, Functional::new(0, 0, 0), z);
            if thin {
                hold(node, Functional::new(along.0, along.1, along.2), z);
            }
        }
    }
    hold(mesh.points["sw"], Functional::new(0, 0, 0), [true, true, false]);
    hold(mesh.points["se"], Functional::new(0, 0, 0), [false, true, false]);
    b.add_nodal_force(mesh.points["center"], rotation * Vector3::new(0.0, 0.0, -2.0));
    (b.build().unwrap_or_else(|e| panic!("{e}")), mesh)
}

fn solve_model(model: &Model) -> Vec<f64> {
    let options = ancf_solvers::NewtonOptions {
        residual_tolerance: 1e-10,
        increment_tolerance: 1e-12,
        ..Default::default()
    };
    let s = ancf_solvers::solve_static(model, &options, None).unwrap_or_else(|e| panic!("{e}"));
    model.coordinates(&s.unknowns)
}

#[test]
fn rotated_plate_with_rotated_supports_gives_the_rotated_displacement_field() {
    let rotation = Rotation3::from_axis_angle(
        &ancf_core::nalgebra::Unit::new_normalize(Vector3::new(0.3, -0.8, 0.52)),
        2.1,
    );
    for variant in ["shell9", "thin48-c1"] {
        let (plain, mesh) = rotated_plate(variant, 4, &Rotation3::identity(), false);
        let (turned, _) = rotated_plate(variant, 4, &rotation, true);
        assert!(turned.n_unknowns() == plain.n_unknowns());
        let (q, qr) = (solve_model(&plain), solve_model(&turned));
        let (q0, qr0) = (plain.reference_coordinates(), turned.reference_coordinates());
        assert_eq!(plain.nodal_vectors(), turned.nodal_vectors());
        let mut scale = [0.0f64; 2];
        let mut worst = [0.0f64; 2];
        for (v, nv) in plain.nodal_vectors().iter().enumerate() {
            let g = |x: &[f64]| Vector3::new(x[3 * v], x[3 * v + 1], x[3 * v + 2]);
            let expected = rotation * (g(&q) - g(q0));
            let got = g(&qr) - g(qr0);
            let k = usize::from(nv.functional != (0, 0, 0));
            scale[k] = scale[k].max(expected.norm());
            worst[k] = worst[k].max((got - expected).norm());
        }
        let rel = [worst[0] / scale[0], worst[1] / scale[1]];
        let w = -(g_center(&plain, &q, &mesh) - g_center(&plain, q0, &mesh)).z;
        println!(
            "{variant}: centre deflection {w:.5e}; position field differs by {:.2e}, slopes by {:.2e} relative",
            rel[0], rel[1]
        );
        assert!(w > 0.015, "{variant}: deflection {w:.3e} is not nonlinear");
        assert!(rel[0] <= 1e-8 && rel[1] <= 1e-8, "{variant}: {rel:?}");
    }
}

fn g_center(model: &Model, q: &[f64], mesh: &QuadMesh) -> Vector3<f64> {
    model.node_position(q, mesh.points["center"]).unwrap()
}

fn scene_error(text: &str) -> String {
    match SceneFile::parse(Path::new("t.toml"), text.to_string()).and_then(|f| f.build()) {
        Ok(_) => panic!("the scene builds"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn bad_local_supports_say_why() {
    let quarter = roof("shell9", false, 2);
    // A frame that is not orthonormal.
    let e = scene_error(&quarter.replace(
        "normal = [1.0, 0.0, 0.0]",
        "frame = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.1], [0.0, 0.0, 1.0]]",
    ));
    assert!(e.contains("support[1].frame") && e.contains("orthonormal"), "{e}");
    // Components with a symmetry plane.
    let e = scene_error(&quarter.replace(
        "normal = [1.0, 0.0, 0.0]",
        "normal = [1.0, 0.0, 0.0]\ncomponents = [\"x\"]",
    ));
    assert!(e.contains("components does not apply to a symmetry plane"), "{e}");
    let e = scene_error(&quarter.replace("normal = [1.0, 0.0, 0.0]", "normal = [0.0, 0.0, 0.0]"));
    assert!(e.contains("non-zero"), "{e}");
    // A plane that is not a symmetry plane of the mesh at those nodes: the director r_z
    // of the arc-start edge is neither in a plane of normal (0, 1, 1) nor normal to it.
    let e = scene_error(&quarter.replace("normal = [1.0, 0.0, 0.0]", "normal = [0.0, 1.0, 1.0]"));
    assert!(e.contains("symmetry plane at node") && e.contains("r_z"), "{e}");
}
