//! `ancf-elements`: the element families of the thesis, each a short declaration.
//!
//! * [`interpolations`]: the declared interpolations (thesis Sections 5, 8);
//! * [`kirchhoff`]: the Kirchhoff plate energy (eq. 6.18–6.21);
//! * [`plate`]: thin plate elements built from them;
//! * [`shell`]: shear and thickness deformable shell elements (eq. 17.49–17.55, Section 18);
//! * [`continuum`]: the continuum-mechanics energy (Saint Venant–Kirchhoff, ANS, EAS).
// Every public item is documented; `cargo doc` warns about any that is not. (Under
// `cargo check`/`clippy -D warnings` too once the items still undocumented in the files
// of the registry work are: then this becomes `#![warn(missing_docs)]`.)
#![cfg_attr(doc, warn(missing_docs))]
pub mod continuum;
pub mod guide;
pub mod interpolations;
pub mod kirchhoff;
pub mod plate;
pub mod shell;

pub use interpolations::{Shell4, Shell8, Shell8Q, Shell9, ShellFp48, Thin36C0, Thin36C1, Thin48C1};
pub use plate::{thin_plate, ThinPlate, ThinPlateOptions};
pub use shell::{shell, Remedy, Shell, ShellModel, ShellOptions};
