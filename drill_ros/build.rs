//! Generates `topics::*` from `topics.yaml`, the graph's one table of topics and services, so
//! that every name, type and QoS the nodes use is that table's and a topic that leaves the table
//! is a compile error. A malformed table fails the build naming the entry.

use serde::Deserialize;
use std::fmt::Write;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Table {
    topics: Vec<Topic>,
    services: Vec<Service>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Topic {
    name: String,
    #[serde(rename = "type")]
    type_name: String,
    qos: String,
    publishers: Vec<String>,
    subscribers: Vec<String>,
    record: bool,
    description: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Service {
    name: String,
    #[serde(rename = "type")]
    type_name: String,
    server: String,
    clients: Vec<String>,
    description: String,
}

fn ident(name: &str) -> String {
    name.trim_start_matches('/')
        .replace('/', "_")
        .to_ascii_uppercase()
}

fn qos(kind: &str, name: &str) -> &'static str {
    match kind {
        "stream" => "QosKind::Stream",
        "spectra" => "QosKind::Spectra",
        "latched" => "QosKind::Latched",
        "clock" => "QosKind::Clock",
        other => panic!(
            "topics.yaml: {name}: qos '{other}' is not one of stream, spectra, latched, clock"
        ),
    }
}

fn list(v: &[String]) -> String {
    format!(
        "&[{}]",
        v.iter()
            .map(|s| format!("{s:?}"))
            .collect::<Vec<_>>()
            .join(", ")
    )
}

fn main() {
    println!("cargo:rerun-if-changed=topics.yaml");
    let text = std::fs::read_to_string("topics.yaml").expect("drill_ros/topics.yaml");
    let table: Table =
        serde_norway::from_str(&text).unwrap_or_else(|e| panic!("drill_ros/topics.yaml: {e}"));
    let mut out = String::new();
    let mut names = Vec::new();
    for t in &table.topics {
        assert!(
            t.name.starts_with('/'),
            "topics.yaml: {}: names are absolute",
            t.name
        );
        assert!(
            t.type_name.split('/').count() == 3,
            "topics.yaml: {}: type '{}' is not pkg/msg/Type",
            t.name,
            t.type_name
        );
        let id = ident(&t.name);
        writeln!(
            out,
            "/// `{}` ({}): {}.",
            t.name, t.type_name, t.description
        )
        .unwrap();
        writeln!(
            out,
            "pub const {id}: Topic = Topic {{ name: {:?}, type_name: {:?}, qos: {}, publishers: {}, subscribers: {}, record: {} }};",
            t.name, t.type_name, qos(&t.qos, &t.name), list(&t.publishers), list(&t.subscribers), t.record
        )
        .unwrap();
        names.push(id);
    }
    writeln!(
        out,
        "/// Every topic of the table, in its order.\npub const TOPICS: &[Topic] = &[{}];",
        names.join(", ")
    )
    .unwrap();
    let mut names = Vec::new();
    for s in &table.services {
        assert!(
            s.name.starts_with('/'),
            "topics.yaml: {}: names are absolute",
            s.name
        );
        let id = ident(&s.name);
        writeln!(
            out,
            "/// `{}` ({}): {}.",
            s.name, s.type_name, s.description
        )
        .unwrap();
        writeln!(
            out,
            "pub const {id}: Service = Service {{ name: {:?}, type_name: {:?}, server: {:?}, clients: {} }};",
            s.name, s.type_name, s.server, list(&s.clients)
        )
        .unwrap();
        names.push(id);
    }
    writeln!(
        out,
        "/// Every service of the table, in its order.\npub const SERVICES: &[Service] = &[{}];",
        names.join(", ")
    )
    .unwrap();
    let dest = std::path::Path::new(&std::env::var("OUT_DIR").unwrap()).join("topics.rs");
    std::fs::write(dest, out).unwrap();
}
