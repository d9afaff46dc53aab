//! The `drill_plant` node's parameters: the physics ([`PlantParams`]), the machine limits
//! ([`Limits`]) and how the node runs.

use crate::declare_params;
use crate::model::{
    string_model_is_consistent, IntegratorKind, PlantParams, StringModel, StringParams,
};
use crate::params::{ParamSet, Range};
use crate::safety::Limits;

pub const NODE_NAME: &str = "drill_plant";

declare_params! {
    /// How the plant node runs (the physics is in [`PlantParams`]).
    pub struct PlantNodeParams {
        /// Rate of /joint_states and the drill topics.
        publish_rate: f64 = "node.publish_rate", default 100.0, unit "Hz", range Range::Float { min: 1.0, max: 10000.0 };
        /// Simulated seconds per wall second; above 1 the graph runs on sim time (/clock).
        real_time_factor: f64 = "node.real_time_factor", default 1.0, unit "-", range Range::Float { min: 0.01, max: 1000.0 };
        /// Publish /clock (rosgraph_msgs/Clock) with the simulated time.
        publish_clock: bool = "node.publish_clock", default false, unit "-", range Range::Any;
        /// Wait after each publish for the controller's answer before simulating on (deterministic at any real-time factor and machine load); off = free-running like a rig.
        lockstep: bool = "node.lockstep", default false, unit "-", range Range::Any;
    }
}

/// Parameters that cannot change while the node runs: the step, the integrator and the
/// string model.
pub const READ_ONLY: &[&str] = &["sim.dt", "sim.integrator", "string.model", "drive.kind"];

pub fn param_set() -> ParamSet {
    let mut set = ParamSet::new(PlantParams::SPECS);
    set.extend(StringParams::SPECS);
    set.extend(Limits::SPECS);
    set.extend(PlantNodeParams::SPECS);
    set.add_check(string_model_is_consistent);
    set.add_check(angle_terms_fit_the_integrator);
    set
}

/// Runout and imbalance make the bit's equation read its angle, which the Rosenbrock
/// integrators' Jacobian leaves out (its elimination relies on nothing reading the angles).
pub fn angle_terms_fit_the_integrator(set: &ParamSet) -> Result<(), String> {
    let p = PlantParams::from_set(set);
    let rosenbrock = matches!(
        p.sim_integrator,
        IntegratorKind::Rodas3 | IntegratorKind::Rodas4
    );
    if rosenbrock && (p.brake_runout != 0.0 || p.bit_imbalance_torque != 0.0) {
        return Err(format!(
            "brake.runout {} and bit.imbalance_torque {} make the bit's equation read its angle, \
             which sim.integrator '{}' leaves out of its Jacobian: use rk4 or dopri5",
            p.brake_runout, p.bit_imbalance_torque, p.sim_integrator
        ));
    }
    Ok(())
}

/// What the plant node cannot run, refused at its start: it integrates the two-DOF string
/// only, so a distributed string (which `drill_sim run` runs) would otherwise be replaced by
/// the two-DOF one without a word.
pub fn node_can_run(set: &ParamSet) -> Result<(), String> {
    match StringParams::from_set(set).model {
        StringModel::TwoDof => Ok(()),
        StringModel::Distributed => Err(format!(
            "string.model 'distributed': {NODE_NAME} runs the two-DOF string only; run the \
             distributed string with `drill_sim run --params FILE`"
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Value;

    #[test]
    fn the_node_refuses_a_distributed_string_it_cannot_run() {
        let mut set = param_set();
        assert_eq!(node_can_run(&set), Ok(()));
        set.set_many(&[
            ("string.model".into(), Value::Str("distributed".into())),
            ("drive.kind".into(), Value::Str("torque_source".into())),
        ])
        .unwrap();
        let e = node_can_run(&set).unwrap_err();
        assert!(
            e.contains("string.model") && e.contains("drill_sim run"),
            "{e}"
        );
        // Each half alone breaks the cross-check, named.
        let mut set = param_set();
        let e = set
            .set("drive.kind", Value::Str("torque_source".into()))
            .unwrap_err()
            .to_string();
        assert!(e.contains("string.model 'distributed'"), "{e}");
        let e = set
            .set("string.model", Value::Str("distributed".into()))
            .unwrap_err()
            .to_string();
        assert!(e.contains("drive.kind 'torque_source'"), "{e}");
    }
}
