//! Switching a running loop from Manual (open loop) to Auto (the gain schedule) as an operator
//! does at the panel, on the field string sticking and slipping under the Table 3.1 load: the
//! plant stepped as the plant node steps it and the stack as the controller node runs it, at the
//! graph's 100 Hz samples. Wherever in the stick-slip cycle the switch falls, the top drive stays
//! below limits.max_top_drive_speed (the plant trips above it) and the stick-slip ends.

use drill_core::control::{ControlStack, ControllerMode, ControllerParams, Sensors};
use drill_core::model::{DrillString, PlantParams};
use drill_core::nodes::Model;
use drill_core::safety::Limits;
use drill_core::sim::live::LivePlant;
use std::path::Path;

const SETPOINT: f64 = 6.0;
const SAMPLE: f64 = 0.01;

fn field() -> (PlantParams, ControllerParams, Limits) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../params/field.yaml");
    let model = Model::load(Some(&path), &[], "-p").unwrap();
    (
        model.plant_params(),
        model.controller_params(),
        Limits::from_set(&model.plant),
    )
}

struct Loop {
    plant: LivePlant,
    stack: ControlStack,
    string: DrillString,
    steps_per_sample: usize,
    dt: f64,
    wob: f64,
}

impl Loop {
    fn new(p: &PlantParams, c: &ControllerParams) -> Self {
        let string = DrillString::new(p);
        Self {
            plant: LivePlant::new(p),
            stack: ControlStack::new(c, &string),
            steps_per_sample: (SAMPLE / p.sim_dt).round() as usize,
            dt: p.sim_dt,
            string,
            wob: 0.0,
        }
    }

    /// One sample period: the controller answers the sample, the plant runs on with it.
    /// Returns (omega_top, omega_bit) at the sample.
    fn sample(&mut self) -> (f64, f64) {
        let s = self.plant.snapshot();
        let a = self.stack.step(
            &Sensors {
                t: s.t,
                omega_top: s.omega_top,
                omega_bit: s.omega_bit,
                motor_current: s.current,
                torque_on_bit: s.contact_torque(),
                brake_command: 0.0,
            },
            SETPOINT,
            self.wob,
            SAMPLE,
        );
        self.plant.drive_command = a.voltage;
        self.plant.weight_on_bit = a.weight_on_bit;
        for _ in 0..self.steps_per_sample {
            self.plant.step(self.dt).unwrap();
        }
        (s.omega_top, s.omega_bit)
    }

    fn run(&mut self, seconds: f64) -> Vec<(f64, f64)> {
        (0..(seconds / SAMPLE).round() as usize)
            .map(|_| self.sample())
            .collect()
    }
}

#[test]
fn auto_taken_over_from_manual_at_any_phase_of_stick_slip_ends_it_below_the_trip_speed() {
    let (p, c, limits) = field();
    let mut manual = c.clone();
    manual.mode = ControllerMode::OpenLoop;
    let mut l = Loop::new(&p, &manual);
    l.run(20.0);
    l.wob = 97347.0;
    l.run(30.0);
    // One stick-slip cycle (about 5 s at 6 rad/s), sampled at 16 switch instants.
    let cycle: Vec<(f64, f64)> = l.run(6.0);
    assert!(
        cycle.iter().any(|s| s.1 < 0.1) && cycle.iter().any(|s| s.1 > 2.0 * SETPOINT),
        "the open loop must stick and slip first"
    );
    let mut worst = Vec::new();
    for k in 0..16 {
        let mut trial = Loop::new(&p, &manual);
        trial.run(20.0);
        trial.wob = 97347.0;
        trial.run(30.0 + 6.0 * k as f64 / 16.0);
        let at = trial.plant.snapshot();
        let mut auto = c.clone();
        auto.mode = ControllerMode::GainScheduled;
        trial.stack.retune(&auto, &trial.string);
        let after = trial.run(120.0);
        let top = after.iter().map(|s| s.0).fold(f64::MIN, f64::max);
        let last: Vec<f64> = after[after.len() - 2000..].iter().map(|s| s.1).collect();
        let (lo, hi) = last
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), &w| (a.min(w), b.max(w)));
        eprintln!(
            "switch at omega_bit {:6.2}, omega_top {:6.2}: top-drive max {top:6.2} rad/s, \
             last 20 s bit {lo:.2}..{hi:.2}",
            at.omega_bit, at.omega_top
        );
        worst.push((at.omega_bit, top, lo, hi));
    }
    for (w0, top, lo, hi) in worst {
        assert!(
            top < limits.max_top_drive_speed,
            "switched at bit speed {w0:.2}: top drive reached {top:.2} rad/s"
        );
        assert!(
            lo > 0.9 * SETPOINT && hi < 1.1 * SETPOINT,
            "switched at bit speed {w0:.2}: bit {lo:.2}..{hi:.2} over the last 20 s"
        );
    }
}
