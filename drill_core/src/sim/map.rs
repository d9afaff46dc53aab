//! Stick-slip maps: one simulation per cell of a setpoint × μ (× WOB, or × brake force) grid,
//! each reduced to the metrics of `shared/docs/peers.md` over a stated window.
//!
//! Pure core: no files, no command line. The cells run in parallel on the current rayon pool
//! (the caller picks its size); the result is in grid order whatever the pool, so the output
//! does not depend on how many threads computed it.

pub use super::metrics::{
    stuck_time, window_metrics, Metrics, StickSlipRule, SEVERITY_LIMIT, STICK_THRESHOLD,
};
use super::run::{simulate, RunSpec, SimError};
use super::settling::{find_settling, Settled, Settling, LOAD_DELAY};
use crate::control::{ControlStack, ControllerParams};
use crate::model::{BrakeCommand, DrillString, PlantParams};
use rayon::prelude::*;
use std::io::Write;

/// Default time from the load to the metrics window [s]. Long enough that a single stall at the
/// load (which takes up to ~15 s to clear at low speed and high μ on the field string) is over,
/// so the window sees the limit cycle, if any; the stall itself is reported as `stall_time`.
pub const DEFAULT_TRANSIENT: f64 = 40.0;

/// How each cell's load arrives.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Start {
    /// The unloaded start-up settles first; the load (WOB, and the brake if any) is applied
    /// [`LOAD_DELAY`] after settling, as in the `closed_loop_load_2s` scenario.
    Loaded,
    /// Loaded from rest: WOB (and brake) from t = 0, start-up under load.
    Rest,
}

impl Start {
    pub fn name(self) -> &'static str {
        match self {
            Start::Loaded => "loaded",
            Start::Rest => "rest",
        }
    }
}

/// The grid. Every combination of the lists is one cell, in the order
/// WOB (outer) → second axis → setpoint (inner).
#[derive(Debug, Clone, PartialEq)]
pub struct MapGrid {
    /// [rad/s]
    pub setpoints: Vec<f64>,
    /// Bit-rock friction coefficients μ; ignored as an axis when `brake_forces` is set (then it
    /// holds the one μ of the parameters).
    pub mus: Vec<f64>,
    /// Weights on bit [N].
    pub wobs: Vec<f64>,
    /// Sudden-brake forces [N] (the lab rig's contact), used as the second axis instead of μ.
    pub brake_forces: Option<Vec<f64>>,
}

impl MapGrid {
    /// Values of the second axis (μ, or the brake force).
    pub fn second_axis(&self) -> &[f64] {
        self.brake_forces.as_deref().unwrap_or(&self.mus)
    }

    pub fn len(&self) -> usize {
        self.setpoints.len() * self.second_axis().len() * self.wobs.len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Every cell in map order, as `(setpoint index, setpoint, mu, wob, brake force)`.
    pub fn cells(&self) -> Vec<(usize, f64, f64, f64, f64)> {
        let mut cells = Vec::with_capacity(self.len());
        for &wob in &self.wobs {
            for &second in self.second_axis() {
                for (i, &sp) in self.setpoints.iter().enumerate() {
                    let (mu, brake) = match self.brake_forces {
                        Some(_) => (self.mus.first().copied().unwrap_or(0.0), second),
                        None => (second, 0.0),
                    };
                    cells.push((i, sp, mu, wob, brake));
                }
            }
        }
        cells
    }
}

/// The μ axis of a map when none is given.
pub const DEFAULT_MUS: [f64; 4] = [0.09, 0.2, 0.3, 0.4];

/// Timing of every cell's run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapConfig {
    pub start: Start,
    pub settling: Settling,
    /// Time after the load before the metrics window opens [s].
    pub transient: f64,
    /// Length of the metrics window [s]; the run ends with it.
    pub window: f64,
    pub rule: StickSlipRule,
}

/// One computed cell.
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    pub setpoint: f64,
    pub mu: f64,
    pub wob: f64,
    /// Sudden brake force [N]; 0 = no brake.
    pub brake_force: f64,
    /// Settling of the unloaded start-up at this setpoint (see [`find_settling`]).
    pub settle: Settled,
    /// When the load is applied [s] (0 for [`Start::Rest`]).
    pub load_at: f64,
    /// Simulated time [s]; the window ends here.
    pub duration: f64,
    pub metrics: Metrics,
    pub stick_slip: bool,
    /// Time the bit spent stuck (|ω_bit| < threshold) between the load and the window [s]: a
    /// stall that clears is not stick-slip, but a driller sees it, so the map reports it.
    pub stall_time: f64,
}

/// The run of one cell: its spec and when the load comes. Public so that a test (or another
/// tool) can repeat any cell exactly.
pub fn cell_spec(
    p: &PlantParams,
    setpoint: f64,
    mu: f64,
    wob: f64,
    brake_force: f64,
    settle: Settled,
    cfg: &MapConfig,
) -> RunSpec {
    let loaded_at = settle.time + LOAD_DELAY;
    let load_at = match cfg.start {
        Start::Loaded => loaded_at,
        Start::Rest => 0.0,
    };
    // The same absolute window for both starts, so that the two maps compare like with like.
    let duration = loaded_at + cfg.transient + cfg.window;
    let mut spec = RunSpec::new(p, setpoint, duration);
    spec.friction_coefficient = mu;
    spec.weight_on_bit = wob;
    spec.load_at = Some(load_at);
    if brake_force > 0.0 {
        spec.brake_events = vec![(load_at, BrakeCommand::Sudden { force: brake_force })];
    }
    spec
}

/// Parameters of one cell: the base plant with this μ and WOB, as `drill_sim run --mu --wob`
/// sets them.
fn cell_params(base: &PlantParams, mu: f64, wob: f64) -> PlantParams {
    let mut p = base.clone();
    p.bit_rock_friction_coefficient = mu;
    p.bit_rock_weight_on_bit = wob;
    p
}

fn build(p: &PlantParams, cp: &ControllerParams) -> (DrillString, ControlStack) {
    let plant = DrillString::new(p);
    let stack = ControlStack::new(cp, &plant);
    (plant, stack)
}

/// Computes every cell of `grid` on the current rayon pool. Deterministic: the same inputs give
/// the same cells in the same order with any number of threads.
pub fn compute_map(
    base: &PlantParams,
    cp: &ControllerParams,
    grid: &MapGrid,
    cfg: &MapConfig,
) -> Result<Vec<Cell>, SimError> {
    // The unloaded start-up depends on the setpoint only (no WOB, no brake before the load).
    let settles: Vec<Settled> = grid
        .setpoints
        .par_iter()
        .map(|&sp| settle_at(base, cp, sp, cfg))
        .collect::<Result<_, _>>()?;
    let jobs: Vec<_> = grid
        .cells()
        .into_iter()
        .map(|(i, sp, mu, wob, brake)| (sp, mu, wob, brake, settles[i]))
        .collect();
    jobs.par_iter()
        .map(|&(sp, mu, wob, brake, settle)| {
            evaluate_cell(base, cp, sp, mu, wob, brake, settle, cfg)
        })
        .collect()
}

/// The settling of the unloaded start-up at `setpoint`, which every cell at that setpoint
/// shares (no WOB, no brake before the load).
pub fn settle_at(
    base: &PlantParams,
    cp: &ControllerParams,
    setpoint: f64,
    cfg: &MapConfig,
) -> Result<Settled, SimError> {
    let (plant, mut stack) = build(base, cp);
    find_settling(
        &plant,
        &mut stack,
        &RunSpec::new(base, setpoint, 1.0),
        &cfg.settling,
    )
}

/// One cell of a map, as [`compute_map`] computes it: `settle` is [`settle_at`] of its setpoint.
#[allow(clippy::too_many_arguments)]
pub fn evaluate_cell(
    base: &PlantParams,
    cp: &ControllerParams,
    sp: f64,
    mu: f64,
    wob: f64,
    brake: f64,
    settle: Settled,
    cfg: &MapConfig,
) -> Result<Cell, SimError> {
    let p = cell_params(base, mu, wob);
    let spec = cell_spec(&p, sp, mu, wob, brake, settle, cfg);
    let (plant, mut stack) = build(&p, cp);
    let run = simulate(&plant, &mut stack, &spec)?;
    let from = settle.time + LOAD_DELAY + cfg.transient;
    let metrics = window_metrics(&run.samples, from, f64::INFINITY, cfg.rule.stick_threshold)
        .expect("the window is at least one control period long");
    let load_at = spec.load_at.unwrap_or(0.0);
    let stall_time = stuck_time(&run.samples, load_at, from, cfg.rule.stick_threshold);
    Ok(Cell {
        setpoint: sp,
        mu,
        wob,
        brake_force: brake,
        settle,
        load_at,
        duration: spec.duration,
        stick_slip: cfg.rule.applies(&metrics),
        metrics,
        stall_time,
    })
}

/// The CSV columns of a map, in order.
pub const MAP_CSV_HEADER: &[&str] = &[
    "setpoint",
    "mu",
    "wob",
    "brake_force",
    "start",
    "settled",
    "settle_time",
    "load_at",
    "window_from",
    "window_to",
    "severity",
    "stick_fraction",
    "stall_time",
    "dominant_frequency",
    "dominant_amplitude",
    "max_motor_torque",
    "max_string_torque",
    "omega_min",
    "omega_max",
    "omega_mean",
    "stick_slip",
];

/// Writes the cells as CSV: first `comments` as `# ` lines, then [`MAP_CSV_HEADER`] and one row
/// per cell (numbers in shortest round-trip form).
pub fn write_map_csv<W: Write>(
    mut out: W,
    comments: &[String],
    cells: &[Cell],
    start: Start,
) -> std::io::Result<()> {
    for c in comments {
        writeln!(out, "# {c}")?;
    }
    writeln!(out, "{}", MAP_CSV_HEADER.join(","))?;
    for c in cells {
        writeln!(out, "{}", map_csv_row(c, start))?;
    }
    out.flush()
}

/// One cell's row of [`write_map_csv`], without the line end.
pub fn map_csv_row(c: &Cell, start: Start) -> String {
    let m = &c.metrics;
    format!(
        "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
        c.setpoint,
        c.mu,
        c.wob,
        c.brake_force,
        start.name(),
        c.settle.settled,
        c.settle.time,
        c.load_at,
        m.from,
        m.to,
        m.severity,
        m.stick_fraction,
        c.stall_time,
        m.dominant_frequency,
        m.dominant_amplitude,
        m.max_motor_torque,
        m.max_string_torque,
        m.omega_min,
        m.omega_max,
        m.omega_mean,
        c.stick_slip,
    )
}

/// The header comments that state how the cells were computed.
pub fn describe_config(cfg: &MapConfig) -> Vec<String> {
    let s = &cfg.settling;
    let load = match cfg.start {
        Start::Loaded => format!(
            "start loaded: the unloaded start-up settles (|omega_bit - setpoint| <= {}% of the setpoint for {} s, \
             searched up to {} s; settled=false: not settled, settle_time = that limit), then WOB (and the \
             sudden brake, if any) at load_at = settle_time + {LOAD_DELAY} s",
            100.0 * s.band,
            s.hold,
            s.horizon
        ),
        Start::Rest => format!(
            "start rest: WOB (and the sudden brake, if any) from t = 0; settle_time is that of the unloaded \
             start-up (band {}%, hold {} s, limit {} s) and only places the window",
            100.0 * s.band,
            s.hold,
            s.horizon
        ),
    };
    vec![
        load,
        format!(
            "window: window_from = settle_time + {LOAD_DELAY} s + {} s (transient) to window_to = window_from + {} s (end of run)",
            cfg.transient, cfg.window
        ),
        "metrics over the window: severity SSI = (max - min) / (2 mean) of omega_bit; stick_fraction = share of \
         samples with |omega_bit| < threshold; stall_time [s] = time with |omega_bit| < threshold from load_at to \
         window_from (a stall at the load that clears); dominant_frequency [Hz] / dominant_amplitude [rad/s] = peak of the \
         single-sided amplitude spectrum of omega_bit (Hann, mean removed); max |motor torque|, max |string torque| [N m]"
            .to_string(),
        cfg.rule.describe(),
        "units: setpoint, omega_* rad/s; mu -; wob, brake_force N; times s".to_string(),
    ]
}
