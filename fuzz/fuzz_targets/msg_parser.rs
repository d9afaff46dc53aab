//! The .msg/.srv parser and what the build script does with its output.
//!
//! Arbitrary text is parsed as a message and as a service of the package `fuzz_msgs`. The
//! parser must return `Ok` or an `Err` that names the file and a line of the input (line 0
//! only for "no `---` separator", the one whole-file error). Whatever parses is then, as in
//! drill_msgs/build.rs, registered beside the real drill_msgs and deps/ interfaces, validated
//! (again `Ok` or file:line) and, if valid, hashed and turned into Rust source (`Ok`, or
//! file:line for what the generator cannot express, such as wstring). Nothing may panic.

#![no_main]

use std::sync::OnceLock;

use drill_msgs_codegen::rust_gen::{generate_messages, generate_services};
use drill_msgs_codegen::{parse, Error, Registry, RustOptions};
use libfuzzer_sys::fuzz_target;

const PKG: &str = "fuzz_msgs";
const MSG_FILE: &str = "fuzz_msgs/msg/Fuzz.msg";
const SRV_FILE: &str = "fuzz_msgs/srv/Fuzz.srv";

macro_rules! real {
    ($pkg:literal, $kind:literal, $name:literal) => {
        (
            $pkg,
            $kind,
            $name,
            include_str!(concat!("../../drill_msgs/", $kind, "/", $name, ".", $kind)),
        )
    };
    (dep $pkg:literal, $name:literal) => {
        (
            $pkg,
            "msg",
            $name,
            include_str!(concat!(
                "../../drill_msgs/deps/",
                $pkg,
                "/msg/",
                $name,
                ".msg"
            )),
        )
    };
}

/// The interfaces build.rs loads, so fuzzed files can refer to them.
const REAL: &[(&str, &str, &str, &str)] = &[
    real!(dep "builtin_interfaces", "Duration"),
    real!(dep "builtin_interfaces", "Time"),
    real!(dep "rosgraph_msgs", "Clock"),
    real!(dep "sensor_msgs", "JointState"),
    real!(dep "service_msgs", "ServiceEventInfo"),
    real!(dep "std_msgs", "Float64"),
    real!(dep "std_msgs", "Header"),
    real!(dep "std_msgs", "String"),
    real!("drill_msgs", "msg", "SafetyState"),
    real!("drill_msgs", "msg", "Spectrum"),
    real!("drill_msgs", "msg", "StringTorsion"),
    real!("drill_msgs", "msg", "TorqueOnBit"),
    real!("drill_msgs", "srv", "ResetTrip"),
    real!("drill_msgs", "srv", "TriggerBrake"),
];

fn base_registry() -> &'static Registry {
    static REG: OnceLock<Registry> = OnceLock::new();
    REG.get_or_init(|| {
        let mut reg = Registry::new();
        for (pkg, kind, name, text) in REAL {
            let file = format!("{pkg}/{kind}/{name}.{kind}");
            let r = if *kind == "msg" {
                reg.add_message_text(pkg, name, &file, text)
            } else {
                reg.add_service_text(pkg, name, &file, text)
            };
            r.unwrap_or_else(|e| panic!("real interface does not parse: {e}"));
        }
        reg.validate().expect("real interfaces validate");
        reg
    })
}

/// An error must name `file` and a line of the input that holds something besides a comment
/// (every error concerns a field, a constant or a `---`), or line 0 where `whole_file_ok`.
fn check_error(e: &Error, file: &str, text: &str, whole_file_ok: bool) {
    assert_eq!(e.file, file, "error names another file: {e}");
    if e.line == 0 {
        assert!(whole_file_ok, "error without a line: {e}");
        return;
    }
    let n_lines = text.lines().count();
    assert!(
        e.line <= n_lines,
        "line {} beyond the input's {n_lines}: {e}",
        e.line
    );
    let line = text.lines().nth(e.line - 1).unwrap_or("");
    let content = line.split('#').next().unwrap_or("");
    assert!(
        !content.trim().is_empty(),
        "error on a line without content: {e}\n{line:?}"
    );
}

fn check_lines(spec: &drill_msgs_codegen::MessageSpec, n_lines: usize) {
    for line in spec
        .fields
        .iter()
        .map(|f| f.line)
        .chain(spec.constants.iter().map(|c| c.line))
    {
        assert!(
            (1..=n_lines).contains(&line),
            "element on line {line} of {n_lines}"
        );
    }
}

fuzz_target!(|data: &[u8]| {
    // build.rs reads files with read_to_string, so non-UTF-8 never reaches the parser; the
    // lossy conversion still lets byte-level mutations through as U+FFFD.
    let text = String::from_utf8_lossy(data);
    // The lines an editor shows: a final line break does not start another line.
    let n_lines = text.lines().count();
    let opts = RustOptions::new("crate");

    match parse::parse_message(PKG, "Fuzz", MSG_FILE, &text) {
        Err(e) => check_error(&e, MSG_FILE, &text, false),
        Ok(spec) => {
            check_lines(&spec, n_lines);
            let mut reg = base_registry().clone();
            reg.add_message(spec).expect("a new name cannot clash");
            match reg.validate() {
                Err(e) => check_error(&e, MSG_FILE, &text, false),
                Ok(()) => {
                    // The generator refuses what it cannot express (wstring), by line.
                    if let Err(e) = generate_messages(&reg, PKG, &opts) {
                        check_error(&e, MSG_FILE, &text, false);
                    }
                }
            }
        }
    }

    match parse::parse_service(PKG, "Fuzz", SRV_FILE, &text) {
        Err(e) => {
            // Line 0 is allowed for the one whole-file error only.
            let whole = e.message.contains("needs a '---' line");
            check_error(&e, SRV_FILE, &text, whole)
        }
        Ok(srv) => {
            check_lines(&srv.request, n_lines);
            check_lines(&srv.response, n_lines);
            let mut reg = base_registry().clone();
            reg.add_service(srv).expect("a new name cannot clash");
            match reg.validate() {
                Err(e) => check_error(&e, SRV_FILE, &text, false),
                Ok(()) => {
                    // The generator refuses what it cannot express (wstring), by line.
                    if let Err(e) = generate_services(&reg, PKG, &opts) {
                        check_error(&e, SRV_FILE, &text, false);
                    }
                }
            }
        }
    }
});
