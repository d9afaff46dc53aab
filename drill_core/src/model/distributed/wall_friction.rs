//! Coulomb friction between the string and the borehole wall, resolved per cell per sub-step.
//!
//! The friction is a set-valued law (an inclusion, Aarsnes & Shor 2018 eq. 4): a cell at rest
//! takes whatever torque keeps it at rest, up to the static limit. Resolving it inside the
//! explicit step is what gives a sticking cell exactly zero speed: the torque that would stop
//! the cell within the step is computed, and if the static limit covers it the cell's speed is
//! set to 0.0, not integrated towards it.

use super::DistributedError;

/// How the sliding friction level depends on speed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SlipLaw {
    /// The kinetic level at every sliding speed.
    Coulomb,
    /// The static level below `speed` [rad/s], the kinetic level at and above it: the law of
    /// the source (torsionalWaveStep.m lines 91–93, the paper's eq. 22).
    Threshold { speed: f64 },
    /// Exponential Stribeck decay from the static to the kinetic level with speed scale
    /// `speed` [rad/s].
    Stribeck { speed: f64 },
}

/// Wall friction parameters, the same along the whole string.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallFriction {
    /// Static friction factor μ_s (the source's `mu`, MAIN.m line 31).
    pub static_coefficient: f64,
    /// Kinetic over static friction, in (0, 1] (the source's `fRat`, MAIN.m line 32).
    pub kinetic_ratio: f64,
    pub slip_law: SlipLaw,
    /// [rad/s] a cell slower than this is tested for sticking every sub-step (a Karnopp
    /// band). 0 tests only cells at rest or about to cross zero speed within the step. The
    /// source tests every cell below its speed threshold (torsionalWaveStep.m line 91).
    pub stick_band: f64,
}

impl WallFriction {
    /// No wall friction at all.
    pub const NONE: Self = Self {
        static_coefficient: 0.0,
        kinetic_ratio: 1.0,
        slip_law: SlipLaw::Coulomb,
        stick_band: 0.0,
    };

    pub(super) fn validate(&self) -> Result<(), DistributedError> {
        let param = |name, value, reason| {
            Err(DistributedError::Parameter {
                name,
                value,
                reason,
            })
        };
        if !(self.static_coefficient.is_finite() && self.static_coefficient >= 0.0) {
            return param(
                "wall_friction.static_coefficient",
                self.static_coefficient,
                "must be finite and not negative",
            );
        }
        if !(self.kinetic_ratio > 0.0 && self.kinetic_ratio <= 1.0) {
            return param(
                "wall_friction.kinetic_ratio",
                self.kinetic_ratio,
                "must lie in (0, 1]: kinetic friction above static would make the stick test inconsistent",
            );
        }
        if !(self.stick_band.is_finite() && self.stick_band >= 0.0) {
            return param(
                "wall_friction.stick_band",
                self.stick_band,
                "must be finite and not negative",
            );
        }
        match self.slip_law {
            SlipLaw::Threshold { speed } | SlipLaw::Stribeck { speed }
                if !(speed.is_finite() && speed > 0.0) =>
            {
                param(
                    "wall_friction.slip_law.speed",
                    speed,
                    "must be finite and positive",
                )
            }
            _ => Ok(()),
        }
    }

    /// The sliding friction level at speed magnitude `speed`, as a fraction of the static
    /// level (1 at most, `kinetic_ratio` at least).
    #[inline]
    pub fn slip_fraction(&self, speed: f64) -> f64 {
        match self.slip_law {
            SlipLaw::Coulomb => self.kinetic_ratio,
            SlipLaw::Threshold { speed: v } => {
                if speed < v {
                    1.0
                } else {
                    self.kinetic_ratio
                }
            }
            SlipLaw::Stribeck { speed: v } => {
                self.kinetic_ratio + (1.0 - self.kinetic_ratio) * (-speed / v).exp()
            }
        }
    }

    /// The friction torque [N m] on one cell over one sub-step, and whether the cell is held.
    ///
    /// `omega` is the cell's speed at the start of the step, `drive` the net torque the string
    /// exerts on it (interface torques above minus below), `inertia_rate` its inertia over the
    /// sub-step, m/dt [N m s/rad], and `static_limit` the largest friction torque the wall can
    /// give the cell [N m]. The torque is positive when it opposes positive rotation. When the
    /// cell is held, its speed after the step is exactly zero.
    #[inline]
    pub fn resolve(
        &self,
        omega: f64,
        drive: f64,
        inertia_rate: f64,
        static_limit: f64,
    ) -> (f64, bool) {
        // The friction that brings the cell exactly to rest by the end of the step (viscous
        // damping does no work at zero speed, so it does not enter).
        let required = drive + inertia_rate * omega;
        if omega.abs() > self.stick_band {
            let f = omega.signum() * static_limit * self.slip_fraction(omega.abs());
            // Still turning the same way after the step: plain sliding.
            if (required - f) * omega > 0.0 {
                return (f, false);
            }
        }
        if required.abs() <= static_limit {
            (required, true)
        } else {
            // Breaking away (or reversing through zero): friction opposes the new direction.
            (
                required.signum() * static_limit * self.slip_fraction(0.0),
                false,
            )
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LAW: WallFriction = WallFriction {
        static_coefficient: 0.3,
        kinetic_ratio: 0.5,
        slip_law: SlipLaw::Coulomb,
        stick_band: 0.0,
    };

    #[test]
    fn a_cell_at_rest_is_held_with_exactly_the_torque_needed() {
        let (f, held) = LAW.resolve(0.0, 40.0, 1e3, 100.0);
        assert!(held);
        assert_eq!(f, 40.0);
        // Above the static limit it breaks away against the kinetic level.
        let (f, held) = LAW.resolve(0.0, 140.0, 1e3, 100.0);
        assert!(!held);
        assert_eq!(f, 50.0);
    }

    #[test]
    fn sliding_uses_the_kinetic_level_and_stops_rather_than_reversing() {
        let (f, held) = LAW.resolve(2.0, 0.0, 1e3, 100.0);
        assert!(!held);
        assert_eq!(f, 50.0);
        // Slow enough that the kinetic level would reverse it within the step: held at rest.
        let (f, held) = LAW.resolve(0.01, 0.0, 1e3, 100.0);
        assert!(held);
        assert_eq!(f, 10.0);
    }

    #[test]
    fn threshold_and_stribeck_levels() {
        let mut law = LAW;
        law.slip_law = SlipLaw::Threshold { speed: 1.5 };
        assert_eq!(law.slip_fraction(1.4), 1.0);
        assert_eq!(law.slip_fraction(1.5), 0.5);
        law.slip_law = SlipLaw::Stribeck { speed: 1.0 };
        assert!((law.slip_fraction(1.0) - (0.5 + 0.5 * (-1f64).exp())).abs() < 1e-15);
        assert!(WallFriction {
            kinetic_ratio: 1.2,
            ..LAW
        }
        .validate()
        .is_err());
    }
}
