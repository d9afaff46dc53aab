//! `drill_sim tune`: designs the gain schedule by the method of `control::tuning`, refines it
//! by simulation and checks it against the stiff-PI baseline ([`drill_core::sim::tune`]); on a
//! plant with a speed-loop drive (the lab rig) it searches the schedule on bit speed over
//! speeds × brake forces instead ([`drill_core::sim::rig_tune`]). This module holds the flags
//! and the printing.

use crate::args::ModelArgs;
use crate::error::CliError;
use crate::jobs::with_jobs;
use crate::model;
use clap::Args;
use drill_core::control::ControllerParams;
use drill_core::model::{DrillString, DriveKind, PlantParams};
use drill_core::sim::map::{Cell, Start, StickSlipRule};
use drill_core::sim::rig_tune::{
    candidates, check_rig, design_rig_schedule, BrakeProfile, RigCase, RigGrid, RigOutcome,
    SpeedDesign,
};
use drill_core::sim::tune::{
    check_schedule, linear_design, refine, RefineStep, Refinement, TuneGrid, SECONDS_PER_SEVERITY,
};

#[derive(Debug, Args)]
pub struct TuneArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    /// Friction coefficients of the design and check conditions (DC-drive plants only)
    /// [default: 0.09,0.2,0.3,0.4].
    #[arg(long, value_delimiter = ',', value_name = "LIST")]
    pub mu: Option<Vec<f64>>,
    /// Setpoints [rad/s] of the design and check conditions [default: 3,5,7,9,11,13,15; on a
    /// speed-loop rig 50, 75, 100, 125, 150, 200 and 250 rpm, which are also the breakpoints].
    #[arg(long, value_delimiter = ',', value_name = "LIST")]
    pub setpoints: Option<Vec<f64>>,
    #[command(flatten)]
    pub rig: RigArgs,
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

/// The rig's search (plants with `drive.kind: speed_loop`).
#[derive(Debug, Args)]
pub struct RigArgs {
    /// Speed-loop rig: brake forces [N] of the design cases, each applied sudden and ramped.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "0.5,0.75,1",
        value_name = "LIST"
    )]
    pub brake_forces: Vec<f64>,
    /// Speed-loop rig: ramp time of the ramped brake cases [s].
    #[arg(long, default_value_t = 5.0, value_name = "SECONDS")]
    pub ramp_time: f64,
    /// Speed-loop rig: SETPOINT:FORCE cases left out of the design, both profiles [default:
    /// section 4.12's 100 and 150 rpm at 1 N]; `none` holds nothing out.
    #[arg(long, value_delimiter = ',', value_name = "LIST")]
    pub hold_out: Option<Vec<String>>,
    /// Speed-loop rig: when the brake is applied in each run [s].
    #[arg(long, default_value_t = 30.0, value_name = "SECONDS")]
    pub brake_at: f64,
    /// Speed-loop rig: length of each run [s].
    #[arg(long, default_value_t = 70.0, value_name = "SECONDS")]
    pub duration: f64,
    /// Speed-loop rig: candidate proportional gains [rad/s of motor-speed reference per rad/s].
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "0.1,0.3,0.6,1,1.5,2,3,5",
        value_name = "LIST"
    )]
    pub kp: Vec<f64>,
    /// Speed-loop rig: candidate integral gains [1/s]. No 0 by default: where the schedule's
    /// ki is 0, the integral that other breakpoints built up during a dip stays as an offset.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "0.01,0.03,0.1,0.3",
        value_name = "LIST"
    )]
    pub ki: Vec<f64>,
}

/// Section 4.12's held-out cases: 100 and 150 rpm under the 1 N brake.
const SECTION_4_12: [(f64, f64); 2] = [(10.471976, 1.0), (15.707963, 1.0)];

/// The rig's default speeds [rpm].
const RIG_RPM: [f64; 7] = [50.0, 75.0, 100.0, 125.0, 150.0, 200.0, 250.0];

pub fn tune_cmd(a: TuneArgs) -> Result<(), CliError> {
    let model = model::load(&a.model)?;
    let p = model.plant_params();
    if p.drive_kind == DriveKind::SpeedLoop {
        if a.mu.is_some() || a.check_only || a.no_verify {
            return Err(CliError::Usage(
                "--mu, --check-only and --no-verify are for DC-drive plants: a speed-loop rig's \
                 load is its brake, and its design is the simulated search"
                    .into(),
            ));
        }
        return rig_tune_cmd(&a, &model);
    }
    let mu = a.mu.clone().unwrap_or_else(|| vec![0.09, 0.2, 0.3, 0.4]);
    let setpoints = a
        .setpoints
        .clone()
        .unwrap_or_else(|| vec![3.0, 5.0, 7.0, 9.0, 11.0, 13.0, 15.0]);
    let mut cp = model.controller_params();
    if let Some(n) = a.derivative_filter {
        if !(n.is_finite() && n > 0.0) {
            return Err(CliError::Usage(format!(
                "--derivative-filter {n}: must be positive"
            )));
        }
        cp.schedule.derivative_filter = n;
    }
    for (flag, v) in [("--mu", &mu), ("--setpoints", &setpoints)] {
        if v.is_empty() || v.iter().any(|x| !x.is_finite() || *x <= 0.0) {
            return Err(CliError::Usage(format!(
                "{flag}: give positive numbers, e.g. 0.1,0.2"
            )));
        }
    }
    let (plant, _) = model.build();
    let grid = TuneGrid {
        mus: mu,
        setpoints,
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

fn parse_hold_out(v: &Option<Vec<String>>) -> Result<Vec<(f64, f64)>, CliError> {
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
                CliError::Usage(format!(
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

/// `drill_sim tune` on a speed-loop rig: the search, printed speed by speed, then the schedule
/// and its check on every case, held-out ones included.
fn rig_tune_cmd(a: &TuneArgs, model: &model::Model) -> Result<(), CliError> {
    let p = model.plant_params();
    let base = model.controller_params();
    let setpoints = a.setpoints.clone().unwrap_or_else(|| {
        RIG_RPM
            .iter()
            .map(|rpm| rpm * std::f64::consts::PI / 30.0)
            .collect()
    });
    let grid = RigGrid {
        setpoints,
        brake_forces: a.rig.brake_forces.clone(),
        ramp_time: a.rig.ramp_time,
        held_out: parse_hold_out(&a.rig.hold_out)?,
        brake_at: a.rig.brake_at,
        duration: a.rig.duration,
    };
    grid.validate().map_err(CliError::Usage)?;
    let gains_ok = |v: &[f64]| !v.is_empty() && v.iter().all(|x| x.is_finite() && *x >= 0.0);
    if !gains_ok(&a.rig.kp) || !gains_ok(&a.rig.ki) {
        return Err(CliError::Usage(
            "--kp, --ki: give non-negative gains, e.g. 0.5,1".into(),
        ));
    }
    let n = a
        .derivative_filter
        .unwrap_or(base.schedule.derivative_filter);
    let set = candidates(&a.rig.kp, &a.rig.ki, 0.0, n);
    println!(
        "rig search: {} speeds x {} brake forces x (sudden, ramped over {} s), brake at {} s, {} s runs; {} candidate gain sets; held out: {}",
        grid.setpoints.len(),
        grid.brake_forces.len(),
        grid.ramp_time,
        grid.brake_at,
        grid.duration,
        set.len(),
        if grid.held_out.is_empty() {
            "none".to_string()
        } else {
            grid.held_out
                .iter()
                .map(|(w, f)| format!("{w:.4} rad/s at {f} N"))
                .collect::<Vec<_>>()
                .join(", ")
        }
    );
    println!(
        "cost per case: severity before the brake + amplitude after it / setpoint + dip + recovery time / {SECONDS_PER_SEVERITY} s"
    );
    println!(
        "{:>10} {:>6} {:>8} {:>8} {:>10} {:>10}",
        "w [rad/s]", "cases", "kp", "ki", "cost", "open loop"
    );
    let (design, _) = with_jobs(a.jobs, || {
        design_rig_schedule(&p, &base, &grid, &set, |d: &SpeedDesign| {
            println!(
                "{:>10.4} {:>6} {:>8.4} {:>8.4} {:>10.4} {:>10.4}",
                d.setpoint,
                d.outcomes.len(),
                d.gains.kp,
                d.gains.ki,
                d.cost,
                d.open_loop_cost
            )
        })
    })?;
    let design = design?;
    print_schedule(&design.params);
    println!("    schedule.variable: bit_speed");
    println!("    schedule.interpolation: linear");
    let (checked, _) = with_jobs(a.jobs, || check_rig(&p, &design.params, &grid))?;
    println!("\ncheck by simulation, every case (gain_scheduled | open_loop):");
    println!(
        "{:>10} {:>6} {:>8} {:>5} | {:>8} {:>8} {:>10} | {:>8} {:>8} {:>10}",
        "w [rad/s]", "F [N]", "brake", "held", "dip", "amp", "recovery", "dip", "amp", "recovery"
    );
    let fmt = |o: &RigOutcome| {
        format!(
            "{:>7.1}% {:>8.3} {:>10}",
            100.0 * o.dip,
            o.amplitude_after,
            o.recovery
                .map_or("never".to_string(), |r| format!("{r:.1} s"))
        )
    };
    for (c, held, ours, open) in checked? {
        let RigCase {
            setpoint,
            brake_force,
            profile,
        } = c;
        let brake = match profile {
            BrakeProfile::Sudden => "sudden",
            BrakeProfile::Ramped(_) => "ramped",
        };
        println!(
            "{setpoint:>10.4} {brake_force:>6} {brake:>8} {:>5} | {} | {}",
            if held { "yes" } else { "" },
            fmt(&ours),
            fmt(&open)
        );
    }
    Ok(())
}
