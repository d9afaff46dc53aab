//! The machine's limits and the checks on commands. The limits are the plant's (node
//! `drill_plant`) parameters: the controller reads the same declarations from the plant's section
//! of the params file, so the two can never disagree about what the machine may do.

use crate::params::Range;
use crate::{declare_params, param_enum};

const POSITIVE: Range = Range::Float {
    min: 1e-9,
    max: 1e9,
};

param_enum! {
    /// What the plant does when a limit trips.
    pub enum TripAction {
        CutDrive = "cut_drive",
        Brake = "brake",
    }
}

declare_params! {
    /// Machine limits, interlock action and the controller watchdog.
    pub struct Limits {
        /// Largest top-drive speed; setpoints above it are refused, and the plant trips above it.
        max_top_drive_speed: f64 = "limits.max_top_drive_speed", default 25.0, unit "rad/s", range POSITIVE;
        /// Largest string torque |k (theta_bit - theta_top)|; the plant trips above it.
        max_string_torque: f64 = "limits.max_string_torque", default 60000.0, unit "N m", range POSITIVE;
        /// Largest weight on bit a command may ask for; larger commands are refused.
        max_weight_on_bit: f64 = "limits.max_weight_on_bit", default 300000.0, unit "N", range Range::Float { min: 0.0, max: 1e9 };
        /// On a trip: cut_drive (drive command 0) or brake (cut the drive and apply the brake at brake.max_force).
        trip_action: TripAction = "limits.trip_action", default TripAction::CutDrive, unit "-", range Range::OneOf(TripAction::NAMES);
        /// Controller silence (no drive command) after which the plant ramps the drive down; 0 = off.
        watchdog_timeout: f64 = "watchdog.timeout", default 0.2, unit "s", range Range::Float { min: 0.0, max: 3600.0 };
        /// Time over which the watchdog ramps the drive command from its last value to 0.
        watchdog_ramp_time: f64 = "watchdog.ramp_time", default 5.0, unit "s", range POSITIVE;
    }
}

/// A speed setpoint as the controller may use it: finite, not negative (a drill string turns one
/// way; reversing it unscrews the pipe) and within the machine's top-drive speed.
pub fn check_setpoint(setpoint: f64, limits: &Limits) -> Result<f64, String> {
    if !setpoint.is_finite() {
        return Err(format!("speed setpoint {setpoint} rad/s is not a number"));
    }
    if setpoint < 0.0 {
        return Err(format!(
            "speed setpoint {setpoint} rad/s is negative (reverse rotation is not allowed)"
        ));
    }
    if setpoint > limits.max_top_drive_speed {
        return Err(format!(
            "speed setpoint {setpoint} rad/s is above limits.max_top_drive_speed {} rad/s",
            limits.max_top_drive_speed
        ));
    }
    Ok(setpoint)
}

/// A weight-on-bit command: finite, not negative and within the machine's limit.
pub fn check_wob(wob: f64, limits: &Limits) -> Result<f64, String> {
    if !wob.is_finite() || wob < 0.0 {
        return Err(format!("WOB {wob} N must be a finite number >= 0"));
    }
    if wob > limits.max_weight_on_bit {
        return Err(format!(
            "WOB {wob} N is above limits.max_weight_on_bit {} N",
            limits.max_weight_on_bit
        ));
    }
    Ok(wob)
}

/// Moves towards a target at most `rate` per second (`limits.setpoint_rate`); 0 = at once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlewLimiter {
    pub rate: f64,
    value: Option<f64>,
}

impl SlewLimiter {
    pub fn new(rate: f64) -> Self {
        Self { rate, value: None }
    }

    /// The limited value after `dt`. The first call (and the first after [`Self::reset`]) starts
    /// from `from`, the speed the string turns at, so a loop taking over a turning string does
    /// not ramp it from zero.
    pub fn step(&mut self, target: f64, from: f64, dt: f64) -> f64 {
        let v = self.value.unwrap_or(from);
        let next = if self.rate > 0.0 {
            let d = self.rate * dt.max(0.0);
            v + (target - v).clamp(-d, d)
        } else {
            target
        };
        self.value = Some(next);
        next
    }

    pub fn reset(&mut self) {
        self.value = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn setpoints_outside_the_machine_are_refused_with_the_reason() {
        let l = Limits::default();
        assert_eq!(check_setpoint(6.0, &l), Ok(6.0));
        assert_eq!(check_setpoint(0.0, &l), Ok(0.0));
        for bad in [
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            -1.0,
            25.000_001,
            1e300,
        ] {
            let e = check_setpoint(bad, &l).unwrap_err();
            assert!(e.contains("setpoint"), "{e}");
        }
        assert!(check_setpoint(30.0, &l)
            .unwrap_err()
            .contains("max_top_drive_speed 25"));
    }

    #[test]
    fn wob_commands_outside_the_machine_are_refused() {
        let l = Limits::default();
        assert_eq!(check_wob(97347.0, &l), Ok(97347.0));
        for bad in [f64::NAN, f64::INFINITY, -1.0, 300_001.0] {
            assert!(check_wob(bad, &l).is_err(), "{bad}");
        }
    }

    #[test]
    fn the_slew_limiter_ramps_at_its_rate_and_zero_means_at_once() {
        let mut s = SlewLimiter::new(2.0);
        assert_eq!(s.step(6.0, 0.0, 0.5), 1.0);
        assert_eq!(s.step(6.0, 0.0, 0.5), 2.0);
        let mut v = 0.0;
        for _ in 0..10 {
            v = s.step(6.0, 0.0, 0.5);
        }
        assert_eq!(v, 6.0);
        assert_eq!(s.step(0.0, 0.0, 1.0), 4.0);
        let mut off = SlewLimiter::new(0.0);
        assert_eq!(off.step(6.0, 0.0, 0.1), 6.0);
        let mut taking_over = SlewLimiter::new(1.0);
        assert_eq!(taking_over.step(6.0, 5.5, 0.1), 5.6);
    }
}
