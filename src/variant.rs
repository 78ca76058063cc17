//! Element variants selectable in scene files.

use ancf_core::element::Element;
use ancf_core::geometry::{nodal_coordinates, Geometry};
use ancf_core::interpolation::{Functional, Interpolation};
use ancf_core::material::Elastic;
use ancf_core::quadrature::RuleKind;
use ancf_elements::continuum::{continuum, ContinuumLaw, ContinuumOptions, EasSpace};
use ancf_elements::kirchhoff::CurvatureMeasure;
use ancf_elements::shell::{shell, Remedy, ShellOptions};
use ancf_elements::{
    thin_plate, Shell4, Shell8, Shell8Q, Shell9, ShellFp48, Thin36C0, Thin36C1, Thin48C1, ThinPlateOptions,
};
use serde::{Deserialize, Serialize};

/// The element families a scene can use.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Variant {
    Thin48C1,
    Thin36C1,
    Thin36C0,
    /// Shear and thickness deformable shells (thesis Part III, eq. 16.44–17.55).
    Shell4,
    Shell8,
    Shell9,
    Shell8Q,
    /// Fully parameterized 4-node element, nodal `r, r_x, r_y, r_z` (thesis Section 4).
    Fp48,
}

/// The energy of a shell variant.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EnergyKind {
    /// The elastic midplane energy of thesis eq. 17.49.
    #[default]
    Midplane,
    /// The continuum-mechanics energy (Saint Venant–Kirchhoff or decoupled law).
    Continuum,
}

/// Options of a variant (each family uses the ones that apply to it).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ElementOptions {
    pub membrane_rule: Option<RuleKind>,
    pub bending_rule: Option<RuleKind>,
    pub curvature: Option<CurvatureMeasure>,
    /// Locking remedy of the shear deformable shells (thesis Table 3).
    pub remedy: Option<Remedy>,
    /// Assumed natural thickness strain of the shear deformable shells (thesis Section 19.3).
    pub thickness_ans: Option<bool>,
    /// Midplane or continuum energy of the shells.
    pub energy: Option<EnergyKind>,
    /// Continuum energy: material law, ANS shear, EAS space, Gauss rule.
    pub law: Option<ContinuumLaw>,
    pub ans_shear: Option<bool>,
    pub eas: Option<EasSpace>,
    pub rule: Option<[usize; 3]>,
}

impl Variant {
    pub const ALL: [Variant; 8] = [
        Variant::Thin48C1,
        Variant::Thin36C1,
        Variant::Thin36C0,
        Variant::Shell4,
        Variant::Shell8,
        Variant::Shell9,
        Variant::Shell8Q,
        Variant::Fp48,
    ];

    pub fn name(&self) -> &'static str {
        match self {
            Variant::Thin48C1 => Thin48C1::NAME,
            Variant::Thin36C1 => Thin36C1::NAME,
            Variant::Thin36C0 => Thin36C0::NAME,
            Variant::Shell4 => Shell4::NAME,
            Variant::Shell8 => Shell8::NAME,
            Variant::Shell9 => Shell9::NAME,
            Variant::Shell8Q => Shell8Q::NAME,
            Variant::Fp48 => ShellFp48::NAME,
        }
    }

    /// Whether the variant is a shear deformable shell (nodal `r, r_z`).
    pub fn is_shell(&self) -> bool {
        matches!(
            self,
            Variant::Shell4 | Variant::Shell8 | Variant::Shell9 | Variant::Shell8Q | Variant::Fp48
        )
    }

    /// Nodes per element (4 corner nodes, 8 with midsides, 9 with the centre).
    pub fn nodes_per_element(&self) -> usize {
        match self {
            Variant::Shell8 | Variant::Shell8Q => 8,
            Variant::Shell9 => 9,
            _ => 4,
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
            Variant::Shell4 => Shell4::DOFS,
            Variant::Shell8 => Shell8::DOFS,
            Variant::Shell9 => Shell9::DOFS,
            Variant::Shell8Q => Shell8Q::DOFS,
            Variant::Fp48 => ShellFp48::DOFS,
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
        if self.is_shell() {
            if o.membrane_rule.is_some() || o.bending_rule.is_some() || o.curvature.is_some() {
                return Err(format!(
                    "membrane_rule, bending_rule and curvature apply to the thin elements; {} takes remedy",
                    self.name()
                ));
            }
            if matches!(o.remedy, Some(Remedy::AnsShear | Remedy::AnsShearFull))
                && !matches!(self, Variant::Shell8 | Variant::Shell9)
            {
                return Err(format!(
                    "remedy \"ans-shear\" (MITC8, thesis eq. 18.56, or MITC9) applies to shell8 and shell9, not {}",
                    self.name()
                ));
            }
            let continuum = o.energy == Some(EnergyKind::Continuum);
            if continuum && o.remedy.is_some() {
                return Err(
                    "remedy applies to the midplane energy; the continuum energy takes ans_shear, thickness_ans \
                     and eas"
                        .into(),
                );
            }
            if !continuum && (o.law.is_some() || o.ans_shear.is_some() || o.eas.is_some() || o.rule.is_some())
            {
                return Err("law, ans_shear, eas and rule apply to energy = \"continuum\"".into());
            }
        } else if o.remedy.is_some()
            || o.thickness_ans.is_some()
            || o.energy.is_some()
            || o.law.is_some()
            || o.ans_shear.is_some()
            || o.eas.is_some()
            || o.rule.is_some()
        {
            return Err(format!(
                "remedy, thickness_ans, energy, law, ans_shear, eas and rule apply to the shell variants, not {}",
                self.name()
            ));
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
        let so = ShellOptions {
            remedy: options.remedy.unwrap_or_default(),
            thickness_ans: options.thickness_ans.unwrap_or(false),
        };
        let co = ContinuumOptions {
            law: options.law.unwrap_or_default(),
            ans_shear: options.ans_shear.unwrap_or(false),
            thickness_ans: options.thickness_ans.unwrap_or(false),
            eas: options.eas.unwrap_or_default(),
            rule: options.rule,
        };
        let energy = options.energy.unwrap_or_default();
        macro_rules! shell_variant {
            ($i:ty) => {
                match energy {
                    EnergyKind::Midplane => Box::new(shell::<$i>(
                        material,
                        thickness,
                        length,
                        width,
                        nodal_coordinates::<$i, _>(geometry, half),
                        so,
                    )?),
                    EnergyKind::Continuum => continuum::<$i>(
                        material,
                        thickness,
                        length,
                        width,
                        nodal_coordinates::<$i, _>(geometry, half),
                        co,
                    )?,
                }
            };
        }
        Ok(match self {
            Variant::Shell4 => shell_variant!(Shell4),
            Variant::Shell8 => shell_variant!(Shell8),
            Variant::Shell9 => shell_variant!(Shell9),
            Variant::Shell8Q => shell_variant!(Shell8Q),
            Variant::Fp48 => shell_variant!(ShellFp48),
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
