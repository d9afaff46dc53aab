//! `drill_sim map`: stick-slip maps over setpoint × μ (or × brake force), optionally × WOB.

use super::args::{ControllerArgs, ModelArgs};
use super::plot::{self, MapLabels};
use super::CliError;
use drill_core::params::Value;
use drill_core::sim::map::{describe_config, write_map_csv, DEFAULT_TRANSIENT};
use drill_core::sim::{compute_map, Cell, MapConfig, MapGrid, Settling, Start, StickSlipRule};
use clap::{Args, ValueEnum};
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
--start rest): a heatmap of severity with a colour bar, stick-slip cells framed in red.";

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
    #[arg(long, default_value = "3:15:13", value_name = "GRID", value_parser = setpoint_grid)]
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
    /// When the load arrives.
    #[arg(long, value_enum, default_value = "loaded")]
    pub start: StartArg,
    /// Time from the load to the start of the metrics window [s].
    #[arg(long, default_value_t = DEFAULT_TRANSIENT, value_name = "SECONDS", value_parser = non_negative)]
    pub transient: f64,
    /// Length of the metrics window [s]; each run ends with it.
    #[arg(long, default_value_t = 40.0, value_name = "SECONDS", value_parser = super::scenario::positive)]
    pub window: f64,
    /// Longest unloaded start-up searched for settling [s].
    #[arg(long, default_value_t = 60.0, value_name = "SECONDS", value_parser = super::scenario::positive)]
    pub settle_horizon: f64,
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

/// A parsed list of grid values, increasing.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid(pub Vec<f64>);

fn parse_grid(s: &str, min_exclusive: Option<f64>) -> Result<Grid, String> {
    let num = |x: &str| -> Result<f64, String> {
        let v: f64 = x
            .trim()
            .parse()
            .map_err(|_| format!("'{}' is not a number", x.trim()))?;
        if !v.is_finite() {
            return Err(format!("'{}' is not a finite number", x.trim()));
        }
        match min_exclusive {
            Some(m) if v <= m => Err(format!("{v} must be greater than {m}")),
            None if v < 0.0 => Err(format!("{v} must not be negative")),
            _ => Ok(v),
        }
    };
    let values = if s.contains(':') {
        let parts: Vec<&str> = s.split(':').collect();
        if parts.len() != 3 {
            return Err("expected START:STOP:COUNT or a comma list".into());
        }
        let (a, b) = (num(parts[0])?, num(parts[1])?);
        let n: usize = parts[2]
            .trim()
            .parse()
            .map_err(|_| format!("count '{}' is not a whole number", parts[2].trim()))?;
        if n == 0 {
            return Err("count must be at least 1".into());
        }
        if n == 1 {
            if a != b {
                return Err(format!("a count of 1 needs START = STOP (got {a} and {b})"));
            }
            vec![a]
        } else {
            if b <= a {
                return Err(format!("STOP {b} must be greater than START {a}"));
            }
            (0..n)
                .map(|i| {
                    if i == n - 1 {
                        b
                    } else {
                        a + (b - a) * i as f64 / (n - 1) as f64
                    }
                })
                .collect()
        }
    } else {
        s.split(',').map(num).collect::<Result<Vec<_>, _>>()?
    };
    if values.windows(2).any(|w| w[1] <= w[0]) {
        return Err("values must increase".into());
    }
    if values.len() > 10_000 {
        return Err("more than 10000 values".into());
    }
    Ok(Grid(values))
}

pub(crate) fn setpoint_grid(s: &str) -> Result<Grid, String> {
    parse_grid(s, Some(0.0))
}

fn non_negative_grid(s: &str) -> Result<Grid, String> {
    parse_grid(s, None)
}

fn non_negative(s: &str) -> Result<f64, String> {
    let v: f64 = s.parse().map_err(|_| format!("'{s}' is not a number"))?;
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(format!("'{s}' must be a finite number, not negative"))
    }
}

pub fn map_cmd(a: MapArgs) -> Result<(), CliError> {
    let mut model = super::model::load(&a.model)?;
    super::model::apply_controller_args(&mut model, &a.controller)?;
    let p = model.plant_params();
    let cp = model.controller_params();
    let mus = match (&a.mu, &a.brake_force) {
        (Some(g), _) => g.0.clone(),
        (None, Some(_)) => vec![p.bit_rock_friction_coefficient],
        (None, None) => vec![0.09, 0.2, 0.3, 0.4],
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
    let start = match a.start {
        StartArg::Loaded => Start::Loaded,
        StartArg::Rest => Start::Rest,
    };
    let cfg = MapConfig {
        start,
        settling: Settling {
            horizon: a.settle_horizon,
            ..Settling::default()
        },
        transient: a.transient,
        window: a.window,
        rule: StickSlipRule::default(),
    };
    if !a.no_png {
        plot::ensure_font()?;
    }
    let jobs = a.jobs.map_or_else(
        || std::thread::available_parallelism().map_or(1, |n| n.get()),
        |j| j as usize,
    );
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| CliError::Io(format!("--jobs {jobs}: {e}")))?;
    let started = std::time::Instant::now();
    let cells = pool.install(|| compute_map(&p, &cp, &grid, &cfg))?;
    let wall = started.elapsed().as_secs_f64();

    let stem = a
        .model
        .params
        .as_ref()
        .and_then(|p| p.file_stem())
        .map_or("defaults".to_string(), |s| s.to_string_lossy().into_owned());
    let controller = cp.mode.clone();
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
        a.model
            .params
            .as_ref()
            .map_or("built-in defaults".to_string(), |p| p.display().to_string()),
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grids_parse_and_refuse_bad_ranges() {
        assert_eq!(setpoint_grid("3:15:13").unwrap().0.len(), 13);
        assert_eq!(setpoint_grid("3:15:13").unwrap().0[12], 15.0);
        assert_eq!(setpoint_grid("2,4.5").unwrap().0, vec![2.0, 4.5]);
        assert_eq!(setpoint_grid("6:6:1").unwrap().0, vec![6.0]);
        assert!(setpoint_grid("5:3:2").unwrap_err().contains("greater"));
        assert!(setpoint_grid("0,1").is_err());
        assert!(non_negative_grid("0.2,-0.1")
            .unwrap_err()
            .contains("negative"));
        assert!(non_negative_grid("0.4,0.2")
            .unwrap_err()
            .contains("increase"));
        assert!(non_negative_grid("0:1").is_err());
    }
}
