//! `drill_sim scenario`: the five simulation scenarios of thesis Table 3.2 by name.

use crate::args::{ControllerArgs, ModelArgs};
use crate::error::CliError;
use crate::model;
use crate::plot;
use crate::validators::positive;
use clap::Args;
use drill_core::sim::scenarios::{scenario, Feedback, LoadKind, SCENARIO_SETPOINT};
use drill_core::sim::sweep::BRAKE_FORCE;
use drill_core::sim::{run_scenario, write_csv, ScenarioConfig, SCENARIOS};
use rayon::prelude::*;
use std::fs::File;
use std::io::BufWriter;
use std::path::PathBuf;

const AFTER_HELP: &str = "\
Scenarios (thesis Table 3.2, setpoint 6 rad/s; `--list` prints them):
  open_loop_load_2s        open loop, load 2 s after the start-up has settled
  open_loop_startup        open loop, start-up 0 -> 6 rad/s, no load
  closed_loop_startup      closed loop, start-up, no load
  closed_loop_load_2s      closed loop, load 2 s after settling
  closed_loop_load_2s_20s  closed loop, half the WOB 2 s after settling, the full WOB 20 s after
  all                      the five above

Settled: measured by a first unloaded run of the same controller: the first instant from which
the bit speed stays within 2 % of the setpoint for 2 s (searched up to 60 s; a start-up that
does not settle is reported so and timed from 60 s). The load is the WOB of the parameters at
their mu; with zero WOB (the lab rig) it is a sudden brake of --brake-force. The second step of
closed_loop_load_2s_20s is visible in the CSV's wob_command column (brake: brake_force).
Closed loop runs controller.mode (or --controller); open-loop scenarios always run open_loop
without WOB regulation.

Writes DIR/NAME.csv (the columns of `drill_sim run --csv`) and DIR/NAME.png, and prints the
metrics over the window from 10 s after the (last) load step to the end of the run (40 s; for the
start-ups: the 40 s after settling). Stick-slip: the bit sticks (|w_bit| < 0.1 rad/s at any
sample of the window) or the severity (max-min)/(2 mean) exceeds 0.5.

`drill_sim programme --format json` prints the table machine-readably.";

/// Run a scenario of thesis Table 3.2 by name (or `all`) and write its CSV, PNG and metrics.
#[derive(Debug, Args)]
#[command(after_help = AFTER_HELP, allow_negative_numbers = true)]
pub struct ScenarioArgs {
    /// Scenario name, or `all` for the five.
    #[arg(value_name = "NAME", required_unless_present = "list")]
    pub name: Option<String>,
    /// List the scenarios with one-line descriptions and exit.
    #[arg(long)]
    pub list: bool,
    #[command(flatten)]
    pub model: ModelArgs,
    #[command(flatten)]
    pub controller: ControllerArgs,
    /// Speed setpoint [rad/s] (Table 3.2: 6).
    #[arg(long, default_value_t = SCENARIO_SETPOINT, value_name = "RAD_PER_S", value_parser = positive)]
    pub setpoint: f64,
    /// Sudden brake force [N] that is the load on a parameter set without WOB (the lab rig).
    #[arg(long, default_value_t = BRAKE_FORCE, value_name = "NEWTON", value_parser = positive)]
    pub brake_force: f64,
    /// Output directory for NAME.csv and NAME.png.
    #[arg(long, default_value = "bags/scenarios", value_name = "DIR")]
    pub out: PathBuf,
    /// Write the CSV only.
    #[arg(long)]
    pub no_png: bool,
}

pub fn scenario_cmd(a: ScenarioArgs) -> Result<(), CliError> {
    if a.list {
        for s in &SCENARIOS {
            println!("{:<25} {}", s.name, s.description);
        }
        println!("{:<25} the five above", "all");
        return Ok(());
    }
    let name = a.name.as_deref().unwrap_or_default();
    let chosen: Vec<_> = if name == "all" {
        SCENARIOS.iter().collect()
    } else {
        vec![scenario(name).ok_or_else(|| {
            CliError::Usage(format!(
                "unknown scenario '{name}'; known: {}, all (see `drill_sim scenario --list`)",
                SCENARIOS
                    .iter()
                    .map(|s| s.name)
                    .collect::<Vec<_>>()
                    .join(", ")
            ))
        })?]
    };
    let mut model = model::load(&a.model)?;
    model::apply_controller_args(&mut model, &a.controller)?;
    let p = model.plant_params();
    let cp = model.controller_params();
    if a.brake_force > p.brake_max_force && p.bit_rock_weight_on_bit <= 0.0 {
        return Err(CliError::Usage(format!(
            "--brake-force {} N exceeds brake.max_force {} N",
            a.brake_force, p.brake_max_force
        )));
    }
    let mut cfg = ScenarioConfig::new(LoadKind::for_plant(&p, a.brake_force));
    cfg.setpoint = a.setpoint;
    if !a.no_png {
        plot::ensure_font()?;
    }
    std::fs::create_dir_all(&a.out)
        .map_err(|e| CliError::Io(format!("--out {}: {e}", a.out.display())))?;
    let params_name = a.model.file_names();
    for sc in &chosen {
        if sc.feedback == Feedback::OpenLoop && a.controller.controller.is_some() && name != "all" {
            eprintln!(
                "drill_sim: note: {} is an open-loop scenario; --controller is ignored",
                sc.name
            );
        }
    }
    // The scenarios are independent: run (and write) them on all cores, report in order.
    let reports: Vec<Result<(String, f64), CliError>> = chosen
        .par_iter()
        .map(|sc| {
            let started = std::time::Instant::now();
            let run = run_scenario(sc, &p, &cp, &cfg)?;
            let csv = a.out.join(format!("{}.csv", sc.name));
            let f =
                File::create(&csv).map_err(|e| CliError::Io(format!("{}: {e}", csv.display())))?;
            write_csv(BufWriter::new(f), &run.samples)
                .map_err(|e| CliError::Io(format!("writing {}: {e}", csv.display())))?;
            let mut text = format!("{}\ncsv: {}\n", run.summary(&cfg.settling), csv.display());
            if !a.no_png {
                let png = a.out.join(format!("{}.png", sc.name));
                let title = format!(
                    "{} — {} on {}, setpoint {} rad/s: {}",
                    sc.name, run.controller, params_name, cfg.setpoint, sc.description
                );
                plot::draw_scenario(&png, &run, &title)?;
                text += &format!("png: {}\n", png.display());
            }
            Ok((text, started.elapsed().as_secs_f64()))
        })
        .collect();
    for (k, (sc, report)) in chosen.iter().zip(reports).enumerate() {
        let (text, secs) = report?;
        if k > 0 {
            println!();
        }
        print!("{text}");
        eprintln!("drill_sim: {} done in {secs:.2} s wall", sc.name);
    }
    Ok(())
}
