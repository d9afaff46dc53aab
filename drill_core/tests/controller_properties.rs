//! Properties of every controller stack: bounded, finite input gives finite output, a torque
//! command within the motor's limit, and a WOB between zero and the command. Random sensor
//! sequences, not a simulated plant, so the controllers meet inputs no physics would produce;
//! first with the default gains, then with any gains, commands and a retune; last, in closed
//! loop on the plant, the motor's actual torque.

use drill_core::control::{
    ControlStack, ControllerMode, ControllerParams, Sensors, CONTROLLER_NAMES,
};
use drill_core::model::{DrillString, DriveKind, PlantParams};
use drill_core::params::{ParamSet, Range, Value};
use drill_core::sim::{simulate, RunSpec};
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
        cp.mode = mode.parse().expect("a declared name");
        cp.wob_regulation.mode = "on".parse().expect("a declared name");
        if observer {
            cp.bit_speed_source = "observer".parse().expect("a declared name");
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
                    brake_command: 0.0,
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

/// A value spread evenly over decades.
fn log_uniform(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    (lo.ln()..hi.ln()).prop_map(f64::exp)
}

/// The controller's parameters with every float (and float array) scaled from its default by
/// its own factor in 1e-2..1e2, clamped to the declared range; a zero default becomes 0 for
/// factors below 1 and up to 1e3 above. Breakpoints scale as a whole (they must increase),
/// and the WOB regulator's threshold/release pair stays (a cross-check ties them).
fn scaled_params(mode: &str, scales: &[f64]) -> ControllerParams {
    let mut set = ControllerParams::param_set();
    let scale = |d: f64, s: f64, min: f64, max: f64| {
        let v = if d == 0.0 {
            if s < 1.0 {
                0.0
            } else {
                10.0 * (s - 1.0)
            }
        } else {
            d * s
        };
        v.clamp(min, max)
    };
    let mut changes = Vec::new();
    for (spec, &s) in ControllerParams::specs().into_iter().zip(scales) {
        let Range::Float { min, max } = spec.range else {
            continue;
        };
        if matches!(
            spec.name,
            "wob_regulation.threshold" | "wob_regulation.release"
        ) {
            continue;
        }
        let value = match &spec.default {
            Value::Double(d) => Value::Double(scale(*d, s, min, max)),
            Value::DoubleArray(a) => {
                let v: Vec<f64> = a.iter().map(|d| scale(*d, s, min, max)).collect();
                Value::DoubleArray(v.into())
            }
            _ => continue,
        };
        changes.push((spec.name.to_string(), value));
    }
    set.set_many(&changes).expect("scaled values are in range");
    let mut p = ControllerParams::from_set(&set);
    p.mode = mode.parse().expect("a declared name");
    p
}

fn scales() -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec(log_uniform(1e-2, 1e2), ControllerParams::specs().len())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Beyond the defaults: every gain, filter and rate of the controllers drawn over four
    /// decades, setpoint and WOB command changing as the sensors do, WOB regulation auto, on or
    /// off, a 1 kHz or 100 Hz loop, and a retune to another controller and other gains halfway
    /// (the bumpless path). Still finite, within the motor limit, and the WOB between the
    /// regulator's floor and the command (exactly the command with regulation off).
    #[test]
    fn any_gains_commands_and_retunes_stay_finite_and_within_the_limits(
        modes in (prop::sample::select(CONTROLLER_NAMES.to_vec()), prop::sample::select(CONTROLLER_NAMES.to_vec())),
        observer in any::<bool>(),
        wob_mode in prop::sample::select(vec!["auto", "on", "off"]),
        gains in (scales(), scales()),
        dt in prop_oneof![Just(1e-3), Just(1e-2)],
        inputs in prop::collection::vec((sensors(), -5.0..30.0f64, 0.0..3e5f64), 100..200),
    ) {
        let (p, plant) = plant();
        let build = |mode: &str, scales: &[f64]| {
            let mut cp = scaled_params(mode, scales);
            cp.wob_regulation.mode = wob_mode.parse().expect("a declared name");
            if observer {
                cp.bit_speed_source = "observer".parse().expect("a declared name");
            }
            cp
        };
        let first = build(modes.0, &gains.0);
        let second = build(modes.1, &gains.1);
        let mut stack = ControlStack::new(&first, &plant);
        let mut cp = &first;
        for (k, &((omega_top, omega_bit, current, tob), setpoint, wob)) in inputs.iter().enumerate() {
            if k == inputs.len() / 2 {
                stack.retune(&second, &plant);
                cp = &second;
            }
            let mode = &cp.mode;
            for j in 0..5 {
                let s = Sensors {
                    t: (5 * k + j) as f64 * dt,
                    omega_top,
                    omega_bit,
                    motor_current: current,
                    torque_on_bit: tob,
                    brake_command: 0.0,
                };
                let a = stack.step(&s, setpoint, wob, dt);
                prop_assert!(a.voltage.is_finite(), "{mode}: voltage {}", a.voltage);
                if let Some(t) = a.torque_command {
                    prop_assert!(t.is_finite() && t.abs() <= p.motor_max_torque * (1.0 + 1e-12),
                        "{mode}: torque command {t}");
                }
                if stack.wob_regulation() {
                    let floor = cp.wob_regulation.min_fraction * wob;
                    prop_assert!(a.weight_on_bit >= floor - 1e-9 && a.weight_on_bit <= wob + 1e-9,
                        "{mode}: WOB {} outside [{floor}, {wob}]", a.weight_on_bit);
                } else {
                    prop_assert_eq!(a.weight_on_bit, wob, "{}: WOB without regulation", mode);
                }
                prop_assert!(a.estimate.omega_bit.is_finite() && a.estimate.torque_on_bit.is_finite(),
                    "{mode}: estimate {:?}", a.estimate);
            }
        }
    }
}

/// The controllers that command torque, which the field's DC drive turns into current.
fn torque_controllers() -> Vec<&'static str> {
    CONTROLLER_NAMES
        .iter()
        .copied()
        .filter(|m| {
            let mode: ControllerMode = m.parse().expect("a declared name");
            mode != ControllerMode::OpenLoop && mode.fits(DriveKind::DcMotor).is_ok()
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    /// In closed loop on the field string (drill_sim's own loop, rk4 at 1 kHz): any setpoint,
    /// load and rock, with any controller that commands torque, the motor's actual torque kt·i
    /// stays within its limit. The drive lands the current on its target assuming the speed
    /// frozen over the period; a top-drive acceleration a within it moves the back-emf, which
    /// shifts the landing by at most ke·|a|·dt²/(2L) amperes, and the drive's first-order
    /// approach (factor 1 - exp(-dt/τ) a period) takes such an overshoot back only gradually.
    /// That (the shift twice over, a from the period's change of speed) is the only allowance.
    #[test]
    fn closed_loop_motor_torque_stays_within_the_motor_limit(
        mode in prop::sample::select(torque_controllers()),
        observer in any::<bool>(),
        setpoint in 0.5..20.0f64,
        load_at in 0.0..4.0f64,
        wob in 0.0..2e5f64,
        mu in 0.09..0.4f64,
    ) {
        let (p, plant) = plant();
        let mut cp = ControllerParams::from_set(&ControllerParams::param_set());
        cp.mode = mode.parse().expect("a declared name");
        if observer {
            cp.bit_speed_source = "observer".parse().expect("a declared name");
        }
        let mut stack = ControlStack::new(&cp, &plant);
        let mut spec = RunSpec::new(&p, setpoint, 8.0);
        spec.load_at = Some(load_at);
        spec.weight_on_bit = wob;
        spec.friction_coefficient = mu;
        let run = simulate(&plant, &mut stack, &spec).map_err(|e| TestCaseError::fail(e.to_string()))?;
        let per_acceleration = plant.kt * plant.ke * spec.dt * spec.dt / plant.l;
        let approach = -(-spec.dt / cp.drive_current_time_constant.max(spec.dt)).exp_m1();
        let mut allowance = 0.0;
        let mut omega_before = 0.0;
        for s in &run.samples {
            prop_assert!(s.omega_top.is_finite() && s.omega_bit.is_finite() && s.voltage.is_finite(),
                "{mode} at t = {}: {s:?}", s.t);
            prop_assert!(s.torque_command.abs() <= p.motor_max_torque * (1.0 + 1e-12),
                "{mode} at t = {}: torque command {}", s.t, s.torque_command);
            let a = (s.omega_top - omega_before) / spec.dt;
            omega_before = s.omega_top;
            allowance = (1.0 - approach) * allowance + per_acceleration * a.abs();
            let limit = p.motor_max_torque * (1.0 + 1e-12) + allowance;
            prop_assert!(s.motor_torque.abs() <= limit,
                "{mode} at t = {}: motor torque {} beyond {limit} (acceleration {a})",
                s.t, s.motor_torque);
        }
    }
}
