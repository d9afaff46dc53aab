//! Properties of every controller stack: bounded, finite input gives finite output, a torque
//! command within the motor's limit, and a WOB between zero and the command. Random sensor
//! sequences, not a simulated plant, so the controllers meet inputs no physics would produce.

use drill_core::control::{ControlStack, ControllerParams, Sensors, CONTROLLER_NAMES};
use drill_core::model::{DrillString, PlantParams};
use drill_core::params::ParamSet;
use proptest::prelude::*;

fn plant() -> (PlantParams, DrillString) {
    let p = PlantParams::from_set(&ParamSet::new(PlantParams::SPECS));
    let plant = DrillString::new(&p);
    (p, plant)
}

fn sensors() -> impl Strategy<Value = (f64, f64, f64, f64)> {
    (-50.0..50.0f64, -50.0..50.0f64, -5e4..5e4f64, -2e4..2e4f64)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn every_controller_stays_finite_and_within_the_motor_limit(
        mode in prop::sample::select(CONTROLLER_NAMES.to_vec()),
        observer in any::<bool>(),
        setpoint in 0.0..30.0f64,
        wob in 0.0..2e5f64,
        inputs in prop::collection::vec(sensors(), 200..400),
    ) {
        let (p, plant) = plant();
        let mut cp = ControllerParams::from_set(&ControllerParams::param_set());
        cp.mode = mode.to_string();
        cp.wob_regulation_mode = "on".into();
        if observer {
            cp.bit_speed_source = "observer".into();
        }
        let mut stack = ControlStack::new(&cp, &plant);
        let dt = 1e-3;
        for (k, &(omega_top, omega_bit, current, tob)) in inputs.iter().enumerate() {
            // Each sample held for 5 periods, so that filters and integrators see it.
            for j in 0..5 {
                let s = Sensors {
                    t: (5 * k + j) as f64 * dt,
                    omega_top,
                    omega_bit,
                    motor_current: current,
                    torque_on_bit: tob,
                };
                let a = stack.step(&s, setpoint, wob, dt);
                prop_assert!(a.voltage.is_finite(), "{mode}: voltage {}", a.voltage);
                if let Some(t) = a.torque_command {
                    prop_assert!(t.is_finite() && t.abs() <= p.motor_max_torque * (1.0 + 1e-12),
                        "{mode}: torque command {t}");
                }
                prop_assert!(a.weight_on_bit.is_finite() && a.weight_on_bit >= 0.0
                    && a.weight_on_bit <= wob + 1e-9, "{mode}: WOB {}", a.weight_on_bit);
                prop_assert!(a.estimate.omega_bit.is_finite(), "{mode}: estimate {:?}", a.estimate);
            }
        }
    }
}
