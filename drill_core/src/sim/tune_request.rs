//! `drill_sim tune` as a request: the options, their checks, the steps of the design and every
//! line it prints. The command line and the Python bindings both run their tunes here.
//!
//! The simulations are handed out in batches of independent [`TuneJob`]s to an evaluator the
//! caller gives (the command line's runs them on its rayon pool; the bindings' on Dask
//! workers), while the decisions between batches stay here, in the caller's thread. A job
//! names its controller by [`Controls`], the only part of the controller parameters the tune
//! changes, so that a worker that loaded the same request builds the very same controller.

use super::map::{Cell, Start, StickSlipRule, DEFAULT_MUS};
use super::request::RunError;
use super::rig_tune::{
    candidates, constant_schedule, open_loop, rig_schedule, run_case, speed_design, BrakeProfile,
    RigCase, RigGrid, RigOutcome,
};
use super::tune::{
    check_schedule, linear_design, sim_score, Check, LinearDesign, RefineStep, Refinement, Refiner,
    Score, TuneGrid, SECONDS_PER_SEVERITY,
};
use super::SimError;
use crate::control::{ControllerMode, ControllerParams, PidGains, ScheduleParams};
use crate::model::{DrillString, DriveKind, PlantParams};
use crate::nodes::Model;
use rayon::prelude::*;
use std::path::PathBuf;

/// Section 4.12's held-out cases: 100 and 150 rpm under the 1 N brake.
pub const SECTION_4_12: [(f64, f64); 2] = [(10.471976, 1.0), (15.707963, 1.0)];

/// The rig's default speeds [rpm].
pub const RIG_RPM: [f64; 7] = [50.0, 75.0, 100.0, 125.0, 150.0, 200.0, 250.0];

/// The DC-drive plants' default setpoints [rad/s].
pub const SETPOINTS: [f64; 7] = [3.0, 5.0, 7.0, 9.0, 11.0, 13.0, 15.0];

/// The options of `drill_sim tune`, each `None` meaning its default.
#[derive(Debug, Clone, PartialEq)]
pub struct TuneRequest {
    pub params: Vec<PathBuf>,
    /// `NAME=VALUE` overrides (`-p`), applied after the files.
    pub overrides: Vec<String>,
    pub mu: Option<Vec<f64>>,
    pub setpoints: Option<Vec<f64>>,
    pub derivative_filter: Option<f64>,
    pub no_verify: bool,
    pub check_only: bool,
    pub refinement: Refinement,
    pub rig: RigOptions,
}

/// The speed-loop rig's options.
#[derive(Debug, Clone, PartialEq)]
pub struct RigOptions {
    pub brake_forces: Vec<f64>,
    pub ramp_time: f64,
    /// `SETPOINT:FORCE` items, or `none`; section 4.12's cases when `None`.
    pub hold_out: Option<Vec<String>>,
    pub brake_at: f64,
    pub duration: f64,
    pub kp: Vec<f64>,
    pub ki: Vec<f64>,
}

impl Default for RigOptions {
    /// `drill_sim tune`'s defaults.
    fn default() -> Self {
        Self {
            brake_forces: vec![0.5, 0.75, 1.0],
            ramp_time: 5.0,
            hold_out: None,
            brake_at: 30.0,
            duration: 70.0,
            kp: vec![0.1, 0.3, 0.6, 1.0, 1.5, 2.0, 3.0, 5.0],
            ki: vec![0.01, 0.03, 0.1, 0.3],
        }
    }
}

/// A checked tune: the DC-drive design or the rig's search. One value per tune, so the
/// variants' difference in size costs nothing worth a box.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum PreparedTune {
    Dc(DcTune),
    Rig(RigTune),
}

#[derive(Debug, Clone)]
pub struct DcTune {
    pub params: PlantParams,
    pub plant: DrillString,
    pub grid: TuneGrid,
    /// The parameters' controller, with the request's derivative filter.
    pub controller: ControllerParams,
    pub no_verify: bool,
    pub check_only: bool,
    pub refinement: Refinement,
}

#[derive(Debug, Clone)]
pub struct RigTune {
    pub params: PlantParams,
    pub base: ControllerParams,
    pub grid: RigGrid,
    pub candidates: Vec<PidGains>,
}

fn usage(m: impl Into<String>) -> RunError {
    RunError::Usage(m.into())
}

impl TuneRequest {
    /// The request with `drill_sim tune`'s defaults for these params files.
    pub fn new(params: Vec<PathBuf>) -> Self {
        Self {
            params,
            overrides: Vec::new(),
            mu: None,
            setpoints: None,
            derivative_filter: None,
            no_verify: false,
            check_only: false,
            refinement: Refinement {
                candidates: 6,
                passes: 2,
            },
            rig: RigOptions::default(),
        }
    }

    /// Loads the parameters and checks the options against the plant's drive; refusals name
    /// the flags.
    pub fn prepare(&self) -> Result<PreparedTune, RunError> {
        let model = Model::load_files(&self.params, &self.overrides, "--param")?;
        let p = model.plant_params();
        if self.refinement.passes < 1 {
            return Err(usage("--passes: must be at least 1"));
        }
        if p.drive_kind == DriveKind::SpeedLoop {
            if self.mu.is_some() || self.check_only || self.no_verify {
                return Err(usage(
                    "--mu, --check-only and --no-verify are for DC-drive plants: a speed-loop rig's \
                     load is its brake, and its design is the simulated search",
                ));
            }
            return self.prepare_rig(&model).map(PreparedTune::Rig);
        }
        let mu = self.mu.clone().unwrap_or_else(|| DEFAULT_MUS.to_vec());
        let setpoints = self.setpoints.clone().unwrap_or_else(|| SETPOINTS.to_vec());
        let mut cp = model.controller_params();
        if let Some(n) = self.derivative_filter {
            if !(n.is_finite() && n > 0.0) {
                return Err(usage(format!("--derivative-filter {n}: must be positive")));
            }
            cp.schedule.derivative_filter = n;
        }
        for (flag, v) in [("--mu", &mu), ("--setpoints", &setpoints)] {
            if v.is_empty() || v.iter().any(|x| !x.is_finite() || *x <= 0.0) {
                return Err(usage(format!(
                    "{flag}: give positive numbers, e.g. 0.1,0.2"
                )));
            }
        }
        Ok(PreparedTune::Dc(DcTune {
            plant: DrillString::new(&p),
            grid: TuneGrid {
                mus: mu,
                setpoints,
                wob: p.bit_rock_weight_on_bit,
            },
            params: p,
            controller: cp,
            no_verify: self.no_verify,
            check_only: self.check_only,
            refinement: self.refinement,
        }))
    }

    fn prepare_rig(&self, model: &Model) -> Result<RigTune, RunError> {
        let base = model.controller_params();
        let setpoints = self.setpoints.clone().unwrap_or_else(|| {
            RIG_RPM
                .iter()
                .map(|rpm| rpm * std::f64::consts::PI / 30.0)
                .collect()
        });
        let r = &self.rig;
        let grid = RigGrid {
            setpoints,
            brake_forces: r.brake_forces.clone(),
            ramp_time: r.ramp_time,
            held_out: parse_hold_out(&r.hold_out)?,
            brake_at: r.brake_at,
            duration: r.duration,
        };
        grid.validate().map_err(usage)?;
        let gains_ok = |v: &[f64]| !v.is_empty() && v.iter().all(|x| x.is_finite() && *x >= 0.0);
        if !gains_ok(&r.kp) || !gains_ok(&r.ki) {
            return Err(usage("--kp, --ki: give non-negative gains, e.g. 0.5,1"));
        }
        let n = self
            .derivative_filter
            .unwrap_or(base.schedule.derivative_filter);
        Ok(RigTune {
            params: model.plant_params(),
            candidates: candidates(&r.kp, &r.ki, 0.0, n),
            base,
            grid,
        })
    }
}

/// `--hold-out`: `SETPOINT:FORCE` items, `none`, or section 4.12's cases when not given.
pub fn parse_hold_out(v: &Option<Vec<String>>) -> Result<Vec<(f64, f64)>, RunError> {
    let Some(items) = v else {
        return Ok(SECTION_4_12.to_vec());
    };
    if items.len() == 1 && items[0] == "none" {
        return Ok(Vec::new());
    }
    items
        .iter()
        .map(|s| {
            let bad = || {
                usage(format!(
                    "--hold-out {s}: give SETPOINT:FORCE in rad/s and N, e.g. 10.471976:1"
                ))
            };
            let (w, f) = s.split_once(':').ok_or_else(bad)?;
            let w: f64 = w.trim().parse().map_err(|_| bad())?;
            let f: f64 = f.trim().parse().map_err(|_| bad())?;
            Ok((w, f))
        })
        .collect()
}

/// What of the controller parameters a tune varies: the mode and the schedule. The rest is the
/// request's.
#[derive(Debug, Clone, PartialEq)]
pub struct Controls {
    pub mode: ControllerMode,
    pub schedule: ScheduleParams,
}

impl Controls {
    pub fn of(cp: &ControllerParams) -> Self {
        Self {
            mode: cp.mode,
            schedule: cp.schedule.clone(),
        }
    }

    /// `base` with these controls.
    pub fn on(&self, base: &ControllerParams) -> ControllerParams {
        ControllerParams {
            mode: self.mode,
            schedule: self.schedule.clone(),
            ..base.clone()
        }
    }
}

/// One independent simulation (or set of them) of a tune.
#[derive(Debug, Clone, PartialEq)]
pub enum TuneJob {
    /// DC drive: the [`Score`] of a controller over the grid, both starts.
    Score(Controls),
    /// DC drive: the check of a schedule from one start, as its printed line.
    Check(Controls, Start),
    /// Rig: one case under a controller.
    Case(Controls, RigCase),
}

impl TuneJob {
    /// `score`, `check` or `case`.
    pub fn kind(&self) -> &'static str {
        match self {
            TuneJob::Score(_) => "score",
            TuneJob::Check(..) => "check",
            TuneJob::Case(..) => "case",
        }
    }

    /// Whether `r` is of the kind this job gives.
    pub fn fits(&self, r: &JobResult) -> bool {
        matches!(
            (self, r),
            (TuneJob::Score(_), JobResult::Score(_))
                | (TuneJob::Check(..), JobResult::Line(_))
                | (TuneJob::Case(..), JobResult::Outcome(_))
        )
    }
}

/// A job's result, of the job's own kind.
#[derive(Debug, Clone, PartialEq)]
pub enum JobResult {
    Score(Score),
    Line(String),
    Outcome(RigOutcome),
}

impl PreparedTune {
    /// Runs one job on the current rayon pool.
    pub fn run_job(&self, job: &TuneJob) -> Result<JobResult, SimError> {
        match (self, job) {
            (PreparedTune::Dc(t), TuneJob::Score(c)) => Ok(JobResult::Score(sim_score(
                &t.params,
                &c.on(&t.controller),
                &t.grid,
            )?)),
            (PreparedTune::Dc(t), TuneJob::Check(c, start)) => {
                let check = check_schedule(&t.params, &c.on(&t.controller), &t.grid, *start)?;
                Ok(JobResult::Line(check_line(&check)))
            }
            (PreparedTune::Rig(t), TuneJob::Case(c, case)) => Ok(JobResult::Outcome(run_case(
                &t.params,
                &c.on(&t.base),
                &t.grid,
                *case,
            )?)),
            (_, job) => Err(SimError::Unsupported(format!(
                "{} is not a job of this tune",
                job.kind()
            ))),
        }
    }

    /// [`PreparedTune::run_job`] on a pool of its own thread: where each worker process is
    /// one core, the global pool's thread per core would crowd it. The result is the same on
    /// any pool, so a pool that cannot be made leaves the job on the current one.
    pub fn run_job_alone(&self, job: &TuneJob) -> Result<JobResult, SimError> {
        match rayon::ThreadPoolBuilder::new().num_threads(1).build() {
            Ok(pool) => pool.install(|| self.run_job(job)),
            Err(_) => self.run_job(job),
        }
    }

    /// [`PreparedTune::run`] with each batch on the current rayon pool.
    pub fn run_local(&self, out: &mut dyn FnMut(&str)) -> Result<(), SimError> {
        self.run(
            &mut |jobs: Vec<TuneJob>| jobs.par_iter().map(|j| self.run_job(j)).collect(),
            out,
        )
    }

    /// The whole tune: every line `drill_sim tune` prints, to `out` as it comes, with the
    /// simulations of each step handed to `eval` as one batch, whose results come back in the
    /// batch's order, each [`TuneJob::fits`] its job (an evaluator that breaks this panics).
    pub fn run<E: From<SimError>>(
        &self,
        eval: &mut dyn FnMut(Vec<TuneJob>) -> Result<Vec<JobResult>, E>,
        out: &mut dyn FnMut(&str),
    ) -> Result<(), E> {
        match self {
            PreparedTune::Dc(t) => t.run(eval, out),
            PreparedTune::Rig(t) => t.run(eval, out),
        }
    }
}

fn scores(results: Vec<JobResult>) -> Vec<Score> {
    results
        .into_iter()
        .map(|r| match r {
            JobResult::Score(s) => s,
            r => panic!("a score job gave {r:?}"),
        })
        .collect()
}

fn outcomes(results: Vec<JobResult>) -> Vec<RigOutcome> {
    results
        .into_iter()
        .map(|r| match r {
            JobResult::Outcome(o) => o,
            r => panic!("a case job gave {r:?}"),
        })
        .collect()
}

impl DcTune {
    fn run<E: From<SimError>>(
        &self,
        eval: &mut dyn FnMut(Vec<TuneJob>) -> Result<Vec<JobResult>, E>,
        out: &mut dyn FnMut(&str),
    ) -> Result<(), E> {
        let mut cp = self.controller.clone();
        if !self.check_only {
            let conditions = self.grid.conditions();
            let design = linear_design(&self.plant, &conditions, &mut cp);
            out(&design_report(&design, conditions.len(), &cp));
            if !self.no_verify {
                let start = scores(eval(vec![TuneJob::Score(Controls::of(&cp))])?)[0];
                let mut r = Refiner::new(&self.plant, &self.grid, self.refinement, &cp, start);
                out(&step_report(&RefineStep::Start(start)));
                while let Some(trials) = r.trials(&cp) {
                    let jobs = trials.iter().map(|t| TuneJob::Score(Controls::of(t)));
                    let s = scores(eval(jobs.collect())?);
                    out(&step_report(&r.decide(&mut cp, trials, &s)));
                }
            }
            out(&schedule_report(&cp));
        }
        if self.no_verify {
            return Ok(());
        }
        out(&format!(
            "\ncheck by simulation ({}):",
            StickSlipRule::default().describe()
        ));
        let c = Controls::of(&cp);
        let jobs = [Start::Loaded, Start::Rest].map(|s| TuneJob::Check(c.clone(), s));
        for r in eval(jobs.to_vec())? {
            match r {
                JobResult::Line(l) => out(&l),
                r => panic!("a check job gave {r:?}"),
            }
        }
        Ok(())
    }
}

impl RigTune {
    fn run<E: From<SimError>>(
        &self,
        eval: &mut dyn FnMut(Vec<TuneJob>) -> Result<Vec<JobResult>, E>,
        out: &mut dyn FnMut(&str),
    ) -> Result<(), E> {
        let grid = &self.grid;
        out(&self.search_header());
        let open = Controls::of(&open_loop(&self.base));
        let mut speeds = Vec::new();
        for &w in &grid.setpoints {
            let cases = grid.design_cases_at(w);
            let controls = self
                .candidates
                .iter()
                .map(|g| Controls::of(&constant_schedule(&self.base, *g)))
                .chain([open.clone()]);
            let jobs = controls
                .flat_map(|c| {
                    cases
                        .iter()
                        .map(move |&case| TuneJob::Case(c.clone(), case))
                })
                .collect();
            let all = outcomes(eval(jobs)?);
            let mut per: Vec<Vec<RigOutcome>> =
                all.chunks(cases.len()).map(<[_]>::to_vec).collect();
            let open_outcomes = per.pop().expect("the open loop's cases");
            let d = speed_design(w, grid, &self.candidates, per, &open_outcomes);
            out(&format!(
                "{:>10.4} {:>6} {:>8.4} {:>8.4} {:>10.4} {:>10.4}",
                d.setpoint,
                d.outcomes.len(),
                d.gains.kp,
                d.gains.ki,
                d.cost,
                d.open_loop_cost
            ));
            speeds.push(d);
        }
        let design = rig_schedule(&self.base, grid, &speeds);
        out(&schedule_report(&design.params));
        out("    schedule.variable: bit_speed");
        out("    schedule.interpolation: linear");
        let ours = Controls::of(&design.params);
        let open = Controls::of(&open_loop(&design.params));
        let cases = grid.all_cases();
        let jobs = cases
            .iter()
            .flat_map(|&(c, _)| {
                [
                    TuneJob::Case(ours.clone(), c),
                    TuneJob::Case(open.clone(), c),
                ]
            })
            .collect();
        let results = outcomes(eval(jobs)?);
        out("\ncheck by simulation, every case (gain_scheduled | open_loop):");
        out(&format!(
            "{:>10} {:>6} {:>8} {:>5} | {:>8} {:>8} {:>10} | {:>8} {:>8} {:>10}",
            "w [rad/s]",
            "F [N]",
            "brake",
            "held",
            "dip",
            "amp",
            "recovery",
            "dip",
            "amp",
            "recovery"
        ));
        for (&(c, held), pair) in cases.iter().zip(results.chunks(2)) {
            out(&rig_check_line(c, held, &pair[0], &pair[1]));
        }
        Ok(())
    }

    fn search_header(&self) -> String {
        let grid = &self.grid;
        let held = if grid.held_out.is_empty() {
            "none".to_string()
        } else {
            grid.held_out
                .iter()
                .map(|(w, f)| format!("{w:.4} rad/s at {f} N"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        format!(
            "rig search: {} speeds x {} brake forces x (sudden, ramped over {} s), brake at {} s, {} s runs; {} candidate gain sets; held out: {held}\n\
             cost per case: severity before the brake + amplitude after it / setpoint + dip + recovery time / {SECONDS_PER_SEVERITY} s\n\
             {:>10} {:>6} {:>8} {:>8} {:>10} {:>10}",
            grid.setpoints.len(),
            grid.brake_forces.len(),
            grid.ramp_time,
            grid.brake_at,
            grid.duration,
            self.candidates.len(),
            "w [rad/s]", "cases", "kp", "ki", "cost", "open loop"
        )
    }
}

/// The linear design per breakpoint, as `drill_sim tune` prints it first.
pub fn design_report(design: &LinearDesign, conditions: usize, cp: &ControllerParams) -> String {
    let mut s = format!(
        "linear design: {conditions} conditions (mu x setpoint), {} candidate gain sets, N = {} 1/s\n{:>12} {:>8} {:>10} {:>10} {:>10} {:>15}",
        design.candidates,
        cp.schedule.derivative_filter,
        "TOB [N m]", "served", "kp", "ki", "kd", "worst Re(pole)"
    );
    for (b, (g, abscissa, served)) in cp.schedule.breakpoints.iter().zip(&design.breakpoints) {
        s += &format!(
            "\n{b:>12.4} {served:>8} {:>10.4} {:>10.4} {:>10.4} {abscissa:>15.4}",
            g.kp, g.ki, g.kd
        );
    }
    s
}

/// One step of the refinement as it is taken.
pub fn step_report(step: &RefineStep) -> String {
    match step {
        RefineStep::Start(score) => format!(
            "\nrefinement by simulation (score: unsettled start-ups, then stick-slip cells, then severity + (stall + settling time)/{SECONDS_PER_SEVERITY} s; both starts):\n  linear design: {score}"
        ),
        RefineStep::Breakpoint {
            pass,
            index,
            breakpoint,
            gains: g,
            score,
        } => format!(
            "  pass {pass}, breakpoint {index} ({breakpoint} N m): kp {:.4} ki {:.4} kd {:.4} -> {score}",
            g.kp, g.ki, g.kd
        ),
    }
}

/// The schedule as params file lines.
pub fn schedule_report(cp: &ControllerParams) -> String {
    let fmt = |v: &[f64]| {
        let s: Vec<String> = v.iter().map(|x| format!("{x:.4}")).collect();
        format!("[{}]", s.join(", "))
    };
    format!(
        "\nparams file lines (node drill_controller):\n    schedule.breakpoints: {}\n    schedule.kp: {}\n    schedule.ki: {}\n    schedule.kd: {}\n    schedule.derivative_filter: {}",
        fmt(&cp.schedule.breakpoints),
        fmt(&cp.schedule.kp),
        fmt(&cp.schedule.ki),
        fmt(&cp.schedule.kd),
        cp.schedule.derivative_filter
    )
}

/// Where the stiff PI sticks and slips from one start, and what the schedule makes of it.
pub fn check_line(c: &Check) -> String {
    let label = |c: &Cell| format!("(w {} rad/s, mu {})", c.setpoint, c.mu);
    let labels = |v: Vec<&Cell>| {
        if v.is_empty() {
            "none".to_string()
        } else {
            v.into_iter().map(label).collect::<Vec<_>>().join(" ")
        }
    };
    let stalled: Vec<String> = c
        .cured_but_stalled()
        .into_iter()
        .map(|m| format!("{} {:.1} s", label(m), m.stall_time))
        .collect();
    let sick = c.sick().len();
    format!(
        "  {:<7} stiff_pi sticks and slips in {}/{} cells; gain_scheduled cures {}/{} ({:.0} %); still: {}; new: {}; cured but stalled at the load: {}",
        c.start.name(),
        sick,
        c.stiff_pi.len(),
        c.cured().len(),
        sick,
        c.cured_share(),
        labels(c.still()),
        labels(c.new_cells()),
        if stalled.is_empty() {
            "none".to_string()
        } else {
            stalled.join(" ")
        },
    )
}

/// One case of the rig's check: the schedule's outcome beside the open loop's.
pub fn rig_check_line(c: RigCase, held: bool, ours: &RigOutcome, open: &RigOutcome) -> String {
    let fmt = |o: &RigOutcome| {
        format!(
            "{:>7.1}% {:>8.3} {:>10}",
            100.0 * o.dip,
            o.amplitude_after,
            o.recovery
                .map_or("never".to_string(), |r| format!("{r:.1} s"))
        )
    };
    let brake = match c.profile {
        BrakeProfile::Sudden => "sudden",
        BrakeProfile::Ramped(_) => "ramped",
    };
    format!(
        "{:>10.4} {:>6} {brake:>8} {:>5} | {} | {}",
        c.setpoint,
        c.brake_force,
        if held { "yes" } else { "" },
        fmt(ours),
        fmt(open)
    )
}
