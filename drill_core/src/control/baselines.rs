//! The field's top-drive baselines, after the formulas of NORCE's Simulator4nDOF (see
//! `../shared/docs/peers.md`). Z is the string's characteristic torsional impedance, J the
//! top-drive inertia; for our lumped string Z = sqrt(k J2) unless set.

use super::drive::Command;
use super::filters::{HighPass1, LowPass1};
use super::pid::{Pid, PidGains};
use super::{Controller, Measurement};

fn pi(kp: f64, ki: f64) -> PidGains {
    PidGains {
        kp,
        ki,
        kd: 0.0,
        n: 1.0,
    }
}

/// Stiff PI on top-drive speed: Kp = 50 Z, Ki = 5 J. Holds the surface speed hard, which
/// reflects torsional waves back down the string: the classic stick-slip case.
#[derive(Debug, Clone)]
pub struct StiffPi {
    pid: Pid,
}

impl StiffPi {
    pub fn new(kp: f64, ki: f64, max_torque: f64) -> Self {
        Self {
            pid: Pid::new(pi(kp, ki), -max_torque, max_torque),
        }
    }
}

impl Controller for StiffPi {
    fn name(&self) -> &'static str {
        "stiff_pi"
    }
    fn reset(&mut self) {
        self.pid.reset();
    }
    fn update(&mut self, m: &Measurement, setpoint: f64, dt: f64) -> Command {
        Command::Torque(self.pid.update(setpoint - m.omega_top, dt))
    }
}

/// Soft-torque style PI (impedance matching): Kp = 4 Z, Ki = (2π f)² J with f the tuning
/// frequency, plus optional compensation of part of the top-drive inertia by feeding back its
/// measured acceleration, which makes the top drive look lighter to the string.
#[derive(Debug, Clone)]
pub struct SoftTorque {
    pid: Pid,
    inertia_compensation: f64,
    accel: LowPass1,
    omega_prev: Option<f64>,
}

impl SoftTorque {
    pub fn new(kp: f64, ki: f64, compensated_inertia: f64, max_torque: f64) -> Self {
        Self {
            pid: Pid::new(pi(kp, ki), -max_torque, max_torque),
            inertia_compensation: compensated_inertia,
            accel: LowPass1::new(0.01),
            omega_prev: None,
        }
    }
}

impl Controller for SoftTorque {
    fn name(&self) -> &'static str {
        "soft_torque"
    }
    fn reset(&mut self) {
        self.pid.reset();
        self.accel.reset();
        self.omega_prev = None;
    }
    fn update(&mut self, m: &Measurement, setpoint: f64, dt: f64) -> Command {
        let alpha = match self.omega_prev.replace(m.omega_top) {
            Some(prev) => self.accel.update((m.omega_top - prev) / dt, dt),
            None => 0.0,
        };
        let u = self.pid.update(setpoint - m.omega_top, dt) + self.inertia_compensation * alpha;
        Command::Torque(u.clamp(self.pid.out_min, self.pid.out_max))
    }
}

/// ZTorque (Dwars 2015, as in Simulator4nDOF): speed through a 2 ms filter, motor torque
/// through a 5 ms filter; the pipe torque estimate τ0 = τ_motor − J α is high-passed (20 s) and
/// low-passed (5 ms), and the speed error becomes e = ω_sp − ω − 0.25 τ0 / Z, so the top drive
/// yields to torque waves like an absorbing boundary. Torque is clamped to [0, Tmax].
#[derive(Debug, Clone)]
pub struct ZTorque {
    pid: Pid,
    j_top: f64,
    impedance: f64,
    factor: f64,
    speed: LowPass1,
    torque: LowPass1,
    tau_hp: HighPass1,
    tau_lp: LowPass1,
    omega_prev: Option<f64>,
}

/// ZTorque's filter time constants [s] and pipe-torque weight.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ZTorqueFilters {
    pub speed: f64,
    pub torque: f64,
    pub highpass: f64,
    pub factor: f64,
}

impl ZTorque {
    pub fn new(
        kp: f64,
        ki: f64,
        j_top: f64,
        impedance: f64,
        f: ZTorqueFilters,
        max_torque: f64,
    ) -> Self {
        Self {
            pid: Pid::new(pi(kp, ki), 0.0, max_torque),
            j_top,
            impedance,
            factor: f.factor,
            speed: LowPass1::new(f.speed),
            torque: LowPass1::new(f.torque),
            tau_hp: HighPass1::new(f.highpass),
            tau_lp: LowPass1::new(f.torque),
            omega_prev: None,
        }
    }
}

impl Controller for ZTorque {
    fn name(&self) -> &'static str {
        "ztorque"
    }
    fn reset(&mut self) {
        self.pid.reset();
        self.speed.reset();
        self.torque.reset();
        self.tau_hp.reset();
        self.tau_lp.reset();
        self.omega_prev = None;
    }
    fn update(&mut self, m: &Measurement, setpoint: f64, dt: f64) -> Command {
        let w = self.speed.update(m.omega_top, dt);
        let alpha = self.omega_prev.replace(w).map_or(0.0, |p| (w - p) / dt);
        let tau_motor = self.torque.update(m.motor_torque, dt);
        let tau0 = self
            .tau_lp
            .update(self.tau_hp.update(tau_motor - self.j_top * alpha, dt), dt);
        let e = setpoint - w - self.factor * tau0 / self.impedance;
        Command::Torque(self.pid.update(e, dt))
    }
}
