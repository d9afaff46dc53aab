//! The rig's measurement chain inside a simulated run (`sensors.*`, `sim::Measurement`): what the
//! controller sees, when it answers and when the drive acts on the answer.

use drill_core::control::{ControlStack, ControllerMode};
use drill_core::model::{DrillString, PlantParams};
use drill_core::nodes::Model;
use drill_core::sim::{simulate, RunSpec, Sample};
use std::f64::consts::TAU;
use std::path::Path;

fn lab_rig() -> (PlantParams, drill_core::control::ControllerParams) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../params/lab_rig.yaml");
    let m = Model::load(Some(&path), &[], "--param").unwrap();
    (m.plant_params(), m.controller_params())
}

fn run(p: &PlantParams, mode: ControllerMode, setpoint: f64, duration: f64) -> Vec<Sample> {
    let plant = DrillString::new(p);
    let (_, mut c) = lab_rig();
    c.mode = mode;
    let mut ctrl = ControlStack::new(&c, &plant);
    simulate(&plant, &mut ctrl, &RunSpec::new(p, setpoint, duration))
        .unwrap()
        .samples
}

/// Without a chain (`sensors.sample_rate` 0) the measured columns are the true state, bit for bit.
#[test]
fn without_a_chain_the_measured_columns_are_the_true_state() {
    let (p, _) = lab_rig();
    assert_eq!(p.sensors_sample_rate, 0.0);
    let s = run(&p, ControllerMode::PidMotor, 10.0, 0.5);
    assert!(s
        .iter()
        .all(|s| s.omega_top_measured.to_bits() == s.omega_top.to_bits()
            && s.omega_bit_measured.to_bits() == s.omega_bit.to_bits()
            && s.twist_measured.to_bits() == s.twist.to_bits()));
}

/// At 30 Hz with a latency the drive command changes only where an answer arrives: a poll
/// instant plus the latency, rounded to the step.
#[test]
fn the_command_changes_only_a_latency_after_a_poll() {
    let (mut p, _) = lab_rig();
    p.sensors_sample_rate = 30.0;
    p.sensors_latency = 0.002;
    let s = run(&p, ControllerMode::PidMotor, 10.0, 2.0);
    let poll_every = (1.0 / 30.0 / p.sim_dt).round() as usize;
    let latency = (0.002 / p.sim_dt).round() as usize;
    let changes: Vec<usize> = (1..s.len())
        .filter(|&n| s[n].voltage != s[n - 1].voltage)
        .collect();
    assert!(
        changes.len() > 10,
        "the controller acted {} times",
        changes.len()
    );
    for n in changes {
        assert_eq!(
            (n + poll_every - latency) % poll_every,
            0,
            "the command changed at step {n}, not {latency} steps after a poll"
        );
    }
}

/// Held at a steady speed, the chain reads Δθ/Ts of whole counts: within one count per period
/// of the true speed once the FIR has filled, and the measured twist within a count.
#[test]
fn a_steady_speed_reads_within_one_count_per_period() {
    let (mut p, _) = lab_rig();
    p.sensors_sample_rate = 30.0;
    let w = 100.0 * TAU / 60.0;
    // Open loop: a constant command, so the true speed is steady and only the chain varies.
    let s = run(&p, ControllerMode::OpenLoop, w, 20.0);
    let count = TAU / p.sensors_counts_per_rev as f64;
    let late: Vec<&Sample> = s.iter().filter(|s| s.t >= 15.0).collect();
    let true_mean = late.iter().map(|s| s.omega_bit).sum::<f64>() / late.len() as f64;
    let spread = late
        .iter()
        .map(|s| (s.omega_bit - true_mean).abs())
        .fold(0.0, f64::max);
    assert!(
        true_mean > 0.5 * w && spread < 1e-3 * w,
        "not steady: {true_mean} ± {spread} rad/s"
    );
    for s in &late {
        assert!(
            (s.omega_bit_measured - true_mean).abs() <= count * 30.0,
            "t = {}: measured {} against {true_mean}",
            s.t,
            s.omega_bit_measured
        );
    }
    let mean_measured = late.iter().map(|s| s.omega_bit_measured).sum::<f64>() / late.len() as f64;
    assert!(
        (mean_measured - true_mean).abs() < count * 30.0,
        "the chain's mean {mean_measured} is off the true {true_mean} by more than a count per period"
    );
    let last = late.last().unwrap();
    assert!(
        (last.twist_measured - last.twist).abs() < 3.0 * count + 0.01,
        "twist {} vs {}",
        last.twist_measured,
        last.twist
    );
}
