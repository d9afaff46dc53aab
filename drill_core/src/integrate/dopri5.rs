use super::OdeSystem;
use nalgebra::SVector;
use thiserror::Error;

// Dormand & Prince (1980) 5(4) tableau; the 5th-order weights are the last stage's row (FSAL).
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const B1: f64 = 35.0 / 384.0;
const B3: f64 = 500.0 / 1113.0;
const B4: f64 = 125.0 / 192.0;
const B5: f64 = -2187.0 / 6784.0;
const B6: f64 = 11.0 / 84.0;
// Difference between the 5th- and 4th-order weights: the local error estimate.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;

#[derive(Debug, Error, Clone, PartialEq)]
pub enum Dopri5Error {
    #[error("step size fell below {h_min} s at t = {t} s: the system is stiff or discontinuous there (a stick band?); use rk4")]
    StepTooSmall { t: f64, h_min: f64 },
    #[error("state became non-finite at t = {t} s")]
    NonFinite { t: f64 },
}

/// Work counters, for benchmarks and for judging a tolerance.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StepStats {
    pub accepted: u64,
    pub rejected: u64,
    pub evaluations: u64,
    /// Jacobians formed (Rosenbrock only; each came with one of the evaluations).
    pub jacobians: u64,
}

/// Adaptive Dormand–Prince 5(4) with the standard step-size controller (Hairer, Nørsett &
/// Wanner, Solving ODEs I, §II.4). The step size carries over between calls.
#[derive(Debug, Clone)]
pub struct Dopri5 {
    pub rel_tol: f64,
    pub abs_tol: f64,
    pub h_min: f64,
    pub h_max: f64,
    h: f64,
    pub stats: StepStats,
}

impl Dopri5 {
    pub fn new(rel_tol: f64, abs_tol: f64) -> Self {
        Self {
            rel_tol,
            abs_tol,
            h_min: 1e-14,
            h_max: f64::INFINITY,
            h: 0.0,
            stats: StepStats::default(),
        }
    }

    /// Integrates from `(t0, x0)` to `t1`, landing exactly on `t1`.
    pub fn integrate<const N: usize, S: OdeSystem<N> + ?Sized>(
        &mut self,
        sys: &S,
        t0: f64,
        x0: &SVector<f64, N>,
        t1: f64,
    ) -> Result<SVector<f64, N>, Dopri5Error> {
        let span = t1 - t0;
        if span <= 0.0 {
            return Ok(*x0);
        }
        let mut t = t0;
        let mut x = *x0;
        let mut k1 = sys.rhs(t, &x);
        self.stats.evaluations += 1;
        if self.h <= 0.0 {
            self.h = self.initial_step(sys, t, &x, &k1, span);
        }
        let mut h = self.h.min(self.h_max);
        let mut last_rejected = false;
        while t < t1 {
            // Do not leave a sliver shorter than 1e-10 of the span behind.
            let remaining = t1 - t;
            let landing = h >= remaining * (1.0 - 1e-10);
            let step = if landing { remaining } else { h };
            let k2 = sys.rhs(t + C2 * step, &(x + k1 * (A21 * step)));
            let k3 = sys.rhs(t + C3 * step, &(x + (k1 * A31 + k2 * A32) * step));
            let k4 = sys.rhs(
                t + C4 * step,
                &(x + (k1 * A41 + k2 * A42 + k3 * A43) * step),
            );
            let k5 = sys.rhs(
                t + C5 * step,
                &(x + (k1 * A51 + k2 * A52 + k3 * A53 + k4 * A54) * step),
            );
            let k6 = sys.rhs(
                t + step,
                &(x + (k1 * A61 + k2 * A62 + k3 * A63 + k4 * A64 + k5 * A65) * step),
            );
            let x_new = x + (k1 * B1 + k3 * B3 + k4 * B4 + k5 * B5 + k6 * B6) * step;
            let k7 = sys.rhs(t + step, &x_new);
            self.stats.evaluations += 6;
            let err_vec = (k1 * E1 + k3 * E3 + k4 * E4 + k5 * E5 + k6 * E6 + k7 * E7) * step;
            let mut sum = 0.0;
            for i in 0..N {
                let sc = self.abs_tol + self.rel_tol * x[i].abs().max(x_new[i].abs());
                sum += (err_vec[i] / sc).powi(2);
            }
            let err = (sum / N as f64).sqrt();
            if !err.is_finite() {
                return Err(Dopri5Error::NonFinite { t });
            }
            let fac_max = if last_rejected { 1.0 } else { 5.0 };
            let factor = if err == 0.0 {
                fac_max
            } else {
                (0.9 * err.powf(-0.2)).clamp(0.2, fac_max)
            };
            if err <= 1.0 {
                self.stats.accepted += 1;
                t = if landing { t1 } else { t + step };
                x = x_new;
                k1 = k7;
                last_rejected = false;
                // Keep the controller's proposal, not the shortened landing step.
                h = (step.max(if landing { h } else { step }) * factor).min(self.h_max);
            } else {
                self.stats.rejected += 1;
                last_rejected = true;
                h = step * factor;
                // A step this small relative to the span means a discontinuity the controller
                // cannot resolve (e.g. a stick band); fail loudly instead of crawling.
                if h < self.h_min.max(1e-12 * span) {
                    return Err(Dopri5Error::StepTooSmall {
                        t,
                        h_min: self.h_min.max(1e-12 * span),
                    });
                }
            }
        }
        self.h = h;
        Ok(x)
    }

    /// Hairer's starting-step heuristic from the scale of x and x'.
    fn initial_step<const N: usize, S: OdeSystem<N> + ?Sized>(
        &mut self,
        sys: &S,
        t: f64,
        x: &SVector<f64, N>,
        f0: &SVector<f64, N>,
        span: f64,
    ) -> f64 {
        let scale = |v: &SVector<f64, N>| {
            let mut s = 0.0;
            for i in 0..N {
                s += (v[i] / (self.abs_tol + self.rel_tol * x[i].abs())).powi(2);
            }
            (s / N as f64).sqrt()
        };
        let d0 = scale(x);
        let d1 = scale(f0);
        let h0 = if d0 < 1e-5 || d1 < 1e-5 {
            1e-6
        } else {
            0.01 * d0 / d1
        };
        let h0 = h0.min(span);
        let f1 = sys.rhs(t + h0, &(x + f0 * h0));
        self.stats.evaluations += 1;
        let d2 = scale(&(f1 - f0)) / h0;
        let h1 = if d1.max(d2) <= 1e-15 {
            (h0 * 1e-3).max(1e-6)
        } else {
            (0.01 / d1.max(d2)).powf(0.2)
        };
        (100.0 * h0).min(h1).min(span)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    fn oscillator(_t: f64, x: &Vector2<f64>) -> Vector2<f64> {
        Vector2::new(x[1], -x[0])
    }

    #[test]
    fn meets_its_tolerance_on_a_known_solution() {
        for tol in [1e-6, 1e-9, 1e-12] {
            let mut d = Dopri5::new(tol, tol);
            let x = d
                .integrate(&oscillator, 0.0, &Vector2::new(1.0, 0.0), 10.0)
                .unwrap();
            let exact = Vector2::new(10f64.cos(), -10f64.sin());
            let err = (x - exact).norm();
            // Global error grows over ~1.6 periods; allow two orders over the local tolerance.
            assert!(err < 100.0 * tol, "tol {tol}: error {err}");
        }
    }

    #[test]
    fn tighter_tolerance_costs_more_steps() {
        let mut loose = Dopri5::new(1e-4, 1e-4);
        let mut tight = Dopri5::new(1e-10, 1e-10);
        let x0 = Vector2::new(1.0, 0.0);
        loose.integrate(&oscillator, 0.0, &x0, 10.0).unwrap();
        tight.integrate(&oscillator, 0.0, &x0, 10.0).unwrap();
        assert!(tight.stats.accepted > 5 * loose.stats.accepted);
    }

    #[test]
    fn lands_exactly_on_the_end_time_in_many_short_calls() {
        let mut d = Dopri5::new(1e-10, 1e-10);
        let mut x = Vector2::new(1.0, 0.0);
        for i in 0..1000 {
            x = d
                .integrate(&oscillator, i as f64 * 0.01, &x, (i + 1) as f64 * 0.01)
                .unwrap();
        }
        let exact = Vector2::new(10f64.cos(), -10f64.sin());
        assert!((x - exact).norm() < 1e-7);
    }
}
