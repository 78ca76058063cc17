//! `ancf run` of eigen and dynamic scenes: outputs written, frequencies in result.json,
//! bad settings rejected with a message naming the field.

use super::{rejects, run, write};
use std::path::Path;

fn b6_text(n: usize) -> String {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(root.join("scenes/b6-free-plate.toml"))
        .unwrap()
        .replace("nx = 8", &format!("nx = {n}"))
        .replace("ny = 8", &format!("ny = {n}"))
}

#[test]
fn eigen_scene_writes_frequencies_modes_and_a_series() {
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "b6.toml", &b6_text(2));
    let out = dir.path().join("out");
    let o = run(&["run", p.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout} {}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(stdout.contains("zero-energy (rigid-body) mode"), "{stdout}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("result.json")).unwrap()).unwrap();
    assert_eq!(json["status"], "converged");
    assert_eq!(json["rigid_modes"], 6);
    let modes = json["modes"].as_array().unwrap();
    assert_eq!(modes.len(), 16);
    // Thesis Table 6 (2 × 2, ANCF RI ε_m + γ_t), mode 1: 35.4199 Hz.
    let f7 = modes[6]["frequency"].as_f64().unwrap();
    assert!((f7 / 35.4199 - 1.0).abs() < 1e-5, "{f7}");
    for i in 1..=16 {
        assert!(out.join(format!("mode-{i:02}.vtu")).is_file(), "mode {i}");
    }
    assert!(out.join("modes.pvd").is_file());
}

#[test]
fn eigen_and_dynamic_settings_are_checked() {
    let t = b6_text(2);
    rejects(
        "nodensity.toml",
        &t.replace("density = 7200.0\n", ""),
        &["needs the mass matrix", "material.density"],
    );
    rejects(
        "modes0.toml",
        &t.replace("modes = 16", "modes = 0"),
        &["analysis.eigen: modes = 0"],
    );
    rejects(
        "badkey.toml",
        &t.replace("modes = 16", "modes = 16\nshifts = 3.0"),
        &["unknown field `shifts`"],
    );
    rejects(
        "kind.toml",
        &t.replace("kind = \"eigen\"", "kind = \"modal\""),
        &["analysis.kind = \"modal\"", "\"eigen\"", "\"dynamic\""],
    );
    let d = t.replace("kind = \"eigen\"\n\n[analysis.eigen]\nmodes = 16", "kind = \"dynamic\"\nload_history = \"sometimes\"\n[analysis.dynamic]\ntime_step = 0.001\nend_time = 0.01");
    rejects(
        "history.toml",
        &d,
        &["analysis.load_history = \"sometimes\"", "constant, ramp, off"],
    );
    rejects(
        "rho.toml",
        &d.replace("load_history = \"sometimes\"\n", "")
            .replace("end_time = 0.01", "end_time = 0.01\nspectral_radius = 1.5"),
        &["analysis.dynamic: spectral_radius = 1.5"],
    );
}

/// Runs the bundled scene `name` with `from` replaced by `to` (e.g. a shorter end time) in a
/// temporary directory; returns the directory (kept alive) and the output folder.
fn run_bundled(name: &str, from: &str, to: &str) -> (tempfile::TempDir, std::path::PathBuf) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("scenes").join(name)).unwrap();
    assert!(text.contains(from), "{name} has no `{from}`");
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), name, &text.replace(from, to));
    let out = dir.path().join("out");
    let o = run(&[
        "run",
        p.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    (dir, out)
}

#[test]
fn dynamic_scene_writes_energies_and_a_series() {
    let (_dir, out) = run_bundled("cantilever-release.toml", "end_time = 1.1", "end_time = 0.11");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("result.json")).unwrap()).unwrap();
    assert_eq!(json["status"], "converged");
    assert_eq!(json["steps"], 50);
    // ρ∞ = 1, no damping, released: the total energy stays (drift far below 1e-6).
    assert!(
        json["energy_drift"].as_f64().unwrap() < 1e-6,
        "{}",
        json["energy_drift"]
    );
    let csv = std::fs::read_to_string(out.join("energy.csv")).unwrap();
    assert_eq!(csv.lines().count(), 52, "header + initial state + 50 steps");
    assert!(out.join("dynamic.pvd").is_file() && out.join("step-000050.vtu").is_file());
}

/// The bundled release with `[analysis.dynamic.adaptive]` (ρ∞ = 0.8): the run reaches
/// the end time exactly, and result.json reports the rejected steps and the range of the
/// accepted ones, which start below the scene's first step.
#[test]
fn adaptive_dynamic_scene_reports_its_steps() {
    let (_dir, out) = run_bundled(
        "cantilever-release.toml",
        "end_time = 1.1\nspectral_radius = 1.0",
        "end_time = 0.11\nspectral_radius = 0.8\n[analysis.dynamic.adaptive]\ntolerance = 1e-3",
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("result.json")).unwrap()).unwrap();
    assert_eq!(json["status"], "converged");
    assert_eq!(json["time"].as_f64(), Some(0.11));
    let (h_min, h_max) = (
        json["step_range"][0].as_f64().unwrap(),
        json["step_range"][1].as_f64().unwrap(),
    );
    assert!(0.0 < h_min && h_min <= h_max && h_min < 0.0022, "{h_min} {h_max}");
    assert!(json["rejected_steps"].as_u64().is_some());
    let steps = json["steps"].as_u64().unwrap() as usize;
    let csv = std::fs::read_to_string(out.join("energy.csv")).unwrap();
    assert_eq!(csv.lines().count(), steps + 2, "header + initial state + steps");
}

/// The bundled `scenes/spinning-plate.toml` (energy–momentum scheme), cut to 100 steps of
/// 10 ms: the linear and angular momentum written to `energy.csv` stay at their initial
/// values to 1e-10 relative, and the strain energy stays below 1e-10 of the kinetic energy.
#[test]
fn spinning_plate_scene_conserves_its_momenta() {
    let (_dir, out) = run_bundled("spinning-plate.toml", "end_time = 10.0", "end_time = 1.0");
    let csv = std::fs::read_to_string(out.join("energy.csv")).unwrap();
    let rows: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 101, "initial state + 100 steps");
    let (p0, l0) = (&rows[0][6..9], &rows[0][9..12]);
    let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    for r in &rows {
        let dp: Vec<f64> = r[6..9].iter().zip(p0).map(|(a, b)| a - b).collect();
        let dl: Vec<f64> = r[9..12].iter().zip(l0).map(|(a, b)| a - b).collect();
        assert!(norm(&dp) <= 1e-10 * norm(p0), "t = {}: ΔP {dp:?}", r[0]);
        assert!(norm(&dl) <= 1e-10 * norm(l0), "t = {}: ΔL {dl:?}", r[0]);
        assert!(
            r[2] <= 1e-10 * r[1],
            "t = {}: strain {} against kinetic {}",
            r[0],
            r[2],
            r[1]
        );
    }
}
