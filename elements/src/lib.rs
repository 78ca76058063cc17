//! `ancf-elements`: the element families of the thesis, each a short declaration.
//!
//! * [`interpolations`]: the declared interpolations (thesis Sections 5, 8);
//! * [`kirchhoff`]: the Kirchhoff plate energy (eq. 6.18–6.21);
//! * [`plate`]: thin plate elements built from them.
pub mod interpolations;
pub mod kirchhoff;
pub mod plate;

pub use interpolations::{Thin36C0, Thin36C1, Thin48C1};
pub use plate::{thin_plate, ThinPlate, ThinPlateOptions};
