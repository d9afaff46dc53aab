//! The controllers on the field string, from real simulations: the thesis's claim for the
//! gain-scheduled bit-speed PID, and the stiff PI baseline's stick-slip beside it.

use drill_core::control::ControlStack;
use drill_core::control::ControllerParams;
use drill_core::model::{DrillString, PlantParams};
use drill_core::nodes::Model;
use drill_core::sim::{simulate, RunSpec, Sample};
use drill_core::spectra::stick_slip_severity;
use std::path::Path;

fn field() -> (PlantParams, ControllerParams) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../params/field.yaml");
    let model = Model::load(Some(&path), &[], "-p").unwrap();
    (model.plant_params(), model.controller_params())
}

fn run(mode: &str, setpoint: f64, mu: f64, load_at: f64, duration: f64) -> Vec<Sample> {
    let (p, mut c) = field();
    c.mode = mode.parse().expect("a declared name");
    let plant = DrillString::new(&p);
    let mut stack = ControlStack::new(&c, &plant);
    let mut spec = RunSpec::new(&p, setpoint, duration);
    spec.friction_coefficient = mu;
    spec.load_at = Some(load_at);
    simulate(&plant, &mut stack, &spec).unwrap().samples
}

/// Setpoint 6 rad/s, mu 0.4, load after the start-up has settled: bit speed within 2 % after
/// settling, severity below 0.02, motor torque within its 12 474 N m (model.md §3, issue §2).
#[test]
fn gain_scheduled_holds_the_bit_within_2_percent_under_load() {
    let s = run("gain_scheduled", 6.0, 0.4, 30.0, 100.0);
    let max_torque = s.iter().map(|x| x.motor_torque.abs()).fold(0.0, f64::max);
    assert!(
        max_torque <= 12474.0,
        "motor torque reached {max_torque} N m"
    );
    // Settled before the load: within 2 % for the 5 s before it.
    assert!(s
        .iter()
        .filter(|x| x.t > 25.0 && x.t < 30.0)
        .all(|x| (x.omega_bit - 6.0).abs() < 0.12));
    // Settles again within 20 s of the load and stays there.
    let after: Vec<&Sample> = s.iter().filter(|x| x.t >= 50.0).collect();
    assert!(
        after.iter().all(|x| (x.omega_bit - 6.0).abs() < 0.12),
        "left the 2 % band"
    );
    let w: Vec<f64> = after.iter().map(|x| x.omega_bit).collect();
    let ssi = stick_slip_severity(&w);
    assert!(ssi < 0.02, "severity {ssi}");
    // The load really was applied in full (WOB regulation did not simply remove it).
    assert!(after.iter().all(|x| x.wob == 97347.0));
}

#[test]
fn stiff_pi_sticks_and_slips_where_bit_feedback_does_not() {
    for (sp, mu) in [(6.0, 0.4), (5.0, 0.3)] {
        let stiff = run("stiff_pi", sp, mu, 30.0, 120.0);
        let gs = run("gain_scheduled", sp, mu, 30.0, 120.0);
        let ssi = |s: &[Sample]| {
            stick_slip_severity(
                &s.iter()
                    .filter(|x| x.t >= 70.0)
                    .map(|x| x.omega_bit)
                    .collect::<Vec<_>>(),
            )
        };
        assert!(
            ssi(&stiff) > 1.0,
            "stiff_pi at {sp} rad/s, mu {mu}: {}",
            ssi(&stiff)
        );
        assert!(
            ssi(&gs) < 0.05,
            "gain_scheduled at {sp} rad/s, mu {mu}: {}",
            ssi(&gs)
        );
    }
}

#[test]
fn observer_tracks_the_bit_from_surface_signals() {
    let s = run("pid_motor", 6.0, 0.2, 30.0, 80.0);
    // Steady drilling after the load: the estimate converges on the true bit speed.
    let err = s
        .iter()
        .filter(|x| x.t > 60.0)
        .map(|x| (x.omega_bit_est - x.omega_bit).abs())
        .fold(0.0, f64::max);
    assert!(err < 0.05, "bit-speed estimation error {err} rad/s");
}
