//! Controllers: plain objects stepped with measurements and a period, returning the motor
//! command. No DDS here, so the same code drives `drill_sim`, the ROS controller node and,
//! later, the rig.
//!
//! [`ControlStack`] is the whole loop a node runs each period: the bit-speed observer, the
//! chosen speed controller, the drive's current loop and WOB regulation.

mod baselines;
mod drive;
pub mod filters;
mod gain_schedule;
mod observer;
mod open_loop;
mod params;
mod pid;
mod pwm_pid;
mod speed_pid;
pub mod tuning;
mod wob;

pub use baselines::{SoftTorque, StiffPi, ZTorque, ZTorqueFilters};
pub use drive::{Command, Drive, PwmStage};
pub use gain_schedule::{GainScheduled, Schedule, ScheduleOutput, ScheduleVariable};
pub use observer::{BitObserver, Estimate};
pub use open_loop::OpenLoop;
pub use params::{
    schedule_is_consistent, BitSpeedSource, ControllerMode, ControllerParams, Interpolation,
    ScheduleParams, WobRegulationMode, WobRegulationTarget, CONTROLLER_NAMES,
};
pub use pid::{Pid, PidGains, PidTerms};
pub use pwm_pid::PwmPid;
pub use speed_pid::{Feedback, SpeedPid};
pub use wob::{WobRegulator, WobRegulatorConfig};

use crate::model::{DrillString, DriveModel};
use crate::safety::SlewLimiter;

/// What a controller may read at one control instant. `omega_bit` and `torque_on_bit` come
/// from a downhole sensor (or the simulation) or from the observer, as configured.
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
    /// [N m]
    pub torque_on_bit: f64,
}

/// A speed controller.
pub trait Controller: Send {
    /// The name used on the command line and in `controller.mode`.
    fn name(&self) -> &'static str;
    /// Forgets all internal state (integrators, filters).
    fn reset(&mut self);
    /// The command for the next `dt` seconds.
    fn update(&mut self, m: &Measurement, setpoint: f64, dt: f64) -> Command;
    /// Takes new gains from `p` in place, without a bump in the command; `false` when this
    /// controller cannot (the stack then builds a fresh one).
    fn retune(&mut self, _p: &ControllerParams) -> bool {
        false
    }
    /// Prepares a controller just built for a running loop to continue from it: at the next
    /// update it commands what the loop commanded last (`previous`, at measurement `m`)
    /// instead of starting from rest. Controllers without state to preset ignore it.
    fn take_over(&mut self, _m: &Measurement, _previous: Command) {}
}

/// The string's characteristic impedance for the baselines [N m s/rad].
pub fn impedance(p: &ControllerParams, plant: &DrillString) -> f64 {
    if p.impedance > 0.0 {
        p.impedance
    } else {
        (plant.k * plant.j_bit).sqrt()
    }
}

/// The gain schedule described by the parameters.
pub fn schedule(p: &ControllerParams) -> Schedule {
    p.schedule.schedule()
}

/// The drive stage between the controller and `plant`.
fn drive(p: &ControllerParams, plant: &DrillString) -> Drive {
    Drive::new(plant, p.drive_current_time_constant, p.pid_pwm.stage())
}

/// Builds the controller `p.mode` names for `plant`.
pub fn build(p: &ControllerParams, plant: &DrillString) -> Box<dyn Controller> {
    let tmax = plant.max_torque;
    let z = impedance(p, plant);
    use ControllerMode as M;
    match p.mode {
        M::OpenLoop => Box::new(OpenLoop::new(plant)),
        M::PidMotor => Box::new(SpeedPid::new(Feedback::TopDrive, p.pid_motor.gains(), tmax)),
        M::PidBit => Box::new(SpeedPid::new(Feedback::Bit, p.pid_bit.gains(), tmax)),
        M::PidPwm => Box::new(PwmPid::new(p.pid_pwm.gains(), p.pid_pwm.stage())),
        M::GainScheduled => {
            let output = match plant.drive {
                DriveModel::DcMotor => ScheduleOutput::Torque {
                    max: tmax,
                    top_speed_limit: p.schedule.top_drive_speed_limit,
                },
                DriveModel::SpeedLoop(_) => ScheduleOutput::MotorSpeed {
                    max: drive(p, plant)
                        .max_speed_reference()
                        .min(p.schedule.top_drive_speed_limit),
                },
            };
            Box::new(GainScheduled::new(schedule(p), p.startup_ramp_rate, output))
        }
        M::StiffPi => Box::new(StiffPi::new(
            p.stiff_pi.kp_per_impedance * z,
            p.stiff_pi.ki_per_inertia * plant.j_top,
            tmax,
        )),
        M::SoftTorque => Box::new(SoftTorque::new(
            p.soft_torque.kp_per_impedance * z,
            (2.0 * std::f64::consts::PI * p.soft_torque.frequency).powi(2) * plant.j_top,
            p.soft_torque.inertia_compensation * plant.j_top,
            tmax,
        )),
        M::ZTorque => Box::new(ZTorque::new(
            p.stiff_pi.kp_per_impedance * z,
            p.stiff_pi.ki_per_inertia * plant.j_top,
            plant.j_top,
            z,
            p.ztorque.filters(),
            tmax,
        )),
    }
}

/// What the loop reads from the plant or the rig each period.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sensors {
    pub t: f64,
    pub omega_top: f64,
    /// Downhole (or simulated) bit speed; ignored when the observer supplies it.
    pub omega_bit: f64,
    pub motor_current: f64,
    /// Downhole (or simulated) torque on bit; ignored when the observer supplies it.
    pub torque_on_bit: f64,
    /// The brake force the operator commanded [N] (the lab rig's; 0 without a brake): what
    /// WOB regulation eases when `wob_regulation.eases` is brake.
    pub brake_command: f64,
}

/// What the loop commands each period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Actuation {
    /// Armature voltage [V].
    pub voltage: f64,
    /// The controller's torque command after the motor limit [N m], if it commands torque.
    pub torque_command: Option<f64>,
    /// Weight on bit to apply [N], after WOB regulation.
    pub weight_on_bit: f64,
    /// How far WOB regulation eases the brake [N]: 0 unless `wob_regulation.eases` is brake.
    pub brake_relief: f64,
    /// The observer's estimate this period.
    pub estimate: Estimate,
}

impl Actuation {
    /// What goes to a plant of drive `kind` on `drill/drive_command`: the armature voltage or
    /// V_in [V], or on a torque source the motor torque [N m] (the controllers that
    /// [`ControllerMode::fits`] a torque source all command torque; a voltage would be
    /// 0 N m).
    pub fn drive_command(&self, kind: crate::model::DriveKind) -> f64 {
        match kind {
            crate::model::DriveKind::TorqueSource => self.torque_command.unwrap_or(0.0),
            crate::model::DriveKind::DcMotor | crate::model::DriveKind::SpeedLoop => self.voltage,
        }
    }
}

/// Observer, speed controller, drive and WOB regulation, stepped together.
pub struct ControlStack {
    controller: Box<dyn Controller>,
    drive: Drive,
    observer: BitObserver,
    use_observer: bool,
    wob: Option<WobRegulator>,
    wob_eases: WobRegulationTarget,
    kt: f64,
    setpoint: SlewLimiter,
    setpoint_filter: filters::SetpointFilter,
    /// The last period's measurement and command, for a bumpless change of controller.
    last: Option<(Measurement, Command)>,
}

impl ControlStack {
    pub fn new(p: &ControllerParams, plant: &DrillString) -> Self {
        let wob_on = match p.wob_regulation.mode {
            WobRegulationMode::On => true,
            WobRegulationMode::Off => false,
            WobRegulationMode::Auto => p.mode == ControllerMode::GainScheduled,
        };
        Self {
            controller: build(p, plant),
            drive: drive(p, plant),
            observer: BitObserver::new(plant, p.observer_pole_scale),
            use_observer: p.bit_speed_source == BitSpeedSource::Observer,
            wob: wob_on.then(|| WobRegulator::new(p.wob_regulation.config(plant.max_torque))),
            wob_eases: p.wob_regulation.eases,
            kt: plant.kt,
            setpoint: SlewLimiter::new(p.setpoint_rate),
            setpoint_filter: filters::SetpointFilter::new(p.setpoint_time_constant),
            last: None,
        }
    }

    /// The loop for controller `mode` with every other parameter at its default.
    pub fn named(mode: ControllerMode, plant: &DrillString) -> Self {
        let p = ControllerParams {
            mode,
            ..ControllerParams::default()
        };
        Self::new(&p, plant)
    }

    pub fn controller_name(&self) -> &'static str {
        self.controller.name()
    }

    pub fn wob_regulation(&self) -> bool {
        self.wob.is_some()
    }

    pub fn uses_observer(&self) -> bool {
        self.use_observer
    }

    /// Applies new parameters to a running loop. Gains of the same controller change in place
    /// and bumplessly (the PID's integrator absorbs the step in its proportional and derivative
    /// terms); any other change builds the loop anew. Returns whether it was in place.
    pub fn retune(&mut self, p: &ControllerParams, plant: &DrillString) -> bool {
        let in_place = self.controller.name() == p.mode.name() && self.controller.retune(p);
        let fresh = Self::new(p, plant);
        if !in_place {
            self.controller = fresh.controller;
            if let Some((m, previous)) = self.last {
                self.controller.take_over(&m, previous);
            }
        }
        self.use_observer = fresh.use_observer;
        self.setpoint.rate = p.setpoint_rate;
        self.setpoint_filter.time_constant = p.setpoint_time_constant;
        self.drive = fresh.drive;
        self.wob_eases = fresh.wob_eases;
        // The WOB regulator keeps its filter state unless it was switched on or off.
        match (&mut self.wob, fresh.wob) {
            (Some(w), Some(f)) => w.reconfigure(f.config),
            (w, f) => *w = f,
        }
        in_place
    }

    pub fn reset(&mut self) {
        self.controller.reset();
        self.last = None;
        self.setpoint.reset();
        self.setpoint_filter.reset();
        self.observer.reset();
        if let Some(w) = self.wob.as_mut() {
            w.reset();
        }
    }

    pub fn step(&mut self, s: &Sensors, setpoint: f64, wob_command: f64, dt: f64) -> Actuation {
        let motor_torque = self.kt * s.motor_current;
        let estimate = self.observer.update(motor_torque, s.omega_top, dt);
        let (omega_bit, tob) = if self.use_observer {
            (estimate.omega_bit, estimate.torque_on_bit)
        } else {
            (s.omega_bit, s.torque_on_bit)
        };
        let m = Measurement {
            t: s.t,
            omega_top: s.omega_top,
            omega_bit,
            motor_current: s.motor_current,
            motor_torque,
            torque_on_bit: tob,
        };
        let setpoint = self.setpoint.step(setpoint, s.omega_top, dt);
        let setpoint = self.setpoint_filter.step(setpoint, s.omega_top, dt);
        let cmd = self.controller.update(&m, setpoint, dt);
        self.last = Some((m, cmd));
        let torque_command = match cmd {
            Command::Torque(t) => Some(self.drive.limit(t)),
            Command::Voltage(_) | Command::MotorSpeed(_) => None,
        };
        let voltage = self.drive.voltage(cmd, s.motor_current, s.omega_top, dt);
        let (weight_on_bit, brake_relief) = match (self.wob.as_mut(), self.wob_eases) {
            (None, _) => (wob_command, 0.0),
            (Some(w), WobRegulationTarget::WeightOnBit) => {
                (w.update(wob_command, motor_torque, dt), 0.0)
            }
            (Some(w), WobRegulationTarget::Brake) => {
                let eased = w.update(s.brake_command, motor_torque, dt);
                (wob_command, s.brake_command.max(0.0) - eased)
            }
        };
        Actuation {
            voltage,
            torque_command,
            weight_on_bit,
            brake_relief,
            estimate,
        }
    }
}
