//! Reference surfaces from maps: annulus sectors, cylinder panels, sphere patches and
//! twisted strips, each a map `(u, v) ↦ S(u, v)` of a parameter box written once over dual
//! numbers, meshed in its parameters with named edge and point sets.
//!
//! An element of a structured mesh of a surface is the map of its parameter box
//! ([`SurfacePatch`]): `r₀(ξ, η, ζ) = S(u(ξ), v(η)) + ζ (h/2) n̂(u, v)`, with `u, v` affine in
//! `ξ, η` and the unit normal `n̂ = S_u × S_v / |S_u × S_v|` obtained by nested forward-mode
//! AD of `S` (so the director `r_z = ∂r₀/∂z = n̂` of a shell comes from the surface normal,
//! and every nodal slope from the map, [`crate::geometry`]).

use crate::geometry::Geometry;
use crate::mesh::QuadMesh;
use crate::scalar::Scalar;
use nalgebra::Vector3;
use num_dual::Dual;

/// A surface map `S(u, v)` over the parameter box [`Surface::parameters`].
pub trait Surface: Send + Sync {
    /// The point `S(u, v)`, generic over dual numbers so that its derivatives come by AD.
    fn point<D: Scalar>(&self, uv: [D; 2]) -> Vector3<D>;
    /// The parameter box `[[u₀, u₁], [v₀, v₁]]`.
    fn parameters(&self) -> [[f64; 2]; 2];
    /// Aliases of the generic edge names of the parameter mesh (`west` is `u = u₀`, `east`
    /// `u = u₁`, `south` `v = v₀`, `north` `v = v₁`): `(alias, generic name)`.
    fn edge_names(&self) -> &'static [(&'static str, &'static str)] {
        &[]
    }
}

/// The first derivatives `(S_u, S_v)` of a surface at `uv` by forward-mode AD over any
/// scalar (nested duals when `D` is itself a dual number).
pub fn tangents<S: Surface + ?Sized, D: Scalar>(surface: &S, uv: [D; 2]) -> [Vector3<D>; 2] {
    let du = surface.point([Dual::new(uv[0], D::one()), Dual::from_re(uv[1])]);
    let dv = surface.point([Dual::from_re(uv[0]), Dual::new(uv[1], D::one())]);
    [du.map(|c| c.eps), dv.map(|c| c.eps)]
}

/// The unit normal `n̂ = S_u × S_v / |S_u × S_v|` at `uv`.
pub fn unit_normal<S: Surface + ?Sized, D: Scalar>(surface: &S, uv: [D; 2]) -> Vector3<D> {
    let [su, sv] = tangents(surface, uv);
    let n = su.cross(&sv);
    let len = n.dot(&n).sqrt();
    n / len
}

/// A flat annulus sector in the `xy` plane: `S(ρ, θ) = ρ (cos θ, sin θ, 0)`, `u = ρ` from the
/// inner to the outer radius, `v = θ` (radians) from `angle_start` to `angle_end`; normal
/// `+z`. Edges `inner` (`ρ = a`), `outer`, `start` (`θ = θ₀`), `end` (`θ = θ₁`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AnnulusSector {
    /// Inner radius `a`.
    pub inner_radius: f64,
    /// Outer radius `b`.
    pub outer_radius: f64,
    /// First polar angle `θ₀` (rad).
    pub angle_start: f64,
    /// Last polar angle `θ₁` (rad).
    pub angle_end: f64,
}

impl Surface for AnnulusSector {
    fn point<D: Scalar>(&self, uv: [D; 2]) -> Vector3<D> {
        let [rho, theta] = uv;
        Vector3::new(rho * theta.cos(), rho * theta.sin(), D::zero())
    }
    fn parameters(&self) -> [[f64; 2]; 2] {
        [
            [self.inner_radius, self.outer_radius],
            [self.angle_start, self.angle_end],
        ]
    }
    fn edge_names(&self) -> &'static [(&'static str, &'static str)] {
        &[
            ("inner", "west"),
            ("outer", "east"),
            ("start", "south"),
            ("end", "north"),
        ]
    }
}

/// A circular cylinder panel about the `x` axis: `S(x, φ) = (x, R sin φ, R cos φ)`, `u = x`
/// from 0 to the length, `v = φ` (radians, measured from the `z` axis) from `angle_start` to
/// `angle_end`; outward normal. Edges `axial-start` (`x = 0`), `axial-end`, `arc-start`
/// (`φ = φ₀`), `arc-end`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CylinderPanel {
    /// Radius `R`.
    pub radius: f64,
    /// Length along `x`.
    pub length: f64,
    /// First angle `φ₀` (rad).
    pub angle_start: f64,
    /// Last angle `φ₁` (rad).
    pub angle_end: f64,
}

impl Surface for CylinderPanel {
    fn point<D: Scalar>(&self, uv: [D; 2]) -> Vector3<D> {
        let [x, phi] = uv;
        Vector3::new(x, phi.sin() * self.radius, phi.cos() * self.radius)
    }
    fn parameters(&self) -> [[f64; 2]; 2] {
        [[0.0, self.length], [self.angle_start, self.angle_end]]
    }
    fn edge_names(&self) -> &'static [(&'static str, &'static str)] {
        &[
            ("axial-start", "west"),
            ("axial-end", "east"),
            ("arc-start", "south"),
            ("arc-end", "north"),
        ]
    }
}

/// A sphere patch about the origin: `S(φ, θ) = R (cos θ cos φ, cos θ sin φ, sin θ)`, `u = φ`
/// the longitude, `v = θ` the latitude (radians); outward normal. Edges `lon-start`
/// (`φ = φ₀`), `lon-end`, `lat-start` (`θ = θ₀`), `lat-end`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpherePatch {
    /// Radius `R`.
    pub radius: f64,
    /// Longitudes `[φ₀, φ₁]` (rad).
    pub longitude: [f64; 2],
    /// Latitudes `[θ₀, θ₁]` (rad) (within `(−π/2, π/2)`: the poles are singular points of
    /// the map).
    pub latitude: [f64; 2],
}

impl Surface for SpherePatch {
    fn point<D: Scalar>(&self, uv: [D; 2]) -> Vector3<D> {
        let [phi, theta] = uv;
        let c = theta.cos() * self.radius;
        Vector3::new(c * phi.cos(), c * phi.sin(), theta.sin() * self.radius)
    }
    fn parameters(&self) -> [[f64; 2]; 2] {
        [self.longitude, self.latitude]
    }
    fn edge_names(&self) -> &'static [(&'static str, &'static str)] {
        &[
            ("lon-start", "west"),
            ("lon-end", "east"),
            ("lat-start", "south"),
            ("lat-end", "north"),
        ]
    }
}

/// A pretwisted strip: `S(x, y) = (x, y cos(κx), y sin(κx))` on `[0, L] × [−w/2, w/2]`, the
/// twist rate `κ` (radians per length; `κ L` the total twist). Edges `root` (`x = 0`), `tip`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TwistedStrip {
    /// Length `L`.
    pub length: f64,
    /// Width `w`.
    pub width: f64,
    /// Twist rate `κ` [rad/m].
    pub twist_rate: f64,
}

impl Surface for TwistedStrip {
    fn point<D: Scalar>(&self, uv: [D; 2]) -> Vector3<D> {
        let [x, y] = uv;
        let a = x * self.twist_rate;
        Vector3::new(x, y * a.cos(), y * a.sin())
    }
    fn parameters(&self) -> [[f64; 2]; 2] {
        [[0.0, self.length], [-0.5 * self.width, 0.5 * self.width]]
    }
    fn edge_names(&self) -> &'static [(&'static str, &'static str)] {
        &[("root", "west"), ("tip", "east")]
    }
}

/// One of the surfaces of this module, chosen at run time (scene files).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AnySurface {
    /// [`AnnulusSector`].
    Annulus(AnnulusSector),
    /// [`CylinderPanel`].
    Cylinder(CylinderPanel),
    /// [`SpherePatch`].
    Sphere(SpherePatch),
    /// [`TwistedStrip`].
    Twisted(TwistedStrip),
}

impl Surface for AnySurface {
    fn point<D: Scalar>(&self, uv: [D; 2]) -> Vector3<D> {
        match self {
            Self::Annulus(s) => s.point(uv),
            Self::Cylinder(s) => s.point(uv),
            Self::Sphere(s) => s.point(uv),
            Self::Twisted(s) => s.point(uv),
        }
    }
    fn parameters(&self) -> [[f64; 2]; 2] {
        match self {
            Self::Annulus(s) => s.parameters(),
            Self::Cylinder(s) => s.parameters(),
            Self::Sphere(s) => s.parameters(),
            Self::Twisted(s) => s.parameters(),
        }
    }
    fn edge_names(&self) -> &'static [(&'static str, &'static str)] {
        match self {
            Self::Annulus(s) => s.edge_names(),
            Self::Cylinder(s) => s.edge_names(),
            Self::Sphere(s) => s.edge_names(),
            Self::Twisted(s) => s.edge_names(),
        }
    }
}

/// The map of one element of a surface mesh: the parameter box `[u₀, u₁] × [v₀, v₁]` of the
/// element, `ξ, η` affine onto it, and `ζ` along the unit normal at `h/2` per unit.
pub struct SurfacePatch<'a, S: Surface + ?Sized> {
    /// The surface.
    pub surface: &'a S,
    /// `[u₀, u₁]` of the element.
    pub u: [f64; 2],
    /// `[v₀, v₁]` of the element.
    pub v: [f64; 2],
    /// Half thickness `h/2`.
    pub half_thickness: f64,
}

impl<S: Surface + ?Sized> Geometry for SurfacePatch<'_, S> {
    fn point<D: Scalar>(&self, xi: [D; 3]) -> Vector3<D> {
        let affine = |t: D, [a, b]: [f64; 2]| t * (0.5 * (b - a)) + 0.5 * (a + b);
        let uv = [affine(xi[0], self.u), affine(xi[1], self.v)];
        self.surface.point(uv) + unit_normal(self.surface, uv) * (xi[2] * self.half_thickness)
    }
    fn thickness(&self) -> Option<f64> {
        Some(2.0 * self.half_thickness)
    }
}

/// A structured `nu × nv` corner mesh of a surface's parameter box: node coordinates are
/// the parameters `(u, v)` (use [`Surface::point`] for the positions, [`SurfacePatch`] for
/// the element maps). Besides the generic sets of [`QuadMesh::tensor`] it has the surface's
/// edge aliases ([`Surface::edge_names`]) and, for every pair of adjacent aliased edges
/// `a`, `b`, the corner point `a-b` (e.g. `inner-start`), and `<alias>-mid`, the node of an
/// edge nearest its parametric midpoint.
pub fn parameter_mesh<S: Surface + ?Sized>(surface: &S, nu: usize, nv: usize) -> QuadMesh {
    let [[u0, u1], [v0, v1]] = surface.parameters();
    let us: Vec<f64> = (0..=nu).map(|i| u0 + (u1 - u0) * i as f64 / nu as f64).collect();
    let vs: Vec<f64> = (0..=nv).map(|j| v0 + (v1 - v0) * j as f64 / nv as f64).collect();
    let mut mesh = QuadMesh::tensor(&us, &vs);
    name_edges(&mut mesh, surface.edge_names());
    mesh
}

/// Add the edge aliases, their corner points and `-mid` points to a mesh of a parameter
/// box (also after [`QuadMesh::with_layout`], whose new edge nodes join the generic sets).
pub fn name_edges(mesh: &mut QuadMesh, aliases: &[(&str, &str)]) {
    let corner = |a: &str, b: &str| match (a, b) {
        ("west", "south") | ("south", "west") => Some("sw"),
        ("east", "south") | ("south", "east") => Some("se"),
        ("east", "north") | ("north", "east") => Some("ne"),
        ("west", "north") | ("north", "west") => Some("nw"),
        _ => None,
    };
    for (alias, generic) in aliases {
        if let Some(set) = mesh.node_sets.get(*generic).cloned() {
            // The edge's nodes in order along it (they are listed by rows, so sort by the
            // running parameter).
            let along = if matches!(*generic, "west" | "east") { 1 } else { 0 };
            let mut sorted = set.clone();
            sorted.sort_by(|&a, &b| mesh.nodes[a][along].total_cmp(&mesh.nodes[b][along]));
            let (lo, hi) = (
                mesh.nodes[sorted[0]][along],
                mesh.nodes[sorted[sorted.len() - 1]][along],
            );
            let mid = 0.5 * (lo + hi);
            if let Some(&m) = sorted.iter().min_by(|&&a, &&b| {
                (mesh.nodes[a][along] - mid)
                    .abs()
                    .total_cmp(&(mesh.nodes[b][along] - mid).abs())
            }) {
                mesh.points.insert(format!("{alias}-mid"), m);
            }
            mesh.node_sets.insert(alias.to_string(), set);
        }
        for (other, g2) in aliases {
            if let Some(c) = corner(generic, g2) {
                if let Some(&p) = mesh.points.get(c) {
                    mesh.points.insert(format!("{alias}-{other}"), p);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::ReferenceMap;

    #[test]
    fn normals_and_directors_come_from_the_map() {
        let c = CylinderPanel {
            radius: 2.0,
            length: 1.0,
            angle_start: -0.5,
            angle_end: 0.5,
        };
        let n = unit_normal(&c, [0.3, 0.2]);
        let expect = Vector3::new(0.0, 0.2f64.sin(), 0.2f64.cos());
        assert!((n - expect).norm() < 1e-14);
        let patch = SurfacePatch {
            surface: &c,
            u: [0.0, 0.5],
            v: [0.0, 0.4],
            half_thickness: 0.01,
        };
        let jet = patch.jet([-1.0, -1.0, 0.0]);
        // r_ζ = (h/2) n̂ at φ = 0, and r_η = R Δφ/2 along the circle.
        assert!((jet.first[2] - Vector3::new(0.0, 0.0, 0.01)).norm() < 1e-15);
        assert!((jet.first[1] - Vector3::new(0.0, 0.4, 0.0)).norm() < 1e-14);
    }

    #[test]
    fn annulus_mesh_names_its_edges() {
        let a = AnnulusSector {
            inner_radius: 3.5,
            outer_radius: 8.0,
            angle_start: 0.0,
            angle_end: std::f64::consts::FRAC_PI_2,
        };
        let m = parameter_mesh(&a, 2, 3);
        assert_eq!(m.node_sets["inner"], m.node_sets["west"]);
        assert_eq!(m.node_sets["inner"].len(), 4);
        assert_eq!(m.points["inner-start"], m.points["sw"]);
        assert_eq!(m.points["outer-end"], m.points["ne"]);
        let n = unit_normal(&a, [4.0, 0.3]);
        assert!((n - Vector3::new(0.0, 0.0, 1.0)).norm() < 1e-15);
    }
}
