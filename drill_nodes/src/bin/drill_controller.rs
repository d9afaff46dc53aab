//! `drill_controller`: see [`drill_ros::controller_node`]. `drill_controller --ros-args --params-file FILE ...`.

use std::process::ExitCode;

fn main() -> ExitCode {
    match drill_ros::controller_node::run(std::env::args().skip(1)) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("drill_controller: error: {e}");
            ExitCode::from(2)
        }
    }
}
