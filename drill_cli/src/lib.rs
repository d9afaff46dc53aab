//! The `drill_sim` command line: the top level (`cli`), the arguments the subcommands share
//! (`args`, `validators`), and one module per subcommand with its own arguments.

mod args;
mod cli;
mod error;
mod jobs;
mod map;
mod map_args;
mod model;
mod params_cmd;
mod plot;
mod programme;
mod run;
mod scenario;
mod sweep;
mod tune;
mod validators;
mod well_map;

pub use args::{ControllerArgs, ModelArgs};
pub use cli::{run, Cli, Command};
pub use error::CliError;
pub use map_args::MapArgs;
pub use model::{Model, CONTROLLER_NODE, PLANT_NODE};
pub use programme::ProgrammeArgs;
pub use scenario::ScenarioArgs;
pub use sweep::SweepArgs;
