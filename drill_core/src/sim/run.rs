pub use super::error::SimError;
use super::record::{sample_buffer, Sample};
use super::stepper::Integrator;
use crate::control::{Actuation, ControlStack, Sensors};
use crate::integrate::StepStats;
use crate::measure::{Chain, ChainConfig, Measured};
use crate::model::{
    idx, BrakeActuator, BrakeCommand, DrillString, HeldInputs, Inputs, PlantParams, State,
};
use std::collections::VecDeque;

/// One simulated experiment.
#[derive(Debug, Clone)]
pub struct RunSpec {
    /// Speed setpoint [rad/s], applied from t = 0.
    pub setpoint: f64,
    /// [s]
    pub duration: f64,
    /// Control and recording period [s].
    pub dt: f64,
    /// Times [s] at which the weight on bit (the load) is applied, and its value [N].
    pub load_at: Option<f64>,
    pub weight_on_bit: f64,
    /// Bit-rock friction coefficient μ.
    pub friction_coefficient: f64,
    /// Brake commands, each issued at its time [s].
    pub brake_events: Vec<(f64, BrakeCommand)>,
    /// Largest brake force [N] the actuator accepts.
    pub brake_max_force: f64,
    pub integrator: Integrator,
    /// Record one sample in this many control periods (1 = every period).
    pub record_every: usize,
    /// Later steps of the commanded weight on bit, `(time [s], WOB [N])`: from each time on the
    /// command is that WOB, whether or not `load_at` has passed. Empty (the default of
    /// [`RunSpec::new`]): the command is `weight_on_bit` from `load_at` on.
    pub wob_steps: Vec<(f64, f64)>,
    /// The rig's instruments between the plant and the controller; `None`: ideal sensors read
    /// every `dt`.
    pub measurement: Option<Measurement>,
}

/// What stands between the plant's true motion and the controller (`sensors.*`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    pub chain: ChainConfig,
    /// From a poll to the drive acting on the answer [s].
    pub latency: f64,
}

impl Measurement {
    /// The chain the parameters describe, or `None` where `sensors.sample_rate` is 0.
    pub fn from_params(p: &PlantParams) -> Option<Self> {
        (p.sensors_sample_rate > 0.0).then(|| Self {
            chain: ChainConfig {
                sample_rate: p.sensors_sample_rate,
                counts_per_rev: p.sensors_counts_per_rev as u32,
                fir_order: p.sensors_fir_order as usize,
                fir_cutoff_ratio: p.sensors_fir_cutoff_ratio,
                twist_average: p.sensors_twist_average as usize,
            },
            latency: p.sensors_latency,
        })
    }
}

impl RunSpec {
    /// The commanded weight on bit at `t` [N]: the last of `wob_steps` reached, else
    /// `weight_on_bit` from `load_at` on, else 0 (times within half a step count as reached).
    pub fn wob_command_at(&self, t: f64) -> f64 {
        let half = 0.5 * self.dt;
        let stepped = self
            .wob_steps
            .iter()
            .filter(|(ts, _)| t >= ts - half)
            .max_by(|a, b| a.0.total_cmp(&b.0))
            .map(|&(_, w)| w);
        let loaded = self.load_at.is_some_and(|tl| t >= tl - half);
        match stepped {
            Some(w) => w,
            None if loaded => self.weight_on_bit,
            None => 0.0,
        }
    }

    /// A run from rest at `setpoint` for `duration`, with the step, load level, friction,
    /// brake limit and integrator of the parameters; no load, no brake.
    pub fn new(p: &PlantParams, setpoint: f64, duration: f64) -> Self {
        Self {
            setpoint,
            duration,
            dt: p.sim_dt,
            load_at: None,
            weight_on_bit: p.bit_rock_weight_on_bit,
            friction_coefficient: p.bit_rock_friction_coefficient,
            brake_events: Vec::new(),
            brake_max_force: p.brake_max_force,
            integrator: Integrator::from_params(p),
            record_every: 1,
            wob_steps: Vec::new(),
            measurement: Measurement::from_params(p),
        }
    }
}

/// A finished run.
#[derive(Debug, Clone)]
pub struct Run {
    pub samples: Vec<Sample>,
    /// Work done by the adaptive integrator, if one was used.
    pub integrator_stats: Option<StepStats>,
}

/// Runs the control loop against `plant` from rest and returns the recorded samples.
///
/// Without a [`Measurement`] the controller reads the true state every `dt` and its answer acts
/// at once. With one, the controller runs at the chain's sample rate on what the chain measured,
/// and its answer reaches the drive `latency` later; the plant is held at the last answer in
/// between (zero-order hold), as the rig's drive held the last PWM value.
pub fn simulate(
    plant: &DrillString,
    ctrl: &mut ControlStack,
    spec: &RunSpec,
) -> Result<Run, SimError> {
    let steps = (spec.duration / spec.dt).round() as usize;
    let every = spec.record_every.max(1);
    let mut out = sample_buffer(steps / every + 1);
    let mut x = State::zeros();
    let mut brake = BrakeActuator::new(spec.brake_max_force);
    let mut events = spec.brake_events.clone();
    events.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut next_event = 0;
    let mut stepper = spec.integrator.stepper();
    ctrl.reset();
    let (poll_every, latency_steps) = match &spec.measurement {
        Some(m) => (
            ((m.chain.period() / spec.dt).round() as usize).max(1),
            (m.latency / spec.dt).round() as usize,
        ),
        None => (1, 0),
    };
    let control_dt = poll_every as f64 * spec.dt;
    let mut chain = spec.measurement.as_ref().map(|m| Chain::new(m.chain));
    let mut measured = Measured::default();
    // Answers on their way to the drive, with the step at which each arrives.
    let mut in_flight: VecDeque<(usize, Actuation)> = VecDeque::new();
    let mut applied = Actuation {
        voltage: 0.0,
        torque_command: None,
        weight_on_bit: 0.0,
        brake_relief: 0.0,
        estimate: Default::default(),
    };
    let mut last_wob = 0.0;
    for n in 0..=steps {
        let t = n as f64 * spec.dt;
        while next_event < events.len() && events[next_event].0 <= t + 0.5 * spec.dt {
            let (te, cmd) = events[next_event];
            brake
                .command(cmd, t)
                .map_err(|e| SimError::Brake { t: te, reason: e.0 })?;
            next_event += 1;
        }
        let wob_command = spec.wob_command_at(t);
        // The torque the contact exerts on the bit right now (rock and, on the rig, the brake
        // that emulates it), for controllers that schedule on it; the ROS plant reports the same.
        // Evaluated only in a period that polls or records: between the chain's polls it is not needed.
        let held = Inputs {
            drive_command: 0.0,
            weight_on_bit: last_wob,
            friction_coefficient: spec.friction_coefficient,
            brake: brake.profile(),
        };
        let mut contact = None;
        let mut contact_now = || *contact.get_or_insert_with(|| plant.outputs(t, &x, &held));
        if n % poll_every == 0 {
            let contact = contact_now();
            let theta_bit = x[idx::THETA_TOP] + x[idx::TWIST];
            measured = match chain.as_mut() {
                Some(c) => c.poll(x[idx::THETA_TOP], theta_bit),
                None => Measured {
                    omega_top: x[idx::OMEGA_TOP],
                    omega_bit: x[idx::OMEGA_BIT],
                    twist: x[idx::TWIST],
                },
            };
            let sensors = Sensors {
                t,
                omega_top: measured.omega_top,
                omega_bit: measured.omega_bit,
                motor_current: plant.motor_current(&x, applied.voltage),
                torque_on_bit: contact.torque_on_bit + contact.brake_torque,
                brake_command: brake.commanded_at(t),
            };
            let act = ctrl.step(&sensors, spec.setpoint, wob_command, control_dt);
            in_flight.push_back((n + latency_steps, act));
        }
        while in_flight.front().is_some_and(|&(due, _)| due <= n) {
            applied = in_flight.pop_front().map(|(_, a)| a).unwrap_or(applied);
        }
        let (va, wob) = (applied.voltage, applied.weight_on_bit);
        // The outputs do not depend on the voltage: unless the WOB or the brake's easing
        // changed, they are `contact`.
        let eased = applied.brake_relief != brake.profile().relief;
        brake.ease(applied.brake_relief);
        let wob_changed = wob != last_wob || eased;
        last_wob = wob;
        let inputs = Inputs {
            drive_command: va,
            weight_on_bit: wob,
            friction_coefficient: spec.friction_coefficient,
            brake: brake.profile(),
        };
        if n % every == 0 {
            let o = if wob_changed {
                plant.outputs(t, &x, &inputs)
            } else {
                contact_now()
            };
            out.push(Sample {
                t,
                setpoint: spec.setpoint,
                omega_top: x[idx::OMEGA_TOP],
                omega_bit: x[idx::OMEGA_BIT],
                theta_top: x[idx::THETA_TOP],
                theta_bit: x[idx::THETA_TOP] + x[idx::TWIST],
                twist: x[idx::TWIST],
                tob: o.torque_on_bit,
                motor_torque: o.motor_torque,
                string_torque: o.string_torque,
                wob,
                current: plant.motor_current(&x, va),
                voltage: va,
                brake_force: o.brake_force,
                brake_torque: o.brake_torque,
                wob_command,
                torque_command: applied.torque_command.unwrap_or(f64::NAN),
                omega_bit_est: applied.estimate.omega_bit,
                tob_est: applied.estimate.torque_on_bit,
                omega_top_measured: measured.omega_top,
                omega_bit_measured: measured.omega_bit,
                twist_measured: measured.twist,
            });
        }
        if n == steps {
            break;
        }
        let sys = HeldInputs { plant, inputs };
        // (n + 1)·dt, not t + dt: the next period must start at the very time this one ends.
        x = stepper.advance(&sys, t, &x, spec.dt, (n + 1) as f64 * spec.dt)?;
        if !x.iter().all(|v| v.is_finite()) {
            return Err(SimError::Diverged(t));
        }
    }
    Ok(Run {
        samples: out,
        integrator_stats: stepper.stats(),
    })
}
