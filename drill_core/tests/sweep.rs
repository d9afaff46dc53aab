//! The brake sweep of thesis Table 4.4 (`sim::sweep`) on the lab rig, from real simulations:
//! the case list, the refusals, the same cases on any pool, and the CSV's shape.

use drill_core::control::ControllerParams;
use drill_core::model::PlantParams;
use drill_core::nodes::Model;
use drill_core::params::Value;
use drill_core::sim::sweep::{
    csv_row, rad_per_s, run_sweep, write_sweep_csv, BrakeMode, SweepConfig, SweepError, CSV_HEADER,
};
use drill_core::sim::StickSlipRule;
use std::path::Path;

/// The lab rig in open loop, recorded (and stepped by rodas4) at `sample_rate`, as
/// `drill_sim sweep` runs it.
fn lab_rig(sample_rate: f64) -> (PlantParams, ControllerParams) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../params/lab_rig.yaml");
    let mut m = Model::load(Some(&path), &[], "--param").unwrap();
    m.set(
        "--controller",
        "controller.mode",
        Value::Str("open_loop".into()),
    )
    .unwrap();
    m.set("--dt", "sim.dt", Value::Double(1.0 / sample_rate))
        .unwrap();
    m.set(
        "--integrator",
        "sim.integrator",
        Value::Str("rodas4".into()),
    )
    .unwrap();
    (m.plant_params(), m.controller_params())
}

fn short(rpms: &[f64]) -> SweepConfig {
    SweepConfig {
        rpms: rpms.to_vec(),
        brake_force: 1.0,
        brake_at: 2.0,
        ramp_time: 7.0,
        duration: 16.0,
        window_from: 10.0,
        sample_rate: 1000.0,
        rule: StickSlipRule::default(),
    }
}

#[test]
fn brake_modes_are_named_ramp_and_accept_ramped() {
    assert_eq!("none".parse::<BrakeMode>(), Ok(BrakeMode::None));
    assert_eq!("sudden".parse::<BrakeMode>(), Ok(BrakeMode::Sudden));
    assert_eq!("ramp".parse::<BrakeMode>(), Ok(BrakeMode::Ramp));
    assert_eq!("ramped".parse::<BrakeMode>(), Ok(BrakeMode::Ramp));
    let err = "slam".parse::<BrakeMode>().unwrap_err();
    assert!(err.to_string().contains("'slam'"), "{err}");
    for m in BrakeMode::ALL {
        assert_eq!(m.name().parse::<BrakeMode>(), Ok(m));
        assert_eq!(m.to_string(), m.name());
    }
    assert_eq!(BrakeMode::Ramp.name(), "ramp");
}

#[test]
fn cases_are_each_speed_with_the_three_modes_in_order() {
    let cases = short(&[47.0, 100.0]).cases();
    assert_eq!(
        cases,
        vec![
            (47.0, BrakeMode::None),
            (47.0, BrakeMode::Sudden),
            (47.0, BrakeMode::Ramp),
            (100.0, BrakeMode::None),
            (100.0, BrakeMode::Sudden),
            (100.0, BrakeMode::Ramp),
        ]
    );
    let cfg = short(&[100.0]);
    assert!(cfg.brake_events(BrakeMode::None).is_empty());
    assert_eq!(cfg.brake_events(BrakeMode::Sudden).len(), 1);
    let (p, _) = lab_rig(1000.0);
    let spec = cfg.spec(&p, 100.0, BrakeMode::Ramp);
    assert!((spec.setpoint - 100.0 * std::f64::consts::PI / 30.0).abs() < 1e-12);
    assert_eq!(spec.brake_events, cfg.brake_events(BrakeMode::Ramp));
    assert_eq!(spec.record_every, 1);
}

#[test]
fn refuses_a_brake_over_the_actuator_a_late_window_and_a_fast_recording() {
    let (p, cp) = lab_rig(1000.0);
    let over = SweepConfig {
        brake_force: p.brake_max_force * 1.5,
        ..short(&[100.0])
    };
    assert!(matches!(
        run_sweep(&p, &cp, &over),
        Err(SweepError::BrakeOverLimit { .. })
    ));
    let late = SweepConfig {
        window_from: 16.0,
        ..short(&[100.0])
    };
    assert!(matches!(
        late.check(&p),
        Err(SweepError::WindowAfterEnd { .. })
    ));
    let fast = SweepConfig {
        sample_rate: 2000.0,
        ..short(&[100.0])
    };
    match fast.check(&p) {
        Err(SweepError::SampleRateTooHigh { rate, max }) => {
            assert_eq!(rate, 2000.0);
            assert!((max - 1000.0).abs() < 1e-9, "{max}");
        }
        other => panic!("{other:?}"),
    }
    let tiny = SweepConfig {
        duration: 0.002,
        window_from: 0.001,
        ..short(&[100.0])
    };
    assert!(matches!(
        run_sweep(&p, &cp, &tiny),
        Err(SweepError::WindowTooShort { .. })
    ));
}

#[test]
fn the_same_cases_on_any_pool_and_the_brake_slows_the_open_loop_rig() {
    let (p, cp) = lab_rig(1000.0);
    let cfg = short(&[100.0, 216.0]);
    let on = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| run_sweep(&p, &cp, &cfg).unwrap())
    };
    let one = on(1);
    assert_eq!(one, on(2), "the cases depend on the pool");
    assert_eq!(one.len(), 6);
    // Unbraked, the bit turns at the setpoint; the brake slows it, and once the ramp is over
    // (at 9 s, before the window) the sudden and the ramped case run alike.
    for case in one.chunks(3) {
        let setpoint = rad_per_s(case[0].rpm);
        let mean = |i: usize| case[i].metrics.omega_mean;
        assert!((mean(0) - setpoint).abs() < 0.01 * setpoint, "{case:?}");
        assert!(mean(1) < setpoint - 0.5, "{case:?}");
        assert!((mean(1) - mean(2)).abs() < 0.01 * setpoint, "{case:?}");
        assert!(case.iter().all(|c| c.metrics.from >= cfg.window_from));
    }
}

#[test]
fn the_csv_has_the_header_and_one_row_per_case_with_its_brake_columns() {
    let (p, cp) = lab_rig(1000.0);
    let cfg = short(&[100.0]);
    let cases = run_sweep(&p, &cp, &cfg).unwrap();
    let mut out = Vec::new();
    let comments = ["first".to_string(), cfg.describe()];
    write_sweep_csv(&mut out, &comments, &cases, &cfg).unwrap();
    let text = String::from_utf8(out).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "# first");
    assert!(
        lines[1].starts_with("# brake: none; sudden 1 N at 2 s; ramp 0 -> 1 N from 2 s over 7 s.")
    );
    assert_eq!(lines[2], CSV_HEADER);
    assert_eq!(lines.len(), 3 + cases.len());
    let header: Vec<&str> = CSV_HEADER.split(',').collect();
    let col = |row: &[&str], name: &str| -> String {
        row[header.iter().position(|h| *h == name).unwrap()].to_string()
    };
    for (line, case) in lines[3..].iter().zip(&cases) {
        assert_eq!(*line, csv_row(case, &cfg));
        let row: Vec<&str> = line.split(',').collect();
        assert_eq!(row.len(), header.len());
        assert_eq!(col(&row, "brake"), case.brake.name());
        let (force, at, ramp) = match case.brake {
            BrakeMode::None => ("0", "0", "0"),
            BrakeMode::Sudden => ("1", "2", "0"),
            BrakeMode::Ramp => ("1", "2", "7"),
        };
        assert_eq!(col(&row, "brake_force"), force);
        assert_eq!(col(&row, "brake_at"), at);
        assert_eq!(col(&row, "ramp_time"), ramp);
        let rotary: f64 = col(&row, "rotary_frequency").parse().unwrap();
        assert!((rotary - 100.0 / 60.0).abs() < 1e-12);
        assert_eq!(col(&row, "stick_slip"), case.stick_slip.to_string());
    }
}
