//! Element variants selectable in scene files.

use ancf_core::element::Element;
use ancf_core::geometry::{nodal_coordinates, Geometry};
use ancf_core::interpolation::{Functional, Interpolation};
use ancf_core::material::Elastic;
use ancf_core::quadrature::RuleKind;
use ancf_elements::kirchhoff::CurvatureMeasure;
use ancf_elements::{thin_plate, Thin36C0, Thin36C1, Thin48C1, ThinPlateOptions};
use serde::{Deserialize, Serialize};

/// The element families a scene can use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Variant {
    Thin48C1,
    Thin36C1,
    Thin36C0,
}

/// Options of a variant (each family uses the ones that apply to it).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ElementOptions {
    pub membrane_rule: Option<RuleKind>,
    pub bending_rule: Option<RuleKind>,
    pub curvature: Option<CurvatureMeasure>,
}

impl Variant {
    pub const ALL: [Variant; 3] = [Variant::Thin48C1, Variant::Thin36C1, Variant::Thin36C0];

    pub fn name(&self) -> &'static str {
        match self {
            Variant::Thin48C1 => Thin48C1::NAME,
            Variant::Thin36C1 => Thin36C1::NAME,
            Variant::Thin36C0 => Thin36C0::NAME,
        }
    }

    pub fn parse(s: &str) -> Result<Self, String> {
        Self::ALL.iter().copied().find(|v| v.name() == s).ok_or_else(|| {
            format!(
                "unknown variant \"{s}\" (available: {})",
                Self::ALL.iter().map(|v| v.name()).collect::<Vec<_>>().join(", ")
            )
        })
    }

    /// The nodal coordinate kinds of the variant.
    pub fn functionals(&self) -> Vec<Functional> {
        let dofs = match self {
            Variant::Thin48C1 => Thin48C1::DOFS,
            Variant::Thin36C1 => Thin36C1::DOFS,
            Variant::Thin36C0 => Thin36C0::DOFS,
        };
        let mut v: Vec<Functional> = Vec::new();
        for d in dofs {
            if !v.contains(&d.functional) {
                v.push(d.functional);
            }
        }
        v
    }

    /// Whether neighbouring elements share in-plane slopes `r_x`, `r_y`.
    pub fn has_in_plane_slopes(&self) -> bool {
        self.functionals().iter().any(|f| f.dz == 0 && f.dx + f.dy > 0)
    }

    /// Reject options that do not apply.
    pub fn check_options(&self, o: &ElementOptions) -> Result<(), String> {
        for r in [o.membrane_rule, o.bending_rule].into_iter().flatten() {
            r.validate()?;
        }
        Ok(())
    }

    fn thin_options(o: &ElementOptions) -> ThinPlateOptions {
        let d = ThinPlateOptions::default();
        ThinPlateOptions {
            membrane_rule: o.membrane_rule.unwrap_or(d.membrane_rule),
            bending_rule: o.bending_rule.unwrap_or(d.bending_rule),
            curvature: o.curvature.unwrap_or(d.curvature),
        }
    }

    /// Build one element on a reference geometry with nominal length and width.
    pub fn build<G: Geometry>(
        &self,
        material: Elastic,
        thickness: f64,
        length: f64,
        width: f64,
        geometry: &G,
        options: &ElementOptions,
    ) -> Result<Box<dyn Element>, String> {
        let half = [0.5 * length, 0.5 * width, 0.5 * thickness];
        let o = Self::thin_options(options);
        Ok(match self {
            Variant::Thin48C1 => Box::new(thin_plate::<Thin48C1>(
                material,
                thickness,
                length,
                width,
                nodal_coordinates::<Thin48C1, _>(geometry, half),
                o,
            )?),
            Variant::Thin36C1 => Box::new(thin_plate::<Thin36C1>(
                material,
                thickness,
                length,
                width,
                nodal_coordinates::<Thin36C1, _>(geometry, half),
                o,
            )?),
            Variant::Thin36C0 => Box::new(thin_plate::<Thin36C0>(
                material,
                thickness,
                length,
                width,
                nodal_coordinates::<Thin36C0, _>(geometry, half),
                o,
            )?),
        })
    }
}
