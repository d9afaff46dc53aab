//! The controllers' parameters (node `drill_controller`), each declared once. Defaults are the
//! field-set values of `params/field.yaml`, where the way they were found is written down.

use crate::control::{
    PidGains, PwmStage, Schedule, ScheduleVariable, WobRegulatorConfig, ZTorqueFilters,
};
use crate::params::{DoubleArray, ParamSet, Range};
use crate::{declare_params, param_enum};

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
        /// The thesis's rig controller: PID on bit speed in PWM counts, sent as the drive's V_in.
        PidPwm = "pid_pwm",
        GainScheduled = "gain_scheduled",
        StiffPi = "stiff_pi",
        SoftTorque = "soft_torque",
        ZTorque = "ztorque",
    }
}

impl ControllerMode {
    /// Whether this controller can command `drive`: torque commands go through the DC drive's
    /// current loop or are a torque source's torque, PWM counts are a speed-loop drive's
    /// setpoint, the open loop's voltage fits the DC motor and the speed loop, and the gain
    /// schedule (torque, or a speed reference on a speed loop) commands any.
    pub fn fits(self, drive: crate::model::DriveKind) -> Result<(), String> {
        use crate::model::DriveKind;
        let ok = match self {
            ControllerMode::GainScheduled => true,
            ControllerMode::OpenLoop => drive != DriveKind::TorqueSource,
            ControllerMode::PidPwm => drive == DriveKind::SpeedLoop,
            _ => drive != DriveKind::SpeedLoop,
        };
        if ok {
            Ok(())
        } else {
            Err(format!(
                "controller.mode '{}' cannot command drive.kind '{}': {}",
                self.name(),
                drive.name(),
                match self {
                    ControllerMode::PidPwm => "pid_pwm sends a speed-loop drive's setpoint (use open_loop or a torque controller on dc_motor)",
                    ControllerMode::OpenLoop => "open_loop sends an armature voltage, and a torque source takes torque commands (use a torque controller)",
                    _ => "torque controllers need the DC drive's current loop (on speed_loop use open_loop, gain_scheduled or pid_pwm)",
                }
            ))
        }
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

param_enum! {
    /// What WOB regulation eases when the motor nears its torque limit.
    pub enum WobRegulationTarget {
        /// The weight on bit, as on the field.
        WeightOnBit = "weight_on_bit",
        /// The brake force: the lab rig's bit-rock contact is its brake, and there WOB
        /// regulation means easing the brake (thesis L1043).
        Brake = "brake",
    }
}

declare_params! {
    /// pid_motor: a PID on top-drive speed.
    pub struct PidMotorParams {
        /// pid_motor: proportional gain on top-drive speed error.
        kp: f64 = "pid_motor.kp", default 2000.0, unit "N m s/rad", range GAIN;
        /// pid_motor: integral gain.
        ki: f64 = "pid_motor.ki", default 1000.0, unit "N m/rad", range GAIN;
        /// pid_motor: derivative gain.
        kd: f64 = "pid_motor.kd", default 0.0, unit "N m s^2/rad", range GAIN;
        /// pid_motor: derivative filter bandwidth N.
        derivative_filter: f64 = "pid_motor.derivative_filter", default 20.0, unit "1/s", range POSITIVE;
    }
}

declare_params! {
    /// pid_bit: a PID on bit speed.
    pub struct PidBitParams {
        /// pid_bit: proportional gain on bit speed error.
        kp: f64 = "pid_bit.kp", default 0.0, unit "N m s/rad", range GAIN;
        /// pid_bit: integral gain.
        ki: f64 = "pid_bit.ki", default 68.9767, unit "N m/rad", range GAIN;
        /// pid_bit: derivative gain.
        kd: f64 = "pid_bit.kd", default 396.7001, unit "N m s^2/rad", range GAIN;
        /// pid_bit: derivative filter bandwidth N.
        derivative_filter: f64 = "pid_bit.derivative_filter", default 20.0, unit "1/s", range POSITIVE;
    }
}

declare_params! {
    /// pid_pwm: the thesis's rig controller, a PID on bit speed whose output is PWM counts. The
    /// defaults are Table 4.2's "closed loop with PWM" gains (L1027-1029), P 0.01, I 0.02 and
    /// D 0.0001, read as counts per rpm (inferred: the table prints no units) and stated here per
    /// rad/s: x 60/(2 pi).
    pub struct PidPwmParams {
        /// pid_pwm: proportional gain, PWM counts per rad/s of bit-speed error.
        kp: f64 = "pid_pwm.kp", default 0.095493, unit "counts s/rad", range GAIN;
        /// pid_pwm: integral gain.
        ki: f64 = "pid_pwm.ki", default 0.190986, unit "counts/rad", range GAIN;
        /// pid_pwm: derivative gain.
        kd: f64 = "pid_pwm.kd", default 0.000955, unit "counts s^2/rad", range GAIN;
        /// pid_pwm: derivative filter bandwidth N (Table 4.2 prints none for the PWM gains).
        derivative_filter: f64 = "pid_pwm.derivative_filter", default 20.0, unit "1/s", range POSITIVE;
        /// pid_pwm: largest PWM duty; LabVIEW clamped the PID output to 0-20 (L995). Every V_in sent to a speed-loop drive passes this stage (gain_scheduled's too).
        max_counts: f64 = "pid_pwm.max_counts", default 20.0, unit "counts", range Range::Float { min: 1.0, max: 255.0 };
        /// pid_pwm: V_in per PWM count: 8-bit PWM of 5 V (inferred).
        volts_per_count: f64 = "pid_pwm.volts_per_count", default 0.019608, unit "V", range POSITIVE;
        /// pid_pwm: send whole counts only (inferred reading of Table 4.4's voltages; off by default).
        whole_counts: bool = "pid_pwm.whole_counts", default false, unit "-", range Range::Any;
    }
}

declare_params! {
    /// gain_scheduled: the gain schedule (thesis §3.6).
    pub struct ScheduleParams {
        /// Scheduling variable: torque_on_bit (simulation, thesis Fig. 3.6) or bit_speed (the rig).
        variable: ScheduleVariable = "schedule.variable", default ScheduleVariable::TorqueOnBit, unit "-", range Range::OneOf(ScheduleVariable::NAMES);
        /// Between breakpoints: linear interpolation of gains, or switch at each breakpoint.
        interpolation: Interpolation = "schedule.interpolation", default Interpolation::Linear, unit "-", range Range::OneOf(Interpolation::NAMES);
        /// Breakpoints of the scheduling variable, increasing (N m for TOB, rad/s for bit speed).
        breakpoints: DoubleArray = "schedule.breakpoints", default [0.0, 100.0, 400.0, 1000.0], unit "N m | rad/s", range Range::Float { min: -1e9, max: 1e9 };
        /// Proportional gain at each breakpoint (first = start-up set, last = load set); on a speed-loop drive, rad/s of motor-speed reference per rad/s of bit-speed error.
        kp: DoubleArray = "schedule.kp", default [0.0, 0.0, 0.0, 0.0], unit "N m s/rad | -", range GAIN;
        /// Integral gain at each breakpoint (on a speed-loop drive, per second).
        ki: DoubleArray = "schedule.ki", default [344.8834, 344.8834, 68.9767, 34.4883], unit "N m/rad | 1/s", range GAIN;
        /// Derivative gain at each breakpoint (on a speed-loop drive, in seconds).
        kd: DoubleArray = "schedule.kd", default [396.7001, 396.7001, 396.7001, 274.6385], unit "N m s^2/rad | s", range GAIN;
        /// Derivative filter bandwidth N of the scheduled PID.
        derivative_filter: f64 = "schedule.derivative_filter", default 20.0, unit "1/s", range POSITIVE;
        /// Top-drive speed the gain schedule never drives past: its torque ceiling fades to 0 over the last 10 % below it (a speed-loop drive's reference is capped at it). Keep it below the plant's limits.max_top_drive_speed, so that a breakaway is backed off before the supervisor trips the plant; 22.5 is 90 % of the field set's 25.
        top_drive_speed_limit: f64 = "schedule.top_drive_speed_limit", default 22.5, unit "rad/s", range POSITIVE;
    }
}

declare_params! {
    /// WOB regulation: easing the weight on bit (or the rig's brake) when the motor torque nears its limit.
    pub struct WobRegulationParams {
        /// WOB regulation: auto (on for gain_scheduled only, as in the thesis), on or off.
        mode: WobRegulationMode = "wob_regulation.mode", default WobRegulationMode::Auto, unit "-", range Range::OneOf(WobRegulationMode::NAMES);
        /// What WOB regulation eases: weight_on_bit (the field) or brake (the lab rig, whose bit-rock contact is its brake: the brake force the operator commanded is eased, thesis L1043).
        eases: WobRegulationTarget = "wob_regulation.eases", default WobRegulationTarget::WeightOnBit, unit "-", range Range::OneOf(WobRegulationTarget::NAMES);
        /// Cut-off of the Butterworth low-pass on motor torque.
        cutoff: f64 = "wob_regulation.cutoff_frequency", default 0.5, unit "Hz", range POSITIVE;
        /// Filtered motor torque, as a fraction of the maximum, at which WOB is reduced.
        threshold: f64 = "wob_regulation.threshold", default 0.9, unit "-", range FRACTION;
        /// Fraction of the maximum below which WOB is restored (hysteresis).
        release: f64 = "wob_regulation.release", default 0.8, unit "-", range FRACTION;
        /// Rate at which WOB is reduced while over the threshold.
        reduce_rate: f64 = "wob_regulation.reduce_rate", default 20000.0, unit "N/s", range GAIN;
        /// Largest rate at which WOB is restored.
        restore_rate: f64 = "wob_regulation.restore_rate", default 5000.0, unit "N/s", range GAIN;
        /// Lowest WOB, as a fraction of the commanded WOB.
        min_fraction: f64 = "wob_regulation.min_fraction", default 0.2, unit "-", range FRACTION;
    }
}

declare_params! {
    /// stiff_pi (and ztorque's PI): gains scaled by the string.
    pub struct StiffPiParams {
        /// stiff_pi: Kp = this x Z (NORCE Simulator4nDOF: 50).
        kp_per_impedance: f64 = "stiff_pi.kp_per_impedance", default 50.0, unit "-", range GAIN;
        /// stiff_pi: Ki = this x J1 (NORCE: 5).
        ki_per_inertia: f64 = "stiff_pi.ki_per_inertia", default 5.0, unit "1/s^2", range GAIN;
    }
}

declare_params! {
    /// soft_torque: the tuned soft-torque PI.
    pub struct SoftTorqueParams {
        /// soft_torque: Kp = this x Z (NORCE: 4).
        kp_per_impedance: f64 = "soft_torque.kp_per_impedance", default 4.0, unit "-", range GAIN;
        /// soft_torque: tuning frequency f, Ki = (2 pi f)^2 J1 (NORCE: 0.2 Hz).
        frequency: f64 = "soft_torque.frequency", default 0.2, unit "Hz", range POSITIVE;
        /// soft_torque: share of the top-drive inertia compensated by feeding back its acceleration.
        inertia_compensation: f64 = "soft_torque.inertia_compensation", default 0.0, unit "-", range FRACTION;
    }
}

declare_params! {
    /// ztorque: the filters and the impedance weight.
    pub struct ZTorqueParams {
        /// ztorque: speed filter time constant (2 ms).
        speed_filter: f64 = "ztorque.speed_filter", default 0.002, unit "s", range POSITIVE;
        /// ztorque: torque filter time constant (5 ms).
        torque_filter: f64 = "ztorque.torque_filter", default 0.005, unit "s", range POSITIVE;
        /// ztorque: high-pass time constant of the pipe-torque estimate (20 s).
        highpass: f64 = "ztorque.highpass", default 20.0, unit "s", range POSITIVE;
        /// ztorque: weight of the pipe-torque term in the speed error (0.25).
        impedance_factor: f64 = "ztorque.impedance_factor", default 0.25, unit "-", range GAIN;
    }
}

declare_params! {
    /// Speed-controller, gain-schedule, WOB-regulation, baseline and observer parameters, the
    /// gains of each controller grouped.
    pub struct ControllerParams {
        /// Which controller drives the top drive.
        mode: ControllerMode = "controller.mode", default ControllerMode::GainScheduled, unit "-", range Range::OneOf(ControllerMode::NAMES);
        /// Where bit-speed feedback comes from: measured (downhole sensor) or observer (surface signals only).
        bit_speed_source: BitSpeedSource = "controller.bit_speed_source", default BitSpeedSource::Measured, unit "-", range Range::OneOf(BitSpeedSource::NAMES);
        /// Largest rate of change of the setpoint any controller acts on (0 = no limit); the gain schedule's start-up ramp is slower still.
        setpoint_rate: f64 = "limits.setpoint_rate", default 0.0, unit "rad/s^2", range GAIN;
        /// Time constant tau of a first-order filter on the setpoint every controller acts on, after the rate limit: each period the filtered setpoint moves dt/tau of the way (0 = no filter). Aarsnes & Shor's top drive filters its setpoint so, with 1 s (their MAIN.m line 103).
        setpoint_time_constant: f64 = "setpoint.filter_time_constant", default 0.0, unit "s", range GAIN;
        /// Setpoint ramp rate for a smooth start-up (0 = step).
        startup_ramp_rate: f64 = "startup.ramp_rate", default 0.5, unit "rad/s^2", range GAIN;
        /// Characteristic torsional impedance Z of the string for the baselines; 0 = sqrt(k J2) from the model.
        impedance: f64 = "baseline.impedance", default 0.0, unit "N m s/rad", range GAIN;
        /// Observer poles as multiples of the string's natural angular frequency.
        observer_pole_scale: f64 = "observer.pole_scale", default 3.0, unit "-", range Range::Float { min: 0.1, max: 100.0 };
        /// Time constant of the drive's current loop turning torque commands into voltage.
        drive_current_time_constant: f64 = "drive.current_time_constant", default 0.005, unit "s", range POSITIVE;
    }
    groups {
        pid_motor: PidMotorParams,
        pid_bit: PidBitParams,
        pid_pwm: PidPwmParams,
        schedule: ScheduleParams,
        wob_regulation: WobRegulationParams,
        stiff_pi: StiffPiParams,
        soft_torque: SoftTorqueParams,
        ztorque: ZTorqueParams,
    }
}

impl ControllerParams {
    /// A parameter set of the controller's declarations with its cross-checks installed.
    pub fn param_set() -> ParamSet {
        let mut set = Self::param_set_of();
        set.add_check(schedule_is_consistent);
        set
    }
}

/// The gain-schedule arrays must describe one schedule: equal lengths, at least one
/// breakpoint, breakpoints strictly increasing.
pub fn schedule_is_consistent(set: &ParamSet) -> Result<(), String> {
    let p = ControllerParams::from_set(set);
    let n = p.schedule.breakpoints.len();
    if n == 0 {
        return Err("schedule.breakpoints must hold at least one breakpoint".into());
    }
    for (name, v) in [
        ("schedule.kp", &p.schedule.kp),
        ("schedule.ki", &p.schedule.ki),
        ("schedule.kd", &p.schedule.kd),
    ] {
        if v.len() != n {
            return Err(format!(
                "{name} has {} entries but schedule.breakpoints has {n}; they must match",
                v.len()
            ));
        }
    }
    if let Some(w) = p.schedule.breakpoints.windows(2).find(|w| w[1] <= w[0]) {
        return Err(format!(
            "schedule.breakpoints must increase strictly ({} is followed by {})",
            w[0], w[1]
        ));
    }
    if p.wob_regulation.release > p.wob_regulation.threshold {
        return Err(format!(
            "wob_regulation.release ({}) must not exceed wob_regulation.threshold ({})",
            p.wob_regulation.release, p.wob_regulation.threshold
        ));
    }
    Ok(())
}

/// `gains()` for the parameter groups of one PID (kp, ki, kd, derivative_filter).
macro_rules! pid_gains {
    ($($group:ty),+) => {$(
        impl $group {
            /// The PID's gains.
            pub fn gains(&self) -> PidGains {
                PidGains {
                    kp: self.kp,
                    ki: self.ki,
                    kd: self.kd,
                    n: self.derivative_filter,
                }
            }
        }
    )+};
}

pid_gains!(PidMotorParams, PidBitParams, PidPwmParams);

impl PidPwmParams {
    /// The output stage.
    pub fn stage(&self) -> PwmStage {
        PwmStage {
            max_counts: self.max_counts,
            volts_per_count: self.volts_per_count,
            whole_counts: self.whole_counts,
        }
    }
}

impl ScheduleParams {
    /// The gains at breakpoint `i`.
    pub fn gains_at(&self, i: usize) -> PidGains {
        PidGains {
            kp: self.kp[i],
            ki: self.ki[i],
            kd: self.kd[i],
            n: self.derivative_filter,
        }
    }

    /// Sets the gains at breakpoint `i` (the derivative filter is the schedule's own).
    pub fn set_gains_at(&mut self, i: usize, g: &PidGains) {
        self.kp[i] = g.kp;
        self.ki[i] = g.ki;
        self.kd[i] = g.kd;
    }

    /// The schedule these parameters describe.
    pub fn schedule(&self) -> Schedule {
        Schedule {
            variable: self.variable,
            interpolate: self.interpolation == Interpolation::Linear,
            breakpoints: self.breakpoints.clone(),
            gains: (0..self.breakpoints.len())
                .map(|i| self.gains_at(i))
                .collect(),
        }
    }
}

impl WobRegulationParams {
    /// The regulator's configuration for a motor of `max_torque` [N m].
    pub fn config(&self, max_torque: f64) -> WobRegulatorConfig {
        WobRegulatorConfig {
            cutoff: self.cutoff,
            threshold: self.threshold,
            release: self.release,
            reduce_rate: self.reduce_rate,
            restore_rate: self.restore_rate,
            min_fraction: self.min_fraction,
            max_torque,
        }
    }
}

impl ZTorqueParams {
    /// The filters' time constants and the impedance weight.
    pub fn filters(&self) -> ZTorqueFilters {
        ZTorqueFilters {
            speed: self.speed_filter,
            torque: self.torque_filter,
            highpass: self.highpass,
            factor: self.impedance_factor,
        }
    }
}
