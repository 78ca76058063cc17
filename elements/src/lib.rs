//! `ancf-elements`: the element families of the thesis, each a short declaration.
//!
//! * [`interpolations`]: the declared interpolations (thesis Sections 5, 8);
//! * [`kirchhoff`]: the Kirchhoff plate energy (eq. 6.18–6.21);
//! * [`plate`]: thin plate elements built from them;
//! * [`shell`](mod@shell): shear and thickness deformable shell elements (eq. 17.49–17.55, Section 18);
//! * [`continuum`]: the continuum-mechanics energy (Saint Venant–Kirchhoff, ANS, EAS);
//! * [`families`]: the thin-plate and shell families as registry entries;
//! * [`registry`]: the variant registry, the one place that enumerates variants;
//! * [`guide`]: declaring an interpolation, a density and a term, checked by the oracle.
// Every public item is documented; `cargo doc` warns about any that is not.
#![warn(missing_docs)]
pub mod ale;
pub mod continuum;
pub mod families;
pub mod guide;
pub mod interpolations;
pub mod kirchhoff;
pub mod plate;
pub mod registry;
pub mod shell;

pub use interpolations::{
    Shell12, Shell16, Shell4, Shell8, Shell8Q, Shell9, ShellFp48, Thin36C0, Thin36C1, Thin48C1,
};
pub use plate::{thin_plate, thin_plate_on_strips, Kinematics, ThinPlate, ThinPlateOptions};
pub use registry::{Registry, Variant};
pub use shell::{shell, Remedy, Shell, ShellModel, ShellOptions};

#[cfg(test)]
mod composition_tests;
