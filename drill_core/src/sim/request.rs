//! One run as `drill_sim run` states it: params files, `-p NAME=VALUE` overrides and the run's
//! options, turned into a plant, a control loop and a [`RunSpec`]; and the summary it prints.
//! The command line and the Python bindings both build their runs here, so that the same
//! settings give the same run, bit for bit, from either.

use super::distributed_run::{simulate_distributed, DistributedPlant};
use super::map::STICK_THRESHOLD;
use super::metrics::{brake_response, measured_oscillation, window_metrics};
use super::record::Sample;
use super::run::{simulate, Run, RunSpec, SimError};
use crate::control::ControlStack;
use crate::model::{BitPlacement, BrakeCommand, DrillString, PlantParams, StringModel};
use crate::nodes::{Model, ModelError};
use crate::params::{ParamsFileError, Value};
use std::path::PathBuf;
use thiserror::Error;

/// Why a run could not be built or finished. `Usage` is a bad option or value (the command
/// line's exit status 2); its message names the flag as `drill_sim run` spells it.
#[derive(Debug, Error)]
pub enum RunError {
    #[error("{0}")]
    Usage(String),
    #[error(transparent)]
    ParamsFile(#[from] ParamsFileError),
    #[error(transparent)]
    Sim(#[from] SimError),
}

impl From<ModelError> for RunError {
    fn from(e: ModelError) -> Self {
        match e {
            ModelError::Param(m) => RunError::Usage(m),
            ModelError::ParamsFile(f) => RunError::ParamsFile(f),
        }
    }
}

/// The options of `drill_sim run`, each `None` meaning "as the parameters say".
#[derive(Debug, Clone, PartialEq)]
pub struct RunRequest {
    /// Params files, applied in order.
    pub params: Vec<PathBuf>,
    /// `NAME=VALUE` overrides (`-p`), applied after the files.
    pub overrides: Vec<String>,
    /// The controller options every simulating subcommand shares.
    pub controller: ControllerChoice,
    /// [rad/s]
    pub setpoint: f64,
    pub mu: Option<f64>,
    /// [N]
    pub wob: Option<f64>,
    /// [s]; no load when `None`.
    pub load_at: Option<f64>,
    /// [s]
    pub duration: f64,
    /// [s]
    pub dt: Option<f64>,
    /// `sim.integrator` value (rk4, dopri5, rodas3, rodas4).
    pub integrator: Option<String>,
    pub brake: Vec<(f64, BrakeCommand)>,
    pub record_every: usize,
}

/// `--controller`, `--wob-regulation` and `--observer`.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ControllerChoice {
    pub controller: Option<String>,
    /// `wob_regulation.mode` value: auto, on or off.
    pub wob_regulation: Option<String>,
    pub observer: bool,
}

impl ControllerChoice {
    /// Sets the choice on `model` and checks that the controller fits the drive.
    pub fn apply(&self, model: &mut Model) -> Result<(), ModelError> {
        model.set_opt(
            "--controller",
            "controller.mode",
            self.controller.clone().map(|s| Value::Str(s.into())),
        )?;
        model.set_opt(
            "--wob-regulation",
            "wob_regulation.mode",
            self.wob_regulation.clone().map(|m| Value::Str(m.into())),
        )?;
        if self.observer {
            model.set(
                "--observer",
                "controller.bit_speed_source",
                Value::Str("observer".into()),
            )?;
        }
        let drive = model.plant_params().drive_kind;
        model
            .controller_params()
            .mode
            .fits(drive)
            .map_err(ModelError::Param)
    }
}

impl RunRequest {
    /// `drill_sim run`'s defaults: 60 s at 6 rad/s, no load, no brake.
    pub fn new(params: Vec<PathBuf>) -> Self {
        Self {
            params,
            overrides: Vec::new(),
            controller: ControllerChoice::default(),
            setpoint: 6.0,
            mu: None,
            wob: None,
            load_at: None,
            duration: 60.0,
            dt: None,
            integrator: None,
            brake: Vec::new(),
            record_every: 1,
        }
    }

    /// The parameters with every option of the request set on them.
    pub fn model(&self) -> Result<Model, RunError> {
        let mut model = Model::load_files(&self.params, &self.overrides, "--param")?;
        self.controller.apply(&mut model)?;
        model.set_opt(
            "--mu",
            "bit_rock.friction_coefficient",
            self.mu.map(Value::Double),
        )?;
        model.set_opt(
            "--wob",
            "bit_rock.weight_on_bit",
            self.wob.map(Value::Double),
        )?;
        model.set_opt("--dt", "sim.dt", self.dt.map(Value::Double))?;
        let integ = self.integrator.clone().map(|i| Value::Str(i.into()));
        model.set_opt("--integrator", "sim.integrator", integ)?;
        Ok(model)
    }

    /// The plant, its control loop and the spec, ready to simulate.
    pub fn prepare(&self) -> Result<PreparedRun, RunError> {
        let model = self.model()?;
        let p: PlantParams = model.plant_params();
        let (plant, ctrl) = match model.string_params().model {
            StringModel::TwoDof => {
                let (plant, ctrl) = model.build();
                (RunPlant::TwoDof(plant), ctrl)
            }
            StringModel::Distributed => {
                // Options for what the off-bottom distributed string does not have: refused,
                // since ignoring them would let a user think they took effect.
                let off_bottom = model.string_params().bit == BitPlacement::OffBottom;
                for (flag, given, why) in [
                    (
                        "--mu",
                        self.mu.is_some() && off_bottom,
                        "it sets the bit-rock friction and the bit is off bottom (distributed.bit); \
                         the wall's is -p distributed.wall_friction=MU",
                    ),
                    (
                        "--wob",
                        self.wob.is_some() && off_bottom,
                        "the bit is off bottom (distributed.bit)",
                    ),
                    (
                        "--integrator",
                        self.integrator.is_some(),
                        "the scheme is its own integrator",
                    ),
                ] {
                    if given {
                        return Err(RunError::Usage(format!(
                            "{flag} does not apply to string.model 'distributed': {why}"
                        )));
                    }
                }
                let (plant, ctrl) = model.build_distributed()?;
                (RunPlant::Distributed(plant), ctrl)
            }
        };
        if self.duration < p.sim_dt {
            return Err(RunError::Usage(format!(
                "--duration {} s is shorter than one period ({} s)",
                self.duration, p.sim_dt
            )));
        }
        let mut spec = RunSpec::new(&p, self.setpoint, self.duration);
        spec.load_at = self.load_at;
        spec.brake_events = self.brake.clone();
        spec.record_every = self.record_every.max(1);
        Ok(PreparedRun {
            params: p,
            plant,
            ctrl,
            spec,
        })
    }
}

/// The plant a run drives: the two-DOF string or the distributed one. One value per run, so
/// the variants' difference in size costs nothing worth a box.
#[allow(clippy::large_enum_variant)]
pub enum RunPlant {
    TwoDof(DrillString),
    Distributed(DistributedPlant),
}

/// A run built from a [`RunRequest`].
pub struct PreparedRun {
    pub params: PlantParams,
    pub plant: RunPlant,
    pub ctrl: ControlStack,
    pub spec: RunSpec,
}

impl PreparedRun {
    /// Simulates from rest; every call gives the same samples.
    pub fn simulate(&mut self) -> Result<Run, RunError> {
        match &self.plant {
            RunPlant::TwoDof(plant) => Ok(simulate(plant, &mut self.ctrl, &self.spec)?),
            // What the distributed string cannot take from the options is a usage error.
            RunPlant::Distributed(plant) => simulate_distributed(plant, &mut self.ctrl, &self.spec)
                .map_err(|e| match e {
                    SimError::Unsupported(m) => RunError::Usage(m),
                    e => e.into(),
                }),
        }
    }

    /// Where the summary's window starts by default: 10 s after the load, or at 20 s.
    pub fn default_metrics_from(&self) -> f64 {
        self.spec.load_at.map_or(20.0, |t| t + 10.0)
    }

    /// The two-DOF string's steady drilling torque for a window from `from` (loaded if the
    /// load came by then); the distributed string has none in closed form.
    pub fn steady_string_torque(&self, from: f64) -> Option<f64> {
        match &self.plant {
            RunPlant::TwoDof(plant) => {
                let spec = &self.spec;
                let loaded = spec.load_at.is_some_and(|t| t <= from);
                Some(plant.steady_string_torque(
                    spec.setpoint,
                    if loaded { spec.weight_on_bit } else { 0.0 },
                    spec.friction_coefficient,
                ))
            }
            RunPlant::Distributed(_) => None,
        }
    }

    /// The metrics lines `drill_sim run` prints, over the samples at and after `from`.
    pub fn summary(&self, samples: &[Sample], from: f64) -> String {
        summarize(self.steady_string_torque(from), &self.spec, samples, from)
    }
}

/// The metrics of peers.md over the samples at and after `from`: the window metrics of the
/// maps and scenarios, with their stick threshold. `steady` is
/// [`PreparedRun::steady_string_torque`], for a caller that keeps the spec and not the plant.
pub fn summarize(steady: Option<f64>, spec: &RunSpec, samples: &[Sample], from: f64) -> String {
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

/// Parses a brake command `TIME:MODE:FORCE[:RAMP_TIME]` (`--brake`); errors name the spec.
pub fn parse_brake(spec: &str) -> Result<(f64, BrakeCommand), RunError> {
    let bad = |why: &str| RunError::Usage(format!("--brake '{spec}': {why}"));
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
