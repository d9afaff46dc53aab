//! The control loop against a distributed string: the same [`ControlStack`], the same
//! [`RunSpec`] and the same [`Sample`] rows as [`super::simulate`] on the two-DOF string.
//!
//! The top drive is a torque source: the controller's torque command (after the motor limit)
//! is the motor torque on the top drive's inertia for the whole control period, and the
//! scheme sub-steps inside [`DistributedString::step`]. Columns the distributed string has no
//! counterpart for are recorded as NaN (`current`, `voltage`) or 0 (`brake_force`,
//! `brake_torque`: no brake; `wob`, `wob_command` off bottom). On bottom the bit torque is the
//! thesis's law at the applied weight on bit, solved with the bit face's wave relation.

use super::error::SimError;
use super::record::{sample_buffer, Sample};
use super::run::{Run, RunSpec};
use crate::control::{ControlStack, Sensors};
use crate::model::distributed::{
    BitBoundary, DistributedConfig, DistributedString, SpeedLaw, TopBoundary,
};
use crate::model::friction::{FrictionLaw, ThesisTob};
use crate::model::{BitPlacement, DrillString, PlantParams, StringModel, StringParams};

/// A distributed string ready to run, and what its controllers are built against.
#[derive(Debug, Clone)]
pub struct DistributedPlant {
    /// The string at rest; every run starts from a copy of it.
    pub string: DistributedString,
    pub bit: BitPlacement,
    /// On bottom: the torque-on-bit law and the bit radius [m] (scale μ·WOB·R_b).
    tob: ThesisTob,
    bit_radius: f64,
    /// [N m/A] the motor's torque constant, only to report the torque to the control stack as
    /// the current its observer and WOB regulation read (i = T/kt).
    pub kt: f64,
    /// The two-DOF view the controllers are tuned from (torque limit, inertias, impedance):
    /// the file's plant parameters with the string's equivalent stiffness and bit inertia
    /// ([`DistributedConfig::two_dof_equivalent`](crate::model::distributed::DistributedConfig::two_dof_equivalent)).
    pub controller_view: DrillString,
}

impl DistributedPlant {
    /// The string of `s` on the top drive of `p` (`top_drive.inertia`); refused with the
    /// parameter's name and the reason.
    pub fn new(p: &PlantParams, s: &StringParams) -> Result<Self, String> {
        let config = s.distributed_config(p.top_drive_inertia)?;
        let controller_view = two_dof_view(p, &config);
        let string = DistributedString::new(config).map_err(|e| e.to_string())?;
        Ok(Self {
            string,
            bit: s.bit,
            tob: ThesisTob {
                velocity_threshold: p.bit_rock_velocity_threshold,
            },
            bit_radius: p.bit_radius,
            kt: p.motor_torque_constant,
            controller_view,
        })
    }

    /// Advances `s` by one control period `dt` [s] under `motor_torque` [N m] on the top drive,
    /// with `wob` [N] on the bit at rock friction `mu` when the bit is on bottom: the one
    /// step the batch run and the live plant both take.
    pub fn advance(
        &self,
        s: &mut DistributedString,
        motor_torque: f64,
        wob: f64,
        mu: f64,
        dt: f64,
    ) -> Result<(), SimError> {
        let (law, scale) = (self.tob, mu * wob * self.bit_radius);
        let mut rock = SpeedLaw(move |w: f64| law.torque(w, scale, 0.0));
        // With no weight on it the bit is free, exactly.
        let bit = match self.bit {
            BitPlacement::OnBottom if scale != 0.0 => BitBoundary::Law(&mut rock),
            _ => BitBoundary::OffBottom,
        };
        s.step(TopBoundary::MotorTorque(motor_torque), bit, dt)?;
        Ok(())
    }

    /// How a control period `dt` is split: sub-steps and their length [s].
    pub fn substeps(&self, dt: f64) -> Result<(usize, f64), SimError> {
        Ok(self.string.substeps_for(dt)?)
    }
}

/// The file's plant parameters with the distributed string's equivalent stiffness and bit
/// inertia: the controllers and the observer see the two-inertia string closest to this one,
/// not the two-DOF parameters of the file (which describe another string).
fn two_dof_view(p: &PlantParams, config: &DistributedConfig) -> DrillString {
    let mut view = p.clone();
    (view.string_stiffness, view.bit_inertia) = config.two_dof_equivalent();
    DrillString::new(&view)
}

/// The two-inertia string a controller of `p` and `s` is built against: the thesis's string
/// itself, or the distributed string's equivalent ([`DistributedPlant::controller_view`]).
/// The controller node builds its loop on it, as the batch run does.
pub fn controller_view(p: &PlantParams, s: &StringParams) -> Result<DrillString, String> {
    match s.model {
        StringModel::TwoDof => Ok(DrillString::new(p)),
        StringModel::Distributed => {
            Ok(two_dof_view(p, &s.distributed_config(p.top_drive_inertia)?))
        }
    }
}

/// What a distributed run cannot take from a [`RunSpec`], refused rather than ignored.
fn refuse_unsupported(spec: &RunSpec, bit: BitPlacement) -> Result<(), SimError> {
    let loaded = spec.load_at.is_some() || !spec.wob_steps.is_empty();
    let why = if !spec.brake_events.is_empty() {
        "the distributed string has no brake: drop --brake"
    } else if loaded && bit == BitPlacement::OffBottom {
        "distributed.bit is off_bottom: there is no weight on bit to apply (drop --load-at)"
    } else if spec.measurement.is_some() {
        "the measurement chain (sensors.sample_rate > 0) is not wired to the distributed \
         string: set sensors.sample_rate to 0"
    } else {
        return Ok(());
    };
    Err(SimError::Unsupported(why.into()))
}

/// Runs the control loop against a fresh copy of `plant` from rest and records a sample
/// every `spec.record_every` periods, as [`super::simulate`] does for the two-DOF string.
/// `spec.integrator` does not apply: the scheme is its own integrator.
pub fn simulate_distributed(
    plant: &DistributedPlant,
    ctrl: &mut ControlStack,
    spec: &RunSpec,
) -> Result<Run, SimError> {
    refuse_unsupported(spec, plant.bit)?;
    let steps = (spec.duration / spec.dt).round() as usize;
    let every = spec.record_every.max(1);
    let mut out = sample_buffer(steps / every + 1);
    let mut s = plant.string.clone();
    ctrl.reset();
    let mut motor_torque = 0.0;
    for n in 0..=steps {
        let t = n as f64 * spec.dt;
        let wob_command = spec.wob_command_at(t);
        let (omega_top, omega_bit) = (s.top_drive_speed(), s.bit_speed());
        let sensors = Sensors {
            t,
            omega_top,
            omega_bit,
            motor_current: motor_torque / plant.kt,
            torque_on_bit: s.bit_torque(),
            brake_command: 0.0,
        };
        let act = ctrl.step(&sensors, spec.setpoint, wob_command, spec.dt);
        let wob = act.weight_on_bit;
        motor_torque = act.torque_command.ok_or_else(|| {
            SimError::Unsupported(format!(
                "controller '{}' commands a voltage, and the distributed top drive is a torque \
                 source: use a torque controller",
                ctrl.controller_name()
            ))
        })?;
        if n % every == 0 {
            out.push(Sample {
                t,
                setpoint: spec.setpoint,
                omega_top,
                omega_bit,
                theta_top: s.top_angle(),
                theta_bit: s.bit_angle(),
                twist: s.bit_angle() - s.top_angle(),
                tob: s.bit_torque(),
                motor_torque,
                string_torque: s.top_torque(),
                wob,
                current: f64::NAN,
                voltage: f64::NAN,
                brake_force: 0.0,
                brake_torque: 0.0,
                wob_command,
                torque_command: motor_torque,
                omega_bit_est: act.estimate.omega_bit,
                tob_est: act.estimate.torque_on_bit,
                omega_top_measured: omega_top,
                omega_bit_measured: omega_bit,
                twist_measured: s.bit_angle() - s.top_angle(),
            });
        }
        if n == steps {
            break;
        }
        plant.advance(
            &mut s,
            motor_torque,
            wob,
            spec.friction_coefficient,
            spec.dt,
        )?;
        if !(s.top_drive_speed().is_finite() && s.bit_speed().is_finite()) {
            return Err(SimError::Diverged(t));
        }
    }
    Ok(Run {
        samples: out,
        integrator_stats: None,
    })
}
