//! The `drill_controller` node's parameters: the control stack's ([`ControllerParams`]) and
//! how the node runs.

use crate::control::ControllerParams;
use crate::declare_params;
use crate::params::{ParamSet, Range};

pub const NODE_NAME: &str = "drill_controller";

declare_params! {
    /// How the controller node runs.
    pub struct ControllerNodeParams {
        /// Params-file section whose plant parameters the loop's model uses.
        plant_node: String = "model.plant_node", default "drill_plant", unit "-", range Range::Any;
        /// Speed setpoint until one arrives on drill/speed_setpoint.
        setpoint: f64 = "node.initial_setpoint", default 0.0, unit "rad/s", range Range::Float { min: 0.0, max: 100.0 };
        /// Largest stamp gap taken as one control period; a longer gap (a paused or restarted plant) resets the loop.
        max_period: f64 = "node.max_period", default 0.5, unit "s", range Range::Float { min: 1e-4, max: 10.0 };
    }
}

pub const READ_ONLY: &[&str] = &["model.plant_node"];

pub fn param_set() -> ParamSet {
    let mut set = ControllerParams::param_set();
    set.extend(ControllerNodeParams::SPECS);
    set
}
