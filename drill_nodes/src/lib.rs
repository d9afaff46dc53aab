//! `drill_core`: the pure core of the drill-string product.
//!
//! The model, friction laws, integrators, controllers and spectra live here as plain Rust with
//! no DDS, so they are deterministic, unit-tested and fast; the ROS nodes and `drill_sim` are
//! thin shells around them.

pub mod bag;
pub mod cli;
pub mod control;
pub mod integrate;
pub mod model;
pub mod params;
pub mod ros;
pub mod safety;
pub mod sim;
pub mod spectra;
