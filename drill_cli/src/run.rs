//! `drill_sim run`: one simulated experiment to CSV, with a summary of its metrics.

use crate::args::{ControllerArgs, IntegratorArg, ModelArgs};
use crate::error::CliError;
use crate::validators::{finite, non_negative, positive};
use clap::Args;
use drill_core::model::distributed::Discretisation;
use drill_core::sim::request::{parse_brake, PreparedRun, RunPlant, RunRequest};
use drill_core::sim::{write_csv, Sample};
use std::fs::File;
use std::io::{self, BufWriter};
use std::path::PathBuf;

#[derive(Debug, Args)]
#[command(allow_negative_numbers = true)]
pub struct RunArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    #[command(flatten)]
    pub controller: ControllerArgs,
    /// Speed setpoint [rad/s].
    #[arg(long, default_value_t = 6.0, value_name = "RAD_PER_S", value_parser = finite)]
    pub setpoint: f64,
    /// Bit-rock friction coefficient μ [-] (default: bit_rock.friction_coefficient).
    #[arg(long, value_name = "MU", value_parser = finite)]
    pub mu: Option<f64>,
    /// Weight on bit once loaded [N] (default: bit_rock.weight_on_bit).
    #[arg(long, value_name = "NEWTON", value_parser = finite)]
    pub wob: Option<f64>,
    /// Time at which the weight on bit (the load) is applied [s]; no load if absent.
    #[arg(long, value_name = "SECONDS", value_parser = non_negative)]
    pub load_at: Option<f64>,
    /// Simulated time [s].
    #[arg(long, default_value_t = 60.0, value_name = "SECONDS", value_parser = positive)]
    pub duration: f64,
    /// Control and output period [s] (default: sim.dt).
    #[arg(long, value_name = "SECONDS", value_parser = positive)]
    pub dt: Option<f64>,
    /// Integrator (default: sim.integrator).
    #[arg(long, value_enum, value_name = "NAME")]
    pub integrator: Option<IntegratorArg>,
    /// Brake command `TIME:MODE:FORCE[:RAMP_TIME]` with MODE sudden, ramp or release
    /// (repeatable), e.g. `--brake 10:sudden:1` or `--brake 10:ramp:1:3`.
    #[arg(long, value_name = "SPEC")]
    pub brake: Vec<String>,
    /// Write the time series here (`-` for standard output).
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Record one row per this many control periods.
    #[arg(long, default_value_t = 1, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    pub record_every: u32,
    /// Start of the window the summary metrics are computed over [s] (default: load time + 10 s,
    /// or 20 s without load).
    #[arg(long, value_name = "SECONDS", value_parser = non_negative)]
    pub metrics_from: Option<f64>,
    /// Print one `timing:` line on standard error: the wall time of the simulation alone (no
    /// process start, parameter loading or file output) and its work, for benchmarks.
    #[arg(long)]
    pub timing: bool,
    /// Simulate N times in this process, for benchmarks: the timing line gives the fastest and
    /// the first (a fresh process's first runs also pay the kernel for mapping new memory).
    /// Every repeat must give the same samples, bit for bit; the files and the summary are the
    /// first run's.
    #[arg(long, default_value_t = 1, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    pub repeat: u32,
}

pub fn run_cmd(a: RunArgs) -> Result<(), CliError> {
    let request = RunRequest {
        params: a.model.params.clone(),
        overrides: a.model.param.clone(),
        controller: a.controller.choice(),
        setpoint: a.setpoint,
        mu: a.mu,
        wob: a.wob,
        load_at: a.load_at,
        duration: a.duration,
        dt: a.dt,
        integrator: a.integrator.map(|i| i.name().to_string()),
        brake: a
            .brake
            .iter()
            .map(|s| parse_brake(s))
            .collect::<Result<Vec<_>, _>>()?,
        record_every: a.record_every as usize,
    };
    let mut prepared = request.prepare()?;
    let started = std::time::Instant::now();
    let run = prepared.simulate()?;
    let wall = started.elapsed().as_secs_f64();
    let mut fastest = wall;
    for k in 2..=a.repeat {
        let started = std::time::Instant::now();
        let again = prepared.simulate()?;
        fastest = fastest.min(started.elapsed().as_secs_f64());
        if !same_samples(&again.samples, &run.samples) {
            return Err(CliError::Io(format!(
                "--repeat: run {k} of {} gave other samples than the first; the simulation \
                 should be deterministic (a bug: please report it with this command line)",
                a.repeat
            )));
        }
    }
    let PreparedRun {
        params: ref p,
        ref plant,
        ref ctrl,
        ref spec,
    } = prepared;
    let samples = run.samples;

    if let Some(path) = &a.csv {
        let result = if path.as_os_str() == "-" {
            write_csv(io::stdout().lock(), &samples)
        } else {
            let f = File::create(path)
                .map_err(|e| CliError::Io(format!("--csv {}: {e}", path.display())))?;
            write_csv(BufWriter::new(f), &samples)
        };
        result.map_err(|e| CliError::Io(format!("writing CSV: {e}")))?;
    }
    let from = a
        .metrics_from
        .unwrap_or_else(|| prepared.default_metrics_from());
    let summarised = std::time::Instant::now();
    let summary = prepared.summary(&samples, from);
    let summary_wall = summarised.elapsed().as_secs_f64();
    let real_time = spec.duration / wall.max(1e-9);
    match &plant {
        RunPlant::TwoDof(plant) => {
            eprintln!(
                "drill_sim: {} controller, setpoint {} rad/s, mu {}, load {}, {} s simulated in {:.3} s wall ({:.0}x real time)",
                ctrl.controller_name(),
                spec.setpoint,
                spec.friction_coefficient,
                a.load_at.map_or("none".to_string(), |t| format!("at {t} s ({} N)", spec.weight_on_bit)),
                spec.duration,
                wall,
                real_time
            );
            eprintln!(
                "linear natural frequency sqrt(k(J1+J2)/(J1 J2))/2pi = {:.4} Hz",
                plant.natural_frequency_hz()
            );
        }
        RunPlant::Distributed(d) => {
            let (n, sub) = d.substeps(spec.dt)?;
            let cfg = d.string.config();
            eprintln!(
                "drill_sim: {} controller on the distributed string, setpoint {} rad/s, wall mu {}, {}, \
                 {} s simulated in {:.3} s wall ({:.0}x real time)",
                ctrl.controller_name(),
                spec.setpoint,
                cfg.wall_friction.static_coefficient,
                d.bit,
                spec.duration,
                wall,
                real_time
            );
            let how = match cfg.discretisation {
                Discretisation::FiniteVolume => "finite volumes",
                Discretisation::Lumped => "lumped elements",
            };
            eprintln!(
                "distributed string: {} m, {} cells ({how}, per section {:?}), sub-step {:.6} s = {n} per {} s period \
                 (stability limit {:.6} s at Courant {})",
                cfg.length(),
                d.string.cell_count(),
                d.string.section_cells(),
                sub,
                spec.dt,
                d.string.max_substep(),
                cfg.courant
            );
        }
    }
    if let Some(st) = run.integrator_stats {
        eprintln!(
            "{} (rtol {}, atol {}): {} steps accepted, {} rejected, {} evaluations, {} Jacobians",
            p.sim_integrator,
            p.sim_rel_tol,
            p.sim_abs_tol,
            st.accepted,
            st.rejected,
            st.evaluations,
            st.jacobians
        );
    }
    eprintln!("{summary}");
    if a.timing {
        let periods = (spec.duration / spec.dt).round() as u64;
        // The distributed string evaluates no right-hand side: its work is cell-steps.
        let (evaluations, cell_steps) = match &plant {
            RunPlant::TwoDof(_) => (
                run.integrator_stats
                    .map_or(4 * periods, |st| st.evaluations),
                String::new(),
            ),
            RunPlant::Distributed(d) => {
                let (n, _) = d.substeps(spec.dt)?;
                let cells = d.string.cell_count() as u64;
                (0, format!(" cell_steps={}", periods * n as u64 * cells))
            }
        };
        eprintln!(
            "timing: simulate_wall_s={fastest:.9} first_wall_s={wall:.9} summary_wall_s={summary_wall:.9} \
             repeats={} simulated_s={} periods={periods} rhs_evaluations={evaluations}{cell_steps}",
            a.repeat, spec.duration
        );
    }
    // The samples' pages go back to the kernel with the process a moment from now; unmapping
    // them here first cost a tenth of a Fig. 3.13 run's whole process.
    std::mem::forget(samples);
    Ok(())
}

/// Bit for bit: a voltage-commanding controller records its torque command as NaN, which `==`
/// would never call equal.
fn same_samples(a: &[Sample], b: &[Sample]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.bits() == y.bits())
}
