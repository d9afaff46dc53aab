//! The station's one DDS participant: a subscription to every topic of the graph's table, whose
//! CDR goes to the Foxglove channels and the recording and whose values go to the panel; the
//! operator's publishers; and the clients of the plant's services and of the nodes' parameter
//! services. Everything DDS happens on this one thread: the servers hand it [`Job`]s and get
//! their answers back through each job's reply.

use crate::command::{Command, Reply};
use crate::live::{parse_active_schedule, Live};
use drill_bag::metadata::Qos;
use drill_bag::{BagWriter, TopicInfo};
use drill_core::params::Value;
use drill_core::safety::{check_setpoint, check_wob, Limits};
use drill_msgs::msg::{SafetyState, Spectrum, StringProfile, StringTorsion, TorqueOnBit};
use drill_msgs::rosgraph_msgs::msg::Clock;
use drill_msgs::sensor_msgs::msg::JointState;
use drill_msgs::srv::{
    ResetTripRequest, ResetTripResponse, TriggerBrakeRequest, TriggerBrakeResponse,
};
use drill_msgs::std_msgs::msg::{Float64, String as RosString};
use drill_msgs::RosMessage;
use drill_ros::node::{type_name, RosNode, StartError};
use drill_ros::param_server::{from_raw_value, to_raw_value};
use drill_ros::{qos, topics};
use ros2_client::log::LogLevel;
use ros2_client::parameters::raw;
use ros2_client::rcl_interfaces::*;
use ros2_client::{Client, Name, Publisher, ServiceMapping, ServiceTypeName, Subscription};
use serde_json::json;
use std::path::PathBuf;
use std::rc::Rc;
use std::sync::{mpsc, Arc, Mutex};
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

/// How long a node has to answer the station.
const ANSWER_WITHIN: Duration = Duration::from_secs(5);
/// An idempotent request (a parameter get or set) is sent again after this long unanswered;
/// a brake or trip request never is (a second brake command would be a second brake).
const RESEND_AFTER: Duration = Duration::from_millis(500);

/// What a server asks of the graph.
pub enum Op {
    Command(Command),
    Brake(TriggerBrakeRequest),
    ResetTrip(ResetTripRequest),
    /// A value a Foxglove client published on the setpoint or WOB topic.
    Publish {
        topic: String,
        value: f64,
    },
    /// Parameters by `node.name` (all of both nodes when empty).
    GetParams(Vec<String>),
    SetParams(Vec<(String, Value)>),
}

pub enum Outcome {
    Reply(Reply),
    Brake(TriggerBrakeResponse),
    ResetTrip(ResetTripResponse),
    /// `node.name` and value; a set answers with the values now held and, for each refused
    /// one, the node's reason.
    Params {
        values: Vec<(String, Value)>,
        refused: Vec<String>,
    },
}

pub type ReplyFn = Box<dyn FnOnce(Outcome) + Send>;

/// A reply kept on the graph thread (a part of a gathered answer).
type LocalReply = Box<dyn FnOnce(Outcome)>;

/// A node's part of a gathered answer: the values it holds and its refusals.
type Done = Box<dyn FnOnce(Vec<(String, Value)>, Vec<String>) -> Outcome>;

pub struct Job {
    pub op: Op,
    pub reply: ReplyFn,
}

/// A message the graph sent, for the Foxglove bridge: topic index in [`topics::TOPICS`], CDR,
/// receive time.
pub type Forward = Box<dyn FnMut(usize, &[u8], u64)>;

fn now_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

fn secs(t: &drill_msgs::builtin_interfaces::msg::Time) -> f64 {
    t.sec as f64 + t.nanosec as f64 * 1e-9
}

/// What the panel takes from a message.
trait Shown: RosMessage + ros2_client::Message + 'static {
    fn show(&self, _topic: &str, _live: &mut Live) {}
    fn clock_ns(&self) -> Option<u64> {
        None
    }
}

impl Shown for JointState {
    fn show(&self, _: &str, live: &mut Live) {
        let (Some(&wt), Some(&wb)) = (self.velocity.first(), self.velocity.get(1)) else {
            return;
        };
        let tob = self.effort.get(1).copied().unwrap_or(f64::NAN);
        live.on_joint_state(secs(&self.header.stamp), wt, wb, tob);
    }
}
impl Shown for TorqueOnBit {}
impl Shown for StringTorsion {
    fn show(&self, _: &str, live: &mut Live) {
        live.on_string_torque(self.string_torque);
    }
}
// The panel draws no depth view; the profile reaches Foxglove's clients as it is.
impl Shown for StringProfile {}
impl Shown for Spectrum {
    fn show(&self, _: &str, live: &mut Live) {
        if self.signal != Spectrum::SIGNAL_BIT_SPEED {
            return;
        }
        live.on_spectrum(json!({"type": "spectrum", "frequencies": self.frequencies,
            "magnitudes": self.magnitudes, "peak_frequency": self.peak_frequency,
            "peak_magnitude": self.peak_magnitude, "severity": self.stick_slip_severity,
            "t": secs(&self.header.stamp)}));
    }
}
impl Shown for SafetyState {
    fn show(&self, _: &str, live: &mut Live) {
        live.on_safety(&self.state_name, &self.reason);
    }
}
impl Shown for Float64 {
    fn show(&self, topic: &str, live: &mut Live) {
        let v = self.data;
        match topic {
            t if t == topics::DRILL_WEIGHT_ON_BIT.name => live.on_wob(v),
            t if t == topics::DRILL_SPEED_SETPOINT.name => {
                live.update_status(|s| s.setpoint = Some(v))
            }
            t if t == topics::DRILL_WOB_COMMAND.name => {
                live.update_status(|s| s.wob_command = Some(v))
            }
            _ => {}
        }
    }
}
impl Shown for RosString {
    fn show(&self, topic: &str, live: &mut Live) {
        if topic == topics::DRILL_ACTIVE_SCHEDULE.name {
            if let Ok((mode, schedule)) = parse_active_schedule(&self.data) {
                live.update_status(|s| {
                    s.mode = Some(mode);
                    s.schedule = Some(schedule);
                });
            }
        }
    }
}
impl Shown for Clock {
    fn clock_ns(&self) -> Option<u64> {
        Some(self.clock.as_nanos())
    }
}

/// Takes the next waiting message of a tap.
type TakeFn = Box<dyn FnMut(&mut Live) -> Option<(Vec<u8>, Option<u64>)>>;

/// Items grouped by the index of their node in `Graph::params`.
type ByNode<T> = Vec<(usize, Vec<(String, T)>)>;

/// One topic of the table, subscribed with its own type.
struct Tap {
    index: usize,
    info: TopicInfo,
    /// Takes the next waiting message: shows it, returns its CDR and the sim clock it carries.
    take: TakeFn,
}

fn tap<T: Shown>(n: &mut RosNode, index: usize) -> Result<Tap, StartError> {
    let t = &topics::TOPICS[index];
    let profile = match t.qos {
        topics::QosKind::Latched => qos::latched(),
        topics::QosKind::Spectra => qos::spectra(),
        topics::QosKind::Clock => qos::clock(),
        _ => qos::stream(),
    };
    let topic = n.topic(t.name, type_name::<T>(), &profile)?;
    let sub: Subscription<T> = n
        .node
        .create_subscription(&topic, None)
        .map_err(|e| StartError(format!("subscribing to {}: {e:?}", t.name)))?;
    let latched = t.qos == topics::QosKind::Latched;
    let offered = if latched {
        Qos::reliable(1, true)
    } else {
        Qos::reliable(10, false)
    };
    let name = t.name;
    Ok(Tap {
        index,
        info: TopicInfo::of::<T>(name, vec![offered]),
        take: Box::new(move |live| loop {
            match sub.take() {
                Ok(Some((m, _))) => {
                    m.show(name, live);
                    return Some((drill_msgs::to_cdr(&m), m.clock_ns()));
                }
                Ok(None) => return None,
                Err(_) => continue,
            }
        }),
    })
}

fn open_tap(n: &mut RosNode, index: usize) -> Result<Tap, StartError> {
    match topics::TOPICS[index].type_name {
        "sensor_msgs/msg/JointState" => tap::<JointState>(n, index),
        "drill_msgs/msg/TorqueOnBit" => tap::<TorqueOnBit>(n, index),
        "drill_msgs/msg/StringTorsion" => tap::<StringTorsion>(n, index),
        "drill_msgs/msg/StringProfile" => tap::<StringProfile>(n, index),
        "drill_msgs/msg/Spectrum" => tap::<Spectrum>(n, index),
        "drill_msgs/msg/SafetyState" => tap::<SafetyState>(n, index),
        "std_msgs/msg/Float64" => tap::<Float64>(n, index),
        "std_msgs/msg/String" => tap::<RosString>(n, index),
        "rosgraph_msgs/msg/Clock" => tap::<Clock>(n, index),
        other => Err(StartError(format!(
            "{}: the station has no decoder for {other}",
            topics::TOPICS[index].name
        ))),
    }
}

/// The parameter services of one node.
struct ParamClients {
    node: String,
    get: Rc<Client<GetParametersRequest, GetParametersResponse>>,
    set: Rc<Client<SetParametersRequest, SetParametersResponse>>,
    set_atomically: Rc<Client<SetParametersRequest, SetParametersAtomicallyResponse>>,
}

fn client<Req, Resp>(
    n: &mut RosNode,
    name: &str,
    pkg: &str,
    ty: &str,
) -> Result<Rc<Client<Req, Resp>>, StartError>
where
    Req: ros2_client::Message + Clone + 'static,
    Resp: ros2_client::Message + 'static,
{
    let full = n.resolve(name);
    let parsed = Name::parse(&full).map_err(|e| StartError(format!("{full}: {e:?}")))?;
    n.node
        .create_client(
            ServiceMapping::Enhanced,
            &parsed,
            &ServiceTypeName::new(pkg, ty),
            qos::services(),
            qos::services(),
        )
        .map(Rc::new)
        .map_err(|e| StartError(format!("client of {full}: {e:?}")))
}

impl ParamClients {
    fn new(n: &mut RosNode, node: &str) -> Result<Self, StartError> {
        let base = format!("/{}", node.trim_start_matches('/'));
        Ok(Self {
            node: node.trim_start_matches('/').to_string(),
            get: client(
                n,
                &format!("{base}/get_parameters"),
                "rcl_interfaces",
                "GetParameters",
            )?,
            set: client(
                n,
                &format!("{base}/set_parameters"),
                "rcl_interfaces",
                "SetParameters",
            )?,
            set_atomically: client(
                n,
                &format!("{base}/set_parameters_atomically"),
                "rcl_interfaces",
                "SetParametersAtomically",
            )?,
        })
    }
}

/// How long a command waits for a node to subscribe to its topic.
const MATCH_WITHIN: Duration = Duration::from_secs(3);
/// When a sent setpoint or WOB command is written again.
const RESEND_VALUE_AFTER: Duration = Duration::from_millis(500);

#[derive(Debug, Clone, Copy)]
enum Stream {
    Setpoint,
    Wob,
}

/// A setpoint or WOB command waiting for its topic's subscriber.
struct Deferred {
    what: Stream,
    value: f64,
    since: Instant,
    reply: ReplyFn,
}

/// A request in flight: polled until it is answered or its time is up.
struct Pending {
    poll: Box<dyn FnMut(bool) -> Option<Outcome>>,
    reply: Option<LocalReply>,
    started: Instant,
    last_sent: Instant,
    resend: bool,
    what: String,
}

/// One request to a service, answered through `done`.
fn request<Req, Resp>(
    client: &Rc<Client<Req, Resp>>,
    req: Req,
    done: impl FnOnce(Resp) -> Outcome + 'static,
) -> Box<dyn FnMut(bool) -> Option<Outcome>>
where
    Req: ros2_client::Message + Clone + 'static,
    Resp: ros2_client::Message + 'static,
{
    let client = Rc::clone(client);
    let mut done = Some(done);
    let mut ids = Vec::new();
    if let Ok(id) = client.send_request(req.clone()) {
        ids.push(id);
    }
    Box::new(move |resend| {
        if resend {
            if let Ok(id) = client.send_request(req.clone()) {
                ids.push(id);
            }
        }
        while let Ok(Some((id, resp))) = client.receive_response() {
            if ids.contains(&id) {
                return done.take().map(|d| d(resp));
            }
        }
        None
    })
}

/// The recording the panel starts and stops: every topic the station taps that the table
/// records, into a bag laid out as `drill_bag record` writes it.
struct Recorder {
    bag: BagWriter,
    path: PathBuf,
    channels: Vec<Option<usize>>,
    counted: Instant,
}

/// How often the recording's message count is updated on the panel.
const COUNT_EVERY: Duration = Duration::from_millis(250);

pub struct Graph {
    pub node: RosNode,
    taps: Vec<Tap>,
    setpoint: Publisher<Float64>,
    wob: Publisher<Float64>,
    brake: Rc<Client<TriggerBrakeRequest, TriggerBrakeResponse>>,
    reset: Rc<Client<ResetTripRequest, ResetTripResponse>>,
    params: Vec<ParamClients>,
    /// Every parameter of the commanded nodes, `node.name`, from their declarations.
    param_names: Vec<String>,
    limits: Limits,
    pending: Vec<Pending>,
    deferred: Vec<Deferred>,
    /// Sent setpoint and WOB values to write once more, with when they were sent.
    resends: Vec<(Stream, f64, Instant)>,
    recorder: Option<Recorder>,
    record_dir: PathBuf,
    controller: String,
}

impl Graph {
    pub fn new(
        mut node: RosNode,
        limits: Limits,
        controller: &str,
        plant: &str,
        record_dir: PathBuf,
    ) -> Result<Self, StartError> {
        let taps = (0..topics::TOPICS.len())
            .map(|i| open_tap(&mut node, i))
            .collect::<Result<Vec<_>, _>>()?;
        let setpoint = node.publisher(topics::DRILL_SPEED_SETPOINT.name, &qos::stream())?;
        let wob = node.publisher(topics::DRILL_WOB_COMMAND.name, &qos::stream())?;
        let brake = client(
            &mut node,
            topics::DRILL_TRIGGER_BRAKE.name,
            "drill_msgs",
            "TriggerBrake",
        )?;
        let reset = client(
            &mut node,
            topics::DRILL_RESET_TRIP.name,
            "drill_msgs",
            "ResetTrip",
        )?;
        let params = vec![
            ParamClients::new(&mut node, controller)?,
            ParamClients::new(&mut node, plant)?,
        ];
        let mut param_names = Vec::new();
        for (who, set) in [
            (controller, drill_core::nodes::controller::param_set()),
            (plant, drill_core::nodes::plant::param_set()),
        ] {
            param_names.extend(set.specs().map(|s| format!("{who}.{}", s.name)));
        }
        Ok(Self {
            node,
            taps,
            setpoint,
            wob,
            brake,
            reset,
            params,
            param_names,
            limits,
            pending: Vec::new(),
            deferred: Vec::new(),
            resends: Vec::new(),
            recorder: None,
            record_dir,
            controller: controller.to_string(),
        })
    }

    pub fn topic_infos(&self) -> impl Iterator<Item = (usize, &TopicInfo)> {
        self.taps.iter().map(|t| (t.index, &t.info))
    }

    /// Takes every waiting message; returns whether there was any work.
    pub fn poll(
        &mut self,
        live: &Mutex<Live>,
        forward: &mut Forward,
        clock: &mut dyn FnMut(u64),
    ) -> bool {
        let mut busy = false;
        let mut live = live.lock().unwrap_or_else(|p| p.into_inner());
        for tap in &mut self.taps {
            while let Some((cdr, sim)) = (tap.take)(&mut live) {
                busy = true;
                let t = now_ns();
                forward(tap.index, &cdr, t);
                if let Some(ns) = sim {
                    clock(ns);
                }
                if let Some(r) = &mut self.recorder {
                    if let Some(ch) = r.channels[tap.index] {
                        if let Err(e) = r.bag.write(ch, t, sim.unwrap_or(t), &cdr) {
                            self.node.log(LogLevel::Error, &format!("recording: {e}"));
                        }
                    }
                }
            }
        }
        if let Some(r) = &mut self.recorder {
            let _ = r.bag.flush_if_due();
            // The count reaches the panel with its status, a few times a second, not with
            // every message.
            if r.counted.elapsed() > COUNT_EVERY {
                r.counted = Instant::now();
                let count = r.bag.message_count();
                live.update_status(|s| s.recording.messages = count);
            }
        }
        drop(live);
        busy | self.poll_pending()
    }

    /// Publishes each waiting command once a node subscribes to its topic: the streams are
    /// volatile, so a sample written before the match would be lost while the operator is told
    /// it was sent.
    fn poll_deferred(&mut self) -> bool {
        let mut busy = false;
        // The writer can count a reader matched before that reader has matched the writer,
        // and a volatile sample written between the two is lost; a setpoint and a WOB command
        // are values to hold, not events, so each is written once more a moment later (unless
        // a newer one was sent since).
        let now = Instant::now();
        let due: Vec<(Stream, f64)> = self
            .resends
            .iter()
            .filter(|(_, _, at)| now.duration_since(*at) >= RESEND_VALUE_AFTER)
            .map(|(w, v, _)| (*w, *v))
            .collect();
        self.resends
            .retain(|(_, _, at)| now.duration_since(*at) < RESEND_VALUE_AFTER);
        for (what, v) in due {
            let newest = self
                .resends
                .iter()
                .any(|(w, _, _)| std::mem::discriminant(w) == std::mem::discriminant(&what));
            if !newest {
                let publisher = match what {
                    Stream::Setpoint => &self.setpoint,
                    Stream::Wob => &self.wob,
                };
                let _ = publisher.publish(Float64 { data: v });
            }
        }
        let mut i = 0;
        while i < self.deferred.len() {
            let d = &self.deferred[i];
            let (publisher, topic) = match d.what {
                Stream::Setpoint => (&self.setpoint, topics::DRILL_SPEED_SETPOINT.name),
                Stream::Wob => (&self.wob, topics::DRILL_WOB_COMMAND.name),
            };
            let matched = publisher.get_subscription_count(&self.node.node) > 0;
            if !matched && d.since.elapsed() < MATCH_WITHIN {
                i += 1;
                continue;
            }
            busy = true;
            let d = self.deferred.swap_remove(i);
            let w = d.value;
            let r = if !matched {
                Reply::refused(format!(
                    "no node subscribes to {topic} (is the controller running?); nothing sent"
                ))
            } else {
                match publisher.publish(Float64 { data: w }) {
                    Ok(()) => {
                        self.resends.push((d.what, w, Instant::now()));
                        Reply::ok(match d.what {
                            Stream::Setpoint => format!(
                                "speed setpoint {w} rad/s ({:.1} rpm) sent",
                                w * 60.0 / std::f64::consts::TAU
                            ),
                            Stream::Wob => format!("WOB command {w} N sent"),
                        })
                    }
                    Err(e) => Reply::refused(format!("publishing on {topic}: {e:?}")),
                }
            };
            (d.reply)(Outcome::Reply(r));
        }
        busy
    }

    fn poll_pending(&mut self) -> bool {
        let mut busy = self.poll_deferred();
        let now = Instant::now();
        let mut i = 0;
        while i < self.pending.len() {
            let p = &mut self.pending[i];
            let resend = p.resend && now.duration_since(p.last_sent) > RESEND_AFTER;
            if resend {
                p.last_sent = now;
            }
            let outcome = (p.poll)(resend).or_else(|| {
                (now.duration_since(p.started) > ANSWER_WITHIN).then(|| {
                    Outcome::Reply(Reply::refused(format!(
                        "no answer from {} within {} s",
                        p.what,
                        ANSWER_WITHIN.as_secs()
                    )))
                })
            });
            match outcome {
                Some(o) => {
                    busy = true;
                    let mut p = self.pending.swap_remove(i);
                    if let Some(reply) = p.reply.take() {
                        reply(o);
                    }
                }
                None => i += 1,
            }
        }
        busy
    }

    fn start(
        &mut self,
        what: String,
        resend: bool,
        poll: Box<dyn FnMut(bool) -> Option<Outcome>>,
        reply: LocalReply,
    ) {
        let now = Instant::now();
        self.pending.push(Pending {
            poll,
            reply: Some(reply),
            started: now,
            last_sent: now,
            resend,
            what,
        });
    }

    fn clients_of(&self, node: &str) -> Option<&ParamClients> {
        self.params.iter().find(|p| p.node == node)
    }

    /// Carries out one job; its reply is called now or when the node answers.
    pub fn run(&mut self, job: Job, live: &Mutex<Live>) {
        let Job { op, reply } = job;
        match op {
            Op::Command(c) => self.command(c, reply, live),
            Op::Publish { topic, value } => {
                let c = if topic == topics::DRILL_SPEED_SETPOINT.name {
                    check_setpoint(value, &self.limits).map(Command::Setpoint)
                } else if topic == topics::DRILL_WOB_COMMAND.name {
                    check_wob(value, &self.limits).map(Command::Wob)
                } else {
                    Err(format!(
                        "{topic}: the station publishes only the setpoint and the WOB command"
                    ))
                };
                match c {
                    Ok(c) => self.command(c, reply, live),
                    Err(e) => reply(Outcome::Reply(Reply::refused(e))),
                }
            }
            Op::Brake(req) => {
                let poll = request(&self.brake, req, Outcome::Brake);
                self.start(topics::DRILL_TRIGGER_BRAKE.name.into(), false, poll, reply);
            }
            Op::ResetTrip(req) => {
                let poll = request(&self.reset, req, Outcome::ResetTrip);
                self.start(topics::DRILL_RESET_TRIP.name.into(), false, poll, reply);
            }
            Op::GetParams(names) => self.get_params(names, reply),
            Op::SetParams(values) => self.set_params(values, reply),
        }
    }

    fn command(&mut self, c: Command, reply: ReplyFn, live: &Mutex<Live>) {
        let done = |r: Reply| Outcome::Reply(r);
        match c {
            Command::Setpoint(w) => self.deferred.push(Deferred {
                what: Stream::Setpoint,
                value: w,
                since: Instant::now(),
                reply,
            }),
            Command::Wob(w) => self.deferred.push(Deferred {
                what: Stream::Wob,
                value: w,
                since: Instant::now(),
                reply,
            }),
            Command::Brake {
                mode,
                force,
                ramp_time,
            } => {
                let req = TriggerBrakeRequest {
                    mode: mode as u8,
                    force,
                    ramp_time,
                };
                let poll = request(&self.brake, req, |r: TriggerBrakeResponse| {
                    Outcome::Reply(if r.success {
                        Reply::ok(r.message)
                    } else {
                        Reply::refused(r.message)
                    })
                });
                self.start(topics::DRILL_TRIGGER_BRAKE.name.into(), false, poll, reply);
            }
            Command::ResetTrip => {
                let req = ResetTripRequest {
                    reason: "reset from the operator station".into(),
                };
                let poll = request(&self.reset, req, |r: ResetTripResponse| {
                    Outcome::Reply(if r.success {
                        Reply::ok(r.message)
                    } else {
                        Reply::refused(r.message)
                    })
                });
                self.start(topics::DRILL_RESET_TRIP.name.into(), false, poll, reply);
            }
            Command::Mode(m) => {
                let values = vec![(
                    format!("{}.controller.mode", self.controller),
                    Value::Str(m.clone().into()),
                )];
                self.set_params(
                    values,
                    Box::new(move |o| {
                        reply(Outcome::Reply(match o {
                            Outcome::Params { refused, .. } if refused.is_empty() => {
                                Reply::ok(format!("controller.mode set to {m}"))
                            }
                            Outcome::Params { refused, .. } => Reply::refused(refused.join("; ")),
                            Outcome::Reply(r) => r,
                            _ => Reply::refused("unexpected answer"),
                        }))
                    }),
                );
            }
            Command::Schedule {
                breakpoints,
                kp,
                ki,
                kd,
            } => {
                let Some(c) = self.clients_of(&self.controller) else {
                    return reply(done(Reply::refused("no controller node")));
                };
                let parameter = [
                    ("schedule.breakpoints", breakpoints),
                    ("schedule.kp", kp),
                    ("schedule.ki", ki),
                    ("schedule.kd", kd),
                ]
                .into_iter()
                .map(|(name, v)| raw::Parameter {
                    name: name.into(),
                    value: to_raw_value(&Value::DoubleArray(v.into())),
                })
                .collect();
                let what = format!("/{}/set_parameters_atomically", c.node);
                let poll = request(
                    &c.set_atomically,
                    SetParametersRequest { parameter },
                    |r: SetParametersAtomicallyResponse| {
                        Outcome::Reply(if r.result.successful {
                            Reply::ok("gain schedule applied")
                        } else {
                            Reply::refused(r.result.reason)
                        })
                    },
                );
                self.start(what, true, poll, reply);
            }
            Command::Record(start) => {
                let r = if start {
                    self.start_recording()
                } else {
                    self.stop_recording()
                };
                let rec = self.recorder.as_ref();
                let (active, path) = (rec.is_some(), rec.map(|r| r.path.display().to_string()));
                let mut live = live.lock().unwrap_or_else(|p| p.into_inner());
                live.update_status(|s| {
                    s.recording.active = active;
                    if path.is_some() {
                        s.recording.path = path;
                        s.recording.messages = 0;
                    }
                });
                reply(done(r));
            }
        }
    }

    fn start_recording(&mut self) -> Reply {
        if let Some(r) = &self.recorder {
            return Reply::refused(format!("already recording to {}", r.path.display()));
        }
        let stamp = now_ns() / 1_000_000;
        let path = self.record_dir.join(format!("station_{stamp}"));
        let made = std::fs::create_dir_all(&self.record_dir)
            .map_err(|e| format!("{}: {e}", self.record_dir.display()))
            .and_then(|()| BagWriter::create(&path).map_err(|e| e.to_string()));
        let mut bag = match made {
            Ok(b) => b,
            Err(e) => return Reply::refused(format!("cannot record: {e}")),
        };
        let mut channels = vec![None; topics::TOPICS.len()];
        for tap in &self.taps {
            if topics::TOPICS[tap.index].record {
                match bag.add_topic(tap.info.clone()) {
                    Ok(ch) => channels[tap.index] = Some(ch),
                    Err(e) => return Reply::refused(format!("cannot record: {e}")),
                }
            }
        }
        let msg = format!("recording to {}", path.display());
        self.node.log(LogLevel::Info, &msg);
        self.recorder = Some(Recorder {
            bag,
            path,
            channels,
            counted: Instant::now(),
        });
        Reply::ok(msg)
    }

    /// Closes the recording with its metadata; called on stop and when the station exits, so
    /// that no recorded message is lost.
    pub fn stop_recording(&mut self) -> Reply {
        let Some(r) = self.recorder.take() else {
            return Reply::refused("not recording");
        };
        let n = r.bag.message_count();
        match r.bag.finish() {
            Ok(_) => {
                let msg = format!("recorded {n} messages to {}", r.path.display());
                self.node.log(LogLevel::Info, &msg);
                Reply::ok(msg)
            }
            Err(e) => Reply::refused(format!("closing {}: {e}", r.path.display())),
        }
    }

    /// `node.name` into the node's clients and the parameter's name.
    fn split<'a>(&self, full: &'a str) -> Result<(&ParamClients, &'a str), String> {
        let (node, name) = full
            .trim_start_matches('/')
            .split_once('.')
            .ok_or_else(|| format!("{full}: parameters are named node.parameter"))?;
        let c = self.clients_of(node).ok_or_else(|| {
            format!(
                "{full}: the station commands only {} and {}",
                self.params[0].node, self.params[1].node
            )
        })?;
        Ok((c, name))
    }

    /// Groups `node.name`s by node; names the station does not command are refused.
    fn by_node<T>(&self, items: Vec<(String, T)>) -> (ByNode<T>, Vec<String>) {
        let mut by_node: ByNode<T> = Vec::new();
        let mut refused = Vec::new();
        for (full, v) in items {
            match self.split(&full) {
                Ok((c, name)) => {
                    let i = self
                        .params
                        .iter()
                        .position(|p| std::ptr::eq(p, c))
                        .unwrap_or(0);
                    let entry = (name.to_string(), v);
                    match by_node.iter_mut().find(|(j, _)| *j == i) {
                        Some((_, list)) => list.push(entry),
                        None => by_node.push((i, vec![entry])),
                    }
                }
                Err(e) => refused.push(e),
            }
        }
        (by_node, refused)
    }

    fn get_params(&mut self, names: Vec<String>, reply: ReplyFn) {
        let names = if names.is_empty() {
            self.param_names.clone()
        } else {
            names
        };
        let (by_node, refused) = self.by_node(names.into_iter().map(|n| (n, ())).collect());
        self.gather(by_node, refused, reply, |graph, i, list, done| {
            let node = graph.params[i].node.clone();
            let keys: Vec<String> = list.into_iter().map(|(n, ())| n).collect();
            let names = keys.clone();
            request(
                &graph.params[i].get,
                GetParametersRequest { names },
                move |resp: GetParametersResponse| {
                    let values = keys
                        .iter()
                        .zip(&resp.values)
                        .filter_map(|(k, v)| Some((format!("{node}.{k}"), from_raw_value(v).ok()?)))
                        .collect();
                    done(values, Vec::new())
                },
            )
        });
    }

    /// One request per node (made by `make`); the reply waits for every node's answer, or the
    /// first node's silence, and carries what all of them said.
    fn gather<T>(
        &mut self,
        by_node: ByNode<T>,
        refused: Vec<String>,
        reply: ReplyFn,
        make: impl Fn(&Self, usize, Vec<(String, T)>, Done) -> Box<dyn FnMut(bool) -> Option<Outcome>>,
    ) {
        if by_node.is_empty() {
            return reply(Outcome::Params {
                values: vec![],
                refused,
            });
        }
        let state = Rc::new(std::cell::RefCell::new((
            by_node.len(),
            Vec::new(),
            refused,
        )));
        let reply = Rc::new(std::cell::RefCell::new(Some(reply)));
        for (i, list) in by_node {
            let what = format!("/{}/parameters", self.params[i].node);
            let (st, r) = (Rc::clone(&state), Rc::clone(&reply));
            let done: Done = Box::new(move |values, no| {
                let mut st = st.borrow_mut();
                st.1.extend(values);
                st.2.extend(no);
                st.0 -= 1;
                if st.0 == 0 {
                    if let Some(reply) = r.borrow_mut().take() {
                        reply(Outcome::Params {
                            values: std::mem::take(&mut st.1),
                            refused: std::mem::take(&mut st.2),
                        });
                    }
                }
                Outcome::Reply(Reply::ok(""))
            });
            let poll = make(self, i, list, done);
            let r = Rc::clone(&reply);
            self.start(
                what,
                true,
                poll,
                Box::new(move |o| {
                    // What reaches here with a reply still owed is a node that did not answer.
                    if let Outcome::Reply(t) = o {
                        if !t.success {
                            if let Some(reply) = r.borrow_mut().take() {
                                reply(Outcome::Reply(t));
                            }
                        }
                    }
                }),
            );
        }
    }

    fn set_params(&mut self, values: Vec<(String, Value)>, reply: ReplyFn) {
        // Each parameter on its own: a refused one keeps its old value and says why, and the
        // others still apply, as `ros2 param set` on each would.
        let (by_node, refused) = self.by_node(values);
        self.gather(by_node, refused, reply, |graph, i, list, done| {
            let node = graph.params[i].node.clone();
            let parameter = list
                .iter()
                .map(|(n, v)| raw::Parameter {
                    name: n.clone(),
                    value: to_raw_value(v),
                })
                .collect();
            request(
                &graph.params[i].set,
                SetParametersRequest { parameter },
                move |resp: SetParametersResponse| {
                    let (mut ok, mut no) = (Vec::new(), Vec::new());
                    for ((n, v), res) in list.iter().zip(&resp.results) {
                        if res.successful {
                            ok.push((format!("{node}.{n}"), v.clone()));
                        } else {
                            no.push(format!("{node}.{n}: {}", res.reason));
                        }
                    }
                    done(ok, no)
                },
            )
        });
    }
}

/// Waits for jobs and messages: the graph's main loop, until SIGINT/SIGTERM.
pub fn serve(
    graph: &mut Graph,
    jobs: &mpsc::Receiver<Job>,
    live: &Arc<Mutex<Live>>,
    forward: &mut Forward,
    clock: &mut dyn FnMut(u64),
) {
    while graph.node.running() {
        let mut busy = graph.poll(live, forward, clock);
        while let Ok(job) = jobs.try_recv() {
            graph.run(job, live);
            busy = true;
        }
        if !busy {
            std::thread::sleep(Duration::from_micros(500));
        }
    }
    if graph.recorder.is_some() {
        graph.stop_recording();
    }
    graph.node.log(LogLevel::Info, "shutting down");
}
