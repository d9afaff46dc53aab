//! `drill_sim programme`: the thesis's batch programme as the core defines it — Table 3.2's
//! scenarios and Table 4.4's sweep defaults — as text or JSON, so that the experiment scripts
//! that run the same programme on the live graph read it from here instead of spelling it again.

use crate::error::CliError;
use clap::{Args, ValueEnum};
use drill_core::sim::scenarios::{
    Settling, LOAD_DELAY, SCENARIOS, SCENARIO_SETPOINT, SCENARIO_TRANSIENT, SCENARIO_WINDOW,
    SECOND_STEP_DELAY,
};
use drill_core::sim::sweep::{BrakeMode, SweepConfig, BRAKE_FORCE, SWEEP_CONTROLLER};

const AFTER_HELP: &str = "\
The JSON is one object with two members:
  scenarios  Table 3.2: setpoint [rad/s]; settling {band (fraction of the setpoint), hold [s],
             horizon [s]}; load_delay and second_step_delay [s]; transient and window [s] (the
             metrics window opens `transient` after the last load step and lasts `window`;
             start-ups: from settling); brake_force [N] (the load without WOB); cases: name,
             feedback (open_loop | closed_loop), load_plan (none | after_settling | two_steps),
             load_steps [{delay [s] after the start of the settled hold, fraction of the full
             load}], description.
  sweep      Table 4.4: controller, rpm [list], brakes [none, sudden, ramp], brake_aliases
             {alias: mode}, brake_force [N], brake_at [s], ramp_time [s], duration [s],
             window_from [s], sample_rate [Hz]: the defaults of `drill_sim sweep`.
Numbers are in SI units except rpm. `drill_sim scenario` and `drill_sim sweep` run these.";

/// Print the thesis's batch programme (Table 3.2's scenarios, Table 4.4's sweep defaults).
#[derive(Debug, Args)]
#[command(after_help = AFTER_HELP)]
pub struct ProgrammeArgs {
    /// Output format.
    #[arg(long, value_enum, default_value_t = ProgrammeFormat::Text)]
    pub format: ProgrammeFormat,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ProgrammeFormat {
    Text,
    Json,
}

/// Just enough JSON for the programme: numbers, strings, lists and objects in order.
enum Json {
    Num(f64),
    Str(String),
    List(Vec<Json>),
    Obj(Vec<(&'static str, Json)>),
}

fn quoted(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if (c as u32) < 0x20 => out.push_str(&format!("\\u{:04x}", c as u32)),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

impl Json {
    fn str(s: &str) -> Json {
        Json::Str(s.to_string())
    }

    /// Two-space indented; a list of numbers or strings stays on one line.
    fn write(&self, out: &mut String, indent: usize) {
        let pad = |n: usize| "  ".repeat(n);
        match self {
            // Rust prints finite f64 without exponent: valid JSON, and exact (shortest round trip).
            Json::Num(v) => out.push_str(&v.to_string()),
            Json::Str(s) => out.push_str(&quoted(s)),
            Json::List(items)
                if items
                    .iter()
                    .all(|i| matches!(i, Json::Num(_) | Json::Str(_))) =>
            {
                out.push('[');
                for (k, i) in items.iter().enumerate() {
                    if k > 0 {
                        out.push_str(", ");
                    }
                    i.write(out, indent);
                }
                out.push(']');
            }
            Json::List(items) => {
                out.push_str("[\n");
                for (k, i) in items.iter().enumerate() {
                    out.push_str(&pad(indent + 1));
                    i.write(out, indent + 1);
                    out.push_str(if k + 1 < items.len() { ",\n" } else { "\n" });
                }
                out.push_str(&pad(indent));
                out.push(']');
            }
            Json::Obj(members) => {
                out.push_str("{\n");
                for (k, (name, v)) in members.iter().enumerate() {
                    out.push_str(&pad(indent + 1));
                    out.push_str(&quoted(name));
                    out.push_str(": ");
                    v.write(out, indent + 1);
                    out.push_str(if k + 1 < members.len() { ",\n" } else { "\n" });
                }
                out.push_str(&pad(indent));
                out.push('}');
            }
        }
    }
}

fn programme_json() -> Json {
    use Json::{List, Num, Obj};
    let settling = Settling::default();
    let cases = SCENARIOS
        .iter()
        .map(|s| {
            Obj(vec![
                ("name", Json::str(s.name)),
                ("feedback", Json::str(s.feedback.name())),
                ("load_plan", Json::str(s.load.name())),
                (
                    "load_steps",
                    List(
                        s.load
                            .steps()
                            .iter()
                            .map(|&(delay, fraction)| {
                                Obj(vec![("delay", Num(delay)), ("fraction", Num(fraction))])
                            })
                            .collect(),
                    ),
                ),
                ("description", Json::str(s.description)),
            ])
        })
        .collect();
    let sweep = SweepConfig::default();
    Obj(vec![
        (
            "scenarios",
            Obj(vec![
                ("table", Json::str("3.2")),
                ("setpoint", Num(SCENARIO_SETPOINT)),
                (
                    "settling",
                    Obj(vec![
                        ("band", Num(settling.band)),
                        ("hold", Num(settling.hold)),
                        ("horizon", Num(settling.horizon)),
                    ]),
                ),
                ("load_delay", Num(LOAD_DELAY)),
                ("second_step_delay", Num(SECOND_STEP_DELAY)),
                ("transient", Num(SCENARIO_TRANSIENT)),
                ("window", Num(SCENARIO_WINDOW)),
                ("brake_force", Num(BRAKE_FORCE)),
                ("cases", List(cases)),
            ]),
        ),
        (
            "sweep",
            Obj(vec![
                ("table", Json::str("4.4")),
                ("controller", Json::str(SWEEP_CONTROLLER)),
                ("rpm", List(sweep.rpms.iter().map(|&r| Num(r)).collect())),
                (
                    "brakes",
                    List(BrakeMode::ALL.iter().map(|b| Json::str(b.name())).collect()),
                ),
                (
                    "brake_aliases",
                    Obj(BrakeMode::ALIASES
                        .iter()
                        .map(|&(alias, b)| (alias, Json::str(b.name())))
                        .collect()),
                ),
                ("brake_force", Num(sweep.brake_force)),
                ("brake_at", Num(sweep.brake_at)),
                ("ramp_time", Num(sweep.ramp_time)),
                ("duration", Num(sweep.duration)),
                ("window_from", Num(sweep.window_from)),
                ("sample_rate", Num(sweep.sample_rate)),
            ]),
        ),
    ])
}

fn programme_text() -> String {
    let settling = Settling::default();
    let sweep = SweepConfig::default();
    let mut out = format!(
        "Table 3.2 (drill_sim scenario): setpoint {SCENARIO_SETPOINT} rad/s; settled = within {}% \
         for {} s (horizon {} s); metrics from {SCENARIO_TRANSIENT} s after the last load step \
         for {SCENARIO_WINDOW} s\n",
        100.0 * settling.band,
        settling.hold,
        settling.horizon
    );
    for s in &SCENARIOS {
        let steps: Vec<String> = s
            .load
            .steps()
            .iter()
            .map(|(d, f)| format!("{f} x the load at +{d} s"))
            .collect();
        let steps = if steps.is_empty() {
            "none".to_string()
        } else {
            steps.join(", ") + " (from the start of the settled hold)"
        };
        out += &format!(
            "  {:<25} {:<11} {}\n  {:<25} load: {steps}\n",
            s.name,
            s.feedback.name(),
            s.description,
            ""
        );
    }
    let aliases: Vec<String> = BrakeMode::ALIASES
        .iter()
        .map(|(a, b)| format!("{a} = {b}"))
        .collect();
    out += &format!(
        "Table 4.4 (drill_sim sweep): controller {SWEEP_CONTROLLER}; rpm {}; brakes {} ({}); \
         brake {} N at {} s, ramp over {} s; {} s per case, metrics from {} s, {} Hz\n",
        sweep
            .rpms
            .iter()
            .map(f64::to_string)
            .collect::<Vec<_>>()
            .join(","),
        BrakeMode::ALL.map(BrakeMode::name).join(", "),
        aliases.join(", "),
        sweep.brake_force,
        sweep.brake_at,
        sweep.ramp_time,
        sweep.duration,
        sweep.window_from,
        sweep.sample_rate
    );
    out
}

pub fn programme_cmd(a: ProgrammeArgs) -> Result<(), CliError> {
    match a.format {
        ProgrammeFormat::Text => print!("{}", programme_text()),
        ProgrammeFormat::Json => {
            let mut out = String::new();
            programme_json().write(&mut out, 0);
            println!("{out}");
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strings_are_escaped() {
        assert_eq!(quoted("a\"b\\c\n"), "\"a\\\"b\\\\c\\u000a\"");
    }

    #[test]
    fn the_json_names_every_scenario_and_the_sweep_defaults() {
        let mut out = String::new();
        programme_json().write(&mut out, 0);
        for s in &SCENARIOS {
            assert!(out.contains(&format!("\"name\": \"{}\"", s.name)), "{out}");
        }
        assert!(
            out.contains("\"brakes\": [\"none\", \"sudden\", \"ramp\"]"),
            "{out}"
        );
        assert!(
            out.contains("\"brake_aliases\": {\n      \"ramped\": \"ramp\"\n    }"),
            "{out}"
        );
        assert!(
            out.contains("\"rpm\": [47, 100, 170, 216, 260, 340]"),
            "{out}"
        );
    }
}
