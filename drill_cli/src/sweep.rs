//! `drill_sim sweep`: the rig's speed sweep of thesis Table 4.4 in one batch
//! ([`drill_core::sim::sweep`]). Every speed runs with no brake, a sudden brake and a ramp
//! brake; the cases run in parallel and each is summarised in one CSV row.

use crate::args::{IntegratorArg, ModelArgs};
use crate::error::CliError;
use crate::jobs::with_jobs;
use crate::validators::{positive, positive_grid, Grid};
use clap::Args;
use drill_core::sim::sweep::{
    run_sweep, write_sweep_csv, SweepConfig, SweepError, SweepRequest, BRAKE_AT, BRAKE_FORCE,
    DURATION, RAMP_TIME, SAMPLE_RATE, SWEEP_CONTROLLER, TABLE_4_4_RPM, WINDOW_FROM,
};
use drill_core::sim::StickSlipRule;
use std::fs::File;
use std::io::BufWriter;
use std::path::PathBuf;

const AFTER_HELP: &str = "\
One run from rest per speed and brake mode: `none`, `sudden` (the solenoid: the full force at
--brake-at) and `ramp` (the linear actuator: force rising linearly from 0 at --brake-at over
--ramp-time; Table 3.5's STEP over 7 s). No weight on bit. Cases run in parallel (--jobs); the
CSV is the same for any --jobs.

Metrics over the window --window-from to the end of the run, on the bit speed recorded at
--sample-rate: omega_mean/min/max [rad/s], severity SSI = (max-min)/(2 mean), stick_fraction
(|w_bit| < 0.1 rad/s), dominant_frequency [Hz] and dominant_amplitude [rad/s] (peak of the
single-sided Hann spectrum, mean removed), beside rotary_frequency = rpm/60 [Hz] (eq. 3.22),
max |motor torque| and |string torque| [N m], stick_slip (sticks, or severity > 0.5).

Writes DIR/sweep_<params-stem>_<controller>.csv, one row per case, speeds in the order given.
The defaults are Table 4.4's programme; `drill_sim programme --format json` prints them.";

/// The speed sweep of thesis Table 4.4: speeds x {no brake, sudden brake, ramp brake}.
#[derive(Debug, Args)]
#[command(after_help = AFTER_HELP)]
pub struct SweepArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    /// Controller (open_loop: the rig's uncontrolled runs).
    #[arg(long, default_value = SWEEP_CONTROLLER, value_name = "NAME")]
    pub controller: String,
    /// Motor speeds [rpm], a comma list or START:STOP:COUNT (Table 4.4).
    #[arg(long, default_value_t = Grid(TABLE_4_4_RPM.to_vec()), value_name = "LIST", value_parser = positive_grid)]
    pub rpm: Grid,
    /// Brake normal force of the sudden and the ramp case [N].
    #[arg(long, default_value_t = BRAKE_FORCE, value_name = "NEWTON", value_parser = positive)]
    pub brake_force: f64,
    /// When the brake is applied [s].
    #[arg(long, default_value_t = BRAKE_AT, value_name = "SECONDS", value_parser = positive)]
    pub brake_at: f64,
    /// Rise time of the ramp brake [s].
    #[arg(long, default_value_t = RAMP_TIME, value_name = "SECONDS", value_parser = positive)]
    pub ramp_time: f64,
    /// Simulated time of each case [s].
    #[arg(long, default_value_t = DURATION, value_name = "SECONDS", value_parser = positive)]
    pub duration: f64,
    /// Start of the metrics window [s]; it runs to the end.
    #[arg(long, default_value_t = WINDOW_FROM, value_name = "SECONDS", value_parser = positive)]
    pub window_from: f64,
    /// Rate at which the bit speed is recorded for the metrics [Hz] (at most 1/sim.dt).
    #[arg(long, default_value_t = SAMPLE_RATE, value_name = "HZ", value_parser = positive)]
    pub sample_rate: f64,
    /// Output directory.
    #[arg(long, default_value = "bags/sweep", value_name = "DIR")]
    pub out: PathBuf,
    /// Control and integration period [s] [default: 1/--sample-rate with the open_loop
    /// controller, whose voltage is constant so the period only records; else sim.dt].
    #[arg(long, value_name = "SECONDS", value_parser = positive)]
    pub dt: Option<f64>,
    /// Integrator [default: rodas4 with the open_loop controller, which it steps across
    /// periods at the accuracy of sim.rel_tol/abs_tol; else sim.integrator].
    #[arg(long, value_enum, value_name = "NAME")]
    pub integrator: Option<IntegratorArg>,
    /// Worker threads [default: the number of cores].
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..))]
    pub jobs: Option<u16>,
}

pub fn sweep_cmd(a: SweepArgs) -> Result<(), CliError> {
    let request = SweepRequest {
        params: a.model.params.clone(),
        overrides: a.model.param.clone(),
        controller: a.controller.clone(),
        dt: a.dt,
        integrator: a.integrator.map(|i| i.name().to_string()),
        config: SweepConfig {
            rpms: a.rpm.0.clone(),
            brake_force: a.brake_force,
            brake_at: a.brake_at,
            ramp_time: a.ramp_time,
            duration: a.duration,
            window_from: a.window_from,
            sample_rate: a.sample_rate,
            rule: StickSlipRule::default(),
        },
    };
    let sweep = request.prepare()?;
    let (p, cp, cfg) = (&sweep.params, &sweep.controller, &sweep.config);
    let started = std::time::Instant::now();
    let (results, jobs) = with_jobs(a.jobs.map(usize::from), || run_sweep(p, cp, cfg))?;
    let results = results.map_err(SweepError::worded)?;
    let wall = started.elapsed().as_secs_f64();

    std::fs::create_dir_all(&a.out)
        .map_err(|e| CliError::Io(format!("--out {}: {e}", a.out.display())))?;
    let csv = a
        .out
        .join(format!("sweep_{}_{}.csv", a.model.stem(), a.controller));
    let comments = sweep.comments(&a.model.describe(), &a.controller);
    File::create(&csv)
        .and_then(|f| write_sweep_csv(BufWriter::new(f), &comments, &results, cfg))
        .map_err(|e| CliError::Io(format!("writing {}: {e}", csv.display())))?;

    println!(
        "sweep: {} cases of {} s in {wall:.3} s wall on {jobs} thread(s)",
        results.len(),
        a.duration
    );
    println!(
        "{:>6} {:>7} {:>10} {:>10} {:>10} {:>9} {:>10} {:>10}",
        "rpm", "brake", "mean", "min", "max", "severity", "f_dom_Hz", "rpm/60_Hz"
    );
    for c in &results {
        let m = &c.metrics;
        println!(
            "{:>6} {:>7} {:>10.3} {:>10.3} {:>10.3} {:>9.3} {:>10.3} {:>10.3}",
            c.rpm,
            c.brake.name(),
            m.omega_mean,
            m.omega_min,
            m.omega_max,
            m.severity,
            m.dominant_frequency,
            c.rpm / 60.0
        );
    }
    println!("csv: {}", csv.display());
    Ok(())
}
