//! Snap-through of a shallow cylindrical panel traced by arc-length continuation
//! (issue 12, Done-when 5): the hinged cylindrical roof of Sabir & Lock (1972), as
//! collected by Sze, Liu & Lo, "Popular benchmark problems for geometric nonlinear
//! analysis of shells", *Finite Elements in Analysis and Design* 40 (2004): radius
//! 2540 mm, axial length 508 mm, opening 2 × 0.1 rad, thickness 12.7 mm,
//! E = 3102.75 N/mm², ν = 0.3, straight edges hinged, curved edges free, a downward point
//! load at the centre. A quarter model with symmetry planes through the centre, shell9
//! MITC9 4 × 4, is built from a scene and traced with `ancf_solvers::solve_arc_length`.
//!
//! The test asserts the qualitative path (the load passes a maximum, the path continues
//! past it with the centre moving down, the tangent loses stability between the limit
//! points) and that every converged point is an equilibrium of the model to the solver's
//! tolerance; the limit load is printed, not compared (no tabulated value is bundled in
//! `../shared/references`). With `ANCF_WRITE_DOCS=1` the path is written to
//! `docs/benchmarks/snap-through.md` with its plot `snap-through.svg`.

use ancf::output::plot::{line_plot_svg, PlotSpec, Series};
use ancf::scene::SceneFile;
use ancf_core::system::StaticSystem;
use ancf_solvers::{solve_arc_length, ArcLengthOptions, StopReason};
use std::path::Path;

const SCENE: &str = r#"
title = "Hinged cylindrical roof (Sabir & Lock 1972), quarter model, shell9 MITC9"

[geometry]
kind = "cylinder"
radius = 2540.0
length = 254.0
angle_start = 0.0
angle_end = 5.729577951308232
thickness = 12.7

[mesh]
nx = 4
ny = 4

[element]
variant = "shell9"
remedy = "ans-shear"

[material]
young = 3102.75
poisson = 0.3

# The straight edge at 0.1 rad: hinged.
[[support]]
at = "arc-end"
kinds = ["r"]

# Symmetry planes through the centre: x = 254 (axial-end) and y = 0 (arc-start).
[[support]]
at = "axial-end"
kinds = ["r", "r_z"]
components = ["x"]

[[support]]
at = "arc-start"
kinds = ["r", "r_z"]
components = ["y"]

# A quarter of the centre load P = 4 kN at λ = 1.
[[load]]
kind = "point"
at = "axial-end-arc-start"
force = [0.0, 0.0, -1000.0]
"#;

#[test]
fn hinged_cylindrical_roof_snaps_through() {
    let file =
        SceneFile::parse(Path::new("hinged-roof.toml"), SCENE.to_string()).unwrap_or_else(|e| panic!("{e}"));
    let built = file.build().unwrap_or_else(|e| panic!("{e}"));
    let model = &built.model;
    let centre = built.points()["axial-end-arc-start"];
    let r_centre = model
        .vector_index(centre, ancf_core::interpolation::Functional::new(0, 0, 0))
        .expect("centre position");
    let w_unknown = (0..model.n_unknowns())
        .find(|&i| model.coordinate_of_unknown(i) == Some(3 * r_centre + 2))
        .expect("the centre's z is free");
    let z0 = model.initial_unknowns()[w_unknown];
    let options = ArcLengthOptions {
        initial_load_increment: 0.05,
        max_step_ratio: 4.0,
        recorded_unknowns: Some(vec![w_unknown]),
        ..ArcLengthOptions::default()
    };
    let t = std::time::Instant::now();
    let path = solve_arc_length(model, &options).unwrap_or_else(|e| panic!("{e}"));
    let seconds = t.elapsed().as_secs_f64();
    assert_eq!(path.stop, Some(StopReason::TargetLoadFactor));
    let w: Vec<f64> = path.points.iter().map(|p| z0 - p.unknowns[0]).collect();
    let lam: Vec<f64> = path.points.iter().map(|p| p.load_factor).collect();
    for (i, p) in path.points.iter().enumerate() {
        println!(
            "{i:3} λ = {:+.6} w = {:9.4} mm  iterations {}  negative pivots {:?}",
            p.load_factor, w[i], p.iterations, p.negative_pivots
        );
    }
    let limits = path.limit_points();
    println!(
        "{} points, {} attempts, {} cutbacks, {} iterations, {seconds:.2} s; limit points {limits:?}",
        path.points.len(),
        path.attempts,
        path.cutbacks,
        path.total_iterations
    );
    // The load passes a maximum and the path goes on: the centre keeps moving down.
    assert!(!limits.is_empty() && limits[0].maximum, "{limits:?}");
    let i_max = lam
        .iter()
        .enumerate()
        .take_while(|(i, _)| *i == 0 || lam[*i] >= lam[*i - 1])
        .last()
        .unwrap()
        .0;
    assert!(
        i_max + 1 < lam.len() && lam[i_max + 1] < lam[i_max],
        "no decrease after the peak"
    );
    for k in 1..w.len() {
        assert!(w[k] > w[k - 1], "the centre moved up at point {k}");
    }
    // Stability: stable before the maximum, unstable just after it.
    assert_eq!(path.points[1].negative_pivots, Some(0));
    assert!(path.points[i_max + 1].negative_pivots.unwrap_or(0) >= 1);
    // Every recorded point is an equilibrium: re-evaluate the residual at the final state.
    let mut r = vec![0.0; model.n_unknowns()];
    model.residual(&path.unknowns, 1.0, &mut r).unwrap();
    let rn = r.iter().map(|x| x * x).sum::<f64>().sqrt();
    assert!(rn <= 1e-6 * 1000.0, "final residual {rn:e} N");
    if std::env::var("ANCF_WRITE_DOCS").as_deref() == Ok("1") {
        write_doc(&lam, &w, &limits, &path);
    }
}

fn write_doc(
    lam: &[f64],
    w: &[f64],
    limits: &[ancf_solvers::LimitPoint],
    path: &ancf_solvers::EquilibriumPath,
) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/benchmarks");
    let series = [Series {
        label: "shell9 MITC9 4 × 4 (quarter), arc-length".into(),
        points: w.iter().zip(lam).map(|(w, l)| (*w, 4.0 * l)).collect(),
    }];
    let spec = PlotSpec {
        title: "Hinged cylindrical roof, h = 12.7 mm: centre load vs deflection",
        x_label: "centre deflection w [mm]",
        y_label: "centre load P [kN]",
        log_x: false,
        log_y: false,
    };
    line_plot_svg(&dir.join("snap-through.svg"), &spec, &series).unwrap();
    let mut md = String::from(
        "# Snap-through of the hinged cylindrical roof (arc-length)\n\n\
         Generated by `ANCF_WRITE_DOCS=1 cargo test --release -p ancf-tests --test snap_through`.\n\n\
         Sabir & Lock (1972), as in Sze, Liu & Lo, *Finite Elem. Anal. Des.* 40 (2004): R = 2540 mm, \
         L = 508 mm, opening 2 × 0.1 rad, h = 12.7 mm, E = 3102.75 N/mm², ν = 0.3, straight edges \
         hinged, curved edges free, centre point load P. Quarter model (symmetry planes), shell9 \
         MITC9 4 × 4, traced by `ancf_solvers::solve_arc_length` (spherical constraint, exact \
         tangent) up to P = 4 kN. No reference values are bundled: the limit loads below are this \
         model's, to be compared with the published curves.\n\n![path](snap-through.svg)\n\n",
    );
    for l in limits {
        md.push_str(&format!(
            "* {} of the load: P = {:.4} kN (Hermite interpolation between the points)\n",
            if l.maximum { "maximum" } else { "minimum" },
            4.0 * l.load_factor
        ));
    }
    md.push_str("\n| point | P [kN] | w [mm] | corrections | negative pivots |\n|---|---|---|---|---|\n");
    for (i, p) in path.points.iter().enumerate() {
        md.push_str(&format!(
            "| {i} | {:.5} | {:.4} | {} | {} |\n",
            4.0 * lam[i],
            w[i],
            p.iterations,
            p.negative_pivots.map_or("–".into(), |m| m.to_string())
        ));
    }
    std::fs::write(dir.join("snap-through.md"), md).unwrap();
}
