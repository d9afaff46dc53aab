//! The graph on the Foxglove WebSocket protocol: every topic of the table as a channel with its
//! `ros2msg` schema and the CDR the graph sent; the sim clock; the controller's and the plant's
//! parameters (a refused set keeps its old value, and the node's reason comes back as a status
//! message); the brake and trip-reset services; and publishing of the setpoint and the WOB
//! command. The protocol has no way to carry a token, so a station that needs one (bound
//! beyond 127.0.0.1) serves Foxglove read-only: data and parameters to look at, no commands.

use crate::graph::{Job, Op, Outcome};
use drill_core::params::Value;
use drill_msgs::srv::{
    ResetTripRequest, ResetTripResponse, TriggerBrakeRequest, TriggerBrakeResponse,
};
use drill_msgs::std_msgs::msg::Float64;
use drill_msgs::{RosMessage, RosService};
use drill_ros::topics;
use foxglove::websocket::service::{Service, ServiceSchema};
use foxglove::websocket::{
    AnyClient, Capability, Client, ClientChannel, GetParametersResponder, Parameter,
    ParameterHandler, ParameterValue, ServerListener, SetParametersResponder, Status,
};
use foxglove::{
    ChannelBuilder, PartialMetadata, RawChannel, Schema, WebSocketServer, WebSocketServerHandle,
};
use std::borrow::Cow;
use std::sync::{mpsc, Arc, Mutex, OnceLock};

fn schema<T: RosMessage>() -> Schema {
    Schema::new(T::TYPE_NAME, "ros2msg", T::DEFINITION.as_bytes().to_vec())
}

/// The type name and `ros2msg` definition of a type of the table.
fn definition(type_name: &str) -> Option<(&'static str, &'static str)> {
    use drill_msgs::msg::{SafetyState, Spectrum, StringProfile, StringTorsion, TorqueOnBit};
    use drill_msgs::rosgraph_msgs::msg::Clock;
    use drill_msgs::sensor_msgs::msg::JointState;
    use drill_msgs::std_msgs::msg::String as RosString;
    fn of<T: RosMessage>() -> (&'static str, &'static str) {
        (T::TYPE_NAME, T::DEFINITION)
    }
    [
        of::<JointState>(),
        of::<TorqueOnBit>(),
        of::<StringTorsion>(),
        of::<StringProfile>(),
        of::<Spectrum>(),
        of::<SafetyState>(),
        of::<Float64>(),
        of::<RosString>(),
        of::<Clock>(),
    ]
    .into_iter()
    .find(|(n, _)| *n == type_name)
}

/// One Foxglove channel per topic of the table, in its order.
pub fn channels(ctx: &Arc<foxglove::Context>) -> Result<Vec<Arc<RawChannel>>, String> {
    topics::TOPICS
        .iter()
        .map(|t| {
            let (name, def) = definition(t.type_name)
                .ok_or_else(|| format!("{}: no definition of {}", t.name, t.type_name))?;
            ChannelBuilder::new(t.name)
                .message_encoding("cdr")
                .schema(Schema::new(name, "ros2msg", def.as_bytes().to_vec()))
                .context(ctx)
                .build_raw()
                .map_err(|e| format!("{}: {e}", t.name))
        })
        .collect()
}

pub fn forward(channels: &[Arc<RawChannel>], index: usize, cdr: &[u8], t_ns: u64) {
    if let Some(ch) = channels.get(index) {
        ch.log_with_meta(
            cdr,
            PartialMetadata {
                log_time: Some(t_ns),
            },
        );
    }
}

/// Sends a job to the graph thread and waits (on a tokio worker, off the runtime's core
/// threads) for its outcome.
fn ask(jobs: &Mutex<mpsc::Sender<Job>>, op: Op) -> Option<Outcome> {
    let (tx, rx) = std::sync::mpsc::channel();
    let job = Job {
        op,
        reply: Box::new(move |o| {
            let _ = tx.send(o);
        }),
    };
    jobs.lock().ok()?.send(job).ok()?;
    rx.recv_timeout(std::time::Duration::from_secs(10)).ok()
}

fn to_fox(name: &str, v: &Value) -> Parameter {
    match v {
        Value::Double(x) => Parameter::float64(name, *x),
        Value::Integer(i) => Parameter::integer(name, *i),
        Value::Bool(b) => Parameter::bool(name, *b),
        Value::Str(s) => Parameter::string(name, s.to_string()),
        Value::DoubleArray(a) => Parameter::float64_array(name, a.iter().copied()),
    }
}

fn from_fox(p: &Parameter) -> Result<Value, String> {
    let bad = || format!("{}: a value of this type cannot be set here", p.name);
    Ok(match p.value.as_ref().ok_or_else(bad)? {
        ParameterValue::Float64(x) => Value::Double(*x),
        ParameterValue::Integer(i) => Value::Integer(*i),
        ParameterValue::Bool(b) => Value::Bool(*b),
        ParameterValue::String(s) => Value::Str(Cow::Owned(s.clone())),
        ParameterValue::Array(a) => Value::DoubleArray(Cow::Owned(
            a.iter()
                .map(|x| match x {
                    ParameterValue::Float64(f) => Ok(*f),
                    ParameterValue::Integer(i) => Ok(*i as f64),
                    _ => Err(bad()),
                })
                .collect::<Result<Vec<_>, _>>()?,
        )),
        ParameterValue::Dict(_) => return Err(bad()),
    })
}

struct Params {
    jobs: Arc<Mutex<mpsc::Sender<Job>>>,
    server: Arc<OnceLock<WebSocketServerHandle>>,
    commands: bool,
}

impl ParameterHandler for Params {
    fn get(
        &self,
        _client: AnyClient,
        names: Vec<String>,
        _request_id: Option<String>,
        responder: GetParametersResponder,
    ) {
        let jobs = Arc::clone(&self.jobs);
        std::thread::spawn(move || {
            let values = match ask(&jobs, Op::GetParams(names)) {
                Some(Outcome::Params { values, .. }) => values,
                _ => Vec::new(),
            };
            responder.respond(values.iter().map(|(n, v)| to_fox(n, v)).collect());
        });
    }

    fn set(
        &self,
        _client: AnyClient,
        parameters: Vec<Parameter>,
        _request_id: Option<String>,
        responder: SetParametersResponder,
    ) {
        let (jobs, server, commands) = (
            Arc::clone(&self.jobs),
            Arc::clone(&self.server),
            self.commands,
        );
        std::thread::spawn(move || {
            let names: Vec<String> = parameters.iter().map(|p| p.name.clone()).collect();
            let mut refused = Vec::new();
            let mut values = Vec::new();
            for p in &parameters {
                match from_fox(p) {
                    Ok(v) => values.push((p.name.clone(), v)),
                    Err(e) => refused.push(e),
                }
            }
            if !commands {
                refused = vec!["refused: this station needs a token, which Foxglove cannot send; set parameters from the panel".into()];
                values.clear();
            }
            if !values.is_empty() {
                match ask(&jobs, Op::SetParams(values)) {
                    Some(Outcome::Params { refused: no, .. }) => refused.extend(no),
                    Some(Outcome::Reply(r)) => refused.push(r.message),
                    _ => refused.push("no answer from the graph".into()),
                }
            }
            if let (Some(s), false) = (server.get(), refused.is_empty()) {
                s.publish_status(Status::warning(refused.join("; ")));
            }
            // The client is told the values now held: a refused set shows the old value.
            let held = match ask(&jobs, Op::GetParams(names)) {
                Some(Outcome::Params { values, .. }) => values,
                _ => Vec::new(),
            };
            let held: Vec<Parameter> = held.iter().map(|(n, v)| to_fox(n, v)).collect();
            if let Some(s) = server.get() {
                s.publish_parameter_values(held.clone());
            }
            responder.respond(held);
        });
    }
}

struct Listener {
    jobs: Arc<Mutex<mpsc::Sender<Job>>>,
    server: Arc<OnceLock<WebSocketServerHandle>>,
    commands: bool,
}

impl ServerListener for Listener {
    fn on_message_data(&self, _client: Client, channel: &ClientChannel, payload: &[u8]) {
        let value = match channel.encoding.as_str() {
            "cdr" => drill_msgs::from_cdr::<Float64>(payload)
                .map(|m| m.data)
                .map_err(|e| e.to_string()),
            "json" => serde_json::from_slice::<serde_json::Value>(payload)
                .map_err(|e| e.to_string())
                .and_then(|v| v["data"].as_f64().ok_or_else(|| "no numeric 'data'".into())),
            e => Err(format!("encoding {e} is not cdr or json")),
        };
        let status = match (self.commands, value) {
            (false, _) => {
                Some("refused: this station needs a token, which Foxglove cannot send".to_string())
            }
            (true, Err(e)) => Some(format!("refused: {}: {e}", channel.topic)),
            (true, Ok(value)) => {
                let op = Op::Publish {
                    topic: channel.topic.clone(),
                    value,
                };
                let (jobs, server) = (Arc::clone(&self.jobs), Arc::clone(&self.server));
                std::thread::spawn(move || {
                    if let Some(Outcome::Reply(r)) = ask(&jobs, op) {
                        if !r.success {
                            if let Some(s) = server.get() {
                                s.publish_status(Status::warning(r.message));
                            }
                        }
                    }
                });
                None
            }
        };
        if let (Some(msg), Some(s)) = (status, self.server.get()) {
            s.publish_status(Status::warning(msg));
        }
    }
}

fn service<S: RosService>(
    name: &str,
    jobs: &Arc<Mutex<mpsc::Sender<Job>>>,
    commands: bool,
    op: fn(&[u8]) -> Result<Op, String>,
    answer: fn(Outcome) -> Result<Vec<u8>, String>,
) -> Service {
    let schema = ServiceSchema::new(S::TYPE_NAME)
        .with_request("cdr", schema::<S::Request>())
        .with_response("cdr", schema::<S::Response>());
    let jobs = Arc::clone(jobs);
    Service::builder(name, schema).blocking_handler_fn(move |req| -> Result<Vec<u8>, String> {
        if !commands {
            return Err("refused: this station needs a token, which Foxglove cannot send".into());
        }
        let op = op(req.payload())?;
        answer(ask(&jobs, op).ok_or("no answer from the graph")?)
    })
}

/// Starts the server on `runtime`; the graph's messages reach it through [`forward`].
pub fn start(
    address: &str,
    port: u16,
    runtime: &tokio::runtime::Handle,
    ctx: &Arc<foxglove::Context>,
    jobs: mpsc::Sender<Job>,
    commands: bool,
) -> Result<Arc<OnceLock<WebSocketServerHandle>>, String> {
    let jobs = Arc::new(Mutex::new(jobs));
    let server = Arc::new(OnceLock::new());
    let brake = service::<drill_msgs::srv::TriggerBrake>(
        topics::DRILL_TRIGGER_BRAKE.name,
        &jobs,
        commands,
        |b| {
            Ok(Op::Brake(
                drill_msgs::from_cdr::<TriggerBrakeRequest>(b).map_err(|e| e.to_string())?,
            ))
        },
        |o| match o {
            Outcome::Brake(r) => Ok(drill_msgs::to_cdr(&r)),
            Outcome::Reply(r) => Ok(drill_msgs::to_cdr(&TriggerBrakeResponse {
                success: r.success,
                message: r.message,
            })),
            _ => Err("unexpected answer".into()),
        },
    );
    let reset = service::<drill_msgs::srv::ResetTrip>(
        topics::DRILL_RESET_TRIP.name,
        &jobs,
        commands,
        |b| {
            Ok(Op::ResetTrip(
                drill_msgs::from_cdr::<ResetTripRequest>(b).map_err(|e| e.to_string())?,
            ))
        },
        |o| match o {
            Outcome::ResetTrip(r) => Ok(drill_msgs::to_cdr(&r)),
            Outcome::Reply(r) => Ok(drill_msgs::to_cdr(&ResetTripResponse {
                success: r.success,
                message: r.message,
            })),
            _ => Err("unexpected answer".into()),
        },
    );
    let mut caps = vec![
        Capability::Parameters,
        Capability::Time,
        Capability::Services,
    ];
    if commands {
        caps.push(Capability::ClientPublish);
    }
    let handle = WebSocketServer::new()
        .name("drill_bridge")
        .bind(address, port)
        .context(ctx)
        .tokio_runtime(runtime)
        .capabilities(caps)
        .supported_encodings(["cdr", "json"])
        .services([brake, reset])
        .parameter_handler(Arc::new(Params {
            jobs: Arc::clone(&jobs),
            server: Arc::clone(&server),
            commands,
        }))
        .listener(Arc::new(Listener {
            jobs,
            server: Arc::clone(&server),
            commands,
        }))
        .start_blocking()
        .map_err(|e| format!("Foxglove server on {address}:{port}: {e}"))?;
    let _ = server.set(handle);
    Ok(server)
}
