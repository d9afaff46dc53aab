//! `drill_sim run`: one simulated experiment to CSV, with a summary of its metrics.

use crate::args::{ControllerArgs, IntegratorArg, ModelArgs};
use crate::error::CliError;
use crate::model;
use crate::validators::{finite, non_negative, positive};
use clap::Args;
use drill_core::control::ControlStack;
use drill_core::model::{BitPlacement, StringModel};
use drill_core::model::{BrakeCommand, DrillString, PlantParams};
use drill_core::params::Value;
use drill_core::sim::map::STICK_THRESHOLD;
use drill_core::sim::{
    brake_response, measured_oscillation, simulate, simulate_distributed, window_metrics,
    write_csv, DistributedPlant, Run, RunSpec, Sample, SimError,
};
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

pub fn parse_brake(spec: &str) -> Result<(f64, BrakeCommand), CliError> {
    let bad = |why: &str| CliError::Usage(format!("--brake '{spec}': {why}"));
    let parts: Vec<&str> = spec.split(':').collect();
    let num = |s: &str, what: &str| {
        s.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| bad(&format!("{what} '{s}' is not a number")))
    };
    let t = num(parts.first().copied().unwrap_or(""), "time")?;
    let cmd = match parts.get(1).copied() {
        Some("sudden") if parts.len() == 3 => BrakeCommand::Sudden {
            force: num(parts[2], "force")?,
        },
        Some("ramp") if parts.len() == 4 => BrakeCommand::Ramp {
            force: num(parts[2], "force")?,
            ramp_time: num(parts[3], "ramp time")?,
        },
        Some("release") if parts.len() == 2 => BrakeCommand::Release,
        _ => {
            return Err(bad(
                "expected TIME:sudden:FORCE, TIME:ramp:FORCE:RAMP_TIME or TIME:release",
            ))
        }
    };
    Ok((t, cmd))
}

pub fn run_cmd(a: RunArgs) -> Result<(), CliError> {
    let mut model = model::load(&a.model)?;
    model::apply_controller_args(&mut model, &a.controller)?;
    model.set_opt(
        "--mu",
        "bit_rock.friction_coefficient",
        a.mu.map(Value::Double),
    )?;
    model.set_opt("--wob", "bit_rock.weight_on_bit", a.wob.map(Value::Double))?;
    model.set_opt("--dt", "sim.dt", a.dt.map(Value::Double))?;
    let integ = a.integrator.map(|i| Value::Str(i.name().into()));
    model.set_opt("--integrator", "sim.integrator", integ)?;
    let p: PlantParams = model.plant_params();
    let (plant, mut ctrl) = match model.string_params().model {
        StringModel::TwoDof => {
            let (plant, ctrl) = model.build();
            (Plant::TwoDof(plant), ctrl)
        }
        StringModel::Distributed => {
            // Flags for what the off-bottom distributed string does not have: refused, since
            // ignoring them would let a user think they took effect.
            let off_bottom = model.string_params().bit == BitPlacement::OffBottom;
            for (flag, given, why) in [
                (
                    "--mu",
                    a.mu.is_some() && off_bottom,
                    "it sets the bit-rock friction and the bit is off bottom (distributed.bit); \
                     the wall's is -p distributed.wall_friction=MU",
                ),
                (
                    "--wob",
                    a.wob.is_some() && off_bottom,
                    "the bit is off bottom (distributed.bit)",
                ),
                (
                    "--integrator",
                    a.integrator.is_some(),
                    "the scheme is its own integrator",
                ),
            ] {
                if given {
                    return Err(CliError::Usage(format!(
                        "{flag} does not apply to string.model 'distributed': {why}"
                    )));
                }
            }
            let (plant, ctrl) = model.build_distributed()?;
            (Plant::Distributed(plant), ctrl)
        }
    };
    if a.duration < p.sim_dt {
        return Err(CliError::Usage(format!(
            "--duration {} s is shorter than one period ({} s)",
            a.duration, p.sim_dt
        )));
    }
    let mut spec = RunSpec::new(&p, a.setpoint, a.duration);
    spec.load_at = a.load_at;
    spec.brake_events = a
        .brake
        .iter()
        .map(|s| parse_brake(s))
        .collect::<Result<Vec<_>, _>>()?;
    spec.record_every = a.record_every as usize;
    let started = std::time::Instant::now();
    let run = plant.simulate(&mut ctrl, &spec)?;
    let wall = started.elapsed().as_secs_f64();
    let mut fastest = wall;
    for k in 2..=a.repeat {
        let started = std::time::Instant::now();
        let again = plant.simulate(&mut ctrl, &spec)?;
        fastest = fastest.min(started.elapsed().as_secs_f64());
        if !same_samples(&again.samples, &run.samples) {
            return Err(CliError::Io(format!(
                "--repeat: run {k} of {} gave other samples than the first; the simulation \
                 should be deterministic (a bug: please report it with this command line)",
                a.repeat
            )));
        }
    }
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
        .unwrap_or_else(|| a.load_at.map_or(20.0, |t| t + 10.0));
    let steady = match &plant {
        Plant::TwoDof(plant) => {
            let loaded = spec.load_at.is_some_and(|t| t <= from);
            Some(plant.steady_string_torque(
                spec.setpoint,
                if loaded { spec.weight_on_bit } else { 0.0 },
                spec.friction_coefficient,
            ))
        }
        Plant::Distributed(_) => None,
    };
    let summary = summarize(steady, &spec, &samples, from);
    let real_time = spec.duration / wall.max(1e-9);
    match &plant {
        Plant::TwoDof(plant) => {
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
        Plant::Distributed(d) => {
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
            eprintln!(
                "distributed string: {} m, {} cells (per section {:?}), sub-step {:.6} s = {n} per {} s period \
                 (CFL limit {:.6} s at Courant {})",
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
            Plant::TwoDof(_) => (
                run.integrator_stats
                    .map_or(4 * periods, |st| st.evaluations),
                String::new(),
            ),
            Plant::Distributed(d) => {
                let (n, _) = d.substeps(spec.dt)?;
                let cells = d.string.cell_count() as u64;
                (0, format!(" cell_steps={}", periods * n as u64 * cells))
            }
        };
        eprintln!(
            "timing: simulate_wall_s={fastest:.9} first_wall_s={wall:.9} repeats={} simulated_s={} \
             periods={periods} rhs_evaluations={evaluations}{cell_steps}",
            a.repeat, spec.duration
        );
    }
    Ok(())
}

/// The plant a run drives: the two-DOF string or the distributed one. One value per run, so
/// the variants' difference in size costs nothing worth a box.
#[allow(clippy::large_enum_variant)]
enum Plant {
    TwoDof(DrillString),
    Distributed(DistributedPlant),
}

impl Plant {
    fn simulate(&self, ctrl: &mut ControlStack, spec: &RunSpec) -> Result<Run, CliError> {
        match self {
            Plant::TwoDof(plant) => Ok(simulate(plant, ctrl, spec)?),
            // What the distributed string cannot take from the flags is a usage error.
            Plant::Distributed(plant) => {
                simulate_distributed(plant, ctrl, spec).map_err(|e| match e {
                    SimError::Unsupported(m) => CliError::Usage(m),
                    e => e.into(),
                })
            }
        }
    }
}

/// Bit for bit: a voltage-commanding controller records its torque command as NaN, which `==`
/// would never call equal.
fn same_samples(a: &[Sample], b: &[Sample]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.bits() == y.bits())
}

/// The metrics of peers.md over the samples at and after `from`: the window metrics of the
/// maps and scenarios, with their stick threshold.
/// `steady` is the two-DOF string's steady drilling torque; the distributed string has none
/// in closed form here.
fn summarize(steady: Option<f64>, spec: &RunSpec, samples: &[Sample], from: f64) -> String {
    let Some(m) = window_metrics(samples, from, f64::INFINITY, STICK_THRESHOLD) else {
        return format!(
            "metrics: window from {from} s is empty (run longer or pass --metrics-from)"
        );
    };
    let peak_torque = m.max_string_torque;
    // The steady drilling torque is defined for bit-rock load alone; a brake changes it.
    let torque_line = if let Some(steady) =
        steady.filter(|&s| s > 1e-9 && spec.brake_events.is_empty())
    {
        format!(
            "peak |string torque| {peak_torque:.4} N m = {:.2}x the steady drilling torque {steady:.4} N m",
            peak_torque / steady
        )
    } else {
        format!("peak |string torque| {peak_torque:.4} N m")
    };
    // Present whenever the window is: it has at least the four samples window_metrics needs.
    let chain = measured_oscillation(samples, from).map_or(String::new(), |o| {
        format!(
            "\nmeasured bit speed (through sensors.*; the true one without a chain): amplitude {:.3} rad/s \
             (half the 5-95 % span), peak {:.3} Hz (Hann, mean removed), mean {:.3} rad/s",
            o.amplitude, o.frequency, o.mean
        )
    });
    // The first brake that applies force: how the bit took it (the true speed; 5 % band).
    let first_brake = spec
        .brake_events
        .iter()
        .filter(|(_, c)| !matches!(c, BrakeCommand::Release))
        .map(|(t, _)| *t)
        .min_by(f64::total_cmp);
    let brake = first_brake
        .and_then(|tb| brake_response(samples, tb, spec.setpoint, 0.05).map(|r| (tb, r)))
        .map_or(String::new(), |(tb, r)| {
            format!(
                "\nafter the brake at {tb} s: the bit fell {:.1} % below the setpoint at most and {}",
                100.0 * r.dip,
                r.recovery.map_or("was not back within 5 % of it by the end".to_string(), |d| {
                    format!("was back within 5 % of it for good {d:.2} s after the brake")
                })
            )
        });
    format!(
        "window {from}..{} s: bit speed min {:.3} max {:.3} mean {:.3} rad/s (max {:.2}x setpoint)\n\
         stick-slip severity (max-min)/(2 mean) = {:.3}; stick time (|w_bit| < {STICK_THRESHOLD} rad/s) = {:.1} %\n\
         dominant frequency of w_bit (Hann, mean removed) = {:.3} Hz, amplitude {:.3} rad/s\n\
         {torque_line}{chain}{brake}",
        spec.duration,
        m.omega_min,
        m.omega_max,
        m.omega_mean,
        m.omega_max / spec.setpoint,
        m.severity,
        100.0 * m.stick_fraction,
        m.dominant_frequency,
        m.dominant_amplitude,
    )
}
