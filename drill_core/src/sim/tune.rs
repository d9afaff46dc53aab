//! Tuning the gain schedule: the linear design of [`crate::control::tuning`], its refinement by
//! closed-loop simulation over a μ × setpoint grid, and the check of a schedule against the
//! stiff-PI baseline on that grid.
//!
//! Pure core: no printing; the refinement reports each step to a callback. The grid's cells
//! run on the current rayon pool (the caller picks its size), and every result is the same
//! with any number of threads.

use super::map::{compute_map, Cell, MapConfig, MapGrid, Start, StickSlipRule, DEFAULT_TRANSIENT};
use super::{Settling, SimError};
use crate::control::tuning::{
    bin_conditions, candidate_grid, design_schedule, ranked_gains, Condition,
};
use crate::control::{ControllerMode, ControllerParams, PidGains};
use crate::model::{DrillString, PlantParams};
use std::fmt;

/// Seconds of stall or of start-up settling that weigh as much as one unit of severity.
pub const SECONDS_PER_SEVERITY: f64 = 10.0;

/// Length of the metrics window of each simulated cell [s].
pub const WINDOW: f64 = 40.0;

/// Severity at which a cell's contribution to the [`Score`] is capped, so that one runaway
/// cell does not outweigh all the others.
pub const SEVERITY_CAP: f64 = 10.0;

/// The design and check conditions: every μ × setpoint, at one weight on bit.
#[derive(Debug, Clone, PartialEq)]
pub struct TuneGrid {
    pub mus: Vec<f64>,
    /// [rad/s]
    pub setpoints: Vec<f64>,
    /// [N]
    pub wob: f64,
}

impl TuneGrid {
    /// The linearised conditions, μ by μ, each over the setpoints.
    pub fn conditions(&self) -> Vec<Condition> {
        self.mus
            .iter()
            .flat_map(|&mu| {
                self.setpoints.iter().map(move |&omega| Condition {
                    mu,
                    omega,
                    wob: self.wob,
                })
            })
            .collect()
    }

    /// The same conditions as a map grid, for simulation.
    pub fn map_grid(&self) -> MapGrid {
        MapGrid {
            setpoints: self.setpoints.clone(),
            mus: self.mus.clone(),
            wobs: vec![self.wob],
            brake_forces: None,
        }
    }
}

/// How each cell is simulated: the map's default settling, transient and stick-slip rule, a
/// [`WINDOW`]-long window.
pub fn map_config(start: Start) -> MapConfig {
    MapConfig {
        start,
        settling: Settling::default(),
        transient: DEFAULT_TRANSIENT,
        window: WINDOW,
        rule: StickSlipRule::default(),
    }
}

/// Simulates every cell of `grid` with the controller `cp`, from `start`.
pub fn run_grid(
    p: &PlantParams,
    cp: &ControllerParams,
    grid: &TuneGrid,
    start: Start,
) -> Result<Vec<Cell>, SimError> {
    compute_map(p, cp, &grid.map_grid(), &map_config(start))
}

/// Simulated score of a schedule over the grid, both starts: start-ups that never settle first
/// (a schedule must bring the unloaded string to speed), then stick-slip cells, then a cost
/// that adds each cell's severity (capped at [`SEVERITY_CAP`]), the time its bit stalled at the
/// load and its unloaded start-up's settling time, both over [`SECONDS_PER_SEVERITY`]: so that
/// damping is bought neither with a start-up a driller would not wait for nor with long stalls.
/// Lower is better.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Score {
    /// Unloaded start-ups that never settle within the horizon (counted per cell).
    pub unsettled: usize,
    pub stick_slip: usize,
    pub stalls: usize,
    pub severity: f64,
    pub stall_time: f64,
    /// Summed and mean settling time of the cells' unloaded start-ups [s].
    pub settle: f64,
    pub settle_mean: f64,
}

impl Score {
    /// The score of a set of simulated cells.
    pub fn of<'a>(cells: impl IntoIterator<Item = &'a Cell>) -> Score {
        let mut s = Score {
            unsettled: 0,
            stick_slip: 0,
            stalls: 0,
            severity: 0.0,
            stall_time: 0.0,
            settle: 0.0,
            settle_mean: 0.0,
        };
        let mut n = 0;
        for c in cells {
            s.unsettled += usize::from(!c.settle.settled);
            s.stick_slip += usize::from(c.stick_slip);
            s.stalls += usize::from(c.stall_time > 0.0);
            s.stall_time += c.stall_time;
            s.severity += c.metrics.severity.min(SEVERITY_CAP);
            s.settle += c.settle.time;
            n += 1;
        }
        s.settle_mean = s.settle / n.max(1) as f64;
        s
    }

    pub fn cost(&self) -> f64 {
        self.severity + (self.stall_time + self.settle) / SECONDS_PER_SEVERITY
    }

    pub fn better_than(&self, o: &Score) -> bool {
        (self.unsettled, self.stick_slip) < (o.unsettled, o.stick_slip)
            || ((self.unsettled, self.stick_slip) == (o.unsettled, o.stick_slip)
                && self.cost() < o.cost() - 1e-9)
    }
}

impl fmt::Display for Score {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} unsettled start-ups, {} stick-slip cells; {} stalls, {:.1} s in all; summed severity {:.3}; mean start-up settling {:.1} s",
            self.unsettled, self.stick_slip, self.stalls, self.stall_time, self.severity, self.settle_mean
        )
    }
}

/// The [`Score`] of the controller `cp` over `grid`, loaded start first, then from rest.
pub fn sim_score(
    p: &PlantParams,
    cp: &ControllerParams,
    grid: &TuneGrid,
) -> Result<Score, SimError> {
    let loaded = run_grid(p, cp, grid, Start::Loaded)?;
    let rest = run_grid(p, cp, grid, Start::Rest)?;
    Ok(Score::of(loaded.iter().chain(&rest)))
}

/// Sets the gains of breakpoint `i` of the schedule.
pub fn set_gains(cp: &mut ControllerParams, i: usize, g: &PidGains) {
    cp.schedule.set_gains_at(i, g);
}

/// The linear design: per breakpoint, the gains, the worst real part of the closed-loop poles
/// over the conditions it serves, and how many it serves.
#[derive(Debug, Clone, PartialEq)]
pub struct LinearDesign {
    /// Size of the candidate grid searched.
    pub candidates: usize,
    pub breakpoints: Vec<(PidGains, f64, usize)>,
}

/// First stage: per breakpoint, the grid gains that damp the most linearised conditions;
/// writes them into `cp`'s schedule.
pub fn linear_design(
    plant: &DrillString,
    conditions: &[Condition],
    cp: &mut ControllerParams,
) -> LinearDesign {
    let candidates = candidate_grid(plant, cp.schedule.derivative_filter);
    let design = design_schedule(plant, &cp.schedule.breakpoints, conditions, &candidates);
    for (i, (g, _, _)) in design.iter().enumerate() {
        set_gains(cp, i, g);
    }
    LinearDesign {
        candidates: candidates.len(),
        breakpoints: design,
    }
}

/// How many candidates per breakpoint the refinement tries, and how many sweeps it makes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Refinement {
    pub candidates: usize,
    /// Sweeps over the breakpoints; the refinement stops early after a sweep that changes
    /// nothing.
    pub passes: u32,
}

/// One step of the refinement, as it is taken.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RefineStep {
    /// The score of the linear design the refinement starts from.
    Start(Score),
    /// Breakpoint `index` of pass `pass` (from 1) is done: its gains now, and the best score.
    Breakpoint {
        pass: u32,
        index: usize,
        /// Torque on bit of the breakpoint [N m].
        breakpoint: f64,
        gains: PidGains,
        score: Score,
    },
}

/// Second stage: the linearisation ignores how the load arrives (a WOB step can stop the bit
/// before any loop reacts), so for each breakpoint in turn try the best linear candidates in
/// closed-loop simulation and keep whichever scores best. The candidates of a breakpoint are
/// the best for its own conditions and the best for all of them (a set that suits every
/// condition is what a switch between breakpoints needs); more passes repeat the sweep, since a
/// change at one breakpoint moves the best choice at its neighbours. Returns the best score;
/// `cp` holds its schedule.
pub fn refine(
    p: &PlantParams,
    plant: &DrillString,
    grid: &TuneGrid,
    how: Refinement,
    cp: &mut ControllerParams,
    mut progress: impl FnMut(&RefineStep),
) -> Result<Score, SimError> {
    let start = sim_score(p, cp, grid)?;
    let mut r = Refiner::new(plant, grid, how, cp, start);
    progress(&RefineStep::Start(start));
    while let Some(trials) = r.trials(cp) {
        let scores = trials
            .iter()
            .map(|t| sim_score(p, t, grid))
            .collect::<Result<Vec<_>, _>>()?;
        progress(&r.decide(cp, trials, &scores));
    }
    Ok(r.best())
}

/// The refinement's decisions apart from its simulations: which trials each breakpoint takes,
/// and which of their scores are kept, in [`refine`]'s order. A breakpoint's trials differ from
/// one another only in that breakpoint's gains, so they are independent and may be simulated
/// anywhere; their scores come back in order, and the same scores give the same schedule.
#[derive(Debug, Clone)]
pub struct Refiner {
    /// Per breakpoint, the gain sets tried there.
    gains: Vec<Vec<PidGains>>,
    passes: u32,
    pass: u32,
    index: usize,
    best: Score,
    /// The best score when the current pass began.
    before: Score,
}

impl Refiner {
    /// The refinement of `cp`, whose score over `grid` is `start`.
    pub fn new(
        plant: &DrillString,
        grid: &TuneGrid,
        how: Refinement,
        cp: &ControllerParams,
        start: Score,
    ) -> Self {
        let conditions = grid.conditions();
        let candidates = candidate_grid(plant, cp.schedule.derivative_filter);
        let bins = bin_conditions(plant, &cp.schedule.breakpoints, &conditions);
        let overall = ranked_gains(plant, &conditions, &candidates, how.candidates);
        let gains = bins
            .iter()
            .map(|bin| {
                let mut trials = ranked_gains(plant, bin, &candidates, how.candidates);
                for g in &overall {
                    if !trials.contains(g) {
                        trials.push(*g);
                    }
                }
                trials
            })
            .collect();
        Self {
            gains,
            passes: how.passes,
            pass: 1,
            index: 0,
            best: start,
            before: start,
        }
    }

    /// The best score so far.
    pub fn best(&self) -> Score {
        self.best
    }

    /// The next breakpoint's trials: `cp` with that breakpoint's gains replaced by each
    /// candidate in turn; `None` once the refinement is done.
    pub fn trials(&self, cp: &ControllerParams) -> Option<Vec<ControllerParams>> {
        if self.pass > self.passes || self.index >= self.gains.len() {
            return None;
        }
        Some(
            self.gains[self.index]
                .iter()
                .map(|g| {
                    let mut trial = cp.clone();
                    set_gains(&mut trial, self.index, g);
                    trial
                })
                .collect(),
        )
    }

    /// Takes the scores of [`Refiner::trials`], in their order: each trial that beats the best
    /// so far becomes `cp`. Returns the breakpoint's step; a pass that changed nothing ends the
    /// refinement.
    pub fn decide(
        &mut self,
        cp: &mut ControllerParams,
        trials: Vec<ControllerParams>,
        scores: &[Score],
    ) -> RefineStep {
        assert_eq!(trials.len(), scores.len(), "one score per trial");
        for (trial, score) in trials.into_iter().zip(scores) {
            if score.better_than(&self.best) {
                self.best = *score;
                *cp = trial;
            }
        }
        let i = self.index;
        let step = RefineStep::Breakpoint {
            pass: self.pass,
            index: i,
            breakpoint: cp.schedule.breakpoints[i],
            gains: cp.schedule.gains_at(i),
            score: self.best,
        };
        self.index += 1;
        if self.index == self.gains.len() {
            if self.best == self.before {
                self.pass = self.passes + 1;
            } else {
                self.pass += 1;
                self.index = 0;
                self.before = self.best;
            }
        }
        step
    }
}

/// The stiff PI and the gain schedule of the same parameters over one start's grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Check {
    pub start: Start,
    pub stiff_pi: Vec<Cell>,
    pub scheduled: Vec<Cell>,
}

/// Where does the stiff PI stick and slip, and does the schedule in `cp` cure it?
pub fn check_schedule(
    p: &PlantParams,
    cp: &ControllerParams,
    grid: &TuneGrid,
    start: Start,
) -> Result<Check, SimError> {
    let stiff = ControllerParams {
        mode: ControllerMode::StiffPi,
        ..cp.clone()
    };
    let ours = ControllerParams {
        mode: ControllerMode::GainScheduled,
        ..cp.clone()
    };
    Ok(Check {
        start,
        stiff_pi: run_grid(p, &stiff, grid, start)?,
        scheduled: run_grid(p, &ours, grid, start)?,
    })
}

impl Check {
    /// Cells where the stiff PI sticks and slips.
    pub fn sick(&self) -> Vec<usize> {
        (0..self.stiff_pi.len())
            .filter(|&i| self.stiff_pi[i].stick_slip)
            .collect()
    }

    /// Of [`Check::sick`], the schedule's cells that are free of stick-slip.
    pub fn cured(&self) -> Vec<&Cell> {
        self.sick()
            .into_iter()
            .map(|i| &self.scheduled[i])
            .filter(|c| !c.stick_slip)
            .collect()
    }

    /// Of [`Check::sick`], the schedule's cells that still stick and slip.
    pub fn still(&self) -> Vec<&Cell> {
        self.sick()
            .into_iter()
            .map(|i| &self.scheduled[i])
            .filter(|c| c.stick_slip)
            .collect()
    }

    /// The schedule's stick-slip cells where the stiff PI had none.
    pub fn new_cells(&self) -> Vec<&Cell> {
        (0..self.scheduled.len())
            .filter(|&i| self.scheduled[i].stick_slip && !self.stiff_pi[i].stick_slip)
            .map(|i| &self.scheduled[i])
            .collect()
    }

    /// Share of [`Check::sick`] cured [%]; 100 when there is nothing to cure.
    pub fn cured_share(&self) -> f64 {
        let sick = self.sick().len();
        if sick == 0 {
            100.0
        } else {
            100.0 * self.cured().len() as f64 / sick as f64
        }
    }

    /// Cured cells whose bit stalled at the load all the same.
    pub fn cured_but_stalled(&self) -> Vec<&Cell> {
        self.cured()
            .into_iter()
            .filter(|c| c.stall_time > 0.0)
            .collect()
    }
}
