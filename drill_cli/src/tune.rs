//! `drill_sim tune`: designs the gain schedule by the method of `control::tuning`, refines it
//! by simulation, and checks it against the stiff-PI baseline.

use super::args::TuneArgs;
use super::CliError;
use drill_core::control::tuning::{
    bin_conditions, candidate_grid, design_schedule, ranked_gains, Condition,
};
use drill_core::control::{ControllerParams, PidGains};
use drill_core::model::{DrillString, PlantParams};
use drill_core::sim::map::{
    compute_map, Cell, MapConfig, MapGrid, Start, StickSlipRule, DEFAULT_TRANSIENT,
};
use drill_core::sim::scenarios::Settling;

pub fn tune_cmd(a: TuneArgs) -> Result<(), CliError> {
    let model = super::model::load(&a.model)?;
    let p = model.plant_params();
    let mut cp = model.controller_params();
    if let Some(n) = a.derivative_filter {
        if !(n.is_finite() && n > 0.0) {
            return Err(CliError::Usage(format!(
                "--derivative-filter {n}: must be positive"
            )));
        }
        cp.schedule_derivative_filter = n;
    }
    for (flag, v) in [("--mu", &a.mu), ("--setpoints", &a.setpoints)] {
        if v.is_empty() || v.iter().any(|x| !x.is_finite() || *x <= 0.0) {
            return Err(CliError::Usage(format!(
                "{flag}: give positive numbers, e.g. 0.1,0.2"
            )));
        }
    }
    let (plant, _) = model.build();
    let conditions: Vec<Condition> =
        a.mu.iter()
            .flat_map(|&mu| {
                a.setpoints.iter().map(move |&omega| Condition {
                    mu,
                    omega,
                    wob: p.bit_rock_weight_on_bit,
                })
            })
            .collect();
    if !a.check_only {
        design(&plant, &conditions, &mut cp);
        if !a.no_verify {
            refine(&a, &p, &plant, &conditions, &mut cp)?;
        }
        print_schedule(&cp);
    }
    if a.no_verify {
        return Ok(());
    }
    check(&a, &p, &cp)
}

/// First stage: per breakpoint, the grid gains that damp the most linearised conditions.
fn design(plant: &DrillString, conditions: &[Condition], cp: &mut ControllerParams) {
    let candidates = candidate_grid(plant, cp.schedule_derivative_filter);
    let design = design_schedule(plant, &cp.schedule_breakpoints, conditions, &candidates);
    println!(
        "linear design: {} conditions (mu x setpoint), {} candidate gain sets, N = {} 1/s",
        conditions.len(),
        candidates.len(),
        cp.schedule_derivative_filter
    );
    println!(
        "{:>12} {:>8} {:>10} {:>10} {:>10} {:>15}",
        "TOB [N m]", "served", "kp", "ki", "kd", "worst Re(pole)"
    );
    for (b, (g, abscissa, served)) in cp.schedule_breakpoints.iter().zip(&design) {
        println!(
            "{b:>12.4} {served:>8} {:>10.4} {:>10.4} {:>10.4} {abscissa:>15.4}",
            g.kp, g.ki, g.kd
        );
    }
    for (i, (g, _, _)) in design.iter().enumerate() {
        set_gains(cp, i, g);
    }
}

fn set_gains(cp: &mut ControllerParams, i: usize, g: &PidGains) {
    cp.schedule_kp[i] = g.kp;
    cp.schedule_ki[i] = g.ki;
    cp.schedule_kd[i] = g.kd;
}

/// Second stage: the linearisation ignores how the load arrives (a WOB step can stop the bit
/// before any loop reacts), so for each breakpoint in turn try the best linear candidates in
/// closed-loop simulation and keep whichever scores best. The candidates of a breakpoint are the
/// best for its own conditions and the best for all of them (a set that suits every condition
/// is what a switch between breakpoints needs); `--passes` repeats the sweep, since a change at
/// one breakpoint moves the best choice at its neighbours.
fn refine(
    a: &TuneArgs,
    p: &PlantParams,
    plant: &DrillString,
    conditions: &[Condition],
    cp: &mut ControllerParams,
) -> Result<(), CliError> {
    let candidates = candidate_grid(plant, cp.schedule_derivative_filter);
    let bins = bin_conditions(plant, &cp.schedule_breakpoints, conditions);
    let overall = ranked_gains(plant, conditions, &candidates, a.refine);
    let mut best = sim_score(a, p, cp)?;
    println!("\nrefinement by simulation (score: unsettled start-ups, then stick-slip cells, then severity + (stall + settling time)/{SECONDS_PER_SEVERITY} s; both starts):");
    println!("  linear design: {best}");
    for pass in 1..=a.passes {
        let before = best;
        for (i, bin) in bins.iter().enumerate() {
            let mut trials = ranked_gains(plant, bin, &candidates, a.refine);
            for g in &overall {
                if !trials.contains(g) {
                    trials.push(*g);
                }
            }
            for g in trials {
                let mut trial = cp.clone();
                set_gains(&mut trial, i, &g);
                let score = sim_score(a, p, &trial)?;
                if score.better_than(&best) {
                    best = score;
                    *cp = trial;
                }
            }
            println!(
                "  pass {pass}, breakpoint {i} ({} N m): kp {:.4} ki {:.4} kd {:.4} -> {}",
                cp.schedule_breakpoints[i],
                cp.schedule_kp[i],
                cp.schedule_ki[i],
                cp.schedule_kd[i],
                best
            );
        }
        if best == before {
            break;
        }
    }
    Ok(())
}

/// Simulated score of a schedule over the grid, both starts: start-ups that never settle first
/// (a schedule must bring the unloaded string to speed), then stick-slip cells, then a cost
/// that adds each cell's severity (capped at 10), the time its bit stalled at the load and its
/// unloaded start-up's settling time, both over [`SECONDS_PER_SEVERITY`]: so that damping is
/// bought neither with a start-up a driller would not wait for nor with long stalls. Lower is
/// better.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Score {
    /// Unloaded start-ups that never settle within the horizon (counted per cell).
    unsettled: usize,
    stick_slip: usize,
    stalls: usize,
    severity: f64,
    stall_time: f64,
    /// Summed and mean settling time of the cells' unloaded start-ups [s].
    settle: f64,
    settle_mean: f64,
}

/// Seconds of stall or of start-up settling that weigh as much as one unit of severity.
const SECONDS_PER_SEVERITY: f64 = 10.0;

impl Score {
    fn cost(&self) -> f64 {
        self.severity + (self.stall_time + self.settle) / SECONDS_PER_SEVERITY
    }

    fn better_than(&self, o: &Score) -> bool {
        (self.unsettled, self.stick_slip) < (o.unsettled, o.stick_slip)
            || ((self.unsettled, self.stick_slip) == (o.unsettled, o.stick_slip)
                && self.cost() < o.cost() - 1e-9)
    }
}

impl std::fmt::Display for Score {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} unsettled start-ups, {} stick-slip cells; {} stalls, {:.1} s in all; summed severity {:.3}; mean start-up settling {:.1} s",
            self.unsettled, self.stick_slip, self.stalls, self.stall_time, self.severity, self.settle_mean
        )
    }
}

fn sim_score(a: &TuneArgs, p: &PlantParams, cp: &ControllerParams) -> Result<Score, CliError> {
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
    for start in [Start::Loaded, Start::Rest] {
        for c in run_grid(a, p, cp, start)? {
            s.unsettled += usize::from(!c.settle.settled);
            s.stick_slip += usize::from(c.stick_slip);
            s.stalls += usize::from(c.stall_time > 0.0);
            s.stall_time += c.stall_time;
            s.severity += c.metrics.severity.min(10.0);
            s.settle += c.settle.time;
            n += 1;
        }
    }
    s.settle_mean = s.settle / n.max(1) as f64;
    Ok(s)
}

fn print_schedule(cp: &ControllerParams) {
    let fmt = |v: &[f64]| {
        let s: Vec<String> = v.iter().map(|x| format!("{x:.4}")).collect();
        format!("[{}]", s.join(", "))
    };
    println!("\nparams file lines (node drill_controller):");
    println!(
        "    schedule.breakpoints: {}",
        fmt(&cp.schedule_breakpoints)
    );
    println!("    schedule.kp: {}", fmt(&cp.schedule_kp));
    println!("    schedule.ki: {}", fmt(&cp.schedule_ki));
    println!("    schedule.kd: {}", fmt(&cp.schedule_kd));
    println!(
        "    schedule.derivative_filter: {}",
        cp.schedule_derivative_filter
    );
}

fn run_grid(
    a: &TuneArgs,
    p: &PlantParams,
    cp: &ControllerParams,
    start: Start,
) -> Result<Vec<Cell>, CliError> {
    let grid = MapGrid {
        setpoints: a.setpoints.clone(),
        mus: a.mu.clone(),
        wobs: vec![p.bit_rock_weight_on_bit],
        brake_forces: None,
    };
    let cfg = MapConfig {
        start,
        settling: Settling::default(),
        transient: DEFAULT_TRANSIENT,
        window: 40.0,
        rule: StickSlipRule::default(),
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.jobs.unwrap_or(0))
        .build()
        .map_err(|e| CliError::Io(e.to_string()))?;
    Ok(pool.install(|| compute_map(p, cp, &grid, &cfg))?)
}

/// Where does the stiff PI stick and slip, and does the schedule in `cp` cure it?
fn check(a: &TuneArgs, p: &PlantParams, cp: &ControllerParams) -> Result<(), CliError> {
    let stiff = ControllerParams {
        mode: "stiff_pi".into(),
        ..cp.clone()
    };
    let ours = ControllerParams {
        mode: "gain_scheduled".into(),
        ..cp.clone()
    };
    println!(
        "\ncheck by simulation ({}):",
        StickSlipRule::default().describe()
    );
    for start in [Start::Loaded, Start::Rest] {
        let base = run_grid(a, p, &stiff, start)?;
        let mine = run_grid(a, p, &ours, start)?;
        let label = |c: &Cell| format!("(w {} rad/s, mu {})", c.setpoint, c.mu);
        let sick: Vec<usize> = (0..base.len()).filter(|&i| base[i].stick_slip).collect();
        let cured = sick.iter().filter(|&&i| !mine[i].stick_slip).count();
        let still: Vec<String> = sick
            .iter()
            .filter(|&&i| mine[i].stick_slip)
            .map(|&i| label(&mine[i]))
            .collect();
        let new: Vec<String> = (0..mine.len())
            .filter(|&i| mine[i].stick_slip && !base[i].stick_slip)
            .map(|i| label(&mine[i]))
            .collect();
        let share = if sick.is_empty() {
            100.0
        } else {
            100.0 * cured as f64 / sick.len() as f64
        };
        let stalled: Vec<String> = sick
            .iter()
            .filter(|&&i| !mine[i].stick_slip && mine[i].stall_time > 0.0)
            .map(|&i| format!("{} {:.1} s", label(&mine[i]), mine[i].stall_time))
            .collect();
        let list = |v: Vec<String>| {
            if v.is_empty() {
                "none".to_string()
            } else {
                v.join(" ")
            }
        };
        println!(
            "  {:<7} stiff_pi sticks and slips in {}/{} cells; gain_scheduled cures {cured}/{} ({share:.0} %); still: {}; new: {}; cured but stalled at the load: {}",
            start.name(),
            sick.len(),
            base.len(),
            sick.len(),
            list(still),
            list(new),
            list(stalled),
        );
    }
    Ok(())
}
