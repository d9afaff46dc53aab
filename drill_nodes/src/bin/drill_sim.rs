//! `drill_sim`: the headless simulator. Batch work without DDS.

use clap::Parser;
use drill_core::cli::{self, Cli};
use std::process::ExitCode;

fn main() -> ExitCode {
    // clap exits with status 2 on unknown flags and unparsable values, naming the flag.
    let args = Cli::parse();
    match cli::run(args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("drill_sim: error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
