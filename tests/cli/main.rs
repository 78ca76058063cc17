//! The command-line tool on good and malformed scenes: every bad input exits non-zero with
//! a message naming the problem (and the line), and nothing panics.

mod ale;
mod gmsh;
mod malformed;
mod modal;
mod registry;
mod study;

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
        &["unknown EAS space \"bogus\"", "yamashita5", "solid-shell9"],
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
        &["applies to the 8- and 9-node elements, not shell4"],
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

// ---- Issue 11: trustworthy solves ------------------------------------------------------

/// The small plate scene without any `[[support]]`.
fn without_supports(t: &str) -> String {
    let mut out = String::new();
    for block in t.split("\n\n") {
        if !block.trim_start().starts_with("[[support]]") {
            out += block;
            out += "\n\n";
        }
    }
    out
}

#[test]
fn no_supports_names_the_six_rigid_body_modes() {
    let t = without_supports(&scene_text());
    assert!(!t.contains("[[support]]"));
    rejects(
        "nosupport.toml",
        &t,
        &[
            "can move as a rigid body",
            "translation in x",
            "translation in y",
            "translation in z",
            "rotation about x",
            "rotation about y",
            "rotation about z",
            // Each mode names the node, nodal vector and component it moves most ...
            "translation in x (moves node 0 at (0, 0, 0), r, component x)",
            "rotation about z (moves node 0 at (0, 0, 0), r, component x)",
            // ... and the supports that would remove all six: a node fixed in x, y, z
            // and z at two more nodes and y at one.
            "likely missing: supports fixing node 0 at (0, 0, 0), r, component x; node 0 at (0, 0, 0), r, component y; \
             node 0 at (0, 0, 0), r, component z; node 6 at (0, 1, 0), r, component z; node 2 at (1, 0, 0), r, \
             component z; node 2 at (1, 0, 0), r, component y (",
        ],
    );
}

#[test]
fn z_supports_only_name_the_in_plane_rigid_body_modes() {
    let t = scene_text()
        .replace(
            "kinds = [\"r\", \"r_y\"]",
            "kinds = [\"r\"]\ncomponents = [\"z\"]",
        )
        .replace(
            "kinds = [\"r\", \"r_x\"]",
            "kinds = [\"r\"]\ncomponents = [\"z\"]",
        );
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "zonly.toml", &t);
    let out = run(&["check", p.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains(
            "translation in x (moves node 0 at (0, 0, 0), r, component x); translation in y (moves node 0 \
             at (0, 0, 0), r, component y); rotation about z (moves node 0 at (0, 0, 0), r, component x) —"
        ),
        "{stderr}"
    );
    // Fixing r in x, y at one node and r in y at a second removes the three modes.
    assert!(
        stderr.contains(
            "likely missing: supports fixing node 0 at (0, 0, 0), r, component x; node 0 at (0, 0, 0), r, \
             component y; node 2 at (1, 0, 0), r, component y ("
        ),
        "{stderr}"
    );
    assert!(
        !stderr.contains("translation in z") && !stderr.contains("rotation about x"),
        "{stderr}"
    );
    rejects(
        "zonly.toml",
        &t,
        &["can move as a rigid body", "rotation about z"],
    );
}

#[test]
fn nothing_to_solve_is_reported() {
    let t = without_supports(&scene_text()).replace(
        "[[load]]\nkind = \"point\"\nat = \"center\"\nforce = [0.0, 0.0, -0.1]",
        "[[support]]\nat = \"all\"\nkinds = [\"all\"]",
    );
    rejects("allfixed.toml", &t, &["nothing to solve", "0 unknowns"]);
}

#[test]
fn no_load_is_reported() {
    let t = scene_text().replace("force = [0.0, 0.0, -0.1]", "force = [0.0, 0.0, 0.0]");
    rejects("noload.toml", &t, &["no load", "[[load]]"]);
}

fn read_json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The B5 cantilever (4 × 4 shell8) compressed in its plane by 23 times its Euler load
/// `π² E I / (4 L²) = 4.3e4 N`: the flat state is an equilibrium, and Newton converges on
/// it; it is unstable and says so, with the count of negative pivots.
#[test]
fn compressed_cantilever_reports_unstable_equilibrium() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let t = std::fs::read_to_string(root.join("scenes/b5-thin-sd.toml"))
        .unwrap()
        .replace("nx = 8", "nx = 4")
        .replace("ny = 8", "ny = 4")
        .replace(
            "kind = \"point\"\nat = \"ne\"\nforce = [0.0, 0.0, -100.0]",
            "kind = \"line\"\nat = \"east\"\nforce_per_length = [-1.0e6, 0.0, 0.0]",
        )
        .replace("vtu = true", "vtu = false");
    assert!(t.contains("force_per_length"));
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "compressed.toml", &t);
    let out_dir = dir.path().join("out");
    let out = run(&["run", p.to_str().unwrap(), "--out", out_dir.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("warning: the converged equilibrium is unstable"),
        "{stdout}"
    );
    let r = read_json(&out_dir.join("result.json"));
    let w = r["warnings"].as_array().unwrap();
    let unstable: Vec<_> = w.iter().filter(|w| w["kind"] == "unstable_equilibrium").collect();
    assert_eq!(unstable.len(), 1, "{w:?}");
    let n = r["newton"]["steps"].as_array().unwrap().last().unwrap()["negative_pivots"]
        .as_u64()
        .unwrap();
    assert!(n >= 1);
    assert!(
        unstable[0]["message"]
            .as_str()
            .unwrap()
            .contains(&format!("has {n} negative")),
        "{unstable:?}"
    );
    println!("{stdout}");
}

#[test]
fn round_off_floor_above_the_tolerance_is_reported() {
    let t = scene_text().replace("residual_tolerance = 1e-6", "residual_tolerance = 1e-16");
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "tight.toml", &t);
    let out_dir = dir.path().join("out");
    let out = run(&["run", p.to_str().unwrap(), "--out", out_dir.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{stdout}");
    assert!(stdout.contains("TOLERANCE NOT MET"), "{stdout}");
    assert!(stdout.contains("warning: residual tolerance not met"), "{stdout}");
    assert!(
        stdout.contains("requested residual_tolerance = 1.0e-16"),
        "{stdout}"
    );
    let r = read_json(&out_dir.join("result.json"));
    assert_eq!(r["status"], "converged");
    assert_eq!(r["newton"]["convergence"]["tolerance_met"], false);
    assert_eq!(r["warnings"][0]["kind"], "round_off_floor");
    // Under round_off = "error" the run fails with the same numbers.
    let t = t.replace(
        "residual_tolerance = 1e-16",
        "residual_tolerance = 1e-16\nround_off = \"error\"",
    );
    let p = write(dir.path(), "tight-error.toml", &t);
    let out_dir = dir.path().join("out2");
    let out = run(&["run", p.to_str().unwrap(), "--out", out_dir.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("round-off limits the relative residual"),
        "{stderr}"
    );
    assert_eq!(read_json(&out_dir.join("result.json"))["status"], "failed");
}

#[test]
fn result_json_carries_status_version_and_scene_hash() {
    let dir = tempfile::tempdir().unwrap();
    let text = scene_text();
    let p = write(dir.path(), "ok.toml", &text);
    let out_dir = dir.path().join("out");
    let out = run(&["run", p.to_str().unwrap(), "--out", out_dir.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(0));
    let r = read_json(&out_dir.join("result.json"));
    assert_eq!(r["status"], "converged");
    assert_eq!(r["last_converged_load_factor"], 1.0);
    assert_eq!(r["program_version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(r["scene_hash"], ancf::run::text_hash(&text));
    assert!(r["warnings"].as_array().unwrap().is_empty());
    assert_eq!(r["newton"]["convergence"]["tolerance_met"], true);
    // No terminal: one log line per load step on stderr.
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("step 0: λ = 1.000000 converged"), "{stderr}");
    let quiet = run(&[
        "run",
        p.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
        "--force",
        "-q",
    ]);
    assert_eq!(quiet.status.code(), Some(0));
    assert!(quiet.stderr.is_empty() && quiet.stdout.is_empty());
    // No temporary files left behind.
    let names: Vec<String> = std::fs::read_dir(&out_dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    assert_eq!(names.len(), 2, "{names:?}");
}

/// A VTU that cannot be written (here: a directory stands where the file goes) fails the
/// run, but result.json is complete and names the failure.
#[test]
fn vtu_write_failure_leaves_a_complete_result_json() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "ok.toml", &scene_text());
    let out_dir = dir.path().join("out");
    std::fs::create_dir_all(out_dir.join("deformed.vtu")).unwrap();
    let out = run(&[
        "run",
        p.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
        "--force",
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("deformed.vtu"), "{stderr}");
    let r = read_json(&out_dir.join("result.json"));
    assert_eq!(r["status"], "converged");
    assert!(r["points"]["center"]["displacement"][2].as_f64().unwrap() < 0.0);
    let w = r["warnings"].as_array().unwrap();
    assert!(w.iter().any(|w| w["kind"] == "output"), "{w:?}");
}

/// The thin B5 cantilever: a solve of several seconds over many load steps.
fn long_scene() -> String {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(root.join("scenes/b5-thin-sd.toml"))
        .unwrap()
        .replace("thickness = 0.01", "thickness = 1e-4")
        .replace("force = [0.0, 0.0, -100.0]", "force = [0.0, 0.0, -1.0]")
        .replace("vtu = true", "vtu = false")
}

/// Starts `ancf run` and waits until `steps` load steps converged (stderr log lines).
fn start_and_wait(scene: &Path, out_dir: &Path, steps: usize) -> std::process::Child {
    use std::io::BufRead;
    let mut child = ancf()
        .args([
            "run",
            scene.to_str().unwrap(),
            "--out",
            out_dir.to_str().unwrap(),
            "--force",
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let stderr = child.stderr.take().unwrap();
    let mut lines = std::io::BufReader::new(stderr).lines();
    let mut seen = 0;
    while seen < steps {
        let line = lines.next().expect("the solve logs its steps").unwrap();
        if line.contains("converged in") {
            seen += 1;
        }
    }
    // Keep draining stderr so that the child never blocks on a full pipe.
    std::thread::spawn(move || for _ in lines {});
    child
}

fn signal(child: &std::process::Child, sig: &str) {
    let ok = Command::new("kill")
        .args([sig, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(ok.success());
}

/// Done-when 3 of issue 11: SIGINT ends the solve cleanly; result.json holds the last
/// converged state, marked interrupted, with its load factor.
#[test]
fn sigint_writes_the_last_converged_state_marked_interrupted() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "long.toml", &long_scene());
    let out_dir = dir.path().join("out");
    let mut child = start_and_wait(&p, &out_dir, 3);
    signal(&child, "-INT");
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(130));
    let r = read_json(&out_dir.join("result.json"));
    assert_eq!(r["status"], "interrupted");
    let lam = r["last_converged_load_factor"].as_f64().unwrap();
    assert!(lam > 0.0 && lam < 1.0, "λ = {lam}");
    let converged: Vec<f64> = r["newton"]["steps"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|s| s["converged"] == true)
        .map(|s| s["load_factor"].as_f64().unwrap())
        .collect();
    assert!(converged.len() >= 3);
    assert_eq!(*converged.last().unwrap(), lam);
    assert!(r["points"]["ne"]["displacement"][2].as_f64().unwrap() < 0.0);
}

/// Done-when 3 of issue 11: a rerun killed by SIGKILL never leaves the old run's complete
/// result.json behind: the file says `running` and carries the new scene's hash.
#[test]
fn sigkill_during_a_rerun_never_leaves_the_old_result() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("out");
    let first = write(dir.path(), "first.toml", &scene_text());
    let out = run(&["run", first.to_str().unwrap(), "--out", out_dir.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(0));
    assert_eq!(read_json(&out_dir.join("result.json"))["status"], "converged");
    let text = long_scene();
    let p = write(dir.path(), "long.toml", &text);
    let mut child = start_and_wait(&p, &out_dir, 1);
    signal(&child, "-KILL");
    let _ = child.wait().unwrap();
    let r = read_json(&out_dir.join("result.json"));
    assert_eq!(r["status"], "running");
    assert_eq!(r["scene_hash"], ancf::run::text_hash(&text));
    assert!(!out_dir.join("deformed.vtu").exists());
}
