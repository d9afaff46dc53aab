//! The motor on top of the string, as the plant sees it: what turns the drive command into
//! motor torque.
//!
//! - [`DriveModel::DcMotor`]: the field's DC top drive (thesis §3.2). The command is the armature
//!   voltage; the drive state is the armature current, L i' = va − R i − ke ω1, torque kt i.
//! - [`DriveModel::SpeedLoop`]: the rig's BL58 EB brushless motor with its own speed loop
//!   (thesis App. H, lead 2 "V in: input voltage (setpoint) for speed loop, approx. 1000 rpm/V").
//!   The command is that setpoint voltage V_in; the drive's PI on motor-shaft speed gives the
//!   torque, clamped at the smaller of the motor's maximum torque and kt × its current limit.
//!   The drive state is the PI's integral term [N m].
//! - `drive.kind: torque_source`: the top drive as Aarsnes & Shor model it, a motor whose torque
//!   is the controller's torque command, acting on the top drive's inertia. Only the
//!   distributed string has it (`string.model: distributed`); the two-DOF plant refuses it.

crate::param_enum! {
    /// What `drive.kind` names.
    pub enum DriveKind {
        DcMotor = "dc_motor",
        SpeedLoop = "speed_loop",
        /// The controller's torque command is the motor torque (distributed string only).
        TorqueSource = "torque_source",
    }
}

/// A brushless drive with an internal PI speed loop on its own shaft.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedLoopDrive {
    /// Speed reference per volt of V_in [rad/s per V].
    pub speed_per_volt: f64,
    /// Proportional gain of the drive's loop [N m s/rad].
    pub kp: f64,
    /// Integral gain of the drive's loop [N m/rad].
    pub ki: f64,
    /// The torque the drive can give [N m]: min(maximum torque, kt × current limit).
    pub max_torque: f64,
}

impl SpeedLoopDrive {
    /// The speed reference for a V_in [rad/s]. The drive only turns forward here (its
    /// direction lead is fixed on the rig), so a negative V_in asks for standstill.
    #[inline]
    pub fn reference(&self, v_in: f64) -> f64 {
        self.speed_per_volt * v_in.max(0.0)
    }

    /// Motor torque [N m] for V_in, shaft speed ω1 and integral term `integral`, and whether
    /// the output is on its clamp.
    #[inline]
    pub fn torque(&self, v_in: f64, omega: f64, integral: f64) -> (f64, bool) {
        let raw = self.kp * (self.reference(v_in) - omega) + integral;
        let t = raw.clamp(-self.max_torque, self.max_torque);
        (t, t != raw)
    }

    /// The integral term's rate [N m/s]. Conditional integration: while the output is on its
    /// clamp and the error would push it further, the integral holds (anti-windup), so the
    /// drive leaves saturation as soon as the error reverses. The integral itself stays within
    /// the clamp.
    #[inline]
    pub fn integral_rate(&self, v_in: f64, omega: f64, integral: f64) -> f64 {
        let e = self.reference(v_in) - omega;
        let (t, saturated) = self.torque(v_in, omega, integral);
        let winding = saturated && e * t > 0.0;
        let beyond =
            (integral >= self.max_torque && e > 0.0) || (integral <= -self.max_torque && e < 0.0);
        if winding || beyond {
            0.0
        } else {
            self.ki * e
        }
    }

    /// ∂T/∂ω1 and ∂T/∂integral on the branch taken.
    #[inline]
    pub fn torque_partials(&self, v_in: f64, omega: f64, integral: f64) -> (f64, f64) {
        if self.torque(v_in, omega, integral).1 {
            (0.0, 0.0)
        } else {
            (-self.kp, 1.0)
        }
    }

    /// The V_in whose reference is `omega` [V].
    pub fn command_for(&self, omega: f64) -> f64 {
        omega / self.speed_per_volt
    }
}

/// The drive of a [`super::DrillString`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DriveModel {
    DcMotor,
    SpeedLoop(SpeedLoopDrive),
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The BL58 EB on a rigid load: J ω' = T(V_in, ω, x) − c ω, x' = rate.
    fn run(d: &SpeedLoopDrive, v_in: f64, j: f64, c: f64, load: f64, secs: f64) -> (f64, f64) {
        let (mut w, mut x) = (0.0, 0.0);
        let dt = 1e-5;
        let mut t_max_seen: f64 = 0.0;
        for _ in 0..(secs / dt) as usize {
            let (t, _) = d.torque(v_in, w, x);
            t_max_seen = t_max_seen.max(t.abs());
            let xr = d.integral_rate(v_in, w, x);
            w += dt * (t - c * w - load) / j;
            x += dt * xr;
        }
        (w, t_max_seen)
    }

    fn drive() -> SpeedLoopDrive {
        SpeedLoopDrive {
            speed_per_volt: 100.0,
            kp: 0.01,
            ki: 0.02,
            max_torque: 0.116,
        }
    }

    #[test]
    fn step_response_settles_on_the_reference_without_droop() {
        // Unsaturated: PI with integral action has no steady-state error, whatever the load.
        let d = drive();
        let (w, _) = run(&d, 0.1, 0.0065, 1e-3, 0.02, 20.0);
        assert!((w - 10.0).abs() < 1e-3, "speed {w}");
        // Unclamped, the rigid loop is linear: with state (ω, x), ω' = (kp (r − ω) + x − c ω)/J
        // and x' = ki (r − ω), so (ω, x)(t) = e^{At} ((0, 0) − (r, c r)) + (r, c r). The Euler
        // walk above must follow that answer (its error is of order dt).
        let (j, c, r) = (0.0065, 1e-3, 10.0);
        let a = nalgebra::Matrix2::new(-(d.kp + c) / j, 1.0 / j, -d.ki, 0.0);
        let steady = nalgebra::Vector2::new(r, c * r);
        for secs in [0.4, 1.2, 3.0] {
            let analytic = (a * secs).exp() * (-steady) + steady;
            let (w, t_seen) = run(&d, 0.1, j, c, 0.0, secs);
            assert!(
                t_seen < d.max_torque,
                "the check needs the unclamped loop: {t_seen} N m"
            );
            assert!(
                (w - analytic[0]).abs() < 1e-2,
                "t = {secs} s: {w} against {}",
                analytic[0]
            );
        }
    }

    #[test]
    fn torque_is_clamped_and_a_saturated_drive_does_not_wind_up() {
        let d = drive();
        // Asking for 50 rad/s against c = 3.26e-3: the clamp caps the speed at Tmax / c.
        let (w, t_seen) = run(&d, 0.5, 0.0065, 3.26e-3, 0.0, 40.0);
        assert!(t_seen <= d.max_torque + 1e-12);
        assert!((w - d.max_torque / 3.26e-3).abs() < 0.05, "speed {w}");
        // Anti-windup: on the clamp with the error pushing further the integral holds at the
        // clamp, not beyond it; once V_in drops so far that the output leaves the clamp, the
        // integral unwinds at once.
        let (t, sat) = d.torque(0.5, w, 0.116);
        assert!(sat && (t - 0.116).abs() < 1e-12);
        assert_eq!(d.integral_rate(0.5, w, 0.116), 0.0);
        assert!(!d.torque(0.3, w, 0.116).1);
        assert!(d.integral_rate(0.3, w, 0.116) < 0.0);
    }

    #[test]
    fn a_negative_command_asks_for_standstill() {
        assert_eq!(drive().reference(-1.0), 0.0);
        assert!((drive().command_for(10.0) - 0.1).abs() < 1e-15);
    }
}
