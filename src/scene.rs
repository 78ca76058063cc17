//! Scene files: a TOML description of geometry, mesh, element variant, material, supports,
//! loads, analysis and outputs.
//!
//! Unknown or missing fields are errors naming the field and the line; physically invalid
//! values (`h ≤ 0`, `ν ≥ 0.5`, zero-area elements) are rejected with the reason. See
//! `scenes/` for examples and the README for the reference of every field.

use ancf_core::element::{Edge, ElementLoad};
use ancf_core::geometry::{BilinearQuad, TaperedQuad};
use ancf_core::interpolation::Functional;
use ancf_core::laminate::{Layer, Orthotropic, Section};
use ancf_core::material::Elastic;
use ancf_core::mesh::QuadMesh;
use ancf_core::model::{Model, ModelBuilder};
use ancf_core::nalgebra::Vector3;
use ancf_elements::registry::{ParsedOptions, ReferenceElement, Registry, RegistryError, Variant};
use ancf_solvers::NewtonOptions;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Arc;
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
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq, ancf_derive::Documented)]
#[serde(deny_unknown_fields)]
pub struct GeometrySpec {
    /// `rectangle` (the rectangle `[0, lx] × [0, ly]`) or `four-area` (the layout of thesis
    /// Section 10, Fig. 12).
    pub kind: Spanned<String>,
    /// Length along `x` [m].
    pub lx: Spanned<f64>,
    /// Width along `y` [m].
    pub ly: Spanned<f64>,
    /// Plate or shell thickness `h` [m] (at `x = 0` with `thickness_east`).
    pub thickness: Spanned<f64>,
    /// A variable thickness: the thickness at `x = lx` [m], linear in `x` from `thickness` at
    /// `x = 0` (`rectangle` only; continuum energy, whose nodal slopes `r_z` carry it).
    #[serde(default)]
    pub thickness_east: Option<Spanned<f64>>,
    /// `four-area` only: the aspect ratio of the elements of the north-west area (at least
    /// `lx/ly`, the uniform layout).
    #[serde(default)]
    pub aspect_ratio: Option<Spanned<f64>>,
}

/// The structured mesh: element counts; the nodes of each element come from the variant's
/// declared node layout.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq, ancf_derive::Documented)]
#[serde(deny_unknown_fields)]
pub struct MeshSpec {
    /// Elements along `x` (1 … 4096; even for `four-area`).
    pub nx: Spanned<usize>,
    /// Elements along `y` (1 … 4096; even for `four-area`).
    pub ny: Spanned<usize>,
}

/// The `[element]` section: `variant` (a registered variant's name) and the options of
/// that variant's family (see `ancf variants` and `docs/scenes.md`), kept with their spans
/// so that an option error names its line.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(transparent)]
pub struct ElementSpec {
    /// Every key of the section, with its span.
    pub entries: BTreeMap<String, Spanned<toml::Value>>,
}

impl ElementSpec {
    /// The family options: every key but `variant`, as JSON.
    pub fn options_json(&self) -> serde_json::Value {
        let table: serde_json::Map<String, serde_json::Value> = self
            .entries
            .iter()
            .filter(|(k, _)| k.as_str() != "variant")
            .map(|(k, v)| {
                (
                    k.clone(),
                    serde_json::to_value(v.get_ref()).unwrap_or(serde_json::Value::Null),
                )
            })
            .collect();
        serde_json::Value::Object(table)
    }
}

/// An isotropic linear elastic material (`young`, `poisson`), or a layered section of
/// orthotropic layers (`[[material.layer]]` entries, bottom to top; continuum energy only).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq, ancf_derive::Documented)]
#[serde(deny_unknown_fields)]
pub struct MaterialSpec {
    /// Young's modulus `E` [Pa] (isotropic material; not with `layer`).
    #[serde(default)]
    pub young: Option<Spanned<f64>>,
    /// Poisson's ratio `ν` (−1 < ν < 0.5; isotropic material; not with `layer`).
    #[serde(default)]
    pub poisson: Option<Spanned<f64>>,
    /// Mass density `ρ` [kg/m³] (needed by gravity loads; default 0; one value for the
    /// whole section).
    #[serde(default)]
    pub density: Option<Spanned<f64>>,
    /// The layers of a layered section, bottom (`ζ = −1`) to top, as `[[material.layer]]`
    /// tables: `thickness`, `angle` (fibre angle in degrees from the element's `x` axis about
    /// the normal, default 0) and either `young`, `poisson` (isotropic) or the nine
    /// orthotropic constants `e1, e2, e3, nu12, nu13, nu23, g12, g13, g23`; the thicknesses
    /// must add up to `geometry.thickness`.
    #[serde(default)]
    pub layer: Option<Spanned<Vec<LayerSpec>>>,
}

/// One layer of a layered section (`[[material.layer]]`).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LayerSpec {
    /// Layer thickness [m].
    pub thickness: f64,
    /// Fibre angle [degrees] of the material axis 1 from the element's `x` axis.
    #[serde(default)]
    pub angle: f64,
    /// Isotropic: Young's modulus.
    #[serde(default)]
    pub young: Option<f64>,
    /// Isotropic: Poisson's ratio.
    #[serde(default)]
    pub poisson: Option<f64>,
    /// Orthotropic: `E₁`.
    #[serde(default)]
    pub e1: Option<f64>,
    /// Orthotropic: `E₂`.
    #[serde(default)]
    pub e2: Option<f64>,
    /// Orthotropic: `E₃`.
    #[serde(default)]
    pub e3: Option<f64>,
    /// Orthotropic: `ν₁₂`.
    #[serde(default)]
    pub nu12: Option<f64>,
    /// Orthotropic: `ν₁₃`.
    #[serde(default)]
    pub nu13: Option<f64>,
    /// Orthotropic: `ν₂₃`.
    #[serde(default)]
    pub nu23: Option<f64>,
    /// Orthotropic: `G₁₂`.
    #[serde(default)]
    pub g12: Option<f64>,
    /// Orthotropic: `G₁₃`.
    #[serde(default)]
    pub g13: Option<f64>,
    /// Orthotropic: `G₂₃`.
    #[serde(default)]
    pub g23: Option<f64>,
}

impl LayerSpec {
    /// The layer's material: isotropic from `young`, `poisson`, or orthotropic from all nine
    /// constants (a mix, or a missing constant, is an error naming it).
    pub fn material(&self) -> Result<Orthotropic, String> {
        let ortho = [
            ("e1", self.e1),
            ("e2", self.e2),
            ("e3", self.e3),
            ("nu12", self.nu12),
            ("nu13", self.nu13),
            ("nu23", self.nu23),
            ("g12", self.g12),
            ("g13", self.g13),
            ("g23", self.g23),
        ];
        let m = match (self.young, self.poisson) {
            (Some(e), Some(nu)) => {
                if let Some((k, _)) = ortho.iter().find(|(_, v)| v.is_some()) {
                    return Err(format!(
                        "give either young, poisson (isotropic) or the orthotropic constants, not both ({k})"
                    ));
                }
                if !(nu > -1.0 && nu < 0.5) {
                    return Err(format!("poisson = {nu}: must satisfy -1 < poisson < 0.5"));
                }
                Orthotropic::isotropic(e, nu)
            }
            (None, None) => {
                let mut v = [0.0; 9];
                for (slot, (k, x)) in v.iter_mut().zip(ortho) {
                    *slot = x.ok_or_else(|| {
                        format!("orthotropic constant {k} missing (give e1, e2, e3, nu12, nu13, nu23, g12, g13, g23)")
                    })?;
                }
                Orthotropic {
                    young: [v[0], v[1], v[2]],
                    poisson: [v[3], v[4], v[5]],
                    shear: [v[6], v[7], v[8]],
                }
            }
            _ => return Err("an isotropic layer needs both young and poisson".into()),
        };
        m.validate()?;
        Ok(m)
    }
}

/// A support: coordinate kinds fixed on a node set or point.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq, ancf_derive::Documented)]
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
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq, ancf_derive::Documented)]
#[serde(deny_unknown_fields)]
pub struct LoadSpec {
    /// `point`, `line`, `surface` or `gravity`.
    pub kind: Spanned<String>,
    /// `point`: a named point; `line`: a node set whose element edges carry the load.
    #[serde(default)]
    pub at: Option<Spanned<String>>,
    /// `point`: the force `[Fx, Fy, Fz]` [N].
    #[serde(default)]
    pub force: Option<[f64; 3]>,
    /// `line`: force per unit length [N/m].
    #[serde(default)]
    pub force_per_length: Option<[f64; 3]>,
    /// `surface`: force per unit area of the reference midsurface [N/m²].
    #[serde(default)]
    pub force_per_area: Option<[f64; 3]>,
    /// `gravity`: the acceleration [m/s²] (with `material.density`).
    #[serde(default)]
    pub acceleration: Option<[f64; 3]>,
}

/// The analysis: static nonlinear equilibrium by Newton's method with exact tangents.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq, ancf_derive::Documented)]
#[serde(deny_unknown_fields)]
pub struct AnalysisSpec {
    /// `static` (the default): nonlinear equilibrium at the full load.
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
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq, ancf_derive::Documented)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// Named points whose displacements are reported (default `["center"]`).
    #[serde(default = "default_points")]
    pub points: Vec<Spanned<String>>,
    /// Write a `.vtu` of the deformed shape (default `true`).
    #[serde(default = "yes")]
    pub vtu: bool,
    /// Subdivisions per element edge in the `.vtu` (cubic elements look curved; 1 … 64,
    /// default 6).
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
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq, ancf_derive::Documented)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// A title for the outputs.
    #[serde(default)]
    pub title: Option<String>,
    /// `[geometry]`: the reference surface.
    pub geometry: GeometrySpec,
    /// `[mesh]`: the element counts.
    pub mesh: MeshSpec,
    /// `[element]`: `variant` and the options of its family.
    pub element: ElementSpec,
    /// `[material]`.
    pub material: MaterialSpec,
    /// `[[support]]`, any number.
    #[serde(default, rename = "support")]
    pub supports: Vec<SupportSpec>,
    /// `[[load]]`, any number, all scaled by the load factor.
    #[serde(default, rename = "load")]
    pub loads: Vec<LoadSpec>,
    /// `[analysis]`.
    #[serde(default)]
    pub analysis: AnalysisSpec,
    /// `[output]`.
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

    /// The validated layered section (`None` for an isotropic material); the layer
    /// thicknesses must add up to `thickness` (relative 1e-9).
    pub fn section(&self, thickness: f64) -> Result<Option<Section>, SceneError> {
        let Some(spec) = &self.scene.material.layer else {
            return Ok(None);
        };
        let mut layers = Vec::new();
        for (k, l) in spec.get_ref().iter().enumerate() {
            let material = l
                .material()
                .or_else(|e| self.err(spec.span(), format!("material.layer[{k}]: {e}")))?;
            layers.push(Layer {
                thickness: l.thickness,
                angle: l.angle.to_radians(),
                material,
            });
        }
        let section =
            Section::new(layers).or_else(|e| self.err(spec.span(), format!("material.layer: {e}")))?;
        let total = section.thickness();
        if (total - thickness).abs() > 1e-9 * thickness {
            return self.err(
                spec.span(),
                format!(
                    "material.layer: the layer thicknesses add up to {total}, not geometry.thickness = {thickness}"
                ),
            );
        }
        Ok(Some(section))
    }

    /// The validated material (for a layered section, an isotropic stand-in that carries
    /// the density: `E` the largest layer modulus, `ν = 0`; the elements take the section).
    pub fn material(&self) -> Result<Elastic, SceneError> {
        let m = &self.scene.material;
        if let Some(layers) = &m.layer {
            if let Some(v) = m.young.as_ref().or(m.poisson.as_ref()) {
                return self.err(
                    v.span(),
                    "material.young and material.poisson do not apply to a layered section (give them per [[material.layer]])",
                );
            }
            let young = layers
                .get_ref()
                .iter()
                .flat_map(|l| [l.young, l.e1, l.e2, l.e3])
                .flatten()
                .filter(|e| e.is_finite() && *e > 0.0)
                .fold(0.0f64, f64::max);
            return Ok(Elastic {
                young: if young > 0.0 { young } else { 1.0 },
                poisson: 0.0,
                density: self.density()?,
            });
        }
        let (Some(young), Some(poisson)) = (&m.young, &m.poisson) else {
            return self.err(
                0..0,
                "[material] needs young and poisson (an isotropic material) or [[material.layer]] entries",
            );
        };
        let young = self.positive(young, "material.young")?;
        let nu = *poisson.get_ref();
        if !(nu.is_finite() && nu > -1.0 && nu < 0.5) {
            return self.err(
                poisson.span(),
                format!(
                    "material.poisson = {nu}: Poisson's ratio must satisfy -1 < poisson < 0.5 \
                     (0.5 is incompressible; the plane-stress and 3-D constitutive matrices are singular)"
                ),
            );
        }
        Ok(Elastic {
            young,
            poisson: nu,
            density: self.density()?,
        })
    }

    fn density(&self) -> Result<f64, SceneError> {
        let m = &self.scene.material;
        Ok(match &m.density {
            Some(d) => {
                let x = *d.get_ref();
                if !(x.is_finite() && x >= 0.0) {
                    return self.err(d.span(), format!("material.density = {x}: must be non-negative"));
                }
                x
            }
            None => 0.0,
        })
    }

    /// The variable thickness `(h(lx), lx)` of `geometry.thickness_east` (`None`: uniform).
    fn taper(&self) -> Result<Option<(f64, f64)>, SceneError> {
        let g = &self.scene.geometry;
        let Some(h1) = &g.thickness_east else {
            return Ok(None);
        };
        let h1 = self.positive(h1, "geometry.thickness_east")?;
        if g.kind.get_ref() != "rectangle" {
            return self.err(
                g.kind.span(),
                "geometry.thickness_east applies to kind = \"rectangle\" only",
            );
        }
        Ok(Some((h1, *g.lx.get_ref())))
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

    /// The mesh for a variant: the corner mesh of the geometry with the node layout of the
    /// variant's declaration ([`QuadMesh::with_layout`]).
    pub fn mesh_for(&self, variant: &dyn Variant) -> Result<(QuadMesh, f64), SceneError> {
        let (mesh, h) = self.mesh()?;
        let mesh = mesh.with_layout(variant.nodes()).or_else(|m| {
            self.err(
                self.variant_span(),
                format!("element.variant = \"{}\": {m}", variant.name()),
            )
        })?;
        Ok((mesh, h))
    }

    fn variant_span(&self) -> std::ops::Range<usize> {
        self.scene
            .element
            .entries
            .get("variant")
            .map(|v| v.span())
            .unwrap_or(0..0)
    }

    /// The element variant, looked up in `registry`.
    pub fn variant(&self, registry: &Registry) -> Result<Arc<dyn Variant>, SceneError> {
        let Some(v) = self.scene.element.entries.get("variant") else {
            return self.err(
                0..0,
                format!(
                    "[element] needs variant (one of: {})",
                    registry.names().collect::<Vec<_>>().join(", ")
                ),
            );
        };
        let Some(name) = v.get_ref().as_str() else {
            return self.err(v.span(), "element.variant must be a string");
        };
        registry
            .get_shared(name)
            .or_else(|e| self.err(v.span(), format!("element.variant: {e}")))
    }

    /// The variant's options from the `[element]` section, parsed by its family.
    pub fn element_options(
        &self,
        variant: &dyn Variant,
        registry: &Registry,
    ) -> Result<ParsedOptions, SceneError> {
        variant
            .parse_options(self.scene.element.options_json(), registry)
            .or_else(|e| {
                let span = match &e {
                    RegistryError::Options { key, .. } if !key.is_empty() => {
                        let first = key.split(['.', '[']).next().unwrap_or("");
                        self.scene
                            .element
                            .entries
                            .get(first)
                            .map(|v| v.span())
                            .unwrap_or_else(|| self.variant_span())
                    }
                    _ => self.variant_span(),
                };
                self.err(span, format!("element: {e}"))
            })
    }

    /// Build the model with the standard variant registry (validating everything).
    pub fn build(&self) -> Result<BuiltScene, SceneError> {
        self.build_with(&Registry::standard())
    }

    /// Build the model with the variants of `registry` (validating everything, the cheap
    /// checks first: no element is built before every name and option is known good).
    pub fn build_with(&self, registry: &Registry) -> Result<BuiltScene, SceneError> {
        let material = self.material()?;
        let variant = self.variant(registry)?;
        let options = self.element_options(variant.as_ref(), registry)?;
        let (mesh, h) = self.mesh_for(variant.as_ref())?;
        let section = self.section(h)?;
        let taper = self.taper()?;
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
        // Supports.
        for (i, s) in self.scene.supports.iter().enumerate() {
            let nodes = self.node_set(&mesh, &s.at, &format!("support[{i}].at"))?;
            let kinds = self.kinds(&s.kinds, variant.as_ref(), &format!("support[{i}].kinds"))?;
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
        // Elements last: every name and option above is checked before any is built.
        for (e, quad) in mesh.quads.iter().enumerate() {
            mesh.check_layout(e, variant.nodes(), 1e-9)
                .or_else(|m| self.err(self.variant_span(), m))?;
            let corners = quad.map(|n| Vector3::new(mesh.nodes[n][0], mesh.nodes[n][1], 0.0));
            let tapered;
            let uniform;
            let map: &dyn ancf_core::geometry::ReferenceMap = match taper {
                Some((h1, lx)) => {
                    tapered = TaperedQuad {
                        corners,
                        half_thickness: corners.map(|c| 0.5 * (h + (h1 - h) * c.x / lx)),
                        nominal_thickness: h,
                    };
                    &tapered
                }
                None => {
                    uniform = BilinearQuad {
                        corners,
                        half_thickness: 0.5 * h,
                    };
                    &uniform
                }
            };
            let reference = ReferenceElement {
                map,
                material,
                section: section.as_ref(),
            };
            let element = variant
                .build(&reference, &options, registry)
                .or_else(|m| self.err(self.variant_span(), format!("element {e}: {m}")))?;
            b.add_element(element, mesh.nodes_of(e));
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
        variant: &dyn Variant,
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
    pub variant: Arc<dyn Variant>,
}

impl BuiltScene {
    /// Named points of the mesh.
    pub fn points(&self) -> &BTreeMap<String, usize> {
        &self.mesh.points
    }
}
