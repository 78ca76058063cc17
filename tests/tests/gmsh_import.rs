//! Gmsh import (issue 12, Done-when 7): the bundled `scenes/hypar-gmsh.toml` reads
//! `scenes/hypar-shell9.msh`, a hyperbolic paraboloid `z = 0.2 x y` on 4 × 4 9-node
//! quadrilaterals with physical groups, and must give the same nonlinear solution as the
//! same problem built from the geometry map (`SurfacePatch` of the surface, the path of the
//! curved scene kinds) to 1e-10 relative at every node; likewise 4- and 8-node meshes with
//! `shell4` and `shell8`.
//!
//! Why the two must agree to round-off: the surface is bilinear in its parameters, so every
//! isoparametric element reproduces it exactly and the averaged nodal normals are its exact
//! normals; the elements' reference coordinates (nodal positions and directors) are then the
//! same numbers up to round-off, and so are the models.

use ancf::run::solve;
use ancf::scene::SceneFile;
use ancf_core::element::ElementLoad;
use ancf_core::interpolation::Functional;
use ancf_core::material::Elastic;
use ancf_core::model::{Model, ModelBuilder};
use ancf_core::nalgebra::Vector3;
use ancf_core::scalar::Scalar;
use ancf_core::surfaces::{parameter_mesh, Surface, SurfacePatch};
use ancf_elements::registry::{ReferenceElement, Registry};
use ancf_tests::scenes::scene_path;

/// The hyperbolic paraboloid `S(u, v) = (u, v, 0.2 u v)` over the unit square.
struct Hypar;

impl Surface for Hypar {
    fn point<D: Scalar>(&self, uv: [D; 2]) -> Vector3<D> {
        Vector3::new(uv[0], uv[1], uv[0] * uv[1] * 0.2)
    }
    fn parameters(&self) -> [[f64; 2]; 2] {
        [[0.0, 1.0], [0.0, 1.0]]
    }
}

/// The bundled mesh file's text, as the generator writes it.
fn hypar_msh(order: usize) -> String {
    ancf::gmsh::write_structured(&|u, v| Hypar.point([u, v]).into(), 4, 4, order)
}

/// The scene's problem built from the geometry map through the library: 4 × 4 elements of
/// `variant`, `r` fixed on `west` and `south`, 5 N/m² downward.
fn from_the_map(variant: &str) -> (Model, Vec<f64>) {
    let registry = Registry::standard();
    let v = registry.get(variant).unwrap();
    let mesh = parameter_mesh(&Hypar, 4, 4).with_layout(v.nodes()).unwrap();
    let material = Elastic::new(1.0e7, 0.3, 0.0).unwrap();
    let mut b = ModelBuilder::new();
    for p in &mesh.nodes {
        b.add_node(Hypar.point([p[0], p[1]]).into());
    }
    for (e, quad) in mesh.quads.iter().enumerate() {
        let (lo, hi) = (mesh.nodes[quad[0]], mesh.nodes[quad[2]]);
        let patch = SurfacePatch {
            surface: &Hypar,
            u: [lo[0], hi[0]],
            v: [lo[1], hi[1]],
            half_thickness: 0.005,
        };
        let reference = ReferenceElement {
            map: &patch,
            material,
            section: None,
        };
        b.add_element(
            registry
                .build(variant, serde_json::json!({}), &reference)
                .unwrap(),
            mesh.nodes_of(e),
        );
        b.add_element_load(
            e,
            ElementLoad::Surface {
                force_per_area: Vector3::new(0.0, 0.0, -5.0),
            },
        );
    }
    for set in ["west", "south"] {
        for &n in &mesh.node_sets[set] {
            b.fix(n, Functional::new(0, 0, 0), [true; 3]);
        }
    }
    let model = b.build().unwrap();
    let options = ancf_solvers::NewtonOptions {
        residual_tolerance: 1e-11,
        increment_tolerance: 1e-13,
        ..Default::default()
    };
    let s = ancf_solvers::solve_static(&model, &options, None).unwrap_or_else(|e| panic!("{e}"));
    let q = model.coordinates(&s.unknowns);
    (model, q)
}

/// A nodal vector's reference node position, functional and displacement.
type NodalDisplacement = ([f64; 3], (u8, u8, u8), Vector3<f64>);

/// Every nodal vector of `a` against the one of `b` at the same reference position: the
/// largest difference of displacements relative to the largest displacement, and that.
fn compare(a: (&Model, &[f64]), b: (&Model, &[f64])) -> (f64, f64) {
    let vectors = |m: &Model, q: &[f64]| -> Vec<NodalDisplacement> {
        let q0 = m.reference_coordinates();
        m.nodal_vectors()
            .iter()
            .enumerate()
            .map(|(k, v)| {
                let d = Vector3::from_fn(|c, _| q[3 * k + c] - q0[3 * k + c]);
                (m.node_reference_position(v.node), v.functional, d)
            })
            .collect()
    };
    let (va, vb) = (vectors(a.0, a.1), vectors(b.0, b.1));
    assert_eq!(va.len(), vb.len(), "different numbers of nodal vectors");
    let scale = va.iter().map(|x| x.2.norm()).fold(0.0, f64::max);
    let mut worst = 0.0f64;
    for (p, f, d) in &va {
        let (_, _, e) = vb
            .iter()
            .find(|(pb, fb, _)| fb == f && (0..3).all(|c| (pb[c] - p[c]).abs() < 1e-12))
            .unwrap_or_else(|| panic!("no nodal vector {f:?} at {p:?} in the other model"));
        worst = worst.max((d - e).norm());
    }
    (worst / scale, scale)
}

/// The largest difference of the reference coordinates of two models' nodal vectors at the
/// same reference positions.
fn reference_difference(a: &Model, b: &Model) -> f64 {
    let (qa, qb) = (a.reference_coordinates(), b.reference_coordinates());
    let mut worst = 0.0f64;
    for (k, v) in a.nodal_vectors().iter().enumerate() {
        let p = a.node_reference_position(v.node);
        let (l, _) = b
            .nodal_vectors()
            .iter()
            .enumerate()
            .find(|(_, w)| {
                w.functional == v.functional
                    && (0..3).all(|c| (b.node_reference_position(w.node)[c] - p[c]).abs() < 1e-12)
            })
            .expect("the same nodal vector");
        for c in 0..3 {
            worst = worst.max((qa[3 * k + c] - qb[3 * l + c]).abs());
        }
    }
    worst
}

#[test]
fn bundled_mesh_is_the_generators() {
    // `ANCF_WRITE_DOCS=1` (re)writes it.
    if std::env::var("ANCF_WRITE_DOCS").is_ok_and(|v| v == "1") {
        std::fs::write(scene_path("hypar-shell9.msh"), hypar_msh(9)).unwrap();
    }
    let bundled = std::fs::read_to_string(scene_path("hypar-shell9.msh")).unwrap();
    assert_eq!(
        bundled,
        hypar_msh(9),
        "scenes/hypar-shell9.msh differs from its generator"
    );
}

#[test]
fn gmsh_scene_matches_the_problem_built_from_the_geometry_map() {
    let dir = std::env::temp_dir().join(format!("ancf-gmsh-import-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (variant, order) in [("shell9", 9), ("shell4", 4), ("shell8", 8)] {
        let file = if order == 9 {
            SceneFile::read(&scene_path("hypar-gmsh.toml")).unwrap()
        } else {
            let name = format!("hypar-{variant}.msh");
            std::fs::write(dir.join(&name), hypar_msh(order)).unwrap();
            let text = std::fs::read_to_string(scene_path("hypar-gmsh.toml"))
                .unwrap()
                .replace("hypar-shell9.msh", &name)
                .replace("variant = \"shell9\"", &format!("variant = \"{variant}\""));
            let path = dir.join(format!("hypar-{variant}.toml"));
            std::fs::write(&path, &text).unwrap();
            SceneFile::read(&path).unwrap()
        };
        let built = file.build().unwrap_or_else(|e| panic!("{e}"));
        let (result, q) = solve(&file, &built, 0.0, None);
        assert!(result.converged, "{variant}: {:?}", result.error);
        let (model, qm) = from_the_map(variant);
        // The same reference coordinates (positions, directors) to round-off.
        let reference_gap = reference_difference(&built.model, &model);
        assert!(
            reference_gap < 1e-14,
            "{variant}: reference coordinates differ by {reference_gap:.3e}"
        );
        let (rel, scale) = compare((&built.model, &q), (&model, &qm));
        let w = result.points["ne"].displacement[2];
        println!("{variant}: corner ne deflection {w:.6e}, largest displacement {scale:.4e}, difference {rel:.2e} relative");
        // Nonlinear: a deflection of one to two thicknesses (below the snap of the free corner between 5 and 10 N/m²).
        assert!(w.abs() > 0.01, "{variant}: {w:.3e}");
        assert!(
            rel <= 1e-10,
            "{variant}: the Gmsh scene differs from the map by {rel:.3e}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
