//! Loading the model: plant and controller parameters from defaults, a params file and flags.

use super::args::{ControllerArgs, ModelArgs};
use super::CliError;
use crate::control::{ControlStack, ControllerParams};
use crate::model::{DrillString, PlantParams};
use crate::params::{apply_file, parse_value, ParamError, ParamSet, Value};

/// The node whose section of a params file the plant reads.
pub const PLANT_NODE: &str = "drill_plant";
/// The node whose section of a params file the controller reads.
pub const CONTROLLER_NODE: &str = "drill_controller";

/// Both nodes' parameter sets, as the ROS nodes would hold them.
#[derive(Debug, Clone)]
pub struct Model {
    pub plant: ParamSet,
    pub controller: ParamSet,
}

impl Model {
    /// Defaults, then the params file's sections for each node, then `-p` overrides (each goes
    /// to whichever node declares the name).
    pub fn load(m: &ModelArgs) -> Result<Self, CliError> {
        // The nodes' full declarations, so a params file written for the ROS nodes (with
        // `node.*` settings) loads here unchanged; drill_sim simply has no use for those.
        let mut model = Self {
            plant: crate::ros::plant_node::param_set(),
            controller: crate::ros::controller_node::param_set(),
        };
        if let Some(path) = &m.params {
            apply_file(&mut model.plant, path, PLANT_NODE, "")?;
            apply_file(&mut model.controller, path, CONTROLLER_NODE, "")?;
        }
        // All `-p` overrides land together, so that arrays which must agree in length (the
        // gain schedule) can be changed in one command.
        let (mut plant, mut controller) = (Vec::new(), Vec::new());
        for kv in &m.param {
            let (name, value) = kv
                .split_once('=')
                .ok_or_else(|| CliError::Usage(format!("--param '{kv}': expected NAME=VALUE")))?;
            let value =
                parse_value(value).map_err(|e| CliError::Usage(format!("--param {kv}: {e}")))?;
            let name = name.trim().to_string();
            if model.plant.spec(&name).is_some() {
                plant.push((name, value));
            } else if model.controller.spec(&name).is_some() {
                controller.push((name, value));
            } else {
                return Err(CliError::Usage(format!(
                    "--param: unknown parameter '{name}' (see `drill_sim params` for the list)"
                )));
            }
        }
        for (set, changes) in [
            (&mut model.plant, plant),
            (&mut model.controller, controller),
        ] {
            set.set_many(&changes)
                .map_err(|e| CliError::Usage(format!("--param: {e}")))?;
        }
        Ok(model)
    }

    /// Sets one parameter of whichever node declares it; errors name `flag`.
    pub fn set(&mut self, flag: &str, name: &str, value: Value) -> Result<(), CliError> {
        let set = if self.plant.spec(name).is_some() {
            &mut self.plant
        } else {
            &mut self.controller
        };
        set.set(name, value).map_err(|e| {
            CliError::Usage(match e {
                ParamError::Unknown(n) => {
                    format!("{flag}: unknown parameter '{n}' (see `drill_sim params` for the list)")
                }
                ParamError::Invalid(m) => format!("{flag}: {m}"),
            })
        })
    }

    /// Sets a parameter from a flag only when the flag was given.
    pub fn set_opt(&mut self, flag: &str, name: &str, v: Option<Value>) -> Result<(), CliError> {
        match v {
            Some(v) => self.set(flag, name, v),
            None => Ok(()),
        }
    }

    /// Applies `--controller`, `--wob-regulation` and `--observer`.
    pub fn apply_controller_args(&mut self, c: &ControllerArgs) -> Result<(), CliError> {
        self.set_opt(
            "--controller",
            "controller.mode",
            c.controller.clone().map(|s| Value::Str(s.into())),
        )?;
        self.set_opt(
            "--wob-regulation",
            "wob_regulation.mode",
            c.wob_regulation.map(|m| Value::Str(m.name().into())),
        )?;
        if c.observer {
            self.set(
                "--observer",
                "controller.bit_speed_source",
                Value::Str("observer".into()),
            )?;
        }
        Ok(())
    }

    pub fn plant_params(&self) -> PlantParams {
        PlantParams::from_set(&self.plant)
    }

    pub fn controller_params(&self) -> ControllerParams {
        ControllerParams::from_set(&self.controller)
    }

    /// The plant model and a fresh control loop for it.
    pub fn build(&self) -> (DrillString, ControlStack) {
        let plant = DrillString::new(&self.plant_params());
        let stack = ControlStack::new(&self.controller_params(), &plant);
        (plant, stack)
    }
}
