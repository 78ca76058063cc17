//! The element families of the thesis as registry [`Family`]s: the thin Kirchhoff plates
//! (Part II) and the shear and thickness deformable shells (Part III) with the midplane or
//! the continuum energy.

use crate::continuum::{continuum, ContinuumLaw, ContinuumOptions};
use crate::plate::{thin_plate_on_strips, Kinematics, ThinPlateOptions};
use crate::registry::{Family, ReferenceElement, Registry};
use crate::shell::{shell, Remedy, ShellOptions};
use ancf_core::element::Element;
use ancf_core::geometry::StripLengths;
use ancf_core::interpolation::Interpolation;
use serde::{Deserialize, Serialize};

/// The refusal of a layered section by an energy without through-thickness quadrature.
const LAYERED_NEEDS_CONTINUUM: &str =
    "layered sections ([[material.layer]]) need the continuum energy (shell family, energy = \"continuum\"): \
     the thin-plate and midplane energies integrate the thickness in closed form for one isotropic layer";

/// The refusal of a variable thickness by an energy that takes the thickness as a constant.
const TAPER_NEEDS_CONTINUUM: &str =
    "a variable thickness (geometry.thickness_east) needs the continuum energy (shell family, energy = \
     \"continuum\"), whose nodal transverse slopes carry the thickness";

/// Thin gradient-deficient plates: nodal positions and in-plane slopes, the Kirchhoff
/// energy of thesis eq. 6.18–6.21.
#[derive(Clone, Copy, Debug, Default)]
pub struct ThinPlateFamily;

impl Family for ThinPlateFamily {
    const NAME: &'static str = "thin-plate";
    const DESCRIPTION: &'static str =
        "thin Kirchhoff plate: membrane Green-Lagrange strains and curvatures from second derivatives \
         (thesis eq. 6.18-6.21)";
    type Options = ThinPlateOptions;

    fn accepts<I: Interpolation>() -> Result<(), String> {
        if I::DOFS.iter().any(|d| d.functional.dz > 0) || I::MONOMIALS.iter().any(|m| m[2] > 0) {
            return Err("a thin Kirchhoff plate has no through-thickness field (no r_z)".into());
        }
        Ok(())
    }

    fn validate<I: Interpolation>(options: &ThinPlateOptions, _: &Registry) -> Result<(), String> {
        options.membrane_rule.validate()?;
        options.bending_rule.validate()
    }

    fn build<I: Interpolation>(
        reference: &ReferenceElement<'_>,
        options: &ThinPlateOptions,
        _: &Registry,
    ) -> Result<Box<dyn Element>, String> {
        if reference.section.is_some() {
            return Err(LAYERED_NEEDS_CONTINUUM.into());
        }
        if reference.map.varies_in_thickness() {
            return Err(TAPER_NEEDS_CONTINUUM.into());
        }
        // Nodal slopes along the element's parameter lines (unit tangents on a curved map):
        // the same at a node shared by curved neighbours, whatever their nominal sizes.
        let ([l, w, h], q0) = reference.coordinates_node_local::<I>();
        let strips = match options.kinematics {
            Kinematics::Standard => None,
            Kinematics::ElementSpecific => Some(StripLengths::of(reference.map)),
        };
        Ok(Box::new(thin_plate_on_strips::<I>(
            reference.material,
            h,
            l,
            w,
            q0,
            *options,
            strips,
        )?))
    }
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

/// Options of the shear and thickness deformable shells.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize, ancf_derive::Documented)]
#[serde(deny_unknown_fields, default)]
pub struct ShellElementOptions {
    /// Energy: `midplane` (thesis eq. 17.49, the default) or `continuum` (Green–Lagrange
    /// strain of the 3-D field, through-thickness quadrature).
    pub energy: EnergyKind,
    /// Midplane energy: the locking remedy of thesis Table 3, `unmodified` (default),
    /// `ri-membrane`, `ri-membrane-shear`, `ans-shear` (MITC8 for 8-node, MITC9 for 9-node
    /// elements, thesis eq. 18.56) or `ans-shear-full` (the same tying with the full
    /// membrane rule).
    pub remedy: Option<Remedy>,
    /// Assumed natural thickness strain (thesis Section 19.3): `r_z·r_z` sampled at the
    /// nodes (default `false`); both energies.
    pub thickness_ans: bool,
    /// Continuum energy: the material law, `svk` (Saint Venant–Kirchhoff, default) or
    /// `decoupled` (plane stress + `Gκ` shear + `E` thickness, point by point).
    pub law: Option<ContinuumLaw>,
    /// Continuum energy: assumed natural transverse shear strains (Dvorkin–Bathe for
    /// 4-node, MITC8 for 8-node, MITC9 for 9-node elements; default `false`).
    pub ans_shear: Option<bool>,
    /// Continuum energy: the enhanced-strain space by name (`none` by default; the
    /// registry's spaces, e.g. `thickness-linear`, `yamashita5`, `solid-shell9`).
    pub eas: Option<String>,
    /// Continuum energy: Gauss points per direction `[nξ, nη, nζ]` (default: in-plane the
    /// element's degree + 1, 2 through the thickness).
    pub rule: Option<[usize; 3]>,
}

impl ShellElementOptions {
    /// The midplane options (`None` for the continuum energy).
    pub fn midplane(&self) -> Option<ShellOptions> {
        (self.energy == EnergyKind::Midplane).then(|| ShellOptions {
            remedy: self.remedy.unwrap_or_default(),
            thickness_ans: self.thickness_ans,
        })
    }

    /// The continuum options with the EAS space looked up in `registry` (`None` for the
    /// midplane energy).
    pub fn continuum(&self, registry: &Registry) -> Result<Option<ContinuumOptions>, String> {
        if self.energy != EnergyKind::Continuum {
            return Ok(None);
        }
        Ok(Some(ContinuumOptions {
            law: self.law.unwrap_or_default(),
            ans_shear: self.ans_shear.unwrap_or(false),
            thickness_ans: self.thickness_ans,
            eas: match &self.eas {
                Some(name) => registry.eas_space(name)?,
                None => Default::default(),
            },
            rule: self.rule,
        }))
    }
}

/// Shear and thickness deformable shells: nodal positions and transverse slopes `r_z`
/// (and `r_zz`, or in-plane slopes for the fully parameterized element), the elastic
/// midplane energy (thesis eq. 17.49–17.55, remedies of Table 3) or the continuum energy
/// (ANS, EAS, Section 18).
#[derive(Clone, Copy, Debug, Default)]
pub struct ShellFamily;

impl Family for ShellFamily {
    const NAME: &'static str = "shell";
    const DESCRIPTION: &'static str =
        "shear and thickness deformable shell: midplane energy (thesis eq. 17.49-17.55, remedies of \
         Table 3) or continuum energy (ANS, EAS, Section 18)";
    type Options = ShellElementOptions;

    fn accepts<I: Interpolation>() -> Result<(), String> {
        if !I::DOFS.iter().any(|d| d.functional.dz == 1) {
            return Err("a shear deformable shell needs transverse slopes r_z".into());
        }
        Ok(())
    }

    fn validate<I: Interpolation>(o: &ShellElementOptions, registry: &Registry) -> Result<(), String> {
        match o.energy {
            EnergyKind::Midplane => {
                if o.law.is_some() || o.ans_shear.is_some() || o.eas.is_some() || o.rule.is_some() {
                    return Err("law, ans_shear, eas and rule apply to energy = \"continuum\"".into());
                }
                if matches!(o.remedy, Some(Remedy::AnsShear | Remedy::AnsShearFull))
                    && crate::shell::ShearTyingScheme::for_nodes(I::N_NODES).is_none()
                {
                    return Err(format!(
                        "remedy \"ans-shear\" (MITC8, thesis eq. 18.56, or MITC9) applies to the 8- and 9-node \
                         elements, not {} ({} nodes)",
                        I::NAME,
                        I::N_NODES
                    ));
                }
            }
            EnergyKind::Continuum => {
                if o.remedy.is_some() {
                    return Err(
                        "remedy applies to the midplane energy; the continuum energy takes ans_shear, \
                                thickness_ans and eas"
                            .into(),
                    );
                }
                o.continuum(registry)?;
                if o.ans_shear == Some(true) && ![4, 8, 9].contains(&I::N_NODES) {
                    return Err(format!(
                        "ans_shear is defined for 4-node (Dvorkin–Bathe), 8-node (MITC8) and 9-node (MITC9) \
                         elements, not {} ({} nodes)",
                        I::NAME,
                        I::N_NODES
                    ));
                }
            }
        }
        Ok(())
    }

    fn build<I: Interpolation>(
        reference: &ReferenceElement<'_>,
        options: &ShellElementOptions,
        registry: &Registry,
    ) -> Result<Box<dyn Element>, String> {
        let ([l, w, h], q0) = reference.coordinates::<I>();
        let m = reference.material;
        match (options.midplane(), options.continuum(registry)?) {
            (Some(_), _) if reference.section.is_some() => Err(LAYERED_NEEDS_CONTINUUM.into()),
            (Some(_), _) if reference.map.varies_in_thickness() => Err(TAPER_NEEDS_CONTINUUM.into()),
            (Some(so), _) => Ok(Box::new(shell::<I>(m, h, l, w, q0, so)?)),
            (None, Some(co)) => match reference.section {
                Some(section) => continuum::<I>(section, h, l, w, q0, co),
                None => continuum::<I>(m, h, l, w, q0, co),
            },
            (None, None) => unreachable!("the energy is midplane or continuum"),
        }
    }
}
