//! REP-2011 type descriptions and their RIHS01 hashes, computed the way
//! rosidl_generator_type_description does for Jazzy.
//!
//! The hash is sha256 over a JSON text that must match Python's
//! `json.dumps(obj)` byte for byte (separators `", "` and `": "`, keys in
//! insertion order, no default values), so the JSON is written by hand.

use std::collections::BTreeMap;

use sha2::{Digest, Sha256};

use crate::ast::*;
use crate::error::Error;
use crate::Registry;

/// Type ids of type_description_interfaces/msg/FieldType.
pub mod type_id {
    pub const NESTED_TYPE: u8 = 1;
    pub const INT8: u8 = 2;
    pub const UINT8: u8 = 3;
    pub const INT16: u8 = 4;
    pub const UINT16: u8 = 5;
    pub const INT32: u8 = 6;
    pub const UINT32: u8 = 7;
    pub const INT64: u8 = 8;
    pub const UINT64: u8 = 9;
    pub const FLOAT: u8 = 10;
    pub const DOUBLE: u8 = 11;
    pub const BOOLEAN: u8 = 15;
    pub const BYTE: u8 = 16;
    pub const STRING: u8 = 17;
    pub const WSTRING: u8 = 18;
    pub const BOUNDED_STRING: u8 = 21;
    pub const BOUNDED_WSTRING: u8 = 22;
    /// Added to the element's id for `T[N]`.
    pub const ARRAY_OFFSET: u8 = 48;
    /// Added for `T[<=N]`.
    pub const BOUNDED_SEQUENCE_OFFSET: u8 = 96;
    /// Added for `T[]`.
    pub const UNBOUNDED_SEQUENCE_OFFSET: u8 = 144;
}

/// rosidl inserts this member into structures without fields, both on the
/// wire and in the type description.
pub const EMPTY_STRUCT_MEMBER: &str = "structure_needs_at_least_one_member";

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FieldDescription {
    pub name: String,
    pub type_id: u8,
    pub capacity: u64,
    pub string_capacity: u64,
    pub nested_type_name: String,
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct IndividualTypeDescription {
    pub type_name: String,
    pub fields: Vec<FieldDescription>,
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TypeDescription {
    pub type_description: IndividualTypeDescription,
    /// Every type reachable from `type_description`, sorted by name, once each.
    pub referenced_type_descriptions: Vec<IndividualTypeDescription>,
}

fn primitive_type_id(p: Primitive) -> u8 {
    use type_id::*;
    match p {
        Primitive::Bool => BOOLEAN,
        Primitive::Byte => BYTE,
        // rosidl_adapter translates the .msg `char` to IDL `uint8`, so Jazzy
        // hashes it as UINT8, not CHAR. (rosbags 0.11.9 uses CHAR here; see
        // the fixture script for the check that settles it.)
        Primitive::Char => UINT8,
        Primitive::Float32 => FLOAT,
        Primitive::Float64 => DOUBLE,
        Primitive::Int8 => INT8,
        Primitive::Uint8 => UINT8,
        Primitive::Int16 => INT16,
        Primitive::Uint16 => UINT16,
        Primitive::Int32 => INT32,
        Primitive::Uint32 => UINT32,
        Primitive::Int64 => INT64,
        Primitive::Uint64 => UINT64,
        Primitive::String(None) => STRING,
        Primitive::String(Some(_)) => BOUNDED_STRING,
        Primitive::WString(None) => WSTRING,
        Primitive::WString(Some(_)) => BOUNDED_WSTRING,
    }
}

pub fn field_description(field: &Field) -> FieldDescription {
    let (base_id, string_capacity, nested_type_name) = match &field.ty.base {
        BaseType::Primitive(p) => (
            primitive_type_id(*p),
            p.string_bound().unwrap_or(0),
            String::new(),
        ),
        BaseType::Nested(r) => (type_id::NESTED_TYPE, 0, r.full_name()),
    };
    let (offset, capacity) = match field.ty.array {
        ArrayKind::None => (0, 0),
        ArrayKind::Fixed(n) => (type_id::ARRAY_OFFSET, n),
        ArrayKind::Bounded(n) => (type_id::BOUNDED_SEQUENCE_OFFSET, n),
        ArrayKind::Unbounded => (type_id::UNBOUNDED_SEQUENCE_OFFSET, 0),
    };
    FieldDescription {
        name: field.name.clone(),
        type_id: base_id + offset,
        capacity,
        string_capacity,
        nested_type_name,
    }
}

fn nested_field(name: &str, type_name: &str, array: ArrayKind) -> FieldDescription {
    let (offset, capacity) = match array {
        ArrayKind::Bounded(n) => (type_id::BOUNDED_SEQUENCE_OFFSET, n),
        _ => (0, 0),
    };
    FieldDescription {
        name: name.to_string(),
        type_id: type_id::NESTED_TYPE + offset,
        capacity,
        string_capacity: 0,
        nested_type_name: type_name.to_string(),
    }
}

pub fn individual_description(spec: &MessageSpec) -> IndividualTypeDescription {
    let mut fields: Vec<FieldDescription> = spec.fields.iter().map(field_description).collect();
    if fields.is_empty() {
        fields.push(FieldDescription {
            name: EMPTY_STRUCT_MEMBER.to_string(),
            type_id: type_id::UINT8,
            capacity: 0,
            string_capacity: 0,
            nested_type_name: String::new(),
        });
    }
    IndividualTypeDescription {
        type_name: spec.full_name(),
        fields,
    }
}

/// Builds the full description of `top`, resolving nested names first among
/// `local` (for a service's synthetic parts) and then in the registry.
fn full_description(
    top: IndividualTypeDescription,
    local: &[IndividualTypeDescription],
    registry: &Registry,
) -> Result<TypeDescription, Error> {
    let mut referenced: BTreeMap<String, IndividualTypeDescription> = BTreeMap::new();
    let mut pending: Vec<String> = top
        .fields
        .iter()
        .map(|f| f.nested_type_name.clone())
        .collect();
    while let Some(name) = pending.pop() {
        if name.is_empty() || name == top.type_name || referenced.contains_key(&name) {
            continue;
        }
        let desc = match local.iter().find(|d| d.type_name == name) {
            Some(d) => d.clone(),
            None => individual_description(registry.message(&name).ok_or_else(|| {
                Error::new(
                    &top.type_name,
                    0,
                    format!("referenced type '{name}' is not known"),
                )
            })?),
        };
        pending.extend(desc.fields.iter().map(|f| f.nested_type_name.clone()));
        referenced.insert(name, desc);
    }
    Ok(TypeDescription {
        type_description: top,
        referenced_type_descriptions: referenced.into_values().collect(),
    })
}

pub fn message_description(
    registry: &Registry,
    spec: &MessageSpec,
) -> Result<TypeDescription, Error> {
    full_description(individual_description(spec), &[], registry)
}

/// The four descriptions rosidl derives from one `.srv`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ServiceDescriptions {
    pub service: TypeDescription,
    pub request: TypeDescription,
    pub response: TypeDescription,
    pub event: TypeDescription,
}

pub const SERVICE_EVENT_INFO: &str = "service_msgs/msg/ServiceEventInfo";

pub fn service_descriptions(
    registry: &Registry,
    srv: &ServiceSpec,
) -> Result<ServiceDescriptions, Error> {
    let base = srv.full_name();
    let request = individual_description(&srv.request);
    let response = individual_description(&srv.response);
    let event = IndividualTypeDescription {
        type_name: format!("{base}_Event"),
        fields: vec![
            nested_field("info", SERVICE_EVENT_INFO, ArrayKind::None),
            nested_field("request", &request.type_name, ArrayKind::Bounded(1)),
            nested_field("response", &response.type_name, ArrayKind::Bounded(1)),
        ],
    };
    let service = IndividualTypeDescription {
        type_name: base.clone(),
        fields: vec![
            nested_field("request_message", &request.type_name, ArrayKind::None),
            nested_field("response_message", &response.type_name, ArrayKind::None),
            nested_field("event_message", &event.type_name, ArrayKind::None),
        ],
    };
    let local = [request.clone(), response.clone(), event.clone()];
    let with_file = |e: Error| Error::new(&srv.file, 0, e.message);
    Ok(ServiceDescriptions {
        service: full_description(service, &local, registry).map_err(with_file)?,
        request: full_description(request, &local, registry).map_err(with_file)?,
        response: full_description(response, &local, registry).map_err(with_file)?,
        event: full_description(event, &local, registry).map_err(with_file)?,
    })
}

fn json_string(out: &mut String, s: &str) {
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            c if (c as u32) < 0x20 || !c.is_ascii() => {
                // Python's ensure_ascii: UTF-16 escapes.
                let mut buf = [0u16; 2];
                for unit in c.encode_utf16(&mut buf) {
                    out.push_str(&format!("\\u{unit:04x}"));
                }
            }
            c => out.push(c),
        }
    }
    out.push('"');
}

fn json_individual(out: &mut String, d: &IndividualTypeDescription) {
    out.push_str("{\"type_name\": ");
    json_string(out, &d.type_name);
    out.push_str(", \"fields\": [");
    for (i, f) in d.fields.iter().enumerate() {
        if i > 0 {
            out.push_str(", ");
        }
        out.push_str("{\"name\": ");
        json_string(out, &f.name);
        out.push_str(&format!(
            ", \"type\": {{\"type_id\": {}, \"capacity\": {}, \"string_capacity\": {}, \"nested_type_name\": ",
            f.type_id, f.capacity, f.string_capacity
        ));
        json_string(out, &f.nested_type_name);
        out.push_str("}}");
    }
    out.push_str("]}");
}

impl TypeDescription {
    /// The exact text that is hashed.
    pub fn to_hash_json(&self) -> String {
        let mut out = String::from("{\"type_description\": ");
        json_individual(&mut out, &self.type_description);
        out.push_str(", \"referenced_type_descriptions\": [");
        for (i, d) in self.referenced_type_descriptions.iter().enumerate() {
            if i > 0 {
                out.push_str(", ");
            }
            json_individual(&mut out, d);
        }
        out.push_str("]}");
        out
    }

    /// `RIHS01_` followed by the lower-case hex sha256 of [`Self::to_hash_json`].
    pub fn rihs01(&self) -> String {
        let digest = Sha256::digest(self.to_hash_json().as_bytes());
        let hex: String = digest.iter().map(|b| format!("{b:02x}")).collect();
        format!("RIHS01_{hex}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Field-only definitions of the standard types the tests below hash.
    fn std_registry() -> Registry {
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
            "builtin_interfaces/Time stamp\nstring frame_id\n",
        )
        .unwrap();
        r.add_message_text("std_msgs", "String", "String.msg", "string data\n")
            .unwrap();
        r.add_message_text("std_msgs", "Empty", "Empty.msg", "")
            .unwrap();
        r.add_message_text(
            "service_msgs",
            "ServiceEventInfo",
            "ServiceEventInfo.msg",
            "uint8 REQUEST_SENT=0\nuint8 event_type\nbuiltin_interfaces/Time stamp\nchar[16] client_gid\nint64 sequence_number\n",
        )
        .unwrap();
        r
    }

    fn msg_hash(r: &Registry, name: &str) -> String {
        message_description(r, r.message(name).unwrap())
            .unwrap()
            .rihs01()
    }

    // Expected values are the type_hashes of a Jazzy installation's
    // share/<pkg>/msg/<Name>.json, as also reproduced by rosbags.
    #[test]
    fn jazzy_std_hashes() {
        let r = std_registry();
        assert_eq!(
            msg_hash(&r, "std_msgs/msg/String"),
            "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18"
        );
        assert_eq!(
            msg_hash(&r, "builtin_interfaces/msg/Time"),
            "RIHS01_b106235e25a4c5ed35098aa0a61a3ee9c9b18d197f398b0e4206cea9acf9c197"
        );
        assert_eq!(
            msg_hash(&r, "std_msgs/msg/Header"),
            "RIHS01_f49fb3ae2cf070f793645ff749683ac6b06203e41c891e17701b1cb597ce6a01"
        );
        assert_eq!(
            msg_hash(&r, "std_msgs/msg/Empty"),
            "RIHS01_20b625256f32d5dbc0d04fee44f43c41e51c70d3502f84b4a08e7a9c26a96312"
        );
        assert_eq!(
            msg_hash(&r, "service_msgs/msg/ServiceEventInfo"),
            "RIHS01_41bcbbe07a75c9b52bc96bfd5c24d7f0fc0a08c0cb7921b3373c5732345a6f45"
        );
    }

    // example_interfaces/srv/AddTwoInts is the service whose Jazzy hash is
    // published most widely (it appears in rmw_zenoh key expressions), so it
    // pins the service layout, the Event type and ServiceEventInfo at once.
    #[test]
    fn jazzy_add_two_ints_service_hash() {
        let mut r = std_registry();
        r.add_service_text(
            "example_interfaces",
            "AddTwoInts",
            "AddTwoInts.srv",
            "int64 a\nint64 b\n---\nint64 sum\n",
        )
        .unwrap();
        let srv = r.service("example_interfaces/srv/AddTwoInts").unwrap();
        let d = service_descriptions(&r, srv).unwrap();
        assert_eq!(
            d.service.rihs01(),
            "RIHS01_e118de6bf5eeb66a2491b5bda11202e7b68f198d6f67922cf30364858239c81a"
        );
        let names: Vec<&str> = d
            .service
            .referenced_type_descriptions
            .iter()
            .map(|t| t.type_name.as_str())
            .collect();
        assert_eq!(
            names,
            [
                "builtin_interfaces/msg/Time",
                "example_interfaces/srv/AddTwoInts_Event",
                "example_interfaces/srv/AddTwoInts_Request",
                "example_interfaces/srv/AddTwoInts_Response",
                "service_msgs/msg/ServiceEventInfo",
            ]
        );
        assert_eq!(d.request.referenced_type_descriptions, []);
    }

    #[test]
    fn json_matches_python_json_dumps() {
        let r = std_registry();
        let json = message_description(&r, r.message("std_msgs/msg/Header").unwrap())
            .unwrap()
            .to_hash_json();
        assert_eq!(
            json,
            "{\"type_description\": {\"type_name\": \"std_msgs/msg/Header\", \"fields\": [\
             {\"name\": \"stamp\", \"type\": {\"type_id\": 1, \"capacity\": 0, \"string_capacity\": 0, \"nested_type_name\": \"builtin_interfaces/msg/Time\"}}, \
             {\"name\": \"frame_id\", \"type\": {\"type_id\": 17, \"capacity\": 0, \"string_capacity\": 0, \"nested_type_name\": \"\"}}]}, \
             \"referenced_type_descriptions\": [{\"type_name\": \"builtin_interfaces/msg/Time\", \"fields\": [\
             {\"name\": \"sec\", \"type\": {\"type_id\": 6, \"capacity\": 0, \"string_capacity\": 0, \"nested_type_name\": \"\"}}, \
             {\"name\": \"nanosec\", \"type\": {\"type_id\": 7, \"capacity\": 0, \"string_capacity\": 0, \"nested_type_name\": \"\"}}]}]}"
        );
    }

    #[test]
    fn field_type_ids() {
        let m = crate::parse::parse_message(
            "p",
            "T",
            "T.msg",
            "string<=5 a\nstring<=5[3] b\nint8[<=4] c\nbyte[] d\nbool e\nfloat32[2] f\nwstring g\nwstring<=2 h\nstd_msgs/Header[] i\n",
        )
        .unwrap();
        let ids: Vec<(u8, u64, u64)> = individual_description(&m)
            .fields
            .iter()
            .map(|f| (f.type_id, f.capacity, f.string_capacity))
            .collect();
        assert_eq!(
            ids,
            [
                (21, 0, 5),
                (69, 3, 5),
                (98, 4, 0),
                (160, 0, 0),
                (15, 0, 0),
                (58, 2, 0),
                (18, 0, 0),
                (22, 0, 2),
                (145, 0, 0)
            ]
        );
    }

    #[test]
    fn references_are_transitive_sorted_and_unique() {
        let mut r = std_registry();
        r.add_message_text(
            "p",
            "B",
            "B.msg",
            "std_msgs/Header h\nbuiltin_interfaces/Time t\n",
        )
        .unwrap();
        r.add_message_text("p", "A", "A.msg", "B[] bs\nB one\nstd_msgs/Empty e\n")
            .unwrap();
        let d = message_description(&r, r.message("p/msg/A").unwrap()).unwrap();
        let names: Vec<&str> = d
            .referenced_type_descriptions
            .iter()
            .map(|t| t.type_name.as_str())
            .collect();
        assert_eq!(
            names,
            [
                "builtin_interfaces/msg/Time",
                "p/msg/B",
                "std_msgs/msg/Empty",
                "std_msgs/msg/Header"
            ]
        );
    }

    #[test]
    fn any_change_changes_the_hash() {
        let base = "int32 a\nfloat64 b\n";
        let hash = |text: &str| {
            let mut r = Registry::new();
            r.add_message_text("p", "T", "T.msg", text).unwrap();
            msg_hash(&r, "p/msg/T")
        };
        let h = hash(base);
        assert_eq!(
            h,
            hash("# comments and constants do not count\nint32 X=3\nint32 a 7\nfloat64 b\n")
        );
        for changed in [
            "int32 a\nfloat32 b\n",
            "int32 a\nfloat64 c\n",
            "float64 b\nint32 a\n",
            "int32[2] a\nfloat64 b\n",
        ] {
            assert_ne!(h, hash(changed), "{changed}");
        }
    }
}
