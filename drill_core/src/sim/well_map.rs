//! Stick-slip maps of a distributed string, the drilling vendors' figure of merit: one run
//! from rest per cell of setpoint × measured depth (off bottom) or setpoint × weight on bit
//! (on bottom), each reduced to the metrics of [`super::map`] over a stated window.
//!
//! A cell at another depth is the same well drilled to that depth: the top section (the drill
//! pipe) is lengthened or shortened so that the string ends at the bit's measured depth, the
//! lower sections (the bottom-hole assembly) and the survey are kept, and the cell count is
//! scaled with the length so that a cell stays as long as in the params file (the same
//! resolution, and the same sub-step, at every depth).
//!
//! Pure core: no files, no command line. The cells run in parallel on the current rayon pool
//! and come back in grid order, whatever the pool.

use super::distributed_run::simulate_distributed;
use super::map::{window_metrics, Metrics, StickSlipRule};
use super::run::{RunSpec, SimError};
use crate::model::{BitPlacement, StringModel};
use crate::nodes::Model;
use crate::params::Value;
use rayon::prelude::*;
use std::io::Write;

/// The second axis of a well map.
#[derive(Debug, Clone, PartialEq)]
pub enum WellAxis {
    /// Measured depths of the bit [m], off bottom (the wall's friction alone).
    Depth(Vec<f64>),
    /// Weights on bit [N], on bottom at the params file's depth, with its bit-rock law.
    WeightOnBit(Vec<f64>),
}

impl WellAxis {
    pub fn values(&self) -> &[f64] {
        match self {
            WellAxis::Depth(v) | WellAxis::WeightOnBit(v) => v,
        }
    }

    /// `depth` or `wob`: the CSV column and the file-name suffix.
    pub fn name(&self) -> &'static str {
        match self {
            WellAxis::Depth(_) => "depth",
            WellAxis::WeightOnBit(_) => "wob",
        }
    }

    fn bit(&self) -> BitPlacement {
        match self {
            WellAxis::Depth(_) => BitPlacement::OffBottom,
            WellAxis::WeightOnBit(_) => BitPlacement::OnBottom,
        }
    }
}

/// Timing of every cell's run: from rest (the load, if any, from t = 0), then `transient`
/// seconds before the metrics window of `window` seconds, which ends the run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WellMapConfig {
    pub transient: f64,
    pub window: f64,
    pub rule: StickSlipRule,
}

impl Default for WellMapConfig {
    /// 40 s for the start-up (the source's 1 s setpoint filter, then the break-off of a string
    /// that starts stuck along the whole hole), then 30 s: four periods of MAIN.m's 7.2 s cycle.
    fn default() -> Self {
        Self {
            transient: 40.0,
            window: 30.0,
            rule: StickSlipRule::default(),
        }
    }
}

/// One computed cell.
#[derive(Debug, Clone, PartialEq)]
pub struct WellCell {
    /// [rad/s]
    pub setpoint: f64,
    /// Measured depth of the bit [m].
    pub depth: f64,
    /// [N] (0 off bottom).
    pub wob: f64,
    /// The cells of this string.
    pub cells: usize,
    pub metrics: Metrics,
    pub stick_slip: bool,
}

/// The well of `model` (a distributed string) with its bit at measured depth `md` [m]: the top
/// section takes up the difference, and the cell count follows the length.
pub fn at_depth(model: &Model, md: f64) -> Result<Model, String> {
    let s = model.string_params();
    let lengths = s.section_length.to_vec();
    let total: f64 = lengths.iter().sum();
    let below: f64 = lengths.iter().skip(1).sum();
    if !(md.is_finite() && md > below) {
        return Err(format!(
            "depth {md} m: the string must be longer than its sections below the top one \
             ({below} m), which a map keeps as they are"
        ));
    }
    let mut lengths = lengths;
    lengths[0] = md - below;
    let cells = ((s.cells as f64) * md / total)
        .round()
        .max(lengths.len() as f64) as i64;
    let mut m = model.clone();
    m.set(
        "--depths",
        "distributed.section_length",
        Value::DoubleArray(lengths.into()),
    )
    .map_err(|e| e.to_string())?;
    m.set("--depths", "distributed.cells", Value::Integer(cells))
        .map_err(|e| e.to_string())?;
    Ok(m)
}

/// The model of one cell: at `depth` off bottom, or with `wob` on bottom.
fn cell_model(model: &Model, axis: &WellAxis, value: f64) -> Result<Model, String> {
    let mut m = match axis {
        WellAxis::Depth(_) => at_depth(model, value)?,
        WellAxis::WeightOnBit(_) => model.clone(),
    };
    m.set(
        "--axis",
        "distributed.bit",
        Value::Str(axis.bit().name().into()),
    )
    .map_err(|e| e.to_string())?;
    if let WellAxis::WeightOnBit(_) = axis {
        m.set("--wob", "bit_rock.weight_on_bit", Value::Double(value))
            .map_err(|e| e.to_string())?;
    }
    Ok(m)
}

/// Every cell of setpoints × `axis` (axis outer, setpoint inner), each checked before any runs,
/// so that a bad depth or weight is refused with nothing computed.
pub fn compute_well_map(
    model: &Model,
    setpoints: &[f64],
    axis: &WellAxis,
    cfg: &WellMapConfig,
) -> Result<Vec<WellCell>, SimError> {
    if model.string_params().model != StringModel::Distributed {
        return Err(SimError::Unsupported(
            "a well map needs string.model 'distributed' (the two-DOF string's map is \
             setpoint x mu)"
                .into(),
        ));
    }
    let jobs: Vec<(f64, f64, Model)> = axis
        .values()
        .iter()
        .map(|&v| cell_model(model, axis, v).map(|m| (v, m)))
        .collect::<Result<Vec<_>, _>>()
        .map_err(SimError::Unsupported)?
        .into_iter()
        .flat_map(|(v, m)| setpoints.iter().map(move |&sp| (sp, v, m.clone())))
        .collect();
    for (_, _, m) in jobs.iter().step_by(setpoints.len().max(1)) {
        m.build_distributed()
            .map_err(|e| SimError::Unsupported(e.to_string()))?;
    }
    jobs.par_iter()
        .map(|(sp, v, m)| evaluate(m, *sp, axis, *v, cfg))
        .collect()
}

fn evaluate(
    m: &Model,
    setpoint: f64,
    axis: &WellAxis,
    value: f64,
    cfg: &WellMapConfig,
) -> Result<WellCell, SimError> {
    let (plant, mut stack) = m
        .build_distributed()
        .map_err(|e| SimError::Unsupported(e.to_string()))?;
    let p = m.plant_params();
    let mut spec = RunSpec::new(&p, setpoint, cfg.transient + cfg.window);
    if let WellAxis::WeightOnBit(_) = axis {
        spec.weight_on_bit = value;
        spec.load_at = Some(0.0);
    }
    let run = simulate_distributed(&plant, &mut stack, &spec)?;
    let metrics = window_metrics(
        &run.samples,
        cfg.transient,
        f64::INFINITY,
        cfg.rule.stick_threshold,
    )
    .expect("the window is at least one control period long");
    let depth: f64 = m.string_params().section_length.iter().sum();
    Ok(WellCell {
        setpoint,
        depth,
        wob: match axis {
            WellAxis::Depth(_) => 0.0,
            WellAxis::WeightOnBit(_) => value,
        },
        cells: m.string_params().cells as usize,
        stick_slip: cfg.rule.applies(&metrics),
        metrics,
    })
}

/// Per value of the second axis, the lowest setpoint of the grid from which every higher one
/// is free of stick-slip (`None` if the highest is not): the edge of the stick-slip-free
/// envelope. `cells` in [`compute_well_map`]'s order.
pub fn envelope(cells: &[WellCell], setpoints: usize) -> Vec<Option<f64>> {
    cells
        .chunks(setpoints.max(1))
        .map(|row| {
            let free_from = row.iter().rposition(|c| c.stick_slip).map_or(0, |i| i + 1);
            row.get(free_from).map(|c| c.setpoint)
        })
        .collect()
}

/// The CSV columns of a well map, in order.
pub const WELL_MAP_CSV_HEADER: &[&str] = &[
    "setpoint",
    "depth",
    "wob",
    "cells",
    "window_from",
    "window_to",
    "severity",
    "stick_fraction",
    "dominant_frequency",
    "dominant_amplitude",
    "max_motor_torque",
    "max_string_torque",
    "omega_min",
    "omega_max",
    "omega_mean",
    "stick_slip",
];

/// Writes the cells as CSV: `comments` as `# ` lines, the header, one row per cell.
pub fn write_well_map_csv<W: Write>(
    mut out: W,
    comments: &[String],
    cells: &[WellCell],
) -> std::io::Result<()> {
    for c in comments {
        writeln!(out, "# {c}")?;
    }
    writeln!(out, "{}", WELL_MAP_CSV_HEADER.join(","))?;
    for c in cells {
        let m = &c.metrics;
        writeln!(
            out,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            c.setpoint,
            c.depth,
            c.wob,
            c.cells,
            m.from,
            m.to,
            m.severity,
            m.stick_fraction,
            m.dominant_frequency,
            m.dominant_amplitude,
            m.max_motor_torque,
            m.max_string_torque,
            m.omega_min,
            m.omega_max,
            m.omega_mean,
            c.stick_slip
        )?;
    }
    out.flush()
}

/// The header comments that say how the cells were computed.
pub fn describe_well_map(axis: &WellAxis, cfg: &WellMapConfig) -> Vec<String> {
    let how = match axis {
        WellAxis::Depth(_) => {
            "axis depth: off bottom; the top section is lengthened or shortened so that the bit \
             is at the measured depth, the sections below it and the survey are kept, and the \
             cell count scales with the length (the params file's cell length at every depth)"
        }
        WellAxis::WeightOnBit(_) => {
            "axis wob: on bottom at the params file's depth, the weight on bit from t = 0 on the \
             bit-rock law of the params file"
        }
    };
    vec![
        how.to_string(),
        format!(
            "each cell from rest; window_from = {} s (transient) to window_to = window_from + {} s (end of run)",
            cfg.transient, cfg.window
        ),
        "metrics over the window: severity SSI = (max - min) / (2 mean) of omega_bit; stick_fraction = share of \
         samples with |omega_bit| < threshold; dominant_frequency [Hz] / dominant_amplitude [rad/s] = peak of the \
         single-sided amplitude spectrum of omega_bit (Hann, mean removed); max |motor torque|, max |surface torque| [N m]"
            .to_string(),
        cfg.rule.describe(),
        "units: setpoint, omega_* rad/s; depth m; wob N; times s".to_string(),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn well_b() -> Model {
        let file = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../params/aarsnes_shor_well_b.yaml"
        );
        Model::load(Some(std::path::Path::new(file)), &[], "--params").unwrap()
    }

    #[test]
    fn a_shallower_well_keeps_the_bha_and_the_cell_length() {
        let m = at_depth(&well_b(), 1250.0).unwrap();
        let s = m.string_params();
        assert_eq!(s.section_length.to_vec(), vec![1020.0, 230.0]);
        assert_eq!(s.cells, 500);
        let e = at_depth(&well_b(), 200.0).unwrap_err();
        assert!(e.contains("depth 200 m") && e.contains("230 m"), "{e}");
    }

    #[test]
    fn a_bad_depth_is_refused_before_anything_runs() {
        let axis = WellAxis::Depth(vec![1000.0, 100.0]);
        let e = compute_well_map(&well_b(), &[4.0], &axis, &WellMapConfig::default()).unwrap_err();
        assert!(e.to_string().contains("depth 100 m"), "{e}");
        let two_dof = Model::default();
        let e = compute_well_map(&two_dof, &[4.0], &axis, &WellMapConfig::default()).unwrap_err();
        assert!(e.to_string().contains("distributed"), "{e}");
    }

    #[test]
    fn the_envelope_is_the_setpoint_above_the_last_stick_slip_cell() {
        let cell = |sp: f64, ss: bool| WellCell {
            setpoint: sp,
            depth: 0.0,
            wob: 0.0,
            cells: 1,
            metrics: Metrics::default(),
            stick_slip: ss,
        };
        let cells = vec![
            cell(1.0, true),
            cell(2.0, false),
            cell(3.0, true),
            cell(4.0, false),
            cell(1.0, false),
            cell(2.0, false),
            cell(3.0, false),
            cell(4.0, false),
            cell(1.0, true),
            cell(2.0, true),
            cell(3.0, true),
            cell(4.0, true),
        ];
        assert_eq!(envelope(&cells, 4), vec![Some(4.0), Some(1.0), None]);
    }
}
