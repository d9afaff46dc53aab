//! The lab rig's brake, which emulates bit-rock contact on the lower disc (thesis §4.1).
//!
//! A solenoid closes the pads at once ("sudden"); a linear actuator raises the force over a
//! few seconds ("ramp"). The pads press on the disc at two contact points (Fig. 4.6), so the
//! torque scale is `contact_points · pad_friction · force · effective_radius`.

use std::fmt;

/// What the brake is asked to do.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BrakeCommand {
    /// Step the normal force to `force` [N].
    Sudden { force: f64 },
    /// Raise (or lower) the force linearly to `force` [N] over `ramp_time` [s].
    Ramp { force: f64, ramp_time: f64 },
    /// Force back to zero at once.
    Release,
}

/// Why a brake command was refused.
#[derive(Debug, Clone, PartialEq)]
pub struct BrakeError(pub String);

impl fmt::Display for BrakeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for BrakeError {}

/// The brake force as a piecewise-linear function of time: `from` at `t0`, `to` at `t1`,
/// less `relief`, the easing that WOB regulation asks of the rig's brake (thesis L1043).
///
/// The plant evaluates it inside every integrator stage, so a ramp is integrated exactly
/// rather than held over a control period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceProfile {
    pub t0: f64,
    pub t1: f64,
    pub from: f64,
    pub to: f64,
    /// [N] taken off the commanded force, held between control updates; never below 0 N.
    pub relief: f64,
}

impl ForceProfile {
    pub const ZERO: Self = Self {
        t0: 0.0,
        t1: 0.0,
        from: 0.0,
        to: 0.0,
        relief: 0.0,
    };

    /// Normal force [N] at time `t`: the command eased by `relief`.
    #[inline]
    pub fn force_at(&self, t: f64) -> f64 {
        if self.relief == 0.0 {
            self.commanded_at(t)
        } else {
            (self.commanded_at(t) - self.relief).max(0.0)
        }
    }

    /// The commanded normal force [N] at time `t`, before any easing.
    #[inline]
    pub fn commanded_at(&self, t: f64) -> f64 {
        if t >= self.t1 {
            self.to
        } else if t <= self.t0 {
            self.from
        } else {
            self.from + (self.to - self.from) * (t - self.t0) / (self.t1 - self.t0)
        }
    }

    /// d(force)/dt [N/s] at time `t`: the ramp's slope inside it, zero elsewhere (the stiff
    /// integrator's time derivative of the right-hand side).
    #[inline]
    pub fn rate_at(&self, t: f64) -> f64 {
        if t > self.t0 && t < self.t1 && self.commanded_at(t) > self.relief {
            (self.to - self.from) / (self.t1 - self.t0)
        } else {
            0.0
        }
    }
}

/// The brake actuator: turns commands into a force profile.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BrakeActuator {
    profile: ForceProfile,
    /// [N] the largest force the actuator can apply.
    pub max_force: f64,
}

impl BrakeActuator {
    pub fn new(max_force: f64) -> Self {
        Self {
            profile: ForceProfile::ZERO,
            max_force,
        }
    }

    pub fn profile(&self) -> ForceProfile {
        self.profile
    }

    pub fn force_at(&self, t: f64) -> f64 {
        self.profile.force_at(t)
    }

    /// The force commanded at `t` [N], before WOB regulation eases it: what the rig's
    /// controller knows it asked of the actuator.
    pub fn commanded_at(&self, t: f64) -> f64 {
        self.profile.commanded_at(t)
    }

    /// Eases the brake by `relief` [N] until the next call (WOB regulation on the rig); a
    /// value that is not finite or is negative counts as no easing.
    pub fn ease(&mut self, relief: f64) {
        self.profile.relief = if relief.is_finite() {
            relief.max(0.0)
        } else {
            0.0
        };
    }

    /// Applies a command issued at time `t`; a refused command leaves the brake as it was.
    /// The easing stays as it was: it is the regulator's, not the operator's.
    pub fn command(&mut self, cmd: BrakeCommand, t: f64) -> Result<(), BrakeError> {
        let now = self.commanded_at(t);
        let relief = self.profile.relief;
        let check_force = |force: f64| {
            if !force.is_finite() || force < 0.0 || force > self.max_force {
                Err(BrakeError(format!(
                    "brake force {force} N is outside [0, {}] N",
                    self.max_force
                )))
            } else {
                Ok(())
            }
        };
        self.profile = match cmd {
            BrakeCommand::Sudden { force } => {
                check_force(force)?;
                ForceProfile {
                    t0: t,
                    t1: t,
                    from: force,
                    to: force,
                    relief,
                }
            }
            BrakeCommand::Ramp { force, ramp_time } => {
                check_force(force)?;
                if !ramp_time.is_finite() || ramp_time <= 0.0 {
                    return Err(BrakeError(format!(
                        "ramp time {ramp_time} s must be positive (use sudden mode for a step)"
                    )));
                }
                ForceProfile {
                    t0: t,
                    t1: t + ramp_time,
                    from: now,
                    to: force,
                    relief,
                }
            }
            BrakeCommand::Release => ForceProfile {
                t0: t,
                t1: t,
                from: 0.0,
                to: 0.0,
                relief,
            },
        };
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramp_rises_linearly_from_current_force() {
        let mut b = BrakeActuator::new(10.0);
        b.command(BrakeCommand::Sudden { force: 1.0 }, 0.0).unwrap();
        b.command(
            BrakeCommand::Ramp {
                force: 5.0,
                ramp_time: 2.0,
            },
            1.0,
        )
        .unwrap();
        assert_eq!(b.force_at(1.0), 1.0);
        assert_eq!(b.force_at(2.0), 3.0);
        assert_eq!(b.force_at(3.0), 5.0);
        assert_eq!(b.force_at(100.0), 5.0);
        b.command(BrakeCommand::Release, 4.0).unwrap();
        assert_eq!(b.force_at(4.0), 0.0);
    }

    #[test]
    fn easing_takes_off_the_command_and_outlives_new_commands() {
        let mut b = BrakeActuator::new(10.0);
        b.command(BrakeCommand::Sudden { force: 1.0 }, 0.0).unwrap();
        b.ease(0.25);
        assert_eq!(b.force_at(1.0), 0.75);
        assert_eq!(b.commanded_at(1.0), 1.0);
        // A ramp continues from the command, not from the eased force, and stays eased.
        b.command(
            BrakeCommand::Ramp {
                force: 3.0,
                ramp_time: 2.0,
            },
            1.0,
        )
        .unwrap();
        assert_eq!(b.force_at(2.0), 1.75);
        assert_eq!(b.profile().rate_at(2.0), 1.0);
        // More easing than command leaves no force and no slope, never a pull.
        b.ease(5.0);
        assert_eq!(b.force_at(2.0), 0.0);
        assert_eq!(b.profile().rate_at(2.0), 0.0);
        for bad in [f64::NAN, -1.0, f64::INFINITY] {
            b.ease(bad);
            assert_eq!(b.force_at(10.0), 3.0, "easing {bad}");
        }
    }

    #[test]
    fn bad_commands_are_refused_and_change_nothing() {
        let mut b = BrakeActuator::new(10.0);
        b.command(BrakeCommand::Sudden { force: 2.0 }, 0.0).unwrap();
        let before = b;
        assert!(b
            .command(BrakeCommand::Sudden { force: -1.0 }, 1.0)
            .is_err());
        assert!(b
            .command(BrakeCommand::Sudden { force: 11.0 }, 1.0)
            .is_err());
        assert!(b
            .command(BrakeCommand::Sudden { force: f64::NAN }, 1.0)
            .is_err());
        let e = b
            .command(
                BrakeCommand::Ramp {
                    force: 3.0,
                    ramp_time: 0.0,
                },
                1.0,
            )
            .unwrap_err();
        assert!(e.0.contains("ramp time"), "{e}");
        assert_eq!(b, before);
    }
}
