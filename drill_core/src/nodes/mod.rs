//! Every node's parameter declarations, so that the CLI, the tests and the ROS shell read one
//! declaration of each (`drill_sim params` lists them; the nodes serve them).

pub mod bridge;
pub mod controller;
mod model;
pub mod plant;
pub mod spectrum;

pub use model::{Model, ModelError};

/// The nodes whose sections a params file has, in the order `drill_sim params` lists them.
pub fn all() -> [(&'static str, crate::params::ParamSet); 4] {
    [
        (plant::NODE_NAME, plant::param_set()),
        (controller::NODE_NAME, controller::param_set()),
        (spectrum::NODE_NAME, spectrum::param_set()),
        (bridge::NODE_NAME, bridge::param_set()),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::{ControllerMode, ControllerParams};
    use crate::params::Value;

    #[test]
    fn a_bad_choice_names_the_parameter_the_value_and_the_choices_and_changes_nothing() {
        let mut set = controller::param_set();
        let e = set
            .set("controller.mode", Value::Str("pid".into()))
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("controller.mode")
                && e.contains("'pid'")
                && e.contains(&ControllerMode::NAMES.join(", ")),
            "{e}"
        );
        assert_eq!(
            ControllerParams::from_set(&set).mode,
            ControllerMode::GainScheduled
        );
    }

    #[test]
    fn every_node_reads_its_typed_parameters_from_its_defaults() {
        for (name, set) in all() {
            assert!(set.specs().next().is_some(), "{name}");
        }
        // ParamSet::add_check's debug assertion, held in the release-profile test run too.
        assert_eq!(
            crate::control::schedule_is_consistent(&controller::param_set()),
            Ok(())
        );
        let model = Model::default();
        let (plant, stack) = model.build();
        assert!(plant.max_torque > 0.0);
        assert_eq!(stack.controller_name(), "gain_scheduled");
    }
}
