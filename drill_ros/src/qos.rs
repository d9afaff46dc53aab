//! The QoS profiles of our endpoints, named for what they carry (ROS 2 defaults unless said).

use ros2_client::qos::{Durability, History, Reliability, WhenFull};
use ros2_client::QosProfile;

const RELIABLE: Reliability = Reliability::Reliable {
    when_full: WhenFull::DEFAULT,
};

/// Streams (`/joint_states`, TOB, torsion, commands): reliable keep-last, which both reliable
/// and best-effort subscribers match, as rclcpp's default does, but 1000 deep instead of 10.
/// A RustDDS reliable writer admits at most `depth` unacknowledged samples and then blocks its
/// caller (up to 100 ms per write): with 10, one reader acknowledging a few ms late at the
/// graph's kHz rates stalled the plant's loop. 1000 is a second at 1 kHz of slack.
pub fn stream() -> QosProfile {
    QosProfile::publisher_default()
        .reliability(RELIABLE)
        .durability(Durability::Volatile)
        .history(History::KeepLast {
            depth: STREAM_DEPTH,
        })
}

/// Spectra (tens of kB each, about one a second): reliable keep-last 10. A thousand of them
/// retained at the writer and at every reader held tens of MB per endpoint, growing for the
/// first quarter hour of a run; ten seconds of slack is plenty at their rate.
pub fn spectra() -> QosProfile {
    stream().history(History::KeepLast { depth: 10 })
}

/// History depth of [`stream`].
pub const STREAM_DEPTH: usize = 1000;

/// Latched state (the active gain schedule, the plant's status): transient-local depth 1, so a
/// late subscriber gets the current value (stack pitfall 6).
pub fn latched() -> QosProfile {
    stream()
        .durability(Durability::TransientLocal)
        .history(History::KeepLast { depth: 1 })
}

/// Services: rmw's services default (reliable, volatile, keep-last 10).
pub fn services() -> QosProfile {
    stream()
}

/// `/parameter_events`: rclcpp's profile, reliable keep-last 1000.
pub fn parameter_events() -> QosProfile {
    stream().history(History::KeepLast { depth: 1000 })
}

/// `/clock`: rclcpp's clock QoS, best-effort keep-last 1 would drop nothing at our rates but
/// would not match a reliable subscriber; keep it reliable.
pub fn clock() -> QosProfile {
    stream().history(History::KeepLast { depth: 1 })
}
