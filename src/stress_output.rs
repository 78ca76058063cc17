//! Strain and stress output of a run: the scene's `[output] fields` turned into a recovery
//! request ([`ancf_core::stress`]), the recovery of every element, the VTU arrays and the
//! `result.json` summary (maxima with their location). Nothing is recovered unless a
//! stress field is requested.
//!
//! VTU arrays (point data resampled on the element patches like the displacements, by the
//! Lagrange polynomial through the in-plane Gauss points, [`extrapolate`]; cell data the
//! mean over the element's in-plane points):
//!
//! * `green_lagrange_<station>`, `pk2_<station>`, `cauchy_<station>`: six components in
//!   ParaView's symmetric-tensor order `XX, YY, ZZ, XY, YZ, XZ`, in the local frame of the
//!   reference (`e₁` along the element's `x` lines, `e₃` the normal; the global axes for a
//!   flat mesh in the `xy`-plane);
//! * `von_mises_<station>` (of the Cauchy stress), `energy_density_<station>` (per unit
//!   reference volume): scalars;
//! * `section_N` (`N₁₁, N₂₂, N₁₂`), `section_M` (`M₁₁, M₂₂, M₁₂`), `section_Q` (`Q₁, Q₂`),
//!   per unit reference length.
//!
//! `<station>` is `top`, `middle`, `bottom` (the requested `surfaces`) and, with
//! `layers = true`, `layer0`, `layer1`, … (the middle of each layer, from the bottom).

use crate::output::vtu::VtuGrid;
use ancf_core::model::Model;
use ancf_core::stress::{extrapolate, ElementRecovery, MaterialPoint, RecoveryRequest, Surface, Voigt};
use rayon::prelude::*;
use serde::Serialize;
use std::collections::BTreeMap;

/// The section of `docs/scenes.md` on the strain and stress output.
pub const REFERENCE: &str = "### Strain and stress fields

`fields` names what a static or linear run writes besides the displacements; nothing else is computed \
(a run without strain or stress fields never enters the recovery). Example (`scenes/cantilever-strip-stress.toml`):

```toml
[output]
fields = [\"displacement\", \"green_lagrange\", \"pk2\", \"cauchy\", \"von_mises\", \"section_forces\", \"energy_density\"]
surfaces = [\"top\", \"middle\", \"bottom\"]
layers = true
```

Values are recovered at the element's in-plane Gauss points and at each station through the thickness: the \
`surfaces` (`ζ = −1, 0, 1`; at an interface the layer below) and, with `layers = true`, the middle of each layer \
(`layer0` at the bottom). The strain is the one the element's energy is written in, from the same arguments the \
energy is evaluated on, and the stress is conjugate to it, `S = ∂ψ/∂E` by AD of the same density \
(`ancf_core::stress`):

| energy | Green–Lagrange strain reported | second Piola–Kirchhoff stress |
|---|---|---|
| thin plate (Kirchhoff, eq. 6.18–6.21) | `E_αβ(z) = ε_αβ − z κ_αβ`, `z = ζ h/2`; `E₃₃ = −ν/(1−ν)(E₁₁+E₂₂)` | plane stress, `S_i3 = 0` |
| midplane shell (eq. 17.49–17.54) | `E_αβ(z) = E_αβ − z K_αβ`, `2E_α3 = γ_α`, `E₃₃ = ε_zz`; with `ans-shear` the MITC shear, with `thickness_ans` the assumed `ε_zz` | plane stress in the layer, `S_α3 = G (5/6) γ_α`, `S₃₃ = E ε_zz` (the decoupled law of eq. 17.55) |
| continuum | the local strain of the 3-D field at the station, with the ANS tyings and the enhanced strains `G α` (condensed `α`) of the options | the law of each layer (SVK, decoupled, orthotropic) |

Reduced-integration remedies change the quadrature, not the strain field. Tensors are in the local frame of the \
reference (`e₁` along the element's `x` lines, `e₃` the normal: the global axes for a flat mesh in the \
`xy`-plane). The Cauchy stress is `σ = F S Fᵀ / det F` with the deformation gradient of the element's position \
field (for thin plates of the midsurface with the unit normal as director); von Mises is of `σ`. Section forces \
per unit reference length are `N_αβ = ∫ S_αβ dz`, `M_αβ = ∫ z S_αβ dz`, `Q_α = ∫ S_α3 dz` (three Gauss points \
per layer; `Q = 0` for thin plates, whose energy has no transverse shear strain). The energy density is per unit \
reference volume.

The `.vtu` gets point data resampled on each element patch like the displacements (the Lagrange polynomial \
through the in-plane Gauss points) and cell data (the element's mean): `green_lagrange_<station>`, \
`pk2_<station>`, `cauchy_<station>` (six components in ParaView's symmetric-tensor order `XX, YY, ZZ, XY, YZ, \
XZ`), `von_mises_<station>`, `energy_density_<station>`, `section_N` (`N₁₁, N₂₂, N₁₂`), `section_M` and \
`section_Q` (`Q₁, Q₂`). `result.json` gets a `stress` section: the maximum of each field (largest absolute \
component for tensors) with its element, `(ξ, η, ζ)`, station, layer and reference position.
";

/// The names `[output] fields` accepts.
pub const FIELDS: [&str; 7] = [
    "displacement",
    "green_lagrange",
    "pk2",
    "cauchy",
    "von_mises",
    "section_forces",
    "energy_density",
];

/// A material-point field of the output.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum PointField {
    /// Green–Lagrange strain.
    GreenLagrange,
    /// Second Piola–Kirchhoff stress.
    Pk2,
    /// Cauchy stress.
    Cauchy,
    /// Von Mises stress (of the Cauchy stress).
    VonMises,
    /// Strain energy per unit reference volume.
    EnergyDensity,
}

impl PointField {
    /// The name in scenes and VTU arrays.
    pub fn name(self) -> &'static str {
        match self {
            Self::GreenLagrange => "green_lagrange",
            Self::Pk2 => "pk2",
            Self::Cauchy => "cauchy",
            Self::VonMises => "von_mises",
            Self::EnergyDensity => "energy_density",
        }
    }

    fn parse(s: &str) -> Option<Self> {
        [
            Self::GreenLagrange,
            Self::Pk2,
            Self::Cauchy,
            Self::VonMises,
            Self::EnergyDensity,
        ]
        .into_iter()
        .find(|f| f.name() == s)
    }

    /// The value at a material point: a tensor (six components, module order) or a scalar.
    fn value(self, p: &MaterialPoint) -> Vec<f64> {
        match self {
            Self::GreenLagrange => p.green_lagrange.to_vec(),
            Self::Pk2 => p.pk2.to_vec(),
            Self::Cauchy => p.cauchy().to_vec(),
            Self::VonMises => vec![p.von_mises()],
            Self::EnergyDensity => vec![p.energy_density],
        }
    }
}

/// The stress output a scene requests.
#[derive(Clone, Debug, PartialEq)]
pub struct StressRequest {
    /// The material-point fields, in a fixed order.
    pub fields: Vec<PointField>,
    /// Whether section forces are written.
    pub section_forces: bool,
    /// What the elements recover.
    pub recovery: RecoveryRequest,
}

impl StressRequest {
    /// The request of `[output] fields`, `surfaces` and `layers`; `None` when no strain or
    /// stress field is requested (only `displacement`). An unknown name is an error listing
    /// the known ones.
    pub fn from_output(fields: &[String], surfaces: &[String], layers: bool) -> Result<Option<Self>, String> {
        let mut point_fields = Vec::new();
        let mut section_forces = false;
        for f in fields {
            match f.as_str() {
                "displacement" => {}
                "section_forces" => section_forces = true,
                other => match PointField::parse(other) {
                    Some(p) => point_fields.push(p),
                    None => {
                        return Err(format!(
                            "output.fields: unknown field \"{other}\"; the fields are {}",
                            FIELDS.join(", ")
                        ))
                    }
                },
            }
        }
        point_fields.sort();
        point_fields.dedup();
        let mut stations = Vec::new();
        for s in surfaces {
            let s = Surface::parse(s).map_err(|e| format!("output.surfaces: {e}"))?;
            if !stations.contains(&s) {
                stations.push(s);
            }
        }
        if !point_fields.is_empty() && stations.is_empty() && !layers {
            return Err(
                "output.surfaces is empty and output.layers is false: the strain and stress fields need at \
                 least one station through the thickness"
                    .into(),
            );
        }
        if point_fields.is_empty() && !section_forces {
            return Ok(None);
        }
        Ok(Some(Self {
            recovery: RecoveryRequest {
                surfaces: if point_fields.is_empty() {
                    Vec::new()
                } else {
                    stations
                },
                layers: layers && !point_fields.is_empty(),
                section_forces,
            },
            fields: point_fields,
            section_forces,
        }))
    }
}

/// Recover every element of the model at the coordinates `q`; an element that does not
/// support recovery, or fails, is an error naming it.
pub fn recover_model(
    model: &Model,
    q: &[f64],
    request: &RecoveryRequest,
) -> Result<Vec<ElementRecovery>, String> {
    (0..model.n_elements())
        .into_par_iter()
        .map(|e| {
            let el = model.element(e);
            let qe = model.element_coordinates(e, q);
            match el.recover(&qe, request) {
                None => Err(format!(
                    "element {e} ({}) does not support strain and stress recovery",
                    el.name()
                )),
                Some(r) => r.map_err(|err| format!("element {e}: {err}")),
            }
        })
        .collect()
}

/// A maximum of a field with its location.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Extreme {
    /// The largest value (for tensors and section forces, of the largest absolute
    /// component, with its sign).
    pub value: f64,
    /// The component (`11`, `22`, `33`, `12`, `13`, `23`; `N11` …; empty for scalars).
    pub component: String,
    /// The element.
    pub element: usize,
    /// Reference coordinates `(ξ, η, ζ)` in the element.
    pub xi: [f64; 3],
    /// `top`, `middle`, `bottom`, `layer<k>`, or `section` for section forces.
    pub station: String,
    /// The layer of the point.
    pub layer: usize,
    /// The point in the reference configuration (for section forces, that of the first
    /// material point recovered at the same in-plane point; null if none was).
    pub reference_position: [f64; 3],
}

/// The `stress` section of `result.json`.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct StressSummary {
    /// How to read the numbers.
    pub note: String,
    /// The through-thickness stations recovered.
    pub stations: Vec<String>,
    /// Material points recovered (in-plane Gauss points × stations × elements).
    pub material_points: usize,
    /// The maximum of each requested field.
    pub maxima: BTreeMap<String, Extreme>,
    /// Seconds spent recovering.
    pub seconds: f64,
}

const TENSOR_COMPONENTS: [&str; 6] = ["11", "22", "33", "12", "13", "23"];
const SECTION_COMPONENTS: [&str; 8] = ["N11", "N22", "N12", "M11", "M22", "M12", "Q1", "Q2"];

/// The maxima of the requested fields.
pub fn summarize(request: &StressRequest, recoveries: &[ElementRecovery], seconds: f64) -> StressSummary {
    let mut maxima: BTreeMap<String, Extreme> = BTreeMap::new();
    let mut offer = |name: &str, value: f64, component: &str, at: Extreme| {
        let better = match maxima.get(name) {
            None => true,
            Some(m) => value.abs() > m.value.abs(),
        };
        if better {
            maxima.insert(
                name.to_string(),
                Extreme {
                    value,
                    component: component.to_string(),
                    ..at
                },
            );
        }
    };
    for (e, r) in recoveries.iter().enumerate() {
        for p in &r.points {
            let at = Extreme {
                value: 0.0,
                component: String::new(),
                element: e,
                xi: p.xi,
                station: p.station.label(),
                layer: p.layer,
                reference_position: p.reference_position,
            };
            for f in &request.fields {
                let v = f.value(p);
                let (k, x) =
                    v.iter().enumerate().fold(
                        (0, 0.0f64),
                        |(kb, b), (k, &x)| if x.abs() > b.abs() { (k, x) } else { (kb, b) },
                    );
                let component = if v.len() == 6 { TENSOR_COMPONENTS[k] } else { "" };
                offer(f.name(), x, component, at.clone());
            }
        }
        for (p, s) in r.inplane.iter().zip(&r.sections) {
            let c = s.components();
            let (k, x) =
                c.iter().enumerate().fold(
                    (0, 0.0f64),
                    |(kb, b), (k, &x)| if x.abs() > b.abs() { (k, x) } else { (kb, b) },
                );
            let at = Extreme {
                value: 0.0,
                component: String::new(),
                element: e,
                xi: [p[0], p[1], 0.0],
                station: "section".into(),
                layer: 0,
                reference_position: [f64::NAN; 3],
            };
            offer("section_forces", x, SECTION_COMPONENTS[k], at);
        }
    }
    // The reference position of a section-force maximum: that of a material point at the
    // same in-plane point (written as null when no station was recovered).
    if let Some(m) = maxima.get_mut("section_forces") {
        let r = &recoveries[m.element];
        if let Some(p) = r.points.iter().find(|p| p.xi[0] == m.xi[0] && p.xi[1] == m.xi[1]) {
            m.reference_position = p.reference_position;
        }
    }
    StressSummary {
        note: "tensors in the local frame of the reference (e1 along the element's x lines, e3 the normal; \
               the global axes for a flat mesh in the xy-plane), Pa and scene units; maxima of the largest \
               absolute component at the in-plane Gauss points and stations; von Mises of the Cauchy stress; \
               section forces per unit reference length"
            .into(),
        stations: recoveries
            .first()
            .map(|r| r.stations.iter().map(|s| s.label()).collect())
            .unwrap_or_default(),
        material_points: recoveries.iter().map(|r| r.points.len()).sum(),
        maxima,
        seconds,
    }
}

/// ParaView's symmetric-tensor order `XX, YY, ZZ, XY, YZ, XZ` of a module-order tensor.
fn paraview_order(t: &Voigt) -> [f64; 6] {
    [t[0], t[1], t[2], t[3], t[5], t[4]]
}

/// One output channel of an element: name, components and the values at its in-plane
/// points (point-major).
struct Channel {
    name: String,
    ncomp: usize,
    values: Vec<Vec<f64>>,
}

fn channels(request: &StressRequest, r: &ElementRecovery) -> Vec<Channel> {
    let mut out = Vec::new();
    for (s, station) in r.stations.iter().enumerate() {
        for f in &request.fields {
            let values: Vec<Vec<f64>> = (0..r.inplane.len())
                .map(|p| {
                    let v = f.value(r.point(p, s));
                    if v.len() == 6 {
                        paraview_order(&[v[0], v[1], v[2], v[3], v[4], v[5]]).to_vec()
                    } else {
                        v
                    }
                })
                .collect();
            out.push(Channel {
                name: format!("{}_{}", f.name(), station.label()),
                ncomp: values.first().map_or(1, |v| v.len()),
                values,
            });
        }
    }
    if request.section_forces {
        for (name, range) in [("section_N", 0..3), ("section_M", 3..6), ("section_Q", 6..8)] {
            out.push(Channel {
                name: name.into(),
                ncomp: range.len(),
                values: r
                    .sections
                    .iter()
                    .map(|s| s.components()[range.clone()].to_vec())
                    .collect(),
            });
        }
    }
    out
}

/// Add the requested arrays to a grid of [`crate::run::deformed_grid`] (`m` cells per
/// element edge, the elements' patches in order): point data resampled on each patch, cell
/// data the element means.
pub fn add_to_grid(grid: &mut VtuGrid, request: &StressRequest, recoveries: &[ElementRecovery], m: usize) {
    let cells = m * m;
    let mut point_arrays: Vec<(String, usize, Vec<f64>)> = Vec::new();
    let mut cell_arrays: Vec<(String, usize, Vec<f64>)> = Vec::new();
    for r in recoveries {
        let chans = channels(request, r);
        if point_arrays.is_empty() {
            for c in &chans {
                point_arrays.push((c.name.clone(), c.ncomp, Vec::new()));
                cell_arrays.push((c.name.clone(), c.ncomp, Vec::new()));
            }
        }
        for ((c, pa), ca) in chans.iter().zip(&mut point_arrays).zip(&mut cell_arrays) {
            let per_component: Vec<Vec<f64>> = (0..c.ncomp)
                .map(|k| c.values.iter().map(|v| v[k]).collect())
                .collect();
            for j in 0..=m {
                for i in 0..=m {
                    let at = [-1.0 + 2.0 * i as f64 / m as f64, -1.0 + 2.0 * j as f64 / m as f64];
                    for comp in &per_component {
                        pa.2.push(extrapolate(&r.inplane, comp, at));
                    }
                }
            }
            let mean: Vec<f64> = per_component
                .iter()
                .map(|comp| comp.iter().sum::<f64>() / comp.len().max(1) as f64)
                .collect();
            for _ in 0..cells {
                ca.2.extend_from_slice(&mean);
            }
        }
    }
    grid.point_arrays.extend(point_arrays);
    grid.cell_arrays.extend(cell_arrays);
}

/// The recovery a run's scene requests, at the solution `q`: the summary goes to
/// `result.stress` (a failure to a warning of kind `output`); returns the request and the
/// element recoveries for the VTU. `None` — and nothing computed — when the scene requests
/// no strain or stress field.
pub fn recover_requested(
    file: &crate::scene::SceneFile,
    built: &crate::scene::BuiltScene,
    q: &[f64],
    result: &mut crate::run::RunResult,
) -> Option<(StressRequest, Vec<ElementRecovery>)> {
    let request = match file.scene.output.stress_request() {
        Ok(Some(r)) => r,
        Ok(None) => return None,
        Err(e) => {
            result.warnings.push(crate::run::RunWarning {
                kind: "output".into(),
                message: e,
            });
            return None;
        }
    };
    let t = std::time::Instant::now();
    match recover_model(&built.model, q, &request.recovery) {
        Ok(recoveries) => {
            result.stress = Some(summarize(&request, &recoveries, t.elapsed().as_secs_f64()));
            Some((request, recoveries))
        }
        Err(e) => {
            result.warnings.push(crate::run::RunWarning {
                kind: "output".into(),
                message: format!("strain and stress recovery: {e}"),
            });
            None
        }
    }
}

/// The `.vtu` grid of a static or linear run: the deformed shape of
/// [`crate::run::deformed_grid`] (`m` cells per element edge) with the requested strain and
/// stress arrays ([`add_to_grid`]) when `stress` holds a recovery.
pub fn output_grid(
    built: &crate::scene::BuiltScene,
    q: &[f64],
    m: usize,
    stress: Option<&(StressRequest, Vec<ElementRecovery>)>,
) -> VtuGrid {
    let mut grid = crate::run::deformed_grid(built, q, m);
    if let Some((request, recoveries)) = stress {
        add_to_grid(&mut grid, request, recoveries, m);
    }
    grid
}
