//! Strain and stress recovery (`ancf_core::stress`) against closed forms:
//!
//! * **Bending stress** of the thin cantilever strip of `cantilever_strip.rs`
//!   (`L × w × h = 0.508 × 0.0127 × 0.003175 m`, `E = 71.7 GPa`, `ν = 0.33`, 20 × 1
//!   elements, clamped, tip force `P = 0.1 N` along `z`, static analysis: the Green–Lagrange
//!   strain of a linear solution would carry the spurious membrane strain `½ w_x²` of its
//!   unrotated deflection, larger than the bending strain): at every in-plane
//!   Gauss point with `L/4 ≤ x ≤ 3L/4` (away from the clamp, where the restrained
//!   anticlastic curvature disturbs the beam state over a length of the order of the width,
//!   and from the load point), the top and bottom surface stresses `S₁₁ = ∓ M c / I` with
//!   `M(x) = P (L − x)`, `c = h/2`, `I = w h³/12` (beam theory; the free edges let the
//!   strip curve anticlastically, so `S₂₂ ≈ 0` and the beam stress holds) within 1 %, and the
//!   section moment `M₁₁ = −P (L − x) / w` per unit width within 1 %, for a thin Kirchhoff
//!   element (thin48-c1) and a shear deformable midplane shell with MITC8 shear (shell8).
//!   (The continuum shells with bilinear transverse slopes, shell4 and fp48, have a bending
//!   strain `z r_x·r_zx` constant over an element: their Gauss-point moments are piecewise
//!   constant, up to `L_e/(2√3) / (L − x) = 5.8 %` from `M(x)`, and not held to 1 % here.)
//! * **Membrane patch test**: a homogeneous in-plane deformation `r = F X` (every nodal
//!   vector mapped by `F`, `F − I` of order 1e-3, unsymmetric) of distorted elements gives,
//!   at every integration point, the exact Green–Lagrange strain `½ (FᵀF − I)` in the plane
//!   and the exact stress of the element's law (plane stress for the thin and midplane
//!   energies and the decoupled continuum law; Saint Venant–Kirchhoff with `E₃₃ = 0` for
//!   the continuum energy, whose enhanced strains vanish in a homogeneous state) to 1e-10
//!   relative.
//! * **Rigid motion**: every registered variant, with every option set of its family, on a
//!   distorted element in a rotated and translated position, gives `|E| ≤ 1e-10` and
//!   `|S|, |σ| ≤ 1e-10 E` at every point and station, and section forces `≤ 1e-10 E h`
//!   (`≤ 1e-10 E h²` for moments).

use ancf::scene::SceneFile;
use ancf::stress_output::recover_model;
use ancf_core::element::Element;
use ancf_core::geometry::BilinearQuad;
use ancf_core::material::Elastic;
use ancf_core::nalgebra::{Matrix3, Rotation3, Unit, Vector3};
use ancf_core::stress::{MaterialPoint, RecoveryRequest, Station, Surface, Voigt};
use ancf_elements::registry::{ReferenceElement, Registry};
use serde_json::json;
use std::path::Path;

const L: f64 = 0.508;
const W: f64 = 0.0127;
const H: f64 = 0.003175;
const E: f64 = 71.7e9;
const NU: f64 = 0.33;
/// The tip force: small (tip deflection 0.35 % of the span), so that the lever arm of the
/// deformed strip is the reference one within 1e-5.
const P: f64 = 0.1;

fn all_stations() -> RecoveryRequest {
    RecoveryRequest {
        surfaces: Surface::ALL.to_vec(),
        layers: true,
        section_forces: true,
    }
}

fn matrix(t: &Voigt) -> Matrix3<f64> {
    Matrix3::new(t[0], t[3], t[4], t[3], t[1], t[5], t[4], t[5], t[2])
}

/// A local-frame tensor of a material point in global components.
fn global(p: &MaterialPoint, t: &Voigt) -> Matrix3<f64> {
    p.frame * matrix(t) * p.frame.transpose()
}

// ------------------------------------------------------------------------------------
// (a) bending stress of the cantilever strip

fn strip_scene(variant: &str, options: &str, four_node: bool) -> SceneFile {
    let loads = if four_node {
        "[[load]]\nkind = \"point\"\nat = \"se\"\nforce = [0.0, 0.0, 0.05]\n\n\
         [[load]]\nkind = \"point\"\nat = \"ne\"\nforce = [0.0, 0.0, 0.05]\n\n"
    } else {
        "[[load]]\nkind = \"point\"\nat = \"east-mid\"\nforce = [0.0, 0.0, 0.1]\n\n"
    };
    let text = format!(
        "[geometry]\nkind = \"rectangle\"\nlx = {L}\nly = {W}\nthickness = {H}\n\n\
         [mesh]\nnx = 20\nny = 1\n\n\
         [element]\nvariant = \"{variant}\"\n{options}\n\n\
         [material]\nyoung = {E}\npoisson = {NU}\n\n\
         [[support]]\nat = \"west\"\nkinds = [\"all\"]\n\n\
         {loads}\
         [analysis]\nkind = \"static\"\n\n\
         [analysis.newton]\nresidual_tolerance = 1e-4\nincrement_tolerance = 1e-10\n\n\
         [output]\npoints = []\nvtu = false\nfields = [\"pk2\", \"section_forces\"]\n"
    );
    SceneFile::parse(Path::new("strip-stress.toml"), text).expect("valid scene")
}

/// The largest relative error of the surface stresses and of the section moment against
/// beam theory over the Gauss points with `L/4 ≤ x ≤ 3L/4`, and the number of points.
fn strip_bending_error(variant: &str, options: &str, four_node: bool) -> (f64, f64, usize) {
    let file = strip_scene(variant, options, four_node);
    let built = file.build().unwrap_or_else(|e| panic!("{e}"));
    let (result, q) = ancf::run::solve(&file, &built, 0.0, None);
    assert!(result.converged, "{variant}: {:?}", result.error);
    let request = file
        .scene
        .output
        .stress_request()
        .unwrap()
        .expect("stress requested");
    let recoveries = recover_model(&built.model, &q, &request.recovery).expect("recovery");
    let i = W * H.powi(3) / 12.0;
    let (mut stress_err, mut moment_err, mut n) = (0.0f64, 0.0f64, 0);
    for r in &recoveries {
        let top = r
            .stations
            .iter()
            .position(|s| *s == Station::Surface(Surface::Top))
            .unwrap();
        let bottom = r
            .stations
            .iter()
            .position(|s| *s == Station::Surface(Surface::Bottom))
            .unwrap();
        for p in 0..r.inplane.len() {
            let x = r.point(p, top).reference_position[0];
            if !(0.25 * L..=0.75 * L).contains(&x) {
                continue;
            }
            let m = (L - x) * P;
            let expect = m * (0.5 * H) / i;
            // a tip force along +z bends the strip upward: the top fibres are compressed
            let s_top = r.point(p, top).pk2[0];
            let s_bottom = r.point(p, bottom).pk2[0];
            stress_err = stress_err.max((s_top / -expect - 1.0).abs());
            stress_err = stress_err.max((s_bottom / expect - 1.0).abs());
            let m11 = r.sections[p].moment[0];
            moment_err = moment_err.max((m11 / (-m / W) - 1.0).abs());
            n += 1;
        }
    }
    (stress_err, moment_err, n)
}

#[test]
fn cantilever_root_bending_stress_matches_beam_theory() {
    for (variant, options, four_node) in [
        ("thin48-c1", "", false),
        ("shell8", "remedy = \"ans-shear\"", false),
    ] {
        let (stress_err, moment_err, n) = strip_bending_error(variant, options, four_node);
        eprintln!(
            "{variant} {options:?}: max |S11/(Mc/I) − 1| = {stress_err:.2e}, max |M11/M − 1| = {moment_err:.2e} \
             over {n} points"
        );
        assert!(n >= 10, "{variant}: only {n} points sampled");
        assert!(
            stress_err < 0.01,
            "{variant}: bending stress off by {stress_err:.3e}"
        );
        assert!(
            moment_err < 0.01,
            "{variant}: section moment off by {moment_err:.3e}"
        );
    }
}

// ------------------------------------------------------------------------------------
// (b) membrane patch test

/// A distorted element in the xy-plane.
fn distorted(
    registry: &Registry,
    variant: &str,
    options: serde_json::Value,
    corners: [[f64; 2]; 4],
) -> Box<dyn Element> {
    let v = registry.get(variant).unwrap_or_else(|e| panic!("{variant}: {e}"));
    let parsed = v.parse_options(options, registry).unwrap();
    let map = BilinearQuad {
        corners: corners.map(|c| Vector3::new(c[0], c[1], 0.0)),
        half_thickness: 0.02,
    };
    let material = Elastic::new(2.0e11, 0.3, 0.0).unwrap();
    let reference = ReferenceElement {
        map: &map,
        material,
        section: None,
    };
    v.build(&reference, &parsed, registry).unwrap()
}

/// Every nodal vector mapped by `f` (positions translated by `t`).
fn mapped(element: &dyn Element, f: &Matrix3<f64>, t: Vector3<f64>) -> Vec<f64> {
    let q0 = element.reference_coordinates();
    let mut q = Vec::with_capacity(q0.len());
    for (k, v) in q0.chunks_exact(3).enumerate() {
        let r = f * Vector3::new(v[0], v[1], v[2]);
        let fun = element.dofs()[k].functional;
        let r = if fun.dx + fun.dy + fun.dz == 0 { r + t } else { r };
        q.extend(r.iter());
    }
    q
}

#[derive(Clone, Copy, Debug)]
enum Law {
    PlaneStress,
    SaintVenantKirchhoff,
}

#[test]
fn membrane_patch_gives_the_exact_constant_stress() {
    let registry = Registry::standard();
    let (young, nu) = (2.0e11, 0.3);
    let cases: [(&str, serde_json::Value, Law); 7] = [
        ("thin48-c1", json!({}), Law::PlaneStress),
        (
            "thin36-c0",
            json!({"membrane_rule": {"gauss": 2}, "bending_rule": {"gauss": 3}}),
            Law::PlaneStress,
        ),
        (
            "shell8",
            json!({"remedy": "ans-shear", "thickness_ans": true}),
            Law::PlaneStress,
        ),
        ("shell9", json!({}), Law::PlaneStress),
        (
            "shell4",
            json!({"energy": "continuum"}),
            Law::SaintVenantKirchhoff,
        ),
        (
            "shell4",
            json!({"energy": "continuum", "ans_shear": true, "thickness_ans": true, "eas": "yamashita5"}),
            Law::SaintVenantKirchhoff,
        ),
        (
            "fp48",
            json!({"energy": "continuum", "law": "decoupled"}),
            Law::PlaneStress,
        ),
    ];
    let meshes = [
        [[0.0, 0.0], [1.0, 0.1], [1.2, 0.9], [-0.1, 1.1]],
        [[0.1, -0.2], [0.9, 0.0], [1.0, 1.0], [0.2, 0.7]],
    ];
    // F − I: in-plane, unsymmetric (stretch, shear and a small rotation)
    let f = Matrix3::new(
        1.0 + 1.2e-3,
        -0.7e-3,
        0.0,
        0.4e-3,
        1.0 - 0.5e-3,
        0.0,
        0.0,
        0.0,
        1.0,
    );
    let e_exact = 0.5 * (f.transpose() * f - Matrix3::identity());
    let (lambda, mu) = (
        young * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)),
        young / (2.0 * (1.0 + nu)),
    );
    for (variant, options, law) in cases {
        for corners in meshes {
            let el = distorted(&registry, variant, options.clone(), corners);
            let q = mapped(el.as_ref(), &f, Vector3::new(0.3, -0.1, 0.2));
            let r = el
                .recover(
                    &q,
                    &RecoveryRequest {
                        surfaces: Surface::ALL.to_vec(),
                        layers: false,
                        section_forces: false,
                    },
                )
                .expect("supported")
                .expect("recovered");
            let s_exact = match law {
                Law::PlaneStress => {
                    let c = young / (1.0 - nu * nu);
                    let (e11, e22, e12) = (e_exact[(0, 0)], e_exact[(1, 1)], e_exact[(0, 1)]);
                    Matrix3::new(
                        c * (e11 + nu * e22),
                        c * (1.0 - nu) * e12,
                        0.0,
                        c * (1.0 - nu) * e12,
                        c * (e22 + nu * e11),
                        0.0,
                        0.0,
                        0.0,
                        0.0,
                    )
                }
                Law::SaintVenantKirchhoff => {
                    Matrix3::identity() * (lambda * e_exact.trace()) + e_exact * (2.0 * mu)
                }
            };
            let scale_e = e_exact.amax();
            let scale_s = s_exact.amax();
            let mut worst = (0.0f64, 0.0f64);
            for p in &r.points {
                let e = global(p, &p.green_lagrange);
                let s = global(p, &p.pk2);
                let de = (0..2)
                    .flat_map(|i| (0..2).map(move |j| (i, j)))
                    .fold(0.0f64, |m, (i, j)| m.max((e[(i, j)] - e_exact[(i, j)]).abs()));
                worst.0 = worst.0.max(de / scale_e);
                worst.1 = worst.1.max((s - s_exact).amax() / scale_s);
            }
            eprintln!(
                "{variant} {options}: {} points, strain error {:.1e}, stress error {:.1e}",
                r.points.len(),
                worst.0,
                worst.1
            );
            assert!(
                worst.0 <= 1e-10,
                "{variant} {options}: strain error {:e}",
                worst.0
            );
            assert!(
                worst.1 <= 1e-10,
                "{variant} {options}: stress error {:e}",
                worst.1
            );
        }
    }
}

// ------------------------------------------------------------------------------------
// (c) rigid motion over the registry

fn option_sets(family: &str) -> Vec<serde_json::Value> {
    match family {
        "thin-plate" => vec![
            json!({}),
            json!({"membrane_rule": {"gauss": 2}, "bending_rule": {"gauss": 3}}),
            json!({"curvature": "unit-normal"}),
        ],
        "shell" => vec![
            json!({}),
            json!({"remedy": "ri-membrane-shear", "thickness_ans": true}),
            json!({"remedy": "ans-shear"}),
            json!({"energy": "continuum"}),
            json!({"energy": "continuum", "law": "decoupled"}),
            json!({"energy": "continuum", "ans_shear": true, "thickness_ans": true, "eas": "yamashita5"}),
        ],
        _ => vec![json!({})],
    }
}

#[test]
fn rigid_motion_gives_zero_strain_and_stress_for_every_variant() {
    let registry = Registry::standard();
    let young = 2.0e11;
    let h = 0.04;
    let rotation = Rotation3::from_axis_angle(&Unit::new_normalize(Vector3::new(0.3, -0.7, 0.2)), 1.1);
    let rot = *rotation.matrix();
    let place = rotation * Rotation3::from_axis_angle(&Vector3::x_axis(), 0.4);
    let corners = [[0.0, 0.0], [1.1, 0.1], [1.2, 0.9], [-0.1, 1.0]];
    let mut checked = 0;
    for v in registry.variants() {
        for options in option_sets(v.family()) {
            let Ok(parsed) = v.parse_options(options.clone(), &registry) else {
                continue;
            };
            // the reference itself rotated out of the xy-plane
            let map = BilinearQuad {
                corners: corners
                    .map(|c| place * Vector3::new(c[0], c[1], 0.0) + Vector3::new(1.0, 2.0, -0.5)),
                half_thickness: 0.5 * h,
            };
            let reference = ReferenceElement {
                map: &map,
                material: Elastic::new(young, 0.3, 0.0).unwrap(),
                section: None,
            };
            let Ok(el) = v.build(&reference, &parsed, &registry) else {
                continue;
            };
            let what = format!("{} {options}", v.name());
            for (label, q) in [
                ("reference", el.reference_coordinates().to_vec()),
                ("rigid", mapped(el.as_ref(), &rot, Vector3::new(0.4, -2.0, 1.5))),
            ] {
                let r = el
                    .recover(&q, &all_stations())
                    .unwrap_or_else(|| panic!("{what}: recovery not supported"))
                    .unwrap_or_else(|e| panic!("{what}: {e}"));
                assert!(
                    !r.points.is_empty() && r.sections.len() == r.inplane.len(),
                    "{what}"
                );
                for p in &r.points {
                    let e = p.green_lagrange.iter().fold(0.0f64, |m, x| m.max(x.abs()));
                    let s = p.pk2.iter().fold(0.0f64, |m, x| m.max(x.abs()));
                    let c = p.cauchy().iter().fold(0.0f64, |m, x| m.max(x.abs()));
                    assert!(e <= 1e-10, "{what} {label}: |E| = {e:e} at {:?}", p.xi);
                    assert!(s <= 1e-10 * young, "{what} {label}: |S| = {s:e} at {:?}", p.xi);
                    assert!(c <= 1e-10 * young, "{what} {label}: |σ| = {c:e} at {:?}", p.xi);
                    assert!(
                        p.energy_density.abs() <= 1e-20 * young,
                        "{what} {label}: ψ = {:e}",
                        p.energy_density
                    );
                }
                for sf in &r.sections {
                    let n = sf
                        .membrane
                        .iter()
                        .chain(&sf.shear)
                        .fold(0.0f64, |m, x| m.max(x.abs()));
                    let m = sf.moment.iter().fold(0.0f64, |m, x| m.max(x.abs()));
                    assert!(n <= 1e-10 * young * h, "{what} {label}: |N|, |Q| = {n:e}");
                    assert!(m <= 1e-10 * young * h * h, "{what} {label}: |M| = {m:e}");
                }
            }
            checked += 1;
        }
    }
    // every variant of the registry is covered by at least one option set
    assert!(checked >= registry.variants().count(), "checked {checked}");
}
