//! The PID law shared by every speed controller.

/// PID gains with the derivative filter of Table 4.2: `D(s) = kd · N s / (s + N)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PidGains {
    /// [N m s/rad] torque per speed error.
    pub kp: f64,
    /// [N m/rad] torque per integrated speed error.
    pub ki: f64,
    /// [N m s²/rad] torque per speed-error rate.
    pub kd: f64,
    /// N [1/s], the derivative filter's bandwidth.
    pub n: f64,
}

/// A PID with filtered derivative, output saturation and anti-windup, and bumpless gain
/// changes.
///
/// The integral is stored as its torque contribution (∫ki·e dt), so changing ki alone never
/// jumps the output; [`Pid::set_gains`] also absorbs the jump of the P and D terms into it.
/// Anti-windup is conditional integration: while the output is saturated, the integral only
/// moves in the direction that leaves saturation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pid {
    gains: PidGains,
    pub out_min: f64,
    pub out_max: f64,
    integral: f64,
    d_state: f64,
    e_prev: Option<f64>,
    last: PidTerms,
}

/// The three terms of the last update, for logging and bumpless transfer.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PidTerms {
    pub p: f64,
    pub i: f64,
    pub d: f64,
    pub error: f64,
}

impl Pid {
    pub fn new(gains: PidGains, out_min: f64, out_max: f64) -> Self {
        Self {
            gains,
            out_min,
            out_max,
            integral: 0.0,
            d_state: 0.0,
            e_prev: None,
            last: PidTerms::default(),
        }
    }

    pub fn gains(&self) -> PidGains {
        self.gains
    }

    pub fn terms(&self) -> PidTerms {
        self.last
    }

    pub fn reset(&mut self) {
        self.integral = 0.0;
        self.d_state = 0.0;
        self.e_prev = None;
        self.last = PidTerms::default();
    }

    /// Presets the integral so that the next update, at error `e`, outputs `u` (within the
    /// limits): taking over from another controller without a bump. The derivative starts
    /// from rest, as it does after a reset.
    pub fn preload_at(&mut self, u: f64, e: f64) {
        let g = self.gains;
        self.integral = u.clamp(self.out_min, self.out_max) - g.kp * e;
        self.d_state = 0.0;
        self.e_prev = None;
    }

    /// Changes gains without a step in the output: the integral absorbs the difference the
    /// new P and D terms would make at the last error.
    pub fn set_gains(&mut self, g: PidGains) {
        let e = self.last.error;
        let p_new = g.kp * e;
        let d_new = if self.gains.kd != 0.0 {
            self.last.d * g.kd / self.gains.kd
        } else {
            0.0
        };
        self.integral += (self.last.p - p_new) + (self.last.d - d_new);
        if self.gains.kd != 0.0 {
            self.d_state *= g.kd / self.gains.kd;
        } else {
            self.d_state = 0.0;
        }
        self.last.p = p_new;
        self.last.d = d_new;
        self.gains = g;
    }

    /// Changes gains and lets the output follow them: the integral keeps its value. For gains
    /// that move continuously with a noisy scheduling variable, where absorbing every small
    /// change (as [`Pid::set_gains`] does) would rectify the noise into integral drift.
    pub fn set_gains_unabsorbed(&mut self, g: PidGains) {
        if self.gains.kd != 0.0 {
            self.d_state *= g.kd / self.gains.kd;
        } else {
            self.d_state = 0.0;
        }
        self.gains = g;
    }

    /// One control period: error `e` in, saturated output out.
    pub fn update(&mut self, e: f64, dt: f64) -> f64 {
        let g = self.gains;
        // Filtered derivative, bilinear: stable for any N·dt.
        let d = match self.e_prev {
            Some(ep) if g.kd != 0.0 && g.n > 0.0 => {
                let a = (2.0 - g.n * dt) / (2.0 + g.n * dt);
                let b = 2.0 * g.kd * g.n / (2.0 + g.n * dt);
                self.d_state = a * self.d_state + b * (e - ep);
                self.d_state
            }
            _ => 0.0,
        };
        self.e_prev = Some(e);
        let p = g.kp * e;
        let unsat = p + self.integral + d;
        let step = g.ki * e * dt;
        let pushing_out =
            (unsat >= self.out_max && step > 0.0) || (unsat <= self.out_min && step < 0.0);
        if !pushing_out {
            self.integral += step;
        }
        // The integral alone never holds the output beyond its limits.
        self.integral = self.integral.clamp(
            self.out_min - p.max(0.0) - d.max(0.0),
            self.out_max - p.min(0.0) - d.min(0.0),
        );
        let u = (p + self.integral + d).clamp(self.out_min, self.out_max);
        self.last = PidTerms {
            p,
            i: self.integral,
            d,
            error: e,
        };
        u
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn g(kp: f64, ki: f64, kd: f64) -> PidGains {
        PidGains {
            kp,
            ki,
            kd,
            n: 20.0,
        }
    }

    #[test]
    fn step_response_of_p_and_i() {
        let mut pid = Pid::new(g(2.0, 1.0, 0.0), -100.0, 100.0);
        let u0 = pid.update(1.0, 0.1);
        assert!((u0 - 2.1).abs() < 1e-12);
        for _ in 0..9 {
            pid.update(1.0, 0.1);
        }
        // After 1 s of unit error: P = 2, I = 1.
        assert!((pid.update(0.0, 0.1) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn derivative_is_filtered_with_bandwidth_n() {
        let mut pid = Pid::new(g(0.0, 0.0, 1.0), -1e9, 1e9);
        pid.update(0.0, 1e-3);
        // A unit ramp of the error: the filtered derivative tends to kd · slope = 1.
        let mut u = 0.0;
        for i in 1..2000 {
            u = pid.update(i as f64 * 1e-3, 1e-3);
        }
        assert!((u - 1.0).abs() < 1e-6, "{u}");
        // After a step it decays with time constant 1/N rather than being an impulse.
        let mut pid = Pid::new(g(0.0, 0.0, 1.0), -1e9, 1e9);
        pid.update(0.0, 1e-3);
        let first = pid.update(1.0, 1e-3);
        assert!(first > 0.0 && first < 20.0 * 1.0 + 1e-9);
    }

    #[test]
    fn saturates_and_does_not_wind_up() {
        let mut pid = Pid::new(g(1.0, 10.0, 0.0), 0.0, 5.0);
        for _ in 0..1000 {
            assert!(pid.update(100.0, 0.01) <= 5.0);
        }
        // The error reverses: without windup the output leaves saturation at once.
        let u = pid.update(-1.0, 0.01);
        assert!(u < 5.0, "wound up: {u}");
    }

    #[test]
    fn gain_change_is_bumpless() {
        let mut pid = Pid::new(g(3.0, 2.0, 0.5), -100.0, 100.0);
        let mut u = 0.0;
        for i in 0..100 {
            u = pid.update(1.0 + 0.01 * i as f64, 0.01);
        }
        pid.set_gains(g(10.0, 0.1, 2.0));
        let next = pid.update(1.0 + 0.01 * 100.0, 0.01);
        // Only the tiny change over one period shows, not the tenfold kp jump (≈ 14 N m).
        assert!((next - u).abs() < 0.5, "bump {u} -> {next}");
    }
}
