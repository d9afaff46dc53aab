//! The `drill_sim` command line: argument definitions and what each subcommand does.

mod args;
mod commands;

pub use args::Cli;
pub use commands::{run, CliError};
