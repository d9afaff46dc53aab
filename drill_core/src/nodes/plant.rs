//! The `drill_plant` node's parameters: the physics ([`PlantParams`]), the machine limits
//! ([`Limits`]) and how the node runs.

use crate::declare_params;
use crate::model::{string_model_is_consistent, IntegratorKind, PlantParams, StringParams};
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
        /// Rate of /drill/string_profile (the distributed string cell by cell; not published on the two-DOF string); 0 = off.
        profile_rate: f64 = "node.profile_rate", default 10.0, unit "Hz", range Range::Float { min: 0.0, max: 1000.0 };
    }
}

/// Parameters that cannot change while the node runs: the step, the integrator, the string
/// model and the distributed string's grid (its sections, survey, wall and cells, and the top
/// drive's inertia on which it is built), whose running state has no counterpart on another
/// grid.
pub fn read_only() -> Vec<&'static str> {
    let mut names = vec![
        "sim.dt",
        "sim.integrator",
        "string.model",
        "drive.kind",
        "top_drive.inertia",
    ];
    names.extend(
        StringParams::SPECS
            .iter()
            .map(|s| s.name)
            .filter(|n| n.starts_with("distributed.")),
    );
    names
}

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Value;

    #[test]
    fn the_distributed_grid_is_read_only_and_its_halves_must_agree() {
        let ro = read_only();
        for name in [
            "distributed.cells",
            "distributed.survey_md",
            "top_drive.inertia",
        ] {
            assert!(ro.contains(&name), "{name}");
        }
        assert!(!ro.contains(&"motor.max_torque"));
        // Each half of a distributed string alone breaks the cross-check, named.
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
