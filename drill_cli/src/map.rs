//! `drill_sim map`: stick-slip maps over setpoint × μ (or × brake force), optionally × WOB.

use crate::args::{ControllerArgs, ModelArgs};
use crate::error::CliError;
use crate::jobs::with_jobs;
use crate::model;
use crate::plot::{self, MapLabels};
use crate::validators::{non_negative, non_negative_grid, positive, positive_grid, Grid};
use crate::well_map;
use clap::{Args, ValueEnum};
use drill_core::model::StringModel;
use drill_core::params::Value;
use drill_core::sim::map::{describe_config, write_map_csv, DEFAULT_MUS, DEFAULT_TRANSIENT};
use drill_core::sim::{compute_map, Cell, MapConfig, MapGrid, Settling, Start, StickSlipRule};
use std::fs::File;
use std::io::BufWriter;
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

pub fn map_cmd(a: MapArgs) -> Result<(), CliError> {
    let mut model = model::load(&a.model)?;
    model::apply_controller_args(&mut model, &a.controller)?;
    if model.string_params().model == StringModel::Distributed {
        return well_map::well_map_cmd(&a, &model);
    }
    if a.depths.is_some() {
        return Err(CliError::Usage(
            "--depths needs string.model 'distributed' (the two-DOF string has no depth)".into(),
        ));
    }
    let p = model.plant_params();
    let cp = model.controller_params();
    let mus = match (&a.mu, &a.brake_force) {
        (Some(g), _) => g.0.clone(),
        (None, Some(_)) => vec![p.bit_rock_friction_coefficient],
        (None, None) => DEFAULT_MUS.to_vec(),
    };
    // Each value must be one the parameters accept; the error names the flag.
    for &mu in &mus {
        model
            .clone()
            .set("--mu", "bit_rock.friction_coefficient", Value::Double(mu))?;
    }
    let wobs = a
        .wob
        .as_ref()
        .map_or(vec![p.bit_rock_weight_on_bit], |g| g.0.clone());
    for &w in &wobs {
        model
            .clone()
            .set("--wob", "bit_rock.weight_on_bit", Value::Double(w))?;
    }
    if let Some(g) = &a.brake_force {
        if let Some(f) = g.0.iter().find(|&&f| f > p.brake_max_force) {
            return Err(CliError::Usage(format!(
                "--brake-force {f} N exceeds brake.max_force {} N",
                p.brake_max_force
            )));
        }
    }
    let grid = MapGrid {
        setpoints: a.setpoints.0.clone(),
        mus,
        wobs,
        brake_forces: a.brake_force.as_ref().map(|g| g.0.clone()),
    };
    let start = match a.start.unwrap_or(StartArg::Loaded) {
        StartArg::Loaded => Start::Loaded,
        StartArg::Rest => Start::Rest,
    };
    let cfg = MapConfig {
        start,
        settling: Settling {
            horizon: a.settle_horizon.unwrap_or(60.0),
            ..Settling::default()
        },
        transient: a.transient,
        window: a.window,
        rule: StickSlipRule::default(),
    };
    if !a.no_png {
        plot::ensure_font()?;
    }
    let started = std::time::Instant::now();
    let (cells, jobs) = with_jobs(a.jobs.map(usize::from), || {
        compute_map(&p, &cp, &grid, &cfg)
    })?;
    let cells = cells?;
    let wall = started.elapsed().as_secs_f64();

    let stem = a.model.stem();
    let controller = cp.mode;
    let suffix = match start {
        Start::Loaded => "",
        Start::Rest => "_rest",
    };
    let base = format!("map_{stem}_{controller}{suffix}");
    std::fs::create_dir_all(&a.out)
        .map_err(|e| CliError::Io(format!("--out {}: {e}", a.out.display())))?;
    let csv = a.out.join(format!("{base}.csv"));
    let mut comments = vec![format!(
        "drill_sim map: params {}, controller {controller}, {} cells",
        a.model.describe(),
        cells.len()
    )];
    comments.extend(describe_config(&cfg));
    let f = File::create(&csv).map_err(|e| CliError::Io(format!("{}: {e}", csv.display())))?;
    write_map_csv(BufWriter::new(f), &comments, &cells, start)
        .map_err(|e| CliError::Io(format!("writing {}: {e}", csv.display())))?;

    let free = cells.iter().filter(|c| !c.stick_slip).count();
    let worst = cells
        .iter()
        .max_by(|x, y| x.metrics.severity.total_cmp(&y.metrics.severity))
        .expect("a grid has at least one cell");
    let second = if grid.brake_forces.is_some() {
        format!("brake {} N", worst.brake_force)
    } else {
        format!("mu {}", worst.mu)
    };
    let unsettled = cells.iter().filter(|c| !c.settle.settled).count();
    let stalls: Vec<&Cell> = cells.iter().filter(|c| c.stall_time > 0.0).collect();
    println!(
        "map {base}: {} cells in {wall:.2} s wall on {jobs} thread(s); free of stick-slip {free}/{} ({:.0} %); \
         worst severity {:.3} at setpoint {} rad/s, {second}, WOB {} N",
        cells.len(),
        cells.len(),
        100.0 * free as f64 / cells.len() as f64,
        worst.metrics.severity,
        worst.setpoint,
        worst.wob,
    );
    if !stalls.is_empty() {
        let longest = stalls
            .iter()
            .max_by(|x, y| x.stall_time.total_cmp(&y.stall_time))
            .expect("not empty");
        println!(
            "stalls: the bit stuck between the load and the window in {}/{} cells (longest {:.1} s at setpoint {} rad/s, {})",
            stalls.len(),
            cells.len(),
            longest.stall_time,
            longest.setpoint,
            if grid.brake_forces.is_some() {
                format!("brake {} N", longest.brake_force)
            } else {
                format!("mu {}", longest.mu)
            }
        );
    }
    if unsettled > 0 {
        println!(
            "note: {unsettled} cell(s) whose unloaded start-up did not settle within {} s (settled=false)",
            cfg.settling.horizon
        );
    }
    println!("csv: {}", csv.display());
    if !a.no_png {
        let png = a.out.join(format!("{base}.png"));
        let y_label = if grid.brake_forces.is_some() {
            "sudden brake force [N]".to_string()
        } else {
            "bit-rock friction coefficient μ [-]".to_string()
        };
        let wob_note = if grid.wobs.len() == 1 && grid.brake_forces.is_none() {
            format!(", WOB {} kN", grid.wobs[0] / 1e3)
        } else {
            String::new()
        };
        let labels = MapLabels {
            title: format!(
                "Stick-slip severity: {controller} on {stem}, start {}{wob_note}, window {} s",
                start.name(),
                cfg.window
            ),
            y_label,
            rule: "the bit sticks (|ω_bit| < 0.1 rad/s) or SSI > 0.5".to_string(),
        };
        plot::draw_map(&png, &grid, &cells, &labels)?;
        println!("png: {}", png.display());
    }
    Ok(())
}
