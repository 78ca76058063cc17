//! Bad Gmsh meshes and scenes (issue 12, Done-when 7): each case edits the bundled
//! `scenes/hypar-gmsh.toml` or its mesh `scenes/hypar-shell9.msh`, and `ancf check` and
//! `ancf run` must both exit with status 1 and a message giving the cause, without a panic.

use super::run;
use std::path::Path;

/// One bad case: edits of the scene, edits of the mesh, the fragments of the message.
struct Case {
    name: &'static str,
    scene: &'static [(&'static str, &'static str)],
    mesh: &'static [(&'static str, &'static str)],
    expect: &'static [&'static str],
}

const CASES: &[Case] = &[
    Case {
        name: "version-2",
        scene: &[],
        mesh: &[("4.1 0 8", "2.2 0 8")],
        expect: &["MSH format version 2.2", "4.1 ASCII"],
    },
    Case {
        name: "binary",
        scene: &[],
        mesh: &[("4.1 0 8", "4.1 1 8")],
        expect: &["binary .msh file"],
    },
    Case {
        name: "triangles",
        scene: &[],
        mesh: &[("2 1 10 16", "2 1 9 16")],
        expect: &["6-node triangle elements are not supported", "quadrilaterals"],
    },
    Case {
        name: "missing-group",
        scene: &[("at = \"south\"", "at = \"rim\"")],
        mesh: &[],
        expect: &[
            "support[1].at = \"rim\"",
            "no node set or point of that name",
            "west",
        ],
    },
    Case {
        // The first quadrilateral's south edge collapsed onto its second corner.
        name: "degenerate-element",
        scene: &[],
        mesh: &[(
            "\n25 19 21 39 37 20 30 38 28 29\n",
            "\n25 21 21 39 37 21 30 38 28 29\n",
        )],
        expect: &["Gmsh element 25 is degenerate at its node 0"],
    },
    Case {
        name: "missing-file",
        scene: &[("file = \"hypar-shell9.msh\"", "file = \"nowhere.msh\"")],
        mesh: &[],
        expect: &["geometry.file = \"nowhere.msh\"", "cannot read"],
    },
    Case {
        name: "thin-variant",
        scene: &[("variant = \"shell9\"", "variant = \"thin48-c1\"")],
        mesh: &[],
        expect: &["thin elements share in-plane nodal slopes", "unstructured mesh"],
    },
    Case {
        name: "node-count",
        scene: &[("variant = \"shell9\"", "variant = \"shell4\"")],
        mesh: &[],
        expect: &["\"shell4\" has 4 nodes per element", "have 9"],
    },
    Case {
        name: "mesh-section",
        scene: &[("[element]", "[mesh]\nnx = 2\nny = 2\n\n[element]")],
        mesh: &[],
        expect: &["[mesh] does not apply to geometry.kind = \"gmsh\""],
    },
    Case {
        name: "unknown-node",
        scene: &[],
        mesh: &[(
            "\n25 19 21 39 37 20 30 38 28 29\n",
            "\n25 19 21 39 37 20 30 38 28 999\n",
        )],
        expect: &["refers to node 999"],
    },
];

#[test]
fn bad_meshes_give_the_cause() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let scene = std::fs::read_to_string(root.join("hypar-gmsh.toml")).unwrap();
    let mesh = std::fs::read_to_string(root.join("hypar-shell9.msh")).unwrap();
    for c in CASES {
        let dir = tempfile::tempdir().unwrap();
        let (mut s, mut m) = (scene.clone(), mesh.clone());
        for (from, to) in c.scene {
            assert!(s.contains(from), "{}: the scene has no {from:?}", c.name);
            s = s.replacen(from, to, 1);
        }
        for (from, to) in c.mesh {
            assert!(m.contains(from), "{}: the mesh has no {from:?}", c.name);
            m = m.replacen(from, to, 1);
        }
        std::fs::write(dir.path().join("hypar-shell9.msh"), &m).unwrap();
        let p = dir.path().join(format!("{}.toml", c.name));
        std::fs::write(&p, &s).unwrap();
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
                "{} {args:?}: stderr: {stderr}",
                c.name
            );
            assert!(!stderr.contains("panicked"), "{}: panic: {stderr}", c.name);
            for e in c.expect {
                assert!(
                    stderr.contains(e),
                    "{} {args:?}: message should contain {e:?}, got: {stderr}",
                    c.name
                );
            }
        }
    }
}

/// The bundled Gmsh scene runs through the CLI (`ancf check`, `ancf run`).
#[test]
fn bundled_gmsh_scene_runs() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes");
    let dir = tempfile::tempdir().unwrap();
    let scene = root.join("hypar-gmsh.toml");
    let out = run(&["check", scene.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let out_dir = dir.path().join("out");
    let out = run(&["run", scene.to_str().unwrap(), "--out", out_dir.to_str().unwrap()]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(stdout.contains("ne: displacement"), "{stdout}");
}
