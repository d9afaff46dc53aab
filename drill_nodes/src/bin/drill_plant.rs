//! `drill_plant`: see [`drill_ros::plant_node`]. `drill_plant --ros-args --params-file FILE ...`.

use std::process::ExitCode;

fn main() -> ExitCode {
    match drill_ros::plant_node::run(std::env::args().skip(1)) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("drill_plant: error: {e}");
            ExitCode::from(2)
        }
    }
}
