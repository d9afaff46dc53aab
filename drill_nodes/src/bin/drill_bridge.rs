//! `drill_bridge`: see [`drill_bridge`]. `drill_bridge --ros-args --params-file FILE ...`.

#[cfg(not(feature = "bridge"))]
compile_error!("drill_bridge needs drill_nodes' `bridge` feature (on by default)");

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
