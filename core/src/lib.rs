//! `ancf-core`: interpolation, quadrature, AD energies, the `Element` trait and assembly.
//!
//! See the crate README and `../shared/DESIGN.md` for the architecture: energies are
//! written once over dual numbers ([`density::Density`]), the fast path differentiates
//! them over a few kinematic invariants ([`invariant`]) and accumulates forces and exact
//! tangents with the Kronecker structure of the interpolation ([`term`]), and the oracle
//! ([`oracle`]) differentiates the same energy over all element coordinates.
// Every public item is documented (and `clippy -D warnings` keeps it so).
#![warn(missing_docs)]
pub mod arguments;
pub mod compose;
pub mod congruence;
pub mod constraint;
pub mod density;
pub mod eas;
pub mod element;
pub mod frame;
pub mod gaps;
pub mod geometry;
pub mod interpolation;
pub mod invariant;
pub mod isoparametric;
pub mod kernels;
pub mod lagrangian;
pub mod laminate;
pub mod lanes;
pub mod linalg;
pub mod load;
pub mod local_supports;
pub mod material;
pub mod mesh;
pub mod model;
pub mod moments;
pub mod options;
pub mod oracle;
pub mod point;
pub mod quadratic;
pub mod quadrature;
pub mod scalar;
pub mod scratch;
pub mod smalldual;
pub mod stress;
pub mod surfaces;
pub mod system;
pub mod term;

pub use nalgebra;
pub use num_dual;
