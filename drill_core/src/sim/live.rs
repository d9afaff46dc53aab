//! The plant stepped one period at a time with inputs that arrive from outside: what the
//! `drill_plant` node runs. Pure core, no DDS; the batch runners in `run.rs` and
//! `distributed_run.rs` keep their own loops because they also own the controller.
//!
//! Either string model runs here: the thesis's two-DOF string under its DC motor or speed-loop
//! drive, or the distributed string under a torque-source top drive (`string.model
//! distributed`), whose drive command is the motor torque.

use super::distributed_run::DistributedPlant;
use super::error::SimError;
use super::stepper::{Integrator, Stepper};
use crate::model::distributed::{Discretisation, DistributedString};
use crate::model::{
    idx, BrakeActuator, BrakeCommand, DrillString, HeldInputs, Inputs, Outputs, PlantParams, State,
    StringModel, StringParams,
};

/// The string the live plant integrates.
// The distributed variant is boxed so that the enum stays the size of the two-DOF state; it
// is built once and never moved in the loop, so the indirection costs nothing there.
enum Model {
    TwoDof {
        plant: DrillString,
        x: State,
        stepper: Stepper,
    },
    Distributed {
        plant: Box<DistributedPlant>,
        s: Box<DistributedString>,
        /// [N m] the motor torque applied over the last period (the drive command within the
        /// motor's limit).
        torque: f64,
    },
}

pub struct LivePlant {
    model: Model,
    t: f64,
    /// What `t` lost to rounding so far (Kahan): a clock summed step by step drifts 1 µs off
    /// the step grid in 2 h at 1 kHz (found by the soak run), and stamps must stay on it.
    t_lost: f64,
    brake: BrakeActuator,
    /// Inputs held until the next command: the drive command is the armature voltage or V_in
    /// [V] on the two-DOF string, the motor torque [N m] on the distributed one.
    pub drive_command: f64,
    pub weight_on_bit: f64,
    pub friction_coefficient: f64,
}

/// One instant of the plant, as the node publishes it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Snapshot {
    pub t: f64,
    pub theta_top: f64,
    pub theta_bit: f64,
    pub omega_top: f64,
    pub omega_bit: f64,
    pub twist: f64,
    pub current: f64,
    pub outputs: Outputs,
    pub weight_on_bit: f64,
    pub friction_coefficient: f64,
    /// The brake force commanded [N], before WOB regulation eased it (`outputs.brake_force`
    /// is what the pads press with).
    pub brake_command: f64,
}

impl Snapshot {
    /// The torque the contact exerts on the bit: rock and, on the rig, the brake that
    /// emulates it [N m]. What `joint_states` effort and `TorqueOnBit` carry.
    pub fn contact_torque(&self) -> f64 {
        self.outputs.torque_on_bit + self.outputs.brake_torque
    }
}

/// The distributed string cell by cell, top drive to bit, as `drill_msgs/StringProfile`
/// carries it.
#[derive(Debug, Clone, Copy)]
pub struct Profile<'a> {
    /// [m] measured depth of each cell's centre.
    pub measured_depth: &'a [f64],
    /// [rad/s]
    pub angular_speed: &'a [f64],
    /// [N m] torque transmitted to the string below.
    pub torque: &'a [f64],
    /// Held by static wall friction.
    pub stuck: &'a [bool],
}

impl LivePlant {
    /// The two-DOF string of `p`.
    pub fn new(p: &PlantParams) -> Self {
        Self::around(
            Model::TwoDof {
                plant: DrillString::new(p),
                x: State::zeros(),
                stepper: Integrator::from_params(p).stepper(),
            },
            p,
        )
    }

    /// The string `s.model` names on the plant of `p`; a distributed string that cannot be
    /// built is refused with the parameter's name and the reason.
    pub fn with_string(p: &PlantParams, s: &StringParams) -> Result<Self, String> {
        match s.model {
            StringModel::TwoDof => Ok(Self::new(p)),
            StringModel::Distributed => {
                let plant = DistributedPlant::new(p, s)?;
                let string = plant.string.clone();
                Ok(Self::around(
                    Model::Distributed {
                        plant: Box::new(plant),
                        s: Box::new(string),
                        torque: 0.0,
                    },
                    p,
                ))
            }
        }
    }

    fn around(model: Model, p: &PlantParams) -> Self {
        Self {
            model,
            t: 0.0,
            t_lost: 0.0,
            brake: BrakeActuator::new(p.brake_max_force),
            drive_command: 0.0,
            weight_on_bit: 0.0,
            friction_coefficient: p.bit_rock_friction_coefficient,
        }
    }

    /// New parameters, keeping the state (a live parameter change acts from now on). The
    /// distributed string's own grid (`distributed.*`, `top_drive.inertia`) is read-only in
    /// the node, so its cells carry over unchanged.
    pub fn reconfigure(&mut self, p: &PlantParams, sp: &StringParams) -> Result<(), String> {
        let profile_force = self.brake.force_at(self.t);
        match &mut self.model {
            Model::TwoDof { plant, stepper, .. } => {
                *plant = DrillString::new(p);
                *stepper = Integrator::from_params(p).stepper();
            }
            Model::Distributed { plant, .. } => **plant = DistributedPlant::new(p, sp)?,
        }
        self.friction_coefficient = p.bit_rock_friction_coefficient;
        let mut brake = BrakeActuator::new(p.brake_max_force);
        if profile_force > 0.0 && profile_force <= p.brake_max_force {
            let _ = brake.command(
                BrakeCommand::Sudden {
                    force: profile_force,
                },
                self.t,
            );
        }
        self.brake = brake;
        Ok(())
    }

    pub fn time(&self) -> f64 {
        self.t
    }

    /// One line on the string, for the node's start-up log.
    pub fn describe(&self) -> String {
        match &self.model {
            Model::TwoDof { plant, .. } => {
                format!("natural frequency {:.4} Hz", plant.natural_frequency_hz())
            }
            Model::Distributed { s, .. } => {
                let c = s.config();
                let how = match c.discretisation {
                    Discretisation::FiniteVolume => "finite volumes",
                    Discretisation::Lumped => "lumped elements",
                };
                format!(
                    "distributed string, {:.0} m in {} sections, {} cells ({how}), sub-step at \
                     most {:.3e} s",
                    c.length(),
                    c.sections.len(),
                    s.cell_count(),
                    s.max_substep()
                )
            }
        }
    }

    /// How a period `dt` is split into the scheme's sub-steps (`None` on the two-DOF string,
    /// whose integrator takes the period as it is).
    pub fn substeps(&self, dt: f64) -> Result<Option<(usize, f64)>, SimError> {
        match &self.model {
            Model::TwoDof { .. } => Ok(None),
            Model::Distributed { s, .. } => Ok(Some(s.substeps_for(dt)?)),
        }
    }

    pub fn brake(&mut self, cmd: BrakeCommand) -> Result<(), String> {
        if matches!(self.model, Model::Distributed { .. }) {
            return Err("the distributed string has no brake (string.model distributed)".into());
        }
        self.brake.command(cmd, self.t).map_err(|e| e.0)
    }

    /// Eases the brake by `relief` [N], as the controller's WOB regulation asks on the rig;
    /// held until the next call.
    pub fn ease_brake(&mut self, relief: f64) {
        self.brake.ease(relief);
    }

    /// The brake force commanded now [N], before any easing.
    pub fn brake_command(&self) -> f64 {
        self.brake.commanded_at(self.t)
    }

    fn inputs(&self) -> Inputs {
        Inputs {
            drive_command: self.drive_command,
            weight_on_bit: self.weight_on_bit,
            friction_coefficient: self.friction_coefficient,
            brake: self.brake.profile(),
        }
    }

    /// Advances by `dt` with the held inputs. A non-finite state is refused and the plant keeps
    /// its last finite state.
    pub fn step(&mut self, dt: f64) -> Result<(), SimError> {
        let inputs = self.inputs();
        let dt_kept = dt - self.t_lost;
        let t1 = self.t + dt_kept;
        match &mut self.model {
            Model::TwoDof { plant, x, stepper } => {
                let sys = HeldInputs {
                    plant: &*plant,
                    inputs,
                };
                let next = stepper.advance(&sys, self.t, x, dt, t1)?;
                if !next.iter().all(|v| v.is_finite()) {
                    // The integrator's own point is past a state we refuse; start afresh.
                    stepper.restart();
                    return Err(SimError::Diverged(self.t));
                }
                *x = next;
            }
            Model::Distributed { plant, s, torque } => {
                // A torque source delivers at most its rating, whatever it is asked for.
                let max = plant.controller_view.max_torque;
                let applied = self.drive_command.clamp(-max, max);
                // Stepped in place, not on a copy to fall back to: a copy costs as much as the
                // step, and the scheme is stable at its CFL sub-step for any finite boundary
                // value, while `step` refuses a non-finite one before anything moves.
                plant.advance(
                    s,
                    applied,
                    self.weight_on_bit,
                    self.friction_coefficient,
                    dt,
                )?;
                if !(s.top_drive_speed().is_finite() && s.bit_speed().is_finite()) {
                    return Err(SimError::Diverged(self.t));
                }
                *torque = applied;
            }
        }
        self.t_lost = (t1 - self.t) - dt_kept;
        self.t = t1;
        Ok(())
    }

    /// Top-drive speed [rad/s] and string torque [N m] now (the distributed string's at the
    /// top drive, where a rig measures it): what the supervisor checks every step, without the
    /// friction evaluation a full [`Self::snapshot`] costs.
    pub fn protected_state(&self) -> (f64, f64) {
        match &self.model {
            Model::TwoDof { plant, x, .. } => (x[idx::OMEGA_TOP], plant.k * x[idx::TWIST]),
            Model::Distributed { s, .. } => (s.top_drive_speed(), s.top_torque()),
        }
    }

    pub fn snapshot(&self) -> Snapshot {
        let inputs = self.inputs();
        match &self.model {
            Model::TwoDof { plant, x, .. } => Snapshot {
                t: self.t,
                theta_top: x[idx::THETA_TOP],
                theta_bit: x[idx::THETA_TOP] + x[idx::TWIST],
                omega_top: x[idx::OMEGA_TOP],
                omega_bit: x[idx::OMEGA_BIT],
                twist: x[idx::TWIST],
                current: plant.motor_current(x, self.drive_command),
                outputs: plant.outputs(self.t, x, &inputs),
                weight_on_bit: self.weight_on_bit,
                friction_coefficient: self.friction_coefficient,
                brake_command: self.brake_command(),
            },
            Model::Distributed { plant, s, torque } => Snapshot {
                t: self.t,
                theta_top: s.top_angle(),
                theta_bit: s.bit_angle(),
                omega_top: s.top_drive_speed(),
                omega_bit: s.bit_speed(),
                twist: s.bit_angle() - s.top_angle(),
                // The current a drive of this torque constant would draw, for the observer
                // and WOB regulation that read it.
                current: torque / plant.kt,
                outputs: Outputs {
                    motor_torque: *torque,
                    torque_on_bit: s.bit_torque(),
                    brake_torque: 0.0,
                    brake_force: 0.0,
                    // In the sign of `drill_msgs/StringTorsion` (k φ on the two-DOF string,
                    // negative while the top drive leads): minus the surface torque.
                    string_torque: -s.top_torque(),
                },
                weight_on_bit: self.weight_on_bit,
                friction_coefficient: self.friction_coefficient,
                brake_command: 0.0,
            },
        }
    }

    /// The distributed string cell by cell; `None` on the two-DOF string.
    pub fn profile(&self) -> Option<Profile<'_>> {
        match &self.model {
            Model::TwoDof { .. } => None,
            Model::Distributed { s, .. } => Some(Profile {
                measured_depth: s.depths(),
                angular_speed: s.omega_profile(),
                torque: s.torque_profile(),
                stuck: s.held_cells(),
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::{ControlStack, ControllerMode};
    use crate::params::ParamSet;
    use crate::sim::{simulate, RunSpec};

    /// The clock stays on the step grid: after 100 000 steps of 1 ms it reads n·dt to the last
    /// bit (a plain running sum is 1.1e-10 s off by then, and 1 µs after 2 h).
    #[test]
    fn the_clock_is_the_step_count_times_dt() {
        let p = PlantParams::from_set(&ParamSet::new(PlantParams::SPECS));
        let mut live = LivePlant::new(&p);
        for n in 1..=100_000u32 {
            live.step(1e-3).unwrap();
            if n % 10_000 == 0 {
                assert_eq!(live.time(), n as f64 * 1e-3, "after {n} steps");
            }
        }
    }

    /// Stepped from outside with the same controller, the live plant follows the batch runner
    /// sample for sample: the node and drill_sim simulate the same string.
    #[test]
    fn live_plant_matches_the_batch_runner() {
        let p = PlantParams::from_set(&ParamSet::new(PlantParams::SPECS));
        let plant = DrillString::new(&p);
        let mut stack = ControlStack::named(ControllerMode::PidMotor, &plant);
        let mut spec = RunSpec::new(&p, 6.0, 5.0);
        spec.load_at = None;
        let batch = simulate(&plant, &mut stack, &spec).unwrap().samples;

        let mut live = LivePlant::new(&p);
        let mut stack = ControlStack::named(ControllerMode::PidMotor, &plant);
        stack.reset();
        for s in &batch[..batch.len() - 1] {
            let snap = live.snapshot();
            assert!((snap.omega_bit - s.omega_bit).abs() < 1e-12, "t {}", s.t);
            let sensors = crate::control::Sensors {
                t: snap.t,
                omega_top: snap.omega_top,
                omega_bit: snap.omega_bit,
                motor_current: snap.current,
                torque_on_bit: snap.contact_torque(),
                brake_command: live.brake_command(),
            };
            let act = stack.step(&sensors, 6.0, 0.0, p.sim_dt);
            live.drive_command = act.voltage;
            live.weight_on_bit = act.weight_on_bit;
            live.ease_brake(act.brake_relief);
            live.step(p.sim_dt).unwrap();
        }
    }
}
