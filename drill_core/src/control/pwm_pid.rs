//! The thesis's own rig controller (§4.3, Table 4.2 "closed loop with PWM", L1024-1029): a PID
//! on bit speed whose output is the Arduino's PWM duty in counts. LabVIEW clamped the PID output
//! to 0-20 (L995), and the counts reach the drive as its speed-loop setpoint V_in: 8-bit PWM of
//! 5 V gives 5/255 V a count (an inferred reading, docs/model.md). No feedforward: the
//! integral carries the operating point, as LabVIEW's PID did.

use super::drive::{Command, PwmStage};
use super::pid::{Pid, PidGains};
use super::{Controller, Measurement};

/// PID on bit speed, in PWM counts, sent as V_in.
#[derive(Debug, Clone)]
pub struct PwmPid {
    pid: Pid,
    stage: PwmStage,
}

impl PwmPid {
    /// `gains` in counts per rad/s (kp), per rad (ki) and per rad/s² (kd).
    pub fn new(gains: PidGains, stage: PwmStage) -> Self {
        Self {
            pid: Pid::new(gains, 0.0, stage.max_counts),
            stage,
        }
    }

    /// The PID's output before the stage [counts].
    pub fn counts(&self) -> f64 {
        let t = self.pid.terms();
        (t.p + t.i + t.d).clamp(0.0, self.stage.max_counts)
    }
}

impl Controller for PwmPid {
    fn name(&self) -> &'static str {
        "pid_pwm"
    }
    fn reset(&mut self) {
        self.pid.reset();
    }
    fn update(&mut self, m: &Measurement, setpoint: f64, dt: f64) -> Command {
        let counts = self.pid.update(setpoint - m.omega_bit, dt);
        Command::Voltage(self.stage.voltage(counts))
    }
    fn retune(&mut self, p: &super::ControllerParams) -> bool {
        if p.pid_pwm.stage() != self.stage {
            return false;
        }
        self.pid.set_gains(p.pid_pwm.gains());
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stage(whole: bool) -> PwmStage {
        PwmStage {
            max_counts: 20.0,
            volts_per_count: 5.0 / 255.0,
            whole_counts: whole,
        }
    }

    fn at(omega_bit: f64) -> Measurement {
        Measurement {
            omega_bit,
            ..Default::default()
        }
    }

    #[test]
    fn the_stage_clamps_to_0_20_counts_and_rounds_only_when_asked() {
        let s = stage(false);
        assert_eq!(s.voltage(-3.0), 0.0);
        assert!((s.voltage(25.0) - 20.0 * 5.0 / 255.0).abs() < 1e-15);
        assert!((s.voltage(5.4) - 5.4 * 5.0 / 255.0).abs() < 1e-15);
        assert!((stage(true).voltage(5.4) - 5.0 * 5.0 / 255.0).abs() < 1e-15);
        assert!((stage(true).voltage(5.6) - 6.0 * 5.0 / 255.0).abs() < 1e-15);
    }

    #[test]
    fn a_proportional_step_is_kp_times_the_error_in_counts() {
        let g = PidGains {
            kp: 0.5,
            ki: 0.0,
            kd: 0.0,
            n: 20.0,
        };
        let mut c = PwmPid::new(g, stage(false));
        let Command::Voltage(v) = c.update(&at(6.0), 10.0, 1.0 / 30.0) else {
            panic!("a PWM controller commands voltage")
        };
        assert!((v - 2.0 * 5.0 / 255.0).abs() < 1e-12, "{v}");
        assert!((c.counts() - 2.0).abs() < 1e-12);
    }

    #[test]
    fn the_integral_holds_at_the_clamp_and_leaves_it_when_the_error_reverses() {
        let g = PidGains {
            kp: 0.0,
            ki: 10.0,
            kd: 0.0,
            n: 20.0,
        };
        let mut c = PwmPid::new(g, stage(false));
        // A large error for 10 s drives the output to 20 counts and no further.
        for _ in 0..300 {
            c.update(&at(0.0), 10.0, 1.0 / 30.0);
        }
        assert!((c.counts() - 20.0).abs() < 1e-9, "{}", c.counts());
        // One period of reversed error takes it below the clamp at once: no wound-up integral.
        c.update(&at(13.0), 10.0, 1.0 / 30.0);
        assert!(c.counts() < 20.0, "{}", c.counts());
    }
}
