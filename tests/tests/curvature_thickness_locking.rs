//! Benchmark B7: curvature thickness locking of the shear and thickness deformable
//! shells (thesis Section 19.3, Fig. 33–36, Table 9).
//!
//! One element `1 m × 1 m`, `h = 0.2 m`, centred on the origin, whose *reference* is the
//! flat square (unit transverse slopes `R_z = e_z`), is evaluated in a *current* state bent
//! out of plane on the radius `r = 1.5 m`, the centre of curvature `Q = (0, 0, −r)` below the
//! element. At `41 × 41` points of the midplane we take
//!
//! * `ε_zz = ½ (r_z·r_z − 1)` (eq. 17.53), and with the thickness ANS of thesis Section 19.3
//!   (`ShellOptions::thickness_ans`) `ε_zz^ANS = ½ (Σ_n N_n (r_z·r_z)_n − 1)`;
//! * `ε^b_xx = (h/2) κ_xx`, `κ_xx = −r_zx·r_x` (eq. 17.54); Table 9 lists absolute values
//!   (with `Q` below the element `κ_xx < 0`).
//!
//! # The curved configurations
//!
//! Nodal positions are placed *by projection*: the node of the flat element at `(x, y)`
//! keeps its in-plane coordinates and is lifted onto the curved surface, and its transverse
//! slope is the unit normal of that surface there (for the arc: the unit vector from `Q`
//! to the node, Fig. 33).
//!
//! * Singly curved: `z = c(x)`, `c(t) = √(r² − t²) − r`. The thesis says "with respect to
//!   the y-axis" and plots the strain bands parallel to the x axis, i.e. it bends along `y`;
//!   by the symmetry of the square element, bending along `x` (as here, so that `κ_xx` is the
//!   bending curvature) gives the same numbers.
//! * Doubly curved, the construction of Section 19.3: "superimposing a set of nodal
//!   coordinates describing a curved element with respect to the x-axis on the singly curved
//!   configuration and re-calculating the slope vectors": `z = c(x) + c(y)`, `r_z` the unit
//!   normal `(−c'(x), −c'(y), 1)/|·|` of that surface.
//!
//! # What reproduces Table 9
//!
//! The thesis's maxima are those of the window `|ξ|, |η| ≤ 0.8` of the element (its contour
//! plots, Fig. 36, apparently stop there): sampled on `41 × 41` points of that window, the
//! unmodified 8-node element gives singly curved `ε^b_xx = 7.1691e-2`, `ε_zz = 4.0830e-4`
//! (thesis `7.169e-2`, `4.083e-4`: all digits) and doubly curved `ε_zz = 8.7703e-3` (thesis
//! `8.764e-3`, +0.07 %; its maximum is the element centre). On the whole element the
//! singly curved bending maximum is on the edge, `7.4517e-2` (+3.9 %), `ε_zz = 4.0869e-4`.
//!
//! The doubly curved bending strain is *not* reproduced: `7.0917e-2` in the window
//! (`7.3307e-2` on the element), +5.5 % against the thesis's `6.723e-2`, and it is not
//! asserted against the thesis. `ε_zz` depends on the nodal slopes only, and the slopes
//! of the superposition match; the bending strain also depends on the positions, and none
//! of the position choices tried with those slopes gets below `6.95e-2` in the window
//! (superposition `7.09e-2`, sphere `7.12e-2`, `Q + r n` `7.03e-2`, arc-length
//! superposition `6.95e-2`). The thesis's value is close to the element-centre value
//! `(h/2)(2/3) = 6.667e-2` (+0.8 %), so it may have been read elsewhere than at the maximum.
//!
//! The other constructions for the slopes do not fit at all: nodes placed by arc length
//! along the circle give singly curved `ε_zz ≈ 3.8e-4` (−7 %), and for the doubly curved
//! shape the point on the sphere of radius `r` about `Q`, or the superimposed positions with
//! slopes radial from `Q` instead of normal, give `ε_zz ≈ 3–4e-3`, less than half of
//! `8.764e-3` (all in the table printed by `b7_table`).

use ancf_core::density::Density;
use ancf_core::element::Element;
use ancf_core::geometry::{nodal_coordinates, BilinearQuad};
use ancf_core::interpolation::{shape_derivatives, Interpolation};
use ancf_core::material::Elastic;
use ancf_core::nalgebra::Vector3;
use ancf_elements::shell::{shell, AnsThickness, Remedy, ShellOptions};
use ancf_elements::{Shell4, Shell8, Shell9};

const R: f64 = 1.5;
const H: f64 = 0.2;
const SIDE: f64 = 1.0;
const SAMPLES: usize = 41;

/// The sampled window `|ξ|, |η| ≤ 0.8` that reproduces the thesis's maxima (see the
/// module comment); `1.0` is the whole element.
const THESIS_WINDOW: f64 = 0.8;

/// Thesis Table 9 (8-node element, unmodified): `[ε^b_xx, ε_zz]` singly, doubly curved.
const TABLE9: [[f64; 2]; 2] = [[7.169e-2, 4.083e-4], [6.723e-2, 8.764e-3]];

/// What this implementation measures for the unmodified 8-node element (same order, the
/// window `|ξ|, |η| ≤ 0.8`).
pub const TABLE9_SHELL8: [[f64; 2]; 2] = [[7.1691e-2, 4.0830e-4], [7.0917e-2, 8.7703e-3]];

/// A current configuration: nodal position and transverse slope of the node at `(x, y)`.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Shape {
    /// `z = c(x)`, positions by projection, radial (= normal) slopes.
    Singly,
    /// Singly curved with the nodes placed by arc length `s = x` along the circle.
    SinglyArcLength,
    /// `z = c(x) + c(y)`, slopes the unit normals of that surface (thesis construction).
    DoublyNormal,
    /// `z = c(x) + c(y)`, slopes the unit vectors from `Q` to the nodes.
    DoublyRadial,
    /// The sphere of radius `r` about `Q`: `z = √(r² − x² − y²) − r`, radial slopes.
    Sphere,
}

impl Shape {
    const ALL: [Shape; 5] = [
        Shape::Singly,
        Shape::SinglyArcLength,
        Shape::DoublyNormal,
        Shape::DoublyRadial,
        Shape::Sphere,
    ];

    fn name(&self) -> &'static str {
        match self {
            Shape::Singly => "singly curved, projected nodes (used)",
            Shape::SinglyArcLength => "singly curved, nodes by arc length",
            Shape::DoublyNormal => "doubly curved, z = c(x) + c(y), normal slopes (used)",
            Shape::DoublyRadial => "doubly curved, z = c(x) + c(y), slopes radial from Q",
            Shape::Sphere => "doubly curved, sphere about Q",
        }
    }

    /// Position and transverse slope of the node at `(x, y)` of the flat element.
    fn node(&self, x: f64, y: f64) -> (Vector3<f64>, Vector3<f64>) {
        let c = |t: f64| (R * R - t * t).sqrt() - R;
        let dc = |t: f64| -t / (R * R - t * t).sqrt();
        let q = Vector3::new(0.0, 0.0, -R);
        match self {
            Shape::Singly => {
                let p = Vector3::new(x, y, c(x));
                (p, Vector3::new(-dc(x), 0.0, 1.0).normalize())
            }
            Shape::SinglyArcLength => {
                let phi = x / R;
                let n = Vector3::new(phi.sin(), 0.0, phi.cos());
                (Vector3::new(0.0, y, 0.0) + q + n * R, n)
            }
            Shape::DoublyNormal => {
                let p = Vector3::new(x, y, c(x) + c(y));
                (p, Vector3::new(-dc(x), -dc(y), 1.0).normalize())
            }
            Shape::DoublyRadial => {
                let p = Vector3::new(x, y, c(x) + c(y));
                (p, (p - q).normalize())
            }
            Shape::Sphere => {
                let p = Vector3::new(x, y, (R * R - x * x - y * y).sqrt() - R);
                (p, (p - q) / R)
            }
        }
    }
}

/// The flat square reference `[-½, ½]²` with `R_z = e_z`.
fn reference<I: Interpolation>() -> Vec<f64> {
    let a = 0.5 * SIDE;
    let g = BilinearQuad {
        corners: [
            Vector3::new(-a, -a, 0.0),
            Vector3::new(a, -a, 0.0),
            Vector3::new(a, a, 0.0),
            Vector3::new(-a, a, 0.0),
        ],
        half_thickness: 0.5 * H,
    };
    nodal_coordinates::<I, _>(&g, half())
}

fn half() -> [f64; 3] {
    [0.5 * SIDE, 0.5 * SIDE, 0.5 * H]
}

/// The current coordinates of `I` in the shape: nodal positions and slopes.
fn current<I: Interpolation>(shape: Shape) -> Vec<f64> {
    let mut q = Vec::with_capacity(3 * I::N_SHAPE);
    for d in I::DOFS {
        let node = I::NODES[d.node];
        let (p, n) = shape.node(0.5 * SIDE * node[0], 0.5 * SIDE * node[1]);
        let f = d.functional;
        let v = match (f.dx, f.dy, f.dz) {
            (0, 0, 0) => p,
            (0, 0, 1) => n,
            _ => panic!("{}: unexpected nodal coordinate {}", I::NAME, f.name()),
        };
        q.extend_from_slice(v.as_slice());
    }
    q
}

/// Maxima over the sampled midplane.
#[derive(Clone, Copy, Debug)]
struct Maxima {
    /// `max |(h/2) κ_xx|`.
    bending: f64,
    /// `max |ε_zz|` of eq. 17.53.
    ezz: f64,
    /// `max |ε_zz^ANS|`.
    ezz_ans: f64,
}

fn gather(b: &[f64], q: &[f64]) -> Vector3<f64> {
    let mut v = Vector3::zeros();
    for (k, bk) in b.iter().enumerate() {
        v += Vector3::new(q[3 * k], q[3 * k + 1], q[3 * k + 2]) * *bk;
    }
    v
}

fn maxima<I: Interpolation>(shape: Shape, window: f64) -> Maxima {
    let q0 = reference::<I>();
    let q = current::<I>(shape);
    let ans = AnsThickness::new::<I>(Elastic::new(1.0, 0.3, 0.0).unwrap(), H).unwrap();
    // The nodal transverse slopes, the kinematic vectors of the ANS density.
    let nodal_rz = |q: &[f64]| -> Vec<Vector3<f64>> {
        ans.kinematics()
            .iter()
            .map(|kv| {
                let ancf_core::density::Site::Fixed(p) = kv.site else {
                    unreachable!()
                };
                gather(
                    shape_derivatives::<I, f64>(p, half()).derivative(kv.derivative),
                    q,
                )
            })
            .collect()
    };
    let (g0, g) = (nodal_rz(&q0), nodal_rz(&q));
    let mut m = Maxima {
        bending: 0.0,
        ezz: 0.0,
        ezz_ans: 0.0,
    };
    for i in 0..SAMPLES {
        for j in 0..SAMPLES {
            let t = |k: usize| window * (-1.0 + 2.0 * k as f64 / (SAMPLES - 1) as f64);
            let xi = [t(i), t(j), 0.0];
            let sd = shape_derivatives::<I, f64>(xi, half());
            let rx = gather(&sd.n_x, &q);
            let rz = gather(&sd.n_z, &q);
            let rzx = gather(&sd.n_xz, &q);
            m.bending = m.bending.max((0.5 * H * rzx.dot(&rx)).abs());
            m.ezz = m.ezz.max((0.5 * (rz.dot(&rz) - 1.0)).abs());
            let prep = ans.prepare(xi, &g0).unwrap();
            let mut inv = [0.0];
            prep.invariants.eval(&g, &mut inv);
            let rzz0 = prep.point.rzz0;
            m.ezz_ans = m.ezz_ans.max((0.5 * (inv[0] - rzz0) / rzz0).abs());
        }
    }
    m
}

fn rel(a: f64, b: f64) -> f64 {
    (a / b - 1.0).abs()
}

/// The unmodified 8-node element reproduces three of the four entries of thesis Table 9
/// within 2 % (sampled on the window `|ξ|, |η| ≤ 0.8`); the doubly curved bending strain
/// is 5.5 % above the thesis's for every construction tried (module comment).
#[test]
fn shell8_reproduces_table9() {
    let s = maxima::<Shell8>(Shape::Singly, THESIS_WINDOW);
    assert!(
        rel(s.bending, TABLE9[0][0]) < 0.02,
        "singly ε^b_xx {:.4e}",
        s.bending
    );
    assert!(rel(s.ezz, TABLE9[0][1]) < 0.02, "singly ε_zz {:.4e}", s.ezz);
    let d = maxima::<Shell8>(Shape::DoublyNormal, THESIS_WINDOW);
    assert!(rel(d.ezz, TABLE9[1][1]) < 0.02, "doubly ε_zz {:.4e}", d.ezz);
    // The recorded values, to four digits (the mismatched one included).
    for (m, rec) in [(s, TABLE9_SHELL8[0]), (d, TABLE9_SHELL8[1])] {
        assert!(
            rel(m.bending, rec[0]) < 1e-4 && rel(m.ezz, rec[1]) < 1e-4,
            "{m:?} vs {rec:?}"
        );
    }
    // On the whole element the singly curved bending maximum sits on the edge ξ = ±1.
    let full = maxima::<Shell8>(Shape::Singly, 1.0);
    assert!(
        rel(full.bending, 7.4517e-2) < 1e-4 && rel(full.ezz, 4.0869e-4) < 1e-4,
        "{full:?}"
    );
}

/// The alternative constructions miss Table 9 (documented in the module comment).
#[test]
fn other_constructions_miss_table9() {
    let arc = maxima::<Shell8>(Shape::SinglyArcLength, THESIS_WINDOW);
    assert!(rel(arc.ezz, TABLE9[0][1]) > 0.05, "{arc:?}");
    for shape in [Shape::DoublyRadial, Shape::Sphere] {
        let m = maxima::<Shell8>(shape, THESIS_WINDOW);
        assert!(m.ezz < 0.5 * TABLE9[1][1], "{}: {m:?}", shape.name());
    }
}

/// The thickness ANS removes the artificial thickness strain of the curved shapes: the
/// nodal slopes are unit vectors, so `ε_zz^ANS` vanishes to rounding, and so does the
/// thickness energy of the element, while the bending strain is unchanged.
#[test]
fn thickness_ans_removes_curvature_thickness_strain() {
    fn check<I: Interpolation>() {
        for shape in [Shape::Singly, Shape::DoublyNormal, Shape::Sphere] {
            let m = maxima::<I>(shape, 1.0);
            assert!(m.ezz_ans < 1e-14, "{} {}: {m:?}", I::NAME, shape.name());
            let material = Elastic::new(2.1e11, 0.3, 0.0).unwrap();
            let options = ShellOptions {
                remedy: Remedy::Unmodified,
                thickness_ans: true,
            };
            let el = shell::<I>(material, H, SIDE, SIDE, reference::<I>(), options).unwrap();
            let q = current::<I>(shape);
            let w_ans = el.model().ans_thickness_term().unwrap().energy(&q);
            let w = el.energy(&q).unwrap();
            assert!(
                w > 0.0 && w_ans.abs() < 1e-13 * w,
                "{}: {w_ans:e} of {w:e}",
                I::NAME
            );
        }
    }
    check::<Shell4>();
    check::<Shell8>();
    check::<Shell9>();
}

/// The 9-node element has the centre node the thesis suspects missing: its artificial
/// thickness strain is far below the 8-node element's for the doubly curved shape.
#[test]
fn shell9_reduces_doubly_curved_thickness_strain() {
    let m8 = maxima::<Shell8>(Shape::DoublyNormal, 1.0);
    let m9 = maxima::<Shell9>(Shape::DoublyNormal, 1.0);
    assert!(m9.ezz < 0.2 * m8.ezz, "shell9 {m9:?} vs shell8 {m8:?}");
    // Singly curved, the two elements interpolate the same quadratic arc.
    let s8 = maxima::<Shell8>(Shape::Singly, 1.0);
    let s9 = maxima::<Shell9>(Shape::Singly, 1.0);
    assert!(rel(s9.ezz, s8.ezz) < 1e-10 && rel(s9.bending, s8.bending) < 1e-10);
}

/// The B7 table for every construction and element (printed; written to
/// `docs/benchmarks/b7-curvature-thickness-locking.md` with `ANCF_WRITE_DOCS=1`).
#[test]
fn b7_table() {
    let mut md = String::from(
        "# B7 curvature thickness locking (thesis Section 19.3, Table 9)\n\n\
         Generated by `ANCF_WRITE_DOCS=1 cargo test --release -p ancf-tests --test \
         curvature_thickness_locking b7_table`.\n\n\
         One element 1 m × 1 m, h = 0.2 m, flat reference, current state bent on r = 1.5 m \
         (see the module comment of `tests/tests/curvature_thickness_locking.rs` for the \
         constructions). Maxima over 41 × 41 midplane points of |ε^b_xx| = |(h/2) κ_xx| \
         (eq. 17.54), |ε_zz| (eq. 17.53) and |ε_zz| with the thickness ANS \
         (`thickness_ans = true`, nodal sampling, Section 19.3).\n\n\
         Thesis Table 9 (8-node, unmodified): singly curved 7.169e-2 / 4.083e-4, doubly \
         curved 6.723e-2 / 8.764e-3.\n\n\
         The window is the sampled square `|ξ|, |η| ≤ w` (w = 1: the whole element; \
         w = 0.8 reproduces the thesis's singly curved maxima to four digits).\n\n\
         | configuration | element | window | max ε^b_xx | max ε_zz | max ε_zz (thickness ANS) |\n\
         |---|---|---|---|---|---|\n",
    );
    fn rows<I: Interpolation>(md: &mut String) {
        for shape in Shape::ALL {
            for window in [1.0, THESIS_WINDOW] {
                let m = maxima::<I>(shape, window);
                md.push_str(&format!(
                    "| {} | {} | {window} | {:.4e} | {:.4e} | {:.1e} |\n",
                    shape.name(),
                    I::NAME,
                    m.bending,
                    m.ezz,
                    m.ezz_ans
                ));
                assert!(m.bending > 0.06 && m.bending < 0.08 && m.ezz_ans < 1e-14, "{m:?}");
            }
        }
    }
    rows::<Shell8>(&mut md);
    rows::<Shell9>(&mut md);
    rows::<Shell4>(&mut md);
    eprintln!("{md}");
    if std::env::var("ANCF_WRITE_DOCS").as_deref() == Ok("1") {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../docs/benchmarks/b7-curvature-thickness-locking.md");
        std::fs::write(&path, md).expect("write the B7 table");
    } else {
        // Every number of the published table is reproduced (to its last printed digit).
        ancf_tests::assert_table_matches_published(&md, "b7-curvature-thickness-locking.md", &[]);
    }
}
