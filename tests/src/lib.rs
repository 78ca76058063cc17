//! Shared fixtures of the integration tests: reference geometries of the kinds the
//! property tests draw from (rectangular, skew, distorted, in-plane curved, cylindrical),
//! rigid motions, and comparison helpers.

pub mod properties;
pub mod scenes;

use ancf_core::geometry::nodal_coordinates;
use ancf_core::geometry::{BilinearQuad, Geometry};
use ancf_core::interpolation::Interpolation;
use ancf_core::nalgebra::{Rotation3, Vector3};
use ancf_core::scalar::Scalar;
use proptest::prelude::*;

/// An annular sector `r ∈ [r_in, r_in + width]`, `θ ∈ [θ₀, θ₀ + span]`: a flat element with
/// in-plane curved edges (thesis Section 11).
#[derive(Clone, Copy, Debug)]
pub struct AnnularSector {
    pub r_in: f64,
    pub width: f64,
    pub theta0: f64,
    pub span: f64,
}

impl Geometry for AnnularSector {
    fn point<D: Scalar>(&self, xi: [D; 3]) -> Vector3<D> {
        let theta = (xi[0] + 1.0) * (0.5 * self.span) + self.theta0;
        let r = (xi[1] + 1.0) * (0.5 * self.width) + self.r_in;
        Vector3::new(r * theta.cos(), r * theta.sin(), D::zero())
    }
}

impl AnnularSector {
    /// Nominal length (mid arc) and width.
    pub fn size(&self) -> (f64, f64) {
        ((self.r_in + 0.5 * self.width) * self.span, self.width)
    }
}

/// A cylindrical panel: bent out of plane about the y axis with radius `radius`.
#[derive(Clone, Copy, Debug)]
pub struct CylindricalPanel {
    pub length: f64,
    pub width: f64,
    pub radius: f64,
}

impl Geometry for CylindricalPanel {
    fn point<D: Scalar>(&self, xi: [D; 3]) -> Vector3<D> {
        let phi = xi[0] * (0.5 * self.length / self.radius);
        Vector3::new(
            phi.sin() * self.radius,
            xi[1] * (0.5 * self.width),
            (D::one() - phi.cos()) * self.radius,
        )
    }
}

/// A cylindrical shell panel: the midsurface of [`CylindricalPanel`] with `ζ` along its
/// unit normal times `h/2`, so that the transverse slope `r_z` of the reference is the unit
/// normal (the reference of the shear deformable shells).
#[derive(Clone, Copy, Debug)]
pub struct CylindricalShell {
    pub panel: CylindricalPanel,
    pub half_thickness: f64,
}

impl Geometry for CylindricalShell {
    fn point<D: Scalar>(&self, xi: [D; 3]) -> Vector3<D> {
        let p = &self.panel;
        let phi = xi[0] * (0.5 * p.length / p.radius);
        let mid = p.point([xi[0], xi[1], D::zero()]);
        let normal = Vector3::new(-phi.sin(), D::zero(), phi.cos());
        mid + normal * (xi[2] * self.half_thickness)
    }
}

/// The kinds of reference geometry drawn by the property tests.
#[derive(Clone, Copy, Debug)]
pub enum Reference {
    Rectangle { length: f64, width: f64 },
    Quad(BilinearQuad),
    Sector(AnnularSector),
    Cylinder(CylindricalPanel),
}

impl Reference {
    /// Nominal `(L, W)` for the slope scaling.
    pub fn size(&self) -> (f64, f64) {
        match self {
            Reference::Rectangle { length, width } => (*length, *width),
            Reference::Quad(q) => {
                let c = &q.corners;
                (
                    0.5 * ((c[1] - c[0]).norm() + (c[2] - c[3]).norm()),
                    0.5 * ((c[3] - c[0]).norm() + (c[2] - c[1]).norm()),
                )
            }
            Reference::Sector(s) => s.size(),
            Reference::Cylinder(c) => (c.length, c.width),
        }
    }

    /// Reference area (for the rigid-body energy bound).
    pub fn area(&self) -> f64 {
        let (l, w) = self.size();
        l * w
    }

    pub fn nodal_coordinates<I: ancf_core::interpolation::Interpolation>(&self, thickness: f64) -> Vec<f64> {
        let (l, w) = self.size();
        let half = [0.5 * l, 0.5 * w, 0.5 * thickness];
        use ancf_core::geometry::nodal_coordinates;
        match self {
            Reference::Rectangle { length, width } => nodal_coordinates::<I, _>(
                &BilinearQuad {
                    corners: [
                        Vector3::new(0.0, 0.0, 0.0),
                        Vector3::new(*length, 0.0, 0.0),
                        Vector3::new(*length, *width, 0.0),
                        Vector3::new(0.0, *width, 0.0),
                    ],
                    half_thickness: 0.5 * thickness,
                },
                half,
            ),
            Reference::Quad(q) => nodal_coordinates::<I, _>(q, half),
            Reference::Sector(s) => nodal_coordinates::<I, _>(s, half),
            Reference::Cylinder(c) => nodal_coordinates::<I, _>(c, half),
        }
    }
}

/// Apply a rigid motion `r ↦ R r + t` to element coordinates: positions rotate and
/// translate, slopes (derivative functionals) only rotate.
pub fn rigid_motion(q: &[f64], is_position: &[bool], rot: &Rotation3<f64>, t: &Vector3<f64>) -> Vec<f64> {
    let mut out = Vec::with_capacity(q.len());
    for (k, c) in q.chunks_exact(3).enumerate() {
        let v = rot * Vector3::new(c[0], c[1], c[2]);
        let v = if is_position[k] { v + t } else { v };
        out.extend_from_slice(v.as_slice());
    }
    out
}

/// `max |a − b| / max(max |b|, floor)`.
pub fn rel_max_diff(a: &[f64], b: &[f64], floor: f64) -> f64 {
    assert_eq!(a.len(), b.len());
    let scale = b.iter().fold(0.0f64, |m, x| m.max(x.abs())).max(floor);
    a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs())) / scale
}

/// Characteristic scale `L^{1 − order}` of a nodal vector of derivative order `order`:
/// positions scale with `L`, first slopes are dimensionless, twists scale with `1/L`.
pub fn coordinate_scale(order: u8, length: f64) -> f64 {
    length.powi(1 - order as i32)
}

/// Central finite differences of a scalar function.
pub fn fd_gradient(f: impl Fn(&[f64]) -> f64, q: &[f64], steps: &[f64]) -> Vec<f64> {
    let mut x = q.to_vec();
    (0..q.len())
        .map(|i| {
            let h = steps[i];
            x[i] = q[i] + h;
            let fp = f(&x);
            x[i] = q[i] - h;
            let fm = f(&x);
            x[i] = q[i];
            (fp - fm) / (2.0 * h)
        })
        .collect()
}

/// Central finite differences of a vector function: row-major Jacobian, column `j` the
/// derivative with respect to `q_j`.
pub fn fd_jacobian(f: impl Fn(&[f64]) -> Vec<f64>, q: &[f64], steps: &[f64]) -> Vec<f64> {
    let n = q.len();
    let mut x = q.to_vec();
    let mut jac = vec![0.0; n * n];
    for j in 0..n {
        let h = steps[j];
        x[j] = q[j] + h;
        let fp = f(&x);
        x[j] = q[j] - h;
        let fm = f(&x);
        x[j] = q[j];
        for i in 0..n {
            jac[i * n + j] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
    jac
}

/// A reference shell geometry of the shell property tests; `r_z` of the reference is the
/// unit normal of the geometry.
#[derive(Clone, Copy, Debug)]
pub enum ShellReference {
    /// Corners of a flat (rectangular, skew or distorted) quadrilateral.
    Quad([Vector3<f64>; 4]),
    Cylinder(CylindricalPanel),
}

impl ShellReference {
    pub fn size(&self) -> (f64, f64) {
        match self {
            ShellReference::Quad(c) => (
                0.5 * ((c[1] - c[0]).norm() + (c[2] - c[3]).norm()),
                0.5 * ((c[3] - c[0]).norm() + (c[2] - c[1]).norm()),
            ),
            ShellReference::Cylinder(c) => (c.length, c.width),
        }
    }

    pub fn area(&self) -> f64 {
        let (l, w) = self.size();
        l * w
    }

    pub fn nodal_coordinates<I: Interpolation>(&self, thickness: f64) -> Vec<f64> {
        let (l, w) = self.size();
        let half = [0.5 * l, 0.5 * w, 0.5 * thickness];
        match *self {
            ShellReference::Quad(corners) => nodal_coordinates::<I, _>(
                &BilinearQuad {
                    corners,
                    half_thickness: 0.5 * thickness,
                },
                half,
            ),
            ShellReference::Cylinder(panel) => nodal_coordinates::<I, _>(
                &CylindricalShell {
                    panel,
                    half_thickness: 0.5 * thickness,
                },
                half,
            ),
        }
    }
}

/// Random shell references: rectangular, skew, distorted, cylindrical.
pub fn shell_reference() -> impl Strategy<Value = ShellReference> {
    let rect = (0.2f64..2.0, 0.2f64..2.0).prop_map(|(l, w)| {
        ShellReference::Quad([
            Vector3::zeros(),
            Vector3::new(l, 0.0, 0.0),
            Vector3::new(l, w, 0.0),
            Vector3::new(0.0, w, 0.0),
        ])
    });
    let skew = (0.3f64..2.0, 0.3f64..2.0, 50f64..130.0).prop_map(|(l, w, angle)| {
        let a = angle.to_radians();
        let e2 = Vector3::new(a.cos(), a.sin(), 0.0) * w;
        ShellReference::Quad([
            Vector3::zeros(),
            Vector3::new(l, 0.0, 0.0),
            Vector3::new(l, 0.0, 0.0) + e2,
            e2,
        ])
    });
    let distorted =
        (0.3f64..2.0, 0.3f64..2.0, prop::array::uniform8(-0.15f64..0.15)).prop_map(|(l, w, d)| {
            let base = [[0.0, 0.0], [l, 0.0], [l, w], [0.0, w]];
            ShellReference::Quad(std::array::from_fn(|k| {
                Vector3::new(base[k][0] + d[2 * k] * l, base[k][1] + d[2 * k + 1] * w, 0.0)
            }))
        });
    let cylinder = (0.3f64..1.5, 0.3f64..1.5, 1.5f64..5.0).prop_map(|(length, width, r)| {
        ShellReference::Cylinder(CylindricalPanel {
            length,
            width,
            radius: r * length,
        })
    });
    prop_oneof![rect, skew, distorted, cylinder]
}

/// The numbers of a Markdown table, cell by cell: words (`pass`, `**fail**`, labels) and
/// numbers with their printed text.
fn table_cells(md: &str) -> Vec<Vec<String>> {
    md.lines()
        .filter(|l| l.starts_with('|') && !l.starts_with("|---") && !l.starts_with("| ---"))
        .map(|l| {
            l.trim_matches('|')
                .split('|')
                .map(|c| c.trim().to_string())
                .collect()
        })
        .collect()
}

/// One unit in the last printed digit of a number's text (`7.1691e-2` → 1e-6,
/// `1.0000` → 1e-4, `2820` → 1).
fn last_digit_unit(text: &str) -> f64 {
    let t = text.trim_start_matches(['+', '-']);
    let (mantissa, exp) = match t.split_once(['e', 'E']) {
        Some((m, e)) => (m, e.parse::<i32>().unwrap_or(0)),
        None => (t, 0),
    };
    let decimals = mantissa.split_once('.').map_or(0, |(_, d)| d.len()) as i32;
    10f64.powi(exp - decimals)
}

/// Assert that a table generated by a test (`generated`, Markdown) reproduces the published
/// document `doc` (a path under `docs/benchmarks/`) number by number: the same rows and
/// words, every number within one unit of its last printed digit. Numbers printed below
/// `1e-9` are round-off (the membrane patch errors 1e-12, the thickness-ANS strains 1e-16)
/// and vary with the platform: they must stay below `1e-9`. `floors` gives, per column
/// index, an absolute tolerance below which a column is not resolved (e.g. a relative
/// error computed from a displacement printed to 7 digits is defined to about 1e-6 only).
pub fn assert_table_matches_published(generated: &str, doc: &str, floors: &[(usize, f64)]) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../docs/benchmarks")
        .join(doc);
    let published = std::fs::read_to_string(&path).expect("published document");
    let (g, p) = (table_cells(generated), table_cells(&published));
    assert_eq!(
        g.len(),
        p.len(),
        "{doc}: {} table rows generated, {} published",
        g.len(),
        p.len()
    );
    let mut problems = Vec::new();
    let mut numbers = 0;
    for (gr, pr) in g.iter().zip(&p) {
        assert_eq!(gr.len(), pr.len(), "{doc}: row {gr:?} against {pr:?}");
        for (column, (gc, pc)) in gr.iter().zip(pr).enumerate() {
            let floor = floors.iter().find(|(c, _)| *c == column).map_or(0.0, |(_, f)| *f);
            let (gt, pt): (Vec<&str>, Vec<&str>) = (
                gc.split([' ', '/']).filter(|s| !s.is_empty()).collect(),
                pc.split([' ', '/']).filter(|s| !s.is_empty()).collect(),
            );
            if gt.len() != pt.len() {
                problems.push(format!("{doc}: row {:?}: {gc:?}, published {pc:?}", pr[0]));
                continue;
            }
            for (a, b) in gt.iter().zip(&pt) {
                match (a.parse::<f64>(), b.parse::<f64>()) {
                    (Ok(x), Ok(y)) => {
                        numbers += 1;
                        let ok = if y.abs() < 1e-9 {
                            x.abs() < 1e-9
                        } else {
                            (x - y).abs() <= (last_digit_unit(b) * (1.0 + 1e-9)).max(floor)
                        };
                        if !ok {
                            problems.push(format!("{doc}: row {:?}: {a}, published {b}", pr[0]));
                        }
                    }
                    _ if a == b => {}
                    _ => problems.push(format!("{doc}: row {:?}: {a:?}, published {b:?}", pr[0])),
                }
            }
        }
    }
    assert!(numbers > 0, "{doc}: no numbers compared");
    assert!(
        problems.is_empty(),
        "{} difference(s) from the published {doc}:\n{}",
        problems.len(),
        problems.join("\n")
    );
}
