//! What the string's two ends are attached to: the top drive and the bit.

/// The top boundary over one control period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TopBoundary {
    /// The top of the string turns at this speed [rad/s] (an infinitely stiff top drive).
    Speed(f64),
    /// The motor applies this torque [N m] to the top drive's inertia, which turns the string
    /// (the source's top drive, MAIN.m line 107 and torsionalWaveStep.m lines 118–119).
    MotorTorque(f64),
}

/// The torque the rock (or anything below the bit) exerts on the bit, as a boundary law.
///
/// At the bit the string's downgoing wave fixes a relation between bit speed and bit torque:
/// `omega_bit = omega_free − torque / impedance`, where `omega_free` is the speed the bit
/// would take with no torque on it. A law returns the torque [N m, positive opposing positive
/// rotation] consistent with that relation, which lets laws with a stick phase hold the bit
/// at exactly zero and lets steep laws stay stable without a bit inertia.
pub trait BitLaw: Send {
    fn torque(&mut self, omega_free: f64, impedance: f64) -> f64;
}

impl<F: FnMut(f64, f64) -> f64 + Send> BitLaw for F {
    fn torque(&mut self, omega_free: f64, impedance: f64) -> f64 {
        self(omega_free, impedance)
    }
}

/// The bottom boundary over one control period.
pub enum BitBoundary<'a> {
    /// Off bottom: a free end, no torque on the bit.
    OffBottom,
    /// On bottom: the bit torque follows a law.
    Law(&'a mut dyn BitLaw),
}

/// A bit law given as torque against bit speed, `torque(omega)`, dissipative (the torque has
/// the sign of the speed, zero at rest). The boundary relation is solved for the bit speed by
/// bisection between 0 and `omega_free`, where it is bracketed for any such law.
pub struct SpeedLaw<F>(pub F);

impl<F: FnMut(f64) -> f64 + Send> BitLaw for SpeedLaw<F> {
    fn torque(&mut self, omega_free: f64, impedance: f64) -> f64 {
        if omega_free == 0.0 {
            return 0.0;
        }
        // g(w) = w + T(w)/ζ − ω_free: g(0) = −ω_free, g(ω_free) = T(ω_free)/ζ, of opposite signs.
        let (mut lo, mut hi) = (0.0, omega_free);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            let g = mid + (self.0)(mid) / impedance - omega_free;
            if (g > 0.0) == (omega_free > 0.0) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        let w = 0.5 * (lo + hi);
        impedance * (omega_free - w)
    }
}

/// Coulomb bit friction with a static and a kinetic torque [N m]: the bit is held at rest as
/// long as the string's downgoing wave asks less than the static torque.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoulombBit {
    pub static_torque: f64,
    pub kinetic_torque: f64,
}

impl BitLaw for CoulombBit {
    fn torque(&mut self, omega_free: f64, impedance: f64) -> f64 {
        let hold = impedance * omega_free;
        if hold.abs() <= self.static_torque {
            hold
        } else {
            // Sliding at the kinetic level, unless that would already stop the bit.
            let t = omega_free.signum() * self.kinetic_torque;
            if t.abs() >= hold.abs() {
                hold
            } else {
                t
            }
        }
    }
}

/// The top drive's own speed loop as the source models it: a PI from speed error to motor
/// torque, with a first-order filter on the setpoint.
///
/// It runs once per control period, outside the scheme, so the controllers of the suite can
/// replace it; the gains and filter are MAIN.m's (lines 103, 107–108).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TopDrivePi {
    /// [N m s/rad] proportional gain (38e3, MAIN.m line 107; the paper's k_p, §2.4).
    pub kp: f64,
    /// [N m/rad] integral gain (100e3, MAIN.m line 107).
    pub ki: f64,
    /// [s] time constant of the setpoint filter (1 s: MAIN.m line 103 moves the filtered
    /// setpoint by dt/1 s of the remaining error each 10 ms step).
    pub setpoint_time_constant: f64,
    filtered_setpoint: f64,
    integral: f64,
}

impl TopDrivePi {
    /// MAIN.m's stiff PI, starting from rest with a zero filtered setpoint.
    pub fn aarsnes_shor() -> Self {
        Self::new(38e3, 100e3, 1.0)
    }

    pub fn new(kp: f64, ki: f64, setpoint_time_constant: f64) -> Self {
        Self {
            kp,
            ki,
            setpoint_time_constant,
            filtered_setpoint: 0.0,
            integral: 0.0,
        }
    }

    /// The motor torque [N m] for this control period, from the setpoint and the measured
    /// top-drive speed [rad/s], advancing the filter and integrator by `dt` [s].
    pub fn torque(&mut self, setpoint: f64, top_drive_speed: f64, dt: f64) -> f64 {
        self.filtered_setpoint +=
            (setpoint - self.filtered_setpoint) * (dt / self.setpoint_time_constant).min(1.0);
        let e = self.filtered_setpoint - top_drive_speed;
        let torque = self.kp * e + self.ki * self.integral;
        self.integral += dt * e;
        torque
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn speed_law_solves_the_boundary_relation() {
        let zeta = 500.0;
        let mut law = SpeedLaw(|w: f64| 4000.0 * 2.0 * w / (w * w + 1.0));
        let t = law.torque(3.0, zeta);
        let w = 3.0 - t / zeta;
        let resid = w + 4000.0 * 2.0 * w / (w * w + 1.0) / zeta - 3.0;
        assert!(resid.abs() < 1e-9, "{resid}");
        assert!(w > 0.0 && w < 3.0);
    }

    #[test]
    fn coulomb_bit_holds_then_slides() {
        let mut bit = CoulombBit {
            static_torque: 1000.0,
            kinetic_torque: 600.0,
        };
        assert_eq!(bit.torque(1.0, 500.0), 500.0);
        assert_eq!(bit.torque(4.0, 500.0), 600.0);
        assert_eq!(bit.torque(-4.0, 500.0), -600.0);
    }

    #[test]
    fn pi_matches_the_source_update_order() {
        let mut pi = TopDrivePi::aarsnes_shor();
        let dt = 0.01;
        // First step: filtered setpoint dt/1 s of the way, integral still zero.
        let t = pi.torque(4.0, 0.0, dt);
        assert!((t - 38e3 * 0.04).abs() < 1e-9);
        let t2 = pi.torque(4.0, 0.0, dt);
        let sp2 = 0.04 + (4.0 - 0.04) * 0.01;
        assert!((t2 - (38e3 * sp2 + 100e3 * 0.01 * 0.04)).abs() < 1e-9);
    }
}
