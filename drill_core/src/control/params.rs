//! The controllers' parameters (node `drill_controller`), each declared once. Defaults are the
//! field-set values of `params/field.yaml`, where the way they were found is written down.

use crate::control::ScheduleVariable;
use crate::{declare_params, param_enum};
use crate::params::{DoubleArray, ParamSet, Range};

const GAIN: Range = Range::Float { min: 0.0, max: 1e9 };
const POSITIVE: Range = Range::Float {
    min: 1e-9,
    max: 1e9,
};
const FRACTION: Range = Range::Float { min: 0.0, max: 1.0 };

param_enum! {
    /// The controllers `controller.mode` names.
    pub enum ControllerMode {
        OpenLoop = "open_loop",
        PidMotor = "pid_motor",
        PidBit = "pid_bit",
        GainScheduled = "gain_scheduled",
        StiffPi = "stiff_pi",
        SoftTorque = "soft_torque",
        ZTorque = "ztorque",
    }
}

/// The names `controller.mode` accepts.
pub const CONTROLLER_NAMES: &[&str] = ControllerMode::NAMES;

param_enum! {
    /// Where the loop's bit-speed feedback comes from.
    pub enum BitSpeedSource {
        /// A downhole sensor (or the simulated bit).
        Measured = "measured",
        /// The observer, from surface signals only.
        Observer = "observer",
    }
}

param_enum! {
    /// How gains between breakpoints are found.
    pub enum Interpolation {
        Linear = "linear",
        Switch = "switch",
    }
}

param_enum! {
    /// Whether WOB regulation runs.
    pub enum WobRegulationMode {
        /// On for gain_scheduled only, as in the thesis.
        Auto = "auto",
        On = "on",
        Off = "off",
    }
}

declare_params! {
    /// Speed-controller, gain-schedule, WOB-regulation, baseline and observer parameters.
    pub struct ControllerParams {
        /// Which controller drives the top drive.
        mode: ControllerMode = "controller.mode", default ControllerMode::GainScheduled, unit "-", range Range::OneOf(ControllerMode::NAMES);
        /// Where bit-speed feedback comes from: measured (downhole sensor) or observer (surface signals only).
        bit_speed_source: BitSpeedSource = "controller.bit_speed_source", default BitSpeedSource::Measured, unit "-", range Range::OneOf(BitSpeedSource::NAMES);
        /// pid_motor: proportional gain on top-drive speed error.
        pid_motor_kp: f64 = "pid_motor.kp", default 2000.0, unit "N m s/rad", range GAIN;
        /// pid_motor: integral gain.
        pid_motor_ki: f64 = "pid_motor.ki", default 1000.0, unit "N m/rad", range GAIN;
        /// pid_motor: derivative gain.
        pid_motor_kd: f64 = "pid_motor.kd", default 0.0, unit "N m s^2/rad", range GAIN;
        /// pid_motor: derivative filter bandwidth N.
        pid_motor_derivative_filter: f64 = "pid_motor.derivative_filter", default 20.0, unit "1/s", range POSITIVE;
        /// pid_bit: proportional gain on bit speed error.
        pid_bit_kp: f64 = "pid_bit.kp", default 0.0, unit "N m s/rad", range GAIN;
        /// pid_bit: integral gain.
        pid_bit_ki: f64 = "pid_bit.ki", default 68.9767, unit "N m/rad", range GAIN;
        /// pid_bit: derivative gain.
        pid_bit_kd: f64 = "pid_bit.kd", default 396.7001, unit "N m s^2/rad", range GAIN;
        /// pid_bit: derivative filter bandwidth N.
        pid_bit_derivative_filter: f64 = "pid_bit.derivative_filter", default 20.0, unit "1/s", range POSITIVE;
        /// Scheduling variable: torque_on_bit (simulation, thesis Fig. 3.6) or bit_speed (the rig).
        schedule_variable: ScheduleVariable = "schedule.variable", default ScheduleVariable::TorqueOnBit, unit "-", range Range::OneOf(ScheduleVariable::NAMES);
        /// Between breakpoints: linear interpolation of gains, or switch at each breakpoint.
        schedule_interpolation: Interpolation = "schedule.interpolation", default Interpolation::Linear, unit "-", range Range::OneOf(Interpolation::NAMES);
        /// Breakpoints of the scheduling variable, increasing (N m for TOB, rad/s for bit speed).
        schedule_breakpoints: DoubleArray = "schedule.breakpoints", default [0.0, 100.0, 400.0, 1000.0], unit "N m | rad/s", range Range::Float { min: -1e9, max: 1e9 };
        /// Proportional gain at each breakpoint (first = start-up set, last = load set).
        schedule_kp: DoubleArray = "schedule.kp", default [0.0, 0.0, 0.0, 0.0], unit "N m s/rad", range GAIN;
        /// Integral gain at each breakpoint.
        schedule_ki: DoubleArray = "schedule.ki", default [344.8834, 344.8834, 68.9767, 34.4883], unit "N m/rad", range GAIN;
        /// Derivative gain at each breakpoint.
        schedule_kd: DoubleArray = "schedule.kd", default [396.7001, 396.7001, 396.7001, 274.6385], unit "N m s^2/rad", range GAIN;
        /// Derivative filter bandwidth N of the scheduled PID.
        schedule_derivative_filter: f64 = "schedule.derivative_filter", default 20.0, unit "1/s", range POSITIVE;
        /// Largest rate of change of the setpoint any controller acts on (0 = no limit); the gain schedule's start-up ramp is slower still.
        setpoint_rate: f64 = "limits.setpoint_rate", default 0.0, unit "rad/s^2", range GAIN;
        /// Setpoint ramp rate for a smooth start-up (0 = step).
        startup_ramp_rate: f64 = "startup.ramp_rate", default 0.5, unit "rad/s^2", range GAIN;
        /// WOB regulation: auto (on for gain_scheduled only, as in the thesis), on or off.
        wob_regulation_mode: WobRegulationMode = "wob_regulation.mode", default WobRegulationMode::Auto, unit "-", range Range::OneOf(WobRegulationMode::NAMES);
        /// Cut-off of the Butterworth low-pass on motor torque.
        wob_regulation_cutoff: f64 = "wob_regulation.cutoff_frequency", default 0.5, unit "Hz", range POSITIVE;
        /// Filtered motor torque, as a fraction of the maximum, at which WOB is reduced.
        wob_regulation_threshold: f64 = "wob_regulation.threshold", default 0.9, unit "-", range FRACTION;
        /// Fraction of the maximum below which WOB is restored (hysteresis).
        wob_regulation_release: f64 = "wob_regulation.release", default 0.8, unit "-", range FRACTION;
        /// Rate at which WOB is reduced while over the threshold.
        wob_regulation_reduce_rate: f64 = "wob_regulation.reduce_rate", default 20000.0, unit "N/s", range GAIN;
        /// Largest rate at which WOB is restored.
        wob_regulation_restore_rate: f64 = "wob_regulation.restore_rate", default 5000.0, unit "N/s", range GAIN;
        /// Lowest WOB, as a fraction of the commanded WOB.
        wob_regulation_min_fraction: f64 = "wob_regulation.min_fraction", default 0.2, unit "-", range FRACTION;
        /// Characteristic torsional impedance Z of the string for the baselines; 0 = sqrt(k J2) from the model.
        impedance: f64 = "baseline.impedance", default 0.0, unit "N m s/rad", range GAIN;
        /// stiff_pi: Kp = this x Z (NORCE Simulator4nDOF: 50).
        stiff_pi_kp_per_impedance: f64 = "stiff_pi.kp_per_impedance", default 50.0, unit "-", range GAIN;
        /// stiff_pi: Ki = this x J1 (NORCE: 5).
        stiff_pi_ki_per_inertia: f64 = "stiff_pi.ki_per_inertia", default 5.0, unit "1/s^2", range GAIN;
        /// soft_torque: Kp = this x Z (NORCE: 4).
        soft_torque_kp_per_impedance: f64 = "soft_torque.kp_per_impedance", default 4.0, unit "-", range GAIN;
        /// soft_torque: tuning frequency f, Ki = (2 pi f)^2 J1 (NORCE: 0.2 Hz).
        soft_torque_frequency: f64 = "soft_torque.frequency", default 0.2, unit "Hz", range POSITIVE;
        /// soft_torque: share of the top-drive inertia compensated by feeding back its acceleration.
        soft_torque_inertia_compensation: f64 = "soft_torque.inertia_compensation", default 0.0, unit "-", range FRACTION;
        /// ztorque: speed filter time constant (2 ms).
        ztorque_speed_filter: f64 = "ztorque.speed_filter", default 0.002, unit "s", range POSITIVE;
        /// ztorque: torque filter time constant (5 ms).
        ztorque_torque_filter: f64 = "ztorque.torque_filter", default 0.005, unit "s", range POSITIVE;
        /// ztorque: high-pass time constant of the pipe-torque estimate (20 s).
        ztorque_highpass: f64 = "ztorque.highpass", default 20.0, unit "s", range POSITIVE;
        /// ztorque: weight of the pipe-torque term in the speed error (0.25).
        ztorque_impedance_factor: f64 = "ztorque.impedance_factor", default 0.25, unit "-", range GAIN;
        /// Observer poles as multiples of the string's natural angular frequency.
        observer_pole_scale: f64 = "observer.pole_scale", default 3.0, unit "-", range Range::Float { min: 0.1, max: 100.0 };
        /// Time constant of the drive's current loop turning torque commands into voltage.
        drive_current_time_constant: f64 = "drive.current_time_constant", default 0.005, unit "s", range POSITIVE;
    }
}

impl ControllerParams {
    /// A parameter set of the controller's declarations with its cross-checks installed.
    pub fn param_set() -> ParamSet {
        let mut set = ParamSet::new(Self::SPECS);
        set.add_check(schedule_is_consistent);
        set
    }
}

/// The gain-schedule arrays must describe one schedule: equal lengths, at least one
/// breakpoint, breakpoints strictly increasing.
pub fn schedule_is_consistent(set: &ParamSet) -> Result<(), String> {
    let p = ControllerParams::from_set(set);
    let n = p.schedule_breakpoints.len();
    if n == 0 {
        return Err("schedule.breakpoints must hold at least one breakpoint".into());
    }
    for (name, v) in [
        ("schedule.kp", &p.schedule_kp),
        ("schedule.ki", &p.schedule_ki),
        ("schedule.kd", &p.schedule_kd),
    ] {
        if v.len() != n {
            return Err(format!(
                "{name} has {} entries but schedule.breakpoints has {n}; they must match",
                v.len()
            ));
        }
    }
    if let Some(w) = p.schedule_breakpoints.windows(2).find(|w| w[1] <= w[0]) {
        return Err(format!(
            "schedule.breakpoints must increase strictly ({} is followed by {})",
            w[0], w[1]
        ));
    }
    if p.wob_regulation_release > p.wob_regulation_threshold {
        return Err(format!(
            "wob_regulation.release ({}) must not exceed wob_regulation.threshold ({})",
            p.wob_regulation_release, p.wob_regulation_threshold
        ));
    }
    Ok(())
}
