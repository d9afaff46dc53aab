//! `drill_core`: the pure core of the drill-string suite.
//!
//! The model, friction laws, integrators, controllers, safety supervisor, simulation (runs,
//! recording, metrics, scenarios, maps, sweeps, tuning) and spectra, and every node's parameter
//! declarations, as plain Rust: no DDS, command line or plotting, so they are deterministic,
//! unit-tested and fast. The ROS nodes (`drill_ros`), `drill_sim` (`drill_cli`) and the bag
//! tools (`drill_bag`) are thin shells around it.

pub mod control;
pub mod identify;
pub mod integrate;
pub mod measure;
pub mod model;
pub mod nodes;
pub mod params;
pub mod safety;
pub mod sim;
pub mod spectra;
