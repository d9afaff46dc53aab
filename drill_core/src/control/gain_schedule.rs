//! The thesis's gain-scheduled bit-speed PID (Figs. 3.6-3.8): one gain set for a smooth
//! start-up, another for fast rejection of the bit-rock load, chosen by a scheduling variable
//! (torque on bit in simulation, bit speed on the rig).
//!
//! On the field's DC drive the PID's output is motor torque. A speed-loop drive (the rig's)
//! takes a speed reference instead, and there the PID's output is a correction to the motor
//! speed the drive is asked for, on top of the reference itself: the drive's own loop holds
//! the motor shaft, and the schedule acts on what the string does between motor and bit.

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

/// What the scheduled PID commands.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ScheduleOutput {
    /// Motor torque within ±`max` [N m], its positive ceiling fading to 0 over the last 10 %
    /// below `top_speed_limit` [rad/s] of top-drive speed.
    Torque { max: f64, top_speed_limit: f64 },
    /// A motor-speed reference: the tracked reference plus the PID's correction, within
    /// 0..`max` [rad/s].
    MotorSpeed { max: f64 },
}

/// The fraction of the torque ceiling left at top-drive speed `omega`: 1 up to 90 % of
/// `limit`, falling linearly to 0 at `limit` (a fade rather than a cut, so that the torque
/// does not chatter on and off at the limit).
fn governor(limit: f64, omega: f64) -> f64 {
    if limit.is_finite() {
        ((limit - omega) / (0.1 * limit)).clamp(0.0, 1.0)
    } else {
        1.0
    }
}

/// Gain-scheduled PID on bit speed with a ramped setpoint for start-up.
#[derive(Debug, Clone)]
pub struct GainScheduled {
    schedule: Schedule,
    output: ScheduleOutput,
    pid: Pid,
    /// [rad/s²]; 0 applies setpoint steps at once.
    ramp_rate: f64,
    reference: Option<f64>,
    /// The scheduling variable is smoothed so that the stick-slip it should cure cannot make
    /// the gains chatter.
    var_filter: LowPass1,
    /// The command to continue from at the next update, when taking over a running loop.
    takeover: Option<f64>,
}

impl GainScheduled {
    pub fn new(schedule: Schedule, ramp_rate: f64, output: ScheduleOutput) -> Self {
        let g0 = schedule.gains[0];
        let (lo, hi) = match output {
            ScheduleOutput::Torque { max, .. } => (-max, max),
            ScheduleOutput::MotorSpeed { max } => (-max, max),
        };
        Self {
            schedule,
            output,
            pid: Pid::new(g0, lo, hi),
            ramp_rate,
            reference: None,
            var_filter: LowPass1::new(0.2),
            takeover: None,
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
        self.takeover = None;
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
            match self.output {
                ScheduleOutput::Torque { .. } => self.pid.set_gains(g),
                // The feedforward carries the operating point and the correction is small, so
                // letting it follow interpolated gains costs no bump worth absorbing; absorbing
                // them drifted the rig 3.3 rad/s above a 15.7 rad/s setpoint, the chain's
                // quantisation noise rectified through the gain changes.
                ScheduleOutput::MotorSpeed { .. } => self.pid.set_gains_unabsorbed(g),
            }
        }
        let e = r - m.omega_bit;
        match self.output {
            ScheduleOutput::Torque {
                max,
                top_speed_limit,
            } => {
                // A governor: the loop on bit speed would otherwise drive the top drive as
                // fast as a breakaway asks (taking over mid-stick, say) until the plant's
                // overspeed trip stops it. The ceiling moves the PID's limit, so its
                // anti-windup stops the integral while the governor holds the torque.
                self.pid.out_max = max * governor(top_speed_limit, m.omega_top);
                if let Some(u) = self.takeover.take() {
                    self.pid.preload_at(u, e);
                }
                Command::Torque(self.pid.update(e, dt))
            }
            ScheduleOutput::MotorSpeed { max } => {
                // The correction's limits follow the reference, so that the integral stops
                // winding when the whole reference reaches the stage's end.
                self.pid.out_min = -r.clamp(0.0, max);
                self.pid.out_max = max - r.clamp(0.0, max);
                if let Some(u) = self.takeover.take() {
                    self.pid.preload_at(u - r, e);
                }
                Command::MotorSpeed(r + self.pid.update(e, dt))
            }
        }
    }
    fn take_over(&mut self, m: &Measurement, previous: Command) {
        self.reference = Some(m.omega_top);
        // Continue from the command the drive was following: the same kind as is, else what
        // the machine delivered (the motor's torque, or its speed for a speed-loop drive).
        self.takeover = Some(match (self.output, previous) {
            (ScheduleOutput::Torque { .. }, Command::Torque(t)) => t,
            (ScheduleOutput::Torque { .. }, _) => m.motor_torque,
            (ScheduleOutput::MotorSpeed { .. }, Command::MotorSpeed(w)) => w,
            (ScheduleOutput::MotorSpeed { .. }, _) => m.omega_top,
        });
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
        let mut c = GainScheduled::new(
            schedule(true),
            0.5,
            ScheduleOutput::Torque {
                max: 1e9,
                top_speed_limit: f64::INFINITY,
            },
        );
        let m = Measurement::default();
        for _ in 0..1000 {
            c.update(&m, 6.0, 0.01);
        }
        assert!((c.reference().unwrap() - 5.0).abs() < 1e-9);
    }

    #[test]
    fn switching_gains_is_bumpless() {
        let mut c = GainScheduled::new(
            schedule(false),
            0.0,
            ScheduleOutput::Torque {
                max: 1e9,
                top_speed_limit: f64::INFINITY,
            },
        );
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

    fn torque(c: &mut GainScheduled, m: &Measurement) -> f64 {
        match c.update(m, 6.0, 0.01) {
            Command::Torque(t) => t,
            other => panic!("a DC-drive schedule commands torque, not {other:?}"),
        }
    }

    #[test]
    fn taking_over_a_running_loop_starts_from_its_command() {
        let out = ScheduleOutput::Torque {
            max: 1e9,
            top_speed_limit: f64::INFINITY,
        };
        // Stuck bit, top drive at 6 rad/s, the motor delivering 8 kN m under a voltage command.
        let m = Measurement {
            omega_top: 6.0,
            motor_torque: 8000.0,
            torque_on_bit: 5e3,
            ..Default::default()
        };
        let mut fresh = GainScheduled::new(schedule(true), 0.5, out);
        assert!(
            torque(&mut fresh, &m).abs() < 100.0,
            "a fresh loop starts from rest"
        );
        let mut c = GainScheduled::new(schedule(true), 0.5, out);
        c.take_over(&m, Command::Voltage(400.0));
        let first = torque(&mut c, &m);
        // The first period adds only its own integral step (ki 0.5 x 6 rad/s x 0.01 s).
        assert!((first - 8000.0).abs() < 0.1, "{first}");
        // A torque command of the previous controller carries over as it was.
        let mut c = GainScheduled::new(schedule(true), 0.5, out);
        c.take_over(&m, Command::Torque(7000.0));
        assert!((torque(&mut c, &m) - 7000.0).abs() < 0.1);
        // After a reset the next start is from rest again.
        c.take_over(&m, Command::Torque(7000.0));
        c.reset();
        assert!(torque(&mut c, &m).abs() < 100.0);
    }

    #[test]
    fn the_governor_fades_the_torque_to_nothing_at_the_top_drive_speed_limit() {
        let out = ScheduleOutput::Torque {
            max: 1e4,
            top_speed_limit: 20.0,
        };
        // The bit far below the setpoint asks for all the torque there is.
        let at = |omega_top: f64| Measurement {
            omega_top,
            omega_bit: -1e5,
            ..Default::default()
        };
        let mut c = GainScheduled::new(schedule(false), 0.0, out);
        for (w, ceiling) in [
            (10.0, 1e4),
            (18.0, 1e4),
            (19.0, 5e3),
            (20.0, 0.0),
            (30.0, 0.0),
        ] {
            let t = torque(&mut c, &at(w));
            assert!(
                (t - ceiling).abs() < 1e-6,
                "at {w} rad/s: {t} N m, ceiling {ceiling}"
            );
        }
        // The integral did not wind up while governed: with the bit back on the setpoint the
        // torque is what the error asks for (nothing), not a stored surplus.
        let on_setpoint = Measurement {
            omega_top: 10.0,
            omega_bit: 6.0,
            ..Default::default()
        };
        assert!(torque(&mut c, &on_setpoint).abs() < 1e-6);
        // Braking torque is never cut.
        let braking = Measurement {
            omega_top: 30.0,
            omega_bit: 1e5,
            ..Default::default()
        };
        assert!(torque(&mut GainScheduled::new(schedule(false), 0.0, out), &braking) < 0.0);
    }

    #[test]
    fn on_a_speed_loop_the_output_is_the_reference_plus_a_correction_within_the_stage() {
        let g = PidGains {
            kp: 0.5,
            ki: 0.0,
            kd: 0.0,
            n: 20.0,
        };
        let s = Schedule {
            variable: ScheduleVariable::BitSpeed,
            interpolate: true,
            breakpoints: vec![0.0],
            gains: vec![g],
        };
        let mut c = GainScheduled::new(s, 0.0, ScheduleOutput::MotorSpeed { max: 30.0 });
        let at = |w: f64| Measurement {
            omega_bit: w,
            ..Default::default()
        };
        // The bit lags the 10 rad/s setpoint by 2 rad/s: 10 + 0.5 x 2.
        c.update(&at(10.0), 10.0, 0.01);
        let Command::MotorSpeed(w) = c.update(&at(8.0), 10.0, 0.01) else {
            panic!("a speed-loop schedule sends speed references")
        };
        assert!((w - 11.0).abs() < 1e-12, "{w}");
        // However far the bit lags, the reference stays within the stage's 0..30 rad/s.
        let Command::MotorSpeed(w) = c.update(&at(-100.0), 10.0, 0.01) else {
            unreachable!()
        };
        assert!((w - 30.0).abs() < 1e-12, "{w}");
        let Command::MotorSpeed(w) = c.update(&at(100.0), 10.0, 0.01) else {
            unreachable!()
        };
        assert!(w.abs() < 1e-12, "{w}");
    }

    #[test]
    fn interpolated_gains_do_not_turn_measurement_noise_into_drift_on_a_speed_loop() {
        // kp falls from 3 to 1 across the setpoint, and the measured bit speed jitters around
        // the setpoint by the encoders' one-count step. With no integral gain nothing may
        // accumulate: the mean reference stays the setpoint.
        let g = |kp: f64| PidGains {
            kp,
            ki: 0.0,
            kd: 0.0,
            n: 20.0,
        };
        let s = Schedule {
            variable: ScheduleVariable::BitSpeed,
            interpolate: true,
            breakpoints: vec![14.0, 17.0],
            gains: vec![g(3.0), g(1.0)],
        };
        let mut c = GainScheduled::new(s, 0.0, ScheduleOutput::MotorSpeed { max: 40.0 });
        let (setpoint, step) = (15.7, 0.092);
        let mut sum = 0.0;
        let n = 30_000;
        for k in 0..n {
            // A deterministic pattern of -1, 0, +1 counts whose mean is zero.
            let noise = [-1.0, 0.0, 1.0, 1.0, 0.0, -1.0, 0.0][k % 7] * step;
            let m = Measurement {
                omega_bit: setpoint + noise,
                ..Default::default()
            };
            let Command::MotorSpeed(w) = c.update(&m, setpoint, 1.0 / 30.0) else {
                unreachable!()
            };
            sum += w;
        }
        let mean = sum / n as f64;
        assert!((mean - setpoint).abs() < 1e-3, "mean reference {mean}");
        assert_eq!(c.pid.terms().i, 0.0);
    }
}
