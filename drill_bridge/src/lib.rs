//! `drill_bridge`, the operator station: one node whose DDS participant taps every topic of the
//! graph's table and holds the operator's publishers and service and parameter clients
//! ([`graph`]), and two servers that only wire that up: the Foxglove WebSocket bridge
//! ([`foxglove_bridge`]) and the web operator panel ([`panel_server`]). What a command may do
//! is decided once ([`command`], [`access`]), whichever server it came through.

pub mod access;
pub mod command;
pub mod foxglove_bridge;
pub mod graph;
pub mod live;
pub mod panel_server;

use access::Access;
use drill_core::nodes::bridge::{param_set, BridgeParams, NODE_NAME, READ_ONLY};
use drill_core::params::{apply_file, Value};
use drill_core::safety::Limits;
use drill_ros::node::{RosNode, StartError};
use ros2_client::log::LogLevel;
use std::path::PathBuf;
use std::sync::{mpsc, Arc, Mutex};
use std::time::Duration;

/// The panel's plots keep this much history [s].
const HISTORY: f64 = 60.0;

/// The page `make setup` builds, in this checkout.
fn default_web_root() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../drill_panel/dist"))
}

fn port(p: i64) -> Option<u16> {
    u16::try_from(p).ok().filter(|&p| p != 0)
}

pub fn run(argv: impl IntoIterator<Item = String>) -> Result<(), StartError> {
    let node = RosNode::start(NODE_NAME, argv, param_set(), READ_ONLY)?;
    let bp = BridgeParams::from_set(&node.params);
    let token = std::env::var("DRILL_BRIDGE_TOKEN").unwrap_or(bp.token.clone());
    let (fox_port, panel_port) = (port(bp.foxglove_port), port(bp.panel_port));
    let mut addresses = Vec::new();
    if fox_port.is_some() {
        addresses.push(bp.foxglove_address.as_str());
    }
    if panel_port.is_some() {
        addresses.push(bp.panel_address.as_str());
    }
    let access = Access::new(&token, &addresses).map_err(StartError)?;

    // The plant's section of the params files: the limits a command is checked against before
    // it is sent, as the controller checks it when it arrives.
    let mut plant_set = drill_core::nodes::plant::param_set();
    let ns = node.args.namespace.clone().unwrap_or_else(|| "/".into());
    for f in node.args.params_files.clone() {
        apply_file(&mut plant_set, &f, &bp.plant_node, &ns)
            .map_err(|e| StartError(e.to_string()))?;
    }
    let limits = Limits::from_set(&plant_set);
    let brake_max_force = match plant_set.get("brake.max_force") {
        Some(Value::Double(f)) => *f,
        _ => 0.0,
    };

    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .thread_name("drill-bridge-io")
        .enable_all()
        .build()
        .map_err(|e| StartError(format!("tokio runtime: {e}")))?;
    let (jobs_tx, jobs) = mpsc::channel();
    let live = Arc::new(Mutex::new(live::Live::new(HISTORY)));

    let ctx = foxglove::Context::new();
    let channels = foxglove_bridge::channels(&ctx).map_err(StartError)?;
    let fox = match fox_port {
        Some(p) => Some(
            foxglove_bridge::start(
                &bp.foxglove_address,
                p,
                runtime.handle(),
                &ctx,
                jobs_tx.clone(),
                !access.token_required(),
            )
            .map_err(StartError)?,
        ),
        None => None,
    };

    if let Some(p) = panel_port {
        let web_root = if bp.web_root.is_empty() {
            default_web_root()
        } else {
            PathBuf::from(&bp.web_root)
        };
        if !web_root.join("index.html").is_file() {
            node.log(
                LogLevel::Warn,
                &format!(
                    "no panel page in {} (make setup builds it); the API is served without it",
                    web_root.display()
                ),
            );
        }
        let addr = format!("{}:{p}", bp.panel_address);
        let listener = runtime
            .block_on(tokio::net::TcpListener::bind(&addr))
            .map_err(|e| StartError(format!("operator panel on {addr}: {e}")))?;
        let panel = panel_server::Panel {
            access: access.clone(),
            limits: limits.clone(),
            brake_max_force,
            controller: bp.controller_node.clone(),
            plant: bp.plant_node.clone(),
            live: Arc::clone(&live),
            jobs: Arc::new(Mutex::new(jobs_tx.clone())),
            period: Duration::from_secs_f64(1.0 / bp.panel_rate),
            history: HISTORY,
        };
        runtime.spawn(panel_server::serve(listener, panel, web_root));
    }
    drop(jobs_tx);

    let mut graph = graph::Graph::new(
        node,
        limits,
        &bp.controller_node,
        &bp.plant_node,
        PathBuf::from(&bp.record_directory),
    )?;
    // The launcher waits for this line: every endpoint exists and both servers listen.
    let mut ready = vec!["station ready:".to_string()];
    if let Some(p) = panel_port {
        ready.push(format!("operator panel http://{}:{p}/", bp.panel_address));
    }
    if let Some(p) = fox_port {
        ready.push(format!("Foxglove ws://{}:{p}", bp.foxglove_address));
    }
    if access.token_required() {
        ready.push("(commands need the token)".into());
    }
    graph.node.log(LogLevel::Info, &ready.join(" "));
    let mut forward: graph::Forward =
        Box::new(move |i, cdr, t| foxglove_bridge::forward(&channels, i, cdr, t));
    let mut clock = |ns: u64| {
        if let Some(h) = fox.as_ref().and_then(|f| f.get()) {
            h.broadcast_time(ns);
        }
    };
    graph::serve(&mut graph, &jobs, &live, &mut forward, &mut clock);
    runtime.shutdown_timeout(Duration::from_secs(1));
    Ok(())
}
