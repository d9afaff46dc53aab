//! The `--ros-args` part of a node's command line, as rcl parses it: `--params-file FILE`,
//! `-r/--remap FROM:=TO` (with `__node` and `__ns`), `-p/--param NAME:=VALUE`,
//! `--log-level LEVEL`, ended by `--` or the end of the line.
//!
//! Hand-rolled rather than clap: rcl's grammar (`:=` pairs, repeated `--ros-args` sections,
//! arguments outside the sections left to the program) is not a flag grammar clap expresses.

use std::path::PathBuf;

#[derive(Debug, Clone, Default, PartialEq)]
pub struct RosArgs {
    pub params_files: Vec<PathBuf>,
    /// `-r __node:=NAME`.
    pub node_name: Option<String>,
    /// `-r __ns:=NS`, always starting with `/`.
    pub namespace: Option<String>,
    /// Topic and service remappings, in order.
    pub remaps: Vec<(String, String)>,
    /// `-p NAME:=VALUE`, the value still text (typed by the parameter's declaration).
    pub params: Vec<(String, String)>,
    pub log_level: Option<String>,
    /// `-e/--enclave NAME`: the DDS Security enclave (see `security`).
    pub enclave: Option<String>,
    /// Arguments outside the `--ros-args` sections.
    pub other: Vec<String>,
}

impl RosArgs {
    /// Parses `argv` without the program name.
    pub fn parse<I: IntoIterator<Item = String>>(argv: I) -> Result<Self, String> {
        let mut out = RosArgs::default();
        let mut it = argv.into_iter().peekable();
        let mut in_ros = false;
        while let Some(a) = it.next() {
            if a == "--ros-args" {
                in_ros = true;
                continue;
            }
            if !in_ros {
                out.other.push(a);
                continue;
            }
            let mut value = |flag: &str| {
                it.next()
                    .ok_or_else(|| format!("--ros-args: {flag} needs a value"))
            };
            match a.as_str() {
                "--" => in_ros = false,
                "--params-file" => out
                    .params_files
                    .push(PathBuf::from(value("--params-file")?)),
                "-r" | "--remap" => {
                    let v = value(&a)?;
                    let (from, to) = pair(&a, &v)?;
                    match from.as_str() {
                        "__node" | "__name" => out.node_name = Some(node_name(&to)?),
                        "__ns" => out.namespace = Some(namespace(&to)?),
                        _ => out.remaps.push((from, to)),
                    }
                }
                "-p" | "--param" => {
                    let v = value(&a)?;
                    out.params.push(pair(&a, &v)?);
                }
                "--log-level" => out.log_level = Some(value("--log-level")?),
                "-e" | "--enclave" => out.enclave = Some(value(&a)?),
                other => {
                    return Err(format!(
                        "--ros-args: unknown argument '{other}' (known: --params-file, -r/--remap, \
                         -p/--param, --log-level, -e/--enclave, --)"
                    ))
                }
            }
        }
        Ok(out)
    }

    /// The name a topic or service ends up with after `-r FROM:=TO` (exact matches, relative or
    /// absolute, as the node wrote them).
    pub fn remap<'a>(&'a self, name: &'a str) -> &'a str {
        self.remaps
            .iter()
            .rev()
            .find(|(from, _)| {
                from == name || from.trim_start_matches('/') == name.trim_start_matches('/')
            })
            .map_or(name, |(_, to)| to.as_str())
    }
}

fn pair(flag: &str, s: &str) -> Result<(String, String), String> {
    match s.split_once(":=") {
        Some((a, b)) if !a.is_empty() => Ok((a.to_string(), b.to_string())),
        _ => Err(format!("--ros-args {flag} '{s}': expected NAME:=VALUE")),
    }
}

fn valid_token(t: &str) -> bool {
    !t.is_empty()
        && !t.starts_with(|c: char| c.is_ascii_digit())
        && t.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
}

fn node_name(s: &str) -> Result<String, String> {
    if valid_token(s) {
        Ok(s.to_string())
    } else {
        Err(format!("--ros-args -r __node:={s}: a node name is letters, digits and '_', not starting with a digit"))
    }
}

fn namespace(s: &str) -> Result<String, String> {
    let ns = if s.starts_with('/') {
        s.to_string()
    } else {
        format!("/{s}")
    };
    let ns = if ns.len() > 1 {
        ns.trim_end_matches('/').to_string()
    } else {
        ns
    };
    if ns == "/" || ns[1..].split('/').all(valid_token) {
        Ok(ns)
    } else {
        Err(format!("--ros-args -r __ns:={s}: not a valid namespace"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(s: &str) -> Result<RosArgs, String> {
        RosArgs::parse(s.split_whitespace().map(String::from))
    }

    #[test]
    fn a_full_ros_args_section() {
        let a = parse(
            "--foo --ros-args --params-file params/field.yaml -r __node:=plant2 -r __ns:=rig \
                       -p sim.dt:=0.002 -r joint_states:=/js --log-level debug -- --bar",
        )
        .unwrap();
        assert_eq!(a.params_files, vec![PathBuf::from("params/field.yaml")]);
        assert_eq!(a.node_name.as_deref(), Some("plant2"));
        assert_eq!(a.namespace.as_deref(), Some("/rig"));
        assert_eq!(a.params, vec![("sim.dt".to_string(), "0.002".to_string())]);
        assert_eq!(a.remap("joint_states"), "/js");
        assert_eq!(a.remap("/joint_states"), "/js");
        assert_eq!(a.remap("drill/wob"), "drill/wob");
        assert_eq!(a.other, vec!["--foo", "--bar"]);
        assert_eq!(a.log_level.as_deref(), Some("debug"));
        assert_eq!(
            parse("--ros-args -e /drill/plant")
                .unwrap()
                .enclave
                .as_deref(),
            Some("/drill/plant")
        );
    }

    #[test]
    fn bad_sections_say_what_is_wrong() {
        assert!(parse("--ros-args -p novalue")
            .unwrap_err()
            .contains("NAME:=VALUE"));
        assert!(parse("--ros-args --params-file")
            .unwrap_err()
            .contains("needs a value"));
        assert!(parse("--ros-args -r __node:=9lives")
            .unwrap_err()
            .contains("node name"));
        assert!(parse("--ros-args --frobnicate")
            .unwrap_err()
            .contains("unknown argument"));
    }
}
