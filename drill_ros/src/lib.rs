//! The ROS 2 shell around the core: environment, `--ros-args`, parameter services, QoS and node
//! start-up, the graph's topic table, and the node mains, shared by the node binaries. The only
//! crate of the suite that speaks DDS.

pub mod args;
pub mod bag_node;
pub mod controller_node;
pub mod env;
pub mod node;
pub mod param_server;
pub mod plant_node;
pub mod qos;
pub mod security;
pub mod spectrum_node;
pub mod topics;
pub mod wake;

pub use args::RosArgs;
pub use env::{DiscoveryRange, RosEnv};
pub use node::{type_name, RosNode, StartError};
