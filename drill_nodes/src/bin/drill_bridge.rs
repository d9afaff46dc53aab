//! `drill_bridge`: see [`drill_bridge`]. `drill_bridge --ros-args --params-file FILE ...`.

use std::process::ExitCode;

fn main() -> ExitCode {
    match drill_bridge::run(std::env::args().skip(1)) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("drill_bridge: error: {e}");
            ExitCode::from(2)
        }
    }
}
