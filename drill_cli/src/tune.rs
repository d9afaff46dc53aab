//! `drill_sim tune`: designs the gain schedule by the method of `control::tuning`, refines it
//! by simulation and checks it against the stiff-PI baseline ([`drill_core::sim::tune`]); on a
//! plant with a speed-loop drive (the lab rig) it searches the schedule on bit speed over
//! speeds × brake forces instead ([`drill_core::sim::rig_tune`]). This module holds the flags;
//! the steps and their lines are [`drill_core::sim::tune_request`]'s.

use crate::args::ModelArgs;
use crate::error::CliError;
use crate::jobs::with_jobs;
use clap::Args;
use drill_core::sim::tune::Refinement;
use drill_core::sim::tune_request::{RigOptions, TuneRequest};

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

pub fn tune_cmd(a: TuneArgs) -> Result<(), CliError> {
    let r = &a.rig;
    let request = TuneRequest {
        params: a.model.params.clone(),
        overrides: a.model.param.clone(),
        mu: a.mu.clone(),
        setpoints: a.setpoints.clone(),
        derivative_filter: a.derivative_filter,
        no_verify: a.no_verify,
        check_only: a.check_only,
        refinement: Refinement {
            candidates: a.refine,
            passes: a.passes,
        },
        rig: RigOptions {
            brake_forces: r.brake_forces.clone(),
            ramp_time: r.ramp_time,
            hold_out: r.hold_out.clone(),
            brake_at: r.brake_at,
            duration: r.duration,
            kp: r.kp.clone(),
            ki: r.ki.clone(),
        },
    };
    let tune = request.prepare()?;
    // `--jobs 0` leaves the number of threads to rayon.
    let (done, _) = with_jobs(a.jobs, || tune.run_local(&mut |s| println!("{s}")))?;
    Ok(done?)
}
