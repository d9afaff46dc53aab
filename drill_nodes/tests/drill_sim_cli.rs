//! `drill_sim` as a user runs it: the fixed interface of `run`, and errors that name the flag
//! or the line and exit with status 2.

use assert_cmd::Command;
use std::path::PathBuf;

fn repo(path: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join(path)
}

fn drill_sim() -> Command {
    Command::cargo_bin("drill_sim").unwrap()
}

/// `drill_sim run` on the field set, open loop at 6 rad/s: the thesis's Fig. 3.13 run.
fn field_open_loop_at_6() -> Command {
    let mut cmd = drill_sim();
    cmd.args(["run", "--params"])
        .arg(repo("params/field.yaml"))
        .args(["--controller", "open_loop", "--setpoint", "6"]);
    cmd
}

#[test]
fn run_writes_the_documented_csv_columns_in_si_units() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("run.csv");
    field_open_loop_at_6()
        .args(["--mu", "0.4"])
        .args(["--load-at", "2", "--duration", "5", "--dt", "0.01", "--csv"])
        .arg(&csv)
        .assert()
        .success();
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(
        &header[..7],
        &[
            "t",
            "omega_top",
            "omega_bit",
            "twist",
            "tob",
            "motor_torque",
            "wob"
        ]
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|c| c.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 501, "0..5 s at 0.01 s inclusive");
    let last = rows.last().unwrap();
    assert!((last[0] - 5.0).abs() < 1e-9);
    // WOB switches from 0 to Table 3.1's value at the load time.
    assert_eq!(rows[199][6], 0.0);
    assert_eq!(rows[200][6], 97347.0);
    // twist = theta_bit - theta_top
    let (twist, th_top, th_bit) = (last[3], last[8], last[9]);
    assert!((twist - (th_bit - th_top)).abs() < 1e-9);
}

/// `--param sensors.sample_rate=30` puts the rig's measurement chain in front of the
/// controller: the measured columns follow at the end of the header, read whole encoder counts
/// (Δθ/Ts of a 2048-count encoder at 30 Hz is a multiple of 2π/2048 × 30 before the FIR), and
/// hold between polls; without it they are the true speeds.
#[test]
fn the_measured_columns_come_through_the_chain_when_sensors_are_on() {
    let read = |extra: &[&str]| -> (Vec<String>, Vec<Vec<f64>>) {
        let out = drill_sim()
            .args(["run", "--params"])
            .arg(repo("params/lab_rig.yaml"))
            .args([
                "--controller",
                "open_loop",
                "--setpoint",
                "10.472",
                "--duration",
                "3",
            ])
            .args(extra)
            .args(["--csv", "-"])
            .assert()
            .success();
        let text = String::from_utf8_lossy(&out.get_output().stdout).to_string();
        let mut lines = text.lines();
        let header = lines.next().unwrap().split(',').map(String::from).collect();
        let rows = lines
            .map(|l| l.split(',').map(|c| c.parse().unwrap()).collect())
            .collect();
        (header, rows)
    };
    let (header, ideal) = read(&[]);
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    assert_eq!(
        &header[header.len() - 3..],
        &["omega_top_measured", "omega_bit_measured", "twist_measured"]
    );
    let (wb, wbm) = (col("omega_bit"), col("omega_bit_measured"));
    assert!(ideal.iter().all(|r| r[wb] == r[wbm]));
    let (_, chained) = read(&[
        "--param",
        "sensors.sample_rate=30",
        "--param",
        "sensors.fir_order=0",
    ]);
    let count_speed = std::f64::consts::TAU / 2048.0 * 30.0;
    let late: Vec<&Vec<f64>> = chained.iter().filter(|r| r[0] >= 2.0).collect();
    for r in &late {
        let counts = r[wbm] / count_speed;
        assert!(
            (counts - counts.round()).abs() < 1e-6,
            "t = {}: {} counts",
            r[0],
            counts
        );
    }
    let distinct_times = late.windows(2).filter(|w| w[0][wbm] != w[1][wbm]).count();
    assert!(
        distinct_times <= 30 + 1,
        "changed {distinct_times} times in 1 s at 30 Hz"
    );
    assert!(late.iter().any(|r| r[wb] != r[wbm]));
}

#[test]
fn csv_to_stdout_and_summary_to_stderr() {
    let out = drill_sim()
        .args(["run", "--duration", "1", "--dt", "0.1", "--csv", "-"])
        .assert()
        .success();
    let o = out.get_output();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.starts_with("t,omega_top,omega_bit,twist,tob,motor_torque,wob"));
    assert_eq!(stdout.lines().count(), 12);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains("0.5351 Hz"), "{stderr}");
}

/// The benchmark's form: `--timing --repeat N` simulates N times in one process, says so on its
/// timing line, and writes the very CSV a single run writes (a stiff run with a voltage command,
/// whose NaN torque column the repeats' bit-for-bit check must accept).
#[test]
fn timing_with_repeats_reports_them_and_writes_the_single_runs_csv() {
    let dir = tempfile::tempdir().unwrap();
    let run = |repeat: &str, csv: &std::path::Path| {
        let out = field_open_loop_at_6()
            .args(["--load-at", "2"])
            .args(["--duration", "20", "--dt", "0.01", "--integrator", "rodas4"])
            .args(["--timing", "--repeat", repeat, "--csv"])
            .arg(csv)
            .assert()
            .success();
        let err = String::from_utf8_lossy(&out.get_output().stderr).to_string();
        let line = err
            .lines()
            .find_map(|l| l.strip_prefix("timing: "))
            .unwrap_or_else(|| panic!("no timing line in:\n{err}"))
            .to_string();
        let fields: std::collections::HashMap<String, String> = line
            .split_whitespace()
            .map(|kv| {
                let (k, v) = kv.split_once('=').unwrap();
                (k.to_string(), v.to_string())
            })
            .collect();
        (fields, std::fs::read(csv).unwrap())
    };
    let (one, csv_one) = run("1", &dir.path().join("one.csv"));
    let (four, csv_four) = run("4", &dir.path().join("four.csv"));
    assert_eq!(one["repeats"], "1");
    assert_eq!(four["repeats"], "4");
    for f in [&one, &four] {
        let (best, first): (f64, f64) = (
            f["simulate_wall_s"].parse().unwrap(),
            f["first_wall_s"].parse().unwrap(),
        );
        assert!(best > 0.0 && best <= first, "{f:?}");
    }
    assert_eq!(one["simulate_wall_s"], one["first_wall_s"]);
    assert_eq!(one["rhs_evaluations"], four["rhs_evaluations"]);
    assert!(csv_one == csv_four, "--repeat changed the CSV");
    fails_with(&["run", "--repeat", "0"], "--repeat");
}

fn fails_with(args: &[&str], needle: &str) {
    let out = drill_sim().args(args).assert().code(2);
    let err = String::from_utf8_lossy(&out.get_output().stderr).to_string();
    assert!(
        err.contains(needle),
        "stderr for {args:?} lacks '{needle}':\n{err}"
    );
}

#[test]
fn bad_flags_and_values_exit_2_naming_the_flag() {
    fails_with(&["run", "--bogus"], "--bogus");
    fails_with(&["run", "--mu", "abc"], "--mu");
    fails_with(&["run", "--mu", "-0.1"], "--mu");
    fails_with(&["run", "--duration", "0"], "--duration");
    fails_with(&["run", "--dt", "nan"], "--dt");
    fails_with(&["run", "--controller", "magic"], "--controller");
    fails_with(&["run", "--controller", "magic"], "open_loop");
    fails_with(&["run", "--brake", "1:slam:2"], "--brake");
    fails_with(&["run", "-p", "bit.radius=-1"], "bit.radius");
    fails_with(&["run", "-p", "no.such=1"], "no.such");
    fails_with(&["run", "--integrator", "euler"], "--integrator");
    fails_with(
        &["run", "-p", "brake.runout=0.1", "--integrator", "rodas4"],
        "brake.runout 0.1",
    );
}

#[test]
fn a_malformed_params_file_names_its_line() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("bad.yaml");
    std::fs::write(
        &f,
        "drill_plant:\n  ros__parameters:\n    bit.inertia: 89.0\n    string.stiffness: -3.0\n",
    )
    .unwrap();
    fails_with(
        &["run", "--params", f.to_str().unwrap()],
        &format!("{}:4:", f.display()),
    );
    std::fs::write(
        &f,
        "drill_plant:\n  ros__parameters:\n    bit.inertai: 89.0\n",
    )
    .unwrap();
    fails_with(
        &["run", "--params", f.to_str().unwrap()],
        "bad.yaml:3: unknown parameter 'bit.inertai'",
    );
}

#[test]
fn params_yaml_output_loads_back_unchanged() {
    let dir = tempfile::tempdir().unwrap();
    let out = drill_sim()
        .args(["params", "--format", "yaml", "--params"])
        .arg(repo("params/lab_rig.yaml"))
        .assert()
        .success();
    let yaml = dir.path().join("dump.yaml");
    std::fs::write(&yaml, &out.get_output().stdout).unwrap();
    let again = drill_sim()
        .args(["params", "--format", "yaml", "--params"])
        .arg(&yaml)
        .assert()
        .success();
    assert_eq!(out.get_output().stdout, again.get_output().stdout);
    let text = String::from_utf8_lossy(&out.get_output().stdout);
    assert!(text.contains("top_drive.inertia: 0.004615"), "{text}");
}

/// `--params` twice applies the files in order; a controller that cannot command the drive the
/// files give is refused with both names, before anything runs.
#[test]
fn a_controller_that_cannot_command_the_drive_is_refused() {
    let rig = |controller: &str| {
        let mut cmd = drill_sim();
        cmd.args(["run", "--params"])
            .arg(repo("params/lab_rig.yaml"))
            .arg("--params")
            .arg(repo("params/lab_rig_as_built.yaml"))
            .args([
                "--controller",
                controller,
                "--setpoint",
                "10.472",
                "--duration",
                "2",
            ]);
        cmd
    };
    let out = rig("stiff_pi").assert().code(2).get_output().clone();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("controller.mode 'stiff_pi' cannot command drive.kind 'speed_loop'"),
        "{err}"
    );
    rig("pid_pwm").assert().success();
    // The gain schedule sends a speed reference to a speed-loop drive.
    rig("gain_scheduled").assert().success();
    let out = drill_sim()
        .args(["run", "--params"])
        .arg(repo("params/field.yaml"))
        .args(["--controller", "pid_pwm", "--duration", "2"])
        .assert()
        .code(2)
        .get_output()
        .clone();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("'pid_pwm' cannot command drive.kind 'dc_motor'"),
        "{err}"
    );
}

/// `drill_sim tune` on the speed-loop rig: the search over its own grid, the schedule on bit
/// speed as params file lines, the check with the held-out case marked; flags that belong to
/// the DC-drive design are refused.
#[test]
fn tune_on_the_rig_searches_speeds_and_brakes_and_marks_what_it_held_out() {
    let rig = || {
        let mut cmd = drill_sim();
        cmd.args(["tune", "--params"])
            .arg(repo("params/lab_rig.yaml"))
            .arg("--params")
            .arg(repo("params/lab_rig_as_built.yaml"));
        cmd
    };
    let out = rig()
        .args(["--setpoints", "10,15", "--brake-forces", "0.5,1"])
        .args(["--hold-out", "10:1", "--kp", "0.5,2", "--ki", "0"])
        .args(["--brake-at", "10", "--duration", "24", "--jobs", "1"])
        .assert()
        .success()
        .get_output()
        .clone();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("2 candidate gain sets; held out: 10.0000 rad/s at 1 N"),
        "{text}"
    );
    assert!(
        text.contains("schedule.breakpoints: [10.0000, 15.0000]"),
        "{text}"
    );
    assert!(text.contains("schedule.variable: bit_speed"), "{text}");
    let held: Vec<&str> = text.lines().filter(|l| l.contains(" yes |")).collect();
    assert_eq!(held.len(), 2, "sudden and ramped at 10 rad/s, 1 N:\n{text}");
    assert!(
        held.iter().all(|l| l.trim_start().starts_with("10.0000")),
        "{held:?}"
    );
    // The design at 10 rad/s used its two 0.5 N cases; 15 rad/s all four.
    assert!(
        text.lines()
            .any(|l| l.trim_start().starts_with("10.0000      2 ")),
        "{text}"
    );
    assert!(
        text.lines()
            .any(|l| l.trim_start().starts_with("15.0000      4 ")),
        "{text}"
    );
    let fails = |args: &[&str], needle: &str| {
        let out = rig().args(args).assert().code(2).get_output().clone();
        let err = String::from_utf8_lossy(&out.stderr).to_string();
        assert!(err.contains(needle), "{args:?}: {err}");
    };
    fails(&["--mu", "0.3"], "--mu");
    fails(
        &["--setpoints", "10", "--hold-out", "10:0.5,10:0.75,10:1"],
        "held out",
    );
    fails(&["--hold-out", "10"], "--hold-out 10");
    fails(&["--kp=-1"], "--kp");
}

/// `drill_sim run` on params/aarsnes_shor_well_b.yaml: the distributed string writes the
/// documented columns (the two-DOF run's header, in the same order), off bottom with no
/// current or voltage, and says how it ran: cells, sub-step, × real time.
#[test]
fn the_well_b_file_runs_the_distributed_string_with_the_documented_columns() {
    let out = drill_sim()
        .args(["run", "--params"])
        .arg(repo("params/aarsnes_shor_well_b.yaml"))
        .args(["--setpoint", "4.18879", "--duration", "3", "--csv", "-"])
        .assert()
        .success();
    let o = out.get_output();
    let stdout = String::from_utf8_lossy(&o.stdout);
    let mut lines = stdout.lines();
    let header = lines.next().unwrap();
    assert_eq!(header, drill_core::sim::CSV_HEADER.join(","));
    assert!(header.starts_with("t,omega_top,omega_bit,twist,tob,motor_torque,wob,string_torque"));
    let col = |name: &str| header.split(',').position(|c| c == name).unwrap();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|c| c.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 301, "0..3 s at sim.dt = 10 ms inclusive");
    let last = rows.last().unwrap();
    assert!(
        last[col("omega_top")] > 1.0,
        "the top drive is turning: {last:?}"
    );
    assert!(
        last[col("string_torque")] > 1e3,
        "and winding torque into the string"
    );
    assert!((last[col("twist")] - (last[col("theta_bit")] - last[col("theta_top")])).abs() < 1e-12);
    assert_eq!(last[col("tob")], 0.0);
    assert!(last[col("current")].is_nan() && last[col("voltage")].is_nan());
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("pid_motor controller on the distributed string")
            && stderr.contains("1000 cells")
            && stderr.contains("12 per 0.01 s period")
            && stderr.contains("x real time"),
        "{stderr}"
    );
}

/// Bad distributed input exits 2 naming the parameter, from `-p` and from a params file, and
/// so do flags the distributed string cannot take.
#[test]
fn bad_distributed_params_exit_2_naming_the_parameter() {
    let well_b = repo("params/aarsnes_shor_well_b.yaml");
    let well_b = well_b.to_str().unwrap();
    let run = [
        "run",
        "--params",
        well_b,
        "--setpoint",
        "4.18879",
        "--duration",
        "1",
    ];
    fn with<'a>(run: &[&'a str], extra: &[&'a str]) -> Vec<&'a str> {
        [run, extra].concat()
    }
    fails_with(
        &with(&run, &["-p", "distributed.section_area=[0.005]"]),
        "distributed.section_area has 1 values",
    );
    fails_with(
        &with(&run, &["-p", "distributed.cells=0"]),
        "distributed.cells",
    );
    fails_with(
        &with(
            &run,
            &["-p", "distributed.survey_md=[0.0, 500.0, 500.0, 4000.0]"],
        ),
        "distributed.survey_md",
    );
    fails_with(
        &with(&run, &["-p", "drive.kind=dc_motor"]),
        "drive.kind 'torque_source'",
    );
    fails_with(&with(&run, &["--controller", "open_loop"]), "torque_source");
    fails_with(&with(&run, &["--load-at", "0.5"]), "off_bottom");
    fails_with(&with(&run, &["--mu", "0.2"]), "distributed.wall_friction");
    fails_with(&with(&run, &["--integrator", "dopri5"]), "--integrator");
    fails_with(
        &with(
            &run,
            &[
                "-p",
                "distributed.bit=on_bottom",
                "-p",
                "bit_rock.friction_law=karnopp",
            ],
        ),
        "bit_rock.friction_law 'thesis_tob'",
    );
    fails_with(&["run", "-p", "string.model=distributed"], "drive.kind");
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("zero_area.yaml");
    std::fs::write(
        &f,
        "drill_plant:\n  ros__parameters:\n    distributed.section_area: [0.005, 0.0]\n",
    )
    .unwrap();
    fails_with(
        &with(&run, &["--params", f.to_str().unwrap()]),
        "distributed.section_area: section 1",
    );
}
