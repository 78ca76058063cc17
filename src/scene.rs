//! Scene files: a TOML description of geometry, mesh, element variant, material, supports,
//! loads, analysis and outputs.
//!
//! Unknown or missing fields are errors naming the field and the line; physically invalid
//! values (`h ≤ 0`, `ν ≥ 0.5`, zero-area elements) are rejected with the reason. See
//! `scenes/` for examples and the README for the reference of every field.

use crate::variant::{ElementOptions, EnergyKind, Variant};
use ancf_core::element::{Edge, ElementLoad};
use ancf_core::geometry::BilinearQuad;
use ancf_core::interpolation::Functional;
use ancf_core::material::Elastic;
use ancf_core::mesh::QuadMesh;
use ancf_core::model::{Model, ModelBuilder};
use ancf_core::nalgebra::Vector3;
use ancf_core::quadrature::RuleKind;
use ancf_elements::continuum::{ContinuumLaw, EasSpace};
use ancf_elements::kirchhoff::CurvatureMeasure;
use ancf_elements::shell::Remedy;
use ancf_solvers::NewtonOptions;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// A scene error: the file, the line (when known) and what is wrong.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneError {
    pub file: String,
    pub line: Option<usize>,
    pub message: String,
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.line {
            Some(l) => write!(f, "{}:{}: {}", self.file, l, self.message),
            None => write!(f, "{}: {}", self.file, self.message),
        }
    }
}

impl std::error::Error for SceneError {}

/// The plate geometry: `kind = "rectangle"` (the rectangle `[0, lx] × [0, ly]`) or
/// `kind = "four-area"`, the layout of thesis Section 10: the split point moves along the
/// diagonal from `(0, 0)` toward the corner `(lx, ly)`, and `aspect_ratio` is the aspect
/// ratio of the elements of the north-west area `A` (`lx/ly` for the uniform layout).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct GeometrySpec {
    pub kind: Spanned<String>,
    pub lx: Spanned<f64>,
    pub ly: Spanned<f64>,
    pub thickness: Spanned<f64>,
    #[serde(default)]
    pub aspect_ratio: Option<Spanned<f64>>,
}

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MeshSpec {
    pub nx: Spanned<usize>,
    pub ny: Spanned<usize>,
}

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ElementSpec {
    pub variant: Spanned<String>,
    /// Quadrature of the membrane energy (thin elements), e.g. `{ gauss = 3 }`.
    #[serde(default)]
    pub membrane_rule: Option<RuleKind>,
    /// Quadrature of the bending energy (thin elements).
    #[serde(default)]
    pub bending_rule: Option<RuleKind>,
    /// Curvature measure of the thin elements: `thesis` (eq. 6.21) or `unit-normal`.
    #[serde(default)]
    pub curvature: Option<CurvatureMeasure>,
    /// Locking remedy of the shear deformable shells (thesis Table 3): `unmodified`,
    /// `ri-membrane`, `ri-membrane-shear` or `ans-shear`.
    #[serde(default)]
    pub remedy: Option<Remedy>,
    /// Assumed natural thickness strain of the shear deformable shells (thesis Section
    /// 19.3): `thickness_ans = true` samples `r_z·r_z` at the nodes.
    #[serde(default)]
    pub thickness_ans: Option<bool>,
    /// Energy of the shells: `midplane` (thesis eq. 17.49, the default) or `continuum`
    /// (Green–Lagrange strain of the 3-D field, through-thickness quadrature).
    #[serde(default)]
    pub energy: Option<EnergyKind>,
    /// Material law of the continuum energy: `svk` (default) or `decoupled`.
    #[serde(default)]
    pub law: Option<ContinuumLaw>,
    /// Assumed natural transverse shear strains of the continuum energy (Dvorkin–Bathe for
    /// 4-node, MITC8 for 8-node elements).
    #[serde(default)]
    pub ans_shear: Option<bool>,
    /// Enhanced assumed strains of the continuum energy: `none`, `thickness-linear`,
    /// `yamashita5`, `solid-shell9`.
    #[serde(default)]
    pub eas: Option<EasSpace>,
    /// Gauss points per direction `[ξ, η, ζ]` of the continuum energy.
    #[serde(default)]
    pub rule: Option<[usize; 3]>,
}

impl ElementSpec {
    pub fn options(&self) -> ElementOptions {
        ElementOptions {
            membrane_rule: self.membrane_rule,
            bending_rule: self.bending_rule,
            curvature: self.curvature,
            remedy: self.remedy,
            thickness_ans: self.thickness_ans,
            energy: self.energy,
            law: self.law,
            ans_shear: self.ans_shear,
            eas: self.eas,
            rule: self.rule,
        }
    }
}

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MaterialSpec {
    pub young: Spanned<f64>,
    pub poisson: Spanned<f64>,
    #[serde(default)]
    pub density: Option<Spanned<f64>>,
}

/// A support: coordinate kinds fixed on a node set or point.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SupportSpec {
    /// A node set (`west`, `east`, `south`, `north`, `all`) or point (`center`, `sw`, ...).
    pub at: Spanned<String>,
    /// Coordinate kinds: `r`, `r_x`, `r_y`, `r_xy`, `r_z`, ... or `all`.
    pub kinds: Spanned<Vec<String>>,
    /// Components `x`, `y`, `z` (default all three).
    #[serde(default)]
    pub components: Option<Spanned<Vec<String>>>,
}

/// A load, scaled by the load factor: `kind = "point"` (`force` at the point `at`),
/// `"line"` (`force_per_length` along the edge `at`), `"surface"` (`force_per_area` on every
/// element) or `"gravity"` (`acceleration`, needs `material.density`).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LoadSpec {
    pub kind: Spanned<String>,
    #[serde(default)]
    pub at: Option<Spanned<String>>,
    #[serde(default)]
    pub force: Option<[f64; 3]>,
    #[serde(default)]
    pub force_per_length: Option<[f64; 3]>,
    #[serde(default)]
    pub force_per_area: Option<[f64; 3]>,
    #[serde(default)]
    pub acceleration: Option<[f64; 3]>,
}

/// The analysis: static nonlinear equilibrium by Newton's method with exact tangents.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct AnalysisSpec {
    #[serde(default = "default_kind")]
    pub kind: Spanned<String>,
    /// Newton settings (see `ancf_solvers::NewtonOptions`); defaults apply to omitted fields.
    #[serde(default)]
    pub newton: NewtonOptions,
}

fn default_kind() -> Spanned<String> {
    Spanned::new(0..0, "static".to_string())
}

impl Default for AnalysisSpec {
    fn default() -> Self {
        Self {
            kind: default_kind(),
            newton: NewtonOptions::default(),
        }
    }
}

/// What to write.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// Named points whose displacements are reported.
    #[serde(default = "default_points")]
    pub points: Vec<Spanned<String>>,
    /// Write a `.vtu` of the deformed shape.
    #[serde(default = "yes")]
    pub vtu: bool,
    /// Subdivisions per element edge in the `.vtu` (cubic elements look curved).
    #[serde(default = "default_resample")]
    pub resample: usize,
}

fn default_points() -> Vec<Spanned<String>> {
    vec![Spanned::new(0..0, "center".to_string())]
}
fn yes() -> bool {
    true
}
fn default_resample() -> usize {
    6
}

impl Default for OutputSpec {
    fn default() -> Self {
        Self {
            points: default_points(),
            vtu: true,
            resample: default_resample(),
        }
    }
}

/// A scene file.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    #[serde(default)]
    pub title: Option<String>,
    pub geometry: GeometrySpec,
    pub mesh: MeshSpec,
    pub element: ElementSpec,
    pub material: MaterialSpec,
    #[serde(default, rename = "support")]
    pub supports: Vec<SupportSpec>,
    #[serde(default, rename = "load")]
    pub loads: Vec<LoadSpec>,
    #[serde(default)]
    pub analysis: AnalysisSpec,
    #[serde(default)]
    pub output: OutputSpec,
}

/// A scene with its source, for error messages.
#[derive(Clone, Debug)]
pub struct SceneFile {
    pub path: PathBuf,
    pub source: String,
    pub scene: Scene,
}

impl SceneFile {
    /// Read and parse a scene file (syntax and schema only; see [`SceneFile::build`]).
    pub fn read(path: &Path) -> Result<Self, SceneError> {
        let source = std::fs::read_to_string(path).map_err(|e| SceneError {
            file: path.display().to_string(),
            line: None,
            message: format!("cannot read the scene file: {e}"),
        })?;
        Self::parse(path, source)
    }

    /// Parse scene text.
    pub fn parse(path: &Path, source: String) -> Result<Self, SceneError> {
        let scene: Scene = toml::from_str(&source).map_err(|e| {
            let line = e.span().map(|s| line_of(&source, s.start));
            SceneError {
                file: path.display().to_string(),
                line,
                message: e.message().trim().to_string(),
            }
        })?;
        Ok(Self {
            path: path.to_path_buf(),
            source,
            scene,
        })
    }

    fn err<T>(&self, span: std::ops::Range<usize>, message: impl Into<String>) -> Result<T, SceneError> {
        Err(SceneError {
            file: self.path.display().to_string(),
            line: if span.is_empty() && span.start == 0 {
                None
            } else {
                Some(line_of(&self.source, span.start))
            },
            message: message.into(),
        })
    }

    fn positive(&self, v: &Spanned<f64>, field: &str) -> Result<f64, SceneError> {
        let x = *v.get_ref();
        if !(x.is_finite() && x > 0.0) {
            return self.err(v.span(), format!("{field} = {x}: must be positive and finite"));
        }
        Ok(x)
    }

    /// The validated material.
    pub fn material(&self) -> Result<Elastic, SceneError> {
        let m = &self.scene.material;
        let young = self.positive(&m.young, "material.young")?;
        let nu = *m.poisson.get_ref();
        if !(nu.is_finite() && nu > -1.0 && nu < 0.5) {
            return self.err(
                m.poisson.span(),
                format!(
                    "material.poisson = {nu}: Poisson's ratio must satisfy -1 < poisson < 0.5 \
                     (0.5 is incompressible; the plane-stress and 3-D constitutive matrices are singular)"
                ),
            );
        }
        let density = match &m.density {
            Some(d) => {
                let x = *d.get_ref();
                if !(x.is_finite() && x >= 0.0) {
                    return self.err(d.span(), format!("material.density = {x}: must be non-negative"));
                }
                x
            }
            None => 0.0,
        };
        Ok(Elastic {
            young,
            poisson: nu,
            density,
        })
    }

    /// The mesh and thickness.
    pub fn mesh(&self) -> Result<(QuadMesh, f64), SceneError> {
        let nx = *self.scene.mesh.nx.get_ref();
        let ny = *self.scene.mesh.ny.get_ref();
        for (n, s, f) in [
            (nx, &self.scene.mesh.nx, "mesh.nx"),
            (ny, &self.scene.mesh.ny, "mesh.ny"),
        ] {
            if n == 0 || n > 4096 {
                return self.err(s.span(), format!("{f} = {n}: must be between 1 and 4096"));
            }
        }
        let g = &self.scene.geometry;
        let lx = self.positive(&g.lx, "geometry.lx")?;
        let ly = self.positive(&g.ly, "geometry.ly")?;
        let h = self.positive(&g.thickness, "geometry.thickness")?;
        let mesh = match (g.kind.get_ref().as_str(), &g.aspect_ratio) {
            ("rectangle", None) => QuadMesh::rectangle(lx, ly, nx, ny),
            ("rectangle", Some(a)) => {
                return self.err(
                    a.span(),
                    "geometry.aspect_ratio applies to kind = \"four-area\" only",
                )
            }
            ("four-area", None) => {
                return self.err(g.kind.span(), "geometry.kind = \"four-area\" needs aspect_ratio")
            }
            ("four-area", Some(aspect_ratio)) => {
                let ar = self.positive(aspect_ratio, "geometry.aspect_ratio")?;
                let base = lx / ly;
                if ar < base {
                    return self.err(
                        aspect_ratio.span(),
                        format!("geometry.aspect_ratio = {ar}: must be at least lx/ly = {base} (the uniform layout)"),
                    );
                }
                // Split point p = (1 + t)(lx/2, ly/2): area A = [0, px] × [py, ly] has aspect
                // ratio (lx/ly)(1 + t)/(1 − t).
                let t = (ar - base) / (ar + base);
                let split = [0.5 * lx * (1.0 + t), 0.5 * ly * (1.0 + t)];
                QuadMesh::four_area(lx, ly, nx, ny, split)
                    .or_else(|m| self.err(self.scene.mesh.nx.span(), m))?
            }
            (other, _) => {
                return self.err(
                    g.kind.span(),
                    format!("geometry.kind = \"{other}\": must be \"rectangle\" or \"four-area\""),
                )
            }
        };
        for e in 0..mesh.quads.len() {
            let a = mesh.element_area(e);
            if a.is_nan() || a <= 1e-14 * h * h {
                return self.err(
                    self.scene.mesh.nx.span(),
                    format!("element {e} has zero or negative area ({a:e})"),
                );
            }
        }
        Ok((mesh, h))
    }

    /// The mesh for a variant: quadratic elements (8 or 9 nodes) get the midside (and
    /// centre) nodes of [`QuadMesh::rectangle_quadratic`].
    pub fn mesh_for(&self, variant: Variant) -> Result<(QuadMesh, f64), SceneError> {
        let (mesh, h) = self.mesh()?;
        let n = variant.nodes_per_element();
        if n == 4 {
            return Ok((mesh, h));
        }
        let g = &self.scene.geometry;
        if g.kind.get_ref() != "rectangle" {
            return self.err(
                g.kind.span(),
                format!(
                    "geometry.kind = \"{}\": the {n}-node variant {} needs kind = \"rectangle\"",
                    g.kind.get_ref(),
                    variant.name()
                ),
            );
        }
        let mesh = QuadMesh::rectangle_quadratic(
            *g.lx.get_ref(),
            *g.ly.get_ref(),
            *self.scene.mesh.nx.get_ref(),
            *self.scene.mesh.ny.get_ref(),
            n == 9,
        );
        Ok((mesh, h))
    }

    /// The element variant.
    pub fn variant(&self) -> Result<Variant, SceneError> {
        let v = &self.scene.element.variant;
        Variant::parse(v.get_ref()).or_else(|m| self.err(v.span(), format!("element.variant: {m}")))
    }

    /// Build the model (validating everything).
    pub fn build(&self) -> Result<BuiltScene, SceneError> {
        let material = self.material()?;
        let variant = self.variant()?;
        let (mesh, h) = self.mesh_for(variant)?;
        let options = &self.scene.element.options();
        variant
            .check_options(options)
            .or_else(|m| self.err(self.scene.element.variant.span(), format!("element: {m}")))?;
        if self.scene.analysis.kind.get_ref() != "static" {
            return self.err(
                self.scene.analysis.kind.span(),
                format!(
                    "analysis.kind = \"{}\": only \"static\" is available",
                    self.scene.analysis.kind.get_ref()
                ),
            );
        }
        self.scene
            .analysis
            .newton
            .validate()
            .or_else(|m| self.err(self.scene.analysis.kind.span(), format!("analysis.newton: {m}")))?;
        if !mesh.is_rectilinear(1e-12) && variant.has_in_plane_slopes() {
            return self.err(
                self.scene.mesh.nx.span(),
                "the thin elements share in-plane slopes between neighbours, which needs rectangular, \
                 axis-aligned elements",
            );
        }
        let mut b = ModelBuilder::new();
        for p in &mesh.nodes {
            b.add_node([p[0], p[1], 0.0]);
        }
        for (e, quad) in mesh.quads.iter().enumerate() {
            let (l, w) = mesh.element_size(e);
            let geometry = BilinearQuad {
                corners: quad.map(|n| Vector3::new(mesh.nodes[n][0], mesh.nodes[n][1], 0.0)),
                half_thickness: 0.5 * h,
            };
            let element = variant
                .build(material, h, l, w, &geometry, options)
                .or_else(|m| self.err(self.scene.element.variant.span(), format!("element {e}: {m}")))?;
            b.add_element(element, mesh.nodes_of(e));
        }
        // Supports.
        for (i, s) in self.scene.supports.iter().enumerate() {
            let nodes = self.node_set(&mesh, &s.at, &format!("support[{i}].at"))?;
            let kinds = self.kinds(&s.kinds, variant, &format!("support[{i}].kinds"))?;
            let comps = match &s.components {
                None => [true; 3],
                Some(c) => self.components(c, &format!("support[{i}].components"))?,
            };
            for &n in &nodes {
                for f in &kinds {
                    b.fix(n, *f, comps);
                }
            }
        }
        // Loads.
        let mut any_gravity = false;
        for (i, l) in self.scene.loads.iter().enumerate() {
            let field = |f: &str| format!("load[{i}].{f}");
            let vector = |v: &Option<[f64; 3]>, name: &str| -> Result<Vector3<f64>, SceneError> {
                match v {
                    Some(x) if x.iter().all(|c| c.is_finite()) => Ok(Vector3::from(*x)),
                    Some(_) => self.err(l.kind.span(), format!("{} is not finite", field(name))),
                    None => self.err(
                        l.kind.span(),
                        format!("load[{i}] of kind \"{}\" needs {name}", l.kind.get_ref()),
                    ),
                }
            };
            let kind = l.kind.get_ref().as_str();
            let allowed: &[&str] = match kind {
                "point" => &["at", "force"],
                "line" => &["at", "force_per_length"],
                "surface" => &["force_per_area"],
                "gravity" => &["acceleration"],
                other => {
                    return self.err(
                        l.kind.span(),
                        format!(
                            "{} = \"{other}\": must be point, line, surface or gravity",
                            field("kind")
                        ),
                    )
                }
            };
            let present = [
                ("at", l.at.is_some()),
                ("force", l.force.is_some()),
                ("force_per_length", l.force_per_length.is_some()),
                ("force_per_area", l.force_per_area.is_some()),
                ("acceleration", l.acceleration.is_some()),
            ];
            if let Some((name, _)) = present.iter().find(|(n, p)| *p && !allowed.contains(n)) {
                return self.err(
                    l.kind.span(),
                    format!("{} does not apply to a load of kind \"{kind}\"", field(name)),
                );
            }
            let at = || match &l.at {
                Some(a) => Ok(a),
                None => self.err(l.kind.span(), format!("load[{i}] of kind \"{kind}\" needs at")),
            };
            match kind {
                "point" => {
                    let a = at()?;
                    let node = self.point(&mesh, a, &field("at"))?;
                    let f = vector(&l.force, "force")?;
                    let position = Functional::new(0, 0, 0);
                    if f.norm() > 0.0 && (0..3).all(|c| f[c] == 0.0 || b.is_fixed(node, position, c)) {
                        return self.err(
                            a.span(),
                            format!(
                                "{} = \"{}\": the force acts only on coordinates fixed by the supports, so it \
                                 would do no work and only appear as a reaction",
                                field("at"),
                                a.get_ref()
                            ),
                        );
                    }
                    b.add_nodal_force(node, f);
                }
                "line" => {
                    let a = at()?;
                    let nodes = self.node_set(&mesh, a, &field("at"))?;
                    let edges = edges_on(&mesh, &nodes);
                    if edges.is_empty() {
                        return self.err(
                            a.span(),
                            format!(
                                "{} = \"{}\": no element edge lies on it",
                                field("at"),
                                a.get_ref()
                            ),
                        );
                    }
                    let f = vector(&l.force_per_length, "force_per_length")?;
                    for (e, edge) in edges {
                        b.add_element_load(
                            e,
                            ElementLoad::Edge {
                                edge,
                                force_per_length: f,
                            },
                        );
                    }
                }
                "surface" => {
                    let f = vector(&l.force_per_area, "force_per_area")?;
                    for e in 0..mesh.quads.len() {
                        b.add_element_load(e, ElementLoad::Surface { force_per_area: f });
                    }
                }
                _ => {
                    any_gravity = true;
                    let g = vector(&l.acceleration, "acceleration")?;
                    for e in 0..mesh.quads.len() {
                        b.add_element_load(
                            e,
                            ElementLoad::Gravity {
                                acceleration: g,
                                density: material.density,
                            },
                        );
                    }
                }
            }
        }
        if any_gravity && material.density == 0.0 {
            return self.err(0..0, "a gravity load needs material.density > 0");
        }
        for p in &self.scene.output.points {
            self.point(&mesh, p, "output.points")?;
        }
        let model = b.build().or_else(|m| self.err(0..0, m))?;
        Ok(BuiltScene {
            model,
            mesh,
            thickness: h,
            variant,
        })
    }

    fn known_names(mesh: &QuadMesh) -> String {
        let mut v: Vec<&str> = mesh.node_sets.keys().map(|s| s.as_str()).collect();
        v.extend(mesh.points.keys().map(|s| s.as_str()));
        v.join(", ")
    }

    fn node_set(&self, mesh: &QuadMesh, at: &Spanned<String>, field: &str) -> Result<Vec<usize>, SceneError> {
        let name = at.get_ref();
        if let Some(s) = mesh.node_sets.get(name) {
            return Ok(s.clone());
        }
        if let Some(p) = mesh.points.get(name) {
            return Ok(vec![*p]);
        }
        self.err(
            at.span(),
            format!(
                "{field} = \"{name}\": no node set or point of that name (available: {})",
                Self::known_names(mesh)
            ),
        )
    }

    fn point(&self, mesh: &QuadMesh, at: &Spanned<String>, field: &str) -> Result<usize, SceneError> {
        let name = at.get_ref();
        match mesh.points.get(name) {
            Some(p) => Ok(*p),
            None => self.err(
                at.span(),
                format!(
                    "{field} = \"{name}\": no point of that name (points: {})",
                    mesh.points.keys().cloned().collect::<Vec<_>>().join(", ")
                ),
            ),
        }
    }

    fn kinds(
        &self,
        kinds: &Spanned<Vec<String>>,
        variant: Variant,
        field: &str,
    ) -> Result<Vec<Functional>, SceneError> {
        let available = variant.functionals();
        let mut out = Vec::new();
        for k in kinds.get_ref() {
            if k == "all" {
                out.extend_from_slice(&available);
                continue;
            }
            match available.iter().find(|f| f.name() == *k) {
                Some(f) => out.push(*f),
                None => {
                    return self.err(
                        kinds.span(),
                        format!(
                            "{field}: \"{k}\" is not a coordinate of {} (its nodes carry {})",
                            variant.name(),
                            available.iter().map(|f| f.name()).collect::<Vec<_>>().join(", ")
                        ),
                    )
                }
            }
        }
        if out.is_empty() {
            return self.err(kinds.span(), format!("{field} is empty"));
        }
        Ok(out)
    }

    fn components(&self, c: &Spanned<Vec<String>>, field: &str) -> Result<[bool; 3], SceneError> {
        let mut m = [false; 3];
        for s in c.get_ref() {
            match s.as_str() {
                "x" => m[0] = true,
                "y" => m[1] = true,
                "z" => m[2] = true,
                other => return self.err(c.span(), format!("{field}: \"{other}\" is not one of x, y, z")),
            }
        }
        if m == [false; 3] {
            return self.err(c.span(), format!("{field} is empty"));
        }
        Ok(m)
    }
}

/// Element edges whose two corner nodes both lie in `nodes`.
fn edges_on(mesh: &QuadMesh, nodes: &[usize]) -> Vec<(usize, Edge)> {
    let set: std::collections::BTreeSet<usize> = nodes.iter().copied().collect();
    let mut out = Vec::new();
    for (e, q) in mesh.quads.iter().enumerate() {
        for (edge, (a, b)) in [
            (Edge::South, (0, 1)),
            (Edge::East, (1, 2)),
            (Edge::North, (2, 3)),
            (Edge::West, (3, 0)),
        ] {
            if set.contains(&q[a]) && set.contains(&q[b]) {
                out.push((e, edge));
            }
        }
    }
    out
}

/// 1-based line of a byte offset.
pub fn line_of(source: &str, offset: usize) -> usize {
    source[..offset.min(source.len())]
        .bytes()
        .filter(|b| *b == b'\n')
        .count()
        + 1
}

/// A built scene: the model plus what outputs need.
pub struct BuiltScene {
    pub model: Model,
    pub mesh: QuadMesh,
    pub thickness: f64,
    pub variant: Variant,
}

impl BuiltScene {
    /// Named points of the mesh.
    pub fn points(&self) -> &BTreeMap<String, usize> {
        &self.mesh.points
    }
}
