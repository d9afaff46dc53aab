//! Discrete filters for controllers, all bilinear (Tustin) so their gain at DC is exact and
//! they stay stable for any period.

use std::f64::consts::PI;

/// First-order low-pass with time constant `tau` [s].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LowPass1 {
    pub tau: f64,
    y: f64,
    x_prev: f64,
    primed: bool,
}

impl LowPass1 {
    pub fn new(tau: f64) -> Self {
        Self {
            tau,
            y: 0.0,
            x_prev: 0.0,
            primed: false,
        }
    }

    pub fn reset(&mut self) {
        self.primed = false;
    }

    pub fn value(&self) -> f64 {
        self.y
    }

    /// Starts at the first input rather than at zero, so a filter switched on mid-run does
    /// not kick.
    pub fn update(&mut self, x: f64, dt: f64) -> f64 {
        if !self.primed {
            self.y = x;
            self.x_prev = x;
            self.primed = true;
            return x;
        }
        if self.tau <= 0.0 {
            self.y = x;
        } else {
            let a = dt / (2.0 * self.tau + dt);
            self.y = a * (x + self.x_prev) + (1.0 - 2.0 * a) * self.y;
        }
        self.x_prev = x;
        self.y
    }
}

/// First-order high-pass with time constant `tau` [s] (x minus its low-passed self).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HighPass1 {
    low: LowPass1,
}

impl HighPass1 {
    pub fn new(tau: f64) -> Self {
        Self {
            low: LowPass1::new(tau),
        }
    }
    pub fn reset(&mut self) {
        self.low.reset();
    }
    pub fn update(&mut self, x: f64, dt: f64) -> f64 {
        x - self.low.update(x, dt)
    }
}

/// Second-order Butterworth low-pass (Q = 1/√2) with cut-off `fc` [Hz], bilinear with
/// pre-warping so the −3 dB point lands exactly on `fc`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Butterworth2 {
    pub fc: f64,
    x1: f64,
    x2: f64,
    y1: f64,
    y2: f64,
    primed: bool,
}

impl Butterworth2 {
    pub fn new(fc: f64) -> Self {
        Self {
            fc,
            x1: 0.0,
            x2: 0.0,
            y1: 0.0,
            y2: 0.0,
            primed: false,
        }
    }

    pub fn reset(&mut self) {
        self.primed = false;
    }

    pub fn value(&self) -> f64 {
        self.y1
    }

    /// Coefficients (b0, b1, b2, a1, a2) for period `dt`.
    pub fn coefficients(fc: f64, dt: f64) -> [f64; 5] {
        let k = (PI * fc * dt).tan();
        let q = std::f64::consts::FRAC_1_SQRT_2;
        let norm = 1.0 / (1.0 + k / q + k * k);
        let b0 = k * k * norm;
        [
            b0,
            2.0 * b0,
            b0,
            2.0 * (k * k - 1.0) * norm,
            (1.0 - k / q + k * k) * norm,
        ]
    }

    pub fn update(&mut self, x: f64, dt: f64) -> f64 {
        if !self.primed {
            (self.x1, self.x2, self.y1, self.y2) = (x, x, x, x);
            self.primed = true;
            return x;
        }
        let [b0, b1, b2, a1, a2] = Self::coefficients(self.fc, dt);
        let y = b0 * x + b1 * self.x1 + b2 * self.x2 - a1 * self.y1 - a2 * self.y2;
        (self.x2, self.x1) = (self.x1, x);
        (self.y2, self.y1) = (self.y1, y);
        y
    }
}

/// The setpoint filter of `setpoint.filter_time_constant`: each period the output moves
/// dt/τ of the way to the target (all of it where dt ≥ τ), starting from the measured speed
/// as the rate limit does. τ = 0 passes the target through untouched.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SetpointFilter {
    pub time_constant: f64,
    value: Option<f64>,
}

impl SetpointFilter {
    pub fn new(time_constant: f64) -> Self {
        Self {
            time_constant,
            value: None,
        }
    }

    pub fn reset(&mut self) {
        self.value = None;
    }

    pub fn step(&mut self, target: f64, from: f64, dt: f64) -> f64 {
        if self.time_constant <= 0.0 {
            return target;
        }
        let v = self.value.unwrap_or(from);
        let next = v + (target - v) * (dt / self.time_constant).min(1.0);
        self.value = Some(next);
        next
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Steady-state amplitude of the filter's response to a unit sinusoid at `f` [Hz].
    fn gain(f: f64, fc: f64, dt: f64) -> f64 {
        let mut b = Butterworth2::new(fc);
        let n = (20.0 / (f * dt)) as usize;
        let mut peak: f64 = 0.0;
        b.update(0.0, dt);
        for i in 1..n {
            let y = b.update((2.0 * PI * f * i as f64 * dt).sin(), dt);
            if i > n / 2 {
                peak = peak.max(y.abs());
            }
        }
        peak
    }

    #[test]
    fn butterworth_is_3db_down_at_cutoff_and_flat_below() {
        let dt = 1e-3;
        assert!((gain(1.0, 1.0, dt) - std::f64::consts::FRAC_1_SQRT_2).abs() < 0.01);
        assert!((gain(0.05, 1.0, dt) - 1.0).abs() < 0.01);
        // Second order: −40 dB/decade, so ten times fc is down about a hundredfold.
        let g10 = gain(10.0, 1.0, dt);
        assert!(g10 > 0.008 && g10 < 0.012, "gain at 10 fc = {g10}");
    }

    #[test]
    fn low_and_high_pass_split_a_signal() {
        let (mut lp, mut hp) = (LowPass1::new(0.1), HighPass1::new(0.1));
        for i in 0..10_000 {
            let x = if i < 5000 { 0.0 } else { 1.0 };
            let (l, h) = (lp.update(x, 1e-3), hp.update(x, 1e-3));
            assert!((l + h - x).abs() < 1e-12);
        }
        assert!((lp.value() - 1.0).abs() < 1e-6);
    }

    #[test]
    fn the_setpoint_filter_moves_dt_over_tau_of_the_way_or_passes_through() {
        let mut off = SetpointFilter::new(0.0);
        assert_eq!(off.step(4.0, 0.0, 0.01), 4.0);
        // From the measured speed, dt/τ of the remaining error per period (MAIN.m line 103).
        let mut f = SetpointFilter::new(1.0);
        assert_eq!(f.step(4.0, 0.0, 0.01), 0.04);
        assert_eq!(f.step(4.0, 3.0, 0.01), 0.04 + (4.0 - 0.04) * 0.01);
        f.reset();
        assert_eq!(f.step(4.0, 2.0, 2.0), 4.0, "dt beyond tau: at once");
    }
}
