//! ODE integrators over fixed-size nalgebra vectors.
//!
//! Fixed-step RK4 for real time (constant cost per tick, no allocation), adaptive
//! Dormand–Prince 5(4) with error control for batch accuracy, and adaptive Rosenbrock (RODAS)
//! for the plant's stiff phases: a stuck bit and the rig's fast armature circuit bound an
//! explicit method's step by stability, not accuracy. The plant's friction laws switch at
//! stick/slip; dopri5 restarts at every control period, where the inputs may change; the
//! Rosenbrock integrator restarts only when they did.

mod dopri5;
mod rk4;
mod rosenbrock;

pub use dopri5::{Dopri5, Dopri5Error, StepStats};
pub use rk4::rk4_step;
pub use rosenbrock::{Rosenbrock, RosenbrockError, StiffSystem, Tableau, RODAS3, RODAS4};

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
