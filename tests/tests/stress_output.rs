//! The strain and stress output of a run (`[output] fields`, `ancf::stress_output`), read
//! back as ParaView would read it (the `vtkio` reader of VTK XML files):
//!
//! * a run requesting every field writes, besides `displacement`, `w` and `element`, the
//!   arrays `<field>_<station>` for the requested stations (tensors with six components in
//!   ParaView's symmetric order, scalars with one) and `section_N/M/Q` (3, 3, 2 components)
//!   as point data with one tuple per point and as cell data with one per cell, and a
//!   `stress` section in `result.json` with the maximum of each field and its location;
//! * a run requesting none writes none of them, has no `stress` section and never enters
//!   the recovery path (`ancf_core::stress::recovered_points` unchanged).
//!
//! One test function: the counter is process-wide, so nothing else in this binary may
//! recover concurrently.

use ancf::scene::SceneFile;
use ancf::stress_output::{output_grid, recover_requested};
use ancf_core::stress::recovered_points;
use ancf_tests::scenes::scene_path;
use std::collections::BTreeMap;
use vtkio::model::{Attribute, DataSet, Piece};

/// Point and cell arrays of a VTU: name → (components, tuples).
type Arrays = BTreeMap<String, (usize, usize)>;

fn read_vtu(path: &std::path::Path) -> (usize, usize, Arrays, Arrays) {
    let vtk = vtkio::Vtk::import(path).unwrap_or_else(|e| panic!("vtkio reads {}: {e:?}", path.display()));
    let DataSet::UnstructuredGrid { pieces, .. } = vtk.data else {
        panic!("not an unstructured grid")
    };
    let Piece::Inline(piece) = &pieces[0] else {
        panic!("not an inline piece")
    };
    let arrays = |attrs: &[Attribute]| -> Arrays {
        attrs
            .iter()
            .map(|a| match a {
                Attribute::DataArray(d) => (d.name.clone(), (d.num_comp(), d.data.len() / d.num_comp())),
                Attribute::Field { name, .. } => (name.clone(), (0, 0)),
            })
            .collect()
    };
    (
        piece.num_points(),
        piece.cells.num_cells(),
        arrays(&piece.data.point),
        arrays(&piece.data.cell),
    )
}

/// Solve the bundled stress scene with `output` replacing its `[output]` fields line, and
/// write its VTU (the path of `ancf run`): the result, its JSON and the VTU's arrays.
fn run(fields_line: &str, dir: &std::path::Path) -> (serde_json::Value, usize, usize, Arrays, Arrays, usize) {
    let path = scene_path("cantilever-strip-stress.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let line = text
        .lines()
        .find(|l| l.starts_with("fields = "))
        .unwrap()
        .to_string();
    let file = SceneFile::parse(&path, text.replace(&line, fields_line)).expect("valid scene");
    let built = file.build().unwrap();
    let before = recovered_points();
    let (mut result, q) = ancf::run::solve(&file, &built, 0.0, None);
    assert!(result.converged, "{:?}", result.error);
    let stress = recover_requested(&file, &built, &q, &mut result);
    let m = *file.scene.output.resample.get_ref();
    let grid = output_grid(&built, &q, m, stress.as_ref());
    let vtu = dir.join("deformed.vtu");
    ancf::output::vtu::write_vtu(&vtu, &grid).unwrap();
    let recovered = recovered_points() - before;
    let (np, nc, points, cells) = read_vtu(&vtu);
    (
        serde_json::to_value(&result).unwrap(),
        np,
        nc,
        points,
        cells,
        recovered,
    )
}

#[test]
fn requested_fields_are_written_and_unrequested_ones_are_not_computed() {
    let dir = tempfile::tempdir().unwrap();
    // Nothing requested: no recovery, no arrays, no summary.
    let (json, np, nc, points, cells, recovered) = run("fields = [\"displacement\"]", dir.path());
    assert_eq!(
        recovered, 0,
        "a run without stress fields entered the recovery path"
    );
    assert!(json.get("stress").is_none(), "stress section without a request");
    assert_eq!(points.keys().cloned().collect::<Vec<_>>(), ["displacement", "w"]);
    assert_eq!(cells.keys().cloned().collect::<Vec<_>>(), ["element"]);
    assert_eq!(points["displacement"], (3, np));
    assert_eq!(cells["element"], (1, nc));

    // Everything requested.
    let all = "fields = [\"displacement\", \"green_lagrange\", \"pk2\", \"cauchy\", \"von_mises\", \
               \"section_forces\", \"energy_density\"]";
    let (json, np2, nc2, points, cells, recovered) = run(all, dir.path());
    assert_eq!((np2, nc2), (np, nc));
    let elements = 20;
    assert_eq!(nc, elements * 36, "20 elements of 6 × 6 cells");
    // 3 × 3 Gauss points × 3 surfaces per element
    assert_eq!(recovered, elements * 27);
    let mut expected: Vec<(String, usize)> = vec![
        ("section_N".into(), 3),
        ("section_M".into(), 3),
        ("section_Q".into(), 2),
    ];
    for station in ["top", "middle", "bottom"] {
        for (f, c) in [
            ("green_lagrange", 6),
            ("pk2", 6),
            ("cauchy", 6),
            ("von_mises", 1),
            ("energy_density", 1),
        ] {
            expected.push((format!("{f}_{station}"), c));
        }
    }
    for (name, comps) in &expected {
        assert_eq!(points.get(name), Some(&(*comps, np)), "point array {name}");
        assert_eq!(cells.get(name), Some(&(*comps, nc)), "cell array {name}");
    }
    assert_eq!(points.len(), expected.len() + 2, "{:?}", points.keys());
    assert_eq!(cells.len(), expected.len() + 1, "{:?}", cells.keys());
    // result.json: the maxima with their location
    let stress = json.get("stress").expect("stress section");
    assert_eq!(stress["material_points"], elements * 27);
    let maxima = stress["maxima"].as_object().unwrap();
    for f in [
        "green_lagrange",
        "pk2",
        "cauchy",
        "von_mises",
        "section_forces",
        "energy_density",
    ] {
        let m = &maxima[f];
        assert!(m["value"].as_f64().unwrap().abs() > 0.0, "{f}: {m}");
        assert!(m["element"].as_u64().unwrap() < elements as u64, "{f}: {m}");
        assert!(m["station"].is_string() && m["xi"].is_array(), "{f}: {m}");
    }
    // The largest stress is the bending stress at the root, in the first element.
    let pk2 = &maxima["pk2"];
    assert_eq!(pk2["element"], 0, "{pk2}");
    assert_eq!(pk2["component"], "11", "{pk2}");
    assert!(
        ["top", "bottom"].contains(&pk2["station"].as_str().unwrap()),
        "{pk2}"
    );
}
