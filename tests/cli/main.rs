//! The command-line tool on good and malformed scenes: every bad input exits non-zero with
//! a message naming the problem (and the line), and nothing panics.

mod registry;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn ancf() -> Command {
    Command::new(env!("CARGO_BIN_EXE_ancf"))
}

fn scene_text() -> String {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(root.join("scenes/ss-plate.toml"))
        .unwrap()
        .replace("nx = 16", "nx = 2")
        .replace("ny = 16", "ny = 2")
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn run(args: &[&str]) -> Output {
    ancf().args(args).output().expect("run ancf")
}

/// `ancf check` and `ancf run` both reject the scene with a message containing every
/// fragment in `expect`, exit code 1, no panic.
fn rejects(name: &str, text: &str, expect: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), name, text);
    let out_dir = dir.path().join("out");
    for args in [
        vec!["check", p.to_str().unwrap()],
        vec!["run", p.to_str().unwrap(), "--out", out_dir.to_str().unwrap()],
    ] {
        let out = run(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(
            out.status.code(),
            Some(1),
            "{name} {args:?}: exit status {:?}, stderr: {stderr}",
            out.status
        );
        assert!(!stderr.contains("panicked"), "{name}: panic: {stderr}");
        for e in expect {
            assert!(
                stderr.contains(e),
                "{name} {args:?}: message should contain {e:?}, got: {stderr}"
            );
        }
    }
}

#[test]
fn syntax_error_names_the_line() {
    let t = scene_text().replace("young = 1.0e7", "young = = 1.0e7");
    let line = t.lines().position(|l| l.contains("young = =")).unwrap() + 1;
    rejects("syntax.toml", &t, &["syntax.toml", &format!(":{line}:")]);
}

#[test]
fn unknown_field_is_named() {
    let t = scene_text().replace("poisson = 0.3", "poisson = 0.3\nyoungs = 2.0");
    let line = t.lines().position(|l| l.contains("youngs")).unwrap() + 1;
    rejects(
        "unknown.toml",
        &t,
        &["unknown field `youngs`", &format!(":{line}:")],
    );
}

#[test]
fn missing_material_is_named() {
    let t = scene_text().replace("[material]\nyoung = 1.0e7\npoisson = 0.3\n", "");
    rejects("nomaterial.toml", &t, &["missing field `material`"]);
}

#[test]
fn incompressible_poisson_ratio_is_rejected() {
    let t = scene_text().replace("poisson = 0.3", "poisson = 0.5");
    let line = t.lines().position(|l| l.contains("poisson = 0.5")).unwrap() + 1;
    rejects(
        "nu.toml",
        &t,
        &["material.poisson = 0.5", "< 0.5", &format!(":{line}:")],
    );
}

#[test]
fn support_on_a_missing_edge_is_named() {
    let t = scene_text().replacen("at = \"west\"", "at = \"westt\"", 1);
    rejects(
        "edge.toml",
        &t,
        &["support[0].at = \"westt\"", "no node set or point", "west"],
    );
}

#[test]
fn load_on_fixed_coordinates_only_is_rejected() {
    let t = scene_text().replace("at = \"center\"\nforce", "at = \"sw\"\nforce");
    rejects(
        "fixedload.toml",
        &t,
        &[
            "load[0].at = \"sw\"",
            "acts only on coordinates fixed by the supports",
        ],
    );
}

#[test]
fn non_positive_thickness_is_rejected() {
    let t = scene_text().replace("thickness = 0.01", "thickness = -0.01");
    rejects("h.toml", &t, &["geometry.thickness = -0.01", "positive"]);
}

#[test]
fn unknown_variant_lists_the_known_ones() {
    let t = scene_text().replace("variant = \"thin48-c1\"", "variant = \"thin99\"");
    rejects("variant.toml", &t, &["unknown variant \"thin99\"", "thin36-c0"]);
}

#[test]
fn zero_elements_are_rejected() {
    let t = scene_text().replace("nx = 2", "nx = 0");
    rejects("mesh.toml", &t, &["mesh.nx = 0"]);
}

#[test]
fn coordinate_kind_the_element_lacks_is_rejected() {
    let t = scene_text()
        .replace("variant = \"thin48-c1\"", "variant = \"thin36-c1\"")
        .replacen("kinds = [\"r\", \"r_y\"]", "kinds = [\"r\", \"r_xy\"]", 1);
    rejects("kind.toml", &t, &["\"r_xy\" is not a coordinate of thin36-c1"]);
}

/// The B5 shell scene (8-node midplane element) with its `[element]` lines replaced.
fn shell_scene(element: &str) -> String {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(root.join("scenes/b5-thin-sd.toml"))
        .unwrap()
        .replace("nx = 8", "nx = 2")
        .replace("ny = 8", "ny = 2")
        .replace("remedy = \"ri-membrane-shear\"", element)
}

#[test]
fn continuum_options_on_the_midplane_energy_are_rejected() {
    rejects(
        "eas-midplane.toml",
        &shell_scene("eas = \"yamashita5\""),
        &["apply to energy = \"continuum\""],
    );
}

#[test]
fn unknown_eas_space_lists_the_known_ones() {
    rejects(
        "eas-space.toml",
        &shell_scene("energy = \"continuum\"\neas = \"bogus\""),
        &["unknown variant `bogus`", "solid-shell9"],
    );
}

#[test]
fn empty_continuum_rule_is_rejected() {
    rejects(
        "rule.toml",
        &shell_scene("energy = \"continuum\"\nrule = [0, 3, 2]"),
        &["continuum rule [0, 3, 2]"],
    );
}

#[test]
fn ans_shear_on_the_bilinear_midplane_element_is_rejected() {
    rejects(
        "ans-shell4.toml",
        &shell_scene("remedy = \"ans-shear\"").replace("variant = \"shell8\"", "variant = \"shell4\""),
        &["applies to shell8 and shell9, not shell4"],
    );
}

#[test]
fn unknown_newton_option_is_named() {
    let t = scene_text().replace(
        "increment_tolerance = 1e-9",
        "increment_tolerance = 1e-9\nmax_iter = 3",
    );
    rejects("newton.toml", &t, &["unknown field `max_iter`"]);
}

#[test]
fn run_writes_results_and_refuses_to_overwrite() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "ok.toml", &scene_text());
    let out_dir = dir.path().join("out");
    let out = run(&["run", p.to_str().unwrap(), "--out", out_dir.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "run failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("center: displacement"), "summary: {stdout}");
    assert!(stdout.contains("converged in"), "summary: {stdout}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("result.json")).unwrap()).unwrap();
    assert_eq!(json["converged"], serde_json::Value::Bool(true));
    let w = json["points"]["center"]["displacement"][2].as_f64().unwrap();
    assert!(w < 0.0, "the plate deflects downward: {w}");
    // The supports carry the load: total reaction equals minus the applied force.
    let rz = json["reaction_force"][2].as_f64().unwrap();
    assert!((rz - 0.1).abs() < 1e-8, "reaction {rz}");
    let vtu = std::fs::read_to_string(out_dir.join("deformed.vtu")).unwrap();
    assert!(vtu.contains("UnstructuredGrid") && vtu.contains("displacement"));
    let before = std::fs::read(out_dir.join("result.json")).unwrap();
    // A second run without --force refuses and leaves the files alone.
    let again = run(&["run", p.to_str().unwrap(), "--out", out_dir.to_str().unwrap()]);
    assert_eq!(again.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&again.stderr).contains("--force"));
    assert_eq!(std::fs::read(out_dir.join("result.json")).unwrap(), before);
    let forced = run(&[
        "run",
        p.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
        "--force",
    ]);
    assert!(forced.status.success());
}
