//! Friction laws inside the simulated string: the Karnopp law's real stick phase, and the
//! brake's force profile turning into torque.

use drill_core::control::{ControlStack, ControllerMode};
use drill_core::model::{BrakeCommand, DrillString, PlantParams};
use drill_core::nodes::Model;
use drill_core::sim::{simulate, Integrator, RunSpec};
use std::path::Path;

fn params(file: &str) -> PlantParams {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../params")
        .join(file);
    Model::load(Some(&path), &[], "-p").unwrap().plant_params()
}

fn spec(setpoint: f64, duration: f64, dt: f64) -> RunSpec {
    RunSpec {
        setpoint,
        duration,
        dt,
        load_at: None,
        weight_on_bit: 0.0,
        friction_coefficient: 0.0,
        brake_events: vec![],
        brake_max_force: 100.0,
        integrator: Integrator::Rk4,
        record_every: 1,
        wob_steps: vec![],
        measurement: None,
    }
}

/// With Karnopp friction the loaded field string sticks: the bit stands still for seconds
/// while the top drive winds the string up, then breaks free near the static torque.
#[test]
fn karnopp_bit_sticks_until_the_string_reaches_the_static_torque() {
    let mut p = params("field.yaml");
    p.bit_rock_friction_law = "karnopp".parse().expect("a declared name");
    let plant = DrillString::new(&p);
    let mut s = spec(6.0, 60.0, 1e-3);
    s.load_at = Some(10.0);
    s.weight_on_bit = p.bit_rock_weight_on_bit;
    s.friction_coefficient = 0.4;
    let run = simulate(
        &plant,
        &mut ControlStack::named(ControllerMode::OpenLoop, &plant),
        &s,
    )
    .unwrap();
    let static_torque = p.bit_rock_static_ratio * 0.4 * p.bit_rock_weight_on_bit * p.bit_radius;

    // Longest stretch with the bit inside the stick band, after the load.
    let mut longest = 0.0f64;
    let mut start = None;
    let mut torque_at_break = 0.0;
    for w in run.samples.windows(2).filter(|w| w[0].t > 10.5) {
        let stuck = w[0].omega_bit.abs() < p.bit_rock_stick_velocity;
        match (stuck, start) {
            (true, None) => start = Some(w[0].t),
            (false, Some(t0)) => {
                if w[0].t - t0 > longest {
                    longest = w[0].t - t0;
                    torque_at_break = w[0].string_torque.abs();
                }
                start = None;
            }
            _ => {}
        }
        if stuck {
            // While stuck the friction carries exactly what the string applies, up to the
            // static level.
            let applied = -w[0].string_torque - p.bit_damping_low * w[0].omega_bit;
            let expected = applied.clamp(-static_torque, static_torque);
            assert!((w[0].tob - expected).abs() < 1e-6, "{:?}", w[0]);
        }
    }
    assert!(longest > 1.0, "longest stick phase {longest} s");
    let rel = (torque_at_break - static_torque).abs() / static_torque;
    assert!(
        rel < 0.02,
        "broke free at {torque_at_break} N m, static level {static_torque}"
    );
}

/// A ramped brake on the lab rig raises its torque linearly and slows the open-loop string;
/// releasing it lets the string return to its unloaded speed.
#[test]
fn ramped_brake_slows_the_rig_and_release_restores_it() {
    let p = params("lab_rig.yaml");
    let plant = DrillString::new(&p);
    let mut s = spec(10.472, 30.0, 1e-4);
    s.brake_max_force = p.brake_max_force;
    s.brake_events = vec![
        (
            5.0,
            BrakeCommand::Ramp {
                force: 1.0,
                ramp_time: 3.0,
            },
        ),
        (20.0, BrakeCommand::Release),
    ];
    let run = simulate(
        &plant,
        &mut ControlStack::named(ControllerMode::OpenLoop, &plant),
        &s,
    )
    .unwrap();
    let at = |t: f64| run.samples[(t / 1e-4).round() as usize];
    assert!((at(6.5).brake_force - 0.5).abs() < 1e-9, "{:?}", at(6.5));
    assert!(
        (at(4.9).omega_bit - 10.472).abs() < 0.05,
        "unloaded {:?}",
        at(4.9)
    );
    let braked = at(19.0).omega_bit;
    assert!(braked < 10.0, "braked speed {braked}");
    // Kinetic level (2 contacts x 0.7 x 1 N x 0.04 m), slipping well above the Stribeck speed.
    let tb = at(19.0).brake_torque;
    assert!((tb - 0.056).abs() < 0.001, "brake torque {tb}");
    assert!(
        (at(29.9).omega_bit - 10.472).abs() < 0.05,
        "released {:?}",
        at(29.9)
    );
}
