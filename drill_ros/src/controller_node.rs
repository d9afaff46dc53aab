//! `drill_controller`: the core's [`ControlStack`] as a ROS 2 node, stepped once per
//! `/joint_states` message with the period taken from the message stamps, so that the same loop
//! runs against the simulated string at any real-time factor and against the rig.
//!
//! | direction | name | type |
//! |---|---|---|
//! | sub | `joint_states` | sensor_msgs/JointState (`top_drive_joint`, `bit_joint`) |
//! | sub | `drill/speed_setpoint` | std_msgs/Float64 [rad/s] |
//! | sub | `drill/wob_command` | std_msgs/Float64 [N] |
//! | sub | `drill/torque_on_bit` | drill_msgs/TorqueOnBit: the rig's brake command, which WOB regulation eases there |
//! | pub | `drill/drive_command` | std_msgs/Float64: armature voltage [V], the rig's V_in [V], or a torque source's motor torque [N m] |
//! | pub | `drill/wob_applied` | std_msgs/Float64 [N], the command after WOB regulation |
//! | pub | `drill/brake_relief` | std_msgs/Float64 [N], how far WOB regulation eases the rig's brake; sent when it changes |
//! | pub | `drill/active_schedule` | std_msgs/String, latched: the controller and its gains, YAML |
//!
//! Parameters: every `drill_controller` declaration (`drill_sim params`), live. The plant model
//! the loop needs (inertias, stiffness, motor constants, for the observer and the baselines) is
//! read once from the params files' `model.plant_node` section (default `drill_plant`).
//!
//! Where that section gives the rig's measurement chain (`sensors.sample_rate` > 0), the loop
//! sees what LabVIEW saw: the joint angles go through the chain, polled every 1/fs of the
//! stamps, the loop steps at each poll, and between polls every sample is answered with the
//! held command (so a lockstep plant still gets one answer a sample).

use super::node::{RosNode, StartError};
use super::qos;
use super::topics;
use drill_core::control::{Actuation, ControlStack, ControllerParams, Sensors};
use drill_core::measure::Sampler;
use drill_core::model::{PlantParams, StringParams};
use drill_core::nodes::controller::{param_set, ControllerNodeParams, NODE_NAME, READ_ONLY};
use drill_core::params::apply_file;
use drill_core::safety::{check_setpoint, check_wob, Limits};
use drill_core::sim::Measurement;
use drill_msgs::msg::TorqueOnBit;
use drill_msgs::sensor_msgs::msg::JointState;
use drill_msgs::std_msgs::msg::{Float64, String as RosString};
use ros2_client::log::LogLevel;
use ros2_client::{Publisher, Subscription};
use std::time::Duration;

/// The active schedule as the latched topic carries it (YAML, one key per line).
pub fn describe(cp: &ControllerParams, stack: &ControlStack) -> String {
    let arr = |v: &[f64]| {
        format!(
            "[{}]",
            v.iter()
                .map(|x| format!("{x}"))
                .collect::<Vec<_>>()
                .join(", ")
        )
    };
    format!(
        "controller: {}\nbit_speed_source: {}\nwob_regulation: {}\nschedule:\n  variable: {}\n  interpolation: {}\n  breakpoints: {}\n  kp: {}\n  ki: {}\n  kd: {}\n  derivative_filter: {}\n",
        stack.controller_name(),
        cp.bit_speed_source,
        stack.wob_regulation(),
        cp.schedule.variable,
        cp.schedule.interpolation,
        arr(&cp.schedule.breakpoints),
        arr(&cp.schedule.kp),
        arr(&cp.schedule.ki),
        arr(&cp.schedule.kd),
        cp.schedule.derivative_filter,
    )
}

/// Field `what` (`position`, `velocity` or `effort`) of joint `joint` in a JointState, or why
/// it cannot be read.
fn joint_value(js: &JointState, joint: &str, what: &str) -> Result<f64, String> {
    let i = js
        .name
        .iter()
        .position(|n| n == joint)
        .ok_or_else(|| format!("joint_states without '{joint}'"))?;
    let v = match what {
        "position" => &js.position,
        "velocity" => &js.velocity,
        _ => &js.effort,
    };
    v.get(i)
        .copied()
        .filter(|x| x.is_finite())
        .ok_or_else(|| format!("joint_states {what}[{i}] missing or not finite"))
}

/// Sensors from a JointState, or why the message is unusable.
pub fn sensors(js: &JointState, kt: f64) -> Result<Sensors, String> {
    let get = |joint, what| joint_value(js, joint, what);
    let t = js.header.stamp.sec as f64 + js.header.stamp.nanosec as f64 * 1e-9;
    Ok(Sensors {
        t,
        omega_top: get("top_drive_joint", "velocity")?,
        omega_bit: get("bit_joint", "velocity")?,
        motor_current: get("top_drive_joint", "effort")? / kt,
        torque_on_bit: get("bit_joint", "effort")?,
        brake_command: 0.0,
    })
}

/// The joint angles [rad] of a JointState (top drive, bit), for the measurement chain.
pub fn angles(js: &JointState) -> Result<(f64, f64), String> {
    Ok((
        joint_value(js, "top_drive_joint", "position")?,
        joint_value(js, "bit_joint", "position")?,
    ))
}

pub fn run(argv: impl IntoIterator<Item = String>) -> Result<(), StartError> {
    let mut n = RosNode::start(NODE_NAME, argv, param_set(), READ_ONLY)?;
    let np = ControllerNodeParams::from_set(&n.params);
    // The plant's section of the params files: the model the loop needs and the machine's
    // limits, which bound every setpoint and WOB command before the loop sees it.
    let mut plant_set = drill_core::nodes::plant::param_set();
    let ns = n.args.namespace.clone().unwrap_or_else(|| "/".into());
    for f in n.args.params_files.clone() {
        apply_file(&mut plant_set, &f, &np.plant_node, &ns)
            .map_err(|e| StartError(e.to_string()))?;
    }
    let plant_params = PlantParams::from_set(&plant_set);
    // On a distributed string, the two-inertia string equivalent to it, as in the batch run.
    let plant =
        drill_core::sim::controller_view(&plant_params, &StringParams::from_set(&plant_set))
            .map_err(StartError)?;
    let limits = Limits::from_set(&plant_set);
    // The controller must be one that can command the plant's drive, at start and after any
    // parameter change (a change to one that cannot is refused, the old mode kept).
    let drive = plant_params.drive_kind;
    let fits =
        move |set: &drill_core::params::ParamSet| ControllerParams::from_set(set).mode.fits(drive);
    fits(&n.params).map_err(StartError)?;
    n.params.add_check(fits);
    let mut cp = ControllerParams::from_set(&n.params);
    let mut stack = ControlStack::new(&cp, &plant);
    let mut chain = Measurement::from_params(&plant_params).map(|m| Sampler::new(m.chain));
    let mut held: Option<Actuation> = None;

    let s = qos::stream();
    let mut joint_states: Subscription<JointState> =
        n.subscription::<JointState>(topics::JOINT_STATES.relative(), &s)?;
    let mut setpoint_in: Subscription<Float64> =
        n.subscription::<Float64>(topics::DRILL_SPEED_SETPOINT.relative(), &s)?;
    let mut wob_in: Subscription<Float64> =
        n.subscription::<Float64>(topics::DRILL_WOB_COMMAND.relative(), &s)?;
    // The rig's brake command, which WOB regulation eases there (`wob_regulation.eases`).
    let tob_in: Subscription<TorqueOnBit> =
        n.subscription::<TorqueOnBit>(topics::DRILL_TORQUE_ON_BIT.relative(), &s)?;
    let mut brake_command = 0.0;
    let mut wake = n.wake_on(&mut [&mut joint_states, &mut setpoint_in, &mut wob_in])?;
    let voltage_out: Publisher<Float64> =
        n.publisher::<Float64>(topics::DRILL_DRIVE_COMMAND.relative(), &s)?;
    let wob_out: Publisher<Float64> =
        n.publisher::<Float64>(topics::DRILL_WOB_APPLIED.relative(), &s)?;
    let relief_out: Publisher<Float64> =
        n.publisher::<Float64>(topics::DRILL_BRAKE_RELIEF.relative(), &s)?;
    let mut relief_sent = 0.0;
    let schedule_out: Publisher<RosString> =
        n.publisher(topics::DRILL_ACTIVE_SCHEDULE.relative(), &qos::latched())?;
    let _ = schedule_out.publish(RosString {
        data: describe(&cp, &stack),
    });

    let mut setpoint = check_setpoint(np.setpoint, &limits).map_err(StartError)?;
    let mut wob_command = 0.0;
    let mut last_t: Option<f64> = None;
    n.log(
        LogLevel::Info,
        &format!(
            "controller {} ready (setpoint {setpoint} rad/s){}",
            stack.controller_name(),
            chain.as_ref().map_or(String::new(), |c| {
                let c = c.config();
                format!(
                    "; measurement chain: polls at {} Hz, {} counts/rev, FIR order {}",
                    c.sample_rate, c.counts_per_rev, c.fir_order
                )
            })
        ),
    );
    while n.running() {
        let changed = n.poll_params();
        if !changed.is_empty() {
            cp = ControllerParams::from_set(&n.params);
            let in_place = stack.retune(&cp, &plant);
            let _ = schedule_out.publish(RosString {
                data: describe(&cp, &stack),
            });
            n.log(
                LogLevel::Info,
                &format!(
                    "parameters changed ({}): {}",
                    changed.join(", "),
                    if in_place {
                        "applied in place, bumpless"
                    } else {
                        "controller rebuilt"
                    }
                ),
            );
        }
        while let Ok(Some((m, _))) = setpoint_in.take() {
            match check_setpoint(m.data, &limits) {
                Ok(v) => setpoint = v,
                Err(e) => n.log(
                    LogLevel::Warn,
                    &format!("{e}: refused, keeping {setpoint} rad/s"),
                ),
            }
        }
        while let Ok(Some((m, _))) = wob_in.take() {
            match check_wob(m.data, &limits) {
                Ok(v) => wob_command = v,
                Err(e) => n.log(
                    LogLevel::Warn,
                    &format!("{e}: refused, keeping {wob_command} N"),
                ),
            }
        }
        while let Ok(Some((m, _))) = tob_in.take() {
            if m.brake_command.is_finite() {
                brake_command = m.brake_command;
            }
        }
        let mut got = false;
        while let Ok(Some((js, _))) = joint_states.take() {
            got = true;
            let s = match sensors(&js, plant.kt) {
                Ok(s) => Sensors { brake_command, ..s },
                Err(e) => {
                    n.log(LogLevel::Warn, &format!("{e}; message ignored"));
                    continue;
                }
            };
            let dt = match last_t {
                Some(t0) if s.t > t0 && s.t - t0 <= np.max_period => s.t - t0,
                Some(t0) if s.t <= t0 => {
                    n.log(LogLevel::Warn, &format!("joint_states stamp {} s is not after {t0} s (out of order or clock reset); ignored", s.t));
                    if t0 - s.t > np.max_period {
                        // The plant restarted: start again from its new time.
                        stack.reset();
                        chain.iter_mut().for_each(Sampler::reset);
                        held = None;
                        last_t = Some(s.t);
                    }
                    continue;
                }
                _ => {
                    stack.reset();
                    chain.iter_mut().for_each(Sampler::reset);
                    held = None;
                    last_t = Some(s.t);
                    continue;
                }
            };
            last_t = Some(s.t);
            let act = match chain.as_mut() {
                None => stack.step(&s, setpoint, wob_command, dt),
                Some(c) => {
                    let (top, bit) = match angles(&js) {
                        Ok(a) => a,
                        Err(e) => {
                            n.log(LogLevel::Warn, &format!("{e}; message ignored"));
                            continue;
                        }
                    };
                    match (c.offer(s.t, top, bit), held) {
                        (Some(m), _) => {
                            let seen = Sensors {
                                omega_top: m.omega_top,
                                omega_bit: m.omega_bit,
                                ..s
                            };
                            let ts = c.config().period();
                            let a = stack.step(&seen, setpoint, wob_command, ts);
                            held = Some(a);
                            a
                        }
                        (None, Some(a)) => a,
                        (None, None) => continue,
                    }
                }
            };
            // Ahead of the drive command, which a lockstep plant waits for: the easing is
            // then in place for the step it belongs to. Sent only when it changes.
            if act.brake_relief != relief_sent {
                relief_sent = act.brake_relief;
                let _ = relief_out.publish(Float64 {
                    data: act.brake_relief,
                });
            }
            let _ = voltage_out.publish(Float64 {
                data: act.drive_command(drive),
            });
            let _ = wob_out.publish(Float64 {
                data: act.weight_on_bit,
            });
        }
        if !got {
            // Until the next sample, command or parameter request; the timeout only bounds
            // how late a stop (SIGINT) is seen.
            wake.wait(Duration::from_millis(50));
        }
    }
    n.log(LogLevel::Info, "shutting down");
    Ok(())
}
