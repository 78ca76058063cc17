//! The variant registry: the one place that enumerates element variants.
//!
//! A *variant* is a declared interpolation ([`crate::interpolations`]) paired with a
//! [`Family`] — the energies, locking remedies and options that apply to a kind of
//! interpolation (thin Kirchhoff plates, shear and thickness deformable shells). It is
//! registered once, by one line:
//!
//! ```
//! use ancf_elements::registry::{Registry, ShellFamily};
//! use ancf_elements::Shell8;
//!
//! let mut registry = Registry::new();
//! registry.register::<Shell8, ShellFamily>().unwrap();
//! let v = registry.get("shell8").unwrap();
//! assert_eq!(v.nodes().len(), 8); // the layout is the declaration's `nodes`
//! assert_eq!(v.family(), "shell");
//! ```
//!
//! Everything else reads the registry: scene files (the `[element]` section is parsed into
//! the family's own options type), the structured meshers (node layouts from
//! [`Variant::nodes`]), `ancf variants`, `ancf init`, the scene reference `docs/scenes.md`
//! and the property-test harness. A user crate adds its own interpolation, density, family
//! or enhanced-strain space ([`Registry::register_eas`]) the same way, without editing
//! this workspace.
//!
//! Options cross the type-erased boundary as `serde_json::Value` (what a scene's TOML table
//! or a solver crate's `json!` literal becomes); each family parses them with
//! `deny_unknown_fields`, so an unknown or misplaced option names itself and the options the
//! family has.

use crate::continuum::EasSpace;
use ancf_core::element::Element;
use ancf_core::geometry::{apply_functionals, apply_functionals_node_local, extents, ReferenceMap};
use ancf_core::interpolation::{Functional, Interpolation, NodalDof};
use ancf_core::laminate::Section;
use ancf_core::material::Elastic;
use ancf_core::options::{Documented, FieldDoc};
use serde::de::DeserializeOwned;
use serde::Serialize;
use std::any::Any;
use std::fmt;
use std::marker::PhantomData;
use std::sync::Arc;

pub use crate::families::{EnergyKind, ShellElementOptions, ShellFamily, ThinPlateFamily};

/// What goes wrong when looking up, configuring or building a registered variant.
#[derive(Clone, Debug, PartialEq)]
pub enum RegistryError {
    /// No variant of that name.
    UnknownVariant {
        /// The requested name.
        name: String,
        /// The registered names.
        available: Vec<String>,
    },
    /// A variant or EAS space of that name is registered already.
    Duplicate {
        /// The name.
        name: String,
    },
    /// The interpolation does not fit the family (e.g. a thin family without slopes).
    Incompatible {
        /// The variant.
        variant: String,
        /// Why.
        reason: String,
    },
    /// The options do not parse or do not apply.
    Options {
        /// The variant.
        variant: String,
        /// The option's key path (`""` for the whole table).
        key: String,
        /// What is wrong, with the options the family has where that helps.
        message: String,
    },
    /// The element cannot be built on this reference (degenerate geometry, bad material).
    Build {
        /// The variant.
        variant: String,
        /// Why.
        message: String,
    },
}

impl fmt::Display for RegistryError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::UnknownVariant { name, available } => {
                write!(
                    f,
                    "unknown variant \"{name}\" (available: {})",
                    available.join(", ")
                )
            }
            Self::Duplicate { name } => write!(f, "\"{name}\" is registered already"),
            Self::Incompatible { variant, reason } => write!(f, "{variant}: {reason}"),
            Self::Options {
                variant,
                key,
                message,
            } if key.is_empty() => write!(f, "{variant}: {message}"),
            Self::Options {
                variant,
                key,
                message,
            } => write!(f, "{variant}: option {key}: {message}"),
            Self::Build { variant, message } => write!(f, "{variant}: {message}"),
        }
    }
}

impl std::error::Error for RegistryError {}

/// The reference an element is built on: its geometry map (which gives the reference
/// coordinates *and* the nominal sizes, [`extents`]) and its material.
#[derive(Clone, Copy)]
pub struct ReferenceElement<'a> {
    /// The map of the reference cell `(ξ, η, ζ) ∈ [-1, 1]³` to space.
    pub map: &'a dyn ReferenceMap,
    /// The material.
    pub material: Elastic,
    /// A layered section of orthotropic layers instead of the isotropic `material` (which
    /// then only gives the mass density); the continuum energy takes it, the other energies
    /// refuse it.
    pub section: Option<&'a Section>,
}

impl ReferenceElement<'_> {
    /// `(L, W, h)` and the reference coordinates `q₀` of interpolation `I` on the map: the
    /// declared functionals applied to the map with the slopes scaled by the half extents.
    pub fn coordinates<I: Interpolation>(&self) -> ([f64; 3], Vec<f64>) {
        let size = extents(self.map);
        let half = size.map(|s| 0.5 * s);
        (size, apply_functionals(self.map, I::DOFS, I::NODES, half))
    }

    /// [`ReferenceElement::coordinates`] with the in-plane slopes of each node scaled by the
    /// lengths of the parameter lines through it ([`apply_functionals_node_local`]): the
    /// physical slopes along a curved surface, shared by neighbours on a uniform parameter
    /// mesh; identical to [`ReferenceElement::coordinates`] on rectangles.
    pub fn coordinates_node_local<I: Interpolation>(&self) -> ([f64; 3], Vec<f64>) {
        let size = extents(self.map);
        let half = size.map(|s| 0.5 * s);
        (
            size,
            apply_functionals_node_local(self.map, I::DOFS, I::NODES, half),
        )
    }
}

/// A family of element formulations: the energies, remedies and options that apply to every
/// interpolation of one kind. Implement it to add a family; [`Registry::register`] pairs it
/// with interpolations.
pub trait Family: Send + Sync + 'static {
    /// The family's name (`"thin-plate"`, `"shell"`).
    const NAME: &'static str;
    /// One line: what the family is and its thesis section.
    const DESCRIPTION: &'static str;
    /// The options a scene's `[element]` section may set (besides `variant`): serde with
    /// `deny_unknown_fields` and `#[serde(default)]`, documented field by field.
    type Options: Serialize
        + DeserializeOwned
        + Default
        + Clone
        + fmt::Debug
        + Documented
        + Send
        + Sync
        + 'static;
    /// Whether interpolation `I` can carry this family's energies.
    fn accepts<I: Interpolation>() -> Result<(), String>;
    /// Check options that parse but do not apply to `I` (before any element is built).
    fn validate<I: Interpolation>(options: &Self::Options, registry: &Registry) -> Result<(), String>;
    /// Build one element of interpolation `I`.
    fn build<I: Interpolation>(
        reference: &ReferenceElement<'_>,
        options: &Self::Options,
        registry: &Registry,
    ) -> Result<Box<dyn Element>, String>;
}

/// Options parsed and validated for one variant ([`Variant::parse_options`]).
pub struct ParsedOptions {
    variant: &'static str,
    value: Box<dyn Any + Send + Sync>,
    json: serde_json::Value,
}

impl ParsedOptions {
    /// The options with every default filled in, as JSON.
    pub fn to_json(&self) -> &serde_json::Value {
        &self.json
    }
}

impl fmt::Debug for ParsedOptions {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "ParsedOptions({}: {})", self.variant, self.json)
    }
}

/// A registered variant behind `dyn`: what scenes, meshers, the CLI and the test harness
/// need to know of it.
pub trait Variant: Send + Sync {
    /// The name in scene files.
    fn name(&self) -> &'static str;
    /// One line: the interpolation and its reference (its declaration's doc comment).
    fn description(&self) -> &'static str;
    /// The family's name.
    fn family(&self) -> &'static str;
    /// The family's description.
    fn family_description(&self) -> &'static str;
    /// The nodal degrees of freedom of the interpolation.
    fn dofs(&self) -> &'static [NodalDof];
    /// The node layout: the declared reference coordinates of the nodes, in order.
    fn nodes(&self) -> &'static [[f64; 3]];
    /// The family's documented options.
    fn option_fields(&self) -> &'static [FieldDoc];
    /// The default options as JSON (every field).
    fn default_options(&self) -> serde_json::Value;
    /// Parse and validate options (`null` or `{}` for the defaults).
    fn parse_options(
        &self,
        options: serde_json::Value,
        registry: &Registry,
    ) -> Result<ParsedOptions, RegistryError>;
    /// Build one element on a reference.
    fn build(
        &self,
        reference: &ReferenceElement<'_>,
        options: &ParsedOptions,
        registry: &Registry,
    ) -> Result<Box<dyn Element>, RegistryError>;

    /// The distinct nodal functionals (`r`, `r_x`, `r_z`, …) in declaration order.
    fn functionals(&self) -> Vec<Functional> {
        let mut v: Vec<Functional> = Vec::new();
        for d in self.dofs() {
            if !v.contains(&d.functional) {
                v.push(d.functional);
            }
        }
        v
    }

    /// Whether neighbouring elements share in-plane slopes `r_x`, `r_y` (which needs
    /// axis-aligned rectangular elements unless the slopes are transformed).
    fn has_in_plane_slopes(&self) -> bool {
        self.functionals().iter().any(|f| f.dz == 0 && f.dx + f.dy > 0)
    }
}

/// The registry entry of interpolation `I` in family `F`.
struct Entry<I, F>(PhantomData<fn() -> (I, F)>);

impl<I: Interpolation, F: Family> Entry<I, F> {
    fn options<'a>(&self, options: &'a ParsedOptions) -> Result<&'a F::Options, RegistryError> {
        options
            .value
            .downcast_ref()
            .ok_or_else(|| RegistryError::Options {
                variant: I::NAME.into(),
                key: String::new(),
                message: format!(
                    "options parsed for {} cannot configure {}",
                    options.variant,
                    I::NAME
                ),
            })
    }
}

impl<I: Interpolation, F: Family> Variant for Entry<I, F> {
    fn name(&self) -> &'static str {
        I::NAME
    }
    fn description(&self) -> &'static str {
        I::DESCRIPTION
    }
    fn family(&self) -> &'static str {
        F::NAME
    }
    fn family_description(&self) -> &'static str {
        F::DESCRIPTION
    }
    fn dofs(&self) -> &'static [NodalDof] {
        I::DOFS
    }
    fn nodes(&self) -> &'static [[f64; 3]] {
        I::NODES
    }
    fn option_fields(&self) -> &'static [FieldDoc] {
        <F::Options as Documented>::FIELDS
    }
    fn default_options(&self) -> serde_json::Value {
        serde_json::to_value(F::Options::default()).unwrap_or(serde_json::Value::Null)
    }
    fn parse_options(
        &self,
        options: serde_json::Value,
        registry: &Registry,
    ) -> Result<ParsedOptions, RegistryError> {
        let options = match options {
            serde_json::Value::Null => serde_json::Value::Object(Default::default()),
            v => v,
        };
        let parsed: F::Options = serde_path_to_error::deserialize(options).map_err(|e| {
            let key = e.path().to_string();
            let message = e.inner().to_string();
            let fields: Vec<&str> = self.option_fields().iter().map(|f| f.key).collect();
            RegistryError::Options {
                variant: I::NAME.into(),
                key: if key == "." { String::new() } else { key },
                message: format!(
                    "{message} (the {} family's options: {})",
                    F::NAME,
                    fields.join(", ")
                ),
            }
        })?;
        F::validate::<I>(&parsed, registry).map_err(|message| RegistryError::Options {
            variant: I::NAME.into(),
            key: String::new(),
            message,
        })?;
        let json = serde_json::to_value(&parsed).unwrap_or(serde_json::Value::Null);
        Ok(ParsedOptions {
            variant: I::NAME,
            value: Box::new(parsed),
            json,
        })
    }
    fn build(
        &self,
        reference: &ReferenceElement<'_>,
        options: &ParsedOptions,
        registry: &Registry,
    ) -> Result<Box<dyn Element>, RegistryError> {
        F::build::<I>(reference, self.options(options)?, registry).map_err(|message| RegistryError::Build {
            variant: I::NAME.into(),
            message,
        })
    }
}

/// Variants and enhanced-strain spaces by name.
#[derive(Clone, Default)]
pub struct Registry {
    variants: Vec<Arc<dyn Variant>>,
    eas: Vec<EasSpace>,
}

impl fmt::Debug for Registry {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Registry")
            .field(
                "variants",
                &self.variants.iter().map(|v| v.name()).collect::<Vec<_>>(),
            )
            .field("eas", &self.eas.iter().map(|s| s.name).collect::<Vec<_>>())
            .finish()
    }
}

impl Registry {
    /// An empty registry (no variants, only the EAS space `none`).
    pub fn new() -> Self {
        Self {
            variants: Vec::new(),
            eas: vec![EasSpace::NONE],
        }
    }

    /// The variants and EAS spaces of the thesis that this crate declares.
    pub fn standard() -> Self {
        use crate::interpolations::*;
        let mut r = Self::new();
        let registered = (|| -> Result<(), RegistryError> {
            r.register::<Thin48C1, ThinPlateFamily>()?;
            r.register::<Thin36C1, ThinPlateFamily>()?;
            r.register::<Thin36C0, ThinPlateFamily>()?;
            r.register::<Shell4, ShellFamily>()?;
            r.register::<Shell8, ShellFamily>()?;
            r.register::<Shell9, ShellFamily>()?;
            r.register::<Shell12, ShellFamily>()?;
            r.register::<Shell16, ShellFamily>()?;
            r.register::<Shell8Q, ShellFamily>()?;
            r.register::<ShellFp48, ShellFamily>()?;
            for s in &EasSpace::STANDARD[1..] {
                r.register_eas(*s)?;
            }
            Ok(())
        })();
        // The standard names are distinct and every standard pairing is accepted (unit test).
        registered.expect("the standard registry is consistent");
        r
    }

    /// Register interpolation `I` in family `F` under `I::NAME`.
    pub fn register<I: Interpolation, F: Family>(&mut self) -> Result<&mut Self, RegistryError> {
        if self.variants.iter().any(|v| v.name() == I::NAME) {
            return Err(RegistryError::Duplicate { name: I::NAME.into() });
        }
        F::accepts::<I>().map_err(|reason| RegistryError::Incompatible {
            variant: I::NAME.into(),
            reason,
        })?;
        self.variants.push(Arc::new(Entry::<I, F>(PhantomData)));
        Ok(self)
    }

    /// Register an enhanced-strain space under its name (it must satisfy the patch
    /// condition eq. 18.60).
    pub fn register_eas(&mut self, space: EasSpace) -> Result<&mut Self, RegistryError> {
        if self.eas.iter().any(|s| s.name == space.name) {
            return Err(RegistryError::Duplicate {
                name: space.name.into(),
            });
        }
        let residual = space.patch_condition_residual();
        if residual > 1e-14 {
            return Err(RegistryError::Incompatible {
                variant: space.name.into(),
                reason: format!(
                    "the EAS space violates the patch condition ∫ M̂ dV = 0 (eq. 18.60): {residual:.3e}"
                ),
            });
        }
        self.eas.push(space);
        Ok(self)
    }

    /// The variant of a name.
    pub fn get(&self, name: &str) -> Result<&dyn Variant, RegistryError> {
        self.variants
            .iter()
            .find(|v| v.name() == name)
            .map(|v| v.as_ref())
            .ok_or_else(|| RegistryError::UnknownVariant {
                name: name.into(),
                available: self.names().map(str::to_string).collect(),
            })
    }

    /// The variant of a name, shared (for holding beside what was built from it).
    pub fn get_shared(&self, name: &str) -> Result<Arc<dyn Variant>, RegistryError> {
        self.get(name)?;
        Ok(self
            .variants
            .iter()
            .find(|v| v.name() == name)
            .cloned()
            .expect("found above"))
    }

    /// Every variant, in registration order.
    pub fn variants(&self) -> impl Iterator<Item = &dyn Variant> {
        self.variants.iter().map(|v| v.as_ref())
    }

    /// Every variant's name, in registration order.
    pub fn names(&self) -> impl Iterator<Item = &'static str> + '_ {
        self.variants.iter().map(|v| v.name())
    }

    /// The enhanced-strain space of a name.
    pub fn eas_space(&self, name: &str) -> Result<EasSpace, String> {
        self.eas.iter().find(|s| s.name == name).copied().ok_or_else(|| {
            format!(
                "unknown EAS space \"{name}\" (available: {})",
                self.eas.iter().map(|s| s.name).collect::<Vec<_>>().join(", ")
            )
        })
    }

    /// Every registered enhanced-strain space.
    pub fn eas_spaces(&self) -> &[EasSpace] {
        &self.eas
    }

    /// Build one element of a variant by name and options (JSON, e.g. from a scene's
    /// `[element]` table or a `serde_json::json!` literal).
    pub fn build(
        &self,
        name: &str,
        options: serde_json::Value,
        reference: &ReferenceElement<'_>,
    ) -> Result<Box<dyn Element>, RegistryError> {
        let v = self.get(name)?;
        let parsed = v.parse_options(options, self)?;
        v.build(reference, &parsed, self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ancf_core::geometry::BilinearQuad;

    #[test]
    fn standard_names_are_the_declared_ones() {
        let r = Registry::standard();
        let names: Vec<_> = r.names().collect();
        assert_eq!(
            names,
            [
                "thin48-c1",
                "thin36-c1",
                "thin36-c0",
                "shell4",
                "shell8",
                "shell9",
                "shell12",
                "shell16",
                "shell8q",
                "fp48"
            ]
        );
        for v in r.variants() {
            assert!(!v.description().is_empty(), "{} has no description", v.name());
        }
    }

    #[test]
    fn unknown_and_misplaced_options_name_themselves() {
        let r = Registry::standard();
        let e = r
            .get("shell8")
            .unwrap()
            .parse_options(serde_json::json!({"membrane_rule": {"gauss": 2}}), &r);
        let msg = e.unwrap_err().to_string();
        assert!(msg.contains("membrane_rule") && msg.contains("remedy"), "{msg}");
        let e = r
            .get("shell4")
            .unwrap()
            .parse_options(serde_json::json!({"remedy": "ans-shear"}), &r);
        assert!(e.unwrap_err().to_string().contains("ans-shear"));
        let e = r
            .get("shell8")
            .unwrap()
            .parse_options(serde_json::json!({"remedy": 3}), &r);
        assert!(
            matches!(e, Err(RegistryError::Options { ref key, .. }) if key == "remedy"),
            "{e:?}"
        );
        assert!(matches!(
            r.get("shell7"),
            Err(RegistryError::UnknownVariant { .. })
        ));
        let mut r2 = Registry::standard();
        assert!(matches!(
            r2.register::<crate::Shell8, ShellFamily>(),
            Err(RegistryError::Duplicate { .. })
        ));
        assert!(matches!(
            r2.register::<crate::Shell8, ThinPlateFamily>(),
            Err(RegistryError::Duplicate { .. })
        ));
    }

    #[test]
    fn builds_by_name_with_the_sizes_from_the_map() {
        let r = Registry::standard();
        let map = BilinearQuad::rectangle(2.0, 0.5, 0.01);
        let reference = ReferenceElement {
            map: &map,
            material: Elastic::new(1e7, 0.3, 0.0).unwrap(),
            section: None,
        };
        for v in r.variants() {
            let e = r.build(v.name(), serde_json::Value::Null, &reference).unwrap();
            assert_eq!(e.half_extents(), [1.0, 0.25, 0.005], "{}", v.name());
            assert_eq!(e.n_nodes(), v.nodes().len());
        }
    }
}
