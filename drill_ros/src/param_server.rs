//! The six `rcl_interfaces` parameter services and `/parameter_events`, served from a
//! [`ParamSet`] so that every declared parameter has its descriptor (type, range, unit and
//! description), every set is validated by the one declaration, and a refused set keeps the old
//! value and says why.
//!
//! Hand-rolled on purpose: ros2-client's built-in parameter services describe a parameter by its
//! value only (no description, no range) and validate through one untyped callback, so clients
//! could not discover ranges and cross-checks (e.g. schedule array lengths) would be ours anyway.

use drill_core::params::{Kind, ParamError, ParamSet, ParamSpec, Range, Value};
use ros2_client::parameters::raw;
use ros2_client::rcl_interfaces::*;
use ros2_client::{
    MessageTypeName, Name, Node, Publisher, Server, ServiceMapping, ServiceTypeName,
};
use std::borrow::Cow;

type Srv<Req, Resp> = Server<Req, Resp>;

/// What changed in one poll: the names whose values were set.
pub type Changed = Vec<String>;

pub struct ParamServer {
    node_fqn: String,
    list: Srv<ListParametersRequest, ListParametersResponse>,
    get: Srv<GetParametersRequest, GetParametersResponse>,
    types: Srv<GetParameterTypesRequest, GetParameterTypesResponse>,
    set: Srv<SetParametersRequest, SetParametersResponse>,
    set_atomically: Srv<SetParametersRequest, SetParametersAtomicallyResponse>,
    describe: Srv<DescribeParametersRequest, DescribeParametersResponse>,
    events: Publisher<raw::ParameterEvent>,
    /// Names that may not change while the node runs (e.g. the physics step).
    read_only: Vec<&'static str>,
}

fn server<Req, Resp>(
    node: &mut Node,
    fqn: &str,
    srv: &str,
    ty: &str,
) -> Result<Server<Req, Resp>, String>
where
    Req: ros2_client::Message + Clone + 'static,
    Resp: ros2_client::Message + 'static,
{
    let qos = super::qos::services();
    let name = Name::parse(&format!("{fqn}/{srv}")).map_err(|e| format!("{fqn}/{srv}: {e:?}"))?;
    node.create_server(
        ServiceMapping::Enhanced,
        &name,
        &ServiceTypeName::new("rcl_interfaces", ty),
        qos.clone(),
        qos,
    )
    .map_err(|e| format!("creating {fqn}/{srv}: {e:?}"))
}

impl ParamServer {
    /// Wakes `wake` when any of the six parameter services has a request.
    pub fn register(&mut self, wake: &mut crate::wake::Wake) -> std::io::Result<()> {
        wake.register(&mut self.list)?;
        wake.register(&mut self.get)?;
        wake.register(&mut self.types)?;
        wake.register(&mut self.set)?;
        wake.register(&mut self.set_atomically)?;
        wake.register(&mut self.describe)
    }

    pub fn new(node: &mut Node, read_only: &[&'static str]) -> Result<Self, String> {
        let fqn = node.fully_qualified_name();
        let events_topic = node
            .create_topic(
                &Name::new("/", "parameter_events").expect("a valid name"),
                MessageTypeName::new("rcl_interfaces", "ParameterEvent"),
                &super::qos::parameter_events(),
            )
            .map_err(|e| format!("creating /parameter_events: {e:?}"))?;
        let events = node
            .create_publisher(&events_topic, None)
            .map_err(|e| format!("creating /parameter_events publisher: {e:?}"))?;
        Ok(Self {
            list: server(node, &fqn, "list_parameters", "ListParameters")?,
            get: server(node, &fqn, "get_parameters", "GetParameters")?,
            types: server(node, &fqn, "get_parameter_types", "GetParameterTypes")?,
            set: server(node, &fqn, "set_parameters", "SetParameters")?,
            set_atomically: server(
                node,
                &fqn,
                "set_parameters_atomically",
                "SetParametersAtomically",
            )?,
            describe: server(node, &fqn, "describe_parameters", "DescribeParameters")?,
            events,
            node_fqn: fqn,
            read_only: read_only.to_vec(),
        })
    }

    /// Announces every parameter as new on `/parameter_events`, as rclcpp does at start.
    pub fn announce(&self, set: &ParamSet, stamp: ros2_client::builtin_interfaces::Time) {
        let new_parameters = set
            .specs()
            .map(|s| to_raw_param(s.name, set.get(s.name).unwrap()))
            .collect();
        let _ = self.events.publish(raw::ParameterEvent {
            stamp,
            node: self.node_fqn.clone(),
            new_parameters,
            changed_parameters: vec![],
            deleted_parameters: vec![],
        });
    }

    /// Answers every pending request. Sets go through `set.set_many`, so a refused set leaves
    /// `set` as it was; returns the names that changed.
    pub fn poll(
        &self,
        set: &mut ParamSet,
        stamp: ros2_client::builtin_interfaces::Time,
    ) -> Changed {
        let mut changed = Vec::new();
        while let Ok(Some((id, req))) = self.list.receive_request() {
            let result = list(set, &req.prefixes, req.depth);
            let _ = self
                .list
                .send_response(id, ListParametersResponse { result });
        }
        while let Ok(Some((id, req))) = self.get.receive_request() {
            let values = req
                .names
                .iter()
                .map(|n| set.get(n).map_or_else(not_set, to_raw_value))
                .collect();
            let _ = self.get.send_response(id, GetParametersResponse { values });
        }
        while let Ok(Some((id, req))) = self.types.receive_request() {
            let values = req
                .names
                .iter()
                .map(|n| set.spec(n).map_or(0, |s| type_code(s.kind())))
                .collect();
            let _ = self
                .types
                .send_response(id, GetParameterTypesResponse { values });
        }
        while let Ok(Some((id, req))) = self.describe.receive_request() {
            let values = req
                .names
                .iter()
                .map(|n| describe(set.spec(n), n, &self.read_only))
                .collect();
            let _ = self
                .describe
                .send_response(id, DescribeParametersResponse { values });
        }
        while let Ok(Some((id, req))) = self.set.receive_request() {
            // SetParameters: each parameter on its own, as rclcpp does.
            let results = req
                .parameter
                .iter()
                .map(|p| self.apply(set, std::slice::from_ref(p), &mut changed, &stamp))
                .collect();
            let _ = self
                .set
                .send_response(id, SetParametersResponse { results });
        }
        while let Ok(Some((id, req))) = self.set_atomically.receive_request() {
            let result = self.apply(set, &req.parameter, &mut changed, &stamp);
            let _ = self
                .set_atomically
                .send_response(id, SetParametersAtomicallyResponse { result });
        }
        changed
    }

    fn apply(
        &self,
        set: &mut ParamSet,
        params: &[raw::Parameter],
        changed: &mut Changed,
        stamp: &ros2_client::builtin_interfaces::Time,
    ) -> raw::SetParametersResult {
        match self.stage(set, params) {
            Ok(changes) => match set.set_many(&changes) {
                Ok(()) => {
                    let changed_parameters = changes
                        .iter()
                        .map(|(n, _)| to_raw_param(n, set.get(n).expect("just set")))
                        .collect();
                    let _ = self.events.publish(raw::ParameterEvent {
                        stamp: *stamp,
                        node: self.node_fqn.clone(),
                        new_parameters: vec![],
                        changed_parameters,
                        deleted_parameters: vec![],
                    });
                    changed.extend(changes.into_iter().map(|(n, _)| n));
                    raw::SetParametersResult {
                        successful: true,
                        reason: String::new(),
                    }
                }
                Err(e) => refuse(e.to_string()),
            },
            Err(reason) => refuse(reason),
        }
    }

    fn stage(
        &self,
        set: &ParamSet,
        params: &[raw::Parameter],
    ) -> Result<Vec<(String, Value)>, String> {
        params
            .iter()
            .map(|p| {
                if self.read_only.contains(&p.name.as_str()) {
                    return Err(format!(
                        "'{}' is read-only while the node runs; restart with it set",
                        p.name
                    ));
                }
                let value = from_raw_value(&p.value).map_err(|e| format!("'{}': {e}", p.name))?;
                match set.validated(&p.name, value) {
                    Ok((n, v)) => Ok((n.to_string(), v)),
                    Err(ParamError::Unknown(n)) => Err(format!(
                        "parameter {} is not declared",
                        drill_core::params::quote(&n)
                    )),
                    Err(ParamError::Invalid(m)) => Err(m),
                }
            })
            .collect()
    }
}

fn refuse(reason: String) -> raw::SetParametersResult {
    raw::SetParametersResult {
        successful: false,
        reason,
    }
}

fn type_code(k: Kind) -> u8 {
    match k {
        Kind::Bool => raw::ParameterType::BOOL,
        Kind::Integer => raw::ParameterType::INTEGER,
        Kind::Double => raw::ParameterType::DOUBLE,
        Kind::String => raw::ParameterType::STRING,
        Kind::DoubleArray => raw::ParameterType::DOUBLE_ARRAY,
    }
}

fn not_set() -> raw::ParameterValue {
    raw_value(raw::ParameterType::NOT_SET)
}

fn raw_value(ptype: u8) -> raw::ParameterValue {
    raw::ParameterValue {
        ptype,
        boolean_value: false,
        int_value: 0,
        double_value: 0.0,
        string_value: String::new(),
        byte_array: vec![],
        bool_array: vec![],
        int_array: vec![],
        double_array: vec![],
        string_array: vec![],
    }
}

pub fn to_raw_value(v: &Value) -> raw::ParameterValue {
    match v {
        Value::Bool(b) => raw::ParameterValue {
            boolean_value: *b,
            ..raw_value(raw::ParameterType::BOOL)
        },
        Value::Integer(i) => raw::ParameterValue {
            int_value: *i,
            ..raw_value(raw::ParameterType::INTEGER)
        },
        Value::Double(d) => raw::ParameterValue {
            double_value: *d,
            ..raw_value(raw::ParameterType::DOUBLE)
        },
        Value::Str(s) => raw::ParameterValue {
            string_value: s.to_string(),
            ..raw_value(raw::ParameterType::STRING)
        },
        Value::DoubleArray(a) => raw::ParameterValue {
            double_array: a.to_vec(),
            ..raw_value(raw::ParameterType::DOUBLE_ARRAY)
        },
    }
}

fn to_raw_param(name: &str, v: &Value) -> raw::Parameter {
    raw::Parameter {
        name: name.to_string(),
        value: to_raw_value(v),
    }
}

/// A client's value as ours; the declaration then checks its type (an integer array given for
/// a double array is converted, as rclpy users write `[0, 400]`).
pub fn from_raw_value(v: &raw::ParameterValue) -> Result<Value, String> {
    use raw::ParameterType as T;
    Ok(match v.ptype {
        T::BOOL => Value::Bool(v.boolean_value),
        T::INTEGER => Value::Integer(v.int_value),
        T::DOUBLE => Value::Double(v.double_value),
        T::STRING => Value::Str(Cow::Owned(v.string_value.clone())),
        T::DOUBLE_ARRAY => Value::DoubleArray(Cow::Owned(v.double_array.clone())),
        T::INTEGER_ARRAY => {
            Value::DoubleArray(Cow::Owned(v.int_array.iter().map(|&i| i as f64).collect()))
        }
        T::NOT_SET => return Err("a parameter cannot be undeclared (value NOT_SET)".into()),
        t => return Err(format!("parameter type {t} is not used by this node")),
    })
}

fn describe(
    spec: Option<&'static ParamSpec>,
    name: &str,
    read_only: &[&str],
) -> raw::ParameterDescriptor {
    let Some(s) = spec else {
        return raw::ParameterDescriptor {
            name: name.to_string(),
            r#type: raw::ParameterType::NOT_SET,
            description: "not declared".into(),
            additional_constraints: String::new(),
            read_only: true,
            dynamic_typing: false,
            floating_point_range: vec![],
            integer_range: vec![],
        };
    };
    let (fp, int, constraints) = match s.range {
        Range::Float { min, max } if s.kind() == Kind::Double => (
            vec![raw::FloatingPointRange {
                from_value: min,
                to_value: max,
                step: 0.0,
            }],
            vec![],
            String::new(),
        ),
        // Descriptor ranges apply to scalars only; say it in words for arrays.
        Range::Float { min, max } => (vec![], vec![], format!("each element in [{min}, {max}]")),
        Range::Integer { min, max } => (
            vec![],
            vec![raw::IntegerRange {
                from_value: min,
                to_value: max,
                step: 0,
            }],
            String::new(),
        ),
        Range::OneOf(names) => (vec![], vec![], format!("one of: {}", names.join(", "))),
        Range::Any => (vec![], vec![], String::new()),
    };
    raw::ParameterDescriptor {
        name: s.name.to_string(),
        r#type: type_code(s.kind()),
        description: format!("{} [{}]", s.description, s.unit),
        additional_constraints: constraints,
        read_only: read_only.contains(&s.name),
        dynamic_typing: false,
        floating_point_range: fp,
        integer_range: int,
    }
}

/// ListParameters with rclcpp's rules: no prefixes lists names with fewer than `depth` dots
/// (0 = any); a prefix lists itself and the names under `prefix.` within `depth` more levels.
fn list(set: &ParamSet, prefixes: &[String], depth: u64) -> raw_list::Result {
    let within = |dots: usize| depth == 0 || (dots as u64) < depth;
    let mut names = Vec::new();
    let mut out_prefixes: Vec<String> = Vec::new();
    for s in set.specs() {
        let n = s.name;
        let ok = if prefixes.is_empty() {
            within(n.matches('.').count())
        } else {
            prefixes.iter().any(|p| {
                n == p
                    || n.strip_prefix(p.as_str())
                        .and_then(|r| r.strip_prefix('.'))
                        .is_some_and(|r| within(r.matches('.').count() + 1))
            })
        };
        if ok {
            names.push(n.to_string());
            if let Some((ns, _)) = n.rsplit_once('.') {
                if !out_prefixes.iter().any(|p| p == ns) {
                    out_prefixes.push(ns.to_string());
                }
            }
        }
    }
    ListParametersResult {
        names,
        prefixes: out_prefixes,
    }
}

mod raw_list {
    pub type Result = ros2_client::rcl_interfaces::ListParametersResult;
}
