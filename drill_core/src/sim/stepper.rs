//! Which integrator advances the plant between control instants, and its working state: one
//! type for the batch runner and the live plant, so that both step the same way.

use super::error::SimError;
use crate::integrate::{rk4_step, Dopri5, Rosenbrock, StepStats, Tableau, RODAS3, RODAS4};
use crate::model::{HeldInputs, Inputs, PlantParams, State, N_STATES};

/// The integrator a `sim.integrator` value names.
#[derive(Debug, Clone)]
pub enum Integrator {
    /// One RK4 step per control period.
    Rk4,
    /// Adaptive steps within each control period.
    Dopri5 { rel_tol: f64, abs_tol: f64 },
    /// Adaptive stiff steps, continued across control periods while the inputs stay the same.
    Rosenbrock {
        tableau: &'static Tableau,
        rel_tol: f64,
        abs_tol: f64,
    },
}

impl Integrator {
    /// The integrator the parameters name, with their tolerances.
    pub fn from_params(p: &PlantParams) -> Self {
        use crate::model::IntegratorKind as K;
        let (rel_tol, abs_tol) = (p.sim_rel_tol, p.sim_abs_tol);
        let rosenbrock = |tableau| Integrator::Rosenbrock {
            tableau,
            rel_tol,
            abs_tol,
        };
        match p.sim_integrator {
            K::Rk4 => Integrator::Rk4,
            K::Dopri5 => Integrator::Dopri5 { rel_tol, abs_tol },
            K::Rodas3 => rosenbrock(&RODAS3),
            K::Rodas4 => rosenbrock(&RODAS4),
        }
    }

    /// A fresh working state for it.
    pub fn stepper(&self) -> Stepper {
        match *self {
            Integrator::Rk4 => Stepper::Rk4,
            Integrator::Dopri5 { rel_tol, abs_tol } => {
                Stepper::Dopri5(Dopri5::new(rel_tol, abs_tol))
            }
            Integrator::Rosenbrock {
                tableau,
                rel_tol,
                abs_tol,
            } => Stepper::Rosenbrock {
                method: Box::new(Rosenbrock::new(tableau, rel_tol, abs_tol)),
                held: None,
            },
        }
    }
}

/// An integrator with its working state.
pub enum Stepper {
    Rk4,
    Dopri5(Dopri5),
    Rosenbrock {
        method: Box<Rosenbrock<N_STATES>>,
        /// The inputs of the last period: while they stay the same, the stiff integrator
        /// continues its steps across control instants instead of restarting.
        held: Option<Inputs>,
    },
}

impl Stepper {
    /// The state at `t_end` from `x` at `t` under `sys`'s held inputs. RK4 takes one step of
    /// `dt`; the adaptive integrators integrate to `t_end` exactly (the next period must start
    /// at the very time this one ends for the stiff one to continue).
    pub fn advance(
        &mut self,
        sys: &HeldInputs,
        t: f64,
        x: &State,
        dt: f64,
        t_end: f64,
    ) -> Result<State, SimError> {
        Ok(match self {
            Stepper::Rk4 => rk4_step(sys, t, x, dt),
            Stepper::Dopri5(d) => d.integrate(sys, t, x, t_end)?,
            Stepper::Rosenbrock { method, held } => {
                let same = *held == Some(sys.inputs);
                *held = Some(sys.inputs);
                method.advance(sys, t, x, t_end, same)?
            }
        })
    }

    /// Forget the last inputs: the next period starts the stiff integrator afresh (after a
    /// refused state, whose point the integrator is already past).
    pub fn restart(&mut self) {
        if let Stepper::Rosenbrock { held, .. } = self {
            *held = None;
        }
    }

    /// Work done so far, for the adaptive integrators.
    pub fn stats(&self) -> Option<StepStats> {
        match self {
            Stepper::Rk4 => None,
            Stepper::Dopri5(d) => Some(d.stats),
            Stepper::Rosenbrock { method, .. } => Some(method.stats),
        }
    }
}
