//! Tuning the gain schedule for a rig with a speed-loop drive (the thesis's lab rig): by
//! simulation over speeds × brake forces × brake profiles, one gain set per speed, and the
//! schedule on bit speed that joins them.
//!
//! The rig has no bit-rock contact: its load is the brake on the lower disc, so a case is a
//! setpoint and a brake applied once the start-up has settled. Cases can be held out of the
//! design (thesis §4.12's 100 and 150 rpm at 1 N are its test). Pure core: no printing. The
//! search and its check run in [`super::tune_request`], which hands out the cases as
//! independent jobs and decides per speed with [`speed_design`].

use super::map::window_metrics;
use super::metrics::{brake_response, measured_oscillation, BrakeResponse};
use super::run::{simulate, RunSpec, SimError};
use super::tune::SECONDS_PER_SEVERITY;
use crate::control::{
    ControlStack, ControllerMode, ControllerParams, Interpolation, PidGains, ScheduleVariable,
};
use crate::model::{BrakeCommand, DrillString, PlantParams};

/// Seconds after the brake before its amplitude is measured: §4.12's window starts 10 s after
/// its brake (brake at 30 s, metrics from 40 s).
pub const SETTLE_AFTER_BRAKE: f64 = 10.0;

/// Band around the setpoint within which the bit has recovered from the brake (the §4.12
/// target's 5 %).
pub const RECOVERY_BAND: f64 = 0.05;

/// How the brake is applied.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BrakeProfile {
    Sudden,
    /// Linearly to the force over this many seconds.
    Ramped(f64),
}

/// One rig experiment: a setpoint, then a brake.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigCase {
    /// [rad/s]
    pub setpoint: f64,
    /// [N]
    pub brake_force: f64,
    pub profile: BrakeProfile,
}

/// The design conditions.
#[derive(Debug, Clone, PartialEq)]
pub struct RigGrid {
    /// [rad/s], increasing: also the schedule's breakpoints.
    pub setpoints: Vec<f64>,
    /// [N]
    pub brake_forces: Vec<f64>,
    /// Ramp time of the ramped cases [s]; every case is run sudden and ramped.
    pub ramp_time: f64,
    /// (setpoint [rad/s], brake force [N]) pairs left out of the design, with both profiles. A
    /// setpoint matches within 0.01 %, so that 10.472 names 100 rpm's 10.471976.
    pub held_out: Vec<(f64, f64)>,
    /// When the brake is applied [s].
    pub brake_at: f64,
    /// Length of each run [s].
    pub duration: f64,
}

impl RigGrid {
    fn held_out(&self, c: &RigCase) -> bool {
        self.held_out.iter().any(|&(w, f)| {
            (w - c.setpoint).abs() <= 1e-4 * w.abs().max(1.0) && (f - c.brake_force).abs() <= 1e-9
        })
    }

    /// Every case at `setpoint`, held-out ones included.
    pub fn cases_at(&self, setpoint: f64) -> Vec<RigCase> {
        self.brake_forces
            .iter()
            .flat_map(|&f| {
                [BrakeProfile::Sudden, BrakeProfile::Ramped(self.ramp_time)].map(|profile| {
                    RigCase {
                        setpoint,
                        brake_force: f,
                        profile,
                    }
                })
            })
            .collect()
    }

    /// The cases the design may use at `setpoint`.
    pub fn design_cases_at(&self, setpoint: f64) -> Vec<RigCase> {
        let mut v = self.cases_at(setpoint);
        v.retain(|c| !self.held_out(c));
        v
    }

    /// Every case, held-out ones included, with whether it is held out.
    pub fn all_cases(&self) -> Vec<(RigCase, bool)> {
        self.setpoints
            .iter()
            .flat_map(|&w| self.cases_at(w))
            .map(|c| (c, self.held_out(&c)))
            .collect()
    }

    /// Refuses a grid the search cannot use, naming what is wrong.
    pub fn validate(&self) -> Result<(), String> {
        let positive = |v: &[f64]| !v.is_empty() && v.iter().all(|x| x.is_finite() && *x > 0.0);
        if !positive(&self.setpoints) || self.setpoints.windows(2).any(|w| w[1] <= w[0]) {
            return Err("setpoints: give positive, increasing speeds [rad/s]".into());
        }
        if !positive(&self.brake_forces) {
            return Err("brake forces: give positive forces [N]".into());
        }
        if !(self.ramp_time.is_finite() && self.ramp_time > 0.0) {
            return Err(format!("ramp time {}: must be positive", self.ramp_time));
        }
        if !(self.brake_at > 0.0 && self.duration > self.brake_at + SETTLE_AFTER_BRAKE + 1.0) {
            return Err(format!(
                "a run of {} s with the brake at {} s leaves no window after it (needs > {} s)",
                self.duration,
                self.brake_at,
                self.brake_at + SETTLE_AFTER_BRAKE + 1.0
            ));
        }
        if let Some(w) = self
            .setpoints
            .iter()
            .find(|&&w| self.design_cases_at(w).is_empty())
        {
            return Err(format!(
                "every case at {w} rad/s is held out: nothing to design its gains from"
            ));
        }
        Ok(())
    }
}

/// What one case did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigOutcome {
    pub case: RigCase,
    /// Severity (max − min)/(2 mean) of the true bit speed over the 10 s before the brake: a
    /// limit cycle of the controlled rig shows here.
    pub severity_before: f64,
    /// Chain-measured amplitude (§4.12's definition) from [`SETTLE_AFTER_BRAKE`] after the
    /// brake to the end [rad/s].
    pub amplitude_after: f64,
    /// Deepest fall of the true bit speed after the brake, as a fraction of the setpoint.
    pub dip: f64,
    /// Seconds from the brake until the true bit speed is within [`RECOVERY_BAND`] of the
    /// setpoint for good; `None` if it is not by the end.
    pub recovery: Option<f64>,
}

impl RigOutcome {
    /// The case's cost: severities (before, and after as amplitude over setpoint), the dip,
    /// and the recovery time in units of [`SECONDS_PER_SEVERITY`] (the whole window after the
    /// brake when it never recovers).
    pub fn cost(&self, window_after: f64) -> f64 {
        let recovery = self.recovery.unwrap_or(2.0 * window_after);
        self.severity_before
            + self.amplitude_after / self.case.setpoint
            + self.dip
            + recovery / SECONDS_PER_SEVERITY
    }
}

/// The controller params with a one-set schedule on bit speed: `g` at every speed.
pub fn constant_schedule(base: &ControllerParams, g: PidGains) -> ControllerParams {
    let mut cp = base.clone();
    cp.mode = ControllerMode::GainScheduled;
    cp.schedule.variable = ScheduleVariable::BitSpeed;
    cp.schedule.breakpoints = vec![0.0];
    cp.schedule.kp = vec![g.kp];
    cp.schedule.ki = vec![g.ki];
    cp.schedule.kd = vec![g.kd];
    cp
}

/// Runs one case with the controller `cp`.
pub fn run_case(
    p: &PlantParams,
    cp: &ControllerParams,
    grid: &RigGrid,
    case: RigCase,
) -> Result<RigOutcome, SimError> {
    let plant = DrillString::new(p);
    let mut stack = ControlStack::new(cp, &plant);
    let mut spec = RunSpec::new(p, case.setpoint, grid.duration);
    let cmd = match case.profile {
        BrakeProfile::Sudden => BrakeCommand::Sudden {
            force: case.brake_force,
        },
        BrakeProfile::Ramped(ramp_time) => BrakeCommand::Ramp {
            force: case.brake_force,
            ramp_time,
        },
    };
    spec.brake_events = vec![(grid.brake_at, cmd)];
    // Every millisecond is enough for the dip and the recovery, and the chain's 30 Hz samples
    // are held between polls; recording every 0.1 ms step would only cost memory.
    spec.record_every = ((1e-3 / spec.dt).round() as usize).max(1);
    let run = simulate(&plant, &mut stack, &spec)?;
    let s = &run.samples;
    let before = window_metrics(s, grid.brake_at - 10.0, grid.brake_at, 0.1)
        .map_or(f64::INFINITY, |m| m.severity);
    let amplitude_after = measured_oscillation(s, grid.brake_at + SETTLE_AFTER_BRAKE)
        .map_or(f64::INFINITY, |m| m.amplitude);
    // A run that ends before its brake has no response: it counts as never recovering
    // (RigGrid::validate refuses such grids).
    let response =
        brake_response(s, grid.brake_at, case.setpoint, RECOVERY_BAND).unwrap_or(BrakeResponse {
            dip: 0.0,
            recovery: None,
        });
    Ok(RigOutcome {
        case,
        severity_before: before,
        amplitude_after,
        dip: response.dip,
        recovery: response.recovery,
    })
}

/// The candidate gain sets: every kp × ki, with kd and the filter of `base`'s first set.
pub fn candidates(kps: &[f64], kis: &[f64], kd: f64, n: f64) -> Vec<PidGains> {
    kps.iter()
        .flat_map(|&kp| kis.iter().map(move |&ki| PidGains { kp, ki, kd, n }))
        .collect()
}

/// The best gain set found at one speed.
#[derive(Debug, Clone, PartialEq)]
pub struct SpeedDesign {
    /// [rad/s]
    pub setpoint: f64,
    pub gains: PidGains,
    /// Mean cost of the design cases with these gains.
    pub cost: f64,
    /// Mean cost of the same cases under the open loop.
    pub open_loop_cost: f64,
    pub outcomes: Vec<RigOutcome>,
}

/// The whole design: one [`SpeedDesign`] per setpoint, and the schedule in `params`.
#[derive(Debug, Clone)]
pub struct RigDesign {
    pub speeds: Vec<SpeedDesign>,
    /// `base` with the schedule on bit speed (breakpoints at the setpoints) filled in.
    pub params: ControllerParams,
}

fn mean_cost(outcomes: &[RigOutcome], window_after: f64) -> f64 {
    outcomes.iter().map(|o| o.cost(window_after)).sum::<f64>() / outcomes.len() as f64
}

impl RigGrid {
    /// Length of the window after the brake in which the amplitude is measured [s].
    pub fn window_after(&self) -> f64 {
        self.duration - self.brake_at - SETTLE_AFTER_BRAKE
    }
}

/// `cp` in open loop: the rig uncontrolled, the baseline of every cost.
pub fn open_loop(cp: &ControllerParams) -> ControllerParams {
    let mut open = cp.clone();
    open.mode = ControllerMode::OpenLoop;
    open
}

/// The design at one speed from the outcomes of its design cases under each candidate (in the
/// candidates' order) and under the open loop: the candidate of least mean cost, ties to the
/// earlier one.
pub fn speed_design(
    setpoint: f64,
    grid: &RigGrid,
    candidates: &[PidGains],
    outcomes: Vec<Vec<RigOutcome>>,
    open_outcomes: &[RigOutcome],
) -> SpeedDesign {
    let window_after = grid.window_after();
    let costs: Vec<f64> = outcomes
        .iter()
        .map(|o| mean_cost(o, window_after))
        .collect();
    let best = costs
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1).then(a.0.cmp(&b.0)))
        .map(|(i, _)| i)
        .expect("at least one candidate");
    SpeedDesign {
        setpoint,
        gains: candidates[best],
        cost: costs[best],
        open_loop_cost: mean_cost(open_outcomes, window_after),
        outcomes: outcomes.into_iter().nth(best).expect("best is a candidate"),
    }
}

/// `base` with the schedule on bit speed that joins the speeds' gains, linearly interpolated
/// between the setpoints of `grid`.
pub fn rig_schedule(base: &ControllerParams, grid: &RigGrid, speeds: &[SpeedDesign]) -> RigDesign {
    let mut params = base.clone();
    params.mode = ControllerMode::GainScheduled;
    params.schedule.variable = ScheduleVariable::BitSpeed;
    params.schedule.interpolation = Interpolation::Linear;
    params.schedule.breakpoints = grid.setpoints.clone();
    params.schedule.kp = speeds.iter().map(|d| d.gains.kp).collect::<Vec<_>>();
    params.schedule.ki = speeds.iter().map(|d| d.gains.ki).collect::<Vec<_>>();
    params.schedule.kd = speeds.iter().map(|d| d.gains.kd).collect::<Vec<_>>();
    RigDesign {
        speeds: speeds.to_vec(),
        params,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid() -> RigGrid {
        RigGrid {
            setpoints: vec![10.0, 15.0],
            brake_forces: vec![0.5, 1.0],
            ramp_time: 5.0,
            held_out: vec![(10.0, 1.0)],
            brake_at: 30.0,
            duration: 70.0,
        }
    }

    #[test]
    fn held_out_cases_are_left_out_of_the_design_in_both_profiles() {
        let g = grid();
        assert_eq!(g.cases_at(10.0).len(), 4);
        let d = g.design_cases_at(10.0);
        assert_eq!(d.len(), 2);
        assert!(d.iter().all(|c| c.brake_force == 0.5));
        assert_eq!(g.design_cases_at(15.0).len(), 4);
        assert_eq!(g.all_cases().iter().filter(|(_, h)| *h).count(), 2);
        assert!(g.validate().is_ok());
    }

    #[test]
    fn a_grid_with_nothing_to_design_from_is_refused() {
        let mut g = grid();
        g.held_out.push((10.0, 0.5));
        assert!(g.validate().unwrap_err().contains("10 rad/s"));
        let mut g = grid();
        g.setpoints = vec![15.0, 10.0];
        assert!(g.validate().is_err());
        let mut g = grid();
        g.duration = 35.0;
        assert!(g.validate().unwrap_err().contains("no window"));
    }

    #[test]
    fn a_case_that_never_recovers_costs_more_than_one_that_does() {
        let case = RigCase {
            setpoint: 10.0,
            brake_force: 1.0,
            profile: BrakeProfile::Sudden,
        };
        let o = RigOutcome {
            case,
            severity_before: 0.0,
            amplitude_after: 0.0,
            dip: 0.3,
            recovery: Some(3.0),
        };
        let stuck = RigOutcome {
            recovery: None,
            ..o
        };
        assert!((o.cost(30.0) - (0.3 + 0.3)).abs() < 1e-12);
        assert!(stuck.cost(30.0) > o.cost(30.0) + 5.0);
    }
}
