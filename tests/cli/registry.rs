//! The registry-driven commands: `ancf variants`, `ancf init` (its output passes
//! `ancf check` for every registered variant), `ancf reference` (equal to the committed
//! `docs/scenes.md`), and the bundled B1 scene's centre deflection to the bit.

use super::{ancf, run, write};
use ancf_elements::registry::Registry;
use std::path::Path;

#[test]
fn init_writes_a_scene_that_checks_for_every_variant() {
    let dir = tempfile::tempdir().unwrap();
    for v in Registry::standard().names() {
        let p = dir.path().join(format!("{v}.toml"));
        let out = run(&["init", "--variant", v, p.to_str().unwrap()]);
        assert!(
            out.status.success(),
            "init {v}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let out = run(&["check", p.to_str().unwrap()]);
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "check {v}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(stdout.contains(&format!("ok ({v},")), "{stdout}");
        // A second init refuses to overwrite the user's file.
        let again = run(&["init", "--variant", v, p.to_str().unwrap()]);
        assert!(!again.status.success());
        assert!(String::from_utf8_lossy(&again.stderr).contains("--force"));
    }
    let out = run(&["init", "--variant", "shell7"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown variant \"shell7\""));
}

#[test]
fn variants_lists_every_variant_with_its_options() {
    let out = run(&["variants"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for v in Registry::standard().variants() {
        assert!(
            text.contains(v.name()) && text.contains(v.description()),
            "{}",
            v.name()
        );
        for f in v.option_fields() {
            assert!(text.contains(f.key), "{}: option {}", v.name(), f.key);
        }
    }
    assert!(text.contains("yamashita5") && text.contains("solid-shell9"));
}

/// `docs/scenes.md` is `ancf reference`: regenerate it with
/// `cargo run --release -- reference > docs/scenes.md` when a declaration changes.
#[test]
fn scene_reference_document_is_current() {
    let out = run(&["reference"]);
    assert!(out.status.success());
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let committed = std::fs::read_to_string(root.join("docs/scenes.md")).expect("docs/scenes.md exists");
    assert!(
        String::from_utf8_lossy(&out.stdout) == committed,
        "docs/scenes.md is stale: run `cargo run --release -- reference > docs/scenes.md`"
    );
}

/// An option of another family, or a misspelled one, names itself, its line and the
/// options the family has.
#[test]
fn misplaced_options_name_the_family_options_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let text = super::scene_text().replace(
        "bending_rule = { gauss = 3 }",
        "bending_rule = { gauss = 3 }\nremedy = \"ri-membrane\"",
    );
    let p = write(dir.path(), "bad.toml", &text);
    let out = ancf().args(["check", p.to_str().unwrap()]).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("bad.toml:17:") || stderr.contains("bad.toml:20:"),
        "{stderr}"
    );
    assert!(
        stderr.contains("remedy") && stderr.contains("membrane_rule, bending_rule, curvature"),
        "{stderr}"
    );
}
