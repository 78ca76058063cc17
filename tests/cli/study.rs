//! `ancf study`: axes without a path (a table of paths per value) and every case checked
//! before any is solved.

use super::{run, scene_text, write};

/// A study whose second value of a path-less axis changes two parts of the scene (the
/// variant and the analysis kind) runs both cases and labels them.
#[test]
fn a_pathless_axis_sets_several_paths_per_value() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "plate.toml", &scene_text());
    let study = r#"
title = "path-less axis"
base = "plate.toml"
output = "out/s"
quantity = { point = "center", component = "z" }

[[axis]]
name = "case"
values = [
    { "element.variant" = "thin36-c0" },
    { "element.variant" = "thin36-c0", "analysis.kind" = "linear" },
]
labels = ["nonlinear", "linear"]

[[axis]]
name = "mesh"
path = ["mesh.nx", "mesh.ny"]
values = [2, 4]
"#;
    let p = write(dir.path(), "s.study.toml", study);
    let out = run(&["study", p.to_str().unwrap(), "--jobs", "1"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let csv = std::fs::read_to_string(dir.path().join("out/s.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert_eq!(rows.len(), 4, "{csv}");
    // The linear rows take no Newton iteration; the nonlinear ones do.
    for row in &rows {
        let cols: Vec<&str> = row.split(',').collect();
        let iterations: usize = cols[cols.len() - 4].parse().unwrap();
        if row.starts_with("linear") {
            assert_eq!(iterations, 0, "{row}");
        } else {
            assert!(row.starts_with("nonlinear") && iterations > 0, "{row}");
        }
    }
}

/// A study with one bad case fails before solving anything, naming the case and the
/// problem, and writes no output; a path-less value that is not a table is refused.
#[test]
fn every_case_is_checked_before_any_is_solved() {
    let dir = tempfile::tempdir().unwrap();
    write(dir.path(), "plate.toml", &scene_text());
    let study = r#"
title = "one bad case"
base = "plate.toml"
output = "out/s"
quantity = { point = "center", component = "z" }

[[axis]]
name = "variant"
path = "element.variant"
values = ["thin48-c1", "no-such-element"]

[[axis]]
name = "mesh"
path = ["mesh.nx", "mesh.ny"]
values = [2, 4, 8]
"#;
    let p = write(dir.path(), "s.study.toml", study);
    let out = run(&["study", p.to_str().unwrap(), "--jobs", "1"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(!stderr.contains("panicked"), "{stderr}");
    for e in ["variant=no-such-element", "no-such-element", "no case was solved"] {
        assert!(stderr.contains(e), "message should contain {e:?}: {stderr}");
    }
    assert!(!dir.path().join("out/s.csv").exists());

    let bad = study.replace("path = \"element.variant\"\n", "");
    let p = write(dir.path(), "bad.study.toml", &bad);
    let out = run(&["study", p.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(stderr.contains("tables of paths and values"), "{stderr}");
}
