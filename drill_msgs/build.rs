//! Generates the Rust types from msg/, srv/ and deps/ (and, for the
//! integration tests only, from tests/msg and tests/srv) into OUT_DIR.

use std::path::{Path, PathBuf};

use drill_msgs_codegen::rust_gen::{generate_messages, generate_services};
use drill_msgs_codegen::{Error, Registry, RustOptions};

/// The standard packages whose field-only definitions live in deps/.
const DEP_PACKAGES: &[&str] = &[
    "builtin_interfaces",
    "std_msgs",
    "sensor_msgs",
    "rosgraph_msgs",
    "service_msgs",
];

fn main() {
    if let Err(e) = run() {
        // Cargo prints a failed build script's stderr; the line is already
        // in file:line form.
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

fn watch(path: &Path) {
    println!("cargo:rerun-if-changed={}", path.display());
}

fn load(reg: &mut Registry, package: &str, dir: &Path) -> Result<(), Error> {
    // Directories are watched too, so that added files trigger a rebuild.
    for sub in ["msg", "srv"] {
        let d = dir.join(sub);
        if d.exists() {
            watch(&d);
        }
    }
    for file in reg.load_package_dir(package, dir)? {
        watch(&file);
    }
    Ok(())
}

fn write(out_dir: &Path, name: &str, code: &str) -> Result<(), Error> {
    let path = out_dir.join(name);
    std::fs::write(&path, code)
        .map_err(|e| Error::new(path.display().to_string(), 0, e.to_string()))
}

fn run() -> Result<(), Error> {
    let out_dir = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    // Build scripts run in the package directory; relative paths keep the
    // error messages short (msg/TorqueOnBit.msg:7: ...).
    let here = Path::new("");
    watch(Path::new("deps"));

    let mut reg = Registry::new();
    load(&mut reg, "drill_msgs", here)?;
    for pkg in DEP_PACKAGES {
        load(&mut reg, pkg, &Path::new("deps").join(pkg))?;
    }
    reg.validate()?;

    let opts = RustOptions::new("crate").with_package("drill_msgs", "crate");
    write(
        &out_dir,
        "drill_msgs_msg.rs",
        &generate_messages(&reg, "drill_msgs", &opts)?,
    )?;
    write(
        &out_dir,
        "drill_msgs_srv.rs",
        &generate_services(&reg, "drill_msgs", &opts)?,
    )?;
    for pkg in DEP_PACKAGES {
        write(
            &out_dir,
            &format!("{pkg}_msg.rs"),
            &generate_messages(&reg, pkg, &opts)?,
        )?;
    }

    // Test-only types see drill_msgs from outside, as a user crate would.
    let mut test_reg = reg.clone();
    load(&mut test_reg, "drill_test_msgs", Path::new("tests"))?;
    test_reg.validate()?;
    let test_opts = RustOptions::new("::drill_msgs")
        .with_package("drill_msgs", "::drill_msgs")
        .with_package("drill_test_msgs", "crate::drill_test_msgs");
    write(
        &out_dir,
        "drill_test_msgs_msg.rs",
        &generate_messages(&test_reg, "drill_test_msgs", &test_opts)?,
    )?;
    write(
        &out_dir,
        "drill_test_msgs_srv.rs",
        &generate_services(&test_reg, "drill_test_msgs", &test_opts)?,
    )?;
    Ok(())
}
