//! The model from the command line: `--params FILE` and `-p NAME=VALUE` as the core's
//! [`Model`] loads them, and the controller flags shared by every subcommand that simulates.

use crate::args::{ControllerArgs, ModelArgs};
use crate::error::CliError;

pub use drill_core::nodes::controller::NODE_NAME as CONTROLLER_NODE;
pub use drill_core::nodes::plant::NODE_NAME as PLANT_NODE;
pub use drill_core::nodes::Model;

/// Defaults, then each params file's sections for each node in order, then the `-p` overrides.
pub fn load(m: &ModelArgs) -> Result<Model, CliError> {
    Ok(Model::load_files(&m.params, &m.param, "--param")?)
}

/// Applies `--controller`, `--wob-regulation` and `--observer`.
pub fn apply_controller_args(model: &mut Model, c: &ControllerArgs) -> Result<(), CliError> {
    Ok(c.choice().apply(model)?)
}
