//! The `drill_plant` node's parameters: the physics ([`PlantParams`]), the machine limits
//! ([`Limits`]) and how the node runs.

use crate::declare_params;
use crate::model::{IntegratorKind, PlantParams};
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

/// Parameters that cannot change while the node runs: the step and the integrator.
pub const READ_ONLY: &[&str] = &["sim.dt", "sim.integrator"];

pub fn param_set() -> ParamSet {
    let mut set = ParamSet::new(PlantParams::SPECS);
    set.extend(Limits::SPECS);
    set.extend(PlantNodeParams::SPECS);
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
