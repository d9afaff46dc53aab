//! `drill_plant`: the simulated string as a ROS 2 node. Steps [`LivePlant`] at `sim.dt`, paced
//! to `node.real_time_factor` times real time, and publishes what a rig's sensors would.
//!
//! | direction | name | type |
//! |---|---|---|
//! | pub | `joint_states` | sensor_msgs/JointState: `top_drive_joint`, `bit_joint`; effort = motor torque, TOB |
//! | pub | `drill/torque_on_bit` | drill_msgs/TorqueOnBit |
//! | pub | `drill/string_torsion` | drill_msgs/StringTorsion |
//! | pub | `drill/weight_on_bit` | std_msgs/Float64, the WOB acting at the bit [N] |
//! | pub | `drill/string_profile` | drill_msgs/StringProfile, on a distributed string at `node.profile_rate` |
//! | pub | `/clock` | rosgraph_msgs/Clock, when `node.publish_clock` |
//! | sub | `drill/drive_command` | std_msgs/Float64, from the controller: armature voltage [V], the rig's V_in [V] or the torque source's motor torque [N m] |
//! | sub | `drill/wob_applied` | std_msgs/Float64 [N], from the controller (after WOB regulation) |
//! | sub | `drill/brake_relief` | std_msgs/Float64 [N], from the controller: how far its WOB regulation eases the rig's brake |
//! | srv | `drill/trigger_brake` | drill_msgs/TriggerBrake |
//! | pub | `drill/safety` | drill_msgs/SafetyState, latched: normal, watchdog or tripped, and why |
//! | srv | `drill/reset_trip` | drill_msgs/ResetTrip: clears a latched trip once its cause has gone |
//!
//! TOB here is the whole contact torque on the bit: rock and, on the lab rig, the brake that
//! emulates it (the batch runner gives its controllers the same).
//!
//! Every step passes the [`Supervisor`]: the machine limits (`limits.*`) trip the drive, and a
//! controller silent for `watchdog.timeout` has its last voltage ramped to 0.

use super::node::{RosNode, StartError};
use super::qos;
use super::topics;
use drill_core::model::{BrakeCommand, PlantParams, StringParams};
use drill_core::nodes::plant::{param_set, read_only, PlantNodeParams, NODE_NAME};
use drill_core::safety::{check_wob, Limits, Protection, Supervisor};
use drill_core::sim::live::{LivePlant, Profile, Snapshot};
use drill_msgs::builtin_interfaces::msg::Time;
use drill_msgs::msg::{SafetyState, StringProfile, StringTorsion, TorqueOnBit};
use drill_msgs::rosgraph_msgs::msg::Clock;
use drill_msgs::sensor_msgs::msg::JointState;
use drill_msgs::srv::{
    ResetTripRequest, ResetTripResponse, TriggerBrakeRequest, TriggerBrakeResponse,
};
use drill_msgs::std_msgs::msg::{Float64, Header};
use ros2_client::log::LogLevel;
use ros2_client::{Name, Publisher, ServiceMapping, ServiceTypeName, Subscription};
use std::time::{Duration, Instant};

struct Io {
    joint_states: Publisher<JointState>,
    tob: Publisher<TorqueOnBit>,
    torsion: Publisher<StringTorsion>,
    wob: Publisher<Float64>,
    profile: Option<Publisher<StringProfile>>,
    clock: Option<Publisher<Clock>>,
    voltage: Subscription<Float64>,
    wob_in: Subscription<Float64>,
    relief_in: Subscription<Float64>,
    brake: ros2_client::Server<TriggerBrakeRequest, TriggerBrakeResponse>,
    safety: Publisher<SafetyState>,
    reset: ros2_client::Server<ResetTripRequest, ResetTripResponse>,
}

fn open(n: &mut RosNode, clock: bool, profile: bool) -> Result<Io, StartError> {
    let s = qos::stream();
    let joint_states = n.publisher::<JointState>(topics::JOINT_STATES.relative(), &s)?;
    let tob = n.publisher::<TorqueOnBit>(topics::DRILL_TORQUE_ON_BIT.relative(), &s)?;
    let torsion = n.publisher::<StringTorsion>(topics::DRILL_STRING_TORSION.relative(), &s)?;
    let wob = n.publisher::<Float64>(topics::DRILL_WEIGHT_ON_BIT.relative(), &s)?;
    // Only a distributed string has a profile. (Created but never written on the two-DOF
    // string, the writer went unseen by an rclpy participant started after it in 2-4 of 8
    // start-ups, which a listing of the graph then lacks.)
    let profile = if profile {
        Some(
            n.publisher::<StringProfile>(topics::DRILL_STRING_PROFILE.relative(), &qos::spectra())?,
        )
    } else {
        None
    };
    let clock = if clock {
        Some(n.publisher::<Clock>(topics::CLOCK.name, &qos::clock())?)
    } else {
        None
    };
    let voltage = n.subscription::<Float64>(topics::DRILL_DRIVE_COMMAND.relative(), &s)?;
    let wob_in = n.subscription::<Float64>(topics::DRILL_WOB_APPLIED.relative(), &s)?;
    let relief_in = n.subscription::<Float64>(topics::DRILL_BRAKE_RELIEF.relative(), &s)?;
    let srv = n.resolve(topics::DRILL_TRIGGER_BRAKE.relative());
    let brake = n
        .node
        .create_server(
            ServiceMapping::Enhanced,
            &Name::parse(&srv).map_err(|e| StartError(format!("{srv}: {e:?}")))?,
            &ServiceTypeName::new("drill_msgs", "TriggerBrake"),
            qos::services(),
            qos::services(),
        )
        .map_err(err("trigger_brake"))?;
    let safety = n.publisher::<SafetyState>(topics::DRILL_SAFETY.relative(), &qos::latched())?;
    let srv = n.resolve(topics::DRILL_RESET_TRIP.relative());
    let reset = n
        .node
        .create_server(
            ServiceMapping::Enhanced,
            &Name::parse(&srv).map_err(|e| StartError(format!("{srv}: {e:?}")))?,
            &ServiceTypeName::new("drill_msgs", "ResetTrip"),
            qos::services(),
            qos::services(),
        )
        .map_err(err("reset_trip"))?;
    Ok(Io {
        joint_states,
        tob,
        torsion,
        wob,
        profile,
        clock,
        voltage,
        wob_in,
        relief_in,
        brake,
        safety,
        reset,
    })
}

fn publish_safety(io: &Io, sup: &Supervisor, t: f64, voltage: f64) {
    let (state, reason) = match sup.state() {
        Protection::Normal => (SafetyState::STATE_NORMAL, String::new()),
        Protection::Watchdog { since, .. } => (
            SafetyState::STATE_WATCHDOG,
            format!(
                "no command from the controller since t = {:.3} s",
                since - sup.limits().watchdog_timeout
            ),
        ),
        Protection::Tripped { reason } => (SafetyState::STATE_TRIPPED, reason.clone()),
    };
    let _ = io.safety.publish(SafetyState {
        header: header(t),
        state,
        state_name: sup.state().name().into(),
        reason,
        command_age: sup.command_age(t).unwrap_or(-1.0),
        drive_command: voltage,
    });
}

/// The brake easing the controller's WOB regulation asks for [N]: not finite or negative is
/// refused, and the plant keeps the easing it had.
fn take_relief(n: &RosNode, io: &mut Io, live: &mut LivePlant) {
    while let Ok(Some((m, _))) = io.relief_in.take() {
        if m.data.is_finite() && m.data >= 0.0 {
            live.ease_brake(m.data);
        } else {
            n.log(
                LogLevel::Warn,
                &format!(
                    "brake relief {} N refused: not a finite force >= 0; keeping the brake as it is",
                    m.data
                ),
            );
        }
    }
}

fn err<E: std::fmt::Debug>(what: &'static str) -> impl Fn(E) -> StartError {
    move |e| StartError(format!("creating {what}: {e:?}"))
}

fn stamp(t: f64) -> Time {
    let ns = (t.max(0.0) * 1e9).round() as i64;
    Time {
        sec: (ns / 1_000_000_000) as i32,
        nanosec: (ns % 1_000_000_000) as u32,
    }
}

fn header(t: f64) -> Header {
    Header {
        stamp: stamp(t),
        frame_id: String::new(),
    }
}

/// The brake request as a command, or the reason it is refused.
pub fn brake_command(r: &TriggerBrakeRequest) -> Result<BrakeCommand, String> {
    match r.mode {
        TriggerBrakeRequest::MODE_SUDDEN => Ok(BrakeCommand::Sudden { force: r.force }),
        TriggerBrakeRequest::MODE_RAMP => Ok(BrakeCommand::Ramp {
            force: r.force,
            ramp_time: r.ramp_time,
        }),
        TriggerBrakeRequest::MODE_RELEASE => Ok(BrakeCommand::Release),
        m => Err(format!(
            "unknown brake mode {m}: use MODE_SUDDEN (0), MODE_RAMP (1) or MODE_RELEASE (2)"
        )),
    }
}

/// Publishes one sample on every stream; returns how many writes failed. A reliable writer fails
/// (after blocking 100 ms) only when a matched subscriber has stopped acknowledging.
fn publish(io: &Io, s: &Snapshot) -> usize {
    let h = header(s.t);
    let failed = [
        io.joint_states
            .publish(JointState {
                header: h.clone(),
                name: vec!["top_drive_joint".into(), "bit_joint".into()],
                position: vec![s.theta_top, s.theta_bit],
                velocity: vec![s.omega_top, s.omega_bit],
                effort: vec![s.outputs.motor_torque, s.contact_torque()],
            })
            .is_err(),
        io.tob
            .publish(TorqueOnBit {
                header: h.clone(),
                torque_on_bit: s.contact_torque(),
                weight_on_bit: s.weight_on_bit,
                friction_coefficient: s.friction_coefficient,
                bit_speed: s.omega_bit,
                brake_command: s.brake_command,
                brake_force: s.outputs.brake_force,
            })
            .is_err(),
        io.torsion
            .publish(StringTorsion {
                header: h,
                twist_angle: s.twist,
                string_torque: s.outputs.string_torque,
            })
            .is_err(),
        io.wob
            .publish(Float64 {
                data: s.weight_on_bit,
            })
            .is_err(),
    ];
    let clock = io
        .clock
        .as_ref()
        .map(|c| c.publish(Clock { clock: stamp(s.t) }).is_err());
    failed.iter().filter(|&&f| f).count() + usize::from(clock == Some(true))
}

/// The distributed string cell by cell at `t`.
fn publish_profile(publisher: &Publisher<StringProfile>, t: f64, p: Profile<'_>) -> bool {
    publisher
        .publish(StringProfile {
            header: header(t),
            measured_depth: p.measured_depth.to_vec(),
            angular_speed: p.angular_speed.to_vec(),
            torque: p.torque.to_vec(),
            stuck: p.stuck.to_vec(),
        })
        .is_err()
}

/// Wall time a lockstep plant waits for the controller's answer before it runs free.
const LOCKSTEP_PATIENCE: Duration = Duration::from_millis(500);

/// A voltage command from the controller: checked, then handed to the supervisor.
fn on_voltage(n: &RosNode, io: &Io, sup: &mut Supervisor, commanded: &mut f64, t: f64, v: f64) {
    if v.is_finite() {
        *commanded = v;
        if let Some(msg) = sup.command(t, v) {
            n.log(LogLevel::Info, &msg);
            publish_safety(io, sup, t, v);
        }
    } else {
        n.log(
            LogLevel::Warn,
            &format!("drive command {v} refused: not finite; keeping {commanded}"),
        );
    }
}

/// Runs the node until SIGINT/SIGTERM. Returns the process exit code.
pub fn run(argv: impl IntoIterator<Item = String>) -> Result<(), StartError> {
    let mut n = RosNode::start(NODE_NAME, argv, param_set(), &read_only())?;
    let mut p = PlantParams::from_set(&n.params);
    let mut np = PlantNodeParams::from_set(&n.params);
    let mut live =
        LivePlant::with_string(&p, &StringParams::from_set(&n.params)).map_err(StartError)?;
    let mut io = open(&mut n, np.publish_clock, live.profile().is_some())?;
    // The inputs are drained only once one of their readers signals, not on every physics step;
    // in lockstep the plant also waits on the voltage reader for each answer.
    let mut wake = n.wake_on(&mut [
        &mut io.voltage,
        &mut io.wob_in,
        &mut io.relief_in,
        &mut io.reset,
        &mut io.brake,
    ])?;
    let dt = p.sim_dt;
    let substeps = live.substeps(dt).map_err(|e| StartError(e.to_string()))?;
    let every = |rate: f64| ((1.0 / rate) / dt).round().max(1.0) as u64;
    let mut publish_every = every(np.publish_rate);
    let mut profile_every = (np.profile_rate > 0.0).then(|| every(np.profile_rate));
    let mut step: u64 = 0;
    let started = Instant::now();
    let mut wall_origin = started;
    let mut sim_origin = 0.0;
    let mut warned_late = false;
    let mut unpublished = 0usize;
    let mut free_running = false;
    let mut last_unpublished_log = Instant::now() - Duration::from_secs(5);
    let mut sup = Supervisor::new(Limits::from_set(&n.params), p.brake_max_force);
    // The controller's latest command; the supervisor decides what is applied.
    let mut commanded = live.drive_command;
    publish_safety(&io, &sup, live.time(), live.drive_command);
    n.log(
        LogLevel::Info,
        &format!(
            "plant ready: {}, dt {dt} s{}, publishing at {} Hz, {}x real time",
            live.describe(),
            substeps.map_or(String::new(), |(k, h)| format!(
                " in {k} sub-steps of {h:.3e} s"
            )),
            np.publish_rate,
            np.real_time_factor
        ),
    );
    while n.running() {
        // Whatever arrived before the readers were registered is served on the first pass.
        if step == 0 || wake.take_signal() {
            let changed = n.poll_params();
            if !changed.is_empty() {
                p = PlantParams::from_set(&n.params);
                let old_rtf = np.real_time_factor;
                np = PlantNodeParams::from_set(&n.params);
                if let Err(e) = live.reconfigure(&p, &StringParams::from_set(&n.params)) {
                    n.log(
                        LogLevel::Error,
                        &format!("string not rebuilt, kept as it was: {e}"),
                    );
                }
                sup.reconfigure(Limits::from_set(&n.params), p.brake_max_force);
                publish_every = every(np.publish_rate);
                profile_every = (np.profile_rate > 0.0).then(|| every(np.profile_rate));
                if np.real_time_factor != old_rtf {
                    wall_origin = Instant::now();
                    sim_origin = live.time();
                }
                n.log(
                    LogLevel::Info,
                    &format!("parameters changed: {}", changed.join(", ")),
                );
            }
            while let Ok(Some((m, _))) = io.voltage.take() {
                on_voltage(&n, &io, &mut sup, &mut commanded, live.time(), m.data);
                if free_running {
                    free_running = false;
                    n.log(LogLevel::Info, "controller answers again: lockstep resumed");
                }
            }
            while let Ok(Some((m, _))) = io.wob_in.take() {
                match check_wob(m.data, sup.limits()) {
                    Ok(w) => live.weight_on_bit = w,
                    Err(e) => n.log(
                        LogLevel::Warn,
                        &format!("{e}: refused, keeping {} N", live.weight_on_bit),
                    ),
                }
            }
            take_relief(&n, &mut io, &mut live);
            while let Ok(Some((id, req))) = io.reset.receive_request() {
                let (omega_top, string_torque) = live.protected_state();
                let t = live.time();
                let resp = match sup.reset(t, omega_top, string_torque) {
                    Ok(msg) => {
                        n.log(
                            LogLevel::Warn,
                            &format!("{msg}; operator's reason: '{}'", req.reason),
                        );
                        publish_safety(&io, &sup, t, live.drive_command);
                        ResetTripResponse {
                            success: true,
                            message: msg,
                        }
                    }
                    Err(reason) => ResetTripResponse {
                        success: false,
                        message: reason,
                    },
                };
                let _ = io.reset.send_response(id, resp);
            }
            while let Ok(Some((id, req))) = io.brake.receive_request() {
                let resp = match brake_command(&req).and_then(|c| live.brake(c).map(|()| c)) {
                    Ok(c) => {
                        n.log(
                            LogLevel::Info,
                            &format!("brake: {c:?} at t = {:.3} s", live.time()),
                        );
                        TriggerBrakeResponse {
                            success: true,
                            message: format!("{c:?} at t = {:.3} s", live.time()),
                        }
                    }
                    Err(reason) => TriggerBrakeResponse {
                        success: false,
                        message: reason,
                    },
                };
                let _ = io.brake.send_response(id, resp);
            }
        }
        let (omega_top, string_torque) = live.protected_state();
        let d = sup.step(live.time(), omega_top, string_torque, commanded);
        live.drive_command = d.voltage;
        if let Some(b) = d.brake {
            if let Err(e) = live.brake(b) {
                n.log(LogLevel::Error, &format!("trip brake refused: {e}"));
            }
        }
        if let Some(msg) = d.changed {
            n.log(LogLevel::Warn, &msg);
            publish_safety(&io, &sup, live.time(), d.voltage);
        }
        if let Err(e) = live.step(dt) {
            // The state stays at its last finite value; say so once a second at most.
            n.log(
                LogLevel::Error,
                &format!(
                    "step refused: {e}; inputs held at va {} V, WOB {} N",
                    live.drive_command, live.weight_on_bit
                ),
            );
            std::thread::sleep(Duration::from_millis(1000));
            continue;
        }
        step += 1;
        if let (Some(k), Some(out), Some(profile)) = (profile_every, &io.profile, live.profile()) {
            if step % k == 0 {
                unpublished += usize::from(publish_profile(out, live.time(), profile));
            }
        }
        if step % publish_every == 0 {
            unpublished += publish(&io, &live.snapshot());
            if np.lockstep && sup.command_age(live.time()).is_some() && !free_running {
                // The controller answers each sample with one voltage; simulate on with it.
                let asked = Instant::now();
                loop {
                    if let Ok(Some((m, _))) = io.voltage.take() {
                        on_voltage(&n, &io, &mut sup, &mut commanded, live.time(), m.data);
                        // The controller sends its easing of the brake just before.
                        take_relief(&n, &mut io, &mut live);
                        break;
                    }
                    if !n.running() {
                        break;
                    }
                    if asked.elapsed() > LOCKSTEP_PATIENCE {
                        free_running = true;
                        n.log(
                            LogLevel::Warn,
                            &format!(
                                "lockstep: no drive command within {LOCKSTEP_PATIENCE:?} of \
                                 the sample at t = {:.3} s; running free until the controller \
                                 answers (the watchdog judges its silence)",
                                live.time()
                            ),
                        );
                        break;
                    }
                    wake.wait(LOCKSTEP_PATIENCE.saturating_sub(asked.elapsed()));
                }
            }
            if unpublished > 0 && last_unpublished_log.elapsed() >= Duration::from_secs(5) {
                n.log(
                    LogLevel::Warn,
                    &format!(
                        "{unpublished} samples could not be published: a subscriber stopped \
                         acknowledging (a node killed without a clean exit is forgotten after \
                         its DDS lease, 50 s for RustDDS)"
                    ),
                );
                unpublished = 0;
                last_unpublished_log = Instant::now();
            }
        }
        // Pace: the simulated time may run ahead of the wall clock by at most one step.
        let due =
            wall_origin + Duration::from_secs_f64((live.time() - sim_origin) / np.real_time_factor);
        let now = Instant::now();
        if due > now {
            std::thread::sleep(due - now);
        } else if now - due > Duration::from_millis(100) {
            if !warned_late {
                n.log(
                    LogLevel::Warn,
                    "plant is more than 100 ms behind its real-time schedule; catching up from now",
                );
                warned_late = true;
            }
            wall_origin = now;
            sim_origin = live.time();
        }
    }
    n.log(
        LogLevel::Info,
        &format!("shutting down at t = {:.3} s simulated", live.time()),
    );
    Ok(())
}
