//! Rust source for parsed messages and services.
//!
//! Fields keep .msg order because CDR is positional. All paths in the output
//! are absolute (from [`RustOptions`]) so the same generator serves the
//! drill_msgs crate itself and crates that `include!` extra generated types.

use std::collections::BTreeMap;
use std::fmt::Write;

use crate::ast::*;
use crate::definition::ros2msg_definition;
use crate::error::Error;
use crate::hash::{self, EMPTY_STRUCT_MEMBER};
use crate::Registry;

/// Where generated code finds things.
#[derive(Debug, Clone)]
pub struct RustOptions {
    /// Path of the drill_msgs crate as seen from the generated code (`crate`
    /// inside drill_msgs, `::drill_msgs` elsewhere); it provides the traits
    /// and re-exports serde and serde_big_array.
    pub runtime: String,
    /// Per ROS package, the Rust module that holds its `msg` / `srv` modules.
    /// Packages not listed live at `{runtime}::{package}`.
    pub package_modules: BTreeMap<String, String>,
}

impl RustOptions {
    pub fn new(runtime: &str) -> Self {
        RustOptions {
            runtime: runtime.to_string(),
            package_modules: BTreeMap::new(),
        }
    }

    pub fn with_package(mut self, package: &str, module: &str) -> Self {
        self.package_modules
            .insert(package.to_string(), module.to_string());
        self
    }

    fn package_module(&self, package: &str) -> String {
        self.package_modules
            .get(package)
            .cloned()
            .unwrap_or_else(|| format!("{}::{package}", self.runtime))
    }
}

/// Items for the `msg` module of `package`.
pub fn generate_messages(
    registry: &Registry,
    package: &str,
    opts: &RustOptions,
) -> Result<String, Error> {
    let mut out = String::new();
    for spec in registry.messages_of(package) {
        let desc = hash::message_description(registry, spec)?;
        let info = TraitInfo {
            type_name: spec.full_name(),
            type_hash: desc.rihs01(),
            definition: ros2msg_definition(registry, spec)?,
        };
        write_struct(&mut out, spec, &spec.name, &spec.doc, &info, opts)?;
    }
    Ok(out)
}

/// Items for the `srv` module of `package`: `<Name>Request`, `<Name>Response`
/// and the marker type `<Name>`.
pub fn generate_services(
    registry: &Registry,
    package: &str,
    opts: &RustOptions,
) -> Result<String, Error> {
    let mut out = String::new();
    let rt = &opts.runtime;
    for srv in registry.services_of(package) {
        let d = hash::service_descriptions(registry, srv)?;
        let name = &srv.name;
        for (half, desc, suffix) in [
            (&srv.request, &d.request, "Request"),
            (&srv.response, &d.response, "Response"),
        ] {
            let info = TraitInfo {
                type_name: half.full_name(),
                type_hash: desc.rihs01(),
                definition: ros2msg_definition(registry, half)?,
            };
            let doc = vec![format!("{suffix} of the `{name}` service.")];
            write_struct(
                &mut out,
                half,
                &format!("{name}{suffix}"),
                &doc,
                &info,
                opts,
            )?;
        }
        write_doc(&mut out, "", &srv.doc);
        writeln!(
            out,
            "#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash)]"
        )
        .unwrap();
        writeln!(out, "pub struct {name};").unwrap();
        writeln!(out, "impl {rt}::RosService for {name} {{").unwrap();
        writeln!(
            out,
            "    const TYPE_NAME: &'static str = {:?};",
            srv.full_name()
        )
        .unwrap();
        writeln!(
            out,
            "    const TYPE_HASH: &'static str = {:?};",
            d.service.rihs01()
        )
        .unwrap();
        writeln!(
            out,
            "    const EVENT_TYPE_NAME: &'static str = {:?};",
            d.event.type_description.type_name
        )
        .unwrap();
        writeln!(
            out,
            "    const EVENT_TYPE_HASH: &'static str = {:?};",
            d.event.rihs01()
        )
        .unwrap();
        writeln!(out, "    type Request = {name}Request;").unwrap();
        writeln!(out, "    type Response = {name}Response;").unwrap();
        writeln!(out, "}}\n").unwrap();
    }
    Ok(out)
}

struct TraitInfo {
    type_name: String,
    type_hash: String,
    definition: String,
}

fn write_struct(
    out: &mut String,
    spec: &MessageSpec,
    rust_name: &str,
    doc: &[String],
    info: &TraitInfo,
    opts: &RustOptions,
) -> Result<(), Error> {
    let rt = &opts.runtime;
    let serde = format!("{rt}::__private::serde");
    // rosidl gives empty structures one uint8 member, and it is on the wire.
    let placeholder;
    let fields: &[Field] = if spec.fields.is_empty() {
        placeholder = [Field {
            name: EMPTY_STRUCT_MEMBER.to_string(),
            ty: FieldType {
                base: BaseType::Primitive(Primitive::Uint8),
                array: ArrayKind::None,
            },
            default: None,
            doc: vec![
                "Placeholder that rosidl adds to messages without fields; always sent as one byte."
                    .into(),
            ],
            line: 0,
        }];
        &placeholder
    } else {
        &spec.fields
    };

    // The std derive only covers arrays up to 32 elements and zero values.
    let derive_default = fields
        .iter()
        .all(|f| f.default.is_none() && !matches!(f.ty.array, ArrayKind::Fixed(n) if n > 32));
    let default = if derive_default { "Default, " } else { "" };
    write_doc(out, "", doc);
    writeln!(
        out,
        "#[derive(Debug, Clone, {default}PartialEq, {serde}::Serialize, {serde}::Deserialize)]"
    )
    .unwrap();
    writeln!(out, "#[serde(crate = {serde:?})]").unwrap();
    writeln!(out, "pub struct {rust_name} {{").unwrap();
    for field in fields {
        let ty = rust_type(&field.ty, &spec.file, field.line, opts)?;
        write_doc(out, "    ", &field.doc);
        let (ident, renamed) = rust_ident(&field.name);
        if renamed {
            writeln!(out, "    #[serde(rename = {:?})]", field.name).unwrap();
        }
        if matches!(field.ty.array, ArrayKind::Fixed(n) if n > 32) {
            writeln!(
                out,
                "    #[serde(with = \"{rt}::__private::serde_big_array::BigArray\")]"
            )
            .unwrap();
        }
        writeln!(out, "    pub {ident}: {ty},").unwrap();
    }
    writeln!(out, "}}\n").unwrap();

    if !spec.constants.is_empty() {
        writeln!(out, "impl {rust_name} {{").unwrap();
        for c in &spec.constants {
            write_doc(out, "    ", &c.doc);
            let ty = match c.ty {
                p if p.is_string() => "&'static str".to_string(),
                p => scalar_rust_type(p),
            };
            writeln!(
                out,
                "    pub const {}: {ty} = {};",
                c.name,
                literal(c.ty, &c.value, true)
            )
            .unwrap();
        }
        writeln!(out, "}}\n").unwrap();
    }

    if !derive_default {
        writeln!(out, "impl ::core::default::Default for {rust_name} {{").unwrap();
        writeln!(out, "    fn default() -> Self {{").unwrap();
        writeln!(out, "        Self {{").unwrap();
        for field in fields {
            writeln!(
                out,
                "            {}: {},",
                rust_ident(&field.name).0,
                default_expr(field)
            )
            .unwrap();
        }
        writeln!(out, "        }}\n    }}\n}}\n").unwrap();
    }

    writeln!(out, "#[cfg(feature = \"ros2\")]").unwrap();
    writeln!(out, "impl ::ros2_client::Message for {rust_name} {{}}\n").unwrap();
    writeln!(out, "impl {rt}::RosMessage for {rust_name} {{").unwrap();
    writeln!(
        out,
        "    const TYPE_NAME: &'static str = {:?};",
        info.type_name
    )
    .unwrap();
    writeln!(
        out,
        "    const TYPE_HASH: &'static str = {:?};",
        info.type_hash
    )
    .unwrap();
    writeln!(
        out,
        "    const DEFINITION: &'static str = {:?};",
        info.definition
    )
    .unwrap();
    writeln!(out, "}}\n").unwrap();
    Ok(())
}

/// Doc comments are emitted as `#[doc]` strings so no comment text can end
/// the attribute early; brackets are escaped so rustdoc does not read units
/// like `[Hz]` as intra-doc links.
fn write_doc(out: &mut String, indent: &str, lines: &[String]) {
    for line in lines {
        let text = line.replace('[', "\\[").replace(']', "\\]");
        writeln!(out, "{indent}#[doc = {:?}]", format!(" {text}")).unwrap();
    }
}

const KEYWORDS: &[&str] = &[
    "as", "async", "await", "break", "const", "continue", "dyn", "else", "enum", "extern", "false",
    "fn", "for", "if", "impl", "in", "let", "loop", "match", "mod", "move", "mut", "pub", "ref",
    "return", "static", "struct", "trait", "true", "type", "unsafe", "use", "where", "while",
    "abstract", "become", "box", "do", "final", "gen", "macro", "override", "priv", "try",
    "typeof", "unsized", "virtual", "yield",
];

/// The Rust identifier for a field name, and whether serde needs a rename.
/// `self`, `super` and `crate` cannot be raw identifiers, so they get a `_`.
pub fn rust_ident(name: &str) -> (String, bool) {
    if matches!(name, "self" | "super" | "crate") {
        (format!("{name}_"), true)
    } else if KEYWORDS.contains(&name) {
        (format!("r#{name}"), false)
    } else {
        (name.to_string(), false)
    }
}

fn scalar_rust_type(p: Primitive) -> String {
    match p {
        Primitive::Bool => "bool",
        Primitive::Byte | Primitive::Char | Primitive::Uint8 => "u8",
        Primitive::Int8 => "i8",
        Primitive::Int16 => "i16",
        Primitive::Uint16 => "u16",
        Primitive::Int32 => "i32",
        Primitive::Uint32 => "u32",
        Primitive::Int64 => "i64",
        Primitive::Uint64 => "u64",
        Primitive::Float32 => "f32",
        Primitive::Float64 => "f64",
        Primitive::String(_) | Primitive::WString(_) => "::std::string::String",
    }
    .to_string()
}

fn element_type(
    base: &BaseType,
    file: &str,
    line: usize,
    opts: &RustOptions,
) -> Result<String, Error> {
    match base {
        // cdr-encoding writes Rust strings as UTF-8 octets; a wstring is
        // UTF-16 on the wire, so a String field would silently mis-encode.
        BaseType::Primitive(Primitive::WString(_)) => Err(Error::new(
            file,
            line,
            "wstring fields are not supported by the Rust generator (cdr-encoding has no UTF-16 string)",
        )),
        BaseType::Primitive(p) => Ok(scalar_rust_type(*p)),
        BaseType::Nested(r) => Ok(format!("{}::msg::{}", opts.package_module(&r.package), r.name)),
    }
}

fn rust_type(ty: &FieldType, file: &str, line: usize, opts: &RustOptions) -> Result<String, Error> {
    let elem = element_type(&ty.base, file, line, opts)?;
    Ok(match ty.array {
        ArrayKind::None => elem,
        ArrayKind::Fixed(n) => format!("[{elem}; {n}]"),
        ArrayKind::Bounded(_) | ArrayKind::Unbounded => format!("::std::vec::Vec<{elem}>"),
    })
}

/// A Rust expression for one literal. `in_const` selects `&str` over `String`.
fn literal(p: Primitive, v: &Literal, in_const: bool) -> String {
    match (p, v) {
        (_, Literal::Bool(b)) => b.to_string(),
        // An integer written for a float field (`float64 x 3`) is still a float.
        (Primitive::Float32, _) => format!("{:?}_f32", as_f64(v) as f32),
        (Primitive::Float64, _) => format!("{:?}_f64", as_f64(v)),
        (_, Literal::Int(i)) => format!("{i}_{}", scalar_rust_type(p)),
        (_, Literal::Float(f)) => format!("{f:?}"),
        (_, Literal::Str(s)) if in_const => format!("{s:?}"),
        (_, Literal::Str(s)) => format!("::std::string::String::from({s:?})"),
    }
}

fn as_f64(v: &Literal) -> f64 {
    match v {
        Literal::Int(i) => *i as f64,
        Literal::Float(f) => *f,
        _ => 0.0,
    }
}

fn zero(p: Primitive) -> String {
    match p {
        Primitive::Bool => "false".into(),
        Primitive::Float32 => "0.0_f32".into(),
        Primitive::Float64 => "0.0_f64".into(),
        p if p.is_string() => "::std::string::String::new()".into(),
        p => format!("0_{}", scalar_rust_type(p)),
    }
}

fn default_expr(field: &Field) -> String {
    let prim = match &field.ty.base {
        BaseType::Primitive(p) => Some(*p),
        BaseType::Nested(_) => None,
    };
    let fix = |p: Primitive, l: &Literal| literal(p, l, false);
    match (&field.default, field.ty.array, prim) {
        (Some(Value::Scalar(l)), _, Some(p)) => fix(p, l),
        (Some(Value::Array(items)), ArrayKind::Fixed(_), Some(p)) => {
            format!(
                "[{}]",
                items
                    .iter()
                    .map(|l| fix(p, l))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        }
        (Some(Value::Array(items)), _, Some(p)) => {
            format!(
                "::std::vec![{}]",
                items
                    .iter()
                    .map(|l| fix(p, l))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        }
        (_, ArrayKind::None, Some(p)) => zero(p),
        (_, ArrayKind::Fixed(n), Some(p)) if !p.is_string() => format!("[{}; {n}]", zero(p)),
        (_, ArrayKind::Fixed(_), _) => {
            "::core::array::from_fn(|_| ::core::default::Default::default())".into()
        }
        (_, ArrayKind::None, None) => "::core::default::Default::default()".into(),
        (_, ArrayKind::Bounded(_) | ArrayKind::Unbounded, _) => "::std::vec::Vec::new()".into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn generate(text: &str) -> Result<String, Error> {
        let mut r = Registry::new();
        r.add_message_text(
            "builtin_interfaces",
            "Time",
            "Time.msg",
            "int32 sec\nuint32 nanosec\n",
        )
        .unwrap();
        r.add_message_text("p", "T", "T.msg", text)?;
        r.validate()?;
        generate_messages(
            &r,
            "p",
            &RustOptions::new("crate").with_package("p", "crate"),
        )
    }

    #[test]
    fn type_mapping() {
        let code = generate(
            "bool a\nbyte b\nchar c\nint8 d\nuint64 e\nfloat32 f\nstring<=3 g\nfloat64[3] h\nint32[40] i\nuint8[<=2] j\nstring[] k\nbuiltin_interfaces/Time l\nbuiltin_interfaces/Time[2] m\n",
        )
        .unwrap();
        for expected in [
            "pub a: bool,",
            "pub b: u8,",
            "pub c: u8,",
            "pub d: i8,",
            "pub e: u64,",
            "pub f: f32,",
            "pub g: ::std::string::String,",
            "pub h: [f64; 3],",
            "#[serde(with = \"crate::__private::serde_big_array::BigArray\")]\n    pub i: [i32; 40],",
            "pub j: ::std::vec::Vec<u8>,",
            "pub k: ::std::vec::Vec<::std::string::String>,",
            "pub l: crate::builtin_interfaces::msg::Time,",
            "pub m: [crate::builtin_interfaces::msg::Time; 2],",
            "m: ::core::array::from_fn(|_| ::core::default::Default::default()),",
            "i: [0_i32; 40],",
            "#[derive(Debug, Clone, PartialEq, crate::__private::serde::Serialize",
        ] {
            assert!(code.contains(expected), "missing {expected:?} in\n{code}");
        }
    }

    #[test]
    fn defaults_constants_docs_and_keywords() {
        let code = generate("# T doc\n\nuint8 MODE=2 # the mode\nstring NAME=\"n\"\n# [Hz] above\nfloat64 type 3\nint16[2] self [1, -2]\nstring[] s [\"a\"]\n").unwrap();
        for expected in [
            "#[doc = \" T doc\"]\n#[derive(",
            "#[doc = \" the mode\"]\n    pub const MODE: u8 = 2_u8;",
            "pub const NAME: &'static str = \"n\";",
            "#[doc = \" \\\\[Hz\\\\] above\"]\n    pub r#type: f64,",
            "#[serde(rename = \"self\")]\n    pub self_: [i16; 2],",
            "r#type: 3.0_f64,",
            "self_: [1_i16, -2_i16],",
            "s: ::std::vec![::std::string::String::from(\"a\")],",
        ] {
            assert!(code.contains(expected), "missing {expected:?} in\n{code}");
        }
    }

    #[test]
    fn empty_message_gets_placeholder_member() {
        let code = generate("").unwrap();
        assert!(
            code.contains("pub structure_needs_at_least_one_member: u8,"),
            "{code}"
        );
        assert!(
            code.contains("#[derive(Debug, Clone, Default, PartialEq,"),
            "{code}"
        );
    }

    #[test]
    fn wstring_is_rejected_with_location() {
        assert_eq!(
            generate("int8 a\nwstring w\n").unwrap_err().to_string(),
            "T.msg:2: wstring fields are not supported by the Rust generator (cdr-encoding has no UTF-16 string)"
        );
    }

    #[test]
    fn trait_impl_carries_name_hash_and_definition() {
        let code = generate("builtin_interfaces/Time t\n").unwrap();
        assert!(
            code.contains("const TYPE_NAME: &'static str = \"p/msg/T\";"),
            "{code}"
        );
        assert!(
            code.contains("const TYPE_HASH: &'static str = \"RIHS01_"),
            "{code}"
        );
        assert!(
            code.contains("MSG: builtin_interfaces/Time\\nint32 sec"),
            "{code}"
        );
    }
}
