//! `drill_sim`: the headless simulator. Batch work without DDS.

use clap::Parser;
use drill_cli::Cli;
use std::process::ExitCode;

fn main() -> ExitCode {
    // Piped into `head`, a Unix tool ends quietly when the reader goes; Rust ignores SIGPIPE and
    // would panic on the next print instead.
    // SAFETY: restoring a signal's default disposition before any thread starts.
    #[cfg(unix)]
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    // clap exits with status 2 on unknown flags and unparsable values, naming the flag.
    let args = Cli::parse();
    match drill_cli::run(args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("drill_sim: error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}
