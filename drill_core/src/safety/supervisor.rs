//! The plant's protection: interlocks that trip the drive when the physics exceeds a machine
//! limit, and a watchdog that ramps the drive down when the controller falls silent.
//!
//! A trip latches: the drive stays cut (and the brake applied, if `limits.trip_action` says so)
//! until [`Supervisor::reset`] is asked for and the cause has gone, because a string that just
//! overspun or overtwisted needs an operator's look before it turns again. The watchdog does not
//! latch: commands arriving again return the plant to normal service.
//!
//! Time is the plant's clock (simulated seconds), so the protection acts on the same physics at
//! any real-time factor.

use super::limits::{Limits, TripAction};
use crate::model::BrakeCommand;

/// The protection state.
#[derive(Debug, Clone, PartialEq)]
pub enum Protection {
    Normal,
    /// The controller has been silent since `since` (its last command plus the timeout); the
    /// voltage ramps from `from` to 0.
    Watchdog {
        since: f64,
        from: f64,
    },
    Tripped {
        reason: String,
    },
}

impl Protection {
    pub fn name(&self) -> &'static str {
        match self {
            Protection::Normal => "normal",
            Protection::Watchdog { .. } => "watchdog",
            Protection::Tripped { .. } => "tripped",
        }
    }
}

/// What the plant applies this step.
#[derive(Debug, Clone, PartialEq)]
pub struct Decision {
    /// Armature voltage to apply [V].
    pub voltage: f64,
    /// A brake command to apply now (on a trip with `trip_action: brake`).
    pub brake: Option<BrakeCommand>,
    /// Set when the state changed this step: what to log and publish.
    pub changed: Option<String>,
}

#[derive(Debug, Clone)]
pub struct Supervisor {
    limits: Limits,
    brake_force: f64,
    state: Protection,
    /// Time and value of the last voltage command.
    last_command: Option<(f64, f64)>,
}

impl Supervisor {
    /// `brake_force` is what a `brake` trip applies (the plant's brake.max_force).
    pub fn new(limits: Limits, brake_force: f64) -> Self {
        Self {
            limits,
            brake_force,
            state: Protection::Normal,
            last_command: None,
        }
    }

    /// New limits from a parameter change; the state is kept (a trip stays latched).
    pub fn reconfigure(&mut self, limits: Limits, brake_force: f64) {
        self.limits = limits;
        self.brake_force = brake_force;
    }

    pub fn state(&self) -> &Protection {
        &self.state
    }

    pub fn limits(&self) -> &Limits {
        &self.limits
    }

    /// Seconds since the last command at `t`; None before the first.
    pub fn command_age(&self, t: f64) -> Option<f64> {
        self.last_command.map(|(tc, _)| t - tc)
    }

    /// A voltage command arrived at `t`. Ends a watchdog ramp; a trip stays.
    pub fn command(&mut self, t: f64, voltage: f64) -> Option<String> {
        self.last_command = Some((t, voltage));
        if let Protection::Watchdog { since, .. } = self.state {
            self.state = Protection::Normal;
            return Some(format!(
                "controller back after {:.3} s of silence: normal service",
                t - since + self.limits.watchdog_timeout
            ));
        }
        None
    }

    fn violation(&self, omega_top: f64, string_torque: f64) -> Option<String> {
        let l = &self.limits;
        if !omega_top.is_finite() || omega_top.abs() > l.max_top_drive_speed {
            Some(format!(
                "top-drive speed {omega_top:.3} rad/s beyond limits.max_top_drive_speed {} rad/s",
                l.max_top_drive_speed
            ))
        } else if !string_torque.is_finite() || string_torque.abs() > l.max_string_torque {
            Some(format!(
                "string torque {string_torque:.1} N m beyond limits.max_string_torque {} N m",
                l.max_string_torque
            ))
        } else {
            None
        }
    }

    /// The voltage to apply at `t` given the state of the string and the controller's latest
    /// command `commanded` [V].
    pub fn step(&mut self, t: f64, omega_top: f64, string_torque: f64, commanded: f64) -> Decision {
        if let Protection::Tripped { .. } = self.state {
            return Decision {
                voltage: 0.0,
                brake: None,
                changed: None,
            };
        }
        if let Some(why) = self.violation(omega_top, string_torque) {
            let brake =
                (self.limits.trip_action == TripAction::Brake).then_some(BrakeCommand::Sudden {
                    force: self.brake_force,
                });
            let action = match brake {
                Some(_) => format!("drive cut, brake applied at {} N", self.brake_force),
                None => "drive cut".to_string(),
            };
            self.state = Protection::Tripped {
                reason: why.clone(),
            };
            return Decision {
                voltage: 0.0,
                brake,
                changed: Some(format!("TRIP at t = {t:.3} s: {why}; {action}")),
            };
        }
        let timeout = self.limits.watchdog_timeout;
        match (self.state.clone(), self.last_command) {
            (Protection::Watchdog { since, from }, _) => Decision {
                voltage: from * (1.0 - (t - since) / self.limits.watchdog_ramp_time).max(0.0),
                brake: None,
                changed: None,
            },
            (_, Some((tc, v))) if timeout > 0.0 && t - tc > timeout => {
                self.state = Protection::Watchdog {
                    since: tc + timeout,
                    from: v,
                };
                Decision {
                    voltage: v
                        * (1.0 - (t - tc - timeout) / self.limits.watchdog_ramp_time).max(0.0),
                    brake: None,
                    changed: Some(format!(
                        "WATCHDOG at t = {t:.3} s: no command from the controller for {:.3} s \
                         (watchdog.timeout {timeout} s); ramping {v:.3} V to 0 over {} s",
                        t - tc,
                        self.limits.watchdog_ramp_time
                    )),
                }
            }
            _ => Decision {
                voltage: commanded,
                brake: None,
                changed: None,
            },
        }
    }

    /// Clears a trip if its cause has gone; the controller's next command then drives again.
    pub fn reset(&mut self, t: f64, omega_top: f64, string_torque: f64) -> Result<String, String> {
        match &self.state {
            Protection::Tripped { reason } => {
                if let Some(why) = self.violation(omega_top, string_torque) {
                    return Err(format!("trip stays: {why}"));
                }
                let msg = format!("trip cleared at t = {t:.3} s (was: {reason})");
                self.state = Protection::Normal;
                // The last command predates the trip; a fresh one must come before the drive
                // is used, and the watchdog judges silence from now.
                self.last_command = self.last_command.map(|(_, v)| (t, v));
                Ok(msg)
            }
            _ => Ok("no trip to clear".into()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits() -> Limits {
        Limits {
            max_top_drive_speed: 10.0,
            max_string_torque: 100.0,
            watchdog_timeout: 0.1,
            watchdog_ramp_time: 1.0,
            ..Limits::default()
        }
    }

    #[test]
    fn commands_pass_while_within_the_limits() {
        let mut s = Supervisor::new(limits(), 5.0);
        s.command(0.0, 12.0);
        let d = s.step(0.05, 6.0, 50.0, 12.0);
        assert_eq!((d.voltage, d.brake, d.changed), (12.0, None, None));
        assert_eq!(s.state(), &Protection::Normal);
    }

    #[test]
    fn overspeed_trips_cuts_the_drive_and_latches_until_a_reset_when_clear() {
        let mut s = Supervisor::new(limits(), 5.0);
        s.command(0.0, 12.0);
        let d = s.step(0.01, 10.5, 0.0, 12.0);
        assert_eq!(d.voltage, 0.0);
        assert_eq!(d.brake, None, "cut_drive does not brake");
        assert!(d.changed.unwrap().contains("max_top_drive_speed"));
        // Latched: back within the limit and commanded, the drive stays cut.
        s.command(0.02, 12.0);
        assert_eq!(s.step(0.03, 3.0, 0.0, 12.0).voltage, 0.0);
        // A reset while the cause persists is refused and changes nothing.
        let e = s.reset(0.04, 11.0, 0.0).unwrap_err();
        assert!(e.contains("trip stays"), "{e}");
        assert!(matches!(s.state(), Protection::Tripped { .. }));
        assert!(s.reset(0.05, 3.0, 0.0).unwrap().contains("cleared"));
        assert_eq!(s.step(0.06, 3.0, 0.0, 12.0).voltage, 12.0);
    }

    #[test]
    fn overtwist_trips_and_a_brake_action_applies_the_brake() {
        let l = Limits {
            trip_action: TripAction::Brake,
            ..limits()
        };
        let mut s = Supervisor::new(l, 5.0);
        let d = s.step(0.0, 1.0, -150.0, 3.0);
        assert_eq!(d.voltage, 0.0);
        assert_eq!(d.brake, Some(BrakeCommand::Sudden { force: 5.0 }));
        assert!(d.changed.unwrap().contains("max_string_torque"));
        // The brake is applied once, at the trip.
        assert_eq!(s.step(0.01, 1.0, 0.0, 3.0).brake, None);
    }

    #[test]
    fn not_a_number_in_the_state_trips() {
        let mut s = Supervisor::new(limits(), 5.0);
        assert_eq!(s.step(0.0, f64::NAN, 0.0, 3.0).voltage, 0.0);
        assert!(matches!(s.state(), Protection::Tripped { .. }));
    }

    #[test]
    fn the_watchdog_waits_for_a_first_command_then_ramps_down_and_recovers() {
        let mut s = Supervisor::new(limits(), 5.0);
        // Never commanded: nothing to watch (the plant holds its initial voltage).
        assert_eq!(s.step(10.0, 0.0, 0.0, 0.0).changed, None);
        s.command(10.0, 8.0);
        assert_eq!(
            s.step(10.1, 6.0, 0.0, 8.0).voltage,
            8.0,
            "at the timeout: still normal"
        );
        let d = s.step(10.2, 6.0, 0.0, 8.0);
        assert!(d.changed.unwrap().contains("WATCHDOG"));
        // Ramping since 10.1 over 1 s: 10 % down at 10.2, half at 10.6, zero from 11.1 on.
        assert!((d.voltage - 7.2).abs() < 1e-9, "{}", d.voltage);
        assert!((s.step(10.6, 6.0, 0.0, 8.0).voltage - 4.0).abs() < 1e-9);
        assert_eq!(s.step(11.5, 6.0, 0.0, 8.0).voltage, 0.0);
        assert_eq!(s.state().name(), "watchdog");
        let back = s.command(11.6, 9.0).unwrap();
        assert!(back.contains("controller back"), "{back}");
        assert_eq!(s.step(11.61, 6.0, 0.0, 9.0).voltage, 9.0);
    }

    #[test]
    fn a_zero_timeout_turns_the_watchdog_off() {
        let l = Limits {
            watchdog_timeout: 0.0,
            ..limits()
        };
        let mut s = Supervisor::new(l, 5.0);
        s.command(0.0, 8.0);
        assert_eq!(s.step(100.0, 6.0, 0.0, 8.0).voltage, 8.0);
    }
}
