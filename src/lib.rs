//! `ancf`: shell and plate finite elements based on the absolute nodal coordinate
//! formulation (ANCF), after Hyldahl (2015), "Rectangular shell elements based on the
//! absolute nodal coordinate formulation".
//!
//! This facade re-exports the library crates and holds what the command-line tool needs:
//! scene files ([`scene`]), element variants ([`variant`]).
pub mod output;
pub mod run;
pub mod scene;
pub mod study;
pub mod variant;

pub use ancf_core as core;
pub use ancf_elements as elements;
pub use ancf_solvers as solvers;
