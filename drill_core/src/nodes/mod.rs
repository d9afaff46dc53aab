//! Every node's parameter declarations, so that the CLI, the tests and the ROS shell read one
//! declaration of each (`drill_sim params` lists them; the nodes serve them).

pub mod controller;
mod model;
pub mod plant;
pub mod spectrum;

pub use model::{Model, ModelError};

/// The nodes whose sections a params file has, in the order `drill_sim params` lists them.
pub fn all() -> [(&'static str, crate::params::ParamSet); 3] {
    [
        (plant::NODE_NAME, plant::param_set()),
        (controller::NODE_NAME, controller::param_set()),
        (spectrum::NODE_NAME, spectrum::param_set()),
    ]
}
