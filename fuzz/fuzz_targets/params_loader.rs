//! The params-file loader (drill_core/src/params/file.rs), as `drill_sim` and the nodes use it.
//!
//! Arbitrary text is applied to the plant's and the controller's full parameter sets, the way
//! `Model::load` does (the controller with a namespace, to exercise section matching). The
//! loader must return `Ok` or an error naming a line of the input (the line of the key it is
//! about, where it is about one); the only errors without a line are "top level must be a
//! mapping" (nothing to point at) and the cross-parameter checks (several lines at once). A file it accepts must build the plant and the
//! control loop without panicking: validation is what keeps them out of `unreachable!`.

#![no_main]

use std::path::Path;

use drill_core::control::{ControlStack, ControllerParams};
use drill_core::model::{DrillString, PlantParams};
use drill_core::params::{apply_text, parse_entries, ParamsFileError};
use drill_core::nodes::{controller as controller_node, plant as plant_node};
use libfuzzer_sys::fuzz_target;

const FILE: &str = "fuzz.yaml";
const TOP_LEVEL: &str = "top level must be a mapping of node names";

/// What the line of an error of the loader itself (not of the YAML scanner) must spell: the
/// first word of some part of the dotted parameter name (nested maps put each part on a line
/// of its own, a multi-line `? ` key starts on the line named), of the node name or of the
/// stray key. `None` for other errors, and for array elements, which are reported on their
/// own line.
fn named_words(message: &str) -> Option<Vec<&str>> {
    let (rest, dotted) = [
        ("unknown parameter '", true),
        ("node '", false),
        ("unexpected key '", false),
        ("'", true),
    ]
    .iter()
    .find_map(|(p, dotted)| Some((message.strip_prefix(p)?, *dotted)))?;
    if message.contains("array elements") {
        return None;
    }
    let name = &rest[..rest.find('\'')?];
    let parts: Vec<&str> = if dotted {
        name.split('.').collect()
    } else {
        vec![name]
    };
    Some(
        parts
            .iter()
            .map(|p| p.split_whitespace().next().unwrap_or(""))
            .collect(),
    )
}

fuzz_target!(|data: &[u8]| {
    // The loader reads files with read_to_string: non-UTF-8 is an I/O error before parsing.
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    // The lines as YAML numbers them (a lone CR ends one too); a final line break does not
    // start another line.
    let yaml_text = text.replace("\r\n", "\n").replace('\r', "\n");
    let lines: Vec<&str> = yaml_text.lines().collect();
    let n_lines = lines.len();
    let path = Path::new(FILE);
    let mut plant = plant_node::param_set();
    let mut controller = controller_node::param_set();
    let results = [
        apply_text(&mut plant, text, path, "drill_plant", ""),
        apply_text(&mut controller, text, path, "drill_controller", "/drill"),
    ];
    for r in &results {
        match r {
            Ok(()) => {}
            Err(ParamsFileError::At {
                path: p,
                line,
                message,
            }) => {
                assert_eq!(p, path);
                assert!(
                    (1..=n_lines).contains(line),
                    "line {line} of {n_lines}: {message}"
                );
                // And the right line: one that spells the name the error is about (quoted
                // keys may spell it with escapes).
                if let Some(words) = named_words(message) {
                    let on_line = lines[line - 1];
                    assert!(
                        words.iter().any(|w| on_line.contains(w))
                            || on_line.contains(['"', '\\', '\'']),
                        "line {line} does not mention {words:?}: {message}\n{on_line}"
                    );
                }
            }
            Err(ParamsFileError::Whole { path: p, message }) => {
                assert_eq!(p, path);
                match parse_entries(text) {
                    // The text parsed, so this is a cross-check of the set.
                    Ok(_) => {}
                    Err((None, m)) => assert_eq!(m, TOP_LEVEL, "error without a line"),
                    Err((Some(_), m)) => panic!("line lost on the way: {m} / {message}"),
                }
            }
            Err(e @ ParamsFileError::Io { .. }) => panic!("I/O error without I/O: {e}"),
        }
    }
    if results.iter().any(Result::is_ok) {
        // YAML's scanner stops at a NUL; a file holding one must not load up to it.
        assert!(!text.contains('\0'), "text with a NUL accepted");
    }
    if results.iter().all(Result::is_ok) {
        let plant = DrillString::new(&PlantParams::from_set(&plant));
        let _ = ControlStack::new(&ControllerParams::from_set(&controller), &plant);
    }
});
