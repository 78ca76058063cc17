//! Scene files: a TOML description of geometry, mesh, element variant, material, supports,
//! loads, analysis and outputs.
//!
//! Unknown or missing fields are errors naming the field and the line; physically invalid
//! values (`h ≤ 0`, `ν ≥ 0.5`, zero-area elements) are rejected with the reason. See
//! `scenes/` for examples and the README for the reference of every field.

use ancf_core::element::{Edge, ElementLoad};
use ancf_core::geometry::{BilinearQuad, ReferenceMap, TaperedQuad};
use ancf_core::interpolation::Functional;
use ancf_core::laminate::{Layer, Orthotropic, Section};
use ancf_core::local_supports::LocalFrame;
use ancf_core::material::Elastic;
use ancf_core::mesh::QuadMesh;
use ancf_core::model::{Model, ModelBuilder};
use ancf_core::nalgebra::Vector3;
use ancf_core::surfaces::{
    name_edges, parameter_mesh, AnnulusSector, AnySurface, CylinderPanel, SpherePatch, Surface, SurfacePatch,
    TwistedStrip,
};
use ancf_elements::registry::{ParsedOptions, ReferenceElement, Registry, RegistryError, Variant};
use ancf_solvers::dynamics::DynamicsOptions;
use ancf_solvers::eigen::EigenOptions;
use ancf_solvers::NewtonOptions;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;
use toml::Spanned;

use crate::size::format_bytes;

mod constraints;
pub use crate::size::{available_memory_bytes, SizeEstimate};
use ancf_core::congruence::CongruenceClasses;
pub use constraints::{ConstraintSpec, CONSTRAINT_KINDS};

mod gmsh_scene;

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

/// The reference surface: `kind = "rectangle"` (the rectangle `[0, lx] × [0, ly]`),
/// `kind = "four-area"`, the layout of thesis Section 10 (the split point moves along the
/// diagonal from `(0, 0)` toward the corner `(lx, ly)`, and `aspect_ratio` is the aspect
/// ratio of the elements of the north-west area `A`, `lx/ly` for the uniform layout), or a
/// curved surface meshed in its parameters (`ancf_core::surfaces`): `annulus` (`u` the
/// radius from `inner_radius` to `outer_radius`, `v` the polar angle; edges `inner`,
/// `outer`, `start`, `end`), `cylinder` (axis `x`, `u = x` over `length`, `v` the angle
/// from the `z` axis; edges `axial-start`, `axial-end`, `arc-start`, `arc-end`), `sphere`
/// (`u` the longitude, `v` the latitude; edges `lon-start`, `lon-end`, `lat-start`,
/// `lat-end`) or `twisted-strip` (a pretwisted strip `(x, y cos κx, y sin κx)`, `u = x`
/// over `length`, `v = y` across `width`, `κ = twist / length`; edges `root`, `tip`).
/// `mesh.nx` counts elements along `u`, `mesh.ny` along `v`; corner points are named by
/// two edges (`inner-start`, …) and `<edge>-mid` is an edge's middle node. Or `gmsh`: a mesh read from `file` (MSH 4.1 ASCII, 4-, 8- or 9-node quadrilaterals for the
/// shell variants of as many nodes; physical groups are the node sets, single-node groups
/// also points; directors are the midsurface normals averaged at shared nodes; no `[mesh]`).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq, ancf_derive::Documented)]
#[serde(deny_unknown_fields)]
pub struct GeometrySpec {
    /// `rectangle` (the rectangle `[0, lx] × [0, ly]`) or `four-area` (the layout of thesis
    /// Section 10, Fig. 12).
    pub kind: Spanned<String>,
    /// `rectangle`, `four-area`: length along `x` [m].
    #[serde(default)]
    pub lx: Option<Spanned<f64>>,
    /// `rectangle`, `four-area`: width along `y` [m].
    #[serde(default)]
    pub ly: Option<Spanned<f64>>,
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
    /// `annulus`: inner radius [m].
    #[serde(default)]
    pub inner_radius: Option<Spanned<f64>>,
    /// `annulus`: outer radius [m].
    #[serde(default)]
    pub outer_radius: Option<Spanned<f64>>,
    /// `cylinder`, `sphere`: radius [m].
    #[serde(default)]
    pub radius: Option<Spanned<f64>>,
    /// `cylinder`: length along the axis [m]; `twisted-strip`: length along `x` [m].
    #[serde(default)]
    pub length: Option<Spanned<f64>>,
    /// `twisted-strip`: width [m] (`v` from `−width/2` to `width/2`).
    #[serde(default)]
    pub width: Option<Spanned<f64>>,
    /// `twisted-strip`: total twist from root to tip [degrees] (the width turns about the
    /// `x` axis at a constant rate).
    #[serde(default)]
    pub twist: Option<Spanned<f64>>,
    /// `annulus`, `cylinder`: first angle of `v` [degrees] (annulus default 0); `sphere`:
    /// first longitude.
    #[serde(default)]
    pub angle_start: Option<Spanned<f64>>,
    /// `annulus`, `cylinder`: last angle of `v` [degrees] (annulus default 90); `sphere`:
    /// last longitude.
    #[serde(default)]
    pub angle_end: Option<Spanned<f64>>,
    /// `sphere`: first latitude [degrees] (above −90).
    #[serde(default)]
    pub latitude_start: Option<Spanned<f64>>,
    /// `sphere`: last latitude [degrees] (below 90).
    #[serde(default)]
    pub latitude_end: Option<Spanned<f64>>,
    /// `gmsh`: the mesh file (MSH 4.1 ASCII with 4-, 8- or 9-node quadrilaterals; a path
    /// relative to the scene file). Its physical groups name the node sets; shell directors
    /// are the unit normals of the interpolated midsurface averaged at shared nodes; no
    /// `[mesh]` section.
    #[serde(default)]
    pub file: Option<Spanned<String>>,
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
    /// Mass density `ρ` [kg/m³] (needed by gravity loads and by eigen analyses; default 0; one
    /// value for the whole section).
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

/// A support: coordinate kinds fixed on a node set or point, in global components, in a
/// local orthonormal `frame` (skew rollers, rigid diaphragms in oblique planes), or as a
/// symmetry plane of unit `normal` through the nodes (`ancf_core::local_supports`).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq, ancf_derive::Documented)]
#[serde(deny_unknown_fields)]
pub struct SupportSpec {
    /// A node set (`west`, `east`, `south`, `north`, `all`) or point (`center`, `sw`, ...).
    pub at: Spanned<String>,
    /// Coordinate kinds: `r`, `r_x`, `r_y`, `r_xy`, `r_z`, ... or `all`.
    pub kinds: Spanned<Vec<String>>,
    /// Components `x`, `y`, `z` (default all three); with `frame`, `x`, `y`, `z` name the
    /// frame's first, second and third axis.
    #[serde(default)]
    pub components: Option<Spanned<Vec<String>>>,
    /// A local orthonormal frame, its three axes as rows `[[a1], [a2], [a3]]`: the
    /// `components` are fixed along these axes (at their reference values).
    #[serde(default)]
    pub frame: Option<Spanned<[[f64; 3]; 3]>>,
    /// A symmetry plane through the nodes with this normal `[nx, ny, nz]` (any length):
    /// each nodal vector of `kinds` keeps its normal component where it lies in the plane
    /// (`r`, slopes along the plane, directors) and its in-plane components where it
    /// crosses it (the slope across the plane); no `components`. Not for dynamic analyses.
    #[serde(default)]
    pub normal: Option<Spanned<[f64; 3]>>,
}

/// A load, scaled by the load factor: `kind = "point"` (`force` at the point `at`),
/// `"line"` (`force_per_length` along the edge `at`), `"surface"` (`force_per_area` on every
/// element), `"gravity"` (`acceleration`, needs `material.density`) or `"moment"` (`moment`
/// at the point `at`: generalized forces on the node's slope vectors doing the moment's
/// work at the current slopes, exact at large rotation, `ancf_core::moments::NodalMoment`;
/// or `moment_per_length` along the edge `at`, carried by the fibres the elements
/// interpolate along it, `ancf_core::moments::EdgeMoment`; dead, i.e. fixed in space,
/// unless `follower = true`).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq, ancf_derive::Documented)]
#[serde(deny_unknown_fields)]
pub struct LoadSpec {
    /// `point`, `line`, `surface`, `gravity` or `moment`.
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
    /// `moment`: the moment `[Mx, My, Mz]` [N m], exact at large rotation: its work on the
    /// current slopes (at small rotation the work on the reference slopes).
    #[serde(default)]
    pub moment: Option<[f64; 3]>,
    /// `moment`: `false` (the default): a dead moment, its axis fixed in space; `true`: a
    /// follower moment, `moment` given at the reference and turning with the node's slope
    /// frame (`ancf_core::moments`). The two agree about a fixed bending axis (a strip bent
    /// in its plane) and at small rotation.
    #[serde(default)]
    pub follower: Option<bool>,
    /// `moment` along an edge (instead of `moment` at a point): the moment per unit
    /// reference length `[mx, my, mz]` [N m/m] on the element edges of the node set `at`,
    /// its work consistent with each element's interpolation of the slopes along the edge
    /// (for the C1 thin elements including the twist terms `r_xy`, so the edge bends
    /// without corner kinks).
    #[serde(default)]
    pub moment_per_length: Option<[f64; 3]>,
}

/// The analysis: static nonlinear equilibrium by Newton's method with exact tangents, or
/// natural frequencies and mode shapes (`kind = "eigen"`).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq, ancf_derive::Documented)]
#[serde(deny_unknown_fields)]
pub struct AnalysisSpec {
    /// `static` (the default): nonlinear equilibrium at the full load; `linear`: the
    /// small-displacement solution `K(q₀) Δu = F` (one factorization; the first Newton
    /// iterate, `ancf_solvers::linear_static`; only `[analysis.newton.linear]` applies); `eigen`: natural
    /// frequencies `K φ = ω² M φ` (about the reference, or the loaded equilibrium with
    /// `prestress = true`); `dynamic`: implicit time integration (generalized-α).
    #[serde(default = "default_kind")]
    pub kind: Spanned<String>,
    /// Newton settings (see `ancf_solvers::NewtonOptions`); defaults apply to omitted fields.
    #[serde(default)]
    pub newton: NewtonOptions,
    /// `kind = "eigen"`: the eigensolver settings (see `ancf_solvers::eigen::EigenOptions`);
    /// defaults apply to omitted fields.
    #[serde(default)]
    pub eigen: Option<EigenOptions>,
    /// `kind = "eigen"`: the frequencies about the loaded static equilibrium (prestress;
    /// the `[[load]]`s are solved first with `[analysis.newton]`) instead of the reference
    /// configuration (default `false`).
    #[serde(default)]
    pub prestress: bool,
    /// `kind = "dynamic"`: the integrator settings (see
    /// `ancf_solvers::dynamics::DynamicsOptions`: `time_step`, `end_time`,
    /// `spectral_radius`, `mass_damping`, `stiffness_damping` (Kelvin–Voigt),
    /// `constraint_tolerance`, Newton tolerances).
    #[serde(default)]
    pub dynamic: Option<DynamicsOptions>,
    /// `kind = "dynamic"`: the motion's start, `reference` (default) or `static` (the
    /// static equilibrium under the `[[load]]`s, solved with `[analysis.newton]`).
    #[serde(default)]
    pub initial_state: Option<Spanned<String>>,
    /// `kind = "dynamic"`: initial rigid velocity `[vx, vy, vz]` [m/s] (default zero).
    #[serde(default)]
    pub initial_velocity: Option<[f64; 3]>,
    /// `kind = "dynamic"`: initial rigid spin `[ωx, ωy, ωz]` [rad/s] about the nodes'
    /// centroid (default zero).
    #[serde(default)]
    pub initial_spin: Option<[f64; 3]>,
    /// `kind = "dynamic"`: the load factor over time, `constant` (λ = 1, default), `ramp`
    /// (λ = t / end_time) or `off` (λ = 0: e.g. released from `initial_state = "static"`).
    #[serde(default)]
    pub load_history: Option<Spanned<String>>,
    /// `kind = "dynamic"`: write a VTU every this many steps (0: none; default 10).
    #[serde(default)]
    pub output_every: Option<usize>,
    /// `kind = "ale"`: the ALE-ANCF plate with moving node columns and rows (thesis
    /// Section 7; see `ancf::ale_run::AleSpec`: `columns`, `rows`, `[[analysis.ale.motion]]`,
    /// `[analysis.ale.integrator]`, `compare_at`, `track`).
    #[serde(default)]
    pub ale: Option<crate::ale_run::AleSpec>,
}

/// The analysis kinds a scene may ask for.
pub const ANALYSIS_KINDS: [&str; 5] = ["static", "linear", "eigen", "dynamic", "ale"];

impl AnalysisSpec {
    /// The eigensolver settings: `[analysis.eigen]`, or the documented defaults of
    /// [`EigenOptions`] when the table is omitted.
    pub fn eigen_options(&self) -> EigenOptions {
        self.eigen.clone().unwrap_or_default()
    }
}

fn default_kind() -> Spanned<String> {
    Spanned::new(0..0, "static".to_string())
}

impl Default for AnalysisSpec {
    fn default() -> Self {
        Self {
            kind: default_kind(),
            newton: NewtonOptions::default(),
            eigen: None,
            prestress: false,
            dynamic: None,
            initial_state: None,
            initial_velocity: None,
            initial_spin: None,
            load_history: None,
            output_every: None,
            ale: None,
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
    pub resample: Spanned<usize>,
    /// Fields written to the `.vtu` and summarized in `result.json` (maxima with their
    /// location): `displacement` (always written) and any of `green_lagrange`, `pk2`,
    /// `cauchy`, `von_mises`, `energy_density` (at the `surfaces`, and the layers) and
    /// `section_forces` (`N, M, Q` per unit length); default `["displacement"]`: no strain
    /// or stress is computed unless requested (static and linear runs).
    #[serde(default = "default_fields")]
    pub fields: Vec<Spanned<String>>,
    /// Through-thickness stations of the strain and stress fields: any of `top`,
    /// `middle`, `bottom` (default all three).
    #[serde(default = "default_surfaces")]
    pub surfaces: Vec<Spanned<String>>,
    /// Also write the strain and stress fields at the middle of each layer (`layer0` at
    /// the bottom, …; default `false`).
    #[serde(default)]
    pub layers: bool,
}

fn default_fields() -> Vec<Spanned<String>> {
    vec![Spanned::new(0..0, "displacement".to_string())]
}
fn default_surfaces() -> Vec<Spanned<String>> {
    ["top", "middle", "bottom"]
        .iter()
        .map(|s| Spanned::new(0..0, s.to_string()))
        .collect()
}

impl OutputSpec {
    /// The stress output requested by `fields`, `surfaces` and `layers` (`None`: only
    /// displacements).
    pub fn stress_request(&self) -> Result<Option<crate::stress_output::StressRequest>, String> {
        let names = |v: &[Spanned<String>]| v.iter().map(|s| s.get_ref().clone()).collect::<Vec<_>>();
        crate::stress_output::StressRequest::from_output(
            &names(&self.fields),
            &names(&self.surfaces),
            self.layers,
        )
    }
}

fn default_points() -> Vec<Spanned<String>> {
    vec![Spanned::new(0..0, "center".to_string())]
}
fn yes() -> bool {
    true
}
fn default_resample() -> Spanned<usize> {
    Spanned::new(0..0, 6)
}

impl Default for OutputSpec {
    fn default() -> Self {
        Self {
            points: default_points(),
            vtu: true,
            resample: default_resample(),
            fields: default_fields(),
            surfaces: default_surfaces(),
            layers: false,
        }
    }
}

/// `[mesh]` left out: element counts of zero at no position (an error except for meshes
/// read from a file).
fn no_mesh() -> MeshSpec {
    MeshSpec {
        nx: Spanned::new(0..0, 0),
        ny: Spanned::new(0..0, 0),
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
    /// `[mesh]`: the element counts (not with `geometry.kind = "gmsh"`).
    #[serde(default = "no_mesh")]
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
    /// `[[constraint]]`, any number (dynamic analyses only).
    #[serde(default, rename = "constraint")]
    pub constraints: Vec<ConstraintSpec>,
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

/// The magnitudes a length or modulus may have, in the scene's own units (see
/// `SceneFile::magnitude`).
pub const MAGNITUDE_RANGE: (f64, f64) = (1e-30, 1e30);

/// An element whose area is below this times `h²` is degenerate.
pub const DEGENERATE_AREA: f64 = 1e-14;

/// The largest `output.resample`.
pub const MAX_RESAMPLE: usize = 64;

/// The validated numbers of `[geometry]` and `[mesh]` ([`SceneFile::mesh_shape`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshShape {
    /// Elements along `x`.
    pub nx: usize,
    /// Elements along `y`.
    pub ny: usize,
    /// Length along `x`.
    pub lx: f64,
    /// Width along `y`.
    pub ly: f64,
    /// Thickness `h`.
    pub thickness: f64,
    /// The four-area layout's aspect ratio (`None`: the uniform rectangle).
    pub aspect_ratio: Option<f64>,
    /// The curved reference surface meshed in its parameters (`lx`, `ly` are then the
    /// parameter spans); `None` for the flat kinds.
    pub surface: Option<AnySurface>,
}

/// What the cheap checks establish before anything large is built.
struct Validated {
    material: Elastic,
    variant: Arc<dyn Variant>,
    options: ParsedOptions,
    shape: MeshShape,
    /// A layered section (`[[material.layer]]`).
    section: Option<Section>,
    /// A thickness linear in `x`: `(h(lx), lx)` (`geometry.thickness_east`).
    taper: Option<(f64, f64)>,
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
                message: parse_message(&source, e.span().map(|s| s.start), e.message().trim()),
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

    /// A positive value within [`MAGNITUDE_RANGE`]: lengths and moduli far outside it
    /// overflow or underflow once the energies multiply them (moduli by lengths cubed, and
    /// norms square those).
    fn magnitude(&self, v: &Spanned<f64>, field: &str) -> Result<f64, SceneError> {
        let x = self.positive(v, field)?;
        let (lo, hi) = MAGNITUDE_RANGE;
        if !(lo..=hi).contains(&x) {
            return self.err(
                v.span(),
                format!(
                    "{field} = {x:e}: outside the range {lo:e} … {hi:e} the computation can represent \
                     (the energies multiply moduli by lengths cubed, and the norms square them); \
                     write the scene in other consistent units (e.g. millimetres and N/mm²)"
                ),
            );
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
        let young = self.magnitude(young, "material.young")?;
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
        let lx = *self.required_spanned(&g.lx, "geometry.lx")?.get_ref();
        Ok(Some((h1, lx)))
    }

    /// The validated numbers of `[geometry]` and `[mesh]`, without building the mesh.
    pub fn mesh_shape(&self) -> Result<MeshShape, SceneError> {
        if self.scene.mesh.nx.span() == (0..0) && *self.scene.mesh.nx.get_ref() == 0 {
            let kind = self.scene.geometry.kind.get_ref();
            return self.err(
                0..0,
                if kind == "gmsh" {
                    "geometry.kind = \"gmsh\" has no structured mesh (its elements come from geometry.file)"
                        .to_string()
                } else {
                    format!("geometry.kind = \"{kind}\" needs a [mesh] section (nx, ny)")
                },
            );
        }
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
        let h = self.magnitude(&g.thickness, "geometry.thickness")?;
        if let Some(surface) = self.surface()? {
            // A curved surface is meshed in its parameters: lx, ly are the parameter spans.
            let [[u0, u1], [v0, v1]] = surface.parameters();
            return Ok(MeshShape {
                nx,
                ny,
                lx: u1 - u0,
                ly: v1 - v0,
                thickness: h,
                aspect_ratio: None,
                surface: Some(surface),
            });
        }
        if !matches!(g.kind.get_ref().as_str(), "rectangle" | "four-area") {
            return self.err(
                g.kind.span(),
                format!(
                    "geometry.kind = \"{}\": must be \"rectangle\", \"four-area\", \"annulus\", \
                     \"cylinder\", \"sphere\", \"twisted-strip\" or \"gmsh\"",
                    g.kind.get_ref()
                ),
            );
        }
        let lx = self.magnitude(self.required_spanned(&g.lx, "geometry.lx")?, "geometry.lx")?;
        let ly = self.magnitude(self.required_spanned(&g.ly, "geometry.ly")?, "geometry.ly")?;
        if h > lx.max(ly) {
            return self.err(
                g.thickness.span(),
                format!(
                    "geometry.thickness = {h:e} is larger than the plate itself (lx = {lx:e}, ly = {ly:e}): \
                     a plate or shell needs a thickness well below its span; check the units"
                ),
            );
        }
        let aspect_ratio = match (g.kind.get_ref().as_str(), &g.aspect_ratio) {
            ("rectangle", None) => None,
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
                if !nx.is_multiple_of(2) || !ny.is_multiple_of(2) {
                    return self.err(
                        self.scene.mesh.nx.span(),
                        format!(
                            "mesh.nx = {nx}, mesh.ny = {ny}: the four-area mesh needs even element counts"
                        ),
                    );
                }
                Some(ar)
            }
            _ => unreachable!("the kind is checked above"),
        };
        // The uniform element's area against the thickness (the four-area elements are
        // checked one by one when the mesh is built).
        let (ex, ey) = (lx / nx as f64, ly / ny as f64);
        if ex * ey <= DEGENERATE_AREA * h * h || (ex * ey).is_nan() {
            let (span, field) = if ex <= ey {
                (g.lx.as_ref().map_or(0..0, |x| x.span()), "geometry.lx")
            } else {
                (g.ly.as_ref().map_or(0..0, |x| x.span()), "geometry.ly")
            };
            return self.err(
                span,
                format!(
                    "{field}: the elements ({ex:e} × {ey:e}, lx/nx × ly/ny) are degenerate against the \
                     thickness h = {h:e} (area below {DEGENERATE_AREA:e} h²); check geometry.lx, \
                     geometry.ly, geometry.thickness and mesh.nx, mesh.ny"
                ),
            );
        }
        Ok(MeshShape {
            nx,
            ny,
            lx,
            ly,
            thickness: h,
            aspect_ratio,
            surface: None,
        })
    }

    /// `geometry.<field>` of the flat kinds, required.
    fn required_spanned<'a>(
        &self,
        v: &'a Option<Spanned<f64>>,
        field: &str,
    ) -> Result<&'a Spanned<f64>, SceneError> {
        match v {
            Some(x) => Ok(x),
            None => self.err(
                self.scene.geometry.kind.span(),
                format!(
                    "geometry.kind = \"{}\" needs {field}",
                    self.scene.geometry.kind.get_ref()
                ),
            ),
        }
    }

    /// The corner mesh of a validated shape.
    fn mesh_of(&self, shape: &MeshShape) -> Result<QuadMesh, SceneError> {
        let MeshShape {
            nx,
            ny,
            lx,
            ly,
            thickness: h,
            ..
        } = *shape;
        if let Some(surface) = &shape.surface {
            return Ok(parameter_mesh(surface, nx, ny));
        }
        let mesh = match shape.aspect_ratio {
            None => QuadMesh::rectangle(lx, ly, nx, ny),
            Some(ar) => {
                // Split point p = (1 + t)(lx/2, ly/2): area A = [0, px] × [py, ly] has aspect
                // ratio (lx/ly)(1 + t)/(1 − t).
                let base = lx / ly;
                let t = (ar - base) / (ar + base);
                let split = [0.5 * lx * (1.0 + t), 0.5 * ly * (1.0 + t)];
                QuadMesh::four_area(lx, ly, nx, ny, split)
                    .or_else(|m| self.err(self.scene.mesh.nx.span(), m))?
            }
        };
        for e in 0..mesh.quads.len() {
            let a = mesh.element_area(e);
            if a.is_nan() || a <= DEGENERATE_AREA * h * h {
                return self.err(
                    self.scene.geometry.kind.span(),
                    format!(
                        "element {e} is degenerate: its area {a:e} is below {DEGENERATE_AREA:e} h² \
                         (h = {h:e}); check geometry.aspect_ratio, lx, ly, thickness and the mesh counts"
                    ),
                );
            }
        }
        Ok(mesh)
    }

    /// The mesh and thickness.
    pub fn mesh(&self) -> Result<(QuadMesh, f64), SceneError> {
        let shape = self.mesh_shape()?;
        Ok((self.mesh_of(&shape)?, shape.thickness))
    }

    /// The mesh for a variant: the corner mesh of the geometry with the node layout of the
    /// variant's declaration ([`QuadMesh::with_layout`]).
    pub fn mesh_for(&self, variant: &dyn Variant) -> Result<(QuadMesh, f64), SceneError> {
        let shape = self.mesh_shape()?;
        Ok((self.layout_mesh(&shape, variant)?, shape.thickness))
    }

    /// The mesh of a validated shape with the node layout of `variant`'s declaration
    /// ([`QuadMesh::with_layout`]) and, on a curved surface, its edge names.
    fn layout_mesh(&self, shape: &MeshShape, variant: &dyn Variant) -> Result<QuadMesh, SceneError> {
        let mut mesh = self.mesh_of(shape)?.with_layout(variant.nodes()).or_else(|m| {
            self.err(
                self.variant_span(),
                format!("element.variant = \"{}\": {m}", variant.name()),
            )
        })?;
        if let Some(surface) = &shape.surface {
            // The aliases again, now with the layout's edge nodes.
            name_edges(&mut mesh, surface.edge_names());
        }
        Ok(mesh)
    }

    /// The reference position of a mesh node: on the surface for a curved geometry (the
    /// node coordinates are then its parameters), in the plane `z = 0` otherwise.
    fn node_position(shape: &MeshShape, p: [f64; 2]) -> [f64; 3] {
        match &shape.surface {
            Some(s) => s.point([p[0], p[1]]).into(),
            None => [p[0], p[1], 0.0],
        }
    }

    fn required(&self, v: &Option<Spanned<f64>>, field: &str) -> Result<f64, SceneError> {
        match v {
            Some(x) => self.positive(x, field),
            None => self.err(
                self.scene.geometry.kind.span(),
                format!(
                    "geometry.kind = \"{}\" needs {field}",
                    self.scene.geometry.kind.get_ref()
                ),
            ),
        }
    }

    fn degrees(
        &self,
        v: &Option<Spanned<f64>>,
        field: &str,
        default: Option<f64>,
    ) -> Result<f64, SceneError> {
        match (v, default) {
            (Some(x), _) if x.get_ref().is_finite() => Ok(x.get_ref().to_radians()),
            (Some(x), _) => self.err(x.span(), format!("{field} = {}: must be finite", x.get_ref())),
            (None, Some(d)) => Ok(d.to_radians()),
            (None, None) => self.err(
                self.scene.geometry.kind.span(),
                format!(
                    "geometry.kind = \"{}\" needs {field}",
                    self.scene.geometry.kind.get_ref()
                ),
            ),
        }
    }

    /// The curved reference surface of `annulus`, `cylinder`, `sphere` and `twisted-strip`
    /// geometries (`None` for the flat `rectangle` and `four-area`), its parameters validated: every
    /// field of another kind is refused by name.
    pub fn surface(&self) -> Result<Option<AnySurface>, SceneError> {
        let g = &self.scene.geometry;
        let kind = g.kind.get_ref().as_str();
        let fields: [(&str, bool); 13] = [
            ("lx", g.lx.is_some()),
            ("ly", g.ly.is_some()),
            ("aspect_ratio", g.aspect_ratio.is_some()),
            ("inner_radius", g.inner_radius.is_some()),
            ("outer_radius", g.outer_radius.is_some()),
            ("radius", g.radius.is_some()),
            ("length", g.length.is_some()),
            ("width", g.width.is_some()),
            ("twist", g.twist.is_some()),
            ("angle_start", g.angle_start.is_some()),
            ("angle_end", g.angle_end.is_some()),
            ("latitude_start", g.latitude_start.is_some()),
            ("latitude_end", g.latitude_end.is_some()),
        ];
        let allowed: &[&str] = match kind {
            "annulus" => &["inner_radius", "outer_radius", "angle_start", "angle_end"],
            "cylinder" => &["radius", "length", "angle_start", "angle_end"],
            "sphere" => &[
                "radius",
                "angle_start",
                "angle_end",
                "latitude_start",
                "latitude_end",
            ],
            "twisted-strip" => &["length", "width", "twist"],
            "rectangle" | "four-area" => &["lx", "ly", "aspect_ratio"],
            // An unknown kind: [`SceneFile::mesh`] names the kinds there are.
            _ => return Ok(None),
        };
        if let Some((name, _)) = fields.iter().find(|(n, p)| *p && !allowed.contains(n)) {
            return self.err(
                g.kind.span(),
                format!("geometry.{name} does not apply to geometry.kind = \"{kind}\""),
            );
        }
        let ordered = |a: f64, b: f64, what: &str| -> Result<(), SceneError> {
            if b > a {
                Ok(())
            } else {
                self.err(
                    g.kind.span(),
                    format!("geometry: {what} must increase (got {a} to {b})"),
                )
            }
        };
        let surface = match kind {
            "annulus" => {
                let a = self.required(&g.inner_radius, "geometry.inner_radius")?;
                let b = self.required(&g.outer_radius, "geometry.outer_radius")?;
                ordered(a, b, "inner_radius to outer_radius")?;
                let t0 = self.degrees(&g.angle_start, "geometry.angle_start", Some(0.0))?;
                let t1 = self.degrees(&g.angle_end, "geometry.angle_end", Some(90.0))?;
                ordered(t0, t1, "angle_start to angle_end")?;
                AnySurface::Annulus(AnnulusSector {
                    inner_radius: a,
                    outer_radius: b,
                    angle_start: t0,
                    angle_end: t1,
                })
            }
            "cylinder" => {
                let radius = self.required(&g.radius, "geometry.radius")?;
                let length = self.required(&g.length, "geometry.length")?;
                let p0 = self.degrees(&g.angle_start, "geometry.angle_start", None)?;
                let p1 = self.degrees(&g.angle_end, "geometry.angle_end", None)?;
                ordered(p0, p1, "angle_start to angle_end")?;
                AnySurface::Cylinder(CylinderPanel {
                    radius,
                    length,
                    angle_start: p0,
                    angle_end: p1,
                })
            }
            "sphere" => {
                let radius = self.required(&g.radius, "geometry.radius")?;
                let l0 = self.degrees(&g.angle_start, "geometry.angle_start", None)?;
                let l1 = self.degrees(&g.angle_end, "geometry.angle_end", None)?;
                ordered(l0, l1, "angle_start to angle_end")?;
                let b0 = self.degrees(&g.latitude_start, "geometry.latitude_start", None)?;
                let b1 = self.degrees(&g.latitude_end, "geometry.latitude_end", None)?;
                ordered(b0, b1, "latitude_start to latitude_end")?;
                let pole = std::f64::consts::FRAC_PI_2;
                if b0 <= -pole || b1 >= pole {
                    return self.err(
                        g.kind.span(),
                        "geometry: the latitudes must lie strictly between -90 and 90 degrees (the poles \
                         are singular points of the longitude-latitude map)",
                    );
                }
                AnySurface::Sphere(SpherePatch {
                    radius,
                    longitude: [l0, l1],
                    latitude: [b0, b1],
                })
            }
            "twisted-strip" => {
                let length = self.required(&g.length, "geometry.length")?;
                let width = self.required(&g.width, "geometry.width")?;
                let twist = self.degrees(&g.twist, "geometry.twist", None)?;
                AnySurface::Twisted(TwistedStrip {
                    length,
                    width,
                    twist_rate: twist / length,
                })
            }
            _ => return Ok(None),
        };
        Ok(Some(surface))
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

    /// Every check of [`SceneFile::build`] that needs no mesh and no element (names,
    /// options, supports, loads and points against a 2 × 2 probe of the same variant), with
    /// the standard registry: milliseconds, so a study checks all its cases before it
    /// solves any.
    pub fn validate_only(&self) -> Result<(), SceneError> {
        self.validate(&Registry::standard()).map(|_| ())
    }

    /// Build the model with the standard variant registry (validating everything), refusing
    /// a model whose estimated memory exceeds the available memory.
    pub fn build(&self) -> Result<BuiltScene, SceneError> {
        self.build_with(&Registry::standard())
    }

    /// Build the model with the variants of `registry` (validating everything, the cheap
    /// checks first: no element is built before every name and option is known good), refusing
    /// a model whose estimated memory exceeds the available memory
    /// ([`available_memory_bytes`]).
    pub fn build_with(&self, registry: &Registry) -> Result<BuiltScene, SceneError> {
        self.build_limited(registry, available_memory_bytes())
    }

    /// Every check that needs neither the mesh nor an element, cheapest first: material,
    /// variant and options, geometry and mesh numbers, analysis and output settings, then
    /// every support, load and output point against a 2 × 2 mesh of the same variant
    /// (the names of sets and points do not depend on the element counts).
    fn validate(&self, registry: &Registry) -> Result<Validated, SceneError> {
        let material = self.material()?;
        let variant = self.variant(registry)?;
        let options = self.element_options(variant.as_ref(), registry)?;
        let shape = self.mesh_shape()?;
        let section = self.section(shape.thickness)?;
        let taper = self.taper()?;
        self.check_analysis(&material)?;
        self.check_output()?;
        // The names of sets and points do not depend on the element counts (nor on the
        // four-area split).
        let probe_shape = MeshShape {
            nx: 2,
            ny: 2,
            aspect_ratio: None,
            ..shape
        };
        let probe = self.layout_mesh(&probe_shape, variant.as_ref())?;
        if self.scene.analysis.kind.get_ref() == "ale" {
            self.check_ale_scene(variant.name())?;
        }
        let validated = Validated {
            material,
            variant,
            options,
            shape,
            section,
            taper,
        };
        let mut b = ModelBuilder::new();
        for p in &probe.nodes {
            b.add_node(Self::node_position(&probe_shape, *p));
        }
        self.apply_supports_and_loads(&probe, &validated, &mut b)?;
        Ok(validated)
    }

    /// What an ALE analysis can model (`crate::ale_run`): a thin plate variant with its default
    /// options, point loads at nodes, no `[[constraint]]`.
    fn check_ale_scene(&self, variant: &str) -> Result<(), SceneError> {
        let a = &self.scene.analysis;
        if !crate::ale_run::VARIANTS.contains(&variant) {
            return self.err(
                a.kind.span(),
                format!(
                    "analysis.kind = \"ale\" needs a thin plate variant ({}), got {variant}",
                    crate::ale_run::VARIANTS.join(", ")
                ),
            );
        }
        if let Some((key, value)) = self
            .scene
            .element
            .entries
            .iter()
            .find(|(k, _)| k.as_str() != "variant")
        {
            return self.err(
                value.span(),
                format!("element.{key}: analysis.kind = \"ale\" uses the thin plate's default options (Gauss 3 × 3, thesis curvature)"),
            );
        }
        if let Some(load) = self.scene.loads.iter().find(|l| l.kind.get_ref() != "point") {
            return self.err(
                load.kind.span(),
                format!(
                    "load kind = \"{}\": analysis.kind = \"ale\" supports point loads at nodes only (they travel with their node)",
                    load.kind.get_ref()
                ),
            );
        }
        if !self.scene.constraints.is_empty() {
            return self.err(
                a.kind.span(),
                "analysis.kind = \"ale\": [[constraint]] is not supported (the motions are analysis.ale.motion)",
            );
        }
        Ok(())
    }

    /// `[analysis]`: the kind and the Newton options, an option error naming its own line.
    fn check_analysis(&self, material: &Elastic) -> Result<(), SceneError> {
        self.check_analysis_kind(material)?;
        self.scene
            .analysis
            .newton
            .validate()
            .or_else(|m| self.err(self.newton_span(&m), format!("analysis.newton.{m}")))
    }

    /// The span of the Newton option a validation message starts with (`max_iterations
    /// must be ≥ 1` → the line `max_iterations = 0`), else of the `[analysis.newton]`
    /// header, else of `analysis.kind`.
    fn newton_span(&self, message: &str) -> std::ops::Range<usize> {
        let field = message.split_whitespace().next().unwrap_or("");
        let key = field.rsplit('.').next().unwrap_or(field);
        let src = &self.source;
        let is_word = |c: char| c.is_alphanumeric() || c == '_';
        let found = (!key.is_empty())
            .then(|| {
                src.match_indices(key).map(|(i, _)| i).find(|&i| {
                    let before = src[..i].chars().next_back();
                    let after = src[i + key.len()..].trim_start();
                    !before.is_some_and(is_word) && after.starts_with('=')
                })
            })
            .flatten()
            .or_else(|| src.find("[analysis.newton"))
            .or_else(|| src.find("newton"));
        match found {
            Some(i) => i..i + key.len().max(1),
            None => self.scene.analysis.kind.span(),
        }
    }

    /// `[output]`: the resampling within its range.
    fn check_output(&self) -> Result<(), SceneError> {
        let r = &self.scene.output.resample;
        let m = *r.get_ref();
        if !(1..=MAX_RESAMPLE).contains(&m) {
            return self.err(
                r.span(),
                format!("output.resample = {m}: must be between 1 and {MAX_RESAMPLE} subdivisions per element edge"),
            );
        }
        let output = &self.scene.output;
        if let Err(e) = output.stress_request() {
            // the span of the offending name, else of the key
            let span = output
                .fields
                .iter()
                .chain(&output.surfaces)
                .find(|s| e.contains(&format!("\"{}\"", s.get_ref())))
                .map(|s| s.span())
                .or_else(|| output.surfaces.first().map(|s| s.span()))
                .unwrap_or(0..0);
            return self.err(span, e);
        }
        let kind = self.scene.analysis.kind.get_ref();
        if !matches!(kind.as_str(), "static" | "linear") && matches!(output.stress_request(), Ok(Some(_))) {
            let span = output
                .fields
                .iter()
                .find(|f| f.get_ref() != "displacement")
                .map_or(0..0, |f| f.span());
            return self.err(
                span,
                format!(
                    "output.fields: strain and stress fields are written by static and linear runs, not kind = \"{kind}\""
                ),
            );
        }
        Ok(())
    }

    /// Build the model, refusing it first if its estimated memory ([`SceneFile::estimate`])
    /// exceeds `max_memory` bytes (no limit with `None`).
    pub fn build_limited(
        &self,
        registry: &Registry,
        max_memory: Option<u64>,
    ) -> Result<BuiltScene, SceneError> {
        self.build_sharing(registry, max_memory, true)
    }

    /// [`SceneFile::build_limited`], with the elements of a flat mesh of uniform
    /// thickness shared between translates (`share`, [`ancf_core::congruence`]) or each
    /// built on its own (for tests of the sharing).
    pub fn build_sharing(
        &self,
        registry: &Registry,
        max_memory: Option<u64>,
        share: bool,
    ) -> Result<BuiltScene, SceneError> {
        if self.is_gmsh() {
            let built = self.build_gmsh(registry)?;
            return Ok(built);
        }
        let v = self.validate(registry)?;
        if let Some(limit) = max_memory {
            let estimate = self.estimate_validated(&v, registry)?;
            self.check_memory(&estimate, limit)?;
        }
        let h = v.shape.thickness;
        let mesh = self.layout_mesh(&v.shape, v.variant.as_ref())?;
        let variant = v.variant.clone();
        let (material, options) = (v.material, &v.options);
        if !mesh.is_rectilinear(1e-12) && variant.has_in_plane_slopes() {
            return self.err(
                self.scene.mesh.nx.span(),
                "the thin elements share in-plane slopes between neighbours, which needs rectangular, \
                 axis-aligned elements",
            );
        }
        let surface = v.shape.surface;
        let mut b = ModelBuilder::new();
        for p in &mesh.nodes {
            b.add_node(Self::node_position(&v.shape, *p));
        }
        let (moments, edge_moments) = self.apply_supports_and_loads(&mesh, &v, &mut b)?;
        let mut edge_loads: Vec<(Vec<(usize, Functional)>, ancf_core::moments::EdgeMoment)> = Vec::new();
        // Elements last: every name and option above is checked before any is built.
        let mut built_elements: Vec<(&'static [ancf_core::interpolation::NodalDof], Vec<f64>)> = Vec::new();
        let mut classes = CongruenceClasses::new();
        for (e, quad) in mesh.quads.iter().enumerate() {
            mesh.check_layout(e, variant.nodes(), 1e-9)
                .or_else(|m| self.err(self.variant_span(), m))?;
            let corners = quad.map(|n| Vector3::new(mesh.nodes[n][0], mesh.nodes[n][1], 0.0));
            let (patch, tapered, uniform);
            let map: &dyn ReferenceMap = match (&surface, v.taper) {
                (Some(s), _) => {
                    let (lo, hi) = (mesh.nodes[quad[0]], mesh.nodes[quad[2]]);
                    patch = SurfacePatch {
                        surface: s,
                        u: [lo[0], hi[0]],
                        v: [lo[1], hi[1]],
                        half_thickness: 0.5 * h,
                    };
                    &patch
                }
                (None, Some((h1, lx))) => {
                    tapered = TaperedQuad {
                        corners,
                        half_thickness: corners.map(|c| 0.5 * (h + (h1 - h) * c.x / lx)),
                        nominal_thickness: h,
                    };
                    &tapered
                }
                (None, None) => {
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
                section: v.section.as_ref(),
            };
            let build = || {
                variant
                    .build(&reference, options, registry)
                    .or_else(|m| self.err(self.variant_span(), format!("element {e}: {m}")))
            };
            // A flat element of uniform thickness is its corners up to a translation.
            let element = if share && surface.is_none() && v.taper.is_none() {
                classes.element(&corners, build)?
            } else {
                build()?
            };
            if !moments.is_empty() {
                built_elements.push((element.dofs(), element.reference_coordinates().to_vec()));
            }
            for (i, _, edge, m) in edge_moments.iter().filter(|r| r.1 == e) {
                let follower = self.scene.loads[*i].follower.unwrap_or(false);
                let load = ancf_core::moments::EdgeMoment::new(element.as_ref(), *edge, *m, follower)
                    .or_else(|msg| {
                        self.err(
                            self.scene.loads[*i].kind.span(),
                            format!("load[{i}] (moment_per_length), element {e}: {msg}"),
                        )
                    })?;
                let nodes = mesh.nodes_of(e);
                let vectors = element
                    .dofs()
                    .iter()
                    .map(|d| (nodes[d.node], d.functional))
                    .collect();
                edge_loads.push((vectors, load));
            }
            b.add_element(element, mesh.nodes_of(e));
        }
        for (i, node, moment) in moments {
            self.add_moment(&mut b, &mesh, &built_elements, i, node, moment)?;
        }
        for (vectors, load) in edge_loads {
            b.add_configuration_load(vectors, Box::new(load));
        }
        let model = b.build().or_else(|m| self.err(0..0, m))?;
        let built = BuiltScene {
            model,
            mesh,
            thickness: h,
            variant,
            surface,
        };
        self.check_constraints(&built)?;
        Ok(built)
    }

    /// The `[[constraint]]`s are built once on the model (every field and node checked) and
    /// refused outside dynamic analyses: the static, linear and eigen solvers have no
    /// multipliers, and an `initial_state = "static"` solve would ignore them.
    fn check_constraints(&self, built: &BuiltScene) -> Result<(), SceneError> {
        let Some(first) = self.scene.constraints.first() else {
            return Ok(());
        };
        let a = &self.scene.analysis;
        let kind = a.kind.get_ref();
        if kind != "dynamic" {
            return self.err(
                first.kind.span(),
                format!(
                    "[[constraint]] needs analysis.kind = \"dynamic\" (the {kind} analysis has no Lagrange \
                     multipliers; fix coordinates with [[support]] instead)"
                ),
            );
        }
        if let Some(s) = a.initial_state.as_ref().filter(|s| s.get_ref() == "static") {
            return self.err(
                s.span(),
                "initial_state = \"static\" cannot be combined with [[constraint]] (the static solve has no \
                 multipliers): start from the reference state",
            );
        }
        let constraints = self.constraints(built)?;
        ancf_core::constraint::ConstraintSet::new(&built.model, constraints)
            .map(|_| ())
            .or_else(|m| self.err(first.kind.span(), m))
    }

    /// The supports, loads and output points of the scene on `mesh` (every name, kind,
    /// component and load field checked).
    fn apply_supports_and_loads(
        &self,
        mesh: &QuadMesh,
        v: &Validated,
        b: &mut ModelBuilder,
    ) -> Result<MomentLoads, SceneError> {
        let (variant, material) = (&v.variant, v.material);
        // Supports.
        for (i, s) in self.scene.supports.iter().enumerate() {
            let nodes = self.node_set(mesh, &s.at, &format!("support[{i}].at"))?;
            let kinds = self.kinds(&s.kinds, variant.as_ref(), &format!("support[{i}].kinds"))?;
            let comps = match &s.components {
                None => [true; 3],
                Some(c) => self.components(c, &format!("support[{i}].components"))?,
            };
            let local = s
                .frame
                .as_ref()
                .map(|f| f.span())
                .or(s.normal.as_ref().map(|n| n.span()));
            if let Some(span) = local.filter(|_| self.scene.analysis.kind.get_ref() == "dynamic") {
                return self.err(
                    span,
                    format!(
                        "support[{i}]: supports in a local frame (frame, normal) are not available for                          dynamic analyses yet (the initial velocities and momenta are global components)"
                    ),
                );
            }
            match (&s.frame, &s.normal) {
                (Some(_), Some(n)) => {
                    return self.err(n.span(), format!("support[{i}]: give frame or normal, not both"));
                }
                (None, Some(normal)) => {
                    if let Some(c) = &s.components {
                        return self.err(
                            c.span(),
                            format!(
                                "support[{i}].components does not apply to a symmetry plane (normal): the                                  plane decides which components each nodal vector keeps"
                            ),
                        );
                    }
                    let n = Vector3::from(*normal.get_ref());
                    if ancf_core::local_supports::unit_direction(&n).is_none() {
                        return self.err(
                            normal.span(),
                            format!(
                                "support[{i}].normal = {:?} must be a non-zero vector",
                                normal.get_ref()
                            ),
                        );
                    }
                    for &node in &nodes {
                        for f in &kinds {
                            b.symmetry_plane(node, *f, n);
                        }
                    }
                }
                (Some(frame), None) => {
                    let fr = LocalFrame::new(*frame.get_ref())
                        .or_else(|m| self.err(frame.span(), format!("support[{i}].frame: {m}")))?;
                    for &node in &nodes {
                        for f in &kinds {
                            b.fix_in_frame(node, *f, &fr, comps);
                        }
                    }
                }
                (None, None) => {
                    for &n in &nodes {
                        for f in &kinds {
                            b.fix(n, *f, comps);
                        }
                    }
                }
            }
        }
        // Loads.
        let mut any_gravity = false;
        // Moments act on the reference slopes of their node: applied once the elements are
        // built.
        let mut moments: Vec<(usize, usize, Vector3<f64>)> = Vec::new();
        let mut edge_moments: Vec<(usize, usize, Edge, Vector3<f64>)> = Vec::new();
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
                "moment" => &["at", "moment", "moment_per_length", "follower"],
                other => {
                    return self.err(
                        l.kind.span(),
                        format!(
                            "{} = \"{other}\": must be point, line, surface, gravity or moment",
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
                ("moment", l.moment.is_some()),
                ("follower", l.follower.is_some()),
                ("moment_per_length", l.moment_per_length.is_some()),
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
                    let node = self.point(mesh, a, &field("at"))?;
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
                    let nodes = self.node_set(mesh, a, &field("at"))?;
                    let edges = edges_on(mesh, &nodes);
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
                "moment" if l.moment_per_length.is_some() => {
                    if l.moment.is_some() {
                        return self.err(
                            l.kind.span(),
                            format!("load[{i}]: give moment (at a point) or moment_per_length (along an edge), not both"),
                        );
                    }
                    let a = at()?;
                    let nodes = self.node_set(mesh, a, &field("at"))?;
                    let edges = edges_on(mesh, &nodes);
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
                    let m = vector(&l.moment_per_length, "moment_per_length")?;
                    for (e, edge) in edges {
                        edge_moments.push((i, e, edge, m));
                    }
                }
                "moment" => {
                    let a = at()?;
                    let node = self.point(mesh, a, &field("at"))?;
                    moments.push((i, node, vector(&l.moment, "moment")?));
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
            self.point(mesh, p, "output.points")?;
        }
        Ok((moments, edge_moments))
    }

    /// The size estimate of the model (see [`SizeEstimate`]), after every cheap check and
    /// without building the mesh: one element of the mesh's size is built and evaluated.
    pub fn estimate(&self, registry: &Registry) -> Result<SizeEstimate, SceneError> {
        if self.is_gmsh() {
            return self.estimate_gmsh(registry);
        }
        let v = self.validate(registry)?;
        self.estimate_validated(&v, registry)
    }

    fn estimate_validated(&self, v: &Validated, registry: &Registry) -> Result<SizeEstimate, SceneError> {
        let MeshShape {
            nx,
            ny,
            lx,
            ly,
            thickness,
            ..
        } = v.shape;
        let (ex, ey) = (lx / nx as f64, ly / ny as f64);
        let geometry = BilinearQuad {
            corners: [[0.0, 0.0], [ex, 0.0], [ex, ey], [0.0, ey]].map(|c| Vector3::new(c[0], c[1], 0.0)),
            half_thickness: 0.5 * thickness,
        };
        // On a curved surface: its first parameter cell.
        let patch = v.shape.surface.as_ref().map(|s| {
            let [[u0, _], [v0, _]] = s.parameters();
            SurfacePatch {
                surface: s,
                u: [u0, u0 + ex],
                v: [v0, v0 + ey],
                half_thickness: 0.5 * thickness,
            }
        });
        let reference = ReferenceElement {
            map: match &patch {
                Some(p) => p,
                None => &geometry,
            },
            material: v.material,
            section: v.section.as_ref(),
        };
        let t = Instant::now();
        let (element, bytes) =
            crate::alloc::measure_heap(|| v.variant.build(&reference, &v.options, registry));
        let build_seconds = t.elapsed().as_secs_f64();
        let element = element.or_else(|m| self.err(self.variant_span(), format!("element 0: {m}")))?;
        let n = element.n_dof();
        let q = element.reference_coordinates().to_vec();
        let (mut f, mut k) = (vec![0.0; n], vec![0.0; n * n]);
        let _ = element.force_and_tangent(&q, &mut f, &mut k);
        let t = Instant::now();
        let _ = element.force_and_tangent(&q, &mut f, &mut k);
        let assembly_seconds = t.elapsed().as_secs_f64();
        // The flat meshes of uniform thickness share congruent elements (see
        // `build_sharing`): one class on a uniform rectangle, at most one per area of the
        // four-area mesh.
        let shared_classes = (v.shape.surface.is_none() && v.taper.is_none())
            .then_some(if v.shape.aspect_ratio.is_some() { 4 } else { 1 });
        Ok(SizeEstimate::new(
            (nx, ny),
            v.variant.nodes(),
            v.variant.functionals().len(),
            n,
            bytes,
            shared_classes,
            (build_seconds, assembly_seconds),
        ))
    }

    /// Refuses an estimate above `limit` bytes, naming the mesh line and how to proceed.
    pub fn check_memory(&self, estimate: &SizeEstimate, limit: u64) -> Result<(), SceneError> {
        if estimate.total_bytes <= limit {
            return Ok(());
        }
        self.err(
            self.scene.mesh.nx.span(),
            format!(
                "mesh.nx = {}, mesh.ny = {}: the model is too large — estimated {} of memory, above the \
                 limit of {} (the available memory unless --max-memory is given); estimate: {estimate}. \
                 Use a coarser mesh, or raise the limit with --max-memory (e.g. --max-memory {}G) if the \
                 machine really has that much",
                self.scene.mesh.nx.get_ref(),
                self.scene.mesh.ny.get_ref(),
                format_bytes(estimate.total_bytes),
                format_bytes(limit),
                estimate.total_bytes.div_ceil(1 << 30),
            ),
        )
    }

    /// The analysis kind is known, and its own settings are valid (an eigen analysis needs
    /// a mass density; eigen settings only with `kind = "eigen"`).
    fn check_analysis_kind(&self, material: &Elastic) -> Result<(), SceneError> {
        let a = &self.scene.analysis;
        let kind = a.kind.get_ref().as_str();
        if !ANALYSIS_KINDS.contains(&kind) {
            return self.err(
                a.kind.span(),
                format!(
                    "analysis.kind = \"{kind}\": must be one of {}",
                    ANALYSIS_KINDS.map(|k| format!("\"{k}\"")).join(", ")
                ),
            );
        }
        if kind != "ale" && a.ale.is_some() {
            return self.err(
                a.kind.span(),
                format!("[analysis.ale] applies to kind = \"ale\" only (kind = \"{kind}\")"),
            );
        }
        if kind == "ale" {
            let Some(ale) = &a.ale else {
                return self.err(
                    a.kind.span(),
                    "analysis.kind = \"ale\" needs [analysis.ale] with columns, rows and [analysis.ale.integrator]",
                );
            };
            let g = &self.scene.geometry;
            if g.kind.get_ref() != "rectangle" {
                return self.err(
                    g.kind.span(),
                    "analysis.kind = \"ale\" needs geometry.kind = \"rectangle\"",
                );
            }
            let shape = self.mesh_shape()?;
            ale.validate(shape.nx, shape.ny, shape.lx, shape.ly)
                .or_else(|m| self.err(a.kind.span(), m))?;
            if material.density <= 0.0 {
                return self.err(
                    a.kind.span(),
                    "analysis.kind = \"ale\" needs the inertia: set material.density > 0",
                );
            }
        }
        if kind != "eigen" && (a.eigen.is_some() || a.prestress) {
            return self.err(
                a.kind.span(),
                format!("[analysis.eigen] and analysis.prestress apply to kind = \"eigen\" only (kind = \"{kind}\")"),
            );
        }
        let dynamic_fields = a.dynamic.is_some()
            || a.initial_state.is_some()
            || a.initial_velocity.is_some()
            || a.initial_spin.is_some()
            || a.load_history.is_some()
            || a.output_every.is_some();
        if kind != "dynamic" && dynamic_fields {
            return self.err(
                a.kind.span(),
                format!(
                    "[analysis.dynamic], initial_state, initial_velocity, initial_spin, load_history and \
                     output_every apply to kind = \"dynamic\" only (kind = \"{kind}\")"
                ),
            );
        }
        if kind == "dynamic" {
            if let Some(o) = &a.dynamic {
                o.validate()
                    .or_else(|m| self.err(a.kind.span(), format!("analysis.dynamic: {m}")))?;
            } else {
                return self.err(
                    a.kind.span(),
                    "analysis.kind = \"dynamic\" needs [analysis.dynamic] with time_step and end_time",
                );
            }
            for (field, value, allowed) in [
                ("initial_state", &a.initial_state, &["reference", "static"][..]),
                ("load_history", &a.load_history, &["constant", "ramp", "off"][..]),
            ] {
                if let Some(v) = value {
                    if !allowed.contains(&v.get_ref().as_str()) {
                        return self.err(
                            v.span(),
                            format!(
                                "analysis.{field} = \"{}\": must be one of {}",
                                v.get_ref(),
                                allowed.join(", ")
                            ),
                        );
                    }
                }
            }
            for (field, v) in [
                ("initial_velocity", a.initial_velocity),
                ("initial_spin", a.initial_spin),
            ] {
                if v.is_some_and(|x| x.iter().any(|c| !c.is_finite())) {
                    return self.err(a.kind.span(), format!("analysis.{field} is not finite"));
                }
            }
            if material.density <= 0.0 {
                return self.err(
                    a.kind.span(),
                    "analysis.kind = \"dynamic\" needs the mass matrix: set material.density > 0",
                );
            }
        }
        if kind == "eigen" {
            if let Some(o) = &a.eigen {
                o.validate()
                    .or_else(|m| self.err(a.kind.span(), format!("analysis.eigen: {m}")))?;
            }
            if material.density <= 0.0 {
                return self.err(
                    a.kind.span(),
                    "analysis.kind = \"eigen\" needs the mass matrix: set material.density > 0",
                );
            }
        }
        Ok(())
    }

    /// Load `i`, a moment at `node`: generalized forces on the node's slopes (those of the
    /// first element holding the node, `elements` listing each element's dofs and reference
    /// coordinates) at the current configuration, dead or follower
    /// ([`ancf_core::moments::NodalMoment`]).
    fn add_moment(
        &self,
        b: &mut ModelBuilder,
        mesh: &QuadMesh,
        elements: &[(&'static [ancf_core::interpolation::NodalDof], Vec<f64>)],
        i: usize,
        node: usize,
        moment: Vector3<f64>,
    ) -> Result<(), SceneError> {
        let span = self.scene.loads[i].kind.span();
        let Some(e) = (0..mesh.quads.len()).find(|&e| mesh.nodes_of(e).contains(&node)) else {
            return self.err(span, format!("load[{i}]: node {node} belongs to no element"));
        };
        let (dofs, q0) = &elements[e];
        let local = mesh.nodes_of(e).iter().position(|&n| n == node).unwrap_or(0);
        let slopes: Vec<(Functional, Vector3<f64>)> = dofs
            .iter()
            .enumerate()
            .filter(|(_, d)| d.node == local && d.functional.dx + d.functional.dy + d.functional.dz == 1)
            .map(|(k, d)| {
                (
                    d.functional,
                    Vector3::new(q0[3 * k], q0[3 * k + 1], q0[3 * k + 2]),
                )
            })
            .collect();
        let vectors: Vec<Vector3<f64>> = slopes.iter().map(|s| s.1).collect();
        let follower = self.scene.loads[i].follower.unwrap_or(false);
        let load = ancf_core::moments::NodalMoment::new(moment, follower, &vectors)
            .or_else(|m| self.err(span.clone(), format!("load[{i}] (moment): {m}")))?;
        b.add_configuration_load(slopes.iter().map(|(f, _)| (node, *f)).collect(), Box::new(load));
        Ok(())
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
/// The moments of a scene before the elements exist: `(load, node, moment)` at points and
/// `(load, element, edge, moment per length)` along edges.
type MomentLoads = (
    Vec<(usize, usize, Vector3<f64>)>,
    Vec<(usize, usize, Edge, Vector3<f64>)>,
);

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

/// A TOML or schema error in a user's words: type errors, bad values and duplicate keys
/// name the field (`mesh.nx: …`, `load[0].force: …`) and say what is expected
/// (`expected usize` → a whole number written without a decimal point).
fn parse_message(source: &str, offset: Option<usize>, message: &str) -> String {
    let mut m = message
        .replace(
            "expected usize",
            "expected a whole number ≥ 0 written without a decimal point (e.g. 4)",
        )
        .replace("expected f64", "expected a number")
        .replace("an array of length 3", "an array of length 3 ([x, y, z])");
    let names_a_field = ["invalid type", "invalid value", "invalid length", "duplicate key"]
        .iter()
        .any(|k| m.starts_with(k));
    if let Some(field) = offset.filter(|_| names_a_field).and_then(|o| field_at(source, o)) {
        if m == "duplicate key" {
            m = format!("{field} is given twice (remove one of the two)");
        } else {
            m = format!("{field}: {m}");
        }
    }
    m
}

/// The dotted name of the key on the line of `offset` (`mesh.nx`, `load[1].force`), or the
/// table a header line opens (`[mesh]` → `table [mesh]`).
fn field_at(source: &str, offset: usize) -> Option<String> {
    let offset = offset.min(source.len());
    let start = source[..offset].rfind('\n').map_or(0, |i| i + 1);
    let line = source[start..].lines().next().unwrap_or("").trim();
    if line.starts_with('[') {
        return Some(format!("table {}", line.split('#').next().unwrap_or(line).trim()));
    }
    let key = line.split('=').next()?.trim();
    if key.is_empty() || line == key {
        return None;
    }
    // The table the line belongs to: the last header above it, arrays of tables indexed.
    let mut table = String::new();
    let mut counts: BTreeMap<String, usize> = BTreeMap::new();
    for l in source[..start].lines().map(str::trim) {
        if let Some(name) = l.strip_prefix("[[").and_then(|r| r.split("]]").next()) {
            let name = name.trim().to_string();
            let k = counts.entry(name.clone()).or_insert(0);
            table = format!("{name}[{k}]");
            *k += 1;
        } else if let Some(name) = l.strip_prefix('[').and_then(|r| r.split(']').next()) {
            table = name.trim().to_string();
        }
    }
    Some(if table.is_empty() {
        key.to_string()
    } else {
        format!("{table}.{key}")
    })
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
    /// The curved reference surface (`None` for flat geometries); the mesh's node
    /// coordinates are then its parameters `(u, v)`.
    pub surface: Option<AnySurface>,
}

impl BuiltScene {
    /// The gaps between adjacent element edges for the coordinates `q`
    /// ([`ancf_core::gaps::edge_gaps`]; `samples` points per edge), measured against the
    /// true surface where the geometry is curved.
    pub fn edge_gaps(&self, q: &[f64], samples: usize) -> Vec<ancf_core::gaps::EdgeGap> {
        ancf_core::gaps::edge_gaps(&self.model, &self.mesh, q, self.surface.as_ref(), samples)
    }

    /// Named points of the mesh.
    pub fn points(&self) -> &BTreeMap<String, usize> {
        &self.mesh.points
    }
}
