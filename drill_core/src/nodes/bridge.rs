//! The `drill_bridge` node's parameters: the operator station's two servers (the Foxglove
//! WebSocket bridge and the web operator panel), who may command through them, and the nodes
//! they command.

use crate::declare_params;
use crate::params::{ParamSet, Range};

pub const NODE_NAME: &str = "drill_bridge";

const PORT: Range = Range::Integer { min: 0, max: 65535 };

declare_params! {
    /// Where the station listens and who may command through it.
    pub struct BridgeParams {
        /// Address of the Foxglove WebSocket server; any address but 127.0.0.1 needs access.token.
        foxglove_address: String = "foxglove.address", default "127.0.0.1", unit "-", range Range::Any;
        /// Port of the Foxglove WebSocket server (0 = no Foxglove server).
        foxglove_port: i64 = "foxglove.port", default 8765, unit "-", range PORT;
        /// Address of the web operator panel; any address but 127.0.0.1 needs access.token.
        panel_address: String = "panel.address", default "127.0.0.1", unit "-", range Range::Any;
        /// Port of the web operator panel (0 = no panel).
        panel_port: i64 = "panel.port", default 8080, unit "-", range PORT;
        /// Directory of the built panel page (empty = drill_panel/dist of this checkout).
        web_root: String = "panel.web_root", default "", unit "-", range Range::Any;
        /// Rate at which the panel's live plots get new samples.
        panel_rate: f64 = "panel.rate", default 25.0, unit "Hz", range Range::Float { min: 1.0, max: 100.0 };
        /// Token every command must carry (and the panel asks for); empty = none, allowed on 127.0.0.1 only. The environment variable DRILL_BRIDGE_TOKEN, when set, takes its place.
        token: String = "access.token", default "", unit "-", range Range::Any;
        /// Node whose parameters the station's mode and gain-schedule commands set.
        controller_node: String = "graph.controller_node", default "drill_controller", unit "-", range Range::Any;
        /// Node that serves the brake and trip services; its params-file section gives the limits the station checks commands against.
        plant_node: String = "graph.plant_node", default "drill_plant", unit "-", range Range::Any;
        /// Directory under which the station's recordings are written, one bag per recording.
        record_directory: String = "record.directory", default "bags/station", unit "-", range Range::Any;
    }
}

pub fn param_set() -> ParamSet {
    ParamSet::new(BridgeParams::SPECS)
}

/// The servers are bound once, at start.
pub const READ_ONLY: &[&str] = &[
    "foxglove.address",
    "foxglove.port",
    "panel.address",
    "panel.port",
    "panel.web_root",
    "access.token",
    "graph.controller_node",
    "graph.plant_node",
];
