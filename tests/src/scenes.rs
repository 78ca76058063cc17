//! Bundled scenes with overrides, solved through the same path as `ancf run`.

use ancf::run::{solve, RunResult};
use ancf::scene::SceneFile;
use std::path::{Path, PathBuf};

/// Path of a bundled scene.
pub fn scene_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes").join(name)
}

/// A bundled scene with textual replacements (`from`, `to`) applied.
pub fn scene_with(name: &str, replacements: &[(&str, &str)]) -> SceneFile {
    let path = scene_path(name);
    let mut text = std::fs::read_to_string(&path).expect("bundled scene");
    for (from, to) in replacements {
        assert!(text.contains(from), "scene {name} has no {from:?}");
        text = text.replace(from, to);
    }
    SceneFile::parse(&path, text).expect("valid scene")
}

/// Build and solve; panics with the scene error if the scene is invalid.
pub fn solve_scene(file: &SceneFile) -> RunResult {
    let built = file.build().unwrap_or_else(|e| panic!("{e}"));
    solve(file, &built, 0.0, None).0
}
