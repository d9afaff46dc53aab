use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

/// Headless drill-string simulator: the thesis's two-inertia model with a DC top drive.
#[derive(Debug, Parser)]
#[command(name = "drill_sim", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Simulate one run from rest and write its time series as CSV.
    Run(RunArgs),
    /// List every declared parameter with type, default, unit, range and description.
    Params(ParamsArgs),
    /// Run a scenario of thesis Table 3.2 by name (or `all`): CSV, PNG and metrics.
    Scenario(super::scenario::ScenarioArgs),
    /// Stick-slip map over setpoint x mu (or brake force) [x WOB]: CSV and PNG heatmap.
    Map(super::map::MapArgs),
    /// The rig's speed sweep (Table 4.4): speeds x {no brake, sudden, ramped brake}, one CSV row each.
    Sweep(super::sweep::SweepArgs),
    /// Design the gain schedule from the linearised string and check it by simulation.
    Tune(TuneArgs),
}

#[derive(Debug, Args)]
pub struct ModelArgs {
    /// ROS 2 params file (`drill_plant: ros__parameters: ...`); built-in defaults are the field set.
    #[arg(long, value_name = "FILE")]
    pub params: Option<PathBuf>,
    /// Override one parameter, as `--ros-args -p` does (repeatable), e.g. `-p bit.radius=0.2`.
    #[arg(short = 'p', long = "param", value_name = "NAME=VALUE")]
    pub param: Vec<String>,
}

/// Which controller runs, shared by every subcommand that simulates.
#[derive(Debug, Args)]
pub struct ControllerArgs {
    /// Controller: open_loop, pid_motor, pid_bit, gain_scheduled, stiff_pi, soft_torque or
    /// ztorque (default: controller.mode).
    #[arg(long, value_name = "NAME")]
    pub controller: Option<String>,
    /// WOB regulation on filtered motor torque (default: wob_regulation.mode; auto = on for
    /// gain_scheduled only).
    #[arg(long, value_enum, value_name = "MODE")]
    pub wob_regulation: Option<WobRegulationArg>,
    /// Feed back the observer's bit speed (from surface signals) instead of the measured one.
    #[arg(long)]
    pub observer: bool,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum WobRegulationArg {
    Auto,
    On,
    Off,
}

impl WobRegulationArg {
    pub fn name(self) -> &'static str {
        match self {
            WobRegulationArg::Auto => "auto",
            WobRegulationArg::On => "on",
            WobRegulationArg::Off => "off",
        }
    }
}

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

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum IntegratorArg {
    Rk4,
    Dopri5,
    Rodas3,
    Rodas4,
}

impl IntegratorArg {
    /// The `sim.integrator` value.
    pub fn name(self) -> &'static str {
        match self {
            IntegratorArg::Rk4 => "rk4",
            IntegratorArg::Dopri5 => "dopri5",
            IntegratorArg::Rodas3 => "rodas3",
            IntegratorArg::Rodas4 => "rodas4",
        }
    }
}

#[derive(Debug, Args)]
pub struct TuneArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    /// Friction coefficients of the design and check conditions.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "0.09,0.2,0.3,0.4",
        value_name = "LIST"
    )]
    pub mu: Vec<f64>,
    /// Setpoints [rad/s] of the design and check conditions.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "3,5,7,9,11,13,15",
        value_name = "LIST"
    )]
    pub setpoints: Vec<f64>,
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

#[derive(Debug, Args)]
pub struct ParamsArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    /// Output format.
    #[arg(long, value_enum, default_value = "table")]
    pub format: ParamsFormat,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ParamsFormat {
    /// Aligned text.
    Table,
    /// A Markdown table (the README's).
    Markdown,
    /// A complete params file with the current values.
    Yaml,
}

fn finite(s: &str) -> Result<f64, String> {
    let v: f64 = s.parse().map_err(|_| format!("'{s}' is not a number"))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("'{s}' is not a finite number"))
    }
}

fn positive(s: &str) -> Result<f64, String> {
    let v = finite(s)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(format!("'{s}' must be greater than zero"))
    }
}

fn non_negative(s: &str) -> Result<f64, String> {
    let v = finite(s)?;
    if v >= 0.0 {
        Ok(v)
    } else {
        Err(format!("'{s}' must not be negative"))
    }
}
