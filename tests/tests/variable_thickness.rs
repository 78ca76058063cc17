//! Variable thickness `h(ξ, η)` of the continuum shells (`geometry.thickness_east`, the
//! [`ancf_core::geometry::TaperedQuad`] map: nodal transverse slopes `r_z = (h(node)/h̄) n`
//! interpolated by the element's own shape functions).
//!
//! A tapered cantilever strip, thickness linear in `x` from `h₀` at the clamp to `h₁` at the
//! tip, under a tip force `F`: beam theory with `I(x) = b h(x)³/12` gives, by the unit-load
//! method, `δ = ∫₀^L F (L − x)² / (E I(x)) dx + ∫₀^L F / (κ G b h(x)) dx` (the second term,
//! Timoshenko's shear deflection, is 1e-3 of the first here). `ν = 0`, so that the strip and
//! the beam are the same problem (no anticlastic curvature, no restraint of it at the clamp,
//! cf. `tests/cantilever_strip.rs`). The taper slope `(h₀ − h₁)/L = 1 %` makes the
//! beam-theory error of the inclined free surfaces `O(slope²)`, 1e-4.

use ancf::scene::SceneFile;
use ancf_tests::scenes::solve_scene;
use std::path::Path;

const L: f64 = 0.2;
const B: f64 = 0.01;
const H0: f64 = 0.004;
const H1: f64 = 0.002;
const E: f64 = 7e10;
const F: f64 = -1.0;

fn thickness(x: f64) -> f64 {
    H0 + (H1 - H0) * x / L
}

/// The beam-theory tip deflection (composite Simpson, 2000 intervals: 1e-12 relative).
fn beam_theory() -> f64 {
    let n = 2000;
    let integrand = |x: f64| {
        let h = thickness(x);
        let i = B * h.powi(3) / 12.0;
        F * (L - x).powi(2) / (E * i) + F / (5.0 / 6.0 * 0.5 * E * B * h)
    };
    let dx = L / n as f64;
    let mut s = integrand(0.0) + integrand(L);
    for k in 1..n {
        s += integrand(k as f64 * dx) * if k % 2 == 1 { 4.0 } else { 2.0 };
    }
    s * dx / 3.0
}

fn scene(element: &str, nx: usize, thickness_east: f64) -> SceneFile {
    let (loads, points) = if element.contains("shell4") {
        (
            format!(
                "[[load]]\nkind = \"point\"\nat = \"se\"\nforce = [0.0, 0.0, {f}]\n\n\
                 [[load]]\nkind = \"point\"\nat = \"ne\"\nforce = [0.0, 0.0, {f}]\n\n",
                f = 0.5 * F
            ),
            "[\"se\", \"ne\"]",
        )
    } else {
        (
            format!("[[load]]\nkind = \"point\"\nat = \"east-mid\"\nforce = [0.0, 0.0, {F}]\n\n"),
            "[\"east-mid\"]",
        )
    };
    let text = format!(
        "title = \"tapered strip\"\n\n\
         [geometry]\nkind = \"rectangle\"\nlx = {L}\nly = {B}\nthickness = {H0}\nthickness_east = {thickness_east}\n\n\
         [mesh]\nnx = {nx}\nny = 1\n\n\
         [element]\n{element}\n\n\
         [material]\nyoung = {E}\npoisson = 0.0\n\n\
         [[support]]\nat = \"west\"\nkinds = [\"all\"]\n\n\
         {loads}\
         [analysis]\nkind = \"static\"\n\n\
         [analysis.newton]\nresidual_tolerance = 1e-10\nincrement_tolerance = 1e-12\n\n\
         [output]\npoints = {points}\nvtu = false\n"
    );
    SceneFile::parse(Path::new("tapered-strip.toml"), text).expect("valid scene")
}

fn tip(element: &str, nx: usize, thickness_east: f64) -> f64 {
    let r = solve_scene(&scene(element, nx, thickness_east));
    assert!(r.converged, "{element}: {:?}", r.error);
    let d: Vec<f64> = r.points.values().map(|p| p.displacement[2]).collect();
    d.iter().sum::<f64>() / d.len() as f64
}

const SHELL4: &str =
    "variant = \"shell4\"\nenergy = \"continuum\"\nans_shear = true\nthickness_ans = true\neas = \"yamashita5\"";
const SHELL9: &str =
    "variant = \"shell9\"\nenergy = \"continuum\"\nans_shear = true\nthickness_ans = true\neas = \"solid-shell9\"";

/// The tip deflection of the tapered strip matches beam theory with `I(x)` within 0.5 % on
/// a converged mesh, and a uniform strip of the root thickness is much stiffer (the taper
/// is really seen: `δ_taper / δ_uniform = 1.64`). Measured: −3.7e-4 (shell4 3423-like,
/// 40 elements), −1.5e-4 (80), −7.0e-5 (shell9 MITC9 + EAS-9, 20 elements).
#[test]
fn tapered_cantilever_matches_beam_theory_with_variable_inertia() {
    let reference = beam_theory();
    for (label, element, nx) in [
        ("shell4", SHELL4, 40),
        ("shell4", SHELL4, 80),
        ("shell9", SHELL9, 20),
    ] {
        let delta = tip(element, nx, H1);
        let err = delta / reference - 1.0;
        eprintln!("tapered {label} nx = {nx}: δ = {delta:.6e}, beam theory {reference:.6e}, {err:+.3e}");
        assert!(
            err.abs() < 0.005,
            "{label} nx = {nx}: δ = {delta:e}, beam theory {reference:e} ({err:+.3e})"
        );
    }
    let uniform = tip(SHELL4, 40, H0);
    assert!(tip(SHELL4, 40, H1) / uniform > 1.6, "the taper has no effect");
}

/// The thin-plate and midplane energies take the thickness as a constant: a variable
/// thickness is refused with a message naming the cure.
#[test]
fn energies_without_a_thickness_field_refuse_a_taper() {
    let e = scene("variant = \"shell8\"", 4, H1)
        .build()
        .err()
        .expect("refused")
        .to_string();
    assert!(e.contains("variable thickness") && e.contains("continuum"), "{e}");
}
