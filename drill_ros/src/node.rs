//! What every drill node does at start: read the ROS environment and `--ros-args`, load the
//! params files into the node's declared [`ParamSet`], open a DDS participant on the networks the
//! environment allows, create the node with rosout, serve its parameters, and stop cleanly on
//! SIGINT/SIGTERM.

use super::args::RosArgs;
use super::env::{DiscoveryRange, RosEnv};
use super::param_server::ParamServer;
use super::security::{participant, SecurityEnv};
use drill_core::params::{apply_file, parse_value, ParamSet};
use ros2_client::builtin_interfaces::Time;
use ros2_client::dds::rustdds::Topic;
use ros2_client::log::LogLevel;
use ros2_client::rosout::RosoutRaw;
use ros2_client::{Context, MessageTypeName, Name, Node, NodeName, NodeOptions, QosProfile};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use crate::wake::Wake;
use mio::event::Source;

pub struct RosNode {
    pub node: Node,
    pub args: RosArgs,
    pub env: RosEnv,
    pub params: ParamSet,
    param_server: ParamServer,
    shutdown: Arc<AtomicBool>,
    namespace: String,
    spinner: Option<std::thread::JoinHandle<()>>,
}

/// A start-up failure: the message says what and where; the binary exits with status 2.
#[derive(Debug)]
pub struct StartError(pub String);

impl std::fmt::Display for StartError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl RosNode {
    /// Everything up to a running node. `params` holds the node's declarations with their
    /// defaults; files and `-p` apply in the order rcl applies them (files, then `-p`).
    pub fn start(
        default_name: &str,
        argv: impl IntoIterator<Item = String>,
        mut params: ParamSet,
        read_only: &[&'static str],
    ) -> Result<Self, StartError> {
        let args = RosArgs::parse(argv).map_err(StartError)?;
        let env = RosEnv::from_env().map_err(StartError)?;
        let name = args
            .node_name
            .clone()
            .unwrap_or_else(|| default_name.to_string());
        let namespace = args.namespace.clone().unwrap_or_else(|| "/".to_string());
        for f in &args.params_files {
            apply_file(&mut params, f, &name, &namespace).map_err(|e| StartError(e.to_string()))?;
        }
        let mut changes = Vec::new();
        for (n, v) in &args.params {
            let value = parse_value(v).map_err(|e| StartError(format!("-p {n}:={v}: {e}")))?;
            changes.push((n.clone(), value));
        }
        params
            .set_many(&changes)
            .map_err(|e| StartError(format!("--ros-args -p: {e}")))?;

        let sec = SecurityEnv::from_env(args.enclave.as_deref()).map_err(StartError)?;
        let (participant, security_note) = participant(&env, &sec).map_err(StartError)?;
        let context = Context::from_domain_participant(participant)
            .map_err(|e| StartError(format!("ROS context: {e:?}")))?;
        let node_name = NodeName::new(&namespace, &name)
            .map_err(|e| StartError(format!("node name {namespace}/{name}: {e:?}")))?;
        let mut node = context
            .new_node(
                node_name,
                NodeOptions::new()
                    .enable_rosout(true)
                    .start_parameter_services(false),
            )
            .map_err(|e| StartError(format!("creating node {name}: {e:?}")))?;
        // The spinner keeps graph discovery and rosout going; our own loop does the rest.
        let spinner = node
            .spinner()
            .map_err(|e| StartError(format!("spinner: {e:?}")))?;
        let spinner = std::thread::Builder::new()
            .name("ros-spinner".into())
            .spawn(move || {
                let _ = futures::executor::block_on(spinner.spin());
            })
            .map_err(|e| StartError(format!("spinner thread: {e}")))?;
        let param_server = ParamServer::new(&mut node, read_only).map_err(StartError)?;
        param_server.announce(&params, Time::now());

        let shutdown = Arc::new(AtomicBool::new(false));
        for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
            signal_hook::flag::register(sig, Arc::clone(&shutdown))
                .map_err(|e| StartError(format!("signal handler: {e}")))?;
        }
        let me = Self {
            node,
            args,
            env,
            params,
            param_server,
            shutdown,
            namespace,
            spinner: Some(spinner),
        };
        if me.env.range == DiscoveryRange::Off {
            me.log(
                LogLevel::Warn,
                "ROS_AUTOMATIC_DISCOVERY_RANGE=OFF: RustDDS cannot disable discovery; keeping it on loopback",
            );
        }
        if let Some(note) = security_note {
            let level = if note.warn {
                LogLevel::Warn
            } else {
                LogLevel::Info
            };
            me.log(level, &note.text);
        }
        me.log(
            LogLevel::Info,
            &format!(
                "{} started: domain {}, discovery {:?}",
                me.node.fully_qualified_name(),
                me.env.domain_id,
                me.env.range
            ),
        );
        Ok(me)
    }

    /// Whether SIGINT/SIGTERM has not arrived yet.
    pub fn running(&self) -> bool {
        !self.shutdown.load(Ordering::Relaxed)
    }

    /// Logs to rosout and to standard error (where a user running the node looks first).
    pub fn log(&self, level: LogLevel, msg: &str) {
        eprintln!("[{level:?}] [{}]: {msg}", self.node.fully_qualified_name());
        self.node.rosout_raw(
            Time::now(),
            level,
            self.node.base_name(),
            msg,
            file!(),
            "",
            line!(),
        );
    }

    /// A [`Wake`] that the node's parameter services and `readers` wake.
    pub fn wake_on(&mut self, readers: &mut [&mut dyn Source]) -> Result<Wake, StartError> {
        let failed = |e: std::io::Error| StartError(format!("waiting on the DDS readers: {e}"));
        let mut w = Wake::new().map_err(failed)?;
        self.param_server.register(&mut w).map_err(failed)?;
        for r in readers.iter_mut() {
            w.register(&mut **r).map_err(failed)?;
        }
        Ok(w)
    }

    /// Answers pending parameter requests; returns the names that changed.
    pub fn poll_params(&mut self) -> Vec<String> {
        self.param_server.poll(&mut self.params, Time::now())
    }

    /// The absolute name of a topic or service after remapping, relative names resolved in the
    /// node's namespace.
    pub fn resolve(&self, name: &str) -> String {
        let name = self.args.remap(name).to_string();
        if name.starts_with('/') {
            name
        } else if self.namespace == "/" {
            format!("/{name}")
        } else {
            format!("{}/{name}", self.namespace)
        }
    }

    pub fn topic(
        &mut self,
        name: &str,
        type_name: MessageTypeName,
        qos: &QosProfile,
    ) -> Result<Topic, StartError> {
        let full = self.resolve(name);
        let n = Name::parse(&full).map_err(|e| StartError(format!("topic {full}: {e:?}")))?;
        self.node
            .create_topic(&n, type_name, qos)
            .map_err(|e| StartError(format!("topic {full}: {e:?}")))
    }
}

impl RosNode {
    /// A publisher of `T` on `name` (remapped, resolved in the namespace).
    pub fn publisher<T>(
        &mut self,
        name: &str,
        qos: &QosProfile,
    ) -> Result<ros2_client::Publisher<T>, StartError>
    where
        T: drill_msgs::RosMessage + serde::Serialize,
    {
        let t = self.topic(name, type_name::<T>(), qos)?;
        self.node
            .create_publisher(&t, None)
            .map_err(|e| StartError(format!("publishing {name}: {e:?}")))
    }

    /// A subscription to `T` on `name` (remapped, resolved in the namespace).
    pub fn subscription<T>(
        &mut self,
        name: &str,
        qos: &QosProfile,
    ) -> Result<ros2_client::Subscription<T>, StartError>
    where
        T: drill_msgs::RosMessage + serde::de::DeserializeOwned + 'static,
    {
        let t = self.topic(name, type_name::<T>(), qos)?;
        self.node
            .create_subscription(&t, None)
            .map_err(|e| StartError(format!("subscribing to {name}: {e:?}")))
    }
}

/// Our message types' ROS names, from the generated `TYPE_NAME` ("pkg/msg/Type").
pub fn type_name<T: drill_msgs::RosMessage>() -> MessageTypeName {
    let mut parts = T::TYPE_NAME.split('/');
    let pkg = parts.next().unwrap_or_default();
    let ty = parts.last().unwrap_or_default();
    MessageTypeName::new(pkg, ty)
}

/// A clean exit tells the graph: the spinner stops and is joined here, on the main thread, so
/// that the DDS participant is dropped before the process exits and announces that its readers
/// and writers are gone. Otherwise the process ends while the spinner still holds the
/// participant, nothing is announced, and every RustDDS reliable writer that matched one of
/// our readers waits for its acknowledgements (blocking its publisher) until the participant's
/// 50 s lease runs out.
impl Drop for RosNode {
    fn drop(&mut self) {
        self.node.stop_spinner();
        if let Some(h) = self.spinner.take() {
            let _ = h.join();
        }
    }
}
