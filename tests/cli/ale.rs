//! `ancf run` of an ALE scene (issue 13, Done-when 5): the bundled B4 scene shortened to
//! one second writes its result, path, comparison, plots and report; bad `[analysis.ale]`
//! sections are refused with a message naming the field (the full-length numbers are
//! checked by `tests/tests/ale.rs`).

use super::{read_json, rejects, run, write};
use std::path::Path;

fn b4_text() -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/b4-moving-node.toml")).unwrap()
}

#[test]
fn shortened_b4_run_writes_its_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let text = b4_text().replace("end_time = 20.0", "end_time = 1.0").replace(
        "compare_at = [0.0, 4.0, 8.0, 12.0, 16.0, 20.0]",
        "compare_at = [0.0, 1.0]",
    );
    let scene = write(dir.path(), "b4.toml", &text);
    let out_dir = dir.path().join("out");
    let out = run(&[
        "run",
        scene.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
        "-q",
    ]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let r = read_json(&out_dir.join("result.json"));
    assert_eq!(r["status"], "converged");
    assert_eq!(r["analysis"], "ale");
    assert_eq!(r["steps"], 20);
    assert_eq!(r["unknowns"], 71);
    let comparisons = r["comparisons"].as_array().unwrap();
    assert_eq!(comparisons.len(), 2);
    // At t = 0 the run starts from the static equilibrium of the same element.
    assert!(comparisons[0]["displacement_error"].as_f64().unwrap().abs() < 1e-9);
    assert!((comparisons[1]["node_position"][0].as_f64().unwrap() - 0.41).abs() < 1e-12);
    for f in [
        "path.csv",
        "comparison.csv",
        "displacement.svg",
        "energy.svg",
        "report.md",
    ] {
        assert!(out_dir.join(f).is_file(), "{f} missing");
    }
    let path = std::fs::read_to_string(out_dir.join("path.csv")).unwrap();
    assert_eq!(path.lines().count(), 22, "header and 21 states");
    // A second run refuses to overwrite.
    let again = run(&[
        "run",
        scene.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
        "-q",
    ]);
    assert_eq!(again.status.code(), Some(1));
}

#[test]
fn bad_ale_sections_are_refused_naming_the_field() {
    let cases: &[(&str, &str, &str)] = &[
        (
            "columns = [0.0, 0.4, 1.0]",
            "columns = [0.0, 1.0]",
            "analysis.ale.columns: 2 values",
        ),
        (
            "columns = [0.0, 0.4, 1.0]",
            "columns = [0.0, 0.4, 0.9]",
            "must run from 0 to 1",
        ),
        (
            "{ column = 1, speed = 0.01 }",
            "{ column = 2, speed = 0.01 }",
            "analysis.ale.motion[0]",
        ),
        (
            "{ column = 1, speed = 0.01 }",
            "{ column = 1, speed = 0.1 }",
            "cross or meet by end_time",
        ),
        (
            "compare_at = [0.0,",
            "compare_at = [30.0,",
            "analysis.ale.compare_at: 30 s",
        ),
        (
            "kind = \"ale\"",
            "kind = \"dynamic\"",
            "[analysis.ale] applies to kind = \"ale\" only",
        ),
        ("density = 1000.0", "density = 0.0", "needs the inertia"),
        (
            "variant = \"thin36-c1\"",
            "variant = \"shell8\"",
            "needs a thin plate variant",
        ),
        (
            "variant = \"thin36-c1\"",
            "variant = \"thin36-c1\"\nbending_rule = { gauss = 4 }",
            "default options",
        ),
        (
            "kind = \"point\"",
            "kind = \"surface\"\nforce_per_area = [0.0, 0.0, -1.0]",
            "point loads at nodes only",
        ),
    ];
    for (k, (from, to, expect)) in cases.iter().enumerate() {
        let text = b4_text();
        assert!(text.contains(from), "case {k}: {from}");
        rejects(&format!("bad{k}.toml"), &text.replacen(from, to, 1), &[expect]);
    }
}
