//! Loader for ROS 2 params files (`--ros-args --params-file FILE`).
//!
//! The layout is the one rcl reads:
//!
//! ```yaml
//! drill_plant:            # node name, or /** for every node, or /ns/node
//!   ros__parameters:
//!     top_drive.inertia: 79.0
//!     bit:                # nested maps flatten to dotted names (bit.radius)
//!       radius: 0.155575
//! ```
//!
//! Hand-rolled on top of `marked-yaml` rather than serde because every error must name the line
//! it comes from, including range errors found after parsing.

use super::set::{ParamError, ParamSet};
use super::spec::Value;
use marked_yaml::{Node, Span};
use std::borrow::Cow;
use std::path::{Path, PathBuf};
use thiserror::Error;

#[derive(Debug, Error)]
pub enum ParamsFileError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}:{line}: {message}")]
    At {
        path: PathBuf,
        line: usize,
        message: String,
    },
    #[error("{path}: {message}")]
    Whole { path: PathBuf, message: String },
}

/// One `name: value` entry of a params file with the line it was written on.
#[derive(Debug, Clone, PartialEq)]
pub struct Entry {
    pub node: String,
    pub name: String,
    pub value: Value,
    pub line: usize,
}

/// Reads every parameter entry of every node section in the file.
pub fn read_entries(path: &Path) -> Result<Vec<Entry>, ParamsFileError> {
    let text = std::fs::read_to_string(path).map_err(|source| ParamsFileError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    entries_of_text(&text, path)
}

/// [`read_entries`] on text already read; `path` only names the file in errors.
fn entries_of_text(text: &str, path: &Path) -> Result<Vec<Entry>, ParamsFileError> {
    parse_entries(text).map_err(|(line, message)| match line {
        Some(line) => ParamsFileError::At {
            path: path.to_path_buf(),
            line,
            message,
        },
        None => ParamsFileError::Whole {
            path: path.to_path_buf(),
            message,
        },
    })
}

fn line_of(span: &Span) -> Option<usize> {
    span.start().map(|m| m.line())
}

/// Parses params-file text; errors carry the 1-based line where known.
pub fn parse_entries(text: &str) -> Result<Vec<Entry>, (Option<usize>, String)> {
    // Every line reported stays within the file: see `within_text`. An empty node (a `? `
    // key, a `name:` with nothing after it) has a span that starts at the next token, which
    // may be past the end (found by the fuzz target params_loader).
    match entries_of(text) {
        Ok(mut entries) => {
            for e in &mut entries {
                e.line = within_text(e.line, text);
            }
            Ok(entries)
        }
        Err((line, message)) => Err((line.map(|l| within_text(l, text)), message)),
    }
}

fn entries_of(text: &str) -> Result<Vec<Entry>, (Option<usize>, String)> {
    // The YAML scanner takes a NUL for the end of the input and silently ignores the rest of
    // the file (YAML does not allow the character at all); refuse it where it is.
    if let Some(pos) = text.find('\0') {
        let line =
            yaml_lines(&text[..pos]).len() + usize::from(text[..pos].ends_with(['\n', '\r']));
        return Err((
            Some(line.max(1)),
            "NUL character: a params file is text, and YAML would stop reading here".to_string(),
        ));
    }
    let options = marked_yaml::LoaderOptions::default().error_on_duplicate_keys(true);
    let root = marked_yaml::parse_yaml_with_options(0, text, options).map_err(|e| {
        let msg = e.to_string();
        (yaml_error_line(&e), msg)
    })?;
    let root = root.as_mapping().ok_or((
        None,
        "top level must be a mapping of node names".to_string(),
    ))?;
    let mut out = Vec::new();
    for (node_name, section) in root.iter() {
        let line = line_of(node_name.span());
        let section = section.as_mapping().ok_or((
            line,
            format!(
                "node '{}' must map to 'ros__parameters:'",
                node_name.as_str()
            ),
        ))?;
        let params = section.get_node("ros__parameters").ok_or((
            line,
            format!(
                "node '{}' has no 'ros__parameters:' key",
                node_name.as_str()
            ),
        ))?;
        for (key, _) in section.iter() {
            if key.as_str() != "ros__parameters" {
                return Err((
                    line_of(key.span()),
                    format!("unexpected key '{}' beside ros__parameters", key.as_str()),
                ));
            }
        }
        let params_line = section
            .iter()
            .find(|(k, _)| k.as_str() == "ros__parameters")
            .and_then(|(k, _)| line_of(k.span()));
        flatten(node_name.as_str(), "", params, params_line, &mut out)?;
    }
    Ok(out)
}

/// The YAML scanner reports what it finds unfinished at the end of the input (an open `[`, a
/// key without `:`) at the position after the last line break, which it adds when the file
/// ends without one, and an empty node at the end has its span there too: a line past the end
/// of the file (found by the fuzz target params_loader). Such a line becomes the last line
/// with content, where the unfinished construct ends.
fn within_text(line: usize, text: &str) -> usize {
    let lines = yaml_lines(text);
    if line <= lines.len() {
        return line;
    }
    lines
        .iter()
        .rposition(|l| !l.trim().is_empty())
        .map_or(1, |i| i + 1)
}

/// The lines of `text` as YAML counts them: `\n`, `\r\n` and a lone `\r` each end one (a lone
/// `\r` does not for `str::lines`), and a final line break starts no further line.
fn yaml_lines(text: &str) -> Vec<&str> {
    let bytes = text.as_bytes();
    let (mut lines, mut start, mut i) = (Vec::new(), 0, 0);
    while i < bytes.len() {
        if bytes[i] == b'\n' || bytes[i] == b'\r' {
            lines.push(&text[start..i]);
            if bytes[i] == b'\r' && bytes.get(i + 1) == Some(&b'\n') {
                i += 1;
            }
            start = i + 1;
        }
        i += 1;
    }
    if start < bytes.len() {
        lines.push(&text[start..]);
    }
    lines
}

fn yaml_error_line(e: &marked_yaml::LoadError) -> Option<usize> {
    use marked_yaml::LoadError as E;
    match e {
        E::TopLevelMustBeMapping(m)
        | E::TopLevelMustBeSequence(m)
        | E::UnexpectedAnchor(m)
        | E::MappingKeyMustBeScalar(m)
        | E::UnexpectedTag(m)
        | E::ScanError(m, _) => Some(m.line()),
        E::DuplicateKey(inner) => line_of(inner.key.span()),
    }
}

/// Flattens `value` into entries named `prefix...`. `key_line` is the line of the key that
/// holds `value`: each entry is reported there, because an empty value (`name:` followed by
/// nothing or a comment) is a node whose span starts at the next token, possibly on a later
/// line or past the end of the file (found by the fuzz target params_loader).
fn flatten(
    node: &str,
    prefix: &str,
    value: &Node,
    key_line: Option<usize>,
    out: &mut Vec<Entry>,
) -> Result<(), (Option<usize>, String)> {
    match value {
        Node::Mapping(map) => {
            for (k, v) in map.iter() {
                let name = if prefix.is_empty() {
                    k.as_str().to_string()
                } else {
                    format!("{prefix}.{}", k.as_str())
                };
                flatten(node, &name, v, line_of(k.span()), out)?;
            }
            Ok(())
        }
        Node::Scalar(s) => {
            out.push(Entry {
                node: node.to_string(),
                name: prefix.to_string(),
                value: parse_scalar(s.as_str()),
                line: key_line.or(line_of(value.span())).unwrap_or(0),
            });
            Ok(())
        }
        Node::Sequence(seq) => {
            let mut items = Vec::with_capacity(seq.len());
            for item in seq.iter() {
                // An empty item has the same problem as an empty value.
                let empty = item.as_scalar().is_some_and(|s| s.as_str().is_empty());
                let line = if empty { None } else { line_of(item.span()) }.or(key_line);
                let x = match item.as_scalar().map(|s| parse_scalar(s.as_str())) {
                    Some(Value::Double(x)) => x,
                    Some(Value::Integer(i)) => i as f64,
                    _ => return Err((line, format!("'{prefix}': array elements must be numbers"))),
                };
                items.push(x);
            }
            out.push(Entry {
                node: node.to_string(),
                name: prefix.to_string(),
                value: Value::DoubleArray(Cow::Owned(items)),
                line: key_line.or(line_of(value.span())).unwrap_or(0),
            });
            Ok(())
        }
    }
}

/// Types a command-line value like a YAML one: `[1, 2.5]` is a double array, else as
/// [`parse_scalar`]; a malformed array is an error.
pub fn parse_value(s: &str) -> Result<Value, String> {
    let t = s.trim();
    if let Some(inner) = t.strip_prefix('[').and_then(|r| r.strip_suffix(']')) {
        let items = inner
            .split(',')
            .map(str::trim)
            .filter(|x| !x.is_empty())
            .map(|x| {
                x.parse::<f64>()
                    .map_err(|_| format!("array element '{x}' is not a number"))
            })
            .collect::<Result<Vec<f64>, String>>()?;
        return Ok(Value::DoubleArray(Cow::Owned(items)));
    }
    Ok(parse_scalar(t))
}

/// Types a YAML scalar the way rcl's params parser does: bool, integer, double, else string.
pub fn parse_scalar(s: &str) -> Value {
    match s {
        "true" | "True" | "TRUE" => return Value::Bool(true),
        "false" | "False" | "FALSE" => return Value::Bool(false),
        _ => {}
    }
    if let Ok(i) = s.parse::<i64>() {
        return Value::Integer(i);
    }
    if let Ok(x) = s.parse::<f64>() {
        return Value::Double(x);
    }
    Value::Str(Cow::Owned(s.to_string()))
}

/// Whether a section named `section` applies to the node `node_name` (with namespace `ns`).
pub fn section_matches(section: &str, node_name: &str, ns: &str) -> bool {
    if section == "/**" || section == node_name {
        return true;
    }
    let fq = if ns.is_empty() || ns == "/" {
        format!("/{node_name}")
    } else {
        format!("{}/{node_name}", ns.trim_end_matches('/'))
    };
    section == fq || section == format!("/**/{node_name}")
}

/// Applies the file's sections for `node_name` to `set`, all or nothing.
///
/// Names in the node's own section must be declared (a typo is an error naming its line);
/// wildcard sections (`/**`) are shared by every node, so each node takes only the names it
/// declares from them.
pub fn apply_file(
    set: &mut ParamSet,
    path: &Path,
    node_name: &str,
    ns: &str,
) -> Result<(), ParamsFileError> {
    let text = std::fs::read_to_string(path).map_err(|source| ParamsFileError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    apply_text(set, &text, path, node_name, ns)
}

/// [`apply_file`] on the file's text, read by the caller; `path` only names it in errors.
/// The in-memory entry point of the loader, for the fuzz target `params_loader` (fuzz/).
pub fn apply_text(
    set: &mut ParamSet,
    text: &str,
    path: &Path,
    node_name: &str,
    ns: &str,
) -> Result<(), ParamsFileError> {
    let entries = entries_of_text(text, path)?;
    let at = |line: usize, message: String| ParamsFileError::At {
        path: path.to_path_buf(),
        line,
        message,
    };
    let mut changes = Vec::new();
    for e in entries
        .iter()
        .filter(|e| section_matches(&e.node, node_name, ns))
    {
        let shared = e.node.starts_with("/**") && e.node != format!("/**/{node_name}");
        match set.validated(&e.name, e.value.clone()) {
            Ok((name, value)) => changes.push((name.to_string(), value)),
            Err(ParamError::Unknown(_)) if shared => {}
            Err(ParamError::Unknown(n)) => {
                return Err(at(
                    e.line,
                    format!(
                        "unknown parameter '{n}' for node '{node_name}' (see `drill_sim params`)"
                    ),
                ))
            }
            Err(ParamError::Invalid(m)) => return Err(at(e.line, m)),
        }
    }
    set.set_many(&changes).map_err(|e| ParamsFileError::Whole {
        path: path.to_path_buf(),
        message: e.to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nested_and_dotted_names_flatten_alike() {
        let text = "drill_plant:\n  ros__parameters:\n    bit:\n      radius: 0.1\n    top_drive.inertia: 79\n    sim.integrator: rk4\n";
        let e = parse_entries(text).unwrap();
        assert_eq!(e[0].name, "bit.radius");
        assert_eq!(e[0].value, Value::Double(0.1));
        assert_eq!(e[0].line, 4);
        assert_eq!(e[1].name, "top_drive.inertia");
        assert_eq!(e[1].value, Value::Integer(79));
        assert_eq!(e[2].value, Value::Str("rk4".into()));
    }

    #[test]
    fn sequences_are_double_arrays() {
        let text = "c:\n  ros__parameters:\n    schedule.kp: [1, 2.5, 3e2]\n    bad: [1, x]\n";
        let (line, msg) = parse_entries(text).unwrap_err();
        assert_eq!(line, Some(4), "{msg}");
        let e = parse_entries("c:\n  ros__parameters:\n    kp: [1, 2.5]\n").unwrap();
        assert_eq!(e[0].value, Value::DoubleArray(vec![1.0, 2.5].into()));
    }

    #[test]
    fn missing_ros_parameters_is_reported_with_line() {
        let text = "\ndrill_plant:\n  params:\n    a: 1\n";
        let (line, msg) = parse_entries(text).unwrap_err();
        assert_eq!(line, Some(2));
        assert!(msg.contains("ros__parameters"), "{msg}");
    }

    #[test]
    fn duplicate_keys_are_refused_at_the_second_line() {
        let text = "drill_plant:\n  ros__parameters:\n    bit.radius: 0.1\n    bit.radius: 0.2\n";
        let (line, msg) = parse_entries(text).unwrap_err();
        assert_eq!(line, Some(4), "{msg}");
    }

    #[test]
    fn errors_at_the_end_of_the_input_name_a_line_with_content() {
        // Regression (fuzz target params_loader): these were reported one line past the end.
        for (text, last) in [
            ("a:\n  ros__parameters:\n    x: 1\n    y", 4),
            ("a:\n  ros__parameters:\n    x: 1\n    y\n", 4),
            ("a: [1", 1),
            ("a: [1\n\n", 1),
            // A lone CR ends a line for YAML (and its line numbers) too.
            ("a: 1\rb: [1", 2),
            ("a: 1\r\nb: [1\r\n", 2),
        ] {
            let (line, msg) = parse_entries(text).unwrap_err();
            assert_eq!(line, Some(last), "{text:?}: {msg}");
        }
    }

    #[test]
    fn empty_values_are_reported_on_their_key_line() {
        // Regression (fuzz target params_loader): an empty value took the line of the next
        // token, here line 5 of a 4-line file, and the next key's line in the middle of one.
        let e = parse_entries("a:\n  ros__parameters:\n    x: 1\n    y: # none\n").unwrap();
        assert_eq!((e[1].name.as_str(), e[1].line), ("y", 4));
        let e = parse_entries("a:\n  ros__parameters:\n    y:\n\n    x: 1\n").unwrap();
        assert_eq!((e[0].name.as_str(), e[0].line), ("y", 3));
        let (line, _) = parse_entries("a:\n  ros__parameters:\n    k:\n      -\n").unwrap_err();
        assert_eq!(line, Some(3));
    }

    #[test]
    fn an_empty_key_at_the_end_names_a_line_of_the_file() {
        // Regression (fuzz target params_loader): reported on line 2 of a 1-line file.
        let (line, msg) = parse_entries("? ").unwrap_err();
        assert_eq!(line, Some(1), "{msg}");
        let e = parse_entries("a:\n  ros__parameters:\n    ? ").unwrap();
        assert!((1..=3).contains(&e[0].line), "{e:?}");
    }

    #[test]
    fn a_nul_character_is_refused_not_taken_for_the_end() {
        // The YAML scanner stopped at the NUL and accepted the file up to it.
        for (text, line) in [
            ("a:\n  ros__parameters:\n    x: 1\n\0    y: [\n", 4),
            ("a:\n  ros__parameters:\n    x: 1\0\n", 3),
            ("\0", 1),
        ] {
            let (l, msg) = parse_entries(text).unwrap_err();
            assert_eq!(l, Some(line), "{text:?}: {msg}");
            assert!(msg.contains("NUL"), "{msg}");
        }
    }

    #[test]
    fn section_matching_follows_rcl() {
        assert!(section_matches("/**", "drill_plant", ""));
        assert!(section_matches("drill_plant", "drill_plant", "/drill"));
        assert!(section_matches(
            "/drill/drill_plant",
            "drill_plant",
            "/drill"
        ));
        assert!(!section_matches("drill_controller", "drill_plant", ""));
    }
}
