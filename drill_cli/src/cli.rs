//! The command line's top level: the subcommands, each with the arguments of its module, and
//! the dispatch to them.

use crate::error::CliError;
use crate::map::map_cmd;
use crate::map_args::MapArgs;
use crate::params_cmd::{params_cmd, ParamsArgs};
use crate::programme::{programme_cmd, ProgrammeArgs};
use crate::run::{run_cmd, RunArgs};
use crate::scenario::{scenario_cmd, ScenarioArgs};
use crate::sweep::{sweep_cmd, SweepArgs};
use crate::tune::{tune_cmd, TuneArgs};
use clap::{Parser, Subcommand};

/// Headless drill-string simulator: the thesis's two-inertia model with a DC top drive.
#[derive(Debug, Parser)]
#[command(name = "drill_sim", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Simulate one run from rest and write its time series as CSV.
    Run(RunArgs),
    /// List every declared parameter with type, default, unit, range and description.
    Params(ParamsArgs),
    /// Run a scenario of thesis Table 3.2 by name (or `all`): CSV, PNG and metrics.
    Scenario(ScenarioArgs),
    /// Stick-slip map over setpoint x mu (or brake force) [x WOB]: CSV and PNG heatmap.
    Map(MapArgs),
    /// The rig's speed sweep (Table 4.4): speeds x {no brake, sudden, ramp brake}, one CSV row each.
    Sweep(SweepArgs),
    /// Design the gain schedule from the linearised string and check it by simulation.
    Tune(TuneArgs),
    /// Print the thesis's programme (Table 3.2's scenarios, Table 4.4's sweep defaults), as text or JSON.
    Programme(ProgrammeArgs),
}

pub fn run(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        Command::Run(a) => run_cmd(a),
        Command::Params(a) => params_cmd(a),
        Command::Scenario(a) => scenario_cmd(a),
        Command::Map(a) => map_cmd(a),
        Command::Sweep(a) => sweep_cmd(a),
        Command::Tune(a) => tune_cmd(a),
        Command::Programme(a) => programme_cmd(a),
    }
}
