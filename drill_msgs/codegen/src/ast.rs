//! The parsed form of `.msg` and `.srv` files.

use std::fmt;

/// A ROS primitive type. `string`/`wstring` carry their optional `<=N` bound.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Primitive {
    Bool,
    Byte,
    Char,
    Float32,
    Float64,
    Int8,
    Uint8,
    Int16,
    Uint16,
    Int32,
    Uint32,
    Int64,
    Uint64,
    String(Option<u64>),
    WString(Option<u64>),
}

impl Primitive {
    /// Parses a primitive type name, including `string<=N` / `wstring<=N`.
    /// `Ok(None)` means "not a primitive"; `Err` means a malformed bound.
    pub fn from_name(name: &str) -> Result<Option<Primitive>, String> {
        let p = match name {
            "bool" => Primitive::Bool,
            "byte" => Primitive::Byte,
            "char" => Primitive::Char,
            "float32" => Primitive::Float32,
            "float64" => Primitive::Float64,
            "int8" => Primitive::Int8,
            "uint8" => Primitive::Uint8,
            "int16" => Primitive::Int16,
            "uint16" => Primitive::Uint16,
            "int32" => Primitive::Int32,
            "uint32" => Primitive::Uint32,
            "int64" => Primitive::Int64,
            "uint64" => Primitive::Uint64,
            "string" => Primitive::String(None),
            "wstring" => Primitive::WString(None),
            _ => {
                for (prefix, wide) in [("string<=", false), ("wstring<=", true)] {
                    if let Some(bound) = name.strip_prefix(prefix) {
                        let n = parse_bound(bound)
                            .ok_or_else(|| format!("invalid string bound in '{name}'"))?;
                        return Ok(Some(if wide {
                            Primitive::WString(Some(n))
                        } else {
                            Primitive::String(Some(n))
                        }));
                    }
                }
                return Ok(None);
            }
        };
        Ok(Some(p))
    }

    pub fn is_string(self) -> bool {
        matches!(self, Primitive::String(_) | Primitive::WString(_))
    }

    pub fn is_integer(self) -> bool {
        self.int_range().is_some()
    }

    pub fn is_float(self) -> bool {
        matches!(self, Primitive::Float32 | Primitive::Float64)
    }

    /// Inclusive value range of integer-like types (byte and char are octets).
    pub fn int_range(self) -> Option<(i128, i128)> {
        Some(match self {
            Primitive::Byte | Primitive::Char | Primitive::Uint8 => (0, u8::MAX as i128),
            Primitive::Int8 => (i8::MIN as i128, i8::MAX as i128),
            Primitive::Int16 => (i16::MIN as i128, i16::MAX as i128),
            Primitive::Uint16 => (0, u16::MAX as i128),
            Primitive::Int32 => (i32::MIN as i128, i32::MAX as i128),
            Primitive::Uint32 => (0, u32::MAX as i128),
            Primitive::Int64 => (i64::MIN as i128, i64::MAX as i128),
            Primitive::Uint64 => (0, u64::MAX as i128),
            _ => return None,
        })
    }

    pub fn string_bound(self) -> Option<u64> {
        match self {
            Primitive::String(b) | Primitive::WString(b) => b,
            _ => None,
        }
    }
}

/// A positive decimal bound as used in `[N]`, `[<=N]` and `string<=N`.
pub(crate) fn parse_bound(s: &str) -> Option<u64> {
    if s.is_empty() || !s.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    s.parse().ok().filter(|&n| n > 0)
}

impl fmt::Display for Primitive {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = match self {
            Primitive::Bool => "bool",
            Primitive::Byte => "byte",
            Primitive::Char => "char",
            Primitive::Float32 => "float32",
            Primitive::Float64 => "float64",
            Primitive::Int8 => "int8",
            Primitive::Uint8 => "uint8",
            Primitive::Int16 => "int16",
            Primitive::Uint16 => "uint16",
            Primitive::Int32 => "int32",
            Primitive::Uint32 => "uint32",
            Primitive::Int64 => "int64",
            Primitive::Uint64 => "uint64",
            Primitive::String(None) => "string",
            Primitive::WString(None) => "wstring",
            Primitive::String(Some(n)) => return write!(f, "string<={n}"),
            Primitive::WString(Some(n)) => return write!(f, "wstring<={n}"),
        };
        f.write_str(s)
    }
}

/// A reference to another message type, always with its package once parsed
/// (a bare `Foo` gets the referring file's package, `Header` gets std_msgs).
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct TypeRef {
    pub package: String,
    pub name: String,
}

impl TypeRef {
    /// The REP-2011 / rosidl form, e.g. `std_msgs/msg/Header`.
    pub fn full_name(&self) -> String {
        format!("{}/msg/{}", self.package, self.name)
    }
}

impl fmt::Display for TypeRef {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.package, self.name)
    }
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub enum BaseType {
    Primitive(Primitive),
    Nested(TypeRef),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ArrayKind {
    /// A plain scalar field.
    None,
    /// `T[N]`
    Fixed(u64),
    /// `T[<=N]`
    Bounded(u64),
    /// `T[]`
    Unbounded,
}

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FieldType {
    pub base: BaseType,
    pub array: ArrayKind,
}

/// A literal from a constant or default value, already checked against its type.
#[derive(Debug, Clone, PartialEq)]
pub enum Literal {
    Bool(bool),
    Int(i128),
    Float(f64),
    Str(String),
}

#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Scalar(Literal),
    Array(Vec<Literal>),
}

#[derive(Debug, Clone, PartialEq)]
pub struct Field {
    pub name: String,
    pub ty: FieldType,
    pub default: Option<Value>,
    /// Comment lines directly above the field, then its trailing comment.
    pub doc: Vec<String>,
    /// 1-based line in the source file, for later error messages.
    pub line: usize,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Constant {
    pub name: String,
    pub ty: Primitive,
    pub value: Literal,
    pub doc: Vec<String>,
    pub line: usize,
}

/// One message: a `.msg` file, or the request or response half of a `.srv`.
#[derive(Debug, Clone, PartialEq)]
pub struct MessageSpec {
    pub package: String,
    /// The name used in type names: `TorqueOnBit`, or `TriggerBrake_Request`.
    pub name: String,
    /// `msg` or `srv`: the middle part of the REP-2011 type name.
    pub namespace: String,
    pub constants: Vec<Constant>,
    pub fields: Vec<Field>,
    /// The comment block at the top of the file, when a blank line separates it.
    pub doc: Vec<String>,
    /// The message's own source text, as ros2msg definitions carry it.
    pub text: String,
    /// Path of the source file as given to the parser, for error messages.
    pub file: String,
}

impl MessageSpec {
    /// e.g. `drill_msgs/msg/TorqueOnBit` or `drill_msgs/srv/TriggerBrake_Request`.
    pub fn full_name(&self) -> String {
        format!("{}/{}/{}", self.package, self.namespace, self.name)
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct ServiceSpec {
    pub package: String,
    pub name: String,
    pub request: MessageSpec,
    pub response: MessageSpec,
    pub doc: Vec<String>,
    pub file: String,
}

impl ServiceSpec {
    pub fn full_name(&self) -> String {
        format!("{}/srv/{}", self.package, self.name)
    }
}
