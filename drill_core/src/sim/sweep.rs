//! The rig's brake sweep of thesis Table 4.4: every motor speed runs from rest with no brake, a
//! sudden brake (the solenoid) and a ramped brake (the linear actuator), and each case is
//! reduced to the metrics of one window.
//!
//! Pure core: no files, no command line. The cases run in parallel on the current rayon pool
//! (the caller picks its size) and come back in case order, so the result, and the CSV written
//! from it, do not depend on how many threads computed them.

use super::request::{ControllerChoice, RunError};
use super::{simulate, window_metrics, Metrics, RunSpec, SimError, StickSlipRule};
use crate::control::{ControlStack, ControllerParams};
use crate::model::{BrakeCommand, DrillString, PlantParams};
use crate::nodes::Model;
use crate::params::Value;
use rayon::prelude::*;
use std::fmt;
use std::io::{self, Write};
use std::path::PathBuf;
use std::str::FromStr;
use thiserror::Error;

/// How the brake is applied in one case.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BrakeMode {
    None,
    Sudden,
    Ramp,
}

impl BrakeMode {
    /// The three modes in the order each speed's rows come.
    pub const ALL: [BrakeMode; 3] = [BrakeMode::None, BrakeMode::Sudden, BrakeMode::Ramp];

    /// Other names accepted for a mode: the experiment programme and the bag metadata of the
    /// rig's older runs spell the linear actuator's mode `ramped`.
    pub const ALIASES: [(&'static str, BrakeMode); 1] = [("ramped", BrakeMode::Ramp)];

    pub fn name(self) -> &'static str {
        match self {
            BrakeMode::None => "none",
            BrakeMode::Sudden => "sudden",
            BrakeMode::Ramp => "ramp",
        }
    }
}

impl fmt::Display for BrakeMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A brake mode name that is none of `none`, `sudden`, `ramp` (or its alias `ramped`).
#[derive(Debug, Clone, PartialEq, Eq, Error)]
#[error("unknown brake mode '{0}'; known: none, sudden, ramp (alias ramped)")]
pub struct UnknownBrakeMode(pub String);

impl FromStr for BrakeMode {
    type Err = UnknownBrakeMode;

    /// A mode's name, or one of its [`BrakeMode::ALIASES`].
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        BrakeMode::ALL
            .iter()
            .map(|&b| (b.name(), b))
            .chain(BrakeMode::ALIASES)
            .find(|&(name, _)| name == s)
            .map(|(_, b)| b)
            .ok_or_else(|| UnknownBrakeMode(s.to_string()))
    }
}

/// Table 4.4's motor speeds [rpm] (its 215/216 rpm row is taken as 216, as in Table 4.6).
pub const TABLE_4_4_RPM: [f64; 6] = [47.0, 100.0, 170.0, 216.0, 260.0, 340.0];
/// The controller of Table 4.4's runs: the rig's were uncontrolled.
pub const SWEEP_CONTROLLER: &str = "open_loop";
/// Brake force of the sudden and the ramped case [N]: section 4.12's 1 N load. The thesis does
/// not state the rig's sweep force, and the multibody model's 70 N (Table 3.5) is far beyond
/// the rig's 116 mN m motor; 1 N through the pads is about its full torque.
pub const BRAKE_FORCE: f64 = 1.0;
/// When the brake is applied [s].
pub const BRAKE_AT: f64 = 10.0;
/// Rise time of the ramped brake [s]: Table 3.5's STEP(time, 0, 0, 7, 10).
pub const RAMP_TIME: f64 = 7.0;
/// Simulated time of each case [s].
pub const DURATION: f64 = 60.0;
/// Start of the metrics window [s].
pub const WINDOW_FROM: f64 = 20.0;
/// Rate at which the bit speed is recorded for the metrics [Hz].
pub const SAMPLE_RATE: f64 = 1000.0;

/// What one sweep runs: the speeds, the brake, the run and the metrics window.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepConfig {
    /// Motor speeds [rpm], in the order of the rows.
    pub rpms: Vec<f64>,
    /// Normal force of the sudden and the ramped brake [N].
    pub brake_force: f64,
    /// When the brake is applied [s].
    pub brake_at: f64,
    /// Rise time of the ramped brake [s].
    pub ramp_time: f64,
    /// Simulated time of each case [s].
    pub duration: f64,
    /// Start of the metrics window [s]; it runs to the end of the run.
    pub window_from: f64,
    /// Rate at which the bit speed is recorded [Hz]; at most 1/sim.dt.
    pub sample_rate: f64,
    pub rule: StickSlipRule,
}

/// Why a sweep cannot run, or a case failed.
#[derive(Debug, Error)]
pub enum SweepError {
    #[error("brake force {force} N exceeds brake.max_force {max} N")]
    BrakeOverLimit { force: f64, max: f64 },
    #[error(
        "the metrics window from {from} s must start before the end of the run ({duration} s)"
    )]
    WindowAfterEnd { from: f64, duration: f64 },
    #[error("sample rate {rate} Hz is above 1/sim.dt = {max} Hz")]
    SampleRateTooHigh { rate: f64, max: f64 },
    #[error("the window from {from} s to {to} s holds fewer than 4 samples at {rate} Hz")]
    WindowTooShort { from: f64, to: f64, rate: f64 },
    #[error(transparent)]
    Sim(#[from] SimError),
}

impl SweepError {
    /// The refusal worded with the `drill_sim sweep` flags that set the values, as a usage
    /// error; a failed simulation stays one.
    pub fn worded(self) -> RunError {
        match self {
            SweepError::BrakeOverLimit { force, max } => RunError::Usage(format!(
                "--brake-force {force} N exceeds brake.max_force {max} N"
            )),
            SweepError::WindowAfterEnd { from, duration } => RunError::Usage(format!(
                "--window-from {from} s must be before the end of the run (--duration {duration} s)"
            )),
            SweepError::SampleRateTooHigh { rate, max } => RunError::Usage(format!(
                "--sample-rate {rate} Hz is above 1/sim.dt = {max} Hz"
            )),
            e @ SweepError::WindowTooShort { .. } => RunError::Usage(e.to_string()),
            SweepError::Sim(e) => RunError::Sim(e),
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

/// Motor speed [rpm] to rad/s.
pub fn rad_per_s(rpm: f64) -> f64 {
    rpm * 2.0 * std::f64::consts::PI / 60.0
}

impl Default for SweepConfig {
    /// Table 4.4's programme: its speeds, the defaults above and the default stick-slip rule.
    fn default() -> Self {
        Self {
            rpms: TABLE_4_4_RPM.to_vec(),
            brake_force: BRAKE_FORCE,
            brake_at: BRAKE_AT,
            ramp_time: RAMP_TIME,
            duration: DURATION,
            window_from: WINDOW_FROM,
            sample_rate: SAMPLE_RATE,
            rule: StickSlipRule::default(),
        }
    }
}

impl SweepConfig {
    /// Refuses a brake beyond the actuator, a window after the run and a recording faster than
    /// the control period, in that order.
    pub fn check(&self, p: &PlantParams) -> Result<(), SweepError> {
        if self.brake_force > p.brake_max_force {
            return Err(SweepError::BrakeOverLimit {
                force: self.brake_force,
                max: p.brake_max_force,
            });
        }
        if self.window_from >= self.duration {
            return Err(SweepError::WindowAfterEnd {
                from: self.window_from,
                duration: self.duration,
            });
        }
        if self.sample_rate * p.sim_dt > 1.0 + 1e-9 {
            return Err(SweepError::SampleRateTooHigh {
                rate: self.sample_rate,
                max: 1.0 / p.sim_dt,
            });
        }
        Ok(())
    }

    /// Control periods per recorded sample.
    pub fn record_every(&self, p: &PlantParams) -> usize {
        ((1.0 / (self.sample_rate * p.sim_dt)).round() as usize).max(1)
    }

    /// The rate the samples are actually recorded at [Hz]: `sample_rate` rounded to a whole
    /// number of control periods.
    pub fn recorded_rate(&self, p: &PlantParams) -> f64 {
        1.0 / (self.record_every(p) as f64 * p.sim_dt)
    }

    /// Every case: each speed in turn with the modes of [`BrakeMode::ALL`].
    pub fn cases(&self) -> Vec<(f64, BrakeMode)> {
        self.rpms
            .iter()
            .flat_map(|&rpm| BrakeMode::ALL.map(|b| (rpm, b)))
            .collect()
    }

    /// The brake commands of one mode.
    pub fn brake_events(&self, brake: BrakeMode) -> Vec<(f64, BrakeCommand)> {
        let force = self.brake_force;
        match brake {
            BrakeMode::None => vec![],
            BrakeMode::Sudden => vec![(self.brake_at, BrakeCommand::Sudden { force })],
            BrakeMode::Ramp => vec![(
                self.brake_at,
                BrakeCommand::Ramp {
                    force,
                    ramp_time: self.ramp_time,
                },
            )],
        }
    }

    /// The run of one case; public so that a test (or another tool) can repeat it exactly.
    pub fn spec(&self, p: &PlantParams, rpm: f64, brake: BrakeMode) -> RunSpec {
        let mut spec = RunSpec::new(p, rad_per_s(rpm), self.duration);
        spec.record_every = self.record_every(p);
        spec.brake_events = self.brake_events(brake);
        spec
    }

    /// The brake columns of a row: force, when, ramp time (zeros where the mode has none).
    pub fn brake_columns(&self, brake: BrakeMode) -> (f64, f64, f64) {
        match brake {
            BrakeMode::None => (0.0, 0.0, 0.0),
            BrakeMode::Sudden => (self.brake_force, self.brake_at, 0.0),
            BrakeMode::Ramp => (self.brake_force, self.brake_at, self.ramp_time),
        }
    }

    /// The brake and the stick-slip rule in words, for the CSV's header comments.
    pub fn describe(&self) -> String {
        format!(
            "brake: none; sudden {} N at {} s; ramp 0 -> {} N from {} s over {} s. No WOB. {}",
            self.brake_force,
            self.brake_at,
            self.brake_force,
            self.brake_at,
            self.ramp_time,
            self.rule.describe()
        )
    }
}

/// Runs every case of `cfg` on the current rayon pool, after [`SweepConfig::check`]. The plant
/// has the parameters `p` and no weight on bit; the controller is `cp`'s. Deterministic: the
/// same inputs give the same cases in the same order with any number of threads.
pub fn run_sweep(
    p: &PlantParams,
    cp: &ControllerParams,
    cfg: &SweepConfig,
) -> Result<Vec<Case>, SweepError> {
    cfg.check(p)?;
    cfg.cases()
        .par_iter()
        .map(|&(rpm, brake)| run_case(p, cp, cfg, rpm, brake))
        .collect()
}

/// One case of the sweep, on the calling thread: what [`run_sweep`] computes for it, so that a
/// caller spreading the cases elsewhere gets the same rows.
pub fn run_case(
    p: &PlantParams,
    cp: &ControllerParams,
    cfg: &SweepConfig,
    rpm: f64,
    brake: BrakeMode,
) -> Result<Case, SweepError> {
    let plant = DrillString::new(p);
    let mut stack = ControlStack::new(cp, &plant);
    let run = simulate(&plant, &mut stack, &cfg.spec(p, rpm, brake))?;
    let metrics = window_metrics(
        &run.samples,
        cfg.window_from,
        f64::INFINITY,
        cfg.rule.stick_threshold,
    )
    .ok_or(SweepError::WindowTooShort {
        from: cfg.window_from,
        to: cfg.duration,
        rate: cfg.sample_rate,
    })?;
    Ok(Case {
        rpm,
        brake,
        stick_slip: cfg.rule.applies(&metrics),
        metrics,
    })
}

/// A sweep as `drill_sim sweep` states it: params files, `-p` overrides, the controller, the
/// period and integrator options and the programme. The command line and the bindings both set
/// their sweeps up here, so that the same options give the same rows from either.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepRequest {
    pub params: Vec<PathBuf>,
    /// `NAME=VALUE` overrides (`-p`), applied after the files.
    pub overrides: Vec<String>,
    pub controller: String,
    /// [s]
    pub dt: Option<f64>,
    /// `sim.integrator` value (rk4, dopri5, rodas3, rodas4).
    pub integrator: Option<String>,
    pub config: SweepConfig,
}

/// The parameters and controller of a checked sweep.
#[derive(Debug, Clone)]
pub struct PreparedSweep {
    pub params: PlantParams,
    pub controller: ControllerParams,
    pub config: SweepConfig,
}

impl SweepRequest {
    /// The model with the request's options set, and the sweep checked against it; refusals
    /// name the flags.
    pub fn prepare(&self) -> Result<PreparedSweep, RunError> {
        let mut model = Model::load_files(&self.params, &self.overrides, "--param")?;
        ControllerChoice {
            controller: Some(self.controller.clone()),
            ..ControllerChoice::default()
        }
        .apply(&mut model)?;
        // In open loop the period is only the recording's: the stiff integrator need not
        // resolve the rig's L/R = 0.26 ms with 0.1 ms periods as RK4 must (params/lab_rig.yaml).
        // A period or integrator set with -p is kept.
        let given = |name: &str| {
            self.overrides
                .iter()
                .any(|s| s.starts_with(&format!("{name}=")))
        };
        let open_loop = self.controller == "open_loop";
        let dt = self
            .dt
            .or((open_loop && !given("sim.dt")).then(|| 1.0 / self.config.sample_rate));
        model.set_opt("--dt", "sim.dt", dt.map(Value::Double))?;
        let integrator = self
            .integrator
            .clone()
            .or((open_loop && !given("sim.integrator")).then(|| "rodas4".to_string()));
        model.set_opt(
            "--integrator",
            "sim.integrator",
            integrator.map(|s| Value::Str(s.into())),
        )?;
        let prepared = PreparedSweep {
            params: model.plant_params(),
            controller: model.controller_params(),
            config: self.config.clone(),
        };
        prepared
            .config
            .check(&prepared.params)
            .map_err(SweepError::worded)?;
        Ok(prepared)
    }
}

impl PreparedSweep {
    /// One case; see [`run_case`].
    pub fn run_case(&self, rpm: f64, brake: BrakeMode) -> Result<Case, SweepError> {
        run_case(&self.params, &self.controller, &self.config, rpm, brake)
    }

    /// The CSV's header comments; `described` names the params files (`built-in defaults`
    /// without one) and `controller` as the request gave it.
    pub fn comments(&self, described: &str, controller: &str) -> [String; 2] {
        let cfg = &self.config;
        [
            format!(
                "drill_sim sweep: params {described}, controller {controller}, {} cases of {} s, recorded at {} Hz",
                cfg.cases().len(),
                cfg.duration,
                cfg.recorded_rate(&self.params)
            ),
            cfg.describe(),
        ]
    }
}

/// The columns of the sweep's CSV.
pub const CSV_HEADER: &str =
    "rpm,setpoint,brake,brake_force,brake_at,ramp_time,window_from,window_to,\
omega_mean,omega_min,omega_max,severity,stick_fraction,dominant_frequency,dominant_amplitude,\
rotary_frequency,max_motor_torque,max_string_torque,stick_slip";

/// One case as a CSV row (no line end), in the columns of [`CSV_HEADER`]; `rotary_frequency`
/// is rpm/60 (eq. 3.22).
pub fn csv_row(c: &Case, cfg: &SweepConfig) -> String {
    let m = &c.metrics;
    let (force, at, ramp) = cfg.brake_columns(c.brake);
    format!(
        "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
        c.rpm,
        rad_per_s(c.rpm),
        c.brake.name(),
        force,
        at,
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
    )
}

/// The CSV: each comment line behind `# `, the header, one row per case.
pub fn write_sweep_csv<W: Write>(
    mut out: W,
    comments: &[String],
    cases: &[Case],
    cfg: &SweepConfig,
) -> io::Result<()> {
    for c in comments {
        writeln!(out, "# {c}")?;
    }
    writeln!(out, "{CSV_HEADER}")?;
    for c in cases {
        writeln!(out, "{}", csv_row(c, cfg))?;
    }
    out.flush()
}
