//! The arguments that several subcommands share: the model (`--params`, `-p`), the controller
//! flags and the integrator. Each subcommand's own arguments live in its module.

use clap::{Args, ValueEnum};
use std::path::PathBuf;

#[derive(Debug, Args)]
pub struct ModelArgs {
    /// ROS 2 params file (`drill_plant: ros__parameters: ...`); built-in defaults are the field
    /// set. Repeatable, as `--params-file` is: later files override earlier ones.
    #[arg(long, value_name = "FILE")]
    pub params: Vec<PathBuf>,
    /// Override one parameter, as `--ros-args -p` does (repeatable), e.g. `-p bit.radius=0.2`.
    #[arg(short = 'p', long = "param", value_name = "NAME=VALUE")]
    pub param: Vec<String>,
}

impl ModelArgs {
    /// The params files' stems, joined by '+', for output names; `defaults` without one.
    pub fn stem(&self) -> String {
        self.joined("defaults", "+", |p| p.file_stem())
    }

    /// The params files as given, for header comments.
    pub fn describe(&self) -> String {
        self.joined("built-in defaults", " + ", |p| Some(p.as_os_str()))
    }

    /// The params files' names (no directories), for tables.
    pub fn file_names(&self) -> String {
        self.joined("built-in defaults", " + ", |p| p.file_name())
    }

    fn joined(
        &self,
        none: &str,
        sep: &str,
        part: impl Fn(&std::path::Path) -> Option<&std::ffi::OsStr>,
    ) -> String {
        if self.params.is_empty() {
            return none.to_string();
        }
        let parts: Vec<String> = self
            .params
            .iter()
            .map(|p| part(p).map_or(String::new(), |s| s.to_string_lossy().into_owned()))
            .collect();
        parts.join(sep)
    }
}

/// Which controller runs, shared by every subcommand that simulates.
#[derive(Debug, Args)]
pub struct ControllerArgs {
    /// Controller: open_loop, pid_motor, pid_bit, pid_pwm (the thesis's rig PID, in PWM
    /// counts), gain_scheduled, stiff_pi, soft_torque or ztorque (default: controller.mode).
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

impl ControllerArgs {
    /// The core's form of these flags.
    pub fn choice(&self) -> drill_core::sim::request::ControllerChoice {
        drill_core::sim::request::ControllerChoice {
            controller: self.controller.clone(),
            wob_regulation: self.wob_regulation.map(|m| m.name().to_string()),
            observer: self.observer,
        }
    }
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
