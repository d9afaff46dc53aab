//! `drill_sim tune`: designs the gain schedule by the method of `control::tuning`, refines it
//! by simulation and checks it against the stiff-PI baseline ([`drill_core::sim::tune`]); this
//! module holds the flags and the printing.

use crate::args::ModelArgs;
use crate::error::CliError;
use crate::jobs::with_jobs;
use crate::model;
use clap::Args;
use drill_core::control::ControllerParams;
use drill_core::model::{DrillString, PlantParams};
use drill_core::sim::map::{Cell, Start, StickSlipRule};
use drill_core::sim::tune::{
    check_schedule, linear_design, refine, RefineStep, Refinement, TuneGrid, SECONDS_PER_SEVERITY,
};

#[derive(Debug, Args)]
pub struct TuneArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    /// Friction coefficients of the design and check conditions.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "0.09,0.2,0.3,0.4",
        value_name = "LIST"
    )]
    pub mu: Vec<f64>,
    /// Setpoints [rad/s] of the design and check conditions.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "3,5,7,9,11,13,15",
        value_name = "LIST"
    )]
    pub setpoints: Vec<f64>,
    /// Derivative filter bandwidth N [1/s] of the designed PID (default: schedule.derivative_filter).
    #[arg(long, value_name = "PER_SECOND")]
    pub derivative_filter: Option<f64>,
    /// Only design; skip the check by simulation.
    #[arg(long, conflicts_with = "check_only")]
    pub no_verify: bool,
    /// Candidates per breakpoint tried in the simulated refinement.
    #[arg(long, default_value_t = 6, value_name = "K")]
    pub refine: usize,
    /// Sweeps over the breakpoints in the refinement (it stops early when a sweep changes nothing).
    #[arg(long, default_value_t = 2, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    pub passes: u32,
    /// Only check the schedule the parameters hold; no design.
    #[arg(long)]
    pub check_only: bool,
    /// Threads for the check (default: all cores).
    #[arg(long, value_name = "N")]
    pub jobs: Option<usize>,
}

pub fn tune_cmd(a: TuneArgs) -> Result<(), CliError> {
    let model = model::load(&a.model)?;
    let p = model.plant_params();
    let mut cp = model.controller_params();
    if let Some(n) = a.derivative_filter {
        if !(n.is_finite() && n > 0.0) {
            return Err(CliError::Usage(format!(
                "--derivative-filter {n}: must be positive"
            )));
        }
        cp.schedule.derivative_filter = n;
    }
    for (flag, v) in [("--mu", &a.mu), ("--setpoints", &a.setpoints)] {
        if v.is_empty() || v.iter().any(|x| !x.is_finite() || *x <= 0.0) {
            return Err(CliError::Usage(format!(
                "{flag}: give positive numbers, e.g. 0.1,0.2"
            )));
        }
    }
    let (plant, _) = model.build();
    let grid = TuneGrid {
        mus: a.mu.clone(),
        setpoints: a.setpoints.clone(),
        wob: p.bit_rock_weight_on_bit,
    };
    // `--jobs 0` leaves the number of threads to rayon.
    let (done, _) = with_jobs(a.jobs, || -> Result<(), CliError> {
        if !a.check_only {
            design(&plant, &grid, &mut cp);
            if !a.no_verify {
                let how = Refinement {
                    candidates: a.refine,
                    passes: a.passes,
                };
                refine(&p, &plant, &grid, how, &mut cp, print_step)?;
            }
            print_schedule(&cp);
        }
        if a.no_verify {
            return Ok(());
        }
        check(&p, &cp, &grid)
    })?;
    done
}

/// First stage, printed: the linear design per breakpoint.
fn design(plant: &DrillString, grid: &TuneGrid, cp: &mut ControllerParams) {
    let conditions = grid.conditions();
    let design = linear_design(plant, &conditions, cp);
    println!(
        "linear design: {} conditions (mu x setpoint), {} candidate gain sets, N = {} 1/s",
        conditions.len(),
        design.candidates,
        cp.schedule.derivative_filter
    );
    println!(
        "{:>12} {:>8} {:>10} {:>10} {:>10} {:>15}",
        "TOB [N m]", "served", "kp", "ki", "kd", "worst Re(pole)"
    );
    for (b, (g, abscissa, served)) in cp.schedule.breakpoints.iter().zip(&design.breakpoints) {
        println!(
            "{b:>12.4} {served:>8} {:>10.4} {:>10.4} {:>10.4} {abscissa:>15.4}",
            g.kp, g.ki, g.kd
        );
    }
}

/// The refinement's progress, one line a step as it is taken.
fn print_step(step: &RefineStep) {
    match step {
        RefineStep::Start(score) => {
            println!("\nrefinement by simulation (score: unsettled start-ups, then stick-slip cells, then severity + (stall + settling time)/{SECONDS_PER_SEVERITY} s; both starts):");
            println!("  linear design: {score}");
        }
        RefineStep::Breakpoint {
            pass,
            index,
            breakpoint,
            gains: g,
            score,
        } => println!(
            "  pass {pass}, breakpoint {index} ({breakpoint} N m): kp {:.4} ki {:.4} kd {:.4} -> {score}",
            g.kp, g.ki, g.kd
        ),
    }
}

fn print_schedule(cp: &ControllerParams) {
    let fmt = |v: &[f64]| {
        let s: Vec<String> = v.iter().map(|x| format!("{x:.4}")).collect();
        format!("[{}]", s.join(", "))
    };
    println!("\nparams file lines (node drill_controller):");
    println!(
        "    schedule.breakpoints: {}",
        fmt(&cp.schedule.breakpoints)
    );
    println!("    schedule.kp: {}", fmt(&cp.schedule.kp));
    println!("    schedule.ki: {}", fmt(&cp.schedule.ki));
    println!("    schedule.kd: {}", fmt(&cp.schedule.kd));
    println!(
        "    schedule.derivative_filter: {}",
        cp.schedule.derivative_filter
    );
}

/// Where does the stiff PI stick and slip, and does the schedule in `cp` cure it? Printed.
fn check(p: &PlantParams, cp: &ControllerParams, grid: &TuneGrid) -> Result<(), CliError> {
    println!(
        "\ncheck by simulation ({}):",
        StickSlipRule::default().describe()
    );
    for start in [Start::Loaded, Start::Rest] {
        let c = check_schedule(p, cp, grid, start)?;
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
        println!(
            "  {:<7} stiff_pi sticks and slips in {}/{} cells; gain_scheduled cures {}/{} ({:.0} %); still: {}; new: {}; cured but stalled at the load: {}",
            start.name(),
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
        );
    }
    Ok(())
}
