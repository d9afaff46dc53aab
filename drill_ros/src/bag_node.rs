//! `drill_bag record`: subscribes to drill topics with their own types and writes every message,
//! re-encoded as the CDR it arrived in, to a [`BagWriter`]. Stops cleanly on SIGINT/SIGTERM
//! (metadata.yaml written); a kill loses at most the last flush period.

use super::node::{type_name, RosNode, StartError};
use super::qos;
use super::topics;
use super::wake::Wake;
use drill_bag::metadata::Qos;
use drill_bag::{BagWriter, TopicInfo};
use drill_core::params::ParamSet;
use drill_msgs::msg::{SafetyState, Spectrum, StringProfile, StringTorsion, TorqueOnBit};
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
    StringProfile,
    Spectrum,
    SafetyState,
    Float64,
    String,
    Clock,
}

impl Kind {
    /// The message type the recorder decodes a topic of the table as.
    fn of(type_name: &str) -> Option<Kind> {
        Some(match type_name {
            "sensor_msgs/msg/JointState" => Kind::JointState,
            "drill_msgs/msg/TorqueOnBit" => Kind::TorqueOnBit,
            "drill_msgs/msg/StringTorsion" => Kind::StringTorsion,
            "drill_msgs/msg/StringProfile" => Kind::StringProfile,
            "drill_msgs/msg/Spectrum" => Kind::Spectrum,
            "drill_msgs/msg/SafetyState" => Kind::SafetyState,
            "std_msgs/msg/Float64" => Kind::Float64,
            "std_msgs/msg/String" => Kind::String,
            "rosgraph_msgs/msg/Clock" => Kind::Clock,
            _ => return None,
        })
    }
}

/// A topic of the graph's table (`topics.yaml`) with the type it is recorded as; latched
/// topics are transient-local, which a subscriber must match to get the current value.
fn known(name: &str) -> Option<(Kind, bool)> {
    let t = topics::find(name)?;
    Some((Kind::of(t.type_name)?, t.qos == topics::QosKind::Latched))
}

/// Whether the table gives `name` the spectra profile (few, large messages: spectra and the
/// string's profile), which the recorder and player match instead of the streams' depth.
fn spectra_qos(name: &str) -> bool {
    topics::find(name).is_some_and(|t| t.qos == topics::QosKind::Spectra)
}

/// What `drill_bag record` records without topic arguments: the table's `record` topics (the
/// streams and the safety state, not the latched schedule or /clock, which replay regenerates).
pub fn default_topics() -> impl Iterator<Item = &'static str> {
    topics::TOPICS.iter().filter(|t| t.record).map(|t| t.name)
}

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
impl Recorded for StringProfile {
    fn stamp_ns(&self) -> Option<u64> {
        Some(self.header.stamp.as_nanos())
    }
}
impl Recorded for Spectrum {
    fn stamp_ns(&self) -> Option<u64> {
        Some(self.header.stamp.as_nanos())
    }
}
impl Recorded for SafetyState {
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
    wake: &mut Wake,
    name: &str,
    latched: bool,
) -> Result<Tap, StartError> {
    // qos::stream is 1000 deep, so a recorder that falls behind for a moment (a chunk being
    // compressed) still gets every sample of a reliable writer.
    let profile = if latched {
        qos::latched()
    } else if spectra_qos(name) {
        qos::spectra()
    } else {
        qos::stream()
    };
    let topic = n.topic(name, type_name::<T>(), &profile)?;
    let mut sub: Subscription<T> = n
        .node
        .create_subscription(&topic, None)
        .map_err(|e| StartError(format!("subscribing to {name}: {e:?}")))?;
    wake.register(&mut sub)
        .map_err(|e| StartError(format!("waiting on {name}: {e}")))?;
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

fn open_tap(
    n: &mut RosNode,
    bag: &mut BagWriter,
    wake: &mut Wake,
    name: &str,
) -> Result<Tap, StartError> {
    let Some((kind, latched)) = known(name) else {
        return Err(unknown(name));
    };
    match kind {
        Kind::JointState => tap::<JointState>(n, bag, wake, name, latched),
        Kind::TorqueOnBit => tap::<TorqueOnBit>(n, bag, wake, name, latched),
        Kind::StringTorsion => tap::<StringTorsion>(n, bag, wake, name, latched),
        Kind::StringProfile => tap::<StringProfile>(n, bag, wake, name, latched),
        Kind::Spectrum => tap::<Spectrum>(n, bag, wake, name, latched),
        Kind::SafetyState => tap::<SafetyState>(n, bag, wake, name, latched),
        Kind::Float64 => tap::<Float64>(n, bag, wake, name, latched),
        Kind::String => tap::<RosString>(n, bag, wake, name, latched),
        Kind::Clock => tap::<Clock>(n, bag, wake, name, latched),
    }
}

/// Checks topic names before anything is created, so a typo fails without leaving a bag.
pub fn check_topics(topics: &[String]) -> Result<(), StartError> {
    match topics.iter().find(|t| known(t).is_none()) {
        Some(t) => Err(unknown(t)),
        None => Ok(()),
    }
}

fn unknown(name: &str) -> StartError {
    let known: Vec<&str> = topics::TOPICS.iter().map(|t| t.name).collect();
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

/// When `drill_bag record` starts a new file.
#[derive(Debug, Clone, Copy, Default)]
pub struct Split {
    /// Every this much receive time (`--max-bag-duration`).
    pub duration: Option<Duration>,
    /// Once the open file holds this many bytes (`--max-bag-size`).
    pub bytes: Option<u64>,
}

/// Records `topics` into a new bag at `out` until SIGINT/SIGTERM, in new files as `split` says.
pub fn record(
    argv: impl IntoIterator<Item = String>,
    out: &Path,
    topics: &[String],
    split: Split,
) -> Result<(), StartError> {
    check_topics(topics)?;
    let mut n = RosNode::start(NODE_NAME, argv, ParamSet::new(&[]), &[])?;
    let mut bag = BagWriter::create(out).map_err(|e| StartError(e.to_string()))?;
    if let Some(d) = split.duration {
        bag = bag.split_every(d);
    }
    if let Some(b) = split.bytes {
        bag = bag.split_at_size(b);
    }
    let mut wake = n.wake_on(&mut [])?;
    let mut taps = Vec::new();
    for t in topics {
        taps.push(open_tap(&mut n, &mut bag, &mut wake, t)?);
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
            // Until a sample or a parameter request; the timeout bounds how late a stop is
            // seen and how long a due flush waits.
            wake.wait(Duration::from_millis(50));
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

/// One replayed topic: decodes a stored CDR message into its type and publishes it.
type Emit = Box<dyn Fn(&[u8]) -> Result<(), String>>;

struct Outlet {
    emit: Emit,
    /// Matched subscribers now (for `--wait-for-subscribers`).
    matched: Box<dyn Fn(&ros2_client::Node) -> usize>,
}

fn outlet<T>(n: &mut RosNode, name: &str, latched: bool) -> Result<Outlet, StartError>
where
    T: drill_msgs::RosMessage + ros2_client::Message + serde::de::DeserializeOwned + 'static,
{
    // A deep history: a subscriber that this writer has matched may not yet have matched the
    // writer (RustDDS drops data from writers it has not discovered) and asks for the early
    // samples again once it has; they must still be there to resend.
    let profile = if latched {
        qos::latched()
    } else if spectra_qos(name) {
        qos::spectra()
    } else {
        qos::stream().history(ros2_client::qos::History::KeepLast { depth: 10_000 })
    };
    let topic = n.topic(name, type_name::<T>(), &profile)?;
    let publisher: std::sync::Arc<ros2_client::Publisher<T>> = std::sync::Arc::new(
        n.node
            .create_publisher(&topic, None)
            .map_err(|e| StartError(format!("publishing {name}: {e:?}")))?,
    );
    let p2 = std::sync::Arc::clone(&publisher);
    let name = name.to_string();
    Ok(Outlet {
        emit: Box::new(move |cdr| {
            let m: T = drill_msgs::from_cdr(cdr)
                .map_err(|e| format!("{name}: stored message does not decode: {e}"))?;
            publisher
                .publish(m)
                .map_err(|e| format!("{name}: publish failed: {e:?}"))
        }),
        matched: Box::new(move |node| p2.get_subscription_count(node)),
    })
}

fn open_outlet(n: &mut RosNode, name: &str) -> Result<Outlet, StartError> {
    let Some((kind, latched)) = known(name) else {
        return Err(unknown(name));
    };
    match kind {
        Kind::JointState => outlet::<JointState>(n, name, latched),
        Kind::TorqueOnBit => outlet::<TorqueOnBit>(n, name, latched),
        Kind::StringTorsion => outlet::<StringTorsion>(n, name, latched),
        Kind::StringProfile => outlet::<StringProfile>(n, name, latched),
        Kind::Spectrum => outlet::<Spectrum>(n, name, latched),
        Kind::SafetyState => outlet::<SafetyState>(n, name, latched),
        Kind::Float64 => outlet::<Float64>(n, name, latched),
        Kind::String => outlet::<RosString>(n, name, latched),
        Kind::Clock => outlet::<Clock>(n, name, latched),
    }
}

/// How `drill_bag play` replays.
#[derive(Debug, Clone)]
pub struct PlayOptions {
    /// Replay speed: 2 = twice as fast as recorded.
    pub rate: f64,
    pub looped: bool,
    /// Only these topics (empty: all in the bag).
    pub topics: Vec<String>,
    /// Publish /clock with each message's publish time (the plant's sim time).
    pub clock: bool,
    /// Before the first message, wait (up to this long) until every topic has a subscriber.
    pub wait_for_subscribers: Option<Duration>,
    /// Start this far (log time) into the bag.
    pub start_offset: Duration,
    /// Play only this much log time from the first message played.
    pub playback_duration: Option<Duration>,
}

/// Replays the bag at `dir` with the recorded timing (log times) scaled by `rate`.
pub fn play(
    argv: impl IntoIterator<Item = String>,
    dir: &Path,
    o: &PlayOptions,
) -> Result<(), StartError> {
    let info = drill_bag::info(dir).map_err(|e| StartError(e.to_string()))?;
    if !o.topics.is_empty() {
        check_topics(&o.topics)?;
    }
    let files: Vec<std::path::PathBuf> = info.files.iter().map(|(f, _)| dir.join(f)).collect();
    let from_ns = if o.start_offset.is_zero() {
        0
    } else {
        info.start_ns
            .saturating_add(o.start_offset.as_nanos() as u64)
    };
    let stream = || {
        drill_bag::messages_from(&files, &o.topics, from_ns).map_err(|e| StartError(e.to_string()))
    };
    // Opened once before the node starts, so a bag that cannot be read fails the command.
    let mut messages = stream()?.peekable();
    let wanted: Vec<&drill_bag::reader::TopicSummary> = info
        .topics
        .iter()
        .filter(|t| t.count > 0 && (o.topics.is_empty() || o.topics.contains(&t.name)))
        .collect();
    let count: u64 = wanted.iter().map(|t| t.count).sum();
    let mut n = RosNode::start(NODE_NAME, argv, ParamSet::new(&[]), &[])?;
    let mut names: Vec<String> = wanted.iter().map(|t| t.name.clone()).collect();
    names.sort();
    names.dedup();
    let mut outlets = std::collections::BTreeMap::new();
    for t in &names {
        outlets.insert(t.clone(), open_outlet(&mut n, t)?);
    }
    let clock = if o.clock {
        Some(open_outlet(&mut n, topics::CLOCK.name)?)
    } else {
        None
    };
    if let Some(limit) = o.wait_for_subscribers {
        let end = std::time::Instant::now() + limit;
        while n.running()
            && std::time::Instant::now() < end
            && outlets.values().any(|w| (w.matched)(&n.node) == 0)
        {
            std::thread::sleep(Duration::from_millis(10)); // polling the match state, not a fixed wait
        }
    }
    n.log(
        LogLevel::Info,
        &format!(
            "playing {} topics from {} at {}x ({count} messages in the bag{})",
            names.len(),
            dir.display(),
            o.rate,
            match (o.start_offset.is_zero(), o.playback_duration) {
                (true, None) => String::new(),
                (_, d) => format!(
                    "; from {} s{}",
                    o.start_offset.as_secs_f64(),
                    d.map(|d| format!(" for {} s", d.as_secs_f64()))
                        .unwrap_or_default()
                ),
            }
        ),
    );
    let first = match messages.peek() {
        None => {
            n.log(LogLevel::Warn, "nothing to play");
            return Ok(());
        }
        Some(Err(e)) => return Err(StartError(e.to_string())),
        Some(Ok(m)) => m.log_ns,
    };
    let mut played = 0u64;
    let mut pass = 0u64;
    let mut unlisted = std::collections::BTreeSet::new();
    'outer: loop {
        if pass > 0 {
            messages = stream()?.peekable();
        }
        pass += 1;
        let start = std::time::Instant::now();
        for m in messages.by_ref() {
            let m = match m {
                Ok(m) => m,
                // Everything before the damage has been played; the error ends the command.
                Err(e) => {
                    n.log(
                        LogLevel::Error,
                        &format!("played {played} messages, then: {e}"),
                    );
                    return Err(StartError(e.to_string()));
                }
            };
            let since = m.log_ns.saturating_sub(first);
            if o.playback_duration
                .is_some_and(|d| u128::from(since) > d.as_nanos())
            {
                break;
            }
            let due = start + Duration::from_secs_f64(since as f64 * 1e-9 / o.rate);
            while std::time::Instant::now() < due {
                if !n.running() {
                    break 'outer;
                }
                n.poll_params();
                let left = due.saturating_duration_since(std::time::Instant::now());
                std::thread::sleep(left.min(Duration::from_millis(5)));
            }
            let Some(outlet) = outlets.get(&m.topic) else {
                if unlisted.insert(m.topic.clone()) {
                    let why =
                        "is in the files but not in the bag's metadata; its messages are skipped";
                    n.log(LogLevel::Warn, &format!("{} {why}", m.topic));
                }
                continue;
            };
            if let Some(c) = &clock {
                let ns = m.publish_ns;
                let cdr = drill_msgs::to_cdr(&Clock {
                    clock: drill_msgs::builtin_interfaces::msg::Time {
                        sec: (ns / 1_000_000_000) as i32,
                        nanosec: (ns % 1_000_000_000) as u32,
                    },
                });
                (c.emit)(&cdr).map_err(StartError)?;
            }
            if let Err(e) = (outlet.emit)(&m.data) {
                n.log(LogLevel::Warn, &format!("{e}; skipped"));
                continue;
            }
            played += 1;
        }
        if !o.looped {
            break;
        }
    }
    n.log(LogLevel::Info, &format!("played {played} messages"));
    Ok(())
}
