//! `drill_sim run`: one simulated experiment to CSV, with a summary of its metrics.

use super::args::RunArgs;
use super::CliError;
use drill_core::model::{BrakeCommand, DrillString, PlantParams};
use drill_core::params::Value;
use drill_core::sim::{simulate, write_csv, RunSpec, Sample};
use drill_core::spectra::{amplitude_spectrum, stick_slip_severity, stick_time_fraction, Window};
use std::fs::File;
use std::io::{self, BufWriter};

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
    let mut model = super::model::load(&a.model)?;
    super::model::apply_controller_args(&mut model, &a.controller)?;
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
    let (plant, mut ctrl) = model.build();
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
    let run = simulate(&plant, &mut ctrl, &spec)?;
    let wall = started.elapsed().as_secs_f64();
    let mut fastest = wall;
    for k in 2..=a.repeat {
        let started = std::time::Instant::now();
        let again = simulate(&plant, &mut ctrl, &spec)?;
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
    let summary = summarize(&plant, &spec, &samples, from);
    eprintln!(
        "drill_sim: {} controller, setpoint {} rad/s, mu {}, load {}, {} s simulated in {:.3} s wall ({:.0}x real time)",
        ctrl.controller_name(),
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
        let evaluations = run
            .integrator_stats
            .map_or(4 * periods, |st| st.evaluations);
        eprintln!(
            "timing: simulate_wall_s={fastest:.9} first_wall_s={wall:.9} repeats={} simulated_s={} \
             periods={periods} rhs_evaluations={evaluations}",
            a.repeat, spec.duration
        );
    }
    Ok(())
}

/// Bit for bit: a voltage-commanding controller records its torque command as NaN, which `==`
/// would never call equal.
fn same_samples(a: &[Sample], b: &[Sample]) -> bool {
    a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.bits() == y.bits())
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
