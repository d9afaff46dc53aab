//! `drill_sim params`: every declaration, as a table, Markdown or a complete params file.

use crate::args::ModelArgs;
use crate::error::CliError;
use crate::model::{CONTROLLER_NODE, PLANT_NODE};
use clap::{Args, ValueEnum};
use drill_core::params::{fmt_bound, ParamSet, Range, Value};
use std::io::{self, Write};

#[derive(Debug, Args)]
pub struct ParamsArgs {
    #[command(flatten)]
    pub model: ModelArgs,
    /// Output format.
    #[arg(long, value_enum, default_value = "table")]
    pub format: ParamsFormat,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ParamsFormat {
    /// Aligned text.
    Table,
    /// A Markdown table (docs/parameters.md's).
    Markdown,
    /// A complete params file with the current values.
    Yaml,
}

pub fn params_cmd(a: ParamsArgs) -> Result<(), CliError> {
    let model = crate::model::load(&a.model)?;
    let mut out = String::new();
    let range = |r: Range| match r {
        Range::Any => "any".to_string(),
        Range::Float { min, max } => format!("[{}, {}]", fmt_bound(min), fmt_bound(max)),
        Range::Integer { min, max } => format!("[{min}, {max}]"),
        Range::OneOf(v) => v.join(" | "),
    };
    let spectrum = drill_core::nodes::spectrum::param_set();
    let bridge = drill_core::nodes::bridge::param_set();
    let nodes: [(&str, &ParamSet); 4] = [
        (PLANT_NODE, &model.plant),
        (CONTROLLER_NODE, &model.controller),
        (drill_core::nodes::spectrum::NODE_NAME, &spectrum),
        (drill_core::nodes::bridge::NODE_NAME, &bridge),
    ];
    match a.format {
        ParamsFormat::Table => {
            for (node, set) in nodes {
                out += &format!("# {node}\n");
                for s in set.specs() {
                    out += &format!(
                        "{:<34} {:<8} {:<16} {:<12} {}\n    {}\n",
                        s.name,
                        s.kind().to_string(),
                        set.get(s.name).map(|v| v.to_string()).unwrap_or_default(),
                        s.unit,
                        range(s.range),
                        s.description
                    );
                }
            }
        }
        ParamsFormat::Markdown => {
            out += "| node | parameter | type | default | unit | range | description |\n|---|---|---|---|---|---|---|\n";
            for (node, set) in nodes {
                for s in set.specs() {
                    out += &format!(
                        "| {node} | `{}` | {} | {} | {} | {} | {} |\n",
                        s.name,
                        s.kind(),
                        s.default,
                        s.unit,
                        range(s.range),
                        s.description.replace('|', "\\|")
                    );
                }
            }
        }
        ParamsFormat::Yaml => {
            for (node, set) in nodes {
                out += &format!("{node}:\n  ros__parameters:\n");
                for s in set.specs() {
                    let v = set.get(s.name).cloned().unwrap_or(s.default.clone());
                    let text = match v {
                        Value::Double(x) if x.fract() == 0.0 && x.abs() < 1e15 => format!("{x:.1}"),
                        Value::Str(s) => s.to_string(),
                        other => other.to_string(),
                    };
                    out += &format!(
                        "    {}: {}  # [{}] {}\n",
                        s.name, text, s.unit, s.description
                    );
                }
            }
        }
    }
    io::stdout()
        .lock()
        .write_all(out.as_bytes())
        .map_err(|e| CliError::Io(e.to_string()))
}
