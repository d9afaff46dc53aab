//! The `drill_sim` command line: argument definitions and one module per subcommand.

mod args;
mod map;
mod model;
mod params_cmd;
mod plot;
mod run;
mod scenario;
mod sweep;
mod tune;

pub use args::{Cli, Command, ControllerArgs, ModelArgs};
pub use map::MapArgs;
pub use model::{Model, CONTROLLER_NODE, PLANT_NODE};
pub use scenario::ScenarioArgs;
pub use sweep::SweepArgs;

use drill_core::params::ParamsFileError;
use drill_core::sim::SimError;
use thiserror::Error;

#[derive(Debug, Error)]
pub enum CliError {
    /// A bad flag value: exit status 2, like clap's own usage errors.
    #[error("{0}")]
    Usage(String),
    #[error(transparent)]
    ParamsFile(#[from] ParamsFileError),
    #[error(transparent)]
    Sim(#[from] SimError),
    #[error("{0}")]
    Io(String),
}

impl From<drill_core::nodes::ModelError> for CliError {
    fn from(e: drill_core::nodes::ModelError) -> Self {
        match e {
            drill_core::nodes::ModelError::Param(m) => CliError::Usage(m),
            drill_core::nodes::ModelError::ParamsFile(f) => CliError::ParamsFile(f),
        }
    }
}

impl CliError {
    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::Usage(_) | CliError::ParamsFile(_) => 2,
            CliError::Sim(_) | CliError::Io(_) => 1,
        }
    }
}

pub fn run(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        Command::Run(a) => run::run_cmd(a),
        Command::Params(a) => params_cmd::params_cmd(a),
        Command::Scenario(a) => scenario::scenario_cmd(a),
        Command::Map(a) => map::map_cmd(a),
        Command::Sweep(a) => sweep::sweep_cmd(a),
        Command::Tune(a) => tune::tune_cmd(a),
    }
}
