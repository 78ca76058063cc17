//! Output of simulation results: ParaView meshes, SVG plots and result tables.
//!
//! * [`vtu`] writes VTK XML unstructured grids (`.vtu`) of resampled shell
//!   elements, plus `.pvd` collections for time series.
//! * [`plot`] writes SVG line plots (linear or logarithmic axes) for benchmark
//!   documents; it needs no system fonts.
//! * [`table`] builds Markdown and CSV tables and formats numbers for them.
//!
//! Nothing in this module panics on bad input: inconsistent data is reported
//! as an error naming the offending array, series or field.

pub mod plot;
pub mod table;
pub mod vtu;
