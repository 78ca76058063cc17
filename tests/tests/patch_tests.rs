//! Membrane and bending patch tests of the shell and thin plate elements: the midplane
//! energy (eq. 17.49) and the continuum-mechanics energy (`ancf_elements::continuum`) of
//! the shells, the Kirchhoff energy of the thin plates.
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
//! same holds for the fully parameterized continuum element (fp48: nodal `r, r_x, r_y,
//! r_z`). The other shells run on all three patches, which separates non-affine distortion
//! from skew.
//!
//! In both tests every nodal vector of every boundary node is prescribed with the exact
//! field (all three components: positions, `r_z` of the shells, `r_x, r_y, r_xy` of the
//! thin elements, `r_x, r_y` of fp48, `r_zz` of shell8q) and the interior ones are solved
//! for. The exact through-thickness field depends on the energy's *thickness response*
//! `k`: a state of vanishing transverse normal stress has `E₃₃ = −k (E₁₁ + E₂₂)`, with
//! `k = λ/(λ + 2μ) = ν/(1 − ν)` for the Saint Venant–Kirchhoff continuum and `k = 0` for the
//! midplane energy, the decoupled continuum law and the thin plates (which do not couple
//! the thickness strain to the in-plane strain):
//!
//! * **Membrane**: `u = a (x + y/2)`, `v = a (y + x/2)`, `a = 1e-3`, `w = 0`,
//!   `r_z = λ₃ e_z` with `½ (λ₃² − 1) = −k (E₁₁ + E₂₂)` (`λ₃ = 1` for `k = 0`), `r_zz = 0`.
//!   A homogeneous deformation (constant `F`) has constant Green–Lagrange strain, hence
//!   constant stress and zero divergence: it is an *exact* solution of the nonlinear
//!   problem for any `a`, not only in the linear limit (the energy of eq. 17.49 does not
//!   couple `ε_zz` or the shear to the in-plane strain, so `r_z = e_z` stays exact; the SVK
//!   continuum has `S₃₃ = 0` exactly at the stretch `λ₃`; prescribing `r_z = e_z` instead
//!   fails it, 0.84 for the 8-node element). The
//!   quadratic Green–Lagrange terms therefore cause no error and `a = 1e-3` can be checked
//!   against the exact field at round-off: pass = interior nodal vectors within `1e-9` of
//!   the exact field (relative to the displacement scale `max |u|`, slopes relative to
//!   `a`) and the Green–Lagrange strain at 5 points per element (from
//!   [`Element::position`] by a fourth-order central difference, exact for the polynomial
//!   degrees of all elements here) within `1e-9` of the exact constant strain, relative to
//!   its largest component.
//! * **Bending**: `w = b (x² + xy + y²)/2`, `b = 1e-4`, in-plane positions unchanged,
//!   `r_z = n = (−w_x, −w_y, 1)/|·|` (thin elements: `r_x = (1, 0, w_x)`, `r_y = (0, 1, w_y)`,
//!   `r_xy = (0, 0, w_xy)`), `r_zz = k (w_xx + w_yy) n`. Constant curvature means constant
//!   moments and zero transverse shear force, so this is the exact Mindlin and Kirchhoff
//!   solution in the linear limit, and with `r_zz` the exact 3-D solution (`σ₃₃ = 0`: the
//!   thickness strain `k (w_xx + w_yy) z` is linear through the thickness; prescribing
//!   `r_zz = 0` instead fails it, 0.52 for shell8q).
//!   Deviations of the exact nonlinear solution: slopes `≤ 3e-5` give membrane strains
//!   `½ w_x² ≈ 5e-10` and in-plane forces `N ≈ 5e-7 N/m`, whose effect on `w` is of the
//!   order `N L² / (π² D) ≈ 1e-5` (`D = E h³ / 12(1 − ν²) = 8.9e-5`), and `ε_zz` of the
//!   interpolated unit normals `~ (Δ slope)² ≈ 1e-10`. So a pass is a relative error
//!   `< 1e-3` (two orders above these) of the interior nodal positions and slopes (`r_z`;
//!   thin: `r_x, r_y, r_xy`; fp48: `r_x, r_y, r_z`; shell8q: `r_z, r_zz`; the second
//!   derivatives `r_xy, r_zz` times the patch length 0.24) and, at 5 sample points per
//!   element, of the shells' rotation
//!   field `r_z` (whose derivatives are the curvature; their `w` interpolant need not be
//!   quadratic, e.g. the bilinear one) or of `w` and `∇w` of the thin elements, each
//!   relative to its scale (`max |w|`, `max |∇w|`). A fail is an error above `1e-3`,
//!   asserted as such.
//!
//! The displacement patch test cannot see *Poisson thickness locking* (the constant-curvature
//! field stays an equilibrium of the SVK continuum with a thickness strain constant through
//! the thickness, only with too stiff moments, see [`EXPECTED`]), so the bending tests also
//! record the energy of the solution over the plate energy of the exact field,
//! asserted by [`bending_energy_shows_poisson_thickness_locking`].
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
use ancf_elements::continuum::{continuum, ContinuumLaw, ContinuumOptions, EasSpace};
use ancf_elements::{
    shell, thin_plate, Remedy, Shell4, Shell8, Shell8Q, Shell9, ShellFp48, ShellOptions, Thin36C0, Thin36C1,
    Thin48C1, ThinPlateOptions,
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
    /// element axes `axes` (unit vectors). `k` is the thickness response of the energy
    /// (see [`thickness_response`]): the transverse slope is `r_z = λ₃ n` with
    /// `½ (λ₃² − 1) = E₃₃ = −k (E₁₁ + E₂₂)` (membrane; exact for any amplitude) and
    /// `r_zz = k (w_xx + w_yy) n` (bending, linear limit), `n` the unit normal.
    fn nodal_vector(&self, p: [f64; 2], f: Functional, axes: &[[f64; 2]; 2], k: f64) -> Vector3<f64> {
        let g = self.gradient(p);
        let normal = g.column(0).cross(&g.column(1)).normalize();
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
            (0, 0, 1) => match self {
                Field::Membrane => {
                    let e = green_lagrange(&g);
                    normal * (1.0 - 2.0 * k * (e[(0, 0)] + e[(1, 1)])).sqrt()
                }
                Field::Bending => normal,
            },
            (0, 0, 2) => match self {
                Field::Membrane => Vector3::zeros(),
                Field::Bending => normal * (2.0 * k * B),
            },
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

/// The energy of the exact bending field in plate theory (plane stress through the
/// thickness, no transverse shear): `½ ∫ D [κ₁₁² + κ₂₂² + 2ν κ₁₁κ₂₂ + 2(1 − ν) κ₁₂²] dA` with
/// `κ = ∇∇w = (b, b, b/2)`, `D = E h³ / 12(1 − ν²)`.
fn plate_energy(patch: &Patch) -> f64 {
    let area: f64 = patch.quads.iter().map(signed_area).sum();
    let d = YOUNG * H.powi(3) / (12.0 * (1.0 - NU * NU));
    let (k11, k22, k12) = (B, B, 0.5 * B);
    0.5 * d * area * (k11 * k11 + k22 * k22 + 2.0 * NU * k11 * k22 + 2.0 * (1.0 - NU) * k12 * k12)
}

/// Measured errors of one patch test.
#[derive(Clone, Copy, Debug, Default)]
struct Errors {
    /// Interior nodal positions, relative to the displacement scale.
    position: f64,
    /// Interior nodal slopes (`r_z`, `r_x, r_y`; second derivatives `r_xy, r_zz` times the
    /// patch length 0.24), relative to the slope scale.
    slope: f64,
    /// Sample points: membrane strain (membrane), `w` and `∇w` (bending), relative.
    field: f64,
    /// Bending: the elastic energy of the solution over the plate energy of the exact field
    /// ([`plate_energy`]); not part of the verdict (NaN for the membrane patch).
    energy_ratio: f64,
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
fn run_patch<I: Interpolation>(patch: &Patch, make: &Maker, field: Field, kzz: f64) -> Errors {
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
            let v = field.nodal_vector(points[node], Functional::new(f.0, f.1, f.2), &patch.axes, kzz);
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
        energy_ratio: match field {
            Field::Membrane => f64::NAN,
            Field::Bending => model.energy_of(&q).expect("energy") / plate_energy(patch),
        },
        ..Errors::default()
    };
    // Interior nodal vectors.
    for (k, v) in model.nodal_vectors().iter().enumerate() {
        let p = points[v.node];
        if on_boundary(&edges, p) {
            continue;
        }
        let f = v.functional();
        let exact = field.nodal_vector(p, f, &patch.axes, kzz);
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
                        let exact = field.nodal_vector(p, Functional::new(0, 0, 1), &patch.axes, kzz);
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

/// The transverse slope `r_z` of a shell at `(ξ, η)` of the midplane: the position is
/// linear in `ζ` with `∂r/∂ζ = (h/2) r_z`, or quadratic with `r_zz` (the 8-node `r, r_z,
/// r_zz` element), whose `ζ²` term cancels in the central difference.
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

fn continuum_maker<I: Interpolation>(options: ContinuumOptions) -> Box<Maker> {
    Box::new(move |g, l, w| {
        let q0 = nodal_coordinates::<I, _>(g, [0.5 * l, 0.5 * w, 0.5 * H]);
        continuum::<I>(material(), H, l, w, q0, options).expect("continuum element")
    })
}

fn thin_maker<I: Interpolation>() -> Box<Maker> {
    Box::new(move |g, l, w| {
        let q0 = nodal_coordinates::<I, _>(g, [0.5 * l, 0.5 * w, 0.5 * H]);
        Box::new(thin_plate::<I>(material(), H, l, w, q0, ThinPlateOptions::default()).expect("thin plate"))
    })
}

/// The energy of a variant.
#[derive(Clone, Copy, Debug)]
enum Kind {
    /// The elastic midplane energy of the shells (eq. 17.49).
    Midplane(ShellOptions),
    /// The continuum-mechanics energy (`ancf_elements::continuum`).
    Continuum(ContinuumOptions),
    /// The Kirchhoff energy of the thin plates.
    Thin,
}

/// The thickness response `k` of an energy: the thickness strain of a state of vanishing
/// transverse normal stress is `E₃₃ = −k (E₁₁ + E₂₂)`. The Saint Venant–Kirchhoff continuum
/// couples it through the Poisson ratio, `k = λ / (λ + 2μ) = ν / (1 − ν)`; the midplane
/// energy (eq. 17.49), the decoupled continuum law and the thin plates do not (`k = 0`).
fn thickness_response(kind: &Kind) -> f64 {
    match kind {
        Kind::Continuum(ContinuumOptions {
            law: ContinuumLaw::Svk,
            ..
        }) => NU / (1.0 - NU),
        _ => 0.0,
    }
}

/// One variant and its expected outcomes, per test of [`TESTS`]; `None` where the test
/// does not apply.
struct Expected {
    element: &'static str,
    kind: Kind,
    /// The peer element of Project Chrono the variant corresponds to (empty: none).
    peer: &'static str,
    pass: [Option<bool>; 6],
}

const fn all_patches(pass: [bool; 6]) -> [Option<bool>; 6] {
    [
        Some(pass[0]),
        Some(pass[1]),
        Some(pass[2]),
        Some(pass[3]),
        Some(pass[4]),
        Some(pass[5]),
    ]
}

/// The rectangular and skewed patches only (elements with nodal in-plane slopes).
const fn affine_patches(pass: [bool; 4]) -> [Option<bool>; 6] {
    [
        None,
        None,
        Some(pass[0]),
        Some(pass[1]),
        Some(pass[2]),
        Some(pass[3]),
    ]
}

const fn shell_variant(
    element: &'static str,
    remedy: Remedy,
    thickness_ans: bool,
    pass: [bool; 6],
) -> Expected {
    Expected {
        element,
        kind: Kind::Midplane(ShellOptions {
            remedy,
            thickness_ans,
        }),
        peer: "",
        pass: all_patches(pass),
    }
}

/// Thin elements: no distorted patch (see the module docs).
const fn thin_variant(element: &'static str, pass: [bool; 4]) -> Expected {
    Expected {
        element,
        kind: Kind::Thin,
        peer: "",
        pass: affine_patches(pass),
    }
}

/// Continuum options with the default rule.
const fn solid(law: ContinuumLaw, ans_shear: bool, thickness_ans: bool, eas: EasSpace) -> ContinuumOptions {
    ContinuumOptions::new(law, ans_shear, thickness_ans, eas)
}

const fn continuum_variant(
    element: &'static str,
    peer: &'static str,
    options: ContinuumOptions,
    pass: [bool; 6],
) -> Expected {
    Expected {
        element,
        kind: Kind::Continuum(options),
        peer,
        pass: all_patches(pass),
    }
}

/// The fully parameterized element: no distorted patch, like the thin elements (its nodal
/// `r_x, r_y` are derivatives along each element's own axes).
const fn fp48_variant(peer: &'static str, options: ContinuumOptions, pass: [bool; 4]) -> Expected {
    Expected {
        element: "fp48",
        kind: Kind::Continuum(options),
        peer,
        pass: affine_patches(pass),
    }
}

use ContinuumLaw::{Decoupled, Svk};
const SOLID_SHELL9: EasSpace = EasSpace::SOLID_SHELL9;
const THICKNESS_LINEAR: EasSpace = EasSpace::THICKNESS_LINEAR;
const YAMASHITA5: EasSpace = EasSpace::YAMASHITA5;

const P: bool = true;
const F: bool = false;

/// The asserted outcomes: `[membrane, bending]` on the distorted, rectangular and skewed
/// patch (P = passes, F = fails). The membrane patch passes everywhere (every space
/// contains the linear field on bilinear maps, the reduced rules are consistent for it,
/// and every EAS space satisfies the patch condition eq. 18.60).
const EXPECTED: [Expected; 33] = [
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
    // MITC9 shear (with the reduced or the full membrane rule).
    shell_variant("shell9", Remedy::AnsShear, false, [P, P, P, P, P, P]),
    shell_variant("shell9", Remedy::AnsShearFull, false, [P, P, P, P, P, P]),
    shell_variant("shell8", Remedy::AnsShearFull, false, [P, P, P, P, P, P]),
    // Thin elements: rectangular and skewed patch only. The bicubic 48-dof element and the
    // incomplete quartic 36-dof C0 element contain the quadratic field.
    thin_variant("thin48-c1", [P, P, P, P]),
    // Dropping the twist vectors r_xy forces zero twist w_xy at the nodes, but the field has
    // w_xy = b/2: fails bending (2.4e-3 rectangular, 4.3e-3 skewed; the error does not
    // shrink under refinement, see B1 in docs/benchmarks/README.md).
    thin_variant("thin36-c1", [P, F, P, F]),
    thin_variant("thin36-c0", [P, P, P, P]),
    // The continuum energy (SVK unless marked decoupled). The exact fields include the
    // thickness response of the law (see `thickness_response`). The bending *displacement*
    // patch cannot see Poisson thickness locking: with a through-thickness field linear in ζ
    // (`r_z` independent of ζ) the thickness strain is constant through the thickness, so the
    // SVK stress σ₃₃ = λ (ε₁₁ + ε₂₂) of the bending field is odd in ζ and does no work on any
    // admissible variation: the constant-curvature field stays an exact discrete equilibrium,
    // only with too stiff moments (ε₃₃ = 0 instead of σ₃₃ = 0) — measured in the energy,
    // W / W_plate = 1.174 = (2.5 μ + 2 λ) / (E (2.5 + 1.5 ν) / (2 (1 − ν²))) for this
    // curvature, asserted by `bending_energy_shows_poisson_thickness_locking`.
    //
    // 3423-like (Dvorkin–Bathe shear, corner-tied thickness strain, 5-parameter EAS). The
    // enhanced strain is built in the local frame of the element centre (T₀) and rotated
    // into the frame of each point before it is added to the compatible strain; without the
    // rotation the in-plane modes broke the distorted membrane patch (2.3e-2, the regression
    // test `yamashita5_membrane_follows_the_frame`). Its ζ E₃₃ mode is scaled by
    // det J₀(ξ, η, 0)/det J₀(ξ) (1 on a flat element), not by the Simo–Rifai centre factor
    // of Yamashita et al. and Chrono: with the centre factor the distorted *bending* patch
    // failed by 3.6e-3 (see the eas-thickness-linear diagnostic below); now it passes.
    continuum_variant(
        "shell4",
        "3423",
        solid(Svk, true, true, YAMASHITA5),
        [P, P, P, P, P, P],
    ),
    // 3443-like: the quartic midplane field contains the quadratic w; bending passes on the
    // affine patches (4e-6), Poisson-locked in the energy (1.174).
    fp48_variant("3443", solid(Svk, false, false, EasSpace::NONE), [P, P, P, P]),
    // 3833-like: the r_zz field makes the thickness strain linear in ζ: no Poisson locking
    // (energy 1.00003), interior r_zz = k (w_xx + w_yy) reproduced. On the distorted patch it
    // fails like the 8-node element (the serendipity space lacks x², xy, y² on non-affine
    // maps): 1.6e-1, the largest error in the interior r_zz.
    continuum_variant(
        "shell8q",
        "3833",
        solid(Svk, false, false, EasSpace::NONE),
        [P, F, P, P, P, P],
    ),
    // Full 2×2×2 rule: shear locking of the bilinear element, the same errors as the
    // midplane `shell4 unmodified` (2.7e-1, 3.7e-2, 3.0e-2) with or without the
    // thickness enhancement.
    continuum_variant(
        "shell4",
        "",
        solid(Svk, false, false, EasSpace::NONE),
        [P, F, P, F, P, F],
    ),
    continuum_variant(
        "shell4",
        "",
        solid(Svk, false, false, THICKNESS_LINEAR),
        [P, F, P, F, P, F],
    ),
    // Like the midplane 8-node element: fails the distorted bending patch (3.8e-2, the
    // serendipity space on non-affine maps), passes on the affine ones (Poisson-locked
    // energy 1.174); the decoupled law removes the locking (energy 1.00003), not the
    // distortion failure (3.7e-2).
    continuum_variant(
        "shell8",
        "",
        solid(Svk, false, false, EasSpace::NONE),
        [P, F, P, P, P, P],
    ),
    // MITC8 shear passes the distorted patch (4.1e-6); the ζ (1, ξ, η, …, ξ²η²) space
    // contains the exact thickness strain ζ c det J₀(ξ)/det J₀(0) (det J₀ of a bilinear map
    // is linear in ξ, η): no locking on any patch (energy 1.00003).
    continuum_variant(
        "shell8",
        "",
        solid(Svk, true, true, SOLID_SHELL9),
        [P, P, P, P, P, P],
    ),
    // The biquadratic space passes every patch (4.3e-6), Poisson-locked (1.174) without
    // EAS, unlocked (1.00003) with the 9-parameter thickness space.
    continuum_variant(
        "shell9",
        "",
        solid(Svk, false, false, EasSpace::NONE),
        [P, P, P, P, P, P],
    ),
    continuum_variant(
        "shell9",
        "",
        solid(Svk, false, true, SOLID_SHELL9),
        [P, P, P, P, P, P],
    ),
    continuum_variant(
        "shell9",
        "",
        solid(Svk, true, true, SOLID_SHELL9),
        [P, P, P, P, P, P],
    ),
    continuum_variant(
        "shell8",
        "",
        solid(Decoupled, false, false, EasSpace::NONE),
        [P, F, P, P, P, P],
    ),
    // Affine patches only: the one-parameter thickness space represents E₃₃ = c ζ exactly
    // there (det J₀ constant), energy 1.00003.
    fp48_variant("", solid(Svk, false, false, THICKNESS_LINEAR), [P, P, P, P]),
    // Diagnostics of the 3423-like row. Without EAS it passes every patch (distorted bending
    // 5.4e-6: Dvorkin–Bathe shear removes the locking that fails the full-rule element and
    // the RI midplane element there), Poisson-locked (1.174).
    continuum_variant(
        "shell4",
        "",
        solid(Svk, true, true, EasSpace::NONE),
        [P, P, P, P, P, P],
    ),
    // The one-parameter thickness space. With the Simo–Rifai centre scaling
    // E₃₃ = ζ α det J₀(0)/det J₀(ξ) it could not hold the exact E₃₃ = c ζ where det J₀ varies
    // (non-affine elements): the residual σ₃₃ coupled through λ into non-constant moments and
    // distorted bending failed (3.6e-3 4-node, 2.2e-3 8-node; energy 1.011). Scaled by the
    // midsurface det J₀(ξ, η, 0)/det J₀(ξ) (1 on a flat element) it holds it on every patch.
    continuum_variant(
        "shell4",
        "",
        solid(Svk, true, false, THICKNESS_LINEAR),
        [P, P, P, P, P, P],
    ),
    continuum_variant(
        "shell8",
        "",
        solid(Svk, true, false, THICKNESS_LINEAR),
        [P, P, P, P, P, P],
    ),
    // The decoupled law does not couple E₃₃ into the in-plane stress: the 3423-like options
    // then pass the distorted bending patch (4.2e-6) as well.
    continuum_variant(
        "shell4",
        "",
        solid(Decoupled, true, true, YAMASHITA5),
        [P, P, P, P, P, P],
    ),
];

impl Expected {
    fn label(&self) -> String {
        match &self.kind {
            Kind::Midplane(o) => {
                let ans = if o.thickness_ans { " + thickness ANS" } else { "" };
                format!("{} {}{ans}", self.element, o.remedy.name())
            }
            Kind::Continuum(o) if self.peer.is_empty() => format!("{} {}", self.element, o.name()),
            Kind::Continuum(o) => format!("{} {} ({}-like)", self.element, o.name(), self.peer),
            Kind::Thin => self.element.to_string(),
        }
    }

    fn run(&self, patch: &Patch, field: Field) -> Errors {
        let k = thickness_response(&self.kind);
        match (self.element, self.kind) {
            ("shell4", Kind::Midplane(o)) => run_patch::<Shell4>(patch, &*shell_maker::<Shell4>(o), field, k),
            ("shell8", Kind::Midplane(o)) => run_patch::<Shell8>(patch, &*shell_maker::<Shell8>(o), field, k),
            ("shell9", Kind::Midplane(o)) => run_patch::<Shell9>(patch, &*shell_maker::<Shell9>(o), field, k),
            ("shell4", Kind::Continuum(o)) => {
                run_patch::<Shell4>(patch, &*continuum_maker::<Shell4>(o), field, k)
            }
            ("shell8", Kind::Continuum(o)) => {
                run_patch::<Shell8>(patch, &*continuum_maker::<Shell8>(o), field, k)
            }
            ("shell9", Kind::Continuum(o)) => {
                run_patch::<Shell9>(patch, &*continuum_maker::<Shell9>(o), field, k)
            }
            ("shell8q", Kind::Continuum(o)) => {
                run_patch::<Shell8Q>(patch, &*continuum_maker::<Shell8Q>(o), field, k)
            }
            ("fp48", Kind::Continuum(o)) => {
                run_patch::<ShellFp48>(patch, &*continuum_maker::<ShellFp48>(o), field, k)
            }
            ("thin48-c1", Kind::Thin) => run_patch::<Thin48C1>(patch, &*thin_maker::<Thin48C1>(), field, k),
            ("thin36-c1", Kind::Thin) => run_patch::<Thin36C1>(patch, &*thin_maker::<Thin36C1>(), field, k),
            ("thin36-c0", Kind::Thin) => run_patch::<Thin36C0>(patch, &*thin_maker::<Thin36C0>(), field, k),
            (element, kind) => panic!("unknown variant {element} {kind:?}"),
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
    check(|v, t| (t == 3 || t == 5) && matches!(v.kind, Kind::Midplane(_)));
}

#[test]
fn rectangular_and_skewed_bending_patch_thin() {
    check(|v, t| (t == 3 || t == 5) && matches!(v.kind, Kind::Thin));
}

#[test]
fn rectangular_and_skewed_bending_patch_continuum() {
    check(|v, t| (t == 3 || t == 5) && matches!(v.kind, Kind::Continuum(_)));
}

/// Whether a variant's thickness strain is constant through the thickness under the SVK
/// law: the continuum energy with a field linear in ζ and no E₃₃ enhancement (the `r_zz`
/// field of the 8-node `r, r_z, r_zz` element makes it linear; ANS of the thickness strain
/// does not, it only changes the in-plane interpolation).
fn poisson_locked(v: &Expected) -> bool {
    matches!(v.kind, Kind::Continuum(o) if o.law == Svk && o.eas == EasSpace::NONE) && v.element != "shell8q"
}

/// `W / W_plate` of the exact bending field with the thickness strain held constant through
/// the thickness (ε₃₃ = 0 for the odd field): `μ (κ₁₁² + κ₂₂² + 2κ₁₂²) + ½ λ (κ₁₁ + κ₂₂)²`
/// over the plane-stress density, 1.1739 for κ = (b, b, b/2) and ν = 0.25.
fn locked_energy_ratio() -> f64 {
    let m = material();
    let (lambda, mu) = (m.lame_lambda(), m.shear_modulus());
    let (k11, k22, k12) = (B, B, 0.5 * B);
    let locked = mu * (k11 * k11 + k22 * k22 + 2.0 * k12 * k12) + 0.5 * lambda * (k11 + k22).powi(2);
    let plate = YOUNG / (2.0 * (1.0 - NU * NU))
        * (k11 * k11 + k22 * k22 + 2.0 * NU * k11 * k22 + 2.0 * (1.0 - NU) * k12 * k12);
    locked / plate
}

/// Poisson thickness locking shows in the energy, not in the displacements: every variant
/// that passes the rectangular and skewed bending patches has the plate energy of the field
/// within 1e-3 (measured 1.00003–1.00005, the geometric nonlinearity), except the SVK
/// continuum variants with a thickness strain constant through the thickness, which have
/// the locked ratio 1.1739 (measured 1.17394–1.17397): moments 17 % too stiff, in
/// equilibrium all the same.
#[test]
fn bending_energy_shows_poisson_thickness_locking() {
    let locked = locked_energy_ratio();
    assert!((locked - 1.17391).abs() < 1e-5, "{locked}");
    let mut count = [0, 0];
    for (v, res) in variants().zip(results()) {
        for t in [3, 5] {
            let (Some(true), Some(e)) = (v.pass[t], res[t]) else {
                continue;
            };
            let expect = if poisson_locked(v) { locked } else { 1.0 };
            count[poisson_locked(v) as usize] += 1;
            assert!(
                (e.energy_ratio / expect - 1.0).abs() < 1e-3,
                "{} {}: W / W_plate = {}, expected {expect}",
                v.label(),
                TESTS[t].0,
                e.energy_ratio
            );
        }
    }
    assert!(count[0] > 0 && count[1] > 0, "{count:?}");
}

/// Trapezoids with horizontal ξ-edges (non-affine, but `R_x` keeps its direction, so the
/// local frame `e₁ = R_x / |R_x|` is the same at every point), and the same transposed
/// (`x ↔ y`, so the ξ-edges are the slanted ones and `e₁` rotates over each element).
fn trapezoid_patch(transposed: bool) -> Patch {
    let rows = [
        [0.0, 0.06, 0.15, 0.24],
        [0.0, 0.09, 0.13, 0.24],
        [0.0, 0.06, 0.15, 0.24],
    ];
    let ys = [0.0, 0.05, 0.12];
    let mut quads = Vec::new();
    for j in 0..2 {
        for i in 0..3 {
            let q = [
                [rows[j][i], ys[j]],
                [rows[j][i + 1], ys[j]],
                [rows[j + 1][i + 1], ys[j + 1]],
                [rows[j + 1][i], ys[j + 1]],
            ];
            quads.push(if transposed {
                // Transposition reverses the orientation: reorder to counter-clockwise.
                [3, 2, 1, 0].map(|k: usize| [q[(k + 1) % 4][1], q[(k + 1) % 4][0]])
            } else {
                q
            });
        }
    }
    Patch {
        quads,
        axes: [[f64::NAN; 2]; 2],
    }
}

/// Regression test of the frame of the enhanced strains: the in-plane modes of the
/// 5-parameter EAS space are defined in the local frame of the element centre and must be
/// rotated into the frame of each point. On trapezoids whose ξ-edges are parallel the
/// local frame is constant over the element, on the transposed trapezoids it rotates; the
/// membrane patch passes on both (before the rotation was added the second failed, 4.4e-2),
/// as it does without EAS.
#[test]
fn yamashita5_membrane_follows_the_frame() {
    let k = NU / (1.0 - NU);
    let y5 = solid(Svk, false, false, YAMASHITA5);
    let plain = solid(Svk, false, false, EasSpace::NONE);
    let run = |o, transposed| {
        let e = run_patch::<Shell4>(
            &trapezoid_patch(transposed),
            &*continuum_maker::<Shell4>(o),
            Field::Membrane,
            k,
        );
        assert!(e.solved);
        e.max()
    };
    let (fixed, rotating) = (run(y5, false), run(y5, true));
    eprintln!("shell4 eas-yamashita5 membrane: constant frame {fixed:.1e}, rotating frame {rotating:.1e}");
    assert!(fixed < MEMBRANE_TOL, "{fixed:e}");
    assert!(rotating < MEMBRANE_TOL, "{rotating:e}");
    assert!(run(plain, false) < MEMBRANE_TOL && run(plain, true) < MEMBRANE_TOL);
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
         rejects the distorted patch); so does the fully parameterized continuum element fp48 \
         (nodal r, r_x, r_y, r_z).\n\
         * Midplane rows: the elastic midplane energy (thesis eq. 17.49) with its remedies; \
         continuum rows: the continuum-mechanics energy (Saint Venant–Kirchhoff unless marked \
         decoupled) with the default full rule (in-plane nodes per side, 4 for fp48; 2 \
         through the thickness); \"(3423-like)\" etc. mark the options equivalent to Chrono's \
         ChElementShellANCF_3423/3443/3833. The last four continuum rows are diagnostics of \
         the 3423-like row.\n\
         * h = 0.001, E = 1e6, ν = 0.25. Every nodal vector of the boundary nodes prescribed \
         with the exact field, the interior ones solved for (Newton, 2–3 iterations).\n\
         * Membrane: u = 1e-3 (x + y/2), v = 1e-3 (y + x/2); the SVK continuum with the \
         exact thickness stretch of vanishing σ₃₃, E₃₃ = −ν/(1 − ν) (E₁₁ + E₂₂) (r_z = λ₃ e_z). \
         A homogeneous deformation is an exact solution of the nonlinear problem, so the \
         Green–Lagrange quadratic terms cause no error: pass = max error < 1e-9.\n\
         * Bending: w = 1e-4 (x² + xy + y²)/2, r_z the unit normal n of the deformed surface \
         (thin: r_x, r_y, r_xy of w), and for the SVK continuum r_zz = ν/(1 − ν) (w_xx + w_yy) n \
         (the thickness strain linear through the thickness). Exact in the linear limit \
         (constant moments, no shear force); the geometric nonlinearity is ≈ 1e-5: pass = max \
         error < 1e-3.\n\n\
         Error: the maximum of the interior nodal positions (relative to the displacement \
         scale), the interior slopes (r_z; thin: r_x, r_y, 0.24 r_xy; fp48: r_x, r_y, r_z; \
         shell8q: r_z, 0.24 r_zz; relative to max |∇w|, membrane: to 1e-3) and the fields at \
         5 points per element (membrane: Green–Lagrange strain; bending: r_z for the shells, \
         w and ∇w for the thin elements), each relative to its scale. W / W_plate: the \
         elastic energy of the bending solution over the plate energy of the exact field \
         (distorted / rectangular / skewed; not part of the verdict, see below).\n\n\
         | element | distorted membrane | distorted bending | rectangular membrane | rectangular bending \
         | skewed membrane | skewed bending | bending W / W_plate |\n\
         |---|---|---|---|---|---|---|---|\n",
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
        let ratios: Vec<String> = [1, 3, 5]
            .iter()
            .map(|&t| match res[t] {
                Some(e) if e.solved && e.energy_ratio < 10.0 => format!("{:.4}", e.energy_ratio),
                Some(e) if e.solved => format!("{:.0}", e.energy_ratio),
                Some(_) => "?".to_string(),
                None => "—".to_string(),
            })
            .collect();
        md.push_str(&format!(" {} |\n", ratios.join(" / ")));
    }
    md.push_str(
        "\n## What the numbers say\n\n\
         * **Membrane**: every variant passes on every patch, at round-off (≤ 3e-11), the EAS \
         variants included (the enhanced strains are rotated from the frame of the element \
         centre into the frame of each point; without it the 5-parameter space failed the \
         distorted patch, 2.3e-2 — regression test `yamashita5_membrane_follows_the_frame`).\n\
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
         estimated geometric nonlinearity, far below the threshold.\n\
         * **Continuum, shear and distortion**: the continuum rows follow their midplane \
         counterparts: the full-rule 4-node element shear-locks (the same errors as shell4 \
         unmodified, with or without the thickness EAS), the 8-node serendipity element \
         (also with r_zz, 3833-like, and with the decoupled law) fails only the distorted \
         bending patch, the 9-node element and the MITC8 shear pass everywhere. The \
         Dvorkin–Bathe shear of the 4-node continuum element passes the distorted bending \
         patch too (5.4e-6 without EAS).\n\
         * **Continuum, Poisson thickness locking**: it does *not* fail the displacement \
         patch test. With a through-thickness field linear in ζ the thickness strain is \
         constant through the thickness, the SVK stress σ₃₃ = λ (ε₁₁ + ε₂₂) of the bending \
         field is odd in ζ and does no work on any admissible variation, so the \
         constant-curvature field remains an exact discrete equilibrium — with moments that \
         are too stiff. The energy shows it: W / W_plate = 1.1739 = (2.5 μ + 2 λ) / (E (2.5 + \
         1.5 ν) / (2 (1 − ν²))) for this curvature (the locked ε₃₃ = 0 plate), measured 1.1739 for \
         every SVK variant without an E₃₃ enhancement or r_zz (shell8, shell9, fp48 / \
         3443-like, shell4 + ANS; the thickness ANS does not help). The cures all give \
         1.0000: the decoupled law, the thickness-linear EAS, the \
         5- and 9-parameter spaces, the r_zz field (3833-like). Asserted by \
         `bending_energy_shows_poisson_thickness_locking`.\n\
         * **Continuum, EAS on distorted elements**: the thickness modes (odd in ζ) are scaled \
         by the midsurface det J₀(ξ, η, 0) / det J₀(ξ), which is 1 on a flat element, so \
         E₃₃ = c ζ is represented on every patch and the 1-, 5- and 9-parameter spaces all pass. \
         With the Simo–Rifai centre factor det J₀(0) / det J₀(ξ) of Yamashita et al. (and \
         Chrono's 3423) they could not hold it where det J₀ varies: the residual σ₃₃ coupled \
         through λ into non-constant moments and distorted bending failed (shell4 + ANS shear \
         + thickness-linear 3.6e-3, the 3423-like row 3.6e-3, shell8 + MITC8 + \
         thickness-linear 2.2e-3; energy 1.011). The patch condition eq. 18.60 holds with \
         either factor.\n",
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
    } else {
        // Every number of the published table is reproduced (to its last printed digit).
        ancf_tests::assert_table_matches_published(&md, "patch-tests.md", &[]);
    }
}
