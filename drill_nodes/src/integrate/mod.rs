//! ODE integrators over fixed-size nalgebra vectors.
//!
//! Fixed-step RK4 for real time (constant cost per tick, no allocation) and adaptive
//! Dormand–Prince 5(4) with error control for batch accuracy. The plant's friction laws switch
//! at stick/slip; both methods simply restart at the next control period, where the inputs
//! change anyway, which is the "restart after a discontinuity" pattern.

mod dopri5;
mod rk4;

pub use dopri5::{Dopri5, Dopri5Error, StepStats};
pub use rk4::rk4_step;

use nalgebra::SVector;

/// A first-order system x' = f(t, x).
pub trait OdeSystem<const N: usize> {
    fn rhs(&self, t: f64, x: &SVector<f64, N>) -> SVector<f64, N>;
}

impl<const N: usize, F> OdeSystem<N> for F
where
    F: Fn(f64, &SVector<f64, N>) -> SVector<f64, N>,
{
    fn rhs(&self, t: f64, x: &SVector<f64, N>) -> SVector<f64, N> {
        self(t, x)
    }
}
