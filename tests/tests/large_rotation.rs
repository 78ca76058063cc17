//! The large-rotation strips of Sze, Liu & Lo (2004), "Popular benchmark problems for
//! geometric nonlinear analysis of shells", Finite Elements in Analysis and Design 40,
//! 1551–1569 (`../shared/references/large-rotation.md`), run from the bundled scenes
//! `scenes/strip-end-moment.toml` (case (b)) and `scenes/strip-end-shear.toml` (case (a)).
//!
//! * Case (b), end moment up to `M_max = 2π EI/L` (the strip rolls into a full circle):
//!   against the exact elastica `u = L (sin θ/θ − 1)`, `w = L (1 − cos θ)/θ`, `θ = M L/EI`,
//!   at the 20 tabulated levels, within 0.5 % of `L` (Done-when 3). The moment is a scene
//!   moment load (`kind = "moment"`), acting through the current slopes
//!   (`ancf_core::moments::NodalMoment`): the tip turns past π at `M_max/2` with nothing to
//!   unwrap.
//! * Case (a), end shear up to `P_max = 4 EI/L²`: against Sze's ABAQUS S4R 16 × 1 values,
//!   within 1 % of `L` (Done-when 4).
//!
//! Each case is traced through the tabulated levels by `ancf_solvers::solve_load_levels`
//! (each level solved from the previous one with the scene's Newton settings). The variants:
//! `thin48-c1` (the best thin element here; both curvature measures are compared in the
//! table) and `shell8` with reduced integration of membrane and transverse shear (the best
//! shear-deformable one), each on the coarsest `n × 1` mesh that meets the tolerance at every
//! level (see `MESHES`). Dead and follower moments are compared in
//! `dead_and_follower_moments_*`. With `ANCF_WRITE_DOCS=1` the table is written to
//! `docs/benchmarks/large-rotation.md`; otherwise the test checks that the published document
//! is reproduced.

use ancf::scene::{BuiltScene, SceneFile};
use ancf_core::system::StaticSystem;
use ancf_solvers::solve_load_levels;
use ancf_tests::scenes::scene_with;
use std::fmt::Write;
use std::path::Path;

/// Case (b): `L = 12`, `EI = 100`, `M_max = 2π EI/L`.
const L_MOMENT: f64 = 12.0;
/// Case (a): `L = 10`.
const L_SHEAR: f64 = 10.0;

/// Case (a), Sze's S4R 16 × 1 values at `P/P_max = 0.05, 0.10, …, 1`: `(−u, w)`.
const SHEAR_REFERENCE: [(f64, f64); 20] = [
    (0.026, 0.663),
    (0.103, 1.309),
    (0.224, 1.922),
    (0.381, 2.493),
    (0.563, 3.015),
    (0.763, 3.488),
    (0.971, 3.912),
    (1.184, 4.292),
    (1.396, 4.631),
    (1.604, 4.933),
    (1.807, 5.202),
    (2.002, 5.444),
    (2.190, 5.660),
    (2.370, 5.855),
    (2.541, 6.031),
    (2.705, 6.190),
    (2.861, 6.335),
    (3.010, 6.467),
    (3.151, 6.588),
    (3.286, 6.698),
];

/// The exact tip of case (b) at `M/M_max = level`: `(−u, w)`.
fn moment_exact(level: f64) -> (f64, f64) {
    let t = level * std::f64::consts::TAU;
    (L_MOMENT * (1.0 - t.sin() / t), L_MOMENT * (1.0 - t.cos()) / t)
}

fn levels() -> Vec<f64> {
    (1..=20).map(|k| k as f64 * 0.05).collect()
}

/// A variant of the strips: its scene edits.
struct Variant {
    label: &'static str,
    element: &'static str,
    /// Case (b) with the end moment as two concentrated moments `M/2` on the tip corners
    /// instead of the scene's edge moment (for comparison: without the twist terms of the
    /// edge moment the corners of a C1 strip kink).
    corner_moments: bool,
}

const THIN: Variant = Variant {
    label: "thin48-c1 (thesis curvature)",
    element: "variant = \"thin48-c1\"",
    corner_moments: false,
};
const THIN_UNIT_NORMAL: Variant = Variant {
    label: "thin48-c1 (unit-normal curvature)",
    element: "variant = \"thin48-c1\"\ncurvature = \"unit-normal\"",
    corner_moments: false,
};
const THIN_CORNERS: Variant = Variant {
    label: "thin48-c1 (thesis curvature, corner moments)",
    element: "variant = \"thin48-c1\"",
    corner_moments: true,
};
const SHELL: Variant = Variant {
    label: "shell8 ri-membrane-shear",
    element: "variant = \"shell8\"\nremedy = \"ri-membrane-shear\"",
    corner_moments: false,
};

/// The scene's edge moment line.
const EDGE_MOMENT: &str = "at = \"east\"\nmoment_per_length = [0.0, -52.35987755982988, 0.0]";

/// The coarsest meshes meeting the tolerances at every level (`nx × 1`): case (b), case (a).
/// From `coarsest_meshes` (worst deviation / L on 4, 6, 8, 10, 12, 16 × 1), edge moment:
/// thin48-c1 thesis curvature (b) 1.12e-2, 1.70e-3, 9.34e-4, 1.69e-3, 1.99e-3, 2.19e-3;
/// unit-normal (b) 1.32e-2, 3.56e-3, 9.49e-4, 1.47e-4, 2.09e-4, 3.59e-4; thesis with corner
/// moments (b) 1.09e-2, 1.63e-3, 1.47e-3, 2.00e-3, 2.24e-3, 2.40e-3; shell8 RI (b) 6.42e-2,
/// 1.83e-2, 5.97e-3, 2.07e-3, 5.69e-4, 4.55e-4. Case (a), thin48-c1 5.78e-3, 1.48e-3,
/// 3.07e-4, 3.06e-4, 3.68e-4, 3.99e-4 (both curvature measures alike to 3 digits), shell8
/// 5.99e-3, 1.53e-3, 3.22e-4, 2.93e-4, 3.54e-4, 3.84e-4: it levels off at 3e-4 L, the
/// reference being itself a 16 × 1 S4R solution printed to three decimals. In case (b) the
/// thesis measure levels off at 2.2e-3 L (it over-rotates, below), the unit-normal one
/// converges to 1.5e-4 L.
const MESHES: [(&str, usize, usize); 4] = [
    ("thin48-c1 (thesis curvature)", 6, 4),
    ("thin48-c1 (unit-normal curvature)", 6, 4),
    ("shell8 ri-membrane-shear", 10, 4),
    ("thin48-c1 (thesis curvature, corner moments)", 6, 4),
];

fn mesh_of(v: &Variant, moment: bool) -> usize {
    let m = MESHES
        .iter()
        .find(|m| m.0 == v.label)
        .expect("mesh of the variant");
    if moment {
        m.1
    } else {
        m.2
    }
}

fn scene(v: &Variant, moment: bool, nx: usize) -> SceneFile {
    let nx_line = format!("nx = {nx}");
    let mut edits: Vec<(&str, String)> = vec![
        ("variant = \"thin48-c1\"", v.element.to_string()),
        ("nx = 16", nx_line),
    ];
    if moment && v.corner_moments {
        edits.push((
            EDGE_MOMENT,
            "at = \"ne\"\nmoment = [0.0, -26.17993877991494, 0.0]\n\n[[load]]\nkind = \"moment\"\nat = \"se\"\n\
             moment = [0.0, -26.17993877991494, 0.0]"
                .to_string(),
        ));
    }
    let edits: Vec<(&str, &str)> = edits.iter().map(|(a, b)| (*a, b.as_str())).collect();
    let name = if moment {
        "strip-end-moment.toml"
    } else {
        "strip-end-shear.toml"
    };
    scene_with(name, &edits)
}

/// The displacement of a named point for the unknowns `u`.
fn displacement(built: &BuiltScene, u: &[f64], point: &str) -> [f64; 3] {
    let node = built.mesh.points[point];
    let q = built.model.coordinates(u);
    let r = built.model.node_position(&q, node).expect("position");
    let r0 = built
        .model
        .node_position(built.model.reference_coordinates(), node)
        .expect("position");
    (r - r0).into()
}

/// `(−u, w)` of the tip (the mean of the two corners) at every tabulated level.
fn tip_path(file: &SceneFile) -> Vec<(f64, f64)> {
    let built = file.build().unwrap_or_else(|e| panic!("{e}"));
    // The levels are 0.05 apart: one load step each (cut adaptively where needed).
    let mut options = file.scene.analysis.newton.clone();
    options.stepping.initial_steps = 1;
    let points = solve_load_levels(&built.model, &options, &levels())
        .unwrap_or_else(|e| panic!("path stopped after {} levels: {}", e.points.len(), e.error));
    points
        .iter()
        .map(|p| {
            let (a, b) = (
                displacement(&built, &p.unknowns, "ne"),
                displacement(&built, &p.unknowns, "se"),
            );
            (-0.5 * (a[0] + b[0]), 0.5 * (a[2] + b[2]))
        })
        .collect()
}

/// The largest deviation from the reference over the path, in units of `L`.
fn worst(path: &[(f64, f64)], reference: &[(f64, f64)], length: f64) -> f64 {
    path.iter()
        .zip(reference)
        .map(|(p, r)| (p.0 - r.0).abs().max((p.1 - r.1).abs()) / length)
        .fold(0.0, f64::max)
}

fn moment_reference() -> Vec<(f64, f64)> {
    levels().into_iter().map(moment_exact).collect()
}

#[test]
fn end_moment_rolls_the_strip_up_along_the_exact_elastica() {
    for v in [&THIN, &SHELL] {
        let path = tip_path(&scene(v, true, mesh_of(v, true)));
        let e = worst(&path, &moment_reference(), L_MOMENT);
        eprintln!("case (b) {}: worst deviation {e:.3e} L", v.label);
        assert!(
            e < 5e-3,
            "{}: tip deviates by {e:.3e} L from the exact elastica",
            v.label
        );
        // The full circle: the tip back at the clamp.
        let last = path[19];
        assert!(
            (last.0 - L_MOMENT).abs() < 0.06 && last.1.abs() < 0.06,
            "{}: {last:?}",
            v.label
        );
    }
}

#[test]
fn end_shear_follows_the_reference_path() {
    for v in [&THIN, &SHELL] {
        let path = tip_path(&scene(v, false, mesh_of(v, false)));
        let e = worst(&path, &SHEAR_REFERENCE, L_SHEAR);
        eprintln!("case (a) {}: worst deviation {e:.3e} L", v.label);
        assert!(
            e < 1e-2,
            "{}: tip deviates by {e:.3e} L from Sze's S4R path",
            v.label
        );
    }
}

/// The strip of case (b) at `M/M_max = level`, with an extra torsional moment `torsion`
/// (total, about x at the reference) and `follower` set on both tip loads.
fn combined(level: f64, torsion: f64, follower: bool) -> SceneFile {
    // b = 1: per unit length = total.
    let m = -level * 50.0 * std::f64::consts::PI / 3.0;
    let load = format!("at = \"east\"\nmoment_per_length = [{torsion:?}, {m:?}, 0.0]\nfollower = {follower}");
    scene_with(
        "strip-end-moment.toml",
        &[("nx = 16", "nx = 8"), (EDGE_MOMENT, &load)],
    )
}

/// `[u, v, w]` of both corners at the end of a solve of `file`.
fn corners(file: &SceneFile) -> ([f64; 3], [f64; 3]) {
    let built = file.build().unwrap_or_else(|e| panic!("{e}"));
    let s = ancf_solvers::solve_static(&built.model, &file.scene.analysis.newton, None)
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(!built.model.tangent_is_symmetric());
    (
        displacement(&built, &s.unknowns, "ne"),
        displacement(&built, &s.unknowns, "se"),
    )
}

#[test]
fn dead_and_follower_moments_agree_about_a_fixed_bending_axis() {
    // Bending about y only: the follower's axis (the slope frame's e₂, along r_y) stays along
    // y, so both are the half circle at M_max/2: tip at (−u, w) = (L, 2L/π), within the
    // benchmark's 0.5 % of L, and the same equilibrium up to Newton's tolerances (relative
    // increment 1e-10; measured 7e-9 L apart on 8 × 1). (With the moment as two corner
    // moments instead of the edge moment the corners of the one-element-wide strip distort,
    // the corner frames tilt off y and the two end 1.5e-3 L apart.)
    let (d, f) = (
        corners(&combined(0.5, 0.0, false)),
        corners(&combined(0.5, 0.0, true)),
    );
    let (u, w) = moment_exact(0.5);
    for c in [d.0, f.0] {
        assert!(
            (-c[0] - u).abs() < 5e-3 * L_MOMENT && (c[2] - w).abs() < 5e-3 * L_MOMENT,
            "{c:?}"
        );
    }
    let apart = (0..3).map(|a| (d.0[a] - f.0[a]).abs()).fold(0.0, f64::max);
    eprintln!("dead and follower half circles {apart:e} apart");
    assert!(apart < 1e-6 * L_MOMENT, "{:?} vs {:?}", d.0, f.0);
}

#[test]
fn dead_and_follower_moments_differ_at_large_rotation() {
    // A small torsional moment T about x added to the bending moment. At small rotation the
    // two agree to first order. With the tip turned by π about y (M = M_max/2) the follower
    // torsion turns with the tip's frame, R e_x = −e_x: the moment vector the strip carries
    // (constant along a cantilever loaded by end moments only) has the opposite torsional
    // part, so the strip twists the other way: the transverse tip displacements v and the
    // twist (w_ne − w_se) change sign.
    let t = 0.5;
    let small = (
        corners(&combined(1e-4, t * 1e-4, false)),
        corners(&combined(1e-4, t * 1e-4, true)),
    );
    let twist = |c: &([f64; 3], [f64; 3])| c.0[2] - c.1[2];
    let (ts, tf) = (twist(&small.0), twist(&small.1));
    assert!(
        ts.abs() > 0.0 && (ts - tf).abs() < 1e-3 * ts.abs(),
        "small rotation: {ts:e} vs {tf:e}"
    );
    let (dead, follower) = (
        corners(&combined(0.5, t, false)),
        corners(&combined(0.5, t, true)),
    );
    let (td, tf) = (twist(&dead), twist(&follower));
    eprintln!(
        "twist at θ = π: dead {td:e}, follower {tf:e}; v_ne dead {:e}, follower {:e}",
        dead.0[1], follower.0[1]
    );
    assert!(
        td * tf < 0.0 && td.abs() > 1e-4 && tf.abs() > 1e-4,
        "dead {td:e}, follower {tf:e}"
    );
    // Both still near the half circle (T is small).
    let (u, w) = moment_exact(0.5);
    for c in [dead.0, follower.0] {
        assert!(
            (-c[0] - u).abs() < 2e-2 * L_MOMENT && (c[2] - w).abs() < 2e-2 * L_MOMENT,
            "{c:?}"
        );
    }
}

/// Markdown table of the tip paths of both cases (printed; with `ANCF_WRITE_DOCS=1` written
/// to `docs/benchmarks/large-rotation.md`, otherwise checked against it).
#[test]
fn large_rotation_table() {
    let mut md = String::new();
    md.push_str(
        "# Large-rotation strips (Sze, Liu & Lo 2004)\n\n\
         Generated by `ANCF_WRITE_DOCS=1 cargo test --release -p ancf-tests --test large_rotation \
         large_rotation_table`; the scenes are `scenes/strip-end-moment.toml` (case (b)) and \
         `scenes/strip-end-shear.toml` (case (a)), the data `../shared/references/large-rotation.md` \
         (Sze, Liu & Lo, *Finite Elements in Analysis and Design* 40 (2004) 1551–1569). Each path is \
         traced through the tabulated levels by `ancf_solvers::solve_load_levels` (every level solved \
         from the previous one, exact tangents). The tip is the mean of the two free corners; errors \
         are in units of the strip length `L`. Meshes are the coarsest `n × 1` meeting the \
         tolerances of issue 12 (0.5 % of L for the moment, 1 % for the shear) at every level.\n\n",
    );
    for (moment, length) in [(true, L_MOMENT), (false, L_SHEAR)] {
        let reference: Vec<(f64, f64)> = if moment {
            moment_reference()
        } else {
            SHEAR_REFERENCE.to_vec()
        };
        // The coarsest meshes of the tests, and 16 × 1 (Sze's mesh; the thin curvature
        // measures compared where the mesh no longer dominates).
        let variants: Vec<(&Variant, usize)> = if moment {
            vec![
                (&THIN, mesh_of(&THIN, true)),
                (&THIN_UNIT_NORMAL, mesh_of(&THIN_UNIT_NORMAL, true)),
                (&SHELL, mesh_of(&SHELL, true)),
                (&THIN, 16),
                (&THIN_UNIT_NORMAL, 16),
                (&THIN_CORNERS, 16),
                (&SHELL, 16),
            ]
        } else {
            vec![
                (&THIN, mesh_of(&THIN, false)),
                (&SHELL, mesh_of(&SHELL, false)),
                (&THIN, 16),
                (&SHELL, 16),
            ]
        };
        let paths: Vec<Vec<(f64, f64)>> = variants
            .iter()
            .map(|(v, n)| tip_path(&scene(v, moment, *n)))
            .collect();
        if moment {
            md.push_str(
                "## (b) End moment up to M_max = 2πEI/L (roll-up into a full circle)\n\n\
                 L = 12, EI = 100; reference: the exact elastica `−u = L (1 − sin θ/θ)`, \
                 `w = L (1 − cos θ)/θ`, `θ = ML/EI` (a dead moment about y through the current slopes; \
                 about a fixed bending axis the follower moment is the same), applied as a moment per \
                 unit length along the free edge (`moment_per_length`); one column shows the same \
                 moment as two corner moments instead.\n\n\
                 **Curvature measures of the thin elements.** The thesis measure `r_αβ·n/|n|³` \
                 (eq. 6.21) over-rotates: at M_max the 16 × 1 tip has come back past the clamp \
                 (−u < 12), and its worst error stays at about 2e-3 L under mesh refinement (likely \
                 because `|n|⁻³` couples the curvature to the membrane stretch three times as strongly as the \
                 geometric curvature does, so pure bending stretches the midsurface and the measured \
                 curvature falls short of the geometric one). The second fundamental form \
                 `r_αβ·n/|n|` (`curvature = \"unit-normal\"`) converges to the elastica (an order of \
                 magnitude smaller error at 10 × 1 and 16 × 1); it is the better default for large \
                 rotations (the thesis measure stays the default so that the thesis's own \
                 benchmarks are reproduced). Concentrated corner moments, without the twist terms of \
                 the edge moment, distort the corners of the C1 strip (w ≠ 0 at the full circle).\n\n",
            );
        } else {
            md.push_str(
                "## (a) End shear up to P_max = 4EI/L²\n\n\
                 L = 10, EI = 100; reference: Sze's ABAQUS S4R 16 × 1 values (3 decimals).\n\n",
            );
        }
        let mut head = String::from("| M/M_max |");
        let mut rule = String::from("|---|");
        if !moment {
            head = String::from("| P/P_max |");
        }
        head.push_str(" −u ref | w ref |");
        rule.push_str("---|---|");
        for (v, n) in &variants {
            let _ = write!(head, " −u {0} {n}×1 | w {0} {n}×1 |", v.label);
            rule.push_str("---|---|");
        }
        md.push_str(&head);
        md.push('\n');
        md.push_str(&rule);
        md.push('\n');
        for (k, level) in levels().into_iter().enumerate() {
            let _ = write!(
                md,
                "| {level:.2} | {:.3} | {:.3} |",
                reference[k].0, reference[k].1
            );
            for p in &paths {
                let _ = write!(md, " {:.3} | {:.3} |", p[k].0, p[k].1);
            }
            md.push('\n');
        }
        md.push_str("| worst error / L | | |");
        for p in &paths {
            let e = worst(p, &reference, length);
            let _ = write!(md, " {e:.2e} | |");
        }
        md.push_str("\n\n");
    }
    eprintln!("{md}");
    if std::env::var("ANCF_WRITE_DOCS").as_deref() == Ok("1") {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/benchmarks/large-rotation.md");
        std::fs::write(&path, md).expect("write the large-rotation table");
    } else {
        ancf_tests::assert_table_matches_published(&md, "large-rotation.md", &[]);
    }
}

/// The mesh search behind `MESHES` (run with `--ignored --nocapture`): the worst deviation
/// of each variant on `n × 1` meshes.
#[test]
#[ignore]
fn coarsest_meshes() {
    for v in [&THIN, &THIN_UNIT_NORMAL, &THIN_CORNERS, &SHELL] {
        for nx in [4, 6, 8, 10, 12, 16] {
            let b = tip_path(&scene(v, true, nx));
            let a = tip_path(&scene(v, false, nx));
            eprintln!(
                "{} {nx}×1: case (b) {:.3e} L, case (a) {:.3e} L",
                v.label,
                worst(&b, &moment_reference(), L_MOMENT),
                worst(&a, &SHEAR_REFERENCE, L_SHEAR)
            );
        }
    }
}
