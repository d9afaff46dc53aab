//! `drill_sim sweep`: the 18 cases of thesis Table 4.4 in one batch, the same CSV for any --jobs.

use assert_cmd::Command;
use std::path::{Path, PathBuf};

fn repo(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(path)
}

/// A shortened sweep (16 s per case, brake at 2 s) into `out`; returns the CSV text.
fn sweep(out: &Path, jobs: &str) -> String {
    Command::cargo_bin("drill_sim")
        .unwrap()
        .args(["sweep", "--params"])
        .arg(repo("params/lab_rig.yaml"))
        .args(["--duration", "16", "--brake-at", "2", "--ramp-time", "7"])
        .args(["--window-from", "10", "--jobs", jobs, "--out"])
        .arg(out)
        .assert()
        .success();
    std::fs::read_to_string(out.join("sweep_lab_rig_open_loop.csv")).unwrap()
}

#[test]
fn sweeps_six_speeds_by_three_brake_modes_the_same_with_any_jobs() {
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let one = sweep(a.path(), "1");
    assert_eq!(one, sweep(b.path(), "2"), "the CSV depends on --jobs");

    let mut lines = one.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 18);
    let rpms = [47.0, 100.0, 170.0, 216.0, 260.0, 340.0];
    for (i, row) in rows.iter().enumerate() {
        let rpm: f64 = row[col("rpm")].parse().unwrap();
        assert_eq!(rpm, rpms[i / 3]);
        assert_eq!(row[col("brake")], ["none", "sudden", "ramp"][i % 3]);
        let setpoint: f64 = row[col("setpoint")].parse().unwrap();
        assert!((setpoint - rpm * std::f64::consts::PI / 30.0).abs() < 1e-12);
        assert_eq!(row[col("window_from")], "10");
    }
    // Open loop: unbraked, the bit turns at the setpoint; the brake slows it, and once the ramp
    // is over (at 9 s, before the window) the sudden and ramped cases run alike.
    let mean = |r: &Vec<&str>| r[col("omega_mean")].parse::<f64>().unwrap();
    for case in rows.chunks(3) {
        let setpoint: f64 = case[0][col("setpoint")].parse().unwrap();
        assert!(
            (mean(&case[0]) - setpoint).abs() < 0.01 * setpoint,
            "{case:?}"
        );
        assert!(mean(&case[1]) < setpoint - 0.5, "{case:?}");
        assert!(
            (mean(&case[1]) - mean(&case[2])).abs() < 0.01 * setpoint,
            "{case:?}"
        );
    }
}

#[test]
fn refuses_a_window_after_the_run_and_a_brake_over_the_actuator_limit() {
    let dir = tempfile::tempdir().unwrap();
    for (flag, value, needle) in [
        ("--window-from", "70", "--window-from"),
        ("--brake-force", "50", "brake.max_force"),
    ] {
        let out = Command::cargo_bin("drill_sim")
            .unwrap()
            .args(["sweep", "--params"])
            .arg(repo("params/lab_rig.yaml"))
            .args([flag, value, "--out"])
            .arg(dir.path())
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{flag} {value}");
        assert!(String::from_utf8_lossy(&out.stderr).contains(needle));
    }
}
