//! Controllers: plain objects stepped with measurements and a period, returning the motor
//! command. No DDS here, so the same code drives `drill_sim`, the ROS controller node and,
//! later, the rig.

mod open_loop;

pub use open_loop::OpenLoop;

/// What a controller may read at one control instant. On a real rig `omega_bit` comes from a
/// downhole sensor or an observer; in simulation it is the plant's state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Measurement {
    /// [s]
    pub t: f64,
    /// [rad/s]
    pub omega_top: f64,
    /// [rad/s]
    pub omega_bit: f64,
    /// [A]
    pub motor_current: f64,
    /// [N m]
    pub motor_torque: f64,
}

/// A speed controller that commands the armature voltage.
pub trait Controller: Send {
    /// The name used on the command line and in parameter files.
    fn name(&self) -> &'static str;
    /// Forgets all internal state (integrators, filters).
    fn reset(&mut self);
    /// The armature voltage [V] to apply for the next `dt` seconds.
    fn update(&mut self, m: &Measurement, setpoint: f64, dt: f64) -> f64;
}

/// Builds a controller by name, or says which names exist.
pub fn by_name(
    name: &str,
    plant: &crate::model::DrillString,
) -> Result<Box<dyn Controller>, String> {
    match name {
        "open_loop" => Ok(Box::new(OpenLoop::new(plant))),
        other => Err(format!(
            "unknown controller '{other}'; available: {}",
            CONTROLLER_NAMES.join(", ")
        )),
    }
}

/// The controllers [`by_name`] knows.
pub const CONTROLLER_NAMES: &[&str] = &["open_loop"];
