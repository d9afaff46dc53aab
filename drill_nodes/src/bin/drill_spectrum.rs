//! `drill_spectrum`: see [`drill_ros::spectrum_node`]. `drill_spectrum --ros-args --params-file FILE ...`.

use std::process::ExitCode;

fn main() -> ExitCode {
    match drill_ros::spectrum_node::run(std::env::args().skip(1)) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("drill_spectrum: error: {e}");
            ExitCode::from(2)
        }
    }
}
