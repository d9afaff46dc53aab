use super::drive::Command;
use super::{Controller, Measurement};
use crate::model::DrillString;

/// The thesis's open loop: a constant armature voltage, the one that holds the unloaded string
/// at the setpoint in steady state. It never looks at the measurements, so a load slows the
/// string and nothing corrects it (Figs. 3.12-3.13).
#[derive(Debug, Clone)]
pub struct OpenLoop {
    plant: DrillString,
}

impl OpenLoop {
    pub fn new(plant: &DrillString) -> Self {
        Self {
            plant: plant.clone(),
        }
    }
}

impl Controller for OpenLoop {
    fn name(&self) -> &'static str {
        "open_loop"
    }
    fn reset(&mut self) {}
    fn update(&mut self, _m: &Measurement, setpoint: f64, _dt: f64) -> Command {
        Command::Voltage(self.plant.steady_voltage_unloaded(setpoint))
    }
}
