//! The thesis's gain-scheduled bit-speed PID (Figs. 3.6-3.8): one gain set for a smooth
//! start-up, another for fast rejection of the bit-rock load, chosen by a scheduling variable
//! (torque on bit in simulation, bit speed on the rig).

use super::drive::Command;
use super::filters::LowPass1;
use super::pid::{Pid, PidGains};
use super::{Controller, Measurement};

crate::param_enum! {
    /// What the schedule is indexed by: torque on bit (simulation, thesis Fig. 3.6) or bit
    /// speed (the rig).
    pub enum ScheduleVariable {
        TorqueOnBit = "torque_on_bit",
        BitSpeed = "bit_speed",
    }
}

/// Gain sets at breakpoints of the scheduling variable.
#[derive(Debug, Clone, PartialEq)]
pub struct Schedule {
    pub variable: ScheduleVariable,
    /// Linear interpolation between breakpoints, or switch at each breakpoint.
    pub interpolate: bool,
    /// Strictly increasing (validated by the parameter cross-check).
    pub breakpoints: Vec<f64>,
    pub gains: Vec<PidGains>,
}

impl Schedule {
    /// The gains at scheduling value `x`, held constant beyond the end breakpoints.
    pub fn gains_at(&self, x: f64) -> PidGains {
        let b = &self.breakpoints;
        let last = b.len() - 1;
        if x <= b[0] {
            return self.gains[0];
        }
        if x >= b[last] {
            return self.gains[last];
        }
        let k = b.partition_point(|&v| v <= x) - 1;
        if !self.interpolate {
            return self.gains[k];
        }
        let s = (x - b[k]) / (b[k + 1] - b[k]);
        let (g0, g1) = (self.gains[k], self.gains[k + 1]);
        let lerp = |a: f64, b: f64| a + s * (b - a);
        PidGains {
            kp: lerp(g0.kp, g1.kp),
            ki: lerp(g0.ki, g1.ki),
            kd: lerp(g0.kd, g1.kd),
            n: g0.n,
        }
    }
}

/// Gain-scheduled PID on bit speed with a ramped setpoint for start-up.
#[derive(Debug, Clone)]
pub struct GainScheduled {
    schedule: Schedule,
    pid: Pid,
    /// [rad/s²]; 0 applies setpoint steps at once.
    ramp_rate: f64,
    reference: Option<f64>,
    /// The scheduling variable is smoothed so that the stick-slip it should cure cannot make
    /// the gains chatter.
    var_filter: LowPass1,
}

impl GainScheduled {
    pub fn new(schedule: Schedule, ramp_rate: f64, max_torque: f64) -> Self {
        let g0 = schedule.gains[0];
        Self {
            schedule,
            pid: Pid::new(g0, -max_torque, max_torque),
            ramp_rate,
            reference: None,
            var_filter: LowPass1::new(0.2),
        }
    }

    pub fn schedule(&self) -> &Schedule {
        &self.schedule
    }

    /// Replaces the schedule live; the PID carries over bumplessly.
    pub fn set_schedule(&mut self, schedule: Schedule) {
        self.schedule = schedule;
    }

    pub fn active_gains(&self) -> PidGains {
        self.pid.gains()
    }

    /// The ramped reference the PID currently tracks [rad/s].
    pub fn reference(&self) -> Option<f64> {
        self.reference
    }
}

impl Controller for GainScheduled {
    fn name(&self) -> &'static str {
        "gain_scheduled"
    }
    fn reset(&mut self) {
        self.pid.reset();
        self.reference = None;
        self.var_filter.reset();
    }
    fn update(&mut self, m: &Measurement, setpoint: f64, dt: f64) -> Command {
        let r = self.reference.get_or_insert(m.omega_bit);
        *r = if self.ramp_rate > 0.0 {
            let step = self.ramp_rate * dt;
            *r + (setpoint - *r).clamp(-step, step)
        } else {
            setpoint
        };
        let r = *r;
        let x = match self.schedule.variable {
            ScheduleVariable::TorqueOnBit => m.torque_on_bit.abs(),
            ScheduleVariable::BitSpeed => m.omega_bit.abs(),
        };
        let x = self.var_filter.update(x, dt);
        let g = self.schedule.gains_at(x);
        if g != self.pid.gains() {
            self.pid.set_gains(g);
        }
        Command::Torque(self.pid.update(r - m.omega_bit, dt))
    }
    fn retune(&mut self, p: &super::ControllerParams) -> bool {
        // The next update picks the gains at the current scheduling variable; Pid::set_gains
        // carries the output over.
        self.set_schedule(super::schedule(p));
        self.ramp_rate = p.startup_ramp_rate;
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn schedule(interpolate: bool) -> Schedule {
        let g = |kp: f64| PidGains {
            kp,
            ki: kp / 10.0,
            kd: 0.0,
            n: 20.0,
        };
        Schedule {
            variable: ScheduleVariable::TorqueOnBit,
            interpolate,
            breakpoints: vec![0.0, 100.0, 200.0],
            gains: vec![g(1.0), g(3.0), g(5.0)],
        }
    }

    #[test]
    fn interpolates_or_switches_between_breakpoints() {
        let s = schedule(true);
        assert_eq!(s.gains_at(-5.0).kp, 1.0);
        assert!((s.gains_at(50.0).kp - 2.0).abs() < 1e-12);
        assert!((s.gains_at(150.0).ki - 0.4).abs() < 1e-12);
        assert_eq!(s.gains_at(1e6).kp, 5.0);
        let s = schedule(false);
        assert_eq!(s.gains_at(99.0).kp, 1.0);
        assert_eq!(s.gains_at(100.0).kp, 3.0);
    }

    #[test]
    fn start_up_ramps_the_reference() {
        let mut c = GainScheduled::new(schedule(true), 0.5, 1e9);
        let m = Measurement::default();
        for _ in 0..1000 {
            c.update(&m, 6.0, 0.01);
        }
        assert!((c.reference().unwrap() - 5.0).abs() < 1e-9);
    }

    #[test]
    fn switching_gains_is_bumpless() {
        let mut c = GainScheduled::new(schedule(false), 0.0, 1e9);
        let mut m = Measurement {
            omega_bit: 5.0,
            ..Default::default()
        };
        let mut u = 0.0;
        for _ in 0..100 {
            if let Command::Torque(t) = c.update(&m, 6.0, 0.01) {
                u = t;
            }
        }
        // The TOB jumps past a breakpoint: gains switch 1 → 5 but the torque must not jump.
        m.torque_on_bit = 1e4;
        let mut jumps = 0.0f64;
        for _ in 0..200 {
            if let Command::Torque(t) = c.update(&m, 6.0, 0.01) {
                jumps = jumps.max((t - u).abs());
                u = t;
            }
        }
        assert!(jumps < 0.1, "largest step between periods {jumps}");
    }
}
