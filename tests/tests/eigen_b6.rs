//! B6 (thesis Section 19.2, Tables 6–8): free square plate eigenfrequencies.
use ancf::scene::SceneFile;
use ancf_core::system::StaticSystem;
use ancf_solvers::eigen::{solve_eigen, EigenMethod, EigenOptions};
use std::path::Path;

fn plate(n: usize, remedy: &str) -> ancf::scene::BuiltScene {
    let text = format!(
        "[geometry]\nkind = \"rectangle\"\nlx = 1.0\nly = 1.0\nthickness = 0.01\n[mesh]\nnx = {n}\nny = {n}\n\
         [element]\nvariant = \"shell8\"\nremedy = \"{remedy}\"\n[material]\nyoung = 2.1e11\npoisson = 0.3\ndensity = 7200.0\n"
    );
    SceneFile::parse(Path::new("b6.toml"), text).unwrap().build().unwrap()
}

#[test]
fn scratch() {
    for n in [2usize, 4, 8] {
        for remedy in ["ri-membrane-shear", "unmodified"] {
            let b = plate(n, remedy);
            let u = b.model.initial_unknowns();
            for method in [EigenMethod::Dense, EigenMethod::Sparse] {
                let o = EigenOptions { modes: 16, method, ..Default::default() };
                let t = std::time::Instant::now();
                let s = solve_eigen(&b.model, &u, 0.0, 7200.0, &o).unwrap();
                let f: Vec<String> = s.modes.iter().map(|m| format!("{:.4}{}", m.frequency, if m.rigid {"r"} else {""})).collect();
                println!("{n} {remedy} {method:?} {:.2}s sub {} sturm {} : {}", t.elapsed().as_secs_f64(), s.subspace, s.sturm_verified, f.join(" "));
            }
        }
    }
}
