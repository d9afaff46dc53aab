//! The rig's speed-loop drive (thesis App. H) calibrated on Table 4.4 alone, then simulated:
//! the plant must hold each row's speed where the fit says it does, below the drive's torque
//! clamp at k_v V_in and above it at T_max / (c1 + c2). The rows the fit did not use (4 and 5)
//! are reported, not asserted against the thesis: the fit predicts 259 and 329 rpm where the
//! thesis measured 215 and 260 rpm.

use drill_core::control::{ControlStack, ControllerMode, ControllerParams, WobRegulationTarget};
use drill_core::identify::{fit_speed_table, TABLE_4_4};
use drill_core::model::{BrakeCommand, DrillString, PlantParams};
use drill_core::nodes::Model;
use drill_core::sim::{simulate, window_metrics, RunSpec};
use std::path::Path;

/// The rig as built: params/lab_rig.yaml, then params/lab_rig_as_built.yaml over it.
fn rig_as_built() -> (PlantParams, drill_core::control::ControllerParams) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../params");
    let files = [dir.join("lab_rig.yaml"), dir.join("lab_rig_as_built.yaml")];
    let m = Model::load_files(&files, &[], "--param").unwrap();
    let mut p = m.plant_params();
    p.sim_dt = 1e-3;
    (p, m.controller_params())
}

/// What the file calls identified is what the identification gives, to its printed digits.
#[test]
fn the_as_built_file_holds_the_table_4_4_identification() {
    let (p, _) = rig_as_built();
    assert_eq!(p.drive_kind, drill_core::model::DriveKind::SpeedLoop);
    let fit = fit_speed_table(&TABLE_4_4, &[0, 1, 2], 5, p.motor_max_torque);
    assert!(
        (p.drive_speed_per_volt - fit.speed_per_volt).abs() < 0.005,
        "{} vs {}",
        p.drive_speed_per_volt,
        fit.speed_per_volt
    );
    let c1 = p.top_drive_damping_high;
    let c2 = p.bit_damping_high;
    assert_eq!((p.top_drive_damping_low, p.bit_damping_low), (c1, c2));
    assert!(
        (c1 + c2 - fit.total_damping).abs() < 1e-6,
        "{} vs {}",
        c1 + c2,
        fit.total_damping
    );
    // Table 4.5's high-speed proportion, 5.427 : 1.547.
    assert!((c1 / (c1 + c2) - 5.427 / (5.427 + 1.547)).abs() < 1e-3);
}

#[test]
fn the_calibrated_rig_holds_table_4_4_where_the_fit_puts_it() {
    let (p, mut c) = rig_as_built();
    assert!(
        (p.string_stiffness - 6.55).abs() < 0.01,
        "{}",
        p.string_stiffness
    );
    let fit = fit_speed_table(&TABLE_4_4, &[0, 1, 2], 5, p.motor_max_torque);
    c.mode = ControllerMode::OpenLoop;
    let plant = DrillString::new(&p);
    for (row, (point, predicted)) in TABLE_4_4.iter().zip(&fit.predicted).enumerate() {
        // Open loop asks the drive for the setpoint whose V_in is this row's.
        let setpoint = fit.speed_per_volt * point.v_in;
        let mut ctrl = ControlStack::new(&c, &plant);
        let mut spec = RunSpec::new(&p, setpoint, 60.0);
        spec.record_every = 100;
        let run = simulate(&plant, &mut ctrl, &spec).unwrap();
        let mean = window_metrics(&run.samples, 50.0, f64::INFINITY, 0.1)
            .unwrap()
            .omega_mean;
        assert!(
            (mean - predicted).abs() < 0.01 * predicted,
            "row {}: {mean} rad/s where the fit puts {predicted} (thesis {})",
            row + 1,
            point.speed
        );
        let torque = run.samples.last().unwrap().motor_torque;
        assert!(
            torque <= p.motor_max_torque + 1e-12,
            "row {}: {torque} N m",
            row + 1
        );
    }
    // The calibration rows come back within 15 % of the thesis, the torque-limited row
    // exactly. The table is not linear to better than that: the thesis's own eq. 4.3 gives
    // 114 rpm at row 2's 0.124 V, where the row says 100 rpm.
    for row in [0, 1, 2, 5] {
        let (w, thesis) = (fit.predicted[row], TABLE_4_4[row].speed);
        assert!(
            (w - thesis).abs() < 0.15 * thesis,
            "row {}: {w} vs {thesis}",
            row + 1
        );
    }
}

/// Runs `mode` at each of the first five Table 4.4 speeds with no brake and checks that the
/// true bit speed holds within 2 % of the setpoint from 60 s on, without a limit cycle (its
/// span under 2 % too). Row 6 is the drive's torque limit itself (the drag was identified
/// there), so a loop only approaches it.
fn holds_the_table_4_4_speeds(mode: ControllerMode) {
    let (p, mut c) = rig_as_built();
    c.mode = mode;
    let plant = DrillString::new(&p);
    for (row, point) in TABLE_4_4.iter().enumerate().take(5) {
        let mut ctrl = ControlStack::new(&c, &plant);
        let mut spec = RunSpec::new(&p, point.speed, 100.0);
        spec.record_every = 100;
        let run = simulate(&plant, &mut ctrl, &spec).unwrap();
        let m = window_metrics(&run.samples, 60.0, f64::INFINITY, 0.1).unwrap();
        let (mean, lo, hi) = (m.omega_mean, m.omega_min, m.omega_max);
        assert!(
            (mean - point.speed).abs() < 0.02 * point.speed && hi - lo < 0.02 * point.speed,
            "{}, row {}: mean {mean}, span {lo}..{hi} rad/s at setpoint {}",
            mode.name(),
            row + 1,
            point.speed
        );
    }
}

/// The thesis's own rig controller: Table 4.2's PWM gains at the chain's 30 Hz.
#[test]
fn the_thesis_controller_holds_the_table_4_4_speeds_without_the_brake() {
    holds_the_table_4_4_speeds(ControllerMode::PidPwm);
}

/// Ours: the schedule on bit speed that `drill_sim tune` found on the rig (section 4.12's
/// cases held out), sent to the drive as a speed reference.
#[test]
fn our_controller_holds_the_table_4_4_speeds_without_the_brake() {
    let (_, c) = rig_as_built();
    assert_eq!(
        c.schedule.variable,
        drill_core::control::ScheduleVariable::BitSpeed
    );
    assert_eq!(
        c.schedule.breakpoints.len(),
        7,
        "the overlay's tuned schedule"
    );
    holds_the_table_4_4_speeds(ControllerMode::GainScheduled);
}

/// WOB regulation on the rig eases the brake (thesis L1043), the rig having no WOB: at the
/// linear actuator's pace (1 N off in 7 s, back in 10 s) and 150 rpm under the 1 N brake, where
/// the motor's steady torque is over the regulator's threshold, the pads press with less than
/// the commanded force but never under the regulator's floor, and there is no WOB to touch.
/// Told to ease the weight on bit instead, the regulator leaves the brake at 1 N.
#[test]
fn wob_regulation_eases_the_rig_brake() {
    let (p, mut c) = rig_as_built();
    c.mode = ControllerMode::GainScheduled;
    assert_eq!(c.wob_regulation.eases, WobRegulationTarget::Brake);
    c.wob_regulation.reduce_rate = 0.143;
    c.wob_regulation.restore_rate = 0.1;
    let plant = DrillString::new(&p);
    let run = |c: &ControllerParams| {
        let mut ctrl = ControlStack::new(c, &plant);
        let mut spec = RunSpec::new(&p, 150.0 * std::f64::consts::PI / 30.0, 60.0);
        spec.brake_events = vec![(30.0, BrakeCommand::Sudden { force: 1.0 })];
        spec.record_every = 10;
        simulate(&plant, &mut ctrl, &spec).unwrap().samples
    };
    let eased = run(&c);
    let after = || eased.iter().filter(|s| s.t > 30.5);
    let lowest = after().map(|s| s.brake_force).fold(f64::INFINITY, f64::min);
    let floor = c.wob_regulation.min_fraction * 1.0;
    assert!(
        lowest < 0.9 && lowest >= floor - 1e-12,
        "lowest brake force {lowest} N, floor {floor} N"
    );
    assert!(eased.iter().all(|s| s.wob == 0.0));
    assert!(eased
        .iter()
        .filter(|s| s.t < 29.9)
        .all(|s| s.brake_force == 0.0));
    c.wob_regulation.eases = WobRegulationTarget::WeightOnBit;
    let held = run(&c);
    assert!(held
        .iter()
        .filter(|s| s.t > 30.1)
        .all(|s| s.brake_force == 1.0));
}
