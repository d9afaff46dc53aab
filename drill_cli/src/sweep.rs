//! `drill_sim sweep`: the rig's speed sweep of thesis Table 4.4 in one batch. Every speed runs
//! with no brake, a sudden brake and a ramped brake; the cases run in parallel and each is
//! summarised in one CSV row.

use super::args::{ControllerArgs, IntegratorArg, ModelArgs};
use super::map::Grid;
use super::CliError;
use drill_core::model::BrakeCommand;
use drill_core::params::Value;
use drill_core::sim::map::STICK_THRESHOLD;
use drill_core::sim::{simulate, window_metrics, Metrics, RunSpec, StickSlipRule};
use clap::Args;
use rayon::prelude::*;
use std::fs::File;
use std::io::{BufWriter, Write};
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

Writes DIR/sweep_<params-stem>_<controller>.csv, one row per case, speeds in the order given.";

/// The speed sweep of thesis Table 4.4: speeds x {no brake, sudden brake, ramped brake}.
#[derive(Debug, Args)]
#[command(after_help = AFTER_HELP)]
pub struct SweepArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    /// Controller (open_loop: the rig's uncontrolled runs).
    #[arg(long, default_value = "open_loop", value_name = "NAME")]
    pub controller: String,
    /// Motor speeds [rpm], a comma list or START:STOP:COUNT (Table 4.4).
    #[arg(long, default_value = "47,100,170,216,260,340", value_name = "LIST", value_parser = rpm_grid)]
    pub rpm: Grid,
    /// Brake normal force of the sudden and the ramped case [N].
    #[arg(long, default_value_t = 1.0, value_name = "NEWTON", value_parser = super::scenario::positive)]
    pub brake_force: f64,
    /// When the brake is applied [s].
    #[arg(long, default_value_t = 10.0, value_name = "SECONDS", value_parser = super::scenario::positive)]
    pub brake_at: f64,
    /// Rise time of the ramped brake [s].
    #[arg(long, default_value_t = 7.0, value_name = "SECONDS", value_parser = super::scenario::positive)]
    pub ramp_time: f64,
    /// Simulated time of each case [s].
    #[arg(long, default_value_t = 60.0, value_name = "SECONDS", value_parser = super::scenario::positive)]
    pub duration: f64,
    /// Start of the metrics window [s]; it runs to the end.
    #[arg(long, default_value_t = 20.0, value_name = "SECONDS", value_parser = super::scenario::positive)]
    pub window_from: f64,
    /// Rate at which the bit speed is recorded for the metrics [Hz] (at most 1/sim.dt).
    #[arg(long, default_value_t = 1000.0, value_name = "HZ", value_parser = super::scenario::positive)]
    pub sample_rate: f64,
    /// Output directory.
    #[arg(long, default_value = "bags/sweep", value_name = "DIR")]
    pub out: PathBuf,
    /// Control and integration period [s] [default: 1/--sample-rate with the open_loop
    /// controller, whose voltage is constant so the period only records; else sim.dt].
    #[arg(long, value_name = "SECONDS", value_parser = super::scenario::positive)]
    pub dt: Option<f64>,
    /// Integrator [default: rodas4 with the open_loop controller, which it steps across
    /// periods at the accuracy of sim.rel_tol/abs_tol; else sim.integrator].
    #[arg(long, value_enum, value_name = "NAME")]
    pub integrator: Option<IntegratorArg>,
    /// Worker threads [default: the number of cores].
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..))]
    pub jobs: Option<u16>,
}

fn rpm_grid(s: &str) -> Result<Grid, String> {
    super::map::setpoint_grid(s)
}

/// How the brake is applied in one case.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BrakeMode {
    None,
    Sudden,
    Ramp,
}

impl BrakeMode {
    pub const ALL: [BrakeMode; 3] = [BrakeMode::None, BrakeMode::Sudden, BrakeMode::Ramp];

    pub fn name(self) -> &'static str {
        match self {
            BrakeMode::None => "none",
            BrakeMode::Sudden => "sudden",
            BrakeMode::Ramp => "ramp",
        }
    }
}

/// One computed case.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    pub rpm: f64,
    pub brake: BrakeMode,
    pub metrics: Metrics,
    pub stick_slip: bool,
}

const CSV_HEADER: &str = "rpm,setpoint,brake,brake_force,brake_at,ramp_time,window_from,window_to,\
omega_mean,omega_min,omega_max,severity,stick_fraction,dominant_frequency,dominant_amplitude,\
rotary_frequency,max_motor_torque,max_string_torque,stick_slip";

fn rad_per_s(rpm: f64) -> f64 {
    rpm * 2.0 * std::f64::consts::PI / 60.0
}

pub fn sweep_cmd(a: SweepArgs) -> Result<(), CliError> {
    let mut model = super::model::load(&a.model)?;
    super::model::apply_controller_args(&mut model, &ControllerArgs {
        controller: Some(a.controller.clone()),
        wob_regulation: None,
        observer: false,
    })?;
    // In open loop the period is only the recording's: the stiff integrator need not resolve
    // the rig's L/R = 0.26 ms with 0.1 ms periods as RK4 must (params/lab_rig.yaml). A period
    // or integrator set with -p is kept.
    let given = |name: &str| {
        a.model
            .param
            .iter()
            .any(|s| s.starts_with(&format!("{name}=")))
    };
    let open_loop = a.controller == "open_loop";
    let dt =
        a.dt.or((open_loop && !given("sim.dt")).then(|| 1.0 / a.sample_rate));
    model.set_opt("--dt", "sim.dt", dt.map(Value::Double))?;
    let integrator = a
        .integrator
        .map(|i| i.name())
        .or((open_loop && !given("sim.integrator")).then_some("rodas4"));
    model.set_opt(
        "--integrator",
        "sim.integrator",
        integrator.map(|s| Value::Str(s.into())),
    )?;
    let p = model.plant_params();
    if a.brake_force > p.brake_max_force {
        return Err(CliError::Usage(format!(
            "--brake-force {} N exceeds brake.max_force {} N",
            a.brake_force, p.brake_max_force
        )));
    }
    if a.window_from >= a.duration {
        return Err(CliError::Usage(format!(
            "--window-from {} s must be before the end of the run (--duration {} s)",
            a.window_from, a.duration
        )));
    }
    if a.sample_rate * p.sim_dt > 1.0 + 1e-9 {
        return Err(CliError::Usage(format!(
            "--sample-rate {} Hz is above 1/sim.dt = {} Hz",
            a.sample_rate,
            1.0 / p.sim_dt
        )));
    }
    let record_every = ((1.0 / (a.sample_rate * p.sim_dt)).round() as usize).max(1);
    let jobs = a.jobs.map_or_else(
        || std::thread::available_parallelism().map_or(1, |n| n.get()),
        |j| j as usize,
    );
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| CliError::Io(format!("--jobs {jobs}: {e}")))?;
    let cases: Vec<(f64, BrakeMode)> = a
        .rpm
        .0
        .iter()
        .flat_map(|&rpm| BrakeMode::ALL.map(|b| (rpm, b)))
        .collect();
    let rule = StickSlipRule::default();
    let started = std::time::Instant::now();
    let results: Vec<Case> = pool.install(|| {
        cases
            .par_iter()
            .map(|&(rpm, brake)| {
                let (plant, mut stack) = model.build();
                let mut spec = RunSpec::new(&p, rad_per_s(rpm), a.duration);
                spec.record_every = record_every;
                let force = a.brake_force;
                spec.brake_events = match brake {
                    BrakeMode::None => vec![],
                    BrakeMode::Sudden => vec![(a.brake_at, BrakeCommand::Sudden { force })],
                    BrakeMode::Ramp => vec![(
                        a.brake_at,
                        BrakeCommand::Ramp {
                            force,
                            ramp_time: a.ramp_time,
                        },
                    )],
                };
                let run = simulate(&plant, &mut stack, &spec)?;
                let metrics =
                    window_metrics(&run.samples, a.window_from, f64::INFINITY, STICK_THRESHOLD)
                        .ok_or_else(|| {
                            CliError::Usage(format!(
                                "the window from {} s to {} s holds fewer than 4 samples at {} Hz",
                                a.window_from, a.duration, a.sample_rate
                            ))
                        })?;
                Ok(Case {
                    rpm,
                    brake,
                    stick_slip: rule.applies(&metrics),
                    metrics,
                })
            })
            .collect::<Result<Vec<_>, CliError>>()
    })?;
    let wall = started.elapsed().as_secs_f64();

    let stem = a
        .model
        .params
        .as_ref()
        .and_then(|p| p.file_stem())
        .map_or("defaults".to_string(), |s| s.to_string_lossy().into_owned());
    std::fs::create_dir_all(&a.out)
        .map_err(|e| CliError::Io(format!("--out {}: {e}", a.out.display())))?;
    let csv = a.out.join(format!("sweep_{stem}_{}.csv", a.controller));
    let write = || -> std::io::Result<()> {
        let mut out = BufWriter::new(File::create(&csv)?);
        writeln!(
            out,
            "# drill_sim sweep: params {}, controller {}, {} cases of {} s, recorded at {} Hz",
            a.model
                .params
                .as_ref()
                .map_or("built-in defaults".to_string(), |p| p.display().to_string()),
            a.controller,
            results.len(),
            a.duration,
            1.0 / (record_every as f64 * p.sim_dt)
        )?;
        writeln!(
            out,
            "# brake: none; sudden {} N at {} s; ramp 0 -> {} N from {} s over {} s. No WOB. {}",
            a.brake_force,
            a.brake_at,
            a.brake_force,
            a.brake_at,
            a.ramp_time,
            rule.describe()
        )?;
        writeln!(out, "{CSV_HEADER}")?;
        for c in &results {
            let m = &c.metrics;
            let (force, ramp) = match c.brake {
                BrakeMode::None => (0.0, 0.0),
                BrakeMode::Sudden => (a.brake_force, 0.0),
                BrakeMode::Ramp => (a.brake_force, a.ramp_time),
            };
            writeln!(
                out,
                "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                c.rpm,
                rad_per_s(c.rpm),
                c.brake.name(),
                force,
                if c.brake == BrakeMode::None {
                    0.0
                } else {
                    a.brake_at
                },
                ramp,
                m.from,
                m.to,
                m.omega_mean,
                m.omega_min,
                m.omega_max,
                m.severity,
                m.stick_fraction,
                m.dominant_frequency,
                m.dominant_amplitude,
                c.rpm / 60.0,
                m.max_motor_torque,
                m.max_string_torque,
                c.stick_slip
            )?;
        }
        out.flush()
    };
    write().map_err(|e| CliError::Io(format!("writing {}: {e}", csv.display())))?;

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
