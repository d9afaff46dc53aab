//! The drive: turns a controller's command into the plant's drive command. On the field's DC
//! motor a torque command becomes armature voltage through a current loop; on the rig's
//! speed-loop drive a motor-speed reference becomes V_in through the Arduino's PWM stage.

use crate::model::{DrillString, DriveModel, SpeedLoopDrive};

/// What a controller asks of the motor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Command {
    /// Armature voltage [V], applied as is (the thesis's open loop).
    Voltage(f64),
    /// Motor torque [N m], limited to the motor's maximum and tracked by the current loop.
    Torque(f64),
    /// Motor-shaft speed reference [rad/s] for a drive with its own speed loop, sent as the
    /// V_in that asks for it, within the PWM stage's range.
    MotorSpeed(f64),
}

/// The Arduino's PWM output stage in front of a speed-loop drive (thesis L995, L969): what a
/// count is worth and how many there are. Every V_in a controller sends passes it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PwmStage {
    /// Largest duty the PID may ask for [counts]; the smallest is 0 (the drive only turns forward).
    pub max_counts: f64,
    /// V_in per count [V].
    pub volts_per_count: f64,
    /// Send whole counts only (the Arduino's `analogWrite` takes an integer duty).
    pub whole_counts: bool,
}

impl PwmStage {
    /// The V_in [V] that `counts` become, after the clamp and, if asked, the rounding.
    pub fn voltage(&self, counts: f64) -> f64 {
        let c = counts.clamp(0.0, self.max_counts);
        let c = if self.whole_counts { c.round() } else { c };
        c * self.volts_per_count
    }
}

/// A DC drive's current loop: i_ref = T/kt, tracked with time constant τ.
///
/// Knowing its own motor, the drive cancels the back-emf and resistive drop and moves the
/// current first order towards i_ref, without overshoot, so that the actual motor torque never
/// exceeds a command within the limit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drive {
    pub kt: f64,
    pub ke: f64,
    pub r: f64,
    pub l: f64,
    pub max_torque: f64,
    /// τ [s], at least one control period.
    pub current_time_constant: f64,
    /// The plant's speed loop, when it has one.
    pub speed_loop: Option<SpeedLoopDrive>,
    /// What V_in can be: the PWM stage every speed reference passes through.
    pub pwm: PwmStage,
}

impl Drive {
    pub fn new(plant: &DrillString, current_time_constant: f64, pwm: PwmStage) -> Self {
        Self {
            kt: plant.kt,
            ke: plant.ke,
            r: plant.r,
            l: plant.l,
            max_torque: plant.max_torque,
            current_time_constant,
            speed_loop: match plant.drive {
                DriveModel::SpeedLoop(d) => Some(d),
                DriveModel::DcMotor => None,
            },
            pwm,
        }
    }

    /// The largest motor-speed reference the PWM stage can send [rad/s]; 0 without a speed loop.
    pub fn max_speed_reference(&self) -> f64 {
        self.speed_loop.map_or(0.0, |d| {
            d.reference(self.pwm.max_counts * self.pwm.volts_per_count)
        })
    }

    /// The torque a command actually asks for, after the motor's limit.
    pub fn limit(&self, torque: f64) -> f64 {
        torque.clamp(-self.max_torque, self.max_torque)
    }

    /// The armature voltage for a command, given the measured current and top-drive speed.
    pub fn voltage(&self, cmd: Command, current: f64, omega_top: f64, dt: f64) -> f64 {
        match cmd {
            Command::Voltage(v) => v,
            // Controllers that send speed references are only built for a speed-loop plant
            // (ControllerMode::fits); without one there is nothing to ask, so 0 V.
            Command::MotorSpeed(w) => self.speed_loop.map_or(0.0, |d| {
                self.pwm
                    .voltage(d.command_for(w) / self.pwm.volts_per_count)
            }),
            Command::Torque(t) => {
                let i_ref = self.limit(t) / self.kt;
                let tau = self.current_time_constant.max(dt);
                // Where the current should be after this period: first order towards i_ref.
                let target = current + (i_ref - current) * -(-dt / tau).exp_m1();
                // The held voltage that lands exactly there through L i' = va − R i − ke ω
                // (ω frozen over the period); the current moves monotonically, so it never
                // overshoots i_ref, whatever L/R is beside the period.
                let g = -(-self.r * dt / self.l).exp_m1();
                self.ke * omega_top + self.r * current + self.r * (target - current) / g
            }
        }
    }
}
