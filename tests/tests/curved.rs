//! Curved reference surfaces: benchmark B3 of the thesis (the quarter hollow disc,
//! Sections 11–13, `../shared/references/thesis-benchmarks.md`), the gaps between curved
//! thin elements and their closing by element-specific lengths (thesis eq. 13.42), and
//! the curved scene geometries.

use ancf::scene::SceneFile;
use ancf_core::surfaces::{unit_normal, CylinderPanel, Surface, TwistedStrip};
use ancf_tests::scenes::{scene_with, solve_scene};
use std::path::Path;

/// Linear annular plate, simply supported at the outer radius `b = 8`, free inner radius
/// `a = 3.5`, total ring load `P` at the inner edge (Timoshenko & Woinowsky-Krieger,
/// *Theory of plates and shells*, §18; thesis-benchmarks.md B3):
/// `w(a) = −P/(16πD) [(3+ν)/(1+ν) (b²−a²) + 4(1+ν) a² b² ln²(b/a) / ((1−ν)(b²−a²))]`,
/// with `E = 1e9`, `ν = 0.3`, `h = 0.025`.
fn closed_form_per_newton() -> f64 {
    let (a, b, nu, e, h) = (3.5f64, 8.0f64, 0.3, 1e9, 0.025f64);
    let d = e * h.powi(3) / (12.0 * (1.0 - nu * nu));
    let (a2, b2) = (a * a, b * b);
    -1.0 / (16.0 * std::f64::consts::PI * d)
        * ((3.0 + nu) / (1.0 + nu) * (b2 - a2)
            + 4.0 * (1.0 + nu) * a2 * b2 * (b / a).ln().powi(2) / ((1.0 - nu) * (b2 - a2)))
}

/// The total load on the full disc of the bundled B3 scenes: the line load times the
/// inner circumference, 0.01 N.
const P: f64 = 4.547284088339867e-4 * 2.0 * std::f64::consts::PI * 3.5;

/// The relative error of the inner-edge deflection (all three output points, which must
/// agree: the load and the supports are axisymmetric).
fn b3_error(scene: &str, replacements: &[(&str, &str)]) -> f64 {
    let file = scene_with(scene, replacements);
    let r = solve_scene(&file);
    assert!(r.converged, "{scene} {replacements:?}: {:?}", r.error);
    let exact = closed_form_per_newton() * P;
    let w: Vec<f64> = ["inner-start", "inner-mid", "inner-end"]
        .iter()
        .map(|p| r.points[*p].displacement[2])
        .collect();
    for wi in &w {
        assert!(
            (wi - w[0]).abs() < 1e-3 * w[0].abs(),
            "{scene}: the inner edge does not deflect uniformly: {w:?}"
        );
    }
    (w[1] - exact) / exact.abs()
}

#[test]
fn closed_form_is_the_reference_value() {
    // thesis-benchmarks.md: −2.89582e-3 m per newton of total ring load.
    assert!((closed_form_per_newton() / -2.89582e-3 - 1.0).abs() < 2e-6);
}

#[test]
fn b3_eight_node_shell_converges_to_the_closed_form() {
    let coarse = b3_error("b3-disc.toml", &[("nx = 4", "nx = 2"), ("ny = 8", "ny = 4")]);
    let fine = b3_error("b3-disc.toml", &[]);
    assert!(fine.abs() < 0.01, "shell8 4×8: error {fine:.3e}");
    assert!(
        fine.abs() < coarse.abs(),
        "shell8: {coarse:.3e} (2×4) → {fine:.3e} (4×8)"
    );
}

#[test]
fn b3_thin48_with_element_specific_lengths_is_within_one_percent() {
    let e = b3_error("b3-disc-thin.toml", &[]);
    assert!(e.abs() < 0.01, "thin48-c1 element-specific 8×16: error {e:.3e}");
}

/// The six-element quarter disc of thesis Fig. 14 (two elements radially, three
/// circumferentially) with a thin variant and kinematics.
fn six_element_disc(variant: &str, kinematics: &str) -> ancf::scene::BuiltScene {
    let v = format!("variant = \"{variant}\"");
    let k = format!("kinematics = \"{kinematics}\"");
    // The 36-dof elements have no r_xy to hold on the symmetry edges (only the reference
    // geometry is measured here).
    let twist = if variant == "thin48-c1" {
        "kinds = [\"r_xy\"]"
    } else {
        "kinds = [\"r_y\"]"
    };
    let file = scene_with(
        "b3-disc-thin.toml",
        &[
            ("nx = 8", "nx = 2"),
            ("ny = 16", "ny = 3"),
            ("variant = \"thin48-c1\"", &v),
            ("kinematics = \"element-specific\"", &k),
            ("kinds = [\"r_xy\"]", twist),
        ],
    );
    file.build().unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn standard_thin_kinematics_leaves_gaps_between_curved_edges() {
    for variant in ["thin36-c1", "thin48-c1"] {
        let built = six_element_disc(variant, "standard");
        let gaps = built.edge_gaps(built.model.reference_coordinates(), 41);
        // Curved edges join radial neighbours: both corners at the same radius u.
        let curved = |g: &&ancf_core::gaps::EdgeGap| {
            (built.mesh.nodes[g.nodes[0]][0] - built.mesh.nodes[g.nodes[1]][0]).abs() < 1e-12
        };
        let (curved_edges, straight): (Vec<_>, Vec<_>) = gaps.iter().partition(curved);
        assert_eq!(curved_edges.len(), 3, "{variant}");
        assert_eq!(straight.len(), 4, "{variant}");
        for g in &curved_edges {
            // Thesis Fig. 16: a gap of centimetres, largest at the middle of the edge, the two
            // sides on opposite sides of the true circle by nearly the same amount.
            assert!(g.max_gap > 1e-2, "{variant}: gap {:.3e} too small", g.max_gap);
            let mid = g.samples.len() / 2;
            for side in &g.deviation {
                let largest = (0..side.len())
                    .max_by(|&i, &j| side[i].abs().total_cmp(&side[j].abs()))
                    .unwrap();
                println!(
                    "{variant}: deviation {}",
                    side.iter()
                        .step_by(5)
                        .map(|d| format!("{d:.3e}"))
                        .collect::<Vec<_>>()
                        .join(" ")
                );
                assert!(
                    g.samples[largest].abs() < 0.06,
                    "{variant}: largest deviation at t = {}",
                    g.samples[largest]
                );
            }
            let (da, db) = (g.deviation[0][mid], g.deviation[1][mid]);
            assert!(
                da * db < 0.0,
                "{variant}: deviations {da:.3e}, {db:.3e} on the same side"
            );
            assert!(
                (da.abs() - db.abs()).abs() < 0.25 * da.abs().max(db.abs()),
                "{variant}: deviations {da:.3e}, {db:.3e} not nearly symmetric"
            );
            // The inner element (radially first) lies inside the circle at mid-edge.
            assert!(da < 0.0, "{variant}: inner side deviates by {da:.3e}");
            // Both edges meet at the shared nodes.
            assert!(g.gap[0] < 1e-12 && g.gap[g.gap.len() - 1] < 1e-12);
        }
        // Straight (radial) edges keep their connectivity (thesis Section 11).
        for g in &straight {
            assert!(
                g.max_gap < 1e-12,
                "{variant}: straight edge gap {:.3e}",
                g.max_gap
            );
        }
        println!(
            "{variant} standard: largest curved-edge gap {:.4e} m",
            curved_edges.iter().map(|g| g.max_gap).fold(0.0, f64::max)
        );
    }
}

#[test]
fn element_specific_lengths_close_the_gaps() {
    for variant in ["thin36-c1", "thin48-c1"] {
        let built = six_element_disc(variant, "element-specific");
        let gaps = built.edge_gaps(built.model.reference_coordinates(), 41);
        assert_eq!(gaps.len(), 7);
        let largest = gaps.iter().map(|g| g.max_gap).fold(0.0, f64::max);
        assert!(largest < 1e-10, "{variant}: largest gap {largest:.3e}");
        // The edges lie near the true circles (thesis Fig. 23a: on them to plotting
        // accuracy; the cubic interpolation of a 30° arc deviates by a few 1e-4 of its
        // radius).
        let deviation = gaps
            .iter()
            .flat_map(|g| g.deviation.iter().flatten())
            .fold(0.0f64, |m, d| m.max(d.abs()));
        assert!(
            deviation < 5e-3,
            "{variant}: deviation from the circle {deviation:.3e}"
        );
        println!("{variant} element-specific: largest gap {largest:.3e} m, deviation {deviation:.3e} m");
    }
}

#[test]
fn shell_directors_are_the_surface_normals() {
    let file = scene_with("b3-disc.toml", &[]);
    let built = file.build().unwrap();
    let q = built.model.reference_coordinates();
    let rz = ancf_core::interpolation::Functional::new(0, 0, 1);
    for node in 0..built.mesh.nodes.len() {
        let v = built.model.vector_index(node, rz).expect("r_z at every node");
        let d = [q[3 * v], q[3 * v + 1], q[3 * v + 2]];
        assert!(
            (d[0].abs() + d[1].abs()) < 1e-14 && (d[2] - 1.0).abs() < 1e-14,
            "{d:?}"
        );
    }
    // On a cylinder the director is the outward radial unit vector.
    let c = CylinderPanel {
        radius: 2.0,
        length: 1.0,
        angle_start: -0.7,
        angle_end: 0.7,
    };
    let n = unit_normal(&c, [0.5, 0.3]);
    let p = c.point([0.5, 0.3]);
    assert!((n - ancf_core::nalgebra::Vector3::new(0.0, p[1], p[2]) / 2.0).norm() < 1e-15);
}

fn parse(text: &str) -> Result<ancf::scene::BuiltScene, String> {
    SceneFile::parse(Path::new("t.toml"), text.to_string())
        .map_err(|e| e.to_string())?
        .build()
        .map_err(|e| e.to_string())
}

fn parse_error(text: &str) -> String {
    match parse(text) {
        Ok(_) => panic!("the scene builds"),
        Err(e) => e,
    }
}

const CYLINDER: &str = r#"
[geometry]
kind = "cylinder"
radius = 25.0
length = 50.0
angle_start = -40.0
angle_end = 40.0
thickness = 0.25

[mesh]
nx = 2
ny = 2

[element]
variant = "shell9"

[material]
young = 4.32e8
poisson = 0.0

[[support]]
at = "axial-start"
kinds = ["r"]
components = ["y", "z"]

[[support]]
at = "axial-end"
kinds = ["r"]
components = ["x", "y", "z"]

[[load]]
kind = "surface"
force_per_area = [0.0, 0.0, -90.0]

[output]
points = ["arc-start-mid"]
vtu = false
"#;

#[test]
fn curved_geometries_build_and_bad_parameters_name_their_line() {
    let built = parse(CYLINDER).unwrap();
    // Nodes on the cylinder of radius 25.
    for p in &built.mesh.nodes {
        let x = ancf_core::surfaces::AnySurface::Cylinder(CylinderPanel {
            radius: 25.0,
            length: 50.0,
            angle_start: -40f64.to_radians(),
            angle_end: 40f64.to_radians(),
        })
        .point([p[0], p[1]]);
        assert!(((x[1] * x[1] + x[2] * x[2]).sqrt() - 25.0).abs() < 1e-12);
    }
    let e = parse_error(&CYLINDER.replace("radius = 25.0\n", ""));
    assert!(
        e.contains("t.toml:3:") && e.contains("needs geometry.radius"),
        "{e}"
    );
    let e = parse_error(&CYLINDER.replace("radius = 25.0", "radius = 25.0\nlx = 1.0"));
    assert!(e.contains("geometry.lx does not apply"), "{e}");
    let e = parse_error(&CYLINDER.replace("angle_end = 40.0", "angle_end = -50.0"));
    assert!(e.contains("must increase"), "{e}");
    let e = parse_error(&CYLINDER.replace("\"cylinder\"", "\"cone\""));
    assert!(
        e.contains("t.toml:3:") && e.contains("\"annulus\"") && e.contains("\"twisted-strip\""),
        "{e}"
    );
    // The twisted strip: its own fields, each required, others refused by name.
    let strip = |geometry: &str| {
        CYLINDER.replace(
            "kind = \"cylinder\"\nradius = 25.0\nlength = 50.0\nangle_start = -40.0\nangle_end = 40.0",
            geometry,
        )
    };
    let built = parse(&strip("kind = \"twisted-strip\"\nlength = 12.0\nwidth = 1.1\ntwist = 90.0").replace(
        "at = \"axial-start\"\nkinds = [\"r\"]\ncomponents = [\"y\", \"z\"]\n\n[[support]]\nat = \"axial-end\"",
        "at = \"root\"\nkinds = [\"r\"]\ncomponents = [\"y\", \"z\"]\n\n[[support]]\nat = \"tip\"",
    )
    .replace("points = [\"arc-start-mid\"]", "points = [\"tip-mid\"]"))
    .unwrap();
    // The tip's width lies along z (90° of twist): the tip nodes have y = 0 and |z| ≤ 0.55.
    let surface = TwistedStrip {
        length: 12.0,
        width: 1.1,
        twist_rate: 90f64.to_radians() / 12.0,
    };
    let tip: Vec<_> = built
        .mesh
        .nodes
        .iter()
        .filter(|p| (p[0] - 12.0).abs() < 1e-12)
        .map(|p| surface.point([p[0], p[1]]))
        .collect();
    assert_eq!(tip.len(), 5);
    assert!(
        tip.iter()
            .all(|x| x[1].abs() < 1e-12 && x[2].abs() <= 0.55 + 1e-12),
        "{tip:?}"
    );
    assert!(tip.iter().any(|x| (x[2].abs() - 0.55).abs() < 1e-12));
    let e = parse_error(&strip("kind = \"twisted-strip\"\nlength = 12.0\ntwist = 90.0"));
    assert!(e.contains("needs geometry.width"), "{e}");
    let e = parse_error(&strip("kind = \"twisted-strip\"\nlength = 12.0\nwidth = 1.1"));
    assert!(e.contains("needs geometry.twist"), "{e}");
    let e = parse_error(&strip(
        "kind = \"twisted-strip\"\nlength = 12.0\nwidth = 1.1\ntwist = 90.0\nradius = 2.0",
    ));
    assert!(e.contains("geometry.radius does not apply"), "{e}");
    let e = parse_error(&CYLINDER.replace("length = 50.0", "length = 50.0\nwidth = 2.0"));
    assert!(e.contains("geometry.width does not apply"), "{e}");
}

#[test]
fn element_specific_kinematics_keeps_fast_path_equal_to_the_oracle() {
    // The fast path (shape rows per point with the strip lengths of that point) against the
    // oracle (second-order duals over all coordinates, shape functions re-evaluated with
    // the same strips), on a curved element in a deformed state.
    let built = six_element_disc("thin48-c1", "element-specific");
    let el = built.model.element(4);
    let q0 = el.reference_coordinates().to_vec();
    let n = q0.len();
    let wave = |k: usize, s: f64| (0.37 * k as f64 + s).sin();
    let q: Vec<f64> = q0
        .iter()
        .enumerate()
        .map(|(k, x)| x + 0.05 * wave(k, 0.0))
        .collect();
    let v: Vec<f64> = (0..n).map(|k| wave(k, 1.0)).collect();
    let w: Vec<f64> = (0..n).map(|k| wave(k, 2.0)).collect();
    let mut f = vec![0.0; n];
    let mut k = vec![0.0; n * n];
    let energy = el.force_and_tangent(&q, &mut f, &mut k).unwrap();
    let o = el.oracle_directional(&q, &v, &w).expect("oracle");
    let fv: f64 = f.iter().zip(&v).map(|(a, b)| a * b).sum();
    let kvw: f64 = (0..n)
        .map(|i| (0..n).map(|j| v[i] * k[i * n + j] * w[j]).sum::<f64>())
        .sum();
    assert!(
        (energy - o.energy).abs() <= 1e-11 * o.energy.abs(),
        "{energy} vs {}",
        o.energy
    );
    assert!(
        (fv - o.along_v).abs() <= 1e-10 * o.along_v.abs(),
        "{fv} vs {}",
        o.along_v
    );
    assert!(
        (kvw - o.mixed).abs() <= 1e-10 * o.mixed.abs(),
        "{kvw} vs {}",
        o.mixed
    );
    // The reference is strain free: no force there.
    let mut f0 = vec![0.0; n];
    el.internal_force(&q0, &mut f0).unwrap();
    let scale = f.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    assert!(
        f0.iter().all(|x| x.abs() < 1e-10 * scale),
        "reference force {f0:?}"
    );
}

/// A Scordelis–Lo-like roof (R = 25, L = 50, 80°, h = 0.25, E = 4.32e8, ν = 0, 90 per
/// unit area downward; MacNeal & Harder 1985) on shell9 elements: `full` spans
/// `x ∈ [0, 50]`, `φ ∈ [−40°, 40°]`; the quarter `x ∈ [0, 25]`, `φ ∈ [0°, 40°]` with symmetry
/// planes `x = 25` and `y = 0`.
fn roof(full: bool) -> String {
    let (length, start, n, extra) = if full {
        (
            50.0,
            -40.0,
            4,
            // Symmetry leaves u_x = 0 on the mid-section: holding it at the two free-edge
            // mid-points removes the axial rigid motion without a reaction.
            "[[support]]\nat = \"arc-start-mid\"\nkinds = [\"r\"]\ncomponents = [\"x\"]\n\n\
             [[support]]\nat = \"arc-end-mid\"\nkinds = [\"r\"]\ncomponents = [\"x\"]\n",
        )
    } else {
        (
            25.0,
            0.0,
            2,
            "[[support]]\nat = \"axial-end\"\nkinds = [\"r\", \"r_z\"]\ncomponents = [\"x\"]\n\n\
             [[support]]\nat = \"arc-start\"\nkinds = [\"r\", \"r_z\"]\ncomponents = [\"y\"]\n",
        )
    };
    let point = if full { "arc-end-mid" } else { "axial-end-arc-end" };
    format!(
        r#"
[geometry]
kind = "cylinder"
radius = 25.0
length = {length}
angle_start = {start}
angle_end = 40.0
thickness = 0.25

[mesh]
nx = {n}
ny = {n}

[element]
variant = "shell9"

[material]
young = 4.32e8
poisson = 0.0

# Rigid diaphragm at x = 0 (and at x = 50 in the full model).
[[support]]
at = "axial-start"
kinds = ["r"]
components = ["y", "z"]

{diaphragm}
{extra}
[[load]]
kind = "surface"
force_per_area = [0.0, 0.0, -90.0]

[analysis.newton]
residual_tolerance = 1e-10
increment_tolerance = 1e-12

[output]
points = ["{point}"]
vtu = false
"#,
        diaphragm = if full {
            "[[support]]\nat = \"axial-end\"\nkinds = [\"r\"]\ncomponents = [\"y\", \"z\"]\n"
        } else {
            ""
        }
    )
}

#[test]
fn quarter_roof_with_symmetry_planes_matches_the_full_roof() {
    let solve = |full: bool| {
        let file = SceneFile::parse(Path::new("roof.toml"), roof(full)).unwrap();
        let r = solve_scene(&file);
        assert!(r.converged, "full = {full}: {:?}", r.error);
        r.points.values().next().unwrap().displacement
    };
    let full = solve(true);
    let quarter = solve(false);
    let scale = full.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    for a in 0..3 {
        assert!(
            (full[a] - quarter[a]).abs() <= 1e-8 * scale,
            "component {a}: full {full:?}, quarter {quarter:?}"
        );
    }
    println!("free-edge mid-point: full {full:?}, quarter {quarter:?}");
}

#[test]
fn scordelis_lo_roof_on_the_cylinder_map() {
    // MacNeal & Harder (1985): vertical displacement 0.3024 at the free-edge mid-point for
    // the full load 90; the scene carries 0.9 (linear regime). 1 %: the reference is a
    // converged value of one shell theory, which finite elements of other shell theories
    // reach to within about 1 %.
    let file = scene_with("scordelis-lo-quarter.toml", &[]);
    let r = solve_scene(&file);
    assert!(r.converged, "{:?}", r.error);
    let w = -r.points["axial-end-arc-end"].displacement[2] * 100.0;
    assert!((w / 0.3024 - 1.0).abs() < 0.01, "w = {w:.5}, reference 0.3024");
}

/// The `[element]` lines of the element families the obstacle-course tests compare (and
/// the ones the bundled scenes carry, replaced by the others).
const MITC9: &str = "variant = \"shell9\"\nremedy = \"ans-shear\"";
const MITC8: &str = "variant = \"shell8\"\nremedy = \"ans-shear\"";
const SHELL16: &str = "variant = \"shell16\"";
const THIN48: &str = "variant = \"thin48-c1\"";

/// The radial displacements at the two load points of the bundled pinched hemisphere
/// (outward at longitude 0, inward at longitude 90°) with `variant`/`remedy` on `n × n`.
fn pinched_hemisphere(element: &str, n: usize) -> [f64; 2] {
    let mesh = format!("nx = {n}\nny = {n}");
    let file = scene_with(
        "pinched-hemisphere.toml",
        &[("nx = 16\nny = 16", &mesh), (MITC9, element)],
    );
    let r = solve_scene(&file);
    assert!(r.converged, "{element} {n}×{n}: {:?}", r.error);
    [
        r.points["lon-start-lat-start"].displacement[0],
        -r.points["lon-end-lat-start"].displacement[1],
    ]
}

/// The pinched hemisphere with an 18° hole of MacNeal & Harder (1985): R = 10, h = 0.04
/// (R/h = 250), E = 6.825e7, ν = 0.3, four radial loads of 2 on the equator alternately
/// outward and inward, a quarter model with two symmetry planes. Reference: radial
/// displacement 0.094 at the load points (linear), the bending-dominated,
/// inextensional-deformation case of the obstacle course that exposes membrane locking.
///
/// Three independent element families on 16 × 16 (the MITC9-like 9-node shell, the
/// unmodified bicubic 16-node shell and the thin 48 C1 plate element) against it. The
/// tolerance 0.7 %: the reference has two digits (±0.53 %), and on 24 × 24 and 32 × 32
/// the three families converge to 0.09351–0.09359 (within 0.1 % of their 16 × 16 values),
/// 0.5 % below 0.094. Measured on 16 × 16: 0.09353, 0.09353, 0.09347. The three agree
/// within 0.15 % (measured 0.07 %), and the outward and inward loads, equal by the
/// symmetry of the quarter model under a rotation by 90° with the load signs reversed,
/// give equal displacements to 1e-8. The unmodified 9-node shell locks (below 0.9 of the
/// reference on the same mesh).
#[test]
fn pinched_hemisphere_with_hole() {
    let reference = 0.094;
    let mut values = Vec::new();
    for element in [MITC9, SHELL16, THIN48] {
        let [outward, inward] = pinched_hemisphere(element, 16);
        println!(
            "{}: radial displacements {outward:.6}, {inward:.6}",
            element.replace('\n', ", ")
        );
        assert!(
            (outward - inward).abs() <= 1e-8 * outward.abs(),
            "{element}: load points {outward} and {inward} differ"
        );
        assert!(
            (outward / reference - 1.0).abs() < 0.007,
            "{element}: radial displacement {outward:.5}, reference {reference}"
        );
        values.push(outward);
    }
    let (lo, hi) = values
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
    assert!(hi / lo - 1.0 < 0.0015, "families disagree: {values:?}");
    // The case detects membrane locking: the unmodified 9-node shell (full membrane and
    // shear rules) is far too stiff on the same mesh (measured 0.84 of the reference).
    let [locked, _] = pinched_hemisphere("variant = \"shell9\"", 16);
    assert!(locked / reference < 0.9, "unmodified shell9 16×16: {locked:.5}");
}

/// The radial displacement under the load of the bundled pinched cylinder with `element`
/// on `n × n` (the diaphragm's slope kinds replaced by `diaphragm`).
fn pinched_cylinder(element: &str, diaphragm: &str, n: usize) -> f64 {
    let mesh = format!("nx = {n}\nny = {n}");
    let file = scene_with(
        "pinched-cylinder.toml",
        &[
            ("nx = 24\nny = 24", &mesh),
            (THIN48, element),
            ("kinds = [\"r\", \"r_y\"]", diaphragm),
        ],
    );
    let r = solve_scene(&file);
    assert!(r.converged, "{element} {n}×{n}: {:?}", r.error);
    -r.points["axial-end-arc-start"].displacement[2]
}

/// The pinched cylinder with end diaphragms (Belytschko et al. 1985, MacNeal & Harder
/// 1985): R = 300, L = 600, h = 3, E = 3e6, ν = 0.3, two opposite radial point loads
/// P = 1 at the mid-section, an octant model. Reference: 1.8248e-5 under the load, a
/// thin-shell (Kirchhoff–Love) value.
///
/// * The thin 48 C1 element (Kirchhoff kinematics, the reference's theory) on 24 × 24
///   within 0.3 %: measured 0.9468, 0.9934, 0.9995 of the reference on 8, 16, 24, so the
///   24 × 24 value is within about 0.1 % of its limit.
/// * The MITC9-like 9-node shell is shear deformable: under a point load the transverse
///   shear adds a deflection that grows (logarithmically) as the mesh resolves the load,
///   so it passes the thin-shell value (measured 0.984, 1.0086, 1.0120 on 8, 16, 24). On
///   16 × 16 it must lie between the thin-shell value and 1.5 % above it, and grow from
///   16 × 16 to 24 × 24 by less than 1 %.
#[test]
fn pinched_cylinder_with_diaphragms() {
    let reference = 1.8248e-5;
    let thin = pinched_cylinder(THIN48, "kinds = [\"r\", \"r_y\"]", 24) / reference;
    println!("thin48-c1 24×24: {thin:.5} of the reference");
    assert!(
        (thin - 1.0).abs() < 0.003,
        "thin48-c1 24×24: {thin:.5} of the reference"
    );
    let shell = |n| pinched_cylinder(MITC9, "kinds = [\"r\"]", n) / reference;
    let (w16, w24) = (shell(16), shell(24));
    println!("shell9 MITC9: 16×16 {w16:.5}, 24×24 {w24:.5} of the reference");
    assert!(
        (1.0..1.015).contains(&w16),
        "shell9 MITC9 16×16: {w16:.5} of the reference"
    );
    assert!(
        w24 > w16 && w24 < 1.01 * w16,
        "shell9 MITC9 24×24: {w24:.5} against {w16:.5}"
    );
}

/// The tip displacement of the bundled twisted beam in the direction of a unit tip force
/// along `direction` (1 = y, out of the tip's plane; 2 = z, in it), with `element` on
/// 24 × 4, thick (h = 0.32, force 1) or thin (MacNeal & Harder's thin version: h = 0.0032,
/// force 1e-6).
fn twisted_beam(element: &str, direction: usize, thin: bool) -> f64 {
    let p = if thin { 1e-6 } else { 1.0 };
    let mut load = [0.0; 3];
    load[direction] = p / 1.1;
    let load = format!("force_per_length = [{:e}, {:e}, {:e}]", load[0], load[1], load[2]);
    let thickness = if thin {
        "thickness = 0.0032"
    } else {
        "thickness = 0.32"
    };
    let file = scene_with(
        "twisted-beam.toml",
        &[
            (MITC9, element),
            ("force_per_length = [0.0, 0.0, 0.9090909090909091]", &load),
            ("thickness = 0.32", thickness),
        ],
    );
    let r = solve_scene(&file);
    assert!(r.converged, "{element}: {:?}", r.error);
    r.points["tip-mid"].displacement[direction]
}

/// The twisted beam of MacNeal & Harder (1985): L = 12, width 1.1, twisted by 90° from
/// the clamped root to the tip, E = 29e6, ν = 0.22 (a helicoid: the `twisted-strip`
/// geometry). References in the direction of a unit tip force: h = 0.32, 5.424e-3 in the
/// tip's plane and 1.754e-3 out of it; h = 0.0032 with a tip force of 1e-6, 5.256e-3 and
/// 1.294e-3.
///
/// * Thick: the three shear-deformable families (MITC9-like 9-node, MITC8-like 8-node,
///   unmodified 16-node) on 24 × 4 within 0.3 % of both (measured −0.15 % and −0.02 %;
///   on 48 × 8 they converge to within 0.01 % of their 24 × 4 values, 0.13 % and 0.02 %
///   below the four-digit references), and within 0.05 % of each other (measured
///   0.015 %). The thin 48 C1 element, Kirchhoff kinematics without shear flexibility at
///   h / width = 0.29, must be stiffer than all three and within 1 % (measured −0.5 %
///   and −0.7 %).
/// * Thin: the 9-node and 16-node shells and the thin 48 C1 element on 24 × 4 within
///   0.3 % (measured −0.08 to −0.25 %; 48 × 8: −0.09 to −0.14 %).
#[test]
fn twisted_beam_macneal_harder() {
    let shells = [MITC9, MITC8, SHELL16];
    let label = |e: &str| e.replace('\n', ", ");
    // Print the value and assert it within `tolerance` of `reference`.
    let check = |w: f64, reference: f64, tolerance: f64, what: String| {
        println!("{what}: {w:.6e} ({:.5} of the reference)", w / reference);
        assert!(
            (w / reference - 1.0).abs() < tolerance,
            "{what}: {w:e}, reference {reference:e}"
        );
    };
    for (direction, reference) in [(2, 5.424e-3), (1, 1.754e-3)] {
        let values: Vec<f64> = shells
            .iter()
            .map(|e| {
                let w = twisted_beam(e, direction, false);
                check(
                    w,
                    reference,
                    0.003,
                    format!("h = 0.32, {}, load along {direction}", label(e)),
                );
                w
            })
            .collect();
        let (lo, hi) = values
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), &x| (a.min(x), b.max(x)));
        assert!(hi / lo - 1.0 < 5e-4, "families disagree: {values:?}");
        let w = twisted_beam(THIN48, direction, false);
        check(
            w,
            reference,
            0.01,
            format!("h = 0.32, thin48-c1, load along {direction}"),
        );
        assert!(
            w < lo,
            "h = 0.32, thin48-c1: {w:e} not stiffer than the shells (from {lo:e})"
        );
    }
    for (direction, reference) in [(2, 5.256e-3), (1, 1.294e-3)] {
        for e in [shells[0], shells[2], THIN48] {
            let w = twisted_beam(e, direction, true);
            check(
                w,
                reference,
                0.003,
                format!("h = 0.0032, {}, load along {direction}", label(e)),
            );
        }
    }
}

/// The displacement of the free end's middle of the bundled curved beam along a unit
/// force in direction `direction` (1 = y, in the plane; 2 = z, out of it), with `element`
/// on `nx × ny` (radially × along the ring).
fn curved_beam(element: &str, direction: usize, nx: usize, ny: usize) -> f64 {
    let mut load = [0.0; 3];
    load[direction] = 1.0 / 0.2;
    let load = format!("force_per_length = [{:e}, {:e}, {:e}]", load[0], load[1], load[2]);
    let mesh = format!("nx = {nx}\nny = {ny}");
    let file = scene_with(
        "curved-beam.toml",
        &[
            (MITC9, element),
            ("force_per_length = [0.0, 5.0, 0.0]", &load),
            ("nx = 2\nny = 12", &mesh),
        ],
    );
    let r = solve_scene(&file);
    assert!(r.converged, "{element}: {:?}", r.error);
    r.points["end-mid"].displacement[direction]
}

/// The curved beam of MacNeal & Harder (1985): a quarter ring, radii 4.12 to 4.32,
/// thickness 0.1, E = 1e7, ν = 0.25, clamped at one end, a unit force at the other.
///
/// * In-plane (the force along the radius of the free end): elementary curved-beam
///   theory by Castigliano, `δ = π R/4 · (P R²/(EI) + P/(EA) + P/(κGA))` with the mid
///   radius R = 4.22, `I = t w³/12`, `A = w t`, `κ = 5/6`, gives 0.08860, and the three
///   shear-deformable families on 2 × 12 agree with it within 0.3 % (measured −0.07 to −0.15 %;
///   the theory neglects curvature corrections of order (w/R)² ≈ 0.2 %). MacNeal &
///   Harder's value, 0.08734, is 1.4 % below that theory; the shells are 1.4 % above it
///   (as quadratic shells of commercial codes are, e.g. 1.015 for OptiStruct's QUAD8), so
///   the published value is asserted only as that: within 1.6 %.
/// * Out-of-plane (bending and torsion of the 2:1 section): 0.5022. The 16-node shell,
///   converged on 1 × 6 already (0.4983, 0.4979, 0.4984 on 1 × 6, 2 × 12, 4 × 24), and the
///   MITC9-like 9-node shell on 4 × 24 are within 1 % (measured −0.75 % and −0.83 %: a
///   shell represents the torsion of a section twice as wide as thick only
///   approximately).
#[test]
fn curved_beam_macneal_harder() {
    let (r, w, t, e, nu) = (4.22, 0.2, 0.1, 1e7, 0.25);
    let (i, a, g) = (t * w * w * w / 12.0, w * t, e / (2.0 * (1.0 + nu)));
    let theory =
        std::f64::consts::FRAC_PI_4 * r * (r * r / (e * i) + 1.0 / (e * a) + 1.0 / (5.0 / 6.0 * g * a));
    assert!((theory - 0.08860).abs() < 5e-6, "{theory}");
    // (element, load direction, mesh, reference, tolerance): in-plane against the theory
    // on 2 × 12, out-of-plane against MacNeal & Harder on 4 × 24.
    for (element, direction, [nx, ny], reference, tolerance) in [
        (MITC9, 1, [2, 12], theory, 0.003),
        (MITC8, 1, [2, 12], theory, 0.003),
        (SHELL16, 1, [2, 12], theory, 0.003),
        (SHELL16, 2, [4, 24], 0.5022, 0.01),
        (MITC9, 2, [4, 24], 0.5022, 0.01),
    ] {
        let d = curved_beam(element, direction, nx, ny);
        let what = format!("{}, load along {direction}", element.replace('\n', ", "));
        println!("{what}: {d:.6} ({:.5} of {reference:.5})", d / reference);
        assert!(
            (d / reference - 1.0).abs() < tolerance,
            "{what}: {d}, reference {reference}"
        );
        if direction == 1 {
            assert!((d / 0.08734 - 1.0).abs() < 0.016, "{what}: {d} against 0.08734");
        }
    }
}
