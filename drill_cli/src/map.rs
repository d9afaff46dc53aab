//! `drill_sim map`: stick-slip maps over setpoint × μ (or × brake force), optionally × WOB.

use crate::error::CliError;
use crate::jobs::with_jobs;
use crate::map_args::{MapArgs, StartArg};
use crate::model;
use crate::plot::{self, MapLabels};
use crate::well_map;
use drill_core::model::StringModel;
use drill_core::params::Value;
use drill_core::sim::map::{describe_config, write_map_csv, DEFAULT_MUS};
use drill_core::sim::{compute_map, Cell, MapConfig, MapGrid, Settling, Start, StickSlipRule};
use std::fs::File;
use std::io::BufWriter;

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
