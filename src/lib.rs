//! `ancf`: shell and plate finite elements based on the absolute nodal coordinate
//! formulation (ANCF), after Hyldahl (2015), "Rectangular shell elements based on the
//! absolute nodal coordinate formulation".
//!
//! This facade re-exports the library crates and holds what the command-line tool needs:
//! scene files ([`scene`]) with the element variants of the registry
//! ([`ancf_elements::registry`]), runs, studies and output.
pub mod ale_run;
pub mod alloc;
pub mod factor_bench;
pub mod gmsh;
pub mod modal;
pub mod output;
pub mod reference;
pub mod run;
pub mod scene;
pub mod size;
pub mod stress_output;
pub mod study;
pub mod transient;

pub use ancf_core as core;
pub use ancf_elements as elements;
pub use ancf_solvers as solvers;
