//! The graph's topics and services, generated from `drill_ros/topics.yaml` (the one table that
//! the recorder, the DDS Security permissions and the Python side read too).

use ros2_client::QosProfile;

/// Which of [`super::qos`]'s profiles a topic's publisher offers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QosKind {
    Stream,
    Spectra,
    Latched,
    Clock,
}

impl QosKind {
    pub fn profile(self) -> QosProfile {
        match self {
            QosKind::Stream => super::qos::stream(),
            QosKind::Spectra => super::qos::spectra(),
            QosKind::Latched => super::qos::latched(),
            QosKind::Clock => super::qos::clock(),
        }
    }
}

/// One topic of the graph.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Topic {
    /// Absolute, as the nodes resolve it in the root namespace.
    pub name: &'static str,
    /// `pkg/msg/Type`.
    pub type_name: &'static str,
    pub qos: QosKind,
    pub publishers: &'static [&'static str],
    pub subscribers: &'static [&'static str],
    /// In `drill_bag record`'s default set.
    pub record: bool,
}

impl Topic {
    /// The name relative to the node's namespace (`drill/speed_setpoint`), as a node that may be
    /// started under a namespace asks for it.
    pub fn relative(&self) -> &'static str {
        &self.name[1..]
    }
}

/// One service of the graph.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Service {
    pub name: &'static str,
    pub type_name: &'static str,
    pub server: &'static str,
    pub clients: &'static [&'static str],
}

impl Service {
    pub fn relative(&self) -> &'static str {
        &self.name[1..]
    }
}

include!(concat!(env!("OUT_DIR"), "/topics.rs"));

/// The topic of the table with this absolute name.
pub fn find(name: &str) -> Option<&'static Topic> {
    TOPICS.iter().find(|t| t.name == name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_holds_the_graph_and_the_recorder_default_includes_safety() {
        assert_eq!(JOINT_STATES.relative(), "joint_states");
        assert_eq!(find("/drill/safety").map(|t| t.qos), Some(QosKind::Latched));
        assert!(SAFETY_RECORDED_BY_DEFAULT);
        for t in TOPICS {
            assert!(
                !t.publishers.is_empty(),
                "{} has no publisher in the table",
                t.name
            );
        }
        assert_eq!(DRILL_TRIGGER_BRAKE.server, "drill_plant");
    }

    const SAFETY_RECORDED_BY_DEFAULT: bool = DRILL_SAFETY.record;
}
