//! The options of `drill_sim map`, shared by the two-DOF map (`map`) and the distributed
//! string's (`well_map`).

use crate::args::{ControllerArgs, ModelArgs};
use crate::validators::{non_negative, non_negative_grid, positive, positive_grid, Grid};
use clap::{Args, ValueEnum};
use drill_core::sim::map::DEFAULT_TRANSIENT;
use std::path::PathBuf;

const AFTER_HELP: &str = "\
One simulation per cell of setpoint x mu (or x --brake-force, the lab rig's contact), and x
--wob if given. Cells run in parallel (--jobs); the CSV is the same for any --jobs.

Start conditions: `loaded` (default): the unloaded start-up settles (bit speed within 2 % of
the setpoint for 2 s, searched up to --settle-horizon; settled=false if it never does and the
load is timed from the horizon), then the WOB (and the sudden brake) is applied 2 s later, as in
`drill_sim scenario closed_loop_load_2s`. `rest`: loaded (and braked) from t = 0; the window is
placed as for `loaded`, from the unloaded start-up's settling.

Window: from settle_time + 2 s + --transient to the end of the run, --window long; the CSV's
load_at, window_from and window_to columns give it per cell, and its header comments say how.

Columns: setpoint [rad/s], mu, wob [N], brake_force [N], start, settled, settle_time, load_at,
window_from, window_to [s], severity (SSI = (max-min)/(2 mean) of w_bit), stick_fraction
(|w_bit| < 0.1 rad/s), stall_time [s] (stuck between the load and the window: a stall that
clears), dominant_frequency [Hz] and dominant_amplitude [rad/s] (peak of the
single-sided Hann spectrum of w_bit, mean removed), max_motor_torque and max_string_torque
(max |.|, N m), omega_min/max/mean [rad/s], stick_slip.

Stick-slip rule: stick_slip = true if the bit sticks (stick_fraction > 0) or severity > 0.5.

Writes DIR/map_<params-stem>_<controller>.csv and .png (`_rest` before the extension for
--start rest): a heatmap of severity with a colour bar, stick-slip cells framed in red.

A distributed string (string.model distributed) is mapped over setpoint x measured depth off
bottom (--depths) or setpoint x weight on bit on bottom (--wob, at the file's depth, on the
thesis's torque on bit): each cell runs from rest, the window opens after --transient and lasts
--window. Writes DIR/well_map_<params-stem>_<controller>_<depth|wob>.csv and .png; the summary
adds the stick-slip-free envelope (the lowest setpoint from which the grid is free, per row).";

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum StartArg {
    /// Load after the unloaded start-up has settled.
    Loaded,
    /// Loaded from rest.
    Rest,
}

/// Stick-slip map over a grid of setpoint x mu (or brake force) [x WOB]: CSV and PNG heatmap.
#[derive(Debug, Args)]
#[command(after_help = AFTER_HELP, allow_negative_numbers = true)]
pub struct MapArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    #[command(flatten)]
    pub controller: ControllerArgs,
    /// Setpoints [rad/s]: START:STOP:COUNT (evenly spaced, both ends included) or a comma list.
    #[arg(long, default_value = "3:15:13", value_name = "GRID", value_parser = positive_grid)]
    pub setpoints: Grid,
    /// Bit-rock friction coefficients mu [-], a comma list or START:STOP:COUNT
    /// [default: 0.09,0.2,0.3,0.4].
    #[arg(long, value_name = "LIST", value_parser = non_negative_grid, conflicts_with = "brake_force")]
    pub mu: Option<Grid>,
    /// Weights on bit [N], a comma list or START:STOP:COUNT [default: bit_rock.weight_on_bit].
    #[arg(long, value_name = "LIST", value_parser = non_negative_grid)]
    pub wob: Option<Grid>,
    /// Sudden-brake forces [N] as the second axis instead of mu (the lab rig), applied when the
    /// load is (0 = no brake).
    #[arg(long, value_name = "LIST", value_parser = non_negative_grid)]
    pub brake_force: Option<Grid>,
    /// Measured depths of the bit [m], a comma list or START:STOP:COUNT: the second axis of a
    /// distributed string's map off bottom [default: 40 % to 120 % of the params file's depth,
    /// 5 values].
    #[arg(long, value_name = "LIST", value_parser = positive_grid, conflicts_with_all = ["mu", "brake_force", "wob"])]
    pub depths: Option<Grid>,
    /// When the load arrives [default: loaded]; a distributed string's cells all start from
    /// rest.
    #[arg(long, value_enum)]
    pub start: Option<StartArg>,
    /// Time from the load to the start of the metrics window [s].
    #[arg(long, default_value_t = DEFAULT_TRANSIENT, value_name = "SECONDS", value_parser = non_negative)]
    pub transient: f64,
    /// Length of the metrics window [s]; each run ends with it.
    #[arg(long, default_value_t = 40.0, value_name = "SECONDS", value_parser = positive)]
    pub window: f64,
    /// Longest unloaded start-up searched for settling [s] [default: 60].
    #[arg(long, value_name = "SECONDS", value_parser = positive)]
    pub settle_horizon: Option<f64>,
    /// Output directory.
    #[arg(long, default_value = "bags/maps", value_name = "DIR")]
    pub out: PathBuf,
    /// Worker threads [default: the number of cores].
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u16).range(1..))]
    pub jobs: Option<u16>,
    /// Write the CSV only.
    #[arg(long)]
    pub no_png: bool,
}
