//! `drill_bag record`: subscribes to drill topics with their own types and writes every message,
//! re-encoded as the CDR it arrived in, to a [`BagWriter`]. Stops cleanly on SIGINT/SIGTERM
//! (metadata.yaml written); a kill loses at most the last flush period.

use super::node::{type_name, RosNode, StartError};
use super::qos;
use crate::bag::metadata::Qos;
use crate::bag::{BagWriter, TopicInfo};
use crate::params::ParamSet;
use drill_msgs::msg::{Spectrum, StringTorsion, TorqueOnBit};
use drill_msgs::rosgraph_msgs::msg::Clock;
use drill_msgs::sensor_msgs::msg::JointState;
use drill_msgs::std_msgs::msg::{Float64, String as RosString};
use drill_msgs::RosMessage;
use ros2_client::log::LogLevel;
use ros2_client::Subscription;
use std::path::Path;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

pub const NODE_NAME: &str = "drill_bag";

#[derive(Debug, Clone, Copy)]
enum Kind {
    JointState,
    TorqueOnBit,
    StringTorsion,
    Spectrum,
    Float64,
    String,
    Clock,
}

/// The topics of the drill graph (README "The ROS 2 graph") and their types; `latched` topics
/// are transient-local, which a subscriber must match to get the current value.
const KNOWN: &[(&str, Kind, bool)] = &[
    ("/joint_states", Kind::JointState, false),
    ("/drill/torque_on_bit", Kind::TorqueOnBit, false),
    ("/drill/string_torsion", Kind::StringTorsion, false),
    ("/drill/weight_on_bit", Kind::Float64, false),
    ("/drill/spectrum/bit_speed", Kind::Spectrum, false),
    ("/drill/spectrum/string_torsion", Kind::Spectrum, false),
    ("/drill/speed_setpoint", Kind::Float64, false),
    ("/drill/wob_command", Kind::Float64, false),
    ("/drill/armature_voltage", Kind::Float64, false),
    ("/drill/wob_applied", Kind::Float64, false),
    ("/drill/active_schedule", Kind::String, true),
    ("/clock", Kind::Clock, false),
];

/// What `drill_bag record` records without topic arguments: the streams, not the latched
/// schedule or /clock (which replay regenerates).
pub const DEFAULT_TOPICS: &[&str] = &[
    "/joint_states",
    "/drill/torque_on_bit",
    "/drill/string_torsion",
    "/drill/weight_on_bit",
    "/drill/spectrum/bit_speed",
    "/drill/spectrum/string_torsion",
    "/drill/speed_setpoint",
    "/drill/wob_command",
    "/drill/armature_voltage",
    "/drill/wob_applied",
];

/// Messages whose header stamp becomes the MCAP publish time: the plant stamps with simulated
/// time, which replay and analysis need beside the wall-clock receive time.
trait Recorded: RosMessage + ros2_client::Message + 'static {
    fn stamp_ns(&self) -> Option<u64> {
        None
    }
}
impl Recorded for JointState {
    fn stamp_ns(&self) -> Option<u64> {
        Some(self.header.stamp.as_nanos())
    }
}
impl Recorded for TorqueOnBit {
    fn stamp_ns(&self) -> Option<u64> {
        Some(self.header.stamp.as_nanos())
    }
}
impl Recorded for StringTorsion {
    fn stamp_ns(&self) -> Option<u64> {
        Some(self.header.stamp.as_nanos())
    }
}
impl Recorded for Spectrum {
    fn stamp_ns(&self) -> Option<u64> {
        Some(self.header.stamp.as_nanos())
    }
}
impl Recorded for Clock {
    fn stamp_ns(&self) -> Option<u64> {
        Some(self.clock.as_nanos())
    }
}
impl Recorded for Float64 {}
impl Recorded for RosString {}

/// The next message of a subscription as (CDR, header stamp in ns), if one is waiting.
type Take = Box<dyn FnMut() -> Option<(Vec<u8>, Option<u64>)>>;

/// One subscription, typed inside, and the bag channel it goes to.
struct Tap {
    channel: usize,
    take: Take,
}

fn tap<T: Recorded>(
    n: &mut RosNode,
    bag: &mut BagWriter,
    name: &str,
    latched: bool,
) -> Result<Tap, StartError> {
    // Deeper than the publishers' 10, so a recorder that falls behind for a moment (a chunk
    // being compressed) still gets every sample of a reliable writer.
    let profile = if latched {
        qos::latched()
    } else {
        qos::stream().history(ros2_client::qos::History::KeepLast { depth: 1000 })
    };
    let topic = n.topic(name, type_name::<T>(), &profile)?;
    let sub: Subscription<T> = n
        .node
        .create_subscription(&topic, None)
        .map_err(|e| StartError(format!("subscribing to {name}: {e:?}")))?;
    let offered = if latched {
        Qos::reliable(1, true)
    } else {
        Qos::reliable(10, false)
    };
    let channel = bag
        .add_topic(TopicInfo::of::<T>(&n.resolve(name), vec![offered]))
        .map_err(|e| StartError(e.to_string()))?;
    Ok(Tap {
        channel,
        take: Box::new(move || loop {
            match sub.take() {
                Ok(Some((m, _))) => return Some((drill_msgs::to_cdr(&m), m.stamp_ns())),
                Ok(None) => return None,
                // A sample that does not deserialize is skipped, as rosbag2 would not see it.
                Err(_) => continue,
            }
        }),
    })
}

fn open_tap(n: &mut RosNode, bag: &mut BagWriter, name: &str) -> Result<Tap, StartError> {
    let Some(&(_, kind, latched)) = KNOWN.iter().find(|(t, _, _)| *t == name) else {
        return Err(unknown(name));
    };
    match kind {
        Kind::JointState => tap::<JointState>(n, bag, name, latched),
        Kind::TorqueOnBit => tap::<TorqueOnBit>(n, bag, name, latched),
        Kind::StringTorsion => tap::<StringTorsion>(n, bag, name, latched),
        Kind::Spectrum => tap::<Spectrum>(n, bag, name, latched),
        Kind::Float64 => tap::<Float64>(n, bag, name, latched),
        Kind::String => tap::<RosString>(n, bag, name, latched),
        Kind::Clock => tap::<Clock>(n, bag, name, latched),
    }
}

/// Checks topic names before anything is created, so a typo fails without leaving a bag.
pub fn check_topics(topics: &[String]) -> Result<(), StartError> {
    match topics
        .iter()
        .find(|t| !KNOWN.iter().any(|(k, _, _)| k == t))
    {
        Some(t) => Err(unknown(t)),
        None => Ok(()),
    }
}

fn unknown(name: &str) -> StartError {
    let known: Vec<&str> = KNOWN.iter().map(|(t, _, _)| *t).collect();
    StartError(format!(
        "unknown topic {name}: drill_bag records only the drill graph's topics ({})",
        known.join(", ")
    ))
}

fn now_ns() -> u64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

/// Records `topics` into a new bag at `out` until SIGINT/SIGTERM, in a new file every
/// `split` of receive time if given.
pub fn record(
    argv: impl IntoIterator<Item = String>,
    out: &Path,
    topics: &[String],
    split: Option<Duration>,
) -> Result<(), StartError> {
    check_topics(topics)?;
    let mut n = RosNode::start(NODE_NAME, argv, ParamSet::new(&[]), &[])?;
    let mut bag = BagWriter::create(out).map_err(|e| StartError(e.to_string()))?;
    if let Some(d) = split {
        bag = bag.split_every(d);
    }
    let mut taps = Vec::new();
    for t in topics {
        taps.push(open_tap(&mut n, &mut bag, t)?);
    }
    n.log(
        LogLevel::Info,
        &format!(
            "recording {} topics into {}",
            topics.len(),
            bag.file_path().display()
        ),
    );
    while n.running() {
        n.poll_params();
        let mut got = 0;
        for tap in &mut taps {
            while let Some((cdr, stamp)) = (tap.take)() {
                let t = now_ns();
                bag.write(tap.channel, t, stamp.unwrap_or(t), &cdr)
                    .map_err(|e| StartError(e.to_string()))?;
                got += 1;
            }
        }
        bag.flush_if_due().map_err(|e| StartError(e.to_string()))?;
        if got == 0 {
            // Polling: ros2-client's blocking waits are per subscription; 1 ms keeps the
            // readers' queues short at the graph's few kHz.
            std::thread::sleep(Duration::from_millis(1));
        }
    }
    let count = bag.message_count();
    let path = bag.file_path();
    bag.finish().map_err(|e| StartError(e.to_string()))?;
    n.log(
        LogLevel::Info,
        &format!("recorded {count} messages into {}", path.display()),
    );
    Ok(())
}
