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

/// The case (b) strip of `scenes/strip-end-moment.toml` on `variant`, 2 × 1 elements, its
/// end moment `m` per unit length along the free edge (dead or follower).
fn edge_moment_strip(variant: &str, m: [f64; 3], follower: bool) -> ancf::scene::BuiltScene {
    let load = format!("at = \"east\"\nmoment_per_length = {m:?}\nfollower = {follower}");
    let file = ancf_tests::scenes::scene_with(
        "strip-end-moment.toml",
        &[
            ("nx = 16", "nx = 2"),
            ("variant = \"thin48-c1\"", variant),
            (
                "at = \"east\"\nmoment_per_length = [0.0, -52.35987755982988, 0.0]",
                &load,
            ),
        ],
    );
    file.build().unwrap_or_else(|e| panic!("{e}"))
}

/// A rigid rotation of all coordinates about the origin (positions and slopes alike).
fn rotated(q: &[f64], r: &nalgebra::Rotation3<f64>) -> Vec<f64> {
    q.chunks(3)
        .flat_map(|v| {
            let x = r * nalgebra::Vector3::new(v[0], v[1], v[2]);
            [x[0], x[1], x[2]]
        })
        .collect()
}

#[test]
fn an_edge_moment_does_its_work_in_any_rotated_state() {
    // Rotated rigidly by a large rotation, the edge's generalized forces do the work
    // m·δφ per unit length under every infinitesimal rigid rotation δφ (δq = δφ × q for
    // every nodal vector, the cross slopes r_xy included): the dead moment as given, the
    // follower moment turned by the same rotation. The edge is b = 1 long. (The shell's
    // directors take the moment's part normal to them only.)
    let m = [0.7, -1.9, 0.4];
    for variant in [
        "variant = \"thin48-c1\"",
        "variant = \"thin36-c1\"",
        "variant = \"shell8\"",
    ] {
        // A shell node's frame is its director's smallest rotation from the reference (no
        // drilling information): a rotation about an axis normal to the director is one.
        let axis = if variant.contains("shell") {
            nalgebra::Vector3::new(0.3, 1.0, 0.0)
        } else {
            nalgebra::Vector3::new(0.2, 1.0, -0.4)
        };
        let r = nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), 2.3);
        for follower in [false, true] {
            // A drilling moment (about the plate normal z) has no director to act on in a
            // shell: the shell takes the two bending/twisting components only.
            let m = if variant.contains("shell") {
                [m[0], m[1], 0.0]
            } else {
                m
            };
            let built = edge_moment_strip(variant, m, follower);
            let model = &built.model;
            let q = rotated(model.reference_coordinates(), &r);
            let forces = model.configuration_forces(&q).unwrap();
            let coords = model.configuration_load_coordinates();
            let expect = if follower {
                r * nalgebra::Vector3::from(m)
            } else {
                nalgebra::Vector3::from(m)
            };
            for dphi in [
                nalgebra::Vector3::x(),
                nalgebra::Vector3::y(),
                nalgebra::Vector3::z(),
            ] {
                let mut work = 0.0;
                for (f, c) in forces.iter().zip(&coords) {
                    for (k, fk) in f.chunks(3).enumerate() {
                        let v = nalgebra::Vector3::new(q[c[3 * k]], q[c[3 * k + 1]], q[c[3 * k + 2]]);
                        work += nalgebra::Vector3::new(fk[0], fk[1], fk[2]).dot(&dphi.cross(&v));
                    }
                }
                // A shell's director takes no moment about itself: the part of the moment
                // along the current director (R e_z) does no work.
                let d = r * nalgebra::Vector3::z();
                let want = if variant.contains("shell") {
                    expect.dot(&dphi) - expect.dot(&d) * d.dot(&dphi)
                } else {
                    expect.dot(&dphi)
                };
                assert!(
                    (work - want).abs() < 1e-12,
                    "{variant} {follower}: {work} vs {want}"
                );
            }
        }
    }
}

#[test]
fn the_load_stiffness_of_moments_is_exact() {
    // The model's tangent under a follower edge moment and a dead point moment, at a
    // deformed state, against central differences of its residual.
    use ancf_core::system::StaticSystem;
    let built = edge_moment_strip("variant = \"thin48-c1\"", [3.0, -40.0, 1.0], true);
    let model = &built.model;
    assert!(!model.tangent_is_symmetric());
    let n = model.n_unknowns();
    let u: Vec<f64> = model
        .initial_unknowns()
        .iter()
        .enumerate()
        .map(|(i, x)| x + 0.05 * ((i as f64) * 0.37).sin())
        .collect();
    let mut r = vec![0.0; n];
    let mut k = vec![0.0; model.pattern().nnz()];
    model.residual_and_tangent(&u, 0.8, &mut r, &mut k).unwrap();
    let h = 1e-6;
    let p = model.pattern();
    let mut worst = 0.0f64;
    let scale = k.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    for j in 0..n {
        let (mut up, mut um) = (u.clone(), u.clone());
        up[j] += h;
        um[j] -= h;
        let (mut rp, mut rm) = (vec![0.0; n], vec![0.0; n]);
        model.residual(&up, 0.8, &mut rp).unwrap();
        model.residual(&um, 0.8, &mut rm).unwrap();
        for i in 0..n {
            let fd = (rp[i] - rm[i]) / (2.0 * h);
            let kij = p.find(i, j).map_or(0.0, |pos| k[pos]);
            worst = worst.max((kij - fd).abs());
        }
    }
    eprintln!("tangent vs central differences: {worst:e} of max |K| {scale:e}");
    assert!(worst < 1e-6 * scale, "{worst:e} vs {scale:e}");
}
