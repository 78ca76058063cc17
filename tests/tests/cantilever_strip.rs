//! Small-strain checks of the shear and thickness deformable shells against beam theory:
//! a cantilever strip `L × w × h = 0.508 m × 0.0127 m × 0.003175 m`, `E = 71.7e9 Pa`,
//! `ν = 0.33`, `20 × 1` elements, clamped at `x = 0` (positions and transverse slopes), a
//! force `F = 1 N` at the tip midpoint: the east midside node `east-mid` of the single row
//! of 8- and 9-node elements, for the 4-node elements `F/2` on each tip corner.
//!
//! * Axial `F e_x`: `δ = F L / (w h E) = 1.757103e-7 m`.
//! * Transverse `F e_z`: `δ = F L³ / (3 E I) = 1.799273e-2 m`, `I = w h³ / 12`.
//!
//! What separates a shell strip from the closed forms, and the tolerances asserted:
//!
//! * Transverse shear (Timoshenko) adds `F L / (κ G A) = 5.61e-7 m`, `3.1e-5` relative
//!   (`κ = 5/6`, eq. 17.55).
//! * Poisson: away from the root the free long edges let the strip curve anticlastically
//!   and it bends with `E I`; with the anticlastic curvature suppressed it would bend with
//!   `D w = E I / (1 − ν²)`, a deflection `1 − ν² = 0.8911` of the beam's (−10.9 %). The
//!   clamp suppresses it near the root, over a length of the order of the width
//!   (`w / L = 2.5 %`), so the strip is stiffer than the beam by a fraction of
//!   `ν² w / L ≈ 0.3 %`; the same for the lateral contraction in tension.
//! * The energy of eq. 17.49 decouples `ε_zz` from the membrane strains (no Poisson
//!   thickness locking).
//!
//! So an element free of locking must match both closed forms within 1 % (asserted for the
//! recommended variants: 8-node RI `ε_m + γ_t` and ANS shear, 9-node unmodified, 4-node RI
//! `ε_m + γ_t`), and the unmodified 4-node element locks in bending (shear locking of the
//! bilinear transverse shear field with `L_e / h = 8`: 4.7 % of the beam's deflection),
//! asserted as a deflection below a quarter of the beam's. The full table is written to
//! `docs/benchmarks/cantilever-strip.md` with `ANCF_WRITE_DOCS=1`.

use ancf::scene::SceneFile;
use ancf_tests::scenes::solve_scene;
use std::path::Path;

const L: f64 = 0.508;
const W: f64 = 0.0127;
const H: f64 = 0.003175;
const E: f64 = 71.7e9;
const NU: f64 = 0.33;

fn axial_closed_form() -> f64 {
    L / (W * H * E)
}

fn bending_closed_form() -> f64 {
    let i = W * H.powi(3) / 12.0;
    L.powi(3) / (3.0 * E * i)
}

/// An element variant of the table.
struct Variant {
    variant: &'static str,
    remedy: &'static str,
    thickness_ans: bool,
}

const VARIANTS: [Variant; 8] = [
    Variant {
        variant: "shell8",
        remedy: "ri-membrane-shear",
        thickness_ans: false,
    },
    Variant {
        variant: "shell8",
        remedy: "ans-shear",
        thickness_ans: false,
    },
    Variant {
        variant: "shell8",
        remedy: "ri-membrane-shear",
        thickness_ans: true,
    },
    Variant {
        variant: "shell8",
        remedy: "unmodified",
        thickness_ans: false,
    },
    Variant {
        variant: "shell9",
        remedy: "unmodified",
        thickness_ans: false,
    },
    Variant {
        variant: "shell4",
        remedy: "unmodified",
        thickness_ans: false,
    },
    Variant {
        variant: "shell4",
        remedy: "ri-membrane",
        thickness_ans: false,
    },
    Variant {
        variant: "shell4",
        remedy: "ri-membrane-shear",
        thickness_ans: false,
    },
];

impl Variant {
    fn label(&self) -> String {
        let ans = if self.thickness_ans {
            " + thickness ANS"
        } else {
            ""
        };
        format!("{} {}{ans}", self.variant, self.remedy)
    }
}

/// The scene of the strip with a unit tip force along `direction` (0 = x, 2 = z).
fn scene(v: &Variant, direction: usize) -> SceneFile {
    let mut f = [0.0; 3];
    f[direction] = 1.0;
    let load = |at: &str, scale: f64| {
        format!(
            "[[load]]\nkind = \"point\"\nat = \"{at}\"\nforce = [{}, {}, {}]\n\n",
            f[0] * scale,
            f[1] * scale,
            f[2] * scale
        )
    };
    let (loads, points) = if v.variant == "shell4" {
        (load("se", 0.5) + &load("ne", 0.5), "[\"se\", \"ne\"]")
    } else {
        (load("east-mid", 1.0), "[\"east-mid\"]")
    };
    let text = format!(
        "title = \"cantilever strip\"\n\n\
         [geometry]\nkind = \"rectangle\"\nlx = {L}\nly = {W}\nthickness = {H}\n\n\
         [mesh]\nnx = 20\nny = 1\n\n\
         [element]\nvariant = \"{}\"\nremedy = \"{}\"\nthickness_ans = {}\n\n\
         [material]\nyoung = {E}\npoisson = {NU}\n\n\
         [[support]]\nat = \"west\"\nkinds = [\"all\"]\n\n\
         {loads}\
         [analysis]\nkind = \"static\"\n\n\
         [analysis.newton]\nresidual_tolerance = 1e-10\nincrement_tolerance = 1e-12\n\n\
         [output]\npoints = {points}\nvtu = false\n",
        v.variant, v.remedy, v.thickness_ans
    );
    SceneFile::parse(Path::new("cantilever-strip.toml"), text).expect("valid scene")
}

/// Tip displacement component `direction` (mean of the loaded nodes).
fn tip(v: &Variant, direction: usize) -> f64 {
    let r = solve_scene(&scene(v, direction));
    assert!(r.converged, "{}: {:?}", v.label(), r.error);
    let d: Vec<f64> = r.points.values().map(|p| p.displacement[direction]).collect();
    d.iter().sum::<f64>() / d.len() as f64
}

fn rel(a: f64, b: f64) -> f64 {
    a / b - 1.0
}

/// Locking-free elements match both closed forms: axially within 0.5 % (the 8/9-node
/// elements take the force as a point load on the midside node, which adds a local
/// displacement at the load point: measured +0.2 … +0.4 %), transversely within 1 % and
/// stiffer than the beam (the clamp restrains the anticlastic curvature at the root:
/// measured −0.4 … −0.7 %, shear deformation adds only +3e-5).
#[test]
fn locking_free_elements_match_beam_theory() {
    let (da, db) = (axial_closed_form(), bending_closed_form());
    assert!((da / 1.757103e-7 - 1.0).abs() < 1e-6 && (db / 1.799273e-2 - 1.0).abs() < 1e-6);
    let recommended = |v: &&Variant| {
        matches!(
            (v.variant, v.remedy),
            ("shell8", "ri-membrane-shear")
                | ("shell8", "ans-shear")
                | ("shell9", "unmodified")
                | ("shell4", "ri-membrane-shear")
        )
    };
    for v in VARIANTS.iter().filter(recommended) {
        let a = rel(tip(v, 0), da);
        let b = rel(tip(v, 2), db);
        assert!(a.abs() < 0.005, "{} axial error {a:e}", v.label());
        assert!(b > -0.01 && b < 0.0, "{} transverse error {b:e}", v.label());
    }
    assert_eq!(VARIANTS.iter().filter(recommended).count(), 5);
}

/// The unmodified 4-node element locks in bending; in tension it is fine.
#[test]
fn bilinear_unmodified_locks_in_bending() {
    let v = &VARIANTS[5];
    assert_eq!((v.variant, v.remedy), ("shell4", "unmodified"));
    let b = tip(v, 2);
    assert!(b > 0.0 && b < 0.25 * bending_closed_form(), "transverse {b:e}");
    assert!(rel(tip(v, 0), axial_closed_form()).abs() < 0.01);
}

/// The table of every variant (printed; with `ANCF_WRITE_DOCS=1` written to
/// `docs/benchmarks/cantilever-strip.md`).
#[test]
fn cantilever_strip_table() {
    let (da, db) = (axial_closed_form(), bending_closed_form());
    let mut md = format!(
        "# Cantilever strip: small-strain checks against beam theory\n\n\
         Generated by `ANCF_WRITE_DOCS=1 cargo test --release -p ancf-tests --test cantilever_strip \
         cantilever_strip_table`; see the module comment of `tests/tests/cantilever_strip.rs` \
         for the expected deviations.\n\n\
         Strip L × w × h = {L} m × {W} m × {H} m, E = {E:e} Pa, ν = {NU}, 20 × 1 elements, \
         clamped at x = 0, F = 1 N at the tip midpoint (8/9-node: the east midside node; \
         4-node: F/2 on each tip corner, displacement their mean).\n\n\
         Closed forms: axial FL/(whE) = {da:.6e} m, transverse FL³/(3EI) = {db:.6e} m.\n\n\
         | element | axial δ [m] | rel. error | transverse δ [m] | rel. error |\n\
         |---|---|---|---|---|\n"
    );
    for v in &VARIANTS {
        let a = tip(v, 0);
        let b = tip(v, 2);
        md.push_str(&format!(
            "| {} | {a:.6e} | {:+.3e} | {b:.6e} | {:+.3e} |\n",
            v.label(),
            rel(a, da),
            rel(b, db)
        ));
        // Every variant converges and moves the tip the right way.
        assert!(a > 0.0 && b > 0.0, "{}: {a:e}, {b:e}", v.label());
    }
    eprintln!("{md}");
    if std::env::var("ANCF_WRITE_DOCS").as_deref() == Ok("1") {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/benchmarks/cantilever-strip.md");
        std::fs::write(&path, md).expect("write the strip table");
    }
}
