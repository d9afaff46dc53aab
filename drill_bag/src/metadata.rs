//! `metadata.yaml` of a rosbag2 bag, version 9 as Jazzy writes it, and the QoS profile list that
//! goes both there (as a YAML list) and into each MCAP channel (as the same list in a string).

use serde::{Deserialize, Serialize};

/// The version Jazzy's rosbag2 writes; `ros2 bag` refuses newer ones.
pub const VERSION: u32 = 9;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MetadataFile {
    pub rosbag2_bagfile_information: BagMetadata,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BagMetadata {
    pub version: u32,
    pub storage_identifier: String,
    pub duration: Nanos,
    pub starting_time: SinceEpoch,
    pub message_count: u64,
    pub topics_with_message_count: Vec<TopicCount>,
    /// Empty: MCAP compresses its chunks itself, which rosbag2 does not count as bag compression.
    pub compression_format: String,
    pub compression_mode: String,
    pub relative_file_paths: Vec<String>,
    pub files: Vec<FileInfo>,
    #[serde(default)]
    pub custom_data: Option<std::collections::BTreeMap<String, String>>,
    pub ros_distro: String,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Nanos {
    pub nanoseconds: u64,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SinceEpoch {
    pub nanoseconds_since_epoch: u64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TopicCount {
    pub topic_metadata: TopicMetadata,
    pub message_count: u64,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TopicMetadata {
    pub name: String,
    /// e.g. `sensor_msgs/msg/JointState`.
    #[serde(rename = "type")]
    pub type_name: String,
    pub serialization_format: String,
    #[serde(default)]
    pub offered_qos_profiles: Vec<Qos>,
    #[serde(default)]
    pub type_description_hash: String,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FileInfo {
    pub path: String,
    pub starting_time: SinceEpoch,
    pub duration: Nanos,
    pub message_count: u64,
}

/// One offered QoS profile, in rosbag2's v9 spelling (policy names in lower case).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Qos {
    pub history: String,
    pub depth: u32,
    pub reliability: String,
    pub durability: String,
    pub deadline: QosTime,
    pub lifespan: QosTime,
    pub liveliness: String,
    pub liveliness_lease_duration: QosTime,
    pub avoid_ros_namespace_conventions: bool,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct QosTime {
    pub sec: i64,
    pub nsec: u32,
}

/// rmw's "infinite" duration, which is what rosbag2 writes for unset deadline and lifespan.
pub const INFINITE: QosTime = QosTime {
    sec: 9_223_372_036,
    nsec: 854_775_807,
};

impl Qos {
    /// Reliable keep-last `depth`, `volatile` or `transient_local`: the two profiles our nodes
    /// offer (ros::qos), which `ros2 bag play` re-offers.
    pub fn reliable(depth: u32, transient_local: bool) -> Self {
        Self {
            history: "keep_last".into(),
            depth,
            reliability: "reliable".into(),
            durability: if transient_local {
                "transient_local".into()
            } else {
                "volatile".into()
            },
            deadline: INFINITE,
            lifespan: INFINITE,
            liveliness: "automatic".into(),
            liveliness_lease_duration: INFINITE,
            avoid_ros_namespace_conventions: false,
        }
    }
}

/// The profiles as the YAML text an MCAP channel's `offered_qos_profiles` holds.
pub fn qos_yaml(profiles: &[Qos]) -> String {
    serde_norway::to_string(profiles)
        .expect("QoS profiles are plain data")
        .trim_end()
        .to_string()
}

impl MetadataFile {
    pub fn to_yaml(&self) -> String {
        serde_norway::to_string(self).expect("bag metadata is plain data")
    }

    pub fn from_yaml(text: &str) -> Result<Self, String> {
        serde_norway::from_str(text).map_err(|e| e.to_string())
    }
}
