//! `drill_sim map` on a distributed string: setpoint × measured depth off bottom, or setpoint ×
//! weight on bit on bottom (`drill_core::sim::well_map`).

use crate::error::CliError;
use crate::jobs::with_jobs;
use crate::map_args::MapArgs;
use crate::plot::{self, Heatmap, MapLabels};
use drill_core::nodes::Model;
use drill_core::sim::well_map::{
    compute_well_map, describe_well_map, envelope, write_well_map_csv, WellAxis, WellCell,
    WellMapConfig,
};
use drill_core::sim::{SimError, StickSlipRule};
use std::fs::File;
use std::io::BufWriter;

/// [rpm per rad/s]: drillers read speeds in rpm, so the summary and the plot show both.
const RPM: f64 = 60.0 / (2.0 * std::f64::consts::PI);

/// The options that belong to the two-DOF map, refused by name rather than ignored.
fn refuse_two_dof_options(a: &MapArgs) -> Result<(), CliError> {
    let why = [
        (
            "--mu",
            a.mu.is_some(),
            "the distributed map's second axis is --depths or --wob; the bit-rock mu is \
             -p bit_rock.friction_coefficient=MU, the wall's -p distributed.wall_friction=MU",
        ),
        (
            "--brake-force",
            a.brake_force.is_some(),
            "the distributed string has no brake",
        ),
        (
            "--start",
            a.start.is_some(),
            "every cell of a distributed map starts from rest",
        ),
        (
            "--settle-horizon",
            a.settle_horizon.is_some(),
            "a distributed map places its window by --transient alone",
        ),
    ];
    match why.iter().find(|(_, given, _)| *given) {
        Some((flag, _, reason)) => Err(CliError::Usage(format!(
            "{flag} does not apply to string.model 'distributed': {reason}"
        ))),
        None => Ok(()),
    }
}

pub fn well_map_cmd(a: &MapArgs, model: &Model) -> Result<(), CliError> {
    refuse_two_dof_options(a)?;
    let depth: f64 = model.string_params().section_length.iter().sum();
    let axis = match (&a.depths, &a.wob) {
        (_, Some(w)) => WellAxis::WeightOnBit(w.0.clone()),
        (Some(d), None) => WellAxis::Depth(d.0.clone()),
        (None, None) => WellAxis::Depth((0..5).map(|i| depth * (0.4 + 0.2 * i as f64)).collect()),
    };
    let cfg = WellMapConfig {
        transient: a.transient,
        window: a.window,
        rule: StickSlipRule::default(),
    };
    if !a.no_png {
        plot::ensure_font()?;
    }
    let setpoints = a.setpoints.0.clone();
    let started = std::time::Instant::now();
    let (cells, jobs) = with_jobs(a.jobs.map(usize::from), || {
        compute_well_map(model, &setpoints, &axis, &cfg)
    })?;
    let cells = cells.map_err(|e| match e {
        SimError::Unsupported(m) if m.starts_with("depth ") => {
            CliError::Usage(format!("--depths: {m}"))
        }
        SimError::Unsupported(m) => CliError::Usage(m),
        e => CliError::Io(e.to_string()),
    })?;
    let wall = started.elapsed().as_secs_f64();

    let stem = a.model.stem();
    let controller = model.controller_params().mode;
    let base = format!("well_map_{stem}_{controller}_{}", axis.name());
    std::fs::create_dir_all(&a.out)
        .map_err(|e| CliError::Io(format!("--out {}: {e}", a.out.display())))?;
    let csv = a.out.join(format!("{base}.csv"));
    let mut comments = vec![format!(
        "drill_sim map: params {}, controller {controller}, {} cells",
        a.model.describe(),
        cells.len()
    )];
    comments.extend(describe_well_map(&axis, &cfg));
    let f = File::create(&csv).map_err(|e| CliError::Io(format!("{}: {e}", csv.display())))?;
    write_well_map_csv(BufWriter::new(f), &comments, &cells)
        .map_err(|e| CliError::Io(format!("writing {}: {e}", csv.display())))?;

    let free = cells.iter().filter(|c| !c.stick_slip).count();
    let worst = cells
        .iter()
        .max_by(|x, y| x.metrics.severity.total_cmp(&y.metrics.severity))
        .expect("a grid has at least one cell");
    println!(
        "map {base}: {} cells in {wall:.2} s wall on {jobs} thread(s); free of stick-slip {free}/{} ({:.0} %); \
         worst severity {:.3} at setpoint {} rad/s, {}",
        cells.len(),
        cells.len(),
        100.0 * free as f64 / cells.len() as f64,
        worst.metrics.severity,
        worst.setpoint,
        row_name(&axis, worst),
    );
    let edges = envelope(&cells, setpoints.len());
    let rows: Vec<String> = cells
        .chunks(setpoints.len())
        .zip(&edges)
        .map(|(row, edge)| {
            let from = edge.map_or("none".to_string(), |sp| {
                format!("{sp} rad/s ({:.0} rpm)", sp * RPM)
            });
            format!("{}: {from}", row_name(&axis, &row[0]))
        })
        .collect();
    println!(
        "envelope (lowest setpoint from which the grid is free of stick-slip): {}",
        rows.join("; ")
    );
    println!("csv: {}", csv.display());
    if !a.no_png {
        let png = a.out.join(format!("{base}.png"));
        let (ys, y_label) = match &axis {
            WellAxis::Depth(d) => (d.clone(), "measured depth of the bit [m]"),
            WellAxis::WeightOnBit(w) => (
                w.iter().map(|w| w / 1e3).collect(),
                "weight on bit [kN], on bottom",
            ),
        };
        let heatmap = Heatmap {
            xs: setpoints.iter().map(|s| s * RPM).collect(),
            x_label: "setpoint [rpm]".into(),
            ys,
            panels: vec![String::new()],
            cells: cells
                .iter()
                .map(|c| (c.metrics.severity, c.stick_slip))
                .collect(),
        };
        let where_ = match &axis {
            WellAxis::Depth(_) => "off bottom".to_string(),
            WellAxis::WeightOnBit(_) => format!("on bottom at {depth} m"),
        };
        let labels = MapLabels {
            title: format!("{controller} on {stem}, {where_}"),
            y_label: y_label.into(),
            rule: "the bit sticks (|ω_bit| < 0.1 rad/s) or SSI > 0.5".to_string(),
        };
        plot::draw_heatmap(&png, &heatmap, &labels)?;
        println!("png: {}", png.display());
    }
    Ok(())
}

fn row_name(axis: &WellAxis, c: &WellCell) -> String {
    match axis {
        WellAxis::Depth(_) => format!("{} m", c.depth),
        WellAxis::WeightOnBit(_) => format!("WOB {} kN", c.wob / 1e3),
    }
}
