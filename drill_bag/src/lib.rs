//! rosbag2 bags without ROS: MCAP files with the `ros2` profile and `metadata.yaml` version 9,
//! as Jazzy's `ros2 bag` writes and reads them. Pure file work; the recorder's DDS side is
//! `drill_ros::bag_node`.

pub mod format;
pub mod metadata;
pub mod reader;
pub mod reindex;
pub mod stream;
pub mod writer;

pub use reader::{info, read_mcap, BagInfo, StoredMessage};
pub use reindex::{reindex, Reindexed};
pub use stream::{messages, messages_from, BagMessages};
pub use writer::{BagWriter, TopicInfo};

/// A bag failure; the message names the file (or folder) it concerns.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct BagError(pub String);

impl BagError {
    pub fn at(path: &std::path::Path, e: impl std::fmt::Display) -> Self {
        Self(format!("{}: {e}", path.display()))
    }

    /// Like [`Self::at`], with the error's causes: mcap's "I/O error from writing" says what
    /// failed, its source says why ("No space left on device").
    pub fn chain(path: &std::path::Path, e: &dyn std::error::Error) -> Self {
        let mut msg = e.to_string();
        let mut cause = e.source();
        while let Some(c) = cause {
            msg.push_str(&format!(": {c}"));
            cause = c.source();
        }
        Self::at(path, msg)
    }
}

#[cfg(test)]
mod stream_tests;
#[cfg(test)]
mod tests;
