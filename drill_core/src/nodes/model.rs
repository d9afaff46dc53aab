//! The model a simulation runs: the plant's and the controller's parameter sets, loaded as the
//! nodes load theirs (defaults, then a params file's sections, then `-p NAME=VALUE` overrides).

use super::{controller, plant};
use crate::control::{ControlStack, ControllerParams};
use crate::model::{DrillString, PlantParams, StringParams};
use crate::params::{apply_file, parse_value, ParamError, ParamSet, ParamsFileError, Value};
use crate::sim::DistributedPlant;
use std::path::Path;
use thiserror::Error;

#[derive(Debug, Error)]
pub enum ModelError {
    /// A bad override or value; the message names the flag or parameter.
    #[error("{0}")]
    Param(String),
    #[error(transparent)]
    ParamsFile(#[from] ParamsFileError),
}

/// Both nodes' parameter sets, as the ROS nodes would hold them.
#[derive(Debug, Clone)]
pub struct Model {
    pub plant: ParamSet,
    pub controller: ParamSet,
}

impl Default for Model {
    /// The nodes' full declarations at their defaults (the field set), so that a params file
    /// written for the ROS nodes (with `node.*` settings) loads unchanged.
    fn default() -> Self {
        Self {
            plant: plant::param_set(),
            controller: controller::param_set(),
        }
    }
}

impl Model {
    /// Defaults, then the params file's sections for each node, then `overrides` as
    /// `NAME=VALUE` (each goes to whichever node declares the name; errors name `flag`).
    pub fn load(
        params: Option<&Path>,
        overrides: &[String],
        flag: &str,
    ) -> Result<Self, ModelError> {
        Self::load_files(params.as_slice(), overrides, flag)
    }

    /// [`Model::load`] with several params files, applied in order as rcl applies repeated
    /// `--params-file` arguments: a later file's value replaces an earlier one's, so a file can
    /// state only what differs from a base file.
    pub fn load_files<P: AsRef<Path>>(
        params: &[P],
        overrides: &[String],
        flag: &str,
    ) -> Result<Self, ModelError> {
        let mut model = Self::default();
        for path in params {
            let path = path.as_ref();
            apply_file(&mut model.plant, path, plant::NODE_NAME, "")?;
            apply_file(&mut model.controller, path, controller::NODE_NAME, "")?;
        }
        model.set_overrides(overrides, flag)?;
        Ok(model)
    }

    /// Applies `NAME=VALUE` overrides together, so that arrays which must agree in length (the
    /// gain schedule) can be changed in one command.
    pub fn set_overrides(&mut self, overrides: &[String], flag: &str) -> Result<(), ModelError> {
        let (mut plant, mut controller) = (Vec::new(), Vec::new());
        for kv in overrides {
            let (name, value) = kv
                .split_once('=')
                .ok_or_else(|| ModelError::Param(format!("{flag} '{kv}': expected NAME=VALUE")))?;
            let value =
                parse_value(value).map_err(|e| ModelError::Param(format!("{flag} {kv}: {e}")))?;
            let name = name.trim().to_string();
            if self.plant.spec(&name).is_some() {
                plant.push((name, value));
            } else if self.controller.spec(&name).is_some() {
                controller.push((name, value));
            } else {
                return Err(unknown(flag, &name));
            }
        }
        for (set, changes) in [(&mut self.plant, plant), (&mut self.controller, controller)] {
            set.set_many(&changes)
                .map_err(|e| ModelError::Param(format!("{flag}: {e}")))?;
        }
        Ok(())
    }

    /// Sets one parameter of whichever node declares it; errors name `flag`.
    pub fn set(&mut self, flag: &str, name: &str, value: Value) -> Result<(), ModelError> {
        let set = if self.plant.spec(name).is_some() {
            &mut self.plant
        } else {
            &mut self.controller
        };
        set.set(name, value).map_err(|e| match e {
            ParamError::Unknown(n) => unknown(flag, &n),
            ParamError::Invalid(m) => ModelError::Param(format!("{flag}: {m}")),
        })
    }

    /// Sets a parameter only when a value was given.
    pub fn set_opt(&mut self, flag: &str, name: &str, v: Option<Value>) -> Result<(), ModelError> {
        match v {
            Some(v) => self.set(flag, name, v),
            None => Ok(()),
        }
    }

    pub fn plant_params(&self) -> PlantParams {
        PlantParams::from_set(&self.plant)
    }

    pub fn controller_params(&self) -> ControllerParams {
        ControllerParams::from_set(&self.controller)
    }

    pub fn string_params(&self) -> StringParams {
        StringParams::from_set(&self.plant)
    }

    /// The distributed string (`string.model: distributed`) and a fresh control loop for it,
    /// built against the string's two-DOF view as [`Model::build`] builds it.
    pub fn build_distributed(&self) -> Result<(DistributedPlant, ControlStack), ModelError> {
        let plant = DistributedPlant::new(&self.plant_params(), &self.string_params())
            .map_err(ModelError::Param)?;
        let stack = ControlStack::new(&self.controller_params(), &plant.controller_view);
        Ok((plant, stack))
    }

    /// The plant model and a fresh control loop for it.
    pub fn build(&self) -> (DrillString, ControlStack) {
        let plant = DrillString::new(&self.plant_params());
        let stack = ControlStack::new(&self.controller_params(), &plant);
        (plant, stack)
    }
}

fn unknown(flag: &str, name: &str) -> ModelError {
    ModelError::Param(format!(
        "{flag}: unknown parameter '{name}' (see `drill_sim params` for the list)"
    ))
}
