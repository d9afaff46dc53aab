//! The `ros2msg` "complete message definition": what rosbag2 stores per topic
//! and what MCAP's `ros2msg` schema encoding carries.
//!
//! Layout (rosbag2 docs/message_definition_encoding.md): the type's own .msg
//! text first, without a delimiter; then, for every type it depends on
//! (transitively, each once), a line of 80 `=`, a line `MSG: pkg/Name`, and
//! that type's .msg text. Readers (mcap_ros2, rosbags) split on the `=` line
//! and resolve unqualified names against the package in the `MSG:` line,
//! which is why each text is kept verbatim.

use crate::ast::{BaseType, MessageSpec};
use crate::error::Error;
use crate::Registry;

pub const SEPARATOR: &str =
    "================================================================================";

/// The complete definition of `spec`. Dependencies appear in depth-first
/// order of first use, which is the order rosbags writes them in.
pub fn ros2msg_definition(registry: &Registry, spec: &MessageSpec) -> Result<String, Error> {
    let mut order: Vec<&MessageSpec> = Vec::new();
    collect(registry, spec, &mut order)?;
    let mut out = spec.text.clone();
    for dep in order {
        out.push_str(SEPARATOR);
        out.push_str(&format!("\nMSG: {}/{}\n", dep.package, dep.name));
        out.push_str(&dep.text);
    }
    Ok(out)
}

fn collect<'a>(
    registry: &'a Registry,
    spec: &MessageSpec,
    order: &mut Vec<&'a MessageSpec>,
) -> Result<(), Error> {
    for field in &spec.fields {
        if let BaseType::Nested(r) = &field.ty.base {
            let dep = registry
                .message(&r.full_name())
                .ok_or_else(|| Error::new(&spec.file, field.line, format!("unknown type '{r}'")))?;
            if order.iter().any(|m| m.full_name() == dep.full_name()) {
                continue;
            }
            order.push(dep);
            collect(registry, dep, order)?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn own_text_then_each_dependency_once() {
        let mut r = Registry::new();
        r.add_message_text(
            "builtin_interfaces",
            "Time",
            "Time.msg",
            "int32 sec\nuint32 nanosec\n",
        )
        .unwrap();
        r.add_message_text(
            "std_msgs",
            "Header",
            "Header.msg",
            "builtin_interfaces/Time stamp\nstring frame_id",
        )
        .unwrap();
        r.add_message_text(
            "p",
            "A",
            "A.msg",
            "# doc\nHeader header\n\nbuiltin_interfaces/Time t  # again\n\n\n",
        )
        .unwrap();
        let def = ros2msg_definition(&r, r.message("p/msg/A").unwrap()).unwrap();
        let sep = "=".repeat(80);
        assert_eq!(
            def,
            format!(
                "# doc\nHeader header\n\nbuiltin_interfaces/Time t  # again\n\
                 {sep}\nMSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n\
                 {sep}\nMSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n"
            )
        );
    }
}
