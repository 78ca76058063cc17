//! Malformed and extreme scenes, table-driven (issue 11, done-when 5): each case edits the
//! small plate scene, and `ancf check` and `ancf run` must both exit with status 1 and a
//! message naming the field at fault — and its line where the case says which — without a
//! panic. One case per message class: parse and type errors, duplicate keys, magnitudes the
//! computation cannot represent, geometry against thickness, Newton options, output
//! settings, names of sets and points, load fields, supports and the size guard.

use super::{rejects, run, scene_text, write};

/// One malformed scene: textual edits of [`scene_text`], the fragments the message must
/// contain, and a text whose line the message must name (`None`: no line check).
struct Case {
    name: &'static str,
    edits: &'static [(&'static str, &'static str)],
    expect: &'static [&'static str],
    line_of: Option<&'static str>,
}

const fn case(
    name: &'static str,
    edits: &'static [(&'static str, &'static str)],
    expect: &'static [&'static str],
    line_of: Option<&'static str>,
) -> Case {
    Case {
        name,
        edits,
        expect,
        line_of,
    }
}

const NEWTON: &str = "increment_tolerance = 1e-9";

const CASES: &[Case] = &[
    // Extreme magnitudes: named as the field, not as a zero-area element or a rigid mode.
    case(
        "thickness-1e300",
        &[("thickness = 0.01", "thickness = 1e300")],
        &["geometry.thickness = 1e300", "outside the range"],
        Some("thickness = 1e300"),
    ),
    case(
        "lx-1e-300",
        &[("lx = 1.0", "lx = 1e-300")],
        &["geometry.lx = 1e-300", "outside the range"],
        Some("lx = 1e-300"),
    ),
    case(
        "ly-1e300",
        &[("ly = 1.0", "ly = 1e300")],
        &["geometry.ly = 1e300", "other consistent units"],
        Some("ly = 1e300"),
    ),
    case(
        "young-1e-300",
        &[("young = 1.0e7", "young = 1e-300")],
        &["material.young = 1e-300", "outside the range"],
        Some("young = 1e-300"),
    ),
    case(
        "young-1e300",
        &[("young = 1.0e7", "young = 1e300")],
        &["material.young = 1e300", "outside the range"],
        Some("young = 1e300"),
    ),
    case(
        "young-negative",
        &[("young = 1.0e7", "young = -1.0e7")],
        &["material.young = -10000000", "positive"],
        Some("young = -1.0e7"),
    ),
    case(
        "young-nan",
        &[("young = 1.0e7", "young = nan")],
        &["material.young = NaN", "positive and finite"],
        Some("young = nan"),
    ),
    case(
        "young-inf",
        &[("young = 1.0e7", "young = inf")],
        &["material.young = inf", "positive and finite"],
        Some("young = inf"),
    ),
    case(
        "poisson-minus-one",
        &[("poisson = 0.3", "poisson = -1.0")],
        &["material.poisson = -1", "-1 < poisson < 0.5"],
        Some("poisson = -1.0"),
    ),
    case(
        "poisson-above-half",
        &[("poisson = 0.3", "poisson = 0.7")],
        &["material.poisson = 0.7"],
        Some("poisson = 0.7"),
    ),
    case(
        "density-negative",
        &[("poisson = 0.3", "poisson = 0.3\ndensity = -1.0")],
        &["material.density = -1", "non-negative"],
        Some("density = -1.0"),
    ),
    // Geometry against the thickness.
    case(
        "thickness-above-span",
        &[("thickness = 0.01", "thickness = 2.0")],
        &["geometry.thickness", "larger than the plate"],
        Some("thickness = 2.0"),
    ),
    case(
        "degenerate-elements",
        &[("lx = 1.0", "lx = 1e-20")],
        &["geometry.lx", "degenerate against the thickness"],
        Some("lx = 1e-20"),
    ),
    case(
        "aspect-ratio-on-rectangle",
        &[("thickness = 0.01", "thickness = 0.01\naspect_ratio = 2.0")],
        &["geometry.aspect_ratio applies to kind = \"four-area\" only"],
        Some("aspect_ratio = 2.0"),
    ),
    case(
        "four-area-odd-mesh",
        &[
            ("kind = \"rectangle\"", "kind = \"four-area\"\naspect_ratio = 2.0"),
            ("nx = 2", "nx = 3"),
        ],
        &["mesh.nx = 3", "even element counts"],
        Some("nx = 3"),
    ),
    case(
        "geometry-kind",
        &[("kind = \"rectangle\"", "kind = \"circle\"")],
        &[
            "geometry.kind = \"circle\"",
            "\"rectangle\", \"four-area\", \"annulus\", \"cylinder\", \"sphere\", \"twisted-strip\" or \"gmsh\"",
        ],
        Some("kind = \"circle\""),
    ),
    // Types and syntax: the field named, in words.
    case(
        "nx-float",
        &[("nx = 2", "nx = 4.0")],
        &["mesh.nx", "whole number", "without a decimal point"],
        Some("nx = 4.0"),
    ),
    case(
        "nx-negative",
        &[("nx = 2", "nx = -2")],
        &["mesh.nx", "whole number"],
        Some("nx = -2"),
    ),
    case(
        "nx-string",
        &[("nx = 2", "nx = \"two\"")],
        &["mesh.nx", "invalid type: string \"two\""],
        Some("nx = \"two\""),
    ),
    case(
        "nx-too-large",
        &[("nx = 2", "nx = 5000")],
        &["mesh.nx = 5000", "between 1 and 4096"],
        Some("nx = 5000"),
    ),
    case(
        "duplicate-key",
        &[("poisson = 0.3", "poisson = 0.3\npoisson = 0.2")],
        &["material.poisson is given twice"],
        Some("poisson = 0.2"),
    ),
    case(
        "duplicate-table",
        &[(
            "[mesh]\nnx = 2\nny = 2\n",
            "[mesh]\nnx = 2\nny = 2\n\n[mesh]\nnx = 3\n",
        )],
        &["table [mesh] is given twice"],
        None,
    ),
    case(
        "force-length",
        &[("force = [0.0, 0.0, -0.1]", "force = [0.0, 0.0]")],
        &["load[0].force", "invalid length 2", "[x, y, z]"],
        Some("force = [0.0, 0.0]"),
    ),
    case(
        "force-nan",
        &[("force = [0.0, 0.0, -0.1]", "force = [0.0, 0.0, nan]")],
        &["load[0].force is not finite"],
        None,
    ),
    case(
        "title-type",
        &[("title = \"B1", "title = 3 # \"")],
        &["title: invalid type: integer `3`, expected a string"],
        Some("title = 3"),
    ),
    // Newton options: each error at the option's own line, not at analysis.kind.
    case(
        "max-iterations-zero",
        &[(NEWTON, "increment_tolerance = 1e-9\nmax_iterations = 0")],
        &["analysis.newton.max_iterations must be ≥ 1"],
        Some("max_iterations = 0"),
    ),
    case(
        "residual-tolerance-negative",
        &[("residual_tolerance = 1e-6", "residual_tolerance = -1e-6")],
        &["analysis.newton.residual_tolerance must be finite and ≥ 0"],
        Some("residual_tolerance = -1e-6"),
    ),
    case(
        "cut-factor",
        &[(
            NEWTON,
            "increment_tolerance = 1e-9\nstepping = { cut_factor = 2.0 }",
        )],
        &["analysis.newton.stepping.cut_factor must be in (0, 1)"],
        Some("cut_factor = 2.0"),
    ),
    case(
        "max-steps-zero",
        &[(
            NEWTON,
            "increment_tolerance = 1e-9\n\n[analysis.newton.stepping]\nmax_steps = 0",
        )],
        &["analysis.newton.stepping.max_steps must be ≥ 1"],
        Some("max_steps = 0"),
    ),
    case(
        "min-step-above-one",
        &[(
            NEWTON,
            "increment_tolerance = 1e-9\nstepping = { min_step = 2.0 }",
        )],
        &["analysis.newton.stepping.min_step must be in (0, 1]"],
        Some("min_step = 2.0"),
    ),
    case(
        "analysis-kind",
        &[("kind = \"static\"", "kind = \"modal\"")],
        &[
            "analysis.kind = \"modal\"",
            "must be one of \"static\", \"linear\", \"eigen\", \"dynamic\"",
        ],
        Some("kind = \"modal\""),
    ),
    // Output settings: out of range is an error, never clamped silently.
    case(
        "resample-zero",
        &[("resample = 6", "resample = 0")],
        &["output.resample = 0", "between 1 and 64"],
        Some("resample = 0"),
    ),
    case(
        "resample-too-large",
        &[("resample = 6", "resample = 65")],
        &["output.resample = 65", "between 1 and 64"],
        Some("resample = 65"),
    ),
    case(
        "output-field",
        &[(
            "resample = 6",
            "resample = 6\nfields = [\"displacement\", \"stress\"]",
        )],
        &[
            "output.fields",
            "unknown field \"stress\"",
            "green_lagrange, pk2, cauchy",
        ],
        Some("fields = "),
    ),
    case(
        "output-surface",
        &[(
            "resample = 6",
            "resample = 6\nfields = [\"pk2\"]\nsurfaces = [\"upper\"]",
        )],
        &[
            "output.surfaces",
            "unknown surface \"upper\"",
            "top, middle, bottom",
        ],
        Some("surfaces = "),
    ),
    case(
        "output-point",
        &[("points = [\"center\"]", "points = [\"centre\"]")],
        &["output.points = \"centre\"", "no point of that name"],
        Some("points = [\"centre\"]"),
    ),
    // Supports and loads: names, kinds, components and fields.
    case(
        "support-components",
        &[(
            "kinds = [\"r\", \"r_y\"]",
            "kinds = [\"r\", \"r_y\"]\ncomponents = [\"w\"]",
        )],
        &["support[0].components: \"w\" is not one of x, y, z"],
        Some("components = [\"w\"]"),
    ),
    case(
        "support-kinds-empty",
        &[("kinds = [\"r\", \"r_y\"]", "kinds = []")],
        &["support[0].kinds is empty"],
        Some("kinds = []"),
    ),
    case(
        "load-kind",
        &[("kind = \"point\"", "kind = \"pressure\"")],
        &[
            "load[0].kind = \"pressure\"",
            "point, line, surface, gravity or moment",
        ],
        Some("kind = \"pressure\""),
    ),
    case(
        "load-field-not-applicable",
        &[(
            "force = [0.0, 0.0, -0.1]",
            "force = [0.0, 0.0, -0.1]\nforce_per_area = [0.0, 0.0, 1.0]",
        )],
        &["load[0].force_per_area does not apply to a load of kind \"point\""],
        None,
    ),
    case(
        "load-missing-force",
        &[("force = [0.0, 0.0, -0.1]", "")],
        &["load[0] of kind \"point\" needs force"],
        None,
    ),
    case(
        "line-load-on-a-point",
        &[(
            "kind = \"point\"\nat = \"center\"\nforce = [0.0, 0.0, -0.1]",
            "kind = \"line\"\nat = \"center\"\nforce_per_length = [0.0, 0.0, -0.1]",
        )],
        &["load[0].at = \"center\"", "no element edge lies on it"],
        None,
    ),
    case(
        "gravity-without-density",
        &[(
            "kind = \"point\"\nat = \"center\"\nforce = [0.0, 0.0, -0.1]",
            "kind = \"gravity\"\nacceleration = [0.0, 0.0, -9.81]",
        )],
        &["a gravity load needs material.density > 0"],
        None,
    ),
    case(
        "load-point-name",
        &[("at = \"center\"", "at = \"middle\"")],
        &["load[0].at = \"middle\"", "no point of that name"],
        Some("at = \"middle\""),
    ),
    case(
        "unknown-table",
        &[("[analysis]", "[solver]\nx = 1\n\n[analysis]")],
        &["unknown field `solver`"],
        None,
    ),
    case(
        "element-option-type",
        &[("membrane_rule = { gauss = 3 }", "membrane_rule = 3")],
        &["element:", "membrane_rule"],
        Some("membrane_rule = 3"),
    ),
];

fn edited(c: &Case) -> String {
    let mut t = scene_text();
    for (from, to) in c.edits {
        assert!(t.contains(from), "{}: the scene has no {from:?}", c.name);
        t = t.replacen(from, to, 1);
    }
    t
}

#[test]
fn malformed_scenes_name_the_field_and_line() {
    assert!(CASES.len() >= 30, "{} cases", CASES.len());
    let mut names: Vec<&str> = CASES.iter().map(|c| c.name).collect();
    names.sort_unstable();
    names.dedup();
    assert_eq!(names.len(), CASES.len(), "case names are unique");
    for c in CASES {
        let t = edited(c);
        let mut expect: Vec<String> = c.expect.iter().map(|s| s.to_string()).collect();
        if let Some(marker) = c.line_of {
            let line = t
                .lines()
                .position(|l| l.contains(marker))
                .unwrap_or_else(|| panic!("{}: no line contains {marker:?}", c.name))
                + 1;
            expect.push(format!("{}.toml:{line}:", c.name));
        }
        let expect: Vec<&str> = expect.iter().map(String::as_str).collect();
        rejects(&format!("{}.toml", c.name), &t, &expect);
    }
}

/// The size guard: a 4096 × 4096 scene is refused by `check` with the estimate, and
/// `--max-memory` raises (or lowers) the limit; a bad `--max-memory` is named.
#[test]
fn oversized_scene_is_refused_with_an_estimate() {
    let dir = tempfile::tempdir().unwrap();
    let big = scene_text()
        .replace("nx = 2", "nx = 4096")
        .replace("ny = 2", "ny = 4096");
    let p = write(dir.path(), "big.toml", &big);
    let line = big.lines().position(|l| l.contains("nx = 4096")).unwrap() + 1;
    for args in [
        vec!["check", p.to_str().unwrap()],
        vec!["check", "--max-memory", "64G", p.to_str().unwrap()],
    ] {
        let out = run(&args);
        let stdout = String::from_utf8_lossy(&out.stdout);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {stderr}");
        assert!(
            stdout.contains("estimate: 16777216 elements, 16785409 nodes"),
            "{stdout}"
        );
        for e in [
            &format!("big.toml:{line}:") as &str,
            "mesh.nx = 4096, mesh.ny = 4096: the model is too large",
            "--max-memory",
        ] {
            assert!(stderr.contains(e), "{args:?}: {e:?} not in {stderr}");
        }
    }
    // A tiny limit refuses even the 2 × 2 scene; `none` and a large one accept it.
    let small = write(dir.path(), "small.toml", &scene_text());
    let out = run(&["check", "--max-memory", "1K", small.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("above the limit of 1.0 KB"));
    for limit in ["none", "1G"] {
        let out = run(&["check", "--max-memory", limit, small.to_str().unwrap()]);
        assert_eq!(
            out.status.code(),
            Some(0),
            "{limit}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let out = run(&["check", "--max-memory", "lots", small.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--max-memory: \"lots\" is not a memory size"));
    let out_dir = dir.path().join("out");
    let out = run(&[
        "run",
        "--max-memory",
        "1K",
        small.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("the model is too large"));
}

/// Cheapest checks first: on a 512 × 512 scene (about 5 GB of elements) a misspelled
/// support set, an unknown output point and a bad Newton option are reported by `check`
/// before any mesh or element is built (the test asserts the refusal; the times, about
/// 10 ms, are measured with `/usr/bin/time -v`, not asserted).
#[test]
fn name_errors_on_a_large_scene_come_before_building() {
    let large = scene_text()
        .replace("nx = 2", "nx = 512")
        .replace("ny = 2", "ny = 512");
    for (name, from, to, expect) in [
        (
            "set",
            "at = \"west\"",
            "at = \"wset\"",
            "support[0].at = \"wset\": no node set or point",
        ),
        (
            "point",
            "points = [\"center\"]",
            "points = [\"nowhere\"]",
            "output.points = \"nowhere\"",
        ),
        (
            "newton",
            NEWTON,
            "increment_tolerance = -1.0",
            "analysis.newton.increment_tolerance",
        ),
    ] {
        let t = large.replacen(from, to, 1);
        let dir = tempfile::tempdir().unwrap();
        let p = write(dir.path(), &format!("{name}.toml"), &t);
        let out = run(&["check", p.to_str().unwrap()]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{name}: {stderr}");
        assert!(stderr.contains(expect), "{name}: {stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
}

/// A one-point rule leaves the shell elements with zero-energy modes: `run` fails with the
/// singular tangent named by node, nodal vector and component, not by an unknown's index
/// alone (the B5 shell scene on 2 × 2 elements, continuum energy on one point).
#[test]
fn one_point_rule_names_the_mechanism_by_node_vector_and_component() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let t = std::fs::read_to_string(root.join("scenes/b5-thin-sd.toml"))
        .unwrap()
        .replace("nx = 8", "nx = 2")
        .replace("ny = 8", "ny = 2")
        .replace(
            "remedy = \"ri-membrane-shear\"",
            "energy = \"continuum\"\nrule = [1, 1, 1]",
        );
    let dir = tempfile::tempdir().unwrap();
    let p = write(dir.path(), "one-point.toml", &t);
    let out_dir = dir.path().join("out");
    let out = run(&["run", p.to_str().unwrap(), "--out", out_dir.to_str().unwrap()]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    for e in [
        "singular tangent",
        "mechanism",
        "the free mode(s) involve node 9 at (0.25, 0, 0), r_z, component y",
        "likely missing: a support fixing",
    ] {
        assert!(stderr.contains(e), "{e:?} not in {stderr}");
    }
}
