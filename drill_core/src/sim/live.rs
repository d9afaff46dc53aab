//! The plant stepped one period at a time with inputs that arrive from outside: what the
//! `drill_plant` node runs. Pure core, no DDS; the batch runner in `run.rs` keeps its own loop
//! because it also owns the controller.

use super::error::SimError;
use super::stepper::{Integrator, Stepper};
use crate::model::{
    idx, BrakeActuator, BrakeCommand, DrillString, HeldInputs, Inputs, Outputs, PlantParams, State,
};

pub struct LivePlant {
    plant: DrillString,
    x: State,
    t: f64,
    /// What `t` lost to rounding so far (Kahan): a clock summed step by step drifts 1 µs off
    /// the step grid in 2 h at 1 kHz (found by the soak run), and stamps must stay on it.
    t_lost: f64,
    brake: BrakeActuator,
    stepper: Stepper,
    /// Inputs held until the next command.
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

impl LivePlant {
    pub fn new(p: &PlantParams) -> Self {
        Self {
            plant: DrillString::new(p),
            x: State::zeros(),
            t: 0.0,
            t_lost: 0.0,
            brake: BrakeActuator::new(p.brake_max_force),
            stepper: Integrator::from_params(p).stepper(),
            drive_command: 0.0,
            weight_on_bit: 0.0,
            friction_coefficient: p.bit_rock_friction_coefficient,
        }
    }

    /// New parameters, keeping the state (a live parameter change acts from now on).
    pub fn reconfigure(&mut self, p: &PlantParams) {
        let profile_force = self.brake.force_at(self.t);
        self.plant = DrillString::new(p);
        self.stepper = Integrator::from_params(p).stepper();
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
    }

    pub fn time(&self) -> f64 {
        self.t
    }

    pub fn plant(&self) -> &DrillString {
        &self.plant
    }

    pub fn brake(&mut self, cmd: BrakeCommand) -> Result<(), String> {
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
        let sys = HeldInputs {
            plant: &self.plant,
            inputs: self.inputs(),
        };
        let dt_kept = dt - self.t_lost;
        let t1 = self.t + dt_kept;
        let next = self.stepper.advance(&sys, self.t, &self.x, dt, t1)?;
        if !next.iter().all(|v| v.is_finite()) {
            // The integrator's own point is past a state we refuse; start afresh next time.
            self.stepper.restart();
            return Err(SimError::Diverged(self.t));
        }
        self.x = next;
        self.t_lost = (t1 - self.t) - dt_kept;
        self.t = t1;
        Ok(())
    }

    /// Top-drive speed [rad/s] and string torque [N m] now: what the supervisor checks every
    /// step, without the friction evaluation a full [`Self::snapshot`] costs.
    pub fn protected_state(&self) -> (f64, f64) {
        (self.x[idx::OMEGA_TOP], self.plant.k * self.x[idx::TWIST])
    }

    pub fn snapshot(&self) -> Snapshot {
        let o = self.plant.outputs(self.t, &self.x, &self.inputs());
        Snapshot {
            t: self.t,
            theta_top: self.x[idx::THETA_TOP],
            theta_bit: self.x[idx::THETA_TOP] + self.x[idx::TWIST],
            omega_top: self.x[idx::OMEGA_TOP],
            omega_bit: self.x[idx::OMEGA_BIT],
            twist: self.x[idx::TWIST],
            current: self.plant.motor_current(&self.x, self.drive_command),
            outputs: o,
            weight_on_bit: self.weight_on_bit,
            friction_coefficient: self.friction_coefficient,
            brake_command: self.brake_command(),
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
