//! Small-strain checks of the shear and thickness deformable shells (midplane and continuum
//! energies) against beam theory:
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

/// An element variant of the table: the scene's `[element]` entries after `variant`.
struct Variant {
    variant: &'static str,
    options: &'static str,
    label: &'static str,
}

const fn v(variant: &'static str, options: &'static str, label: &'static str) -> Variant {
    Variant {
        variant,
        options,
        label,
    }
}

const VARIANTS: [Variant; 20] = [
    v(
        "shell8",
        "remedy = \"ri-membrane-shear\"",
        "shell8 ri-membrane-shear",
    ),
    v("shell8", "remedy = \"ans-shear\"", "shell8 ans-shear"),
    v(
        "shell8",
        "remedy = \"ri-membrane-shear\"\nthickness_ans = true",
        "shell8 ri-membrane-shear + thickness ANS",
    ),
    v("shell8", "remedy = \"unmodified\"", "shell8 unmodified"),
    v("shell9", "remedy = \"unmodified\"", "shell9 unmodified"),
    v(
        "shell9",
        "remedy = \"ans-shear-full\"",
        "shell9 MITC9 shear, full rule",
    ),
    v("shell4", "remedy = \"unmodified\"", "shell4 unmodified"),
    v("shell4", "remedy = \"ri-membrane\"", "shell4 ri-membrane"),
    v(
        "shell4",
        "remedy = \"ri-membrane-shear\"",
        "shell4 ri-membrane-shear",
    ),
    // Continuum energy (Saint Venant–Kirchhoff unless `decoupled`).
    v("shell4", "energy = \"continuum\"", "shell4 continuum 2×2×2"),
    v(
        "shell4",
        "energy = \"continuum\"\nans_shear = true\nthickness_ans = true\neas = \"yamashita5\"",
        "shell4 continuum ANS + EAS-5 (3423-like)",
    ),
    v(
        "fp48",
        "energy = \"continuum\"",
        "fp48 continuum 4×4×2 (3443-like)",
    ),
    v(
        "fp48",
        "energy = \"continuum\"\neas = \"thickness-linear\"",
        "fp48 continuum + EAS ε_zz ∝ ζ",
    ),
    v(
        "fp48",
        "energy = \"continuum\"\nlaw = \"decoupled\"",
        "fp48 continuum decoupled",
    ),
    v(
        "shell8q",
        "energy = \"continuum\"",
        "shell8q continuum 3×3×2 (3833-like)",
    ),
    v("shell8", "energy = \"continuum\"", "shell8 continuum 3×3×2"),
    v(
        "shell8",
        "energy = \"continuum\"\nans_shear = true\nthickness_ans = true\neas = \"solid-shell9\"",
        "shell8 continuum ANS + EAS-9",
    ),
    v(
        "shell9",
        "energy = \"continuum\"\nthickness_ans = true\neas = \"solid-shell9\"",
        "shell9 continuum thickness ANS + EAS-9",
    ),
    v(
        "shell8",
        "energy = \"continuum\"\nlaw = \"decoupled\"",
        "shell8 continuum decoupled",
    ),
    v(
        "shell9",
        "energy = \"continuum\"\nans_shear = true\nthickness_ans = true\neas = \"solid-shell9\"",
        "shell9 continuum MITC9 + thickness ANS + EAS-9",
    ),
];

impl Variant {
    fn label(&self) -> String {
        self.label.to_string()
    }

    fn four_node(&self) -> bool {
        matches!(self.variant, "shell4" | "fp48")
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
    let (loads, points) = if v.four_node() {
        (load("se", 0.5) + &load("ne", 0.5), "[\"se\", \"ne\"]")
    } else {
        (load("east-mid", 1.0), "[\"east-mid\"]")
    };
    let text = format!(
        "title = \"cantilever strip\"\n\n\
         [geometry]\nkind = \"rectangle\"\nlx = {L}\nly = {W}\nthickness = {H}\n\n\
         [mesh]\nnx = 20\nny = 1\n\n\
         [element]\nvariant = \"{}\"\n{}\n\n\
         [material]\nyoung = {E}\npoisson = {NU}\n\n\
         [[support]]\nat = \"west\"\nkinds = [\"all\"]\n\n\
         {loads}\
         [analysis]\nkind = \"static\"\n\n\
         [analysis.newton]\nresidual_tolerance = 1e-10\nincrement_tolerance = 1e-12\n\n\
         [output]\npoints = {points}\nvtu = false\n",
        v.variant, v.options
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
            (v.variant, v.options),
            ("shell8", "remedy = \"ri-membrane-shear\"")
                | ("shell8", "remedy = \"ans-shear\"")
                | ("shell9", "remedy = \"unmodified\"")
                | ("shell4", "remedy = \"ri-membrane-shear\"")
        ) || v.label.starts_with("shell8 ri-membrane-shear + thickness")
    };
    for v in VARIANTS.iter().filter(recommended) {
        let a = rel(tip(v, 0), da);
        let b = rel(tip(v, 2), db);
        assert!(a.abs() < 0.005, "{} axial error {a:e}", v.label());
        assert!(b > -0.01 && b < 0.0, "{} transverse error {b:e}", v.label());
    }
    assert_eq!(VARIANTS.iter().filter(recommended).count(), 5);
}

/// The continuum-energy variants free of locking (the peer-equivalent 3423-like and
/// 3833-like elements, the fully parameterized element with the thickness EAS or the
/// decoupled law, the 8/9-node elements with the 9-parameter thickness EAS, the 8-node
/// element with the decoupled law) match both closed forms: axially within 0.5 % and
/// transversely within 1.5 %, stiffer than the beam. Besides the anticlastic restraint at
/// the root (as for the midplane energy), the clamp also fixes the nodal `r_z` and with it
/// the thickness contraction at the root, which the Saint Venant–Kirchhoff law couples to
/// the axial strain (measured −0.4 … −1.2 % in bending, up to −0.47 % axially for the
/// bilinear element).
#[test]
fn locking_free_continuum_variants_match_beam_theory() {
    let (da, db) = (axial_closed_form(), bending_closed_form());
    let recommended = [
        "shell4 continuum ANS + EAS-5 (3423-like)",
        "fp48 continuum + EAS ε_zz ∝ ζ",
        "fp48 continuum decoupled",
        "shell8q continuum 3×3×2 (3833-like)",
        "shell8 continuum ANS + EAS-9",
        "shell9 continuum thickness ANS + EAS-9",
        "shell9 continuum MITC9 + thickness ANS + EAS-9",
        "shell8 continuum decoupled",
    ];
    for label in recommended {
        let v = VARIANTS
            .iter()
            .find(|v| v.label == label)
            .expect("variant in the table");
        let a = rel(tip(v, 0), da);
        let b = rel(tip(v, 2), db);
        assert!(a.abs() < 0.005, "{label} axial error {a:e}");
        assert!(b > -0.015 && b < 0.0, "{label} transverse error {b:e}");
    }
}

/// Poisson thickness locking: with Saint Venant–Kirchhoff and a through-thickness field
/// linear in `ζ` (nodal `r, r_z`, or the fully parameterized element without remedies, as
/// Chrono's 3443), `ε_zz` is constant through the thickness and cannot take the linear
/// variation `−ν/(1−ν) (ε_xx + ε_yy)` of bending: the layer is in plane strain across the
/// thickness and bends with `E/(1 − ν²)`, a deflection `1 − ν² = 0.891` of the beam's
/// (−10.9 %, plus the root restraint). Measured −12.1 % (8-node) and −12.3 % (fully
/// parameterized); the remedies of the previous test remove it. The bilinear continuum
/// element without ANS also shear-locks (−96 %).
#[test]
fn linear_through_thickness_svk_shows_poisson_thickness_locking() {
    let db = bending_closed_form();
    for label in ["fp48 continuum 4×4×2 (3443-like)", "shell8 continuum 3×3×2"] {
        let v = VARIANTS
            .iter()
            .find(|v| v.label == label)
            .expect("variant in the table");
        let b = rel(tip(v, 2), db);
        assert!(b > -0.14 && b < -0.10, "{label} transverse error {b:e}");
    }
    let v = VARIANTS
        .iter()
        .find(|v| v.label == "shell4 continuum 2×2×2")
        .unwrap();
    assert!(tip(v, 2) < 0.1 * db);
}

/// The unmodified 4-node element locks in bending; in tension it is fine.
#[test]
fn bilinear_unmodified_locks_in_bending() {
    let v = VARIANTS.iter().find(|v| v.label == "shell4 unmodified").unwrap();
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
         Rows marked *continuum* use the continuum-mechanics energy (Saint Venant–Kirchhoff unless \
         *decoupled*). Does the fully parameterized element lock in bending, as in peer codes? \
         Yes: without remedies (3443-like) it is 12.3 % too stiff, and so is the 8-node continuum \
         element (12.1 %) — Poisson thickness locking: with a through-thickness field linear in ζ \
         the thickness strain is constant over the thickness and cannot follow the bending strain \
         (expected 1 − ν² = 0.891 of the beam's deflection, −10.9 %, plus the root restraint). \
         Each of three cures removes it: the one-parameter EAS ε_zz ∝ ζ (−0.86 %), the decoupled \
         law (−0.78 %), or a quadratic through-thickness field r_zz (3833-like, −1.2 %). The \
         bilinear continuum element additionally shear-locks without ANS.\n\n\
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
    } else {
        // Every number of the published table is reproduced (to its last printed digit; the
        // relative errors to 1e-6, the precision of the 7-digit displacements they derive
        // from: measured −5.194e-7 / −5.052e-7 against the published −5.187e-7 / −5.191e-7
        // for the two shell4 reduced-membrane rows, whose axial error is at that level).
        ancf_tests::assert_table_matches_published(&md, "cantilever-strip.md", &[(2, 1e-6), (4, 1e-6)]);
    }
}
