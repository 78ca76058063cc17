//! Concentrated moments as generalized forces on the slopes (`[[load]] kind = "moment"`,
//! `ancf_core::moments`): a cantilever under a small end moment against beam theory.

use ancf::scene::SceneFile;
use ancf_tests::scenes::solve_scene;
use std::path::Path;

/// The strip of Sze, Liu & Lo (2004) case (b) (`../shared/references/large-rotation.md`):
/// L = 10, b = 1, h = 0.1, E = 1.2e6, ν = 0, so EI = 100; clamped at x = 0, the moment
/// shared by the two tip corners.
fn cantilever(variant: &str, extra: &str, moment_each: f64, nx: usize, ny: usize) -> String {
    format!(
        r#"
[geometry]
kind = "rectangle"
lx = 10.0
ly = 1.0
thickness = 0.1

[mesh]
nx = {nx}
ny = {ny}

[element]
variant = "{variant}"
{extra}

[material]
young = 1.2e6
poisson = 0.0

[[support]]
at = "west"
kinds = ["all"]

[[load]]
kind = "moment"
at = "ne"
moment = [0.0, {m}, 0.0]

[[load]]
kind = "moment"
at = "se"
moment = [0.0, {m}, 0.0]

[analysis.newton]
residual_tolerance = 1e-8
increment_tolerance = 1e-10

[output]
points = ["ne", "se"]
vtu = false
"#,
        m = -moment_each
    )
}

/// Beam theory: w(L) = M L² / (2 EI).
fn beam(moment: f64) -> f64 {
    moment * 100.0 / (2.0 * 100.0)
}

fn tip_deflection(text: &str) -> f64 {
    let file = SceneFile::parse(Path::new("cantilever.toml"), text.to_string()).unwrap();
    let r = solve_scene(&file);
    assert!(r.converged, "{:?}", r.error);
    0.5 * (r.points["ne"].displacement[2] + r.points["se"].displacement[2])
}

#[test]
fn small_end_moment_matches_beam_theory() {
    // M = 1e-4 EI/L: tip rotation 1e-4, linear.
    let m = 1e-3;
    for (variant, extra, nx, ny) in [
        ("thin48-c1", "", 8, 1),
        ("thin36-c1", "", 8, 1),
        ("shell8", "remedy = \"ri-membrane-shear\"", 8, 1),
    ] {
        let w = tip_deflection(&cantilever(variant, extra, 0.5 * m, nx, ny));
        let e = (w - beam(m)) / beam(m);
        println!(
            "{variant} {nx}×{ny}: w = {w:.6e}, beam {:.6e}, error {e:.2e}",
            beam(m)
        );
        assert!(
            e.abs() < 5e-3,
            "{variant}: w = {w:e}, beam theory {:e}, error {e:.3e}",
            beam(m)
        );
    }
}

#[test]
fn a_drilling_moment_on_a_director_is_refused_with_the_reason() {
    let text =
        cantilever("shell8", "", 0.5, 2, 1).replace("moment = [0.0, -0.5, 0.0]", "moment = [0.0, 0.0, 1.0]");
    let file = SceneFile::parse(Path::new("cantilever.toml"), text).unwrap();
    let e = match file.build() {
        Ok(_) => panic!("a drilling moment on shell8 builds"),
        Err(e) => e.to_string(),
    };
    assert!(e.contains("drilling") && e.contains("load["), "{e}");
}
