//! Acceptance: the open-loop load case of Table 3.2 reproduces the thesis's Fig. 3.13.
//! Stick-slip at about 0.2 Hz, bit speed above 4x the setpoint, brief backward rotation, and
//! string torque several times the steady drilling torque (Fig. 3.15: about 5x).

use drill_core::control::{ControlStack, ControllerMode};
use drill_core::model::{DrillString, PlantParams};
use drill_core::params::apply_file;
use drill_core::sim::{simulate, Integrator, RunSpec};
use drill_core::spectra::{amplitude_spectrum, Window};
use std::path::Path;

#[test]
fn open_loop_with_load_sticks_and_slips_like_fig_3_13() {
    let mut set = drill_core::nodes::plant::param_set(); // the whole drill_plant section
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../params/field.yaml");
    apply_file(&mut set, &path, "drill_plant", "").unwrap();
    let p = PlantParams::from_set(&set);
    let plant = DrillString::new(&p);
    let spec = RunSpec {
        setpoint: 6.0,
        duration: 100.0,
        dt: p.sim_dt,
        load_at: Some(2.0),
        weight_on_bit: p.bit_rock_weight_on_bit,
        friction_coefficient: 0.4,
        brake_events: vec![],
        brake_max_force: 0.0,
        integrator: Integrator::Rk4,
        record_every: 1,
        wob_steps: vec![],
        measurement: None,
    };
    let run = simulate(
        &plant,
        &mut ControlStack::named(ControllerMode::OpenLoop, &plant),
        &spec,
    )
    .unwrap();
    let window: Vec<_> = run.samples.iter().filter(|s| s.t >= 12.0).collect();
    let omega: Vec<f64> = window.iter().map(|s| s.omega_bit).collect();
    let (f, _) = amplitude_spectrum(&omega, 1.0 / p.sim_dt, Window::Hann).peak();
    assert!((0.1..=0.35).contains(&f), "stick-slip frequency {f} Hz");
    let max = omega.iter().cloned().fold(f64::MIN, f64::max);
    assert!(max > 4.0 * 6.0, "bit speed peaks at {max} rad/s");
    let min = omega.iter().cloned().fold(f64::MAX, f64::min);
    assert!(
        min < 0.0,
        "the bit never turned backwards (min {min} rad/s)"
    );
    // Brief: backward speeds are small beside the forward slip (thesis: 0.12 rad/s).
    assert!(min > -1.0, "backward rotation too violent: {min} rad/s");
    let steady = plant.steady_string_torque(6.0, p.bit_rock_weight_on_bit, 0.4);
    let peak = window
        .iter()
        .map(|s| s.string_torque.abs())
        .fold(0.0, f64::max);
    assert!(peak > 3.0 * steady, "peak torque {peak} vs steady {steady}");
    // The top drive barely notices (the thesis: "might not be obvious at the surface").
    let top: Vec<f64> = window.iter().map(|s| s.omega_top).collect();
    let (tmin, tmax) = top
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &w| (a.min(w), b.max(w)));
    assert!(tmax - tmin < 0.25 * 6.0, "top drive swings {tmin}..{tmax}");
}
