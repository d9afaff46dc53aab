//! PID on top-drive speed (the field's usual loop) or on bit speed (the thesis's proposal).

use super::drive::Command;
use super::pid::{Pid, PidGains};
use super::{Controller, Measurement};

/// Which speed a [`SpeedPid`] regulates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Feedback {
    TopDrive,
    Bit,
}

/// A PID on one speed, commanding motor torque within ±`max_torque`.
#[derive(Debug, Clone)]
pub struct SpeedPid {
    feedback: Feedback,
    pid: Pid,
}

impl SpeedPid {
    pub fn new(feedback: Feedback, gains: PidGains, max_torque: f64) -> Self {
        Self {
            feedback,
            pid: Pid::new(gains, -max_torque, max_torque),
        }
    }
}

impl Controller for SpeedPid {
    fn name(&self) -> &'static str {
        match self.feedback {
            Feedback::TopDrive => "pid_motor",
            Feedback::Bit => "pid_bit",
        }
    }
    fn reset(&mut self) {
        self.pid.reset();
    }
    fn update(&mut self, m: &Measurement, setpoint: f64, dt: f64) -> Command {
        let omega = match self.feedback {
            Feedback::TopDrive => m.omega_top,
            Feedback::Bit => m.omega_bit,
        };
        Command::Torque(self.pid.update(setpoint - omega, dt))
    }
    fn retune(&mut self, p: &super::ControllerParams) -> bool {
        let g = match self.feedback {
            Feedback::TopDrive => p.pid_motor.gains(),
            Feedback::Bit => p.pid_bit.gains(),
        };
        self.pid.set_gains(g);
        true
    }
}
