//! Membrane and bending patch tests of the shell and thin plate elements.
//!
//! **Distorted patch** (MacNeal–Harder): the rectangle `0.24 × 0.12` with the interior
//! nodes `(0.04, 0.02), (0.18, 0.03), (0.16, 0.08), (0.08, 0.08)`, five quadrilaterals (the
//! interior one and the four around it, counter-clockwise), `h = 0.001`, `E = 1e6`,
//! `ν = 0.25`. The 8- and 9-node elements are straight sided: midside nodes at the edge
//! midpoints, the 9-node centre at the bilinear centre `ξ = η = 0`. Each element's reference
//! `q0` comes from its own [`BilinearQuad`] (`r_z` = unit normal), nominal `L, W` = mean
//! edge lengths; global nodes are merged by position, so shared nodes get identical
//! reference coordinates (checked by [`ModelBuilder::build`]).
//!
//! **Rectangular patch**: `3 × 2` elements with unequal sizes (x breaks `0, 0.06, 0.15,
//! 0.24`, y breaks `0, 0.05, 0.12`), and the **skewed patch**: the same sheared by
//! `x ↦ x + y/2` (parallelograms, i.e. distorted but affine elements). The thin elements
//! (thin48-c1, thin36-c1, thin36-c0) only run on these two: their nodal slopes `r_x, r_y`
//! are derivatives along each element's own axes, so distorted neighbours cannot share
//! them (the builder rejects the distorted patch, asserted); on the rectangular and skewed
//! patches all elements share their axes, and the exact slopes are taken along them. The
//! shells run on all three patches, which separates non-affine distortion from skew.
//!
//! In both tests every nodal vector of every boundary node is prescribed with the exact
//! field (all three components: positions, `r_z` of the shells, `r_x, r_y, r_xy` of the
//! thin elements) and the interior ones are solved for:
//!
//! * **Membrane**: `u = a (x + y/2)`, `v = a (y + x/2)`, `a = 1e-3`, `w = 0`, `r_z = e_z`.
//!   A homogeneous deformation (constant `F`) has constant Green–Lagrange strain, hence
//!   constant stress and zero divergence: it is an *exact* solution of the nonlinear
//!   problem for any `a`, not only in the linear limit (and the energy of eq. 17.49 does not
//!   couple `ε_zz` or the shear to the in-plane strain, so `r_z = e_z` stays exact). The
//!   quadratic Green–Lagrange terms therefore cause no error and `a = 1e-3` can be checked
//!   against the exact field at round-off: pass = interior nodal vectors within `1e-9` of
//!   the exact field (relative to the displacement scale `max |u|`, slopes relative to
//!   `a`) and the Green–Lagrange strain at 5 points per element (from
//!   [`Element::position`] by a fourth-order central difference, exact for the polynomial
//!   degrees of all elements here) within `1e-9` of the exact constant strain, relative to
//!   its largest component.
//! * **Bending**: `w = b (x² + xy + y²)/2`, `b = 1e-4`, in-plane positions unchanged,
//!   `r_z = (−w_x, −w_y, 1)/|·|` (thin elements: `r_x = (1, 0, w_x)`, `r_y = (0, 1, w_y)`,
//!   `r_xy = (0, 0, w_xy)`). Constant curvature means constant moments and zero transverse
//!   shear force, so this is the exact Mindlin and Kirchhoff solution in the linear limit.
//!   Deviations of the exact nonlinear solution: slopes `≤ 3e-5` give membrane strains
//!   `½ w_x² ≈ 5e-10` and in-plane forces `N ≈ 5e-7 N/m`, whose effect on `w` is of the
//!   order `N L² / (π² D) ≈ 1e-5` (`D = E h³ / 12(1 − ν²) = 8.9e-5`), and `ε_zz` of the
//!   interpolated unit normals `~ (Δ slope)² ≈ 1e-10`. So a pass is a relative error
//!   `< 1e-3` (two orders above these) of the interior nodal positions and slopes (`r_z`;
//!   thin: `r_x, r_y, r_xy`) and, at 5 sample points per element, of the shells' rotation
//!   field `r_z` (whose derivatives are the curvature; their `w` interpolant need not be
//!   quadratic, e.g. the bilinear one) or of `w` and `∇w` of the thin elements, each
//!   relative to its scale (`max |w|`, `max |∇w|`). A fail is an error above `1e-3`,
//!   asserted as such.
//!
//! The outcomes asserted per variant are those of [`EXPECTED`], with the reasons in its
//! comments; the table with the measured errors is printed and, with `ANCF_WRITE_DOCS=1`,
//! written to `docs/benchmarks/patch-tests.md`.

use ancf_core::element::Element;
use ancf_core::geometry::{nodal_coordinates, BilinearQuad};
use ancf_core::interpolation::{Functional, Interpolation};
use ancf_core::material::Elastic;
use ancf_core::model::ModelBuilder;
use ancf_core::nalgebra::{Matrix2, Matrix3x2, Vector2, Vector3};
use ancf_elements::{
    shell, thin_plate, Remedy, Shell4, Shell8, Shell9, ShellOptions, Thin36C0, Thin36C1, Thin48C1,
    ThinPlateOptions,
};
use ancf_solvers::{solve_static, ConvergenceCriterion, NewtonOptions};
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use std::sync::OnceLock;

const H: f64 = 0.001;
const YOUNG: f64 = 1e6;
const NU: f64 = 0.25;
/// Membrane field amplitude `a`.
const A: f64 = 1e-3;
/// Bending field amplitude `b`.
const B: f64 = 1e-4;
/// Pass threshold of the membrane patch (exact solution, round-off only).
const MEMBRANE_TOL: f64 = 1e-9;
/// Pass threshold of the bending patch (see the module docs).
const BENDING_TOL: f64 = 1e-3;

fn material() -> Elastic {
    Elastic::new(YOUNG, NU, 0.0).expect("valid material")
}

/// A patch: the corners (counter-clockwise) of its elements, and the unit directions of
/// the element axes `ξ, η` where all elements share them (for the nodal slopes of the
/// thin elements; the shells only use `r, r_z`).
struct Patch {
    quads: Vec<[[f64; 2]; 4]>,
    axes: [[f64; 2]; 2],
}

/// A point rounded to 1e-9 (to match shared edges).
type Key = (i64, i64);
/// An edge from one point to another.
type Segment = [[f64; 2]; 2];

impl Patch {
    /// The boundary edges: those of exactly one element.
    fn boundary_edges(&self) -> Vec<Segment> {
        let key = |p: [f64; 2]| ((p[0] * 1e9).round() as i64, (p[1] * 1e9).round() as i64);
        let mut count: BTreeMap<(Key, Key), (Segment, usize)> = BTreeMap::new();
        for c in &self.quads {
            for k in 0..4 {
                let (a, b) = (c[k], c[(k + 1) % 4]);
                let (ka, kb) = (key(a), key(b));
                let e = count.entry((ka.min(kb), ka.max(kb))).or_insert(([a, b], 0));
                e.1 += 1;
            }
        }
        count
            .into_values()
            .filter(|(_, n)| *n == 1)
            .map(|(e, _)| e)
            .collect()
    }

    fn corners(&self) -> impl Iterator<Item = [f64; 2]> + '_ {
        self.quads.iter().flatten().copied()
    }
}

/// Whether `p` lies on one of the `edges`.
fn on_boundary(edges: &[Segment], p: [f64; 2]) -> bool {
    edges.iter().any(|[a, b]| {
        let (ab, ap) = (
            Vector2::new(b[0] - a[0], b[1] - a[1]),
            Vector2::new(p[0] - a[0], p[1] - a[1]),
        );
        let t = (ap.dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
        (ap - ab * t).norm() < 1e-12
    })
}

fn distorted_patch() -> Patch {
    let p = [
        [0.0, 0.0],
        [0.24, 0.0],
        [0.24, 0.12],
        [0.0, 0.12],
        [0.04, 0.02],
        [0.18, 0.03],
        [0.16, 0.08],
        [0.08, 0.08],
    ];
    let quads = [
        [4, 5, 6, 7],
        [0, 1, 5, 4],
        [1, 2, 6, 5],
        [2, 3, 7, 6],
        [3, 0, 4, 7],
    ];
    Patch {
        quads: quads.iter().map(|q| q.map(|k| p[k])).collect(),
        // Not shared: every element has its own axes (only the shells run here).
        axes: [[f64::NAN; 2]; 2],
    }
}

/// The `3 × 2` patch with unequal element sizes, sheared by `x ↦ x + skew · y`
/// (parallelograms for `skew ≠ 0`).
fn rectangular_patch(skew: f64) -> Patch {
    let xs = [0.0, 0.06, 0.15, 0.24];
    let ys = [0.0, 0.05, 0.12];
    let p = |i: usize, j: usize| [xs[i] + skew * ys[j], ys[j]];
    let mut quads = Vec::new();
    for j in 0..2 {
        for i in 0..3 {
            quads.push([p(i, j), p(i + 1, j), p(i + 1, j + 1), p(i, j + 1)]);
        }
    }
    let n = skew.hypot(1.0);
    Patch {
        quads,
        axes: [[1.0, 0.0], [skew / n, 1.0 / n]],
    }
}

fn bilinear(c: &[[f64; 2]; 4], xi: f64, eta: f64) -> [f64; 2] {
    let n = [
        0.25 * (1.0 - xi) * (1.0 - eta),
        0.25 * (1.0 + xi) * (1.0 - eta),
        0.25 * (1.0 + xi) * (1.0 + eta),
        0.25 * (1.0 - xi) * (1.0 + eta),
    ];
    let mut p = [0.0; 2];
    for k in 0..4 {
        p[0] += n[k] * c[k][0];
        p[1] += n[k] * c[k][1];
    }
    p
}

fn quad_geometry(c: &[[f64; 2]; 4]) -> BilinearQuad {
    BilinearQuad {
        corners: c.map(|p| Vector3::new(p[0], p[1], 0.0)),
        half_thickness: 0.5 * H,
    }
}

/// Nominal `(L, W)`: mean lengths of opposite edges.
fn nominal(c: &[[f64; 2]; 4]) -> (f64, f64) {
    let d = |a: [f64; 2], b: [f64; 2]| ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
    (
        0.5 * (d(c[0], c[1]) + d(c[3], c[2])),
        0.5 * (d(c[0], c[3]) + d(c[1], c[2])),
    )
}

fn signed_area(c: &[[f64; 2]; 4]) -> f64 {
    (0..4)
        .map(|k| {
            let (a, b) = (c[k], c[(k + 1) % 4]);
            a[0] * b[1] - b[0] * a[1]
        })
        .sum::<f64>()
        * 0.5
}

/// The exact fields.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Field {
    Membrane,
    Bending,
}

impl Field {
    fn w(&self, p: [f64; 2]) -> (f64, f64, f64) {
        let (x, y) = (p[0], p[1]);
        match self {
            Field::Membrane => (0.0, 0.0, 0.0),
            Field::Bending => (
                0.5 * B * (x * x + x * y + y * y),
                B * (x + 0.5 * y),
                B * (y + 0.5 * x),
            ),
        }
    }

    /// The deformation gradient (3 × 2) at `p`.
    fn gradient(&self, p: [f64; 2]) -> Matrix3x2<f64> {
        match self {
            Field::Membrane => Matrix3x2::new(1.0 + A, 0.5 * A, 0.5 * A, 1.0 + A, 0.0, 0.0),
            Field::Bending => {
                let (_, wx, wy) = self.w(p);
                Matrix3x2::new(1.0, 0.0, 0.0, 1.0, wx, wy)
            }
        }
    }

    fn position(&self, p: [f64; 2]) -> Vector3<f64> {
        let (x, y) = (p[0], p[1]);
        match self {
            Field::Membrane => Vector3::new(x + A * (x + 0.5 * y), y + A * (y + 0.5 * x), 0.0),
            Field::Bending => Vector3::new(x, y, self.w(p).0),
        }
    }

    /// The exact value of the nodal vector `f` at the reference point `p`; slopes along the
    /// element axes `axes` (unit vectors).
    fn nodal_vector(&self, p: [f64; 2], f: Functional, axes: &[[f64; 2]; 2]) -> Vector3<f64> {
        let g = self.gradient(p);
        let (t1, t2) = (Vector2::from(axes[0]), Vector2::from(axes[1]));
        match (f.dx, f.dy, f.dz) {
            (0, 0, 0) => self.position(p),
            (1, 0, 0) => g * t1,
            (0, 1, 0) => g * t2,
            (1, 1, 0) => match self {
                Field::Membrane => Vector3::zeros(),
                // t1ᵀ Hess(w) t2 with w_xx = w_yy = b, w_xy = b/2.
                Field::Bending => Vector3::new(
                    0.0,
                    0.0,
                    B * (t1.dot(&t2) + 0.5 * (t1[0] * t2[1] + t1[1] * t2[0])),
                ),
            },
            (0, 0, 1) => g.column(0).cross(&g.column(1)).normalize(),
            other => panic!("no exact value for the functional {other:?}"),
        }
    }

    /// Scales of the position and slope errors: the largest displacement and `|∇w|` on the
    /// patch (membrane: `a` for the slopes).
    fn scales(&self, patch: &Patch) -> (f64, f64) {
        let mut du = 0.0f64;
        let mut dg = 0.0f64;
        for p in patch.corners() {
            du = du.max((self.position(p) - Vector3::new(p[0], p[1], 0.0)).norm());
            let (_, wx, wy) = self.w(p);
            dg = dg.max(wx.hypot(wy));
        }
        match self {
            Field::Membrane => (du, A),
            Field::Bending => (du, dg),
        }
    }
}

/// Measured errors of one patch test.
#[derive(Clone, Copy, Debug, Default)]
struct Errors {
    /// Interior nodal positions, relative to the displacement scale.
    position: f64,
    /// Interior nodal slopes (`r_z`, or `r_x, r_y, r_xy · L`), relative to the slope scale.
    slope: f64,
    /// Sample points: membrane strain (membrane), `w` and `∇w` (bending), relative.
    field: f64,
    /// Newton iterations (0 if the solve failed).
    iterations: usize,
    solved: bool,
}

impl Errors {
    fn max(&self) -> f64 {
        if self.solved {
            self.position.max(self.slope).max(self.field)
        } else {
            f64::INFINITY
        }
    }
}

type Maker = dyn Fn(&BilinearQuad, f64, f64) -> Box<dyn Element>;

/// Assemble a patch of elements of interpolation `I`, prescribe the exact field on the
/// boundary, solve and measure the errors.
fn run_patch<I: Interpolation>(patch: &Patch, make: &Maker, field: Field) -> Errors {
    let mut points: Vec<[f64; 2]> = Vec::new();
    let mut elements = Vec::new();
    let edges = patch.boundary_edges();
    for c in &patch.quads {
        assert!(signed_area(c) > 0.0, "element {c:?} is not counter-clockwise");
        let nodes: Vec<usize> = I::NODES
            .iter()
            .map(|n| {
                let p = bilinear(c, n[0], n[1]);
                match points
                    .iter()
                    .position(|q| (q[0] - p[0]).hypot(q[1] - p[1]) < 1e-12)
                {
                    Some(k) => k,
                    None => {
                        points.push(p);
                        points.len() - 1
                    }
                }
            })
            .collect();
        let (l, w) = nominal(c);
        elements.push((make(&quad_geometry(c), l, w), nodes));
    }
    let mut b = ModelBuilder::new();
    for p in &points {
        b.add_node([p[0], p[1], 0.0]);
    }
    let mut vectors = BTreeSet::new();
    for (el, nodes) in elements {
        for d in el.dofs() {
            let f = d.functional;
            vectors.insert((nodes[d.node], (f.dx, f.dy, f.dz)));
        }
        b.add_element(el, nodes);
    }
    for &(node, f) in &vectors {
        if on_boundary(&edges, points[node]) {
            let v = field.nodal_vector(points[node], Functional::new(f.0, f.1, f.2), &patch.axes);
            for a in 0..3 {
                b.prescribe(node, Functional::new(f.0, f.1, f.2), a, v[a]);
            }
        }
    }
    let model = b.build().expect("patch model");
    let options = NewtonOptions {
        convergence: ConvergenceCriterion::Increment,
        increment_tolerance: 1e-13,
        max_iterations: 50,
        ..NewtonOptions::default()
    };
    let sol = match solve_static(&model, &options, None) {
        Ok(s) => s,
        Err(_) => return Errors::default(),
    };
    let q = model.coordinates(&sol.unknowns);
    let (du, dg) = field.scales(patch);
    let mut err = Errors {
        iterations: sol.report.total_iterations,
        solved: true,
        ..Errors::default()
    };
    // Interior nodal vectors.
    for (k, v) in model.nodal_vectors().iter().enumerate() {
        let p = points[v.node];
        if on_boundary(&edges, p) {
            continue;
        }
        let f = v.functional();
        let exact = field.nodal_vector(p, f, &patch.axes);
        let got = Vector3::new(q[3 * k], q[3 * k + 1], q[3 * k + 2]);
        let e = (got - exact).norm();
        match f.dx + f.dy + f.dz {
            0 => err.position = err.position.max(e / du),
            1 => err.slope = err.slope.max(e / dg),
            _ => err.slope = err.slope.max(e * 0.24 / dg),
        }
    }
    // The fields at sample points of every element.
    let w_scale = patch.corners().fold(0.0f64, |m, p| m.max(field.w(p).0.abs()));
    let e_exact = green_lagrange(&field.gradient([0.0, 0.0]));
    let e_scale = e_exact.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let shear_deformable = model.nodal_vectors().iter().any(|v| v.functional == (0, 0, 1));
    for e in 0..model.n_elements() {
        let el = model.element(e);
        let qe = model.element_coordinates(e, &q);
        let q0 = el.reference_coordinates();
        if shear_deformable {
            let rz0 = transverse_slope(el, q0, [0.3, -0.2]);
            assert!((rz0 - Vector3::z()).norm() < 1e-12, "reference r_z {rz0:?}");
        }
        for s in [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5], [0.0, 0.0]] {
            let (x0, j0) = position_and_jacobian(el, q0, s);
            let (x, j) = position_and_jacobian(el, &qe, s);
            let p = [x0[0], x0[1]];
            let jr = Matrix2::new(j0[(0, 0)], j0[(0, 1)], j0[(1, 0)], j0[(1, 1)]);
            let g = j * jr.try_inverse().expect("regular reference Jacobian");
            match field {
                Field::Membrane => {
                    let d = (green_lagrange(&g) - e_exact).abs().max();
                    err.field = err.field.max(d / e_scale);
                }
                Field::Bending => {
                    let ex = (Vector2::new(x[0], x[1]) - Vector2::new(p[0], p[1])).norm() / w_scale;
                    err.field = err.field.max(ex);
                    if shear_deformable {
                        // The rotation field: r_z, whose derivatives are the curvature.
                        let rz = transverse_slope(el, &qe, s);
                        let exact = field.nodal_vector(p, Functional::new(0, 0, 1), &patch.axes);
                        err.field = err.field.max((rz - exact).norm() / dg);
                    } else {
                        // Kirchhoff: the rotation is the gradient of w.
                        let (w, wx, wy) = field.w(p);
                        let ew = (x[2] - w).abs() / w_scale;
                        let eg = (Vector2::new(g[(2, 0)], g[(2, 1)]) - Vector2::new(wx, wy)).norm() / dg;
                        err.field = err.field.max(ew).max(eg);
                    }
                }
            }
        }
    }
    err
}

/// The transverse slope `r_z` of a shell at `(ξ, η)`: the position is linear in `ζ` with
/// `∂r/∂ζ = (h/2) r_z`.
fn transverse_slope(el: &dyn Element, q: &[f64], s: [f64; 2]) -> Vector3<f64> {
    (el.position(q, [s[0], s[1], 1.0]) - el.position(q, [s[0], s[1], -1.0])) / H
}

fn green_lagrange(g: &Matrix3x2<f64>) -> Matrix2<f64> {
    (g.transpose() * g - Matrix2::identity()) * 0.5
}

/// Midplane position and its parametric Jacobian `∂r/∂(ξ, η)` by the fourth-order central
/// difference with step 1/4 (exact for polynomials of degree ≤ 4 in each direction).
fn position_and_jacobian(el: &dyn Element, q: &[f64], s: [f64; 2]) -> (Vector3<f64>, Matrix3x2<f64>) {
    let h = 0.25;
    let r = |a: f64, b: f64| el.position(q, [s[0] + a, s[1] + b, 0.0]);
    let d = |e: [f64; 2]| {
        (r(-2.0 * h * e[0], -2.0 * h * e[1]) - r(2.0 * h * e[0], 2.0 * h * e[1])
            + (r(h * e[0], h * e[1]) - r(-h * e[0], -h * e[1])) * 8.0)
            / (12.0 * h)
    };
    let (dx, dy) = (d([1.0, 0.0]), d([0.0, 1.0]));
    (r(0.0, 0.0), Matrix3x2::from_columns(&[dx, dy]))
}

fn shell_maker<I: Interpolation>(options: ShellOptions) -> Box<Maker> {
    Box::new(move |g, l, w| {
        let q0 = nodal_coordinates::<I, _>(g, [0.5 * l, 0.5 * w, 0.5 * H]);
        Box::new(shell::<I>(material(), H, l, w, q0, options).expect("shell element"))
    })
}

fn thin_maker<I: Interpolation>() -> Box<Maker> {
    Box::new(move |g, l, w| {
        let q0 = nodal_coordinates::<I, _>(g, [0.5 * l, 0.5 * w, 0.5 * H]);
        Box::new(thin_plate::<I>(material(), H, l, w, q0, ThinPlateOptions::default()).expect("thin plate"))
    })
}

/// One variant and its expected outcomes, per test of [`TESTS`]; `None` where the test
/// does not apply.
struct Expected {
    element: &'static str,
    remedy: Option<Remedy>,
    thickness_ans: bool,
    pass: [Option<bool>; 6],
}

const fn shell_variant(
    element: &'static str,
    remedy: Remedy,
    thickness_ans: bool,
    pass: [bool; 6],
) -> Expected {
    Expected {
        element,
        remedy: Some(remedy),
        thickness_ans,
        pass: [
            Some(pass[0]),
            Some(pass[1]),
            Some(pass[2]),
            Some(pass[3]),
            Some(pass[4]),
            Some(pass[5]),
        ],
    }
}

/// Thin elements: no distorted patch (see the module docs).
const fn thin_variant(element: &'static str, pass: [bool; 4]) -> Expected {
    Expected {
        element,
        remedy: None,
        thickness_ans: false,
        pass: [
            None,
            None,
            Some(pass[0]),
            Some(pass[1]),
            Some(pass[2]),
            Some(pass[3]),
        ],
    }
}

const P: bool = true;
const F: bool = false;

/// The asserted outcomes: `[membrane, bending]` on the distorted, rectangular and skewed
/// patch (P = passes, F = fails). The membrane patch passes everywhere: every space
/// contains the linear field on bilinear maps, and the reduced rules are consistent for it.
const EXPECTED: [Expected; 14] = [
    // Bending fails on every patch: shear locking of the bilinear transverse shear field
    // with the full 2 × 2 rule (L_e / h ≈ 50 … 240); measured 3e-2 … 3e-1.
    shell_variant("shell4", Remedy::Unmodified, false, [P, F, P, F, P, F]),
    // The one-point shear passes bending on rectangles and parallelograms but fails on the
    // distorted (non-affine) patch: measured 0.71, the same with the thickness ANS (the
    // thickness strain plays no role in this test).
    shell_variant("shell4", Remedy::RiMembraneShear, false, [P, F, P, P, P, P]),
    shell_variant("shell4", Remedy::RiMembraneShear, true, [P, F, P, P, P, P]),
    // Straight sides are not enough for the serendipity element: on a non-affine
    // (trapezoidal) element `x², xy, y²` composed with the bilinear map contain `ξ²η²`,
    // which the 8-node space lacks, so the quadratic `w` is not in the space and the
    // shear cannot vanish. On parallelograms (affine) it is, and all 8-node variants pass.
    // Distorted patch: 3.7e-2 with the full rule (the membrane rule does not matter for
    // bending), 2.3e-1 with the reduced shear rule.
    shell_variant("shell8", Remedy::Unmodified, false, [P, F, P, P, P, P]),
    shell_variant("shell8", Remedy::RiMembrane, false, [P, F, P, P, P, P]),
    shell_variant("shell8", Remedy::RiMembraneShear, false, [P, F, P, P, P, P]),
    // The MITC8 assumed shear does not ask the incomplete space to reproduce the shear
    // field pointwise: it passes the distorted bending patch (2e-6, the nonlinear level).
    shell_variant("shell8", Remedy::AnsShear, false, [P, P, P, P, P, P]),
    shell_variant("shell8", Remedy::RiMembraneShear, true, [P, F, P, P, P, P]),
    // The biquadratic space contains every quadratic of (x, y) on a bilinear map: passes.
    shell_variant("shell9", Remedy::Unmodified, false, [P, P, P, P, P, P]),
    shell_variant("shell9", Remedy::RiMembraneShear, false, [P, P, P, P, P, P]),
    shell_variant("shell9", Remedy::Unmodified, true, [P, P, P, P, P, P]),
    // Thin elements: rectangular and skewed patch only. The bicubic 48-dof element and the
    // incomplete quartic 36-dof C0 element contain the quadratic field.
    thin_variant("thin48-c1", [P, P, P, P]),
    // Dropping the twist vectors r_xy forces zero twist w_xy at the nodes, but the field has
    // w_xy = b/2: fails bending (2.4e-3 rectangular, 4.3e-3 skewed; the error does not
    // shrink under refinement, see B1 in docs/benchmarks/README.md).
    thin_variant("thin36-c1", [P, F, P, F]),
    thin_variant("thin36-c0", [P, P, P, P]),
];

impl Expected {
    fn label(&self) -> String {
        match self.remedy {
            Some(r) => {
                let ans = if self.thickness_ans {
                    " + thickness ANS"
                } else {
                    ""
                };
                format!("{} {}{ans}", self.element, r.name())
            }
            None => self.element.to_string(),
        }
    }

    fn run(&self, patch: &Patch, field: Field) -> Errors {
        let options = self.remedy.map(|remedy| ShellOptions {
            remedy,
            thickness_ans: self.thickness_ans,
        });
        match (self.element, options) {
            ("shell4", Some(o)) => run_patch::<Shell4>(patch, &*shell_maker::<Shell4>(o), field),
            ("shell8", Some(o)) => run_patch::<Shell8>(patch, &*shell_maker::<Shell8>(o), field),
            ("shell9", Some(o)) => run_patch::<Shell9>(patch, &*shell_maker::<Shell9>(o), field),
            ("thin48-c1", None) => run_patch::<Thin48C1>(patch, &*thin_maker::<Thin48C1>(), field),
            ("thin36-c1", None) => run_patch::<Thin36C1>(patch, &*thin_maker::<Thin36C1>(), field),
            ("thin36-c0", None) => run_patch::<Thin36C0>(patch, &*thin_maker::<Thin36C0>(), field),
            other => panic!("unknown variant {other:?}"),
        }
    }
}

fn variants() -> impl Iterator<Item = &'static Expected> {
    EXPECTED.iter()
}

const TESTS: [(&str, Field, f64); 6] = [
    ("distorted membrane", Field::Membrane, MEMBRANE_TOL),
    ("distorted bending", Field::Bending, BENDING_TOL),
    ("rectangular membrane", Field::Membrane, MEMBRANE_TOL),
    ("rectangular bending", Field::Bending, BENDING_TOL),
    ("skewed membrane", Field::Membrane, MEMBRANE_TOL),
    ("skewed bending", Field::Bending, BENDING_TOL),
];

/// The shear `x ↦ x + SKEW · y` of the skewed patch.
const SKEW: f64 = 0.5;

/// All measured errors, computed once: per variant, per test of [`TESTS`].
fn results() -> &'static Vec<[Option<Errors>; 6]> {
    static RESULTS: OnceLock<Vec<[Option<Errors>; 6]>> = OnceLock::new();
    RESULTS.get_or_init(|| {
        let patches = [distorted_patch(), rectangular_patch(0.0), rectangular_patch(SKEW)];
        variants()
            .map(|v| std::array::from_fn(|t| v.pass[t].map(|_| v.run(&patches[t / 2], TESTS[t].1))))
            .collect()
    })
}

fn check(filter: impl Fn(&Expected, usize) -> bool) {
    let mut count = 0;
    for (v, res) in variants().zip(results()) {
        for (t, (_, _, tol)) in TESTS.iter().enumerate() {
            if !filter(v, t) {
                continue;
            }
            let (Some(expected), Some(e)) = (v.pass[t], res[t]) else {
                continue;
            };
            count += 1;
            assert!(
                e.solved && e.iterations <= 10,
                "{} {}: {e:?}",
                v.label(),
                TESTS[t].0
            );
            assert!(
                (e.max() < *tol) == expected,
                "{} {}: expected {}, measured {e:?}",
                v.label(),
                TESTS[t].0,
                if expected { "pass" } else { "fail" }
            );
        }
    }
    assert!(count > 0);
}

#[test]
fn membrane_patch_all_variants() {
    check(|_, t| TESTS[t].1 == Field::Membrane);
}

#[test]
fn distorted_bending_patch_shells() {
    check(|_, t| t == 1);
}

#[test]
fn rectangular_and_skewed_bending_patch_shells() {
    check(|v, t| (t == 3 || t == 5) && v.remedy.is_some());
}

#[test]
fn rectangular_and_skewed_bending_patch_thin() {
    check(|v, t| (t == 3 || t == 5) && v.remedy.is_none());
}

/// The thin elements cannot use the distorted patch: neighbours disagree on the in-plane
/// slopes, which the model builder rejects.
#[test]
fn thin_elements_reject_the_distorted_patch() {
    let patch = distorted_patch();
    let make = thin_maker::<Thin48C1>();
    let mut b = ModelBuilder::new();
    let mut points: BTreeMap<(i64, i64), usize> = BTreeMap::new();
    for c in &patch.quads {
        let nodes: Vec<usize> = c
            .iter()
            .map(|p| {
                let key = ((p[0] * 1e6).round() as i64, (p[1] * 1e6).round() as i64);
                *points.entry(key).or_insert_with(|| b.add_node([p[0], p[1], 0.0]))
            })
            .collect();
        let (l, w) = nominal(c);
        b.add_element(make(&quad_geometry(c), l, w), nodes);
    }
    let err = b.build().err().expect("the builder rejects inconsistent slopes");
    assert!(err.contains("disagree"), "{err}");
}

/// The table (printed; with `ANCF_WRITE_DOCS=1` written to `docs/benchmarks/patch-tests.md`).
#[test]
fn patch_test_table() {
    let mut md = String::from(
        "# Membrane and bending patch tests\n\n\
         Generated by `ANCF_WRITE_DOCS=1 cargo test --release -p ancf-tests --test patch_tests \
         patch_test_table`; the set-up, the fields and the tolerances are justified in the module \
         comment of `tests/tests/patch_tests.rs`, and the tests assert every pass/fail below \
         (a failure is documented by a test asserting it).\n\n\
         * Distorted patch: MacNeal–Harder, 0.24 × 0.12 with interior nodes (0.04, 0.02), \
         (0.18, 0.03), (0.16, 0.08), (0.08, 0.08), five straight-sided elements (8/9-node: \
         midside nodes at the edge midpoints, centre at ξ = η = 0).\n\
         * Rectangular patch: 3 × 2 elements with x breaks 0, 0.06, 0.15, 0.24 and y breaks \
         0, 0.05, 0.12; skewed patch: the same sheared by x ↦ x + y/2 (parallelograms). The \
         thin elements only run on these two: their slopes r_x, r_y are taken along each \
         element's own axes, which distorted neighbours do not share (the model builder \
         rejects the distorted patch).\n\
         * h = 0.001, E = 1e6, ν = 0.25. Every nodal vector of the boundary nodes prescribed \
         with the exact field, the interior ones solved for (Newton, 2–3 iterations).\n\
         * Membrane: u = 1e-3 (x + y/2), v = 1e-3 (y + x/2). A homogeneous deformation is an \
         exact solution of the nonlinear problem, so the Green–Lagrange quadratic terms cause \
         no error: pass = max error < 1e-9.\n\
         * Bending: w = 1e-4 (x² + xy + y²)/2, r_z the unit normal of the deformed surface \
         (thin: r_x, r_y, r_xy of w). Exact in the linear limit (constant moments, no shear \
         force); the geometric nonlinearity is ≈ 1e-5: pass = max error < 1e-3.\n\n\
         Error: the maximum of the interior nodal positions (relative to the displacement \
         scale), the interior slopes (r_z; thin: r_x, r_y, 0.24 r_xy; relative to max |∇w|, \
         membrane: to 1e-3) and the fields at 5 points per element (membrane: Green–Lagrange \
         strain; bending: r_z for the shells, w and ∇w for the thin elements), each relative \
         to its scale.\n\n\
         | element | distorted membrane | distorted bending | rectangular membrane | rectangular bending \
         | skewed membrane | skewed bending |\n\
         |---|---|---|---|---|---|---|\n",
    );
    for (v, res) in variants().zip(results()) {
        md.push_str(&format!("| {} |", v.label()));
        for (t, (_, _, tol)) in TESTS.iter().enumerate() {
            match res[t] {
                None => md.push_str(" — |"),
                Some(e) if !e.solved => md.push_str(" **fail** (no solution) |"),
                Some(e) => {
                    let verdict = if e.max() < *tol { "pass" } else { "**fail**" };
                    md.push_str(&format!(" {verdict} {:.1e} |", e.max()));
                }
            }
        }
        md.push('\n');
    }
    md.push_str(
        "\n## What the numbers say\n\n\
         * **Membrane**: every variant passes on every patch, at round-off (≤ 1e-11).\n\
         * **Bending, 4-node**: unmodified fails everywhere (shear locking, L_e/h ≈ 50–240); \
         the one-point shear (RI ε_m + γ_t) passes on rectangles and parallelograms and fails \
         on the distorted patch.\n\
         * **Bending, 8-node**: straight sides are necessary but not sufficient. On \
         parallelograms (affine maps) every remedy passes; on the trapezoids of the distorted \
         patch the serendipity space does not contain x², xy, y² (they have ξ²η² terms on a \
         non-affine bilinear map), so the unmodified and RI variants fail. Only the MITC8 \
         assumed shear (ANS γ_t) passes the distorted bending patch.\n\
         * **Bending, 9-node**: passes on every patch (the biquadratic space contains the \
         quadratic field on any bilinear map).\n\
         * **Thin elements**: 48 C1 and 36 C0 pass; 36 C1 fails bending, because dropping \
         r_xy forces zero nodal twist while the field has w_xy = 1e-4/2.\n\
         * The thickness ANS changes nothing here (the tests have no curvature thickness \
         locking to remove); the passing bending errors (2e-6 … 3e-5) are of the order of the \
         estimated geometric nonlinearity, far below the threshold.\n",
    );
    eprintln!("{md}");
    for (v, res) in variants().zip(results()) {
        for e in res.iter().flatten() {
            eprintln!("{}: {e:?}", v.label());
        }
    }
    if std::env::var("ANCF_WRITE_DOCS").as_deref() == Ok("1") {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/benchmarks/patch-tests.md");
        std::fs::write(&path, md).expect("write the patch test table");
    }
}
