//! Layered orthotropic sections of the continuum shells ([`ancf_core::laminate`]):
//!
//! * **rotation consistency**: one orthotropic layer at the fibre angle 90° has the energy,
//!   forces and tangent of the material with the axes 1 and 2 swapped at 0°
//!   (`E₁ ↔ E₂`, `ν₁₂ → ν₂₁ = ν₁₂ E₂/E₁`, `ν₁₃ ↔ ν₂₃`, `G₁₃ ↔ G₂₃`), to 1e-10 relative, on
//!   deformed states of the 3423-, 3443- and 3833-like variants and the 9-node element;
//! * **isotropic limit**: any number of identical isotropic layers (at any fibre angles)
//!   gives the single isotropic layer's energy, forces and tangent to 1e-10, and the same
//!   solved tip deflection to 1e-10 (with a through-thickness rule exact for both: the
//!   energy of a field linear in `ζ` on a flat element is a quartic in `ζ`, 3 Gauss points
//!   per layer; 5 for the quadratic field of `shell8q`);
//! * **classical laminate theory**: a symmetric cross-ply `[0/90/90/0]` cantilever strip
//!   bends with the CLT bending compliance `d₁₁ = (D⁻¹)₁₁` of its plane-stress layers
//!   (Jones, *Mechanics of Composite Materials*, 2nd ed., Section 4.2–4.3: `D = Σ Q̄_k
//!   (z_k+1³ − z_k³)/3`; free long edges, `M_y = M_xy = 0`), within 1 % (plus the
//!   Timoshenko shear term, 0.14 %; measured −0.08 %, −0.06 % with the decoupled law);
//! * the **laminated plate of Liu et al. (2011)** in Project Chrono's ANCF shell unit test,
//!   within 1 % of the published deflections (see the test).

use ancf::scene::SceneFile;
use ancf_core::element::Element;
use ancf_core::geometry::{nodal_coordinates, BilinearQuad};
use ancf_core::interpolation::Interpolation;
use ancf_core::laminate::{Layer, Orthotropic, Section};
use ancf_core::material::Elastic;
use ancf_elements::continuum::{continuum, ContinuumLaw, ContinuumOptions, EasSpace};
use ancf_elements::{Shell4, Shell8Q, Shell9, ShellFp48};
use ancf_tests::rel_max_diff;
use ancf_tests::scenes::solve_scene;
use std::f64::consts::FRAC_PI_2;
use std::path::Path;

/// A graphite/epoxy-like lamina (moduli in Pa).
fn lamina() -> Orthotropic {
    Orthotropic::new([181e9, 10.3e9, 9.7e9], [0.28, 0.26, 0.45], [7.17e9, 6.9e9, 3.5e9]).unwrap()
}

/// The lamina with its axes 1 and 2 swapped.
fn swapped(m: &Orthotropic) -> Orthotropic {
    let [e1, e2, e3] = m.young;
    let [n12, n13, n23] = m.poisson;
    let [g12, g13, g23] = m.shear;
    Orthotropic::new([e2, e1, e3], [n12 * e2 / e1, n23, n13], [g12, g23, g13]).unwrap()
}

fn one_layer(thickness: f64, angle: f64, material: Orthotropic) -> Section {
    Section::new(vec![Layer {
        thickness,
        angle,
        material,
    }])
    .unwrap()
}

/// A deterministic pseudo-random deformation of amplitude `a` (relative to the size).
fn deformed(q0: &[f64], a: f64, seed: u64) -> Vec<f64> {
    let mut s = seed;
    q0.iter()
        .map(|x| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let r = ((s >> 11) as f64) / ((1u64 << 53) as f64) * 2.0 - 1.0;
            x + a * r
        })
        .collect()
}

/// `(W, Q, K)` of an element at `q`.
fn response(e: &dyn Element, q: &[f64]) -> (f64, Vec<f64>, Vec<f64>) {
    let n = q.len();
    let (mut f, mut k) = (vec![0.0; n], vec![0.0; n * n]);
    let w = e.force_and_tangent(q, &mut f, &mut k).expect("finite response");
    (w, f, k)
}

/// Assert two elements respond alike at a few deformed states, to `tol` relative.
fn assert_same_response(a: &dyn Element, b: &dyn Element, tol: f64, label: &str) {
    let q0 = a.reference_coordinates().to_vec();
    for seed in 1..4 {
        let q = deformed(&q0, 0.02, seed);
        let (wa, fa, ka) = response(a, &q);
        let (wb, fb, kb) = response(b, &q);
        let ew = (wa - wb).abs() / wa.abs();
        let ef = rel_max_diff(&fa, &fb, 1e-300);
        let ek = rel_max_diff(&ka, &kb, 1e-300);
        assert!(
            ew <= tol && ef <= tol && ek <= tol,
            "{label} (seed {seed}): W differs by {ew:e}, Q by {ef:e}, K by {ek:e}"
        );
    }
}

/// The variants checked at the element level: (label, builder) on the reference `q0`.
type Build = fn(
    &dyn Fn(ContinuumOptions) -> ContinuumOptions,
    ancf_elements::continuum::ContinuumMaterial,
    f64,
) -> Box<dyn Element>;

fn build<I: Interpolation>(
    options: ContinuumOptions,
    material: ancf_elements::continuum::ContinuumMaterial,
    h: f64,
) -> Box<dyn Element> {
    let (l, w) = (0.3, 0.2);
    let map = BilinearQuad::rectangle(l, w, h);
    let q0 = nodal_coordinates::<I, _>(&map, [0.5 * l, 0.5 * w, 0.5 * h]);
    continuum::<I>(material, h, l, w, q0, options).expect("element")
}

fn variants() -> Vec<(&'static str, Build)> {
    fn b<I: Interpolation>(
        f: &dyn Fn(ContinuumOptions) -> ContinuumOptions,
        base: ContinuumOptions,
        m: ancf_elements::continuum::ContinuumMaterial,
        h: f64,
    ) -> Box<dyn Element> {
        build::<I>(f(base), m, h)
    }
    vec![
        ("shell4 ANS + EAS-5 (3423-like)", |f, m, h| {
            b::<Shell4>(
                f,
                ContinuumOptions::new(ContinuumLaw::Svk, true, true, EasSpace::YAMASHITA5),
                m,
                h,
            )
        }),
        ("fp48 (3443-like)", |f, m, h| {
            b::<ShellFp48>(
                f,
                ContinuumOptions::new(ContinuumLaw::Svk, false, false, EasSpace::NONE),
                m,
                h,
            )
        }),
        ("shell8q (3833-like)", |f, m, h| {
            b::<Shell8Q>(
                f,
                ContinuumOptions::new(ContinuumLaw::Svk, false, false, EasSpace::NONE),
                m,
                h,
            )
        }),
        ("shell9 MITC9 + EAS-9", |f, m, h| {
            b::<Shell9>(
                f,
                ContinuumOptions::new(ContinuumLaw::Svk, true, true, EasSpace::SOLID_SHELL9),
                m,
                h,
            )
        }),
    ]
}

#[test]
fn a_layer_at_90_degrees_is_the_material_with_swapped_axes() {
    let h = 0.01;
    let m = lamina();
    for law in [ContinuumLaw::Svk, ContinuumLaw::Decoupled] {
        for (label, make) in variants() {
            let with_law = move |o: ContinuumOptions| ContinuumOptions { law, ..o };
            let rotated = make(&with_law, one_layer(h, FRAC_PI_2, m).into(), h);
            let swapped = make(&with_law, one_layer(h, 0.0, swapped(&m)).into(), h);
            assert_same_response(
                rotated.as_ref(),
                swapped.as_ref(),
                1e-10,
                &format!("{label} {law:?}"),
            );
            // and the rotation matters: at 0° the unswapped lamina responds differently
            let plain = make(&with_law, one_layer(h, 0.0, m).into(), h);
            let q = deformed(plain.reference_coordinates(), 0.02, 7);
            let (wa, _, _) = response(plain.as_ref(), &q);
            let (wb, _, _) = response(swapped.as_ref(), &q);
            assert!(
                (wa - wb).abs() > 1e-3 * wa.abs(),
                "{label}: the fibre angle has no effect"
            );
        }
    }
}

#[test]
fn identical_isotropic_layers_are_one_isotropic_layer() {
    let h = 0.01;
    let (e, nu) = (2.1e11, 0.3);
    let iso = Orthotropic::isotropic(e, nu);
    let fractions = [0.2, 0.5, 0.1, 0.2];
    let angles = [0.3, -1.1, FRAC_PI_2, 2.0];
    let layered = Section::new(
        fractions
            .iter()
            .zip(angles)
            .map(|(f, angle)| Layer {
                thickness: f * h,
                angle,
                material: iso,
            })
            .collect(),
    )
    .unwrap();
    let rules: [[usize; 3]; 4] = [[2, 2, 3], [4, 4, 3], [3, 3, 5], [3, 3, 3]];
    for law in [ContinuumLaw::Svk, ContinuumLaw::Decoupled] {
        for ((label, make), rule) in variants().into_iter().zip(rules) {
            let with = move |o: ContinuumOptions| ContinuumOptions {
                law,
                rule: Some(rule),
                ..o
            };
            let one = make(&with, Elastic::new(e, nu, 0.0).unwrap().into(), h);
            let many = make(&with, layered.clone().into(), h);
            assert_same_response(one.as_ref(), many.as_ref(), 1e-10, &format!("{label} {law:?}"));
        }
    }
}

/// A cantilever strip scene, `[L, b, h]`, tip force `F e_z` (half on each tip corner),
/// 4-node elements, `material` the `[material]` table text.
fn strip([l, b, h]: [f64; 3], nx: usize, ny: usize, element: &str, material: &str, force: f64) -> SceneFile {
    let text = format!(
        "title = \"laminated strip\"\n\n\
         [geometry]\nkind = \"rectangle\"\nlx = {l}\nly = {b}\nthickness = {h}\n\n\
         [mesh]\nnx = {nx}\nny = {ny}\n\n\
         [element]\n{element}\n\n\
         {material}\n\n\
         [[support]]\nat = \"west\"\nkinds = [\"all\"]\n\n\
         [[load]]\nkind = \"point\"\nat = \"se\"\nforce = [0.0, 0.0, {f}]\n\n\
         [[load]]\nkind = \"point\"\nat = \"ne\"\nforce = [0.0, 0.0, {f}]\n\n\
         [analysis]\nkind = \"static\"\n\n\
         [analysis.newton]\nresidual_tolerance = 1e-11\nincrement_tolerance = 1e-13\n\n\
         [output]\npoints = [\"se\", \"ne\"]\nvtu = false\n",
        f = 0.5 * force
    );
    SceneFile::parse(Path::new("laminated-strip.toml"), text).expect("valid scene")
}

fn tip_deflection(scene: &SceneFile) -> f64 {
    let r = solve_scene(scene);
    assert!(r.converged, "{:?}", r.error);
    let d: Vec<f64> = r.points.values().map(|p| p.displacement[2]).collect();
    d.iter().sum::<f64>() / d.len() as f64
}

/// `[[material.layer]]` tables of a lamina at the angles (degrees), each `t` thick.
fn layer_tables(m: &Orthotropic, t: f64, angles: &[f64]) -> String {
    let mut s = String::from("[material]\n");
    for a in angles {
        s += &format!(
            "\n[[material.layer]]\nthickness = {t}\nangle = {a}\ne1 = {}\ne2 = {}\ne3 = {}\nnu12 = {}\nnu13 = {}\n\
             nu23 = {}\ng12 = {}\ng13 = {}\ng23 = {}\n",
            m.young[0], m.young[1], m.young[2], m.poisson[0], m.poisson[1], m.poisson[2], m.shear[0], m.shear[1],
            m.shear[2]
        );
    }
    s
}

#[test]
fn identical_isotropic_layers_solve_like_one_layer() {
    let (l, b, h) = (0.2, 0.02, 0.002);
    let element = "variant = \"shell4\"\nenergy = \"continuum\"\nans_shear = true\nthickness_ans = true\n\
                   eas = \"yamashita5\"\nrule = [2, 2, 3]";
    let force = -20.0; // a tip deflection of 5 % of L: geometrically nonlinear
    let one = tip_deflection(&strip(
        [l, b, h],
        10,
        1,
        element,
        "[material]\nyoung = 7e10\npoisson = 0.3",
        force,
    ));
    let mut layers = String::from("[material]\n");
    for (t, angle) in [(0.0005, 10.0), (0.001, -45.0), (0.0005, 90.0)] {
        layers +=
            &format!("\n[[material.layer]]\nthickness = {t}\nangle = {angle}\nyoung = 7e10\npoisson = 0.3\n");
    }
    let many = tip_deflection(&strip([l, b, h], 10, 1, element, &layers, force));
    assert!(one.abs() > 0.02 * l, "deflection {one}");
    assert!(
        (many / one - 1.0).abs() <= 1e-10,
        "one layer {one}, three layers {many}"
    );
}

/// The CLT bending compliance `d₁₁ = (D⁻¹)₁₁` of a symmetric cross-ply of equal plies at
/// the angles (0 or 90 degrees), total thickness `h`, plane-stress reduced stiffness of the
/// lamina (Jones eq. 2.61, 4.22–4.28).
fn clt_d11_compliance(m: &Orthotropic, h: f64, angles: &[f64]) -> f64 {
    let [e1, e2, _] = m.young;
    let n12 = m.poisson[0];
    let den = 1.0 - n12 * n12 * e2 / e1;
    let (q11, q22, q12, q66) = (e1 / den, e2 / den, n12 * e2 / den, m.shear[0]);
    let t = h / angles.len() as f64;
    let (mut d11, mut d22, mut d12, mut d66) = (0.0, 0.0, 0.0, 0.0);
    for (k, a) in angles.iter().enumerate() {
        let (z0, z1) = (-0.5 * h + k as f64 * t, -0.5 * h + (k + 1) as f64 * t);
        let w = (z1.powi(3) - z0.powi(3)) / 3.0;
        let (a11, a22) = if *a == 0.0 { (q11, q22) } else { (q22, q11) };
        d11 += a11 * w;
        d22 += a22 * w;
        d12 += q12 * w;
        d66 += q66 * w;
    }
    let _ = d66; // D₁₆ = D₂₆ = 0 for a cross-ply: the twisting moment decouples
    d22 / (d11 * d22 - d12 * d12)
}

#[test]
fn cross_ply_cantilever_bends_with_laminate_theory_stiffness() {
    let m = lamina();
    let (l, b, h): (f64, f64, f64) = (0.2, 0.02, 0.002);
    let angles = [0.0, 90.0, 90.0, 0.0];
    let d11 = clt_d11_compliance(&m, h, &angles);
    let force = -0.01;
    // Bernoulli: δ = F L³ d₁₁ / (3 b); Timoshenko adds F L / (κ b h G_xz) (G_xz of the
    // 0° plies is G₁₃, of the 90° plies G₂₃; the smaller, G₂₃, bounds it: 1.4e-3 of δ).
    let bending = force * l.powi(3) * d11 / (3.0 * b);
    let shear = force * l / (5.0 / 6.0 * b * h * m.shear[2]);
    let reference = bending + shear;
    for (element, nx, ny) in [
        (
            "variant = \"shell4\"\nenergy = \"continuum\"\nans_shear = true\nthickness_ans = true\neas = \"yamashita5\"",
            40,
            2,
        ),
        (
            "variant = \"shell4\"\nenergy = \"continuum\"\nlaw = \"decoupled\"\nans_shear = true\nthickness_ans = true\n\
             eas = \"yamashita5\"",
            40,
            2,
        ),
    ] {
        let delta = tip_deflection(&strip([l, b, h], nx, ny, element, &layer_tables(&m, h / 4.0, &angles), force));
        let err = delta / reference - 1.0;
        eprintln!("cross-ply {element:?}: δ = {delta:.6e}, CLT {reference:.6e} (shear part {shear:.2e}), {err:+.3e}");
        assert!(err.abs() < 0.01, "{element}: δ = {delta:e}, CLT {reference:e}, error {err:+.3e}");
    }
}

/// The laminated cantilever plate of Liu, Tian and Hu (2011), "Dynamics of a large scale
/// rigid–flexible multibody system composed of composite laminated plates", Multibody
/// System Dynamics 26(3), 283–305, as set up in Project Chrono's
/// `src/tests/unit_tests/fea/utest_FEA_ANCFshell_3443_Formulation.cpp`
/// (`MLCantileverCheck1A … 2B`): a 500 mm × 500 mm plate of four 0.25 mm plies,
/// `E = (177, 10.8, 10.8) GPa`, `ν = 0`, `G₁₂ = G₁₃ = 7.6 GPa`, `G₂₃ = 8.504 GPa`,
/// `ρ = 7.8e-9 t/mm³` under its own weight (`g = 9810 mm/s²`), clamped along one edge;
/// the published numbers are the free-corner deflections of Liu et al.'s ABAQUS models
/// (Chrono accepts its 3443 element within 5 %). Layups 1 (all plies at 0°) and 2
/// (`[0/90/90/0]`), load cases A (clamp at `x = 0`, bending along the fibres of the outer
/// plies) and B (Chrono clamps `y = 0`; here the clamp stays at `x = 0` and every angle
/// turns by 90°, the same problem rotated).
const LIU_CASES: [(&str, [f64; 4], f64); 4] = [
    ("1A", [0.0, 0.0, 0.0, 0.0], -40.3),
    ("1B", [90.0, 90.0, 90.0, 90.0], -357.5),
    ("2A", [0.0, 90.0, 90.0, 0.0], -45.6),
    ("2B", [90.0, 0.0, 0.0, 90.0], -198.0),
];

fn liu_plate(element: &str, nx: usize, angles: &[f64; 4]) -> SceneFile {
    let ply = Orthotropic::new([177e3, 10.8e3, 10.8e3], [0.0; 3], [7.6e3, 7.6e3, 8.504e3]).unwrap();
    let material = layer_tables(&ply, 0.25, angles).replace("[material]\n", "[material]\ndensity = 7.8e-9\n");
    let text = format!(
        "title = \"Liu et al. 2011 laminated plate\"\n\n\
         [geometry]\nkind = \"rectangle\"\nlx = 500.0\nly = 500.0\nthickness = 1.0\n\n\
         [mesh]\nnx = {nx}\nny = 1\n\n\
         [element]\n{element}\n\n\
         {material}\n\n\
         [[support]]\nat = \"west\"\nkinds = [\"all\"]\n\n\
         [[load]]\nkind = \"gravity\"\nacceleration = [0.0, 0.0, -9810.0]\n\n\
         [analysis]\nkind = \"static\"\n\n\
         [analysis.newton]\nresidual_tolerance = 1e-5\nincrement_tolerance = 1e-9\n\n\
         [output]\npoints = [\"ne\"]\nvtu = false\n"
    );
    SceneFile::parse(Path::new("liu-laminated-plate.toml"), text).expect("valid scene")
}

/// The free-corner deflection of the four cases with the 3423-like element (4-node ANS
/// shear and thickness, 5-parameter EAS) on Chrono's 32 × 1 mesh: within 1 % of the
/// published numbers (measured: −40.32, −357.64, −45.61, −197.91 mm, at most 0.05 %; the
/// published values have three significant digits). The 3443-like `fp48` on the same mesh
/// is asserted within Chrono's 5 % for its 3443 element (measured −40.30, −349.31, −45.60,
/// −197.04 mm: −2.3 % in the strongly nonlinear case 1B, where its in-plane interpolation is
/// the coarser).
#[test]
fn liu_laminated_plate_matches_the_published_deflections() {
    let s4 = "variant = \"shell4\"\nenergy = \"continuum\"\nans_shear = true\nthickness_ans = true\neas = \"yamashita5\"";
    let fp48 = "variant = \"fp48\"\nenergy = \"continuum\"";
    let mut md = String::from(
        "# Laminated cantilever plate (Liu, Tian and Hu 2011)\n\n\
         Generated by `ANCF_WRITE_DOCS=1 cargo test --release -p ancf-tests --test laminates \
         liu_laminated_plate` (the test asserts the tolerances; see its doc comment).\n\n\
         Source: Liu, C., Tian, Q., Hu, H. (2011), *Dynamics of a large scale rigid–flexible multibody system \
         composed of composite laminated plates*, Multibody System Dynamics 26(3), 283–305, as set up in \
         Project Chrono's `src/tests/unit_tests/fea/utest_FEA_ANCFshell_3443_Formulation.cpp` \
         (`MLCantileverCheck1A … 2B`, published values of Liu et al.'s ABAQUS models, Chrono's acceptance 5 %).\n\n\
         500 mm × 500 mm, four plies of 0.25 mm, E = (177, 10.8, 10.8) GPa, ν = 0, G12 = G13 = 7.6 GPa, \
         G23 = 8.504 GPa, ρ = 7.8e-9 t/mm³, self weight g = 9810 mm/s², clamped along one edge, \
         geometrically nonlinear static solution, 32 × 1 elements (Chrono's mesh). Case B clamps \
         y = 0 in Chrono; here x = 0 with every fibre angle turned by 90°. Bundled scene of case 2B: \
         `scenes/liu-laminated-plate.toml`.\n\n\
         | case | layup (angles from the clamp normal) | published w [mm] | variant | w [mm] | error |\n|---|---|---|---|---|---|\n",
    );
    for (case, angles, published) in LIU_CASES {
        for (label, element, tol) in [
            ("shell4 ANS + EAS-5 (3423-like)", s4, 0.01),
            ("fp48 (3443-like)", fp48, 0.05),
        ] {
            let r = solve_scene(&liu_plate(element, 32, &angles));
            assert!(r.converged, "{case}: {:?}", r.error);
            let w = r.points["ne"].displacement[2];
            let err = w / published - 1.0;
            md += &format!(
                "| {case} | {angles:?} | {published} | {label} | {w:.3} | {:+.2} % |\n",
                100.0 * err
            );
            assert!(
                err.abs() < tol,
                "{case} {label}: w = {w} mm, published {published} mm ({err:+.3e})"
            );
        }
    }
    eprintln!("{md}");
    if std::env::var("ANCF_WRITE_DOCS").as_deref() == Ok("1") {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/benchmarks/laminated-plate.md");
        std::fs::write(&path, md).expect("write the laminated plate table");
    }
}

/// Bad layered input is refused with the cause named: a midplane variant, a layer that is
/// not positive definite, thicknesses that do not add up, a mix of isotropic and
/// orthotropic constants.
#[test]
fn bad_layered_sections_are_refused_with_the_cause() {
    let m = lamina();
    let good = layer_tables(&m, 0.0005, &[0.0, 90.0, 90.0, 0.0]);
    let err = |element: &str, material: &str| {
        strip([0.2, 0.02, 0.002], 4, 1, element, material, -1.0)
            .build()
            .err()
            .expect("refused")
            .to_string()
    };
    let e = err("variant = \"shell8\"", &good);
    assert!(e.contains("layered sections") && e.contains("continuum"), "{e}");
    let e = err("variant = \"thin48-c1\"", &good);
    assert!(e.contains("layered sections"), "{e}");
    let continuum = "variant = \"shell4\"\nenergy = \"continuum\"";
    let e = err(continuum, &layer_tables(&m, 0.0004, &[0.0, 90.0, 90.0, 0.0]));
    assert!(e.contains("add up to"), "{e}");
    let e = err(continuum, &good.replacen("nu12 = 0.28", "nu12 = 5.0", 1));
    assert!(
        e.contains("material.layer[0]") && e.contains("positive definite"),
        "{e}"
    );
    let e = err(
        continuum,
        &good.replacen("e1 = ", "young = 1e9\npoisson = 0.3\ne1 = ", 1),
    );
    assert!(e.contains("not both"), "{e}");
    let e = err(
        continuum,
        &good.replacen("[material]\n", "[material]\nyoung = 1e9\n", 1),
    );
    assert!(e.contains("do not apply to a layered section"), "{e}");
}
