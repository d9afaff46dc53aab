//! Test tool for the DDS Security graph test (tests/ros/test_security.py): one participant that
//! tries one thing and says on stdout, one JSON object a line, what happened. It reads the same
//! environment and `--ros-args --enclave` as the nodes, so it runs secured with any enclave, or
//! unsecured (built without the `security` feature, or without ROS_SECURITY_ENABLE).
//!
//! ```text
//! drill_probe publish TOPIC VALUE SECONDS [--ros-args -e ENCLAVE]   std_msgs/Float64 at 20 Hz
//!                                                                   (SECONDS from the first match)
//! drill_probe brake SECONDS [release] [--ros-args -e ENCLAVE]       one TriggerBrake (sudden, 1 N),
//!                                                                   sent once the server matches
//! drill_probe watch [--ros-args -e ENCLAVE]                         /joint_states top-drive speed
//! ```
//!
//! Not a product node (no parameter services, no rosout), so that its permissions need no more
//! than the commands it is testing.

use drill_msgs::sensor_msgs::msg::JointState;
use drill_msgs::srv::{TriggerBrakeRequest, TriggerBrakeResponse};
use drill_msgs::std_msgs::msg::Float64;
use drill_ros::security::{participant, SecurityEnv};
use drill_ros::{qos, type_name, RosArgs, RosEnv};
use ros2_client::{Context, Name, Node, NodeName, NodeOptions, ServiceMapping, ServiceTypeName};
use std::future::Future;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// One line of the report: `fields` are JSON values already (see [`text`]).
fn say(event: &str, fields: &[(&str, String)]) {
    let mut line = format!("{{\"event\": {}", text(event));
    for (k, v) in fields {
        line.push_str(&format!(", \"{k}\": {v}"));
    }
    println!("{line}}}");
}

/// A JSON string (control characters as spaces: the messages are one line each).
fn text(s: impl std::fmt::Display) -> String {
    let s: String = s
        .to_string()
        .chars()
        .map(|c| if c.is_control() { ' ' } else { c })
        .collect();
    format!("\"{}\"", s.replace('\\', "\\\\").replace('"', "\\\""))
}

fn node(args: &RosArgs) -> Result<(Node, Option<String>), String> {
    let env = RosEnv::from_env()?;
    let sec = SecurityEnv::from_env(args.enclave.as_deref())?;
    let (p, note) = participant(&env, &sec)?;
    let ctx = Context::from_domain_participant(p).map_err(|e| format!("context: {e:?}"))?;
    let name = NodeName::new("/", "drill_probe").map_err(|e| format!("{e:?}"))?;
    let node = ctx
        .new_node(
            name,
            NodeOptions::new()
                .enable_rosout(false)
                .start_parameter_services(false),
        )
        .map_err(|e| format!("node: {e:?}"))?;
    Ok((node, note.map(|n| n.text)))
}

fn seconds(s: Option<&String>) -> Result<Duration, String> {
    s.and_then(|s| s.parse::<f64>().ok())
        .filter(|s| s.is_finite() && *s >= 0.0)
        .map(Duration::from_secs_f64)
        .ok_or_else(|| "expected SECONDS".to_string())
}

fn run(args: RosArgs, stop: Arc<AtomicBool>) -> Result<(), String> {
    let (mut node, note) = node(&args)?;
    let r = act(&mut node, note, &args, &stop);
    // On every path: dropping a node whose spinner still runs can hang the exit.
    node.stop_spinner();
    // The report is complete here. The participant is not torn down but ends with the process:
    // its teardown (the event loop's join and, secured, the handshakes' state) is nothing a
    // one-shot probe needs, and a probe that hangs in it would stall the test that ran it.
    std::mem::forget(node);
    r
}

fn act(
    node: &mut Node,
    note: Option<String>,
    args: &RosArgs,
    stop: &AtomicBool,
) -> Result<(), String> {
    say(
        "started",
        &[("security", text(note.unwrap_or_else(|| "off".into())))],
    );
    // Discovery (and the graph the match counts come from) runs in the spinner.
    let spinner = node.spinner().map_err(|e| format!("spinner: {e:?}"))?;
    std::thread::spawn(move || {
        let _ = futures::executor::block_on(spinner.spin());
    });
    let cmd = args.other.first().map(String::as_str);
    match cmd {
        Some("publish") => {
            let topic = args.other.get(1).ok_or("publish: expected TOPIC")?;
            let value: f64 = args
                .other
                .get(2)
                .and_then(|v| v.parse().ok())
                .ok_or("publish: expected VALUE")?;
            let dur = seconds(args.other.get(3))?;
            let t = Name::parse(topic)
                .map_err(|e| format!("{topic}: {e:?}"))
                .and_then(|n| {
                    node.create_topic(&n, type_name::<Float64>(), &qos::stream())
                        .map_err(|e| format!("{e:?}"))
                });
            let publisher = match t.and_then(|t| {
                node.create_publisher::<Float64>(&t, None)
                    .map_err(|e| format!("{e:?}"))
            }) {
                Ok(p) => p,
                Err(e) => {
                    // The local access control check: what a well-behaved participant meets.
                    say("refused", &[("error", text(e))]);
                    return Ok(());
                }
            };
            say("created", &[]);
            // SECONDS of publishing from the first match (a secured handshake takes a while and
            // a volatile reader misses what came before), or SECONDS unmatched: a refused
            // participant gets as long to make its effect as an accepted one.
            let (mut start, mut sent, mut matched) = (Instant::now(), 0u64, 0usize);
            while start.elapsed() < dur && !stop.load(Ordering::Relaxed) {
                let now = publisher.get_subscription_count(node);
                if matched == 0 && now > 0 {
                    start = Instant::now();
                }
                matched = matched.max(now);
                if publisher.publish(Float64 { data: value }).is_ok() {
                    sent += 1;
                }
                std::thread::sleep(Duration::from_millis(50));
            }
            say(
                "done",
                &[("sent", sent.to_string()), ("matched", matched.to_string())],
            );
        }
        Some("brake") => {
            let dur = seconds(args.other.get(1))?;
            let name = Name::parse("/drill/trigger_brake").map_err(|e| format!("{e:?}"))?;
            let client = match node.create_client::<TriggerBrakeRequest, TriggerBrakeResponse>(
                ServiceMapping::Enhanced,
                &name,
                &ServiceTypeName::new("drill_msgs", "TriggerBrake"),
                qos::services(),
                qos::services(),
            ) {
                Ok(c) => c,
                Err(e) => {
                    say("refused", &[("error", text(format!("{e:?}")))]);
                    return Ok(());
                }
            };
            say("created", &[]);
            let release = args.other.get(2).map(String::as_str) == Some("release");
            let request = TriggerBrakeRequest {
                mode: if release {
                    TriggerBrakeRequest::MODE_RELEASE
                } else {
                    TriggerBrakeRequest::MODE_SUDDEN
                },
                force: if release { 0.0 } else { 1.0 },
                ramp_time: 0.0,
            };
            // One request, once the server's reader and writer are matched, and only its own
            // reply counts: a resend would be served as a second brake command (under DDS
            // Security a request written right after the match is delayed, not lost, and
            // reliable delivery brings it in the end).
            let start = Instant::now();
            let mut ready = std::pin::pin!(client.wait_for_service(&node));
            let mut cx = std::task::Context::from_waker(futures::task::noop_waker_ref());
            let mut sent = None;
            while start.elapsed() < dur && !stop.load(Ordering::Relaxed) {
                if sent.is_none() && ready.as_mut().poll(&mut cx).is_ready() {
                    match client.send_request(request.clone()) {
                        Ok(id) => {
                            say("sent", &[]);
                            sent = Some(id);
                        }
                        Err(e) => {
                            say("error", &[("error", text(format!("{e:?}")))]);
                            return Ok(());
                        }
                    }
                }
                if let Ok(Some((id, r))) = client.receive_response() {
                    if Some(id) == sent {
                        say(
                            "reply",
                            &[
                                ("success", r.success.to_string()),
                                ("message", text(&r.message)),
                            ],
                        );
                        return Ok(());
                    }
                }
                std::thread::sleep(Duration::from_millis(10));
            }
            say("timeout", &[]);
        }
        Some("watch") => {
            let name = Name::parse("/joint_states").map_err(|e| format!("{e:?}"))?;
            let t = node
                .create_topic(&name, type_name::<JointState>(), &qos::stream())
                .map_err(|e| format!("{e:?}"))?;
            let sub = node
                .create_subscription::<JointState>(&t, None)
                .map_err(|e| format!("{e:?}"))?;
            say("created", &[]);
            while !stop.load(Ordering::Relaxed) {
                match sub.take() {
                    Ok(Some((m, _))) => {
                        let t = m.header.stamp.sec as f64 + m.header.stamp.nanosec as f64 * 1e-9;
                        let w = m.velocity.first().copied().unwrap_or(f64::NAN);
                        say(
                            "joint_states",
                            &[("t", format!("{t:.3}")), ("omega_top", format!("{w:.4}"))],
                        );
                    }
                    _ => std::thread::sleep(Duration::from_millis(2)),
                }
            }
        }
        _ => {
            return Err(
                "usage: drill_probe publish TOPIC VALUE SECONDS | brake SECONDS [release] | watch"
                    .into(),
            )
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    let args = match RosArgs::parse(std::env::args().skip(1)) {
        Ok(a) => a,
        Err(e) => {
            eprintln!("drill_probe: error: {e}");
            return ExitCode::from(2);
        }
    };
    let stop = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        let _ = signal_hook::flag::register(sig, Arc::clone(&stop));
    }
    match run(args, stop) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // The same refusal a node gives, on stdout as well so the test reads one stream.
            say("error", &[("error", text(&e))]);
            eprintln!("drill_probe: error: {e}");
            ExitCode::from(2)
        }
    }
}
