//! When a start-up has settled: the first instant from which the bit speed stays within a band
//! of the setpoint for a hold time. Scenarios and maps time their loads from it.

use super::record::Sample;
use super::run::{simulate, RunSpec, SimError};
use crate::control::ControlStack;
use crate::model::DrillString;

/// Delay of the load after the start-up has settled [s] (Table 3.2).
pub const LOAD_DELAY: f64 = 2.0;
/// How "settled" is measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settling {
    /// Band around the setpoint, as a fraction of it.
    pub band: f64,
    /// How long the bit speed must stay in the band [s].
    pub hold: f64,
    /// Longest start-up searched [s]; a start-up not settled by then is timed from here.
    pub horizon: f64,
}

impl Default for Settling {
    fn default() -> Self {
        Self {
            band: 0.02,
            hold: 2.0,
            horizon: 60.0,
        }
    }
}

/// The measured settling of an unloaded start-up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settled {
    /// Start of the first `hold`-long stretch within the band [s]; the horizon if none.
    pub time: f64,
    pub settled: bool,
}

/// The first time from which |ω_bit − setpoint| ≤ band·|setpoint| holds for `hold` seconds.
pub fn settle_time(samples: &[Sample], setpoint: f64, band: f64, hold: f64) -> Option<f64> {
    let tol = band * setpoint.abs();
    let mut start: Option<f64> = None;
    for s in samples {
        if (s.omega_bit - setpoint).abs() <= tol {
            let t0 = *start.get_or_insert(s.t);
            if s.t - t0 >= hold - 1e-9 {
                return Some(t0);
            }
        } else {
            start = None;
        }
    }
    None
}

/// Runs `base` (its setpoint, step and integrator) without load or brake for the horizon and
/// measures when the start-up settles.
pub fn find_settling(
    plant: &DrillString,
    ctrl: &mut ControlStack,
    base: &RunSpec,
    s: &Settling,
) -> Result<Settled, SimError> {
    let mut spec = base.clone();
    spec.duration = s.horizon;
    spec.load_at = None;
    spec.brake_events.clear();
    spec.wob_steps.clear();
    spec.record_every = 1;
    let run = simulate(plant, ctrl, &spec)?;
    Ok(
        match settle_time(&run.samples, spec.setpoint, s.band, s.hold) {
            Some(t) => Settled {
                time: t,
                settled: true,
            },
            None => Settled {
                time: s.horizon,
                settled: false,
            },
        },
    )
}
