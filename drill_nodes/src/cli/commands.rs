use super::args::{Cli, Command, IntegratorArg, ModelArgs, ParamsArgs, ParamsFormat, RunArgs};
use crate::control;
use crate::model::{BrakeCommand, DrillString, PlantParams};
use crate::params::{
    apply_file, fmt_bound, parse_scalar, ParamError, ParamSet, ParamsFileError, Range, Value,
};
use crate::sim::{simulate, write_csv, Integrator, RunSpec, Sample, SimError};
use crate::spectra::{amplitude_spectrum, stick_slip_severity, stick_time_fraction, Window};
use std::fs::File;
use std::io::{self, BufWriter, Write};
use thiserror::Error;

/// The node whose section of a params file the plant reads.
pub const PLANT_NODE: &str = "drill_plant";

#[derive(Debug, Error)]
pub enum CliError {
    /// A bad flag value: exit status 2, like clap's own usage errors.
    #[error("{0}")]
    Usage(String),
    #[error(transparent)]
    ParamsFile(#[from] ParamsFileError),
    #[error(transparent)]
    Sim(#[from] SimError),
    #[error("{0}")]
    Io(String),
}

impl CliError {
    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::Usage(_) | CliError::ParamsFile(_) => 2,
            CliError::Sim(_) | CliError::Io(_) => 1,
        }
    }
}

pub fn run(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        Command::Run(a) => run_cmd(a),
        Command::Params(a) => params_cmd(a),
    }
}

/// The plant's parameters from defaults, then the params file, then `-p` overrides.
fn load_params(m: &ModelArgs) -> Result<ParamSet, CliError> {
    let mut set = ParamSet::new(PlantParams::SPECS);
    if let Some(path) = &m.params {
        apply_file(&mut set, path, PLANT_NODE, "")?;
    }
    for kv in &m.param {
        let (name, value) = kv
            .split_once('=')
            .ok_or_else(|| CliError::Usage(format!("--param '{kv}': expected NAME=VALUE")))?;
        set.set(name.trim(), parse_scalar(value.trim()))
            .map_err(|e| CliError::Usage(format!("--param {kv}: {e}")))?;
    }
    Ok(set)
}

fn set_flag(set: &mut ParamSet, flag: &str, name: &str, v: Option<Value>) -> Result<(), CliError> {
    if let Some(v) = v {
        set.set(name, v).map_err(|e| {
            CliError::Usage(match e {
                ParamError::Invalid(m) | ParamError::Unknown(m) => format!("{flag}: {m}"),
            })
        })?;
    }
    Ok(())
}

fn parse_brake(spec: &str) -> Result<(f64, BrakeCommand), CliError> {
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

fn run_cmd(a: RunArgs) -> Result<(), CliError> {
    let mut set = load_params(&a.model)?;
    set_flag(
        &mut set,
        "--mu",
        "bit_rock.friction_coefficient",
        a.mu.map(Value::Double),
    )?;
    set_flag(
        &mut set,
        "--wob",
        "bit_rock.weight_on_bit",
        a.wob.map(Value::Double),
    )?;
    set_flag(&mut set, "--dt", "sim.dt", a.dt.map(Value::Double))?;
    let integ = a.integrator.map(|i| {
        Value::Str(match i {
            IntegratorArg::Rk4 => "rk4".into(),
            IntegratorArg::Dopri5 => "dopri5".into(),
        })
    });
    set_flag(&mut set, "--integrator", "sim.integrator", integ)?;
    let p = PlantParams::from_set(&set);
    let plant = DrillString::new(&p);
    let mut ctrl = control::by_name(&a.controller, &plant)
        .map_err(|e| CliError::Usage(format!("--controller: {e}")))?;
    if a.duration < p.sim_dt {
        return Err(CliError::Usage(format!(
            "--duration {} s is shorter than one period ({} s)",
            a.duration, p.sim_dt
        )));
    }
    let brake_events = a
        .brake
        .iter()
        .map(|s| parse_brake(s))
        .collect::<Result<Vec<_>, _>>()?;
    let spec = RunSpec {
        setpoint: a.setpoint,
        duration: a.duration,
        dt: p.sim_dt,
        load_at: a.load_at,
        weight_on_bit: p.bit_rock_weight_on_bit,
        friction_coefficient: p.bit_rock_friction_coefficient,
        brake_events,
        brake_max_force: p.brake_max_force,
        integrator: match p.sim_integrator.as_str() {
            "dopri5" => Integrator::Dopri5 {
                rel_tol: p.sim_rel_tol,
                abs_tol: p.sim_abs_tol,
            },
            _ => Integrator::Rk4,
        },
        record_every: a.record_every as usize,
    };
    let started = std::time::Instant::now();
    let run = simulate(&plant, ctrl.as_mut(), &spec)?;
    let samples = run.samples;
    let wall = started.elapsed().as_secs_f64();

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
    let summary = summarize(&plant, &spec, &samples, from);
    eprintln!(
        "drill_sim: {} controller, setpoint {} rad/s, mu {}, load {}, {} s simulated in {:.3} s wall ({:.0}x real time)",
        ctrl.name(),
        spec.setpoint,
        spec.friction_coefficient,
        a.load_at.map_or("none".to_string(), |t| format!("at {t} s ({} N)", spec.weight_on_bit)),
        spec.duration,
        wall,
        spec.duration / wall.max(1e-9)
    );
    eprintln!(
        "linear natural frequency sqrt(k(J1+J2)/(J1 J2))/2pi = {:.4} Hz",
        plant.natural_frequency_hz()
    );
    if let Some(st) = run.integrator_stats {
        eprintln!(
            "dopri5 (rtol {}, atol {}): {} steps accepted, {} rejected, {} evaluations",
            p.sim_rel_tol, p.sim_abs_tol, st.accepted, st.rejected, st.evaluations
        );
    }
    eprintln!("{summary}");
    Ok(())
}

/// The metrics of peers.md over the samples at and after `from`.
fn summarize(plant: &DrillString, spec: &RunSpec, samples: &[Sample], from: f64) -> String {
    let window: Vec<&Sample> = samples.iter().filter(|s| s.t >= from).collect();
    if window.len() < 4 {
        return format!(
            "metrics: window from {from} s is empty (run longer or pass --metrics-from)"
        );
    }
    let omega: Vec<f64> = window.iter().map(|s| s.omega_bit).collect();
    let dt = window[1].t - window[0].t;
    let (lo, hi) = omega
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &w| {
            (l.min(w), h.max(w))
        });
    let mean = omega.iter().sum::<f64>() / omega.len() as f64;
    let (f_peak, a_peak) = amplitude_spectrum(&omega, 1.0 / dt, Window::Hann).peak();
    let peak_torque = window
        .iter()
        .map(|s| s.string_torque.abs())
        .fold(0.0, f64::max);
    let loaded = spec.load_at.is_some_and(|t| t <= from);
    let steady = plant.steady_string_torque(
        spec.setpoint,
        if loaded { spec.weight_on_bit } else { 0.0 },
        spec.friction_coefficient,
    );
    // The steady drilling torque is defined for bit-rock load alone; a brake changes it.
    let torque_line = if steady > 1e-9 && spec.brake_events.is_empty() {
        format!(
            "peak |string torque| {peak_torque:.4} N m = {:.2}x the steady drilling torque {steady:.4} N m",
            peak_torque / steady
        )
    } else {
        format!("peak |string torque| {peak_torque:.4} N m")
    };
    format!(
        "window {from}..{} s: bit speed min {lo:.3} max {hi:.3} mean {mean:.3} rad/s (max {:.2}x setpoint)\n\
         stick-slip severity (max-min)/(2 mean) = {:.3}; stick time (|w_bit| < 0.1 rad/s) = {:.1} %\n\
         dominant frequency of w_bit (Hann, mean removed) = {f_peak:.3} Hz, amplitude {a_peak:.3} rad/s\n\
         {torque_line}",
        spec.duration,
        hi / spec.setpoint,
        stick_slip_severity(&omega),
        100.0 * stick_time_fraction(&omega, 0.1),
    )
}

fn params_cmd(a: ParamsArgs) -> Result<(), CliError> {
    let set = load_params(&a.model)?;
    let mut out = String::new();
    let range = |r: Range| match r {
        Range::Any => "any".to_string(),
        Range::Float { min, max } => format!("[{}, {}]", fmt_bound(min), fmt_bound(max)),
        Range::Integer { min, max } => format!("[{min}, {max}]"),
        Range::OneOf(v) => v.join(" | "),
    };
    match a.format {
        ParamsFormat::Table => {
            for s in set.specs() {
                out += &format!(
                    "{:<30} {:<7} {:<14} {:<10} {}\n    {}\n",
                    s.name,
                    s.kind().to_string(),
                    set.get(s.name).map(|v| v.to_string()).unwrap_or_default(),
                    s.unit,
                    range(s.range),
                    s.description
                );
            }
        }
        ParamsFormat::Markdown => {
            out += "| parameter | type | default | unit | range | description |\n|---|---|---|---|---|---|\n";
            for s in set.specs() {
                out += &format!(
                    "| `{}` | {} | {} | {} | {} | {} |\n",
                    s.name,
                    s.kind(),
                    s.default,
                    s.unit,
                    range(s.range),
                    s.description
                );
            }
        }
        ParamsFormat::Yaml => {
            out += &format!("{PLANT_NODE}:\n  ros__parameters:\n");
            for s in set.specs() {
                let v = set.get(s.name).cloned().unwrap_or(s.default.clone());
                let text = match v {
                    Value::Double(x) if x.fract() == 0.0 && x.abs() < 1e15 => format!("{x:.1}"),
                    Value::Str(s) => s.to_string(),
                    other => other.to_string(),
                };
                out += &format!(
                    "    {}: {}  # [{}] {}\n",
                    s.name, text, s.unit, s.description
                );
            }
        }
    }
    io::stdout()
        .lock()
        .write_all(out.as_bytes())
        .map_err(|e| CliError::Io(e.to_string()))
}
