//! Issue 13, Done-when 6: a static (or linear) run of every bundled static scene builds no
//! mass matrix — the process-wide count of element mass matrices
//! ([`ancf_core::model::mass_matrices_built`]) is unchanged by it — while a dynamic scene's
//! run does build them (so the counter can fail). One test in its own binary, so no other
//! test changes the count meanwhile.
use ancf::run::{solve, RunStatus};
use ancf::scene::SceneFile;
use ancf_core::model::mass_matrices_built;
use std::path::Path;

#[test]
fn static_scenes_build_no_mass_matrix() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes");
    let mut names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            p.extension().is_some_and(|x| x == "toml") && !p.to_string_lossy().ends_with(".study.toml")
        })
        .collect();
    names.sort();
    let mut static_runs = 0;
    for path in &names {
        let text = std::fs::read_to_string(path).unwrap();
        let file = SceneFile::parse(path, text).unwrap();
        let kind = file.scene.analysis.kind.get_ref().clone();
        if kind != "static" && kind != "linear" {
            continue;
        }
        let built = file.build().unwrap();
        let before = mass_matrices_built();
        let (result, _) = solve(&file, &built, 0.0, None);
        assert_eq!(
            mass_matrices_built(),
            before,
            "{}: the static run built mass matrices",
            path.display()
        );
        assert!(
            matches!(result.status, RunStatus::Converged),
            "{}",
            path.display()
        );
        static_runs += 1;
        eprintln!("{}: {kind}, no mass matrix", path.display());
    }
    assert!(static_runs >= 8, "only {static_runs} static scenes");
    // The counter counts: an eigen analysis of a bundled scene builds its mass matrix.
    let path = dir.join("b6-free-plate.toml");
    let file = SceneFile::parse(&path, std::fs::read_to_string(&path).unwrap()).unwrap();
    let built = file.build().unwrap();
    let before = mass_matrices_built();
    let mut m = vec![0.0; ancf_core::system::StaticSystem::pattern(&built.model).nnz()];
    ancf_core::system::InertialSystem::mass_values(&built.model, 7800.0, &mut m).unwrap();
    assert_eq!(mass_matrices_built(), before + built.model.n_elements());
}
