//! Line-oriented parser for the ROS 2 `.msg` / `.srv` grammar.
//!
//! The accepted language is what rosidl_adapter accepts for Jazzy; where this
//! parser is stricter (integer literals are decimal only) it says so in the
//! error rather than guessing.

use crate::ast::*;
use crate::error::Error;

/// Parses the text of a `.msg` file. `file` is only used in error messages.
pub fn parse_message(
    package: &str,
    name: &str,
    file: &str,
    text: &str,
) -> Result<MessageSpec, Error> {
    let lines: Vec<(usize, &str)> = text
        .split('\n')
        .enumerate()
        .map(|(i, l)| (i + 1, l))
        .collect();
    parse_lines(package, name, "msg", file, &lines)
}

/// Parses the text of a `.srv` file: request, a `---` line, response.
pub fn parse_service(
    package: &str,
    name: &str,
    file: &str,
    text: &str,
) -> Result<ServiceSpec, Error> {
    let lines: Vec<(usize, &str)> = text
        .split('\n')
        .enumerate()
        .map(|(i, l)| (i + 1, l))
        .collect();
    let separators: Vec<usize> = lines
        .iter()
        .enumerate()
        .filter(|(_, (_, l))| l.trim() == "---")
        .map(|(i, _)| i)
        .collect();
    let split = match separators.as_slice() {
        [] => {
            return Err(Error::new(
                file,
                0,
                "a .srv file needs a '---' line between request and response",
            ))
        }
        [one] => *one,
        [_, second, ..] => {
            return Err(Error::new(
                file,
                lines[*second].0,
                "unexpected second '---' separator",
            ));
        }
    };
    let mut request = parse_lines(
        package,
        &format!("{name}_Request"),
        "srv",
        file,
        &lines[..split],
    )?;
    let response = parse_lines(
        package,
        &format!("{name}_Response"),
        "srv",
        file,
        &lines[split + 1..],
    )?;
    // The leading comment of a .srv describes the service, not its request.
    let doc = std::mem::take(&mut request.doc);
    Ok(ServiceSpec {
        package: package.to_string(),
        name: name.to_string(),
        request,
        response,
        doc,
        file: file.to_string(),
    })
}

fn parse_lines(
    package: &str,
    name: &str,
    namespace: &str,
    file: &str,
    lines: &[(usize, &str)],
) -> Result<MessageSpec, Error> {
    let err = |line: usize, msg: String| Error::new(file, line, msg);
    let mut spec = MessageSpec {
        package: package.to_string(),
        name: name.to_string(),
        namespace: namespace.to_string(),
        constants: Vec::new(),
        fields: Vec::new(),
        doc: Vec::new(),
        text: definition_text(lines),
        file: file.to_string(),
    };
    let mut pending_doc: Vec<String> = Vec::new();
    let mut seen_element = false;
    let mut names: Vec<(String, usize)> = Vec::new();

    for &(lineno, raw) in lines {
        let raw = raw.strip_suffix('\r').unwrap_or(raw);
        let (content, comment) = split_comment(raw);
        let content = content.trim();
        if content.is_empty() {
            match comment {
                Some(c) => pending_doc.push(c),
                None => {
                    // A blank line detaches comments from what follows; the
                    // first detached block documents the message itself.
                    if !seen_element && spec.doc.is_empty() {
                        spec.doc = std::mem::take(&mut pending_doc);
                    }
                    pending_doc.clear();
                }
            }
            continue;
        }
        seen_element = true;
        let mut doc = std::mem::take(&mut pending_doc);
        doc.extend(comment);

        let (type_str, rest) = split_word(content);
        let rest = rest.trim();
        if rest.is_empty() {
            return Err(err(
                lineno,
                format!("missing field name after type '{type_str}'"),
            ));
        }
        let ty = parse_type(type_str, package).map_err(|m| err(lineno, m))?;

        let ident_len = rest
            .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
            .unwrap_or(rest.len());
        let after_ident = rest[ident_len..].trim_start();
        let element_name;
        if let Some(value_str) = after_ident.strip_prefix('=') {
            let cname = &rest[..ident_len];
            if !is_constant_name(cname) {
                return Err(err(
                    lineno,
                    format!("invalid constant name '{cname}' (constants must be UPPER_SNAKE_CASE)"),
                ));
            }
            let prim = match (&ty.base, ty.array) {
                (BaseType::Primitive(p), ArrayKind::None) => *p,
                _ => {
                    return Err(err(lineno, format!("constant '{cname}' must have a primitive, non-array type, not '{type_str}'")));
                }
            };
            let value = parse_literal(prim, value_str.trim()).map_err(|m| err(lineno, m))?;
            spec.constants.push(Constant {
                name: cname.to_string(),
                ty: prim,
                value,
                doc,
                line: lineno,
            });
            element_name = cname.to_string();
        } else {
            let (fname, default_str) = split_word(rest);
            if !is_field_name(fname) {
                return Err(err(
                    lineno,
                    format!("invalid field name '{fname}' (fields must be lower snake_case)"),
                ));
            }
            let default_str = default_str.trim();
            let default = if default_str.is_empty() {
                None
            } else {
                match &ty.base {
                    BaseType::Primitive(p) => {
                        Some(parse_value(*p, ty.array, default_str).map_err(|m| err(lineno, m))?)
                    }
                    BaseType::Nested(_) => {
                        return Err(err(lineno, format!("field '{fname}' of message type '{type_str}' cannot have a default value")));
                    }
                }
            };
            spec.fields.push(Field {
                name: fname.to_string(),
                ty,
                default,
                doc,
                line: lineno,
            });
            element_name = fname.to_string();
        }
        if let Some((_, first)) = names.iter().find(|(n, _)| *n == element_name) {
            return Err(err(
                lineno,
                format!("duplicate name '{element_name}' (first defined on line {first})"),
            ));
        }
        names.push((element_name, lineno));
    }
    if !seen_element && spec.doc.is_empty() {
        spec.doc = pending_doc;
    }
    Ok(spec)
}

/// The text a ros2msg definition carries: the source lines, without a
/// trailing blank tail, and with `\r` removed so hashes of checkouts agree.
fn definition_text(lines: &[(usize, &str)]) -> String {
    let joined: Vec<&str> = lines
        .iter()
        .map(|(_, l)| l.strip_suffix('\r').unwrap_or(l))
        .collect();
    let text = joined.join("\n");
    let trimmed = text.trim_matches('\n').trim_end();
    format!("{trimmed}\n")
}

fn split_word(s: &str) -> (&str, &str) {
    match s.find(char::is_whitespace) {
        Some(i) => (&s[..i], &s[i..]),
        None => (s, ""),
    }
}

/// Splits off the comment: like rosidl_adapter, the first `#` starts it even
/// inside quotes, so a `#` can never be part of a string value. The comment
/// comes back without `#` and one following space.
fn split_comment(line: &str) -> (&str, Option<String>) {
    match line.find('#') {
        Some(i) => {
            let text = &line[i + 1..];
            let text = text.strip_prefix(' ').unwrap_or(text);
            (&line[..i], Some(text.trim_end().to_string()))
        }
        None => (line, None),
    }
}

fn is_field_name(s: &str) -> bool {
    let mut chars = s.chars();
    matches!(chars.next(), Some('a'..='z'))
        && chars.all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
        && !s.contains("__")
        && !s.ends_with('_')
}

fn is_constant_name(s: &str) -> bool {
    let mut chars = s.chars();
    matches!(chars.next(), Some('A'..='Z'))
        && chars.all(|c| c.is_ascii_uppercase() || c.is_ascii_digit() || c == '_')
        && !s.contains("__")
        && !s.ends_with('_')
}

fn is_package_name(s: &str) -> bool {
    let mut chars = s.chars();
    matches!(chars.next(), Some('a'..='z'))
        && chars.all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
        && !s.contains("__")
        && !s.ends_with('_')
}

fn is_message_name(s: &str) -> bool {
    let mut chars = s.chars();
    matches!(chars.next(), Some('A'..='Z')) && chars.all(|c| c.is_ascii_alphanumeric())
}

/// Parses `T`, `T[N]`, `T[<=N]`, `T[]` where T is a primitive, `string<=N`,
/// `Name`, `pkg/Name` or `pkg/msg/Name`.
pub fn parse_type(s: &str, package: &str) -> Result<FieldType, String> {
    let (base_str, array) = match s.strip_suffix(']') {
        Some(head) => {
            let open = head
                .rfind('[')
                .ok_or_else(|| format!("unknown type '{s}'"))?;
            let inner = &head[open + 1..];
            let array = if inner.is_empty() {
                ArrayKind::Unbounded
            } else if let Some(n) = inner.strip_prefix("<=") {
                ArrayKind::Bounded(
                    parse_bound(n)
                        .ok_or_else(|| format!("invalid sequence bound '[{inner}]' in '{s}'"))?,
                )
            } else {
                ArrayKind::Fixed(
                    parse_bound(inner)
                        .ok_or_else(|| format!("invalid array size '[{inner}]' in '{s}'"))?,
                )
            };
            (&head[..open], array)
        }
        None => (s, ArrayKind::None),
    };
    if let Some(p) = Primitive::from_name(base_str)? {
        return Ok(FieldType {
            base: BaseType::Primitive(p),
            array,
        });
    }
    let parts: Vec<&str> = base_str.split('/').collect();
    let type_ref = match parts.as_slice() {
        ["Header"] => TypeRef {
            package: "std_msgs".into(),
            name: "Header".into(),
        },
        [name] if is_message_name(name) => TypeRef {
            package: package.into(),
            name: name.to_string(),
        },
        [pkg, name] | [pkg, "msg", name] if is_package_name(pkg) && is_message_name(name) => {
            TypeRef {
                package: pkg.to_string(),
                name: name.to_string(),
            }
        }
        _ => return Err(format!("unknown type '{base_str}'")),
    };
    Ok(FieldType {
        base: BaseType::Nested(type_ref),
        array,
    })
}

fn parse_value(prim: Primitive, array: ArrayKind, s: &str) -> Result<Value, String> {
    if array == ArrayKind::None {
        return Ok(Value::Scalar(parse_literal(prim, s)?));
    }
    let inner = s
        .strip_prefix('[')
        .and_then(|r| r.strip_suffix(']'))
        .ok_or_else(|| {
            format!("default value of an array must be written as [a, b, ...], not '{s}'")
        })?;
    let items = split_array_items(inner)?;
    let values = items
        .iter()
        .map(|item| parse_literal(prim, item))
        .collect::<Result<Vec<_>, _>>()?;
    match array {
        ArrayKind::Fixed(n) if values.len() as u64 != n => {
            return Err(format!(
                "default value has {} elements but the array has {n}",
                values.len()
            ));
        }
        ArrayKind::Bounded(n) if values.len() as u64 > n => {
            return Err(format!(
                "default value has {} elements but the sequence is bounded to {n}",
                values.len()
            ));
        }
        _ => {}
    }
    Ok(Value::Array(values))
}

fn split_array_items(inner: &str) -> Result<Vec<String>, String> {
    if inner.trim().is_empty() {
        return Ok(Vec::new());
    }
    let mut items = Vec::new();
    let mut current = String::new();
    let mut quote: Option<char> = None;
    let mut escaped = false;
    for c in inner.chars() {
        if escaped {
            escaped = false;
        } else if let Some(q) = quote {
            if c == '\\' {
                escaped = true;
            } else if c == q {
                quote = None;
            }
        } else if c == '"' || c == '\'' {
            quote = Some(c);
        } else if c == ',' {
            items.push(std::mem::take(&mut current).trim().to_string());
            continue;
        }
        current.push(c);
    }
    if quote.is_some() {
        return Err(format!("unterminated string in array value '[{inner}]'"));
    }
    items.push(current.trim().to_string());
    if items.iter().any(|i| i.is_empty()) {
        return Err(format!("empty element in array value '[{inner}]'"));
    }
    Ok(items)
}

/// Parses and range-checks one literal of primitive type `prim`.
pub fn parse_literal(prim: Primitive, s: &str) -> Result<Literal, String> {
    if s.is_empty() {
        return Err(format!("missing value for {prim}"));
    }
    if prim == Primitive::Bool {
        return match s.to_ascii_lowercase().as_str() {
            "true" | "1" => Ok(Literal::Bool(true)),
            "false" | "0" => Ok(Literal::Bool(false)),
            _ => Err(format!(
                "invalid bool value '{s}' (expected true, false, 1 or 0)"
            )),
        };
    }
    if let Some((lo, hi)) = prim.int_range() {
        let digits = s.strip_prefix(['+', '-']).unwrap_or(s);
        if digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
            return Err(format!(
                "invalid {prim} value '{s}' (expected a decimal integer)"
            ));
        }
        let v: i128 = s
            .strip_prefix('+')
            .unwrap_or(s)
            .parse()
            .map_err(|_| format!("value {s} is out of range for {prim}"))?;
        if v < lo || v > hi {
            return Err(format!("value {s} is out of range for {prim}"));
        }
        return Ok(Literal::Int(v));
    }
    if prim.is_float() {
        let ok_chars = s
            .bytes()
            .all(|b| b.is_ascii_digit() || b"+-.eE".contains(&b));
        let v: f64 = s
            .parse()
            .ok()
            .filter(|v: &f64| ok_chars && v.is_finite())
            .ok_or_else(|| format!("invalid {prim} value '{s}'"))?;
        if prim == Primitive::Float32 && (v as f32).is_infinite() {
            return Err(format!("value {s} is out of range for float32"));
        }
        return Ok(Literal::Float(v));
    }
    let text = unquote(s)?;
    if let Some(bound) = prim.string_bound() {
        if text.chars().count() as u64 > bound {
            return Err(format!(
                "string value '{text}' is longer than the bound {bound} of {prim}"
            ));
        }
    }
    Ok(Literal::Str(text))
}

/// Strips matching quotes and resolves backslash escapes; unquoted text is
/// taken as is, which is what rosidl does for `string NAME=some text`.
fn unquote(s: &str) -> Result<String, String> {
    let Some(q) = s.chars().next().filter(|c| *c == '"' || *c == '\'') else {
        return Ok(s.to_string());
    };
    let body = s[1..]
        .strip_suffix(q)
        .ok_or_else(|| format!("unterminated string literal {s}"))?;
    let mut out = String::new();
    let mut chars = body.chars();
    while let Some(c) = chars.next() {
        if c == q {
            return Err(format!("unescaped quote inside string literal {s}"));
        }
        if c != '\\' {
            out.push(c);
            continue;
        }
        match chars.next() {
            Some('n') => out.push('\n'),
            Some('t') => out.push('\t'),
            Some('r') => out.push('\r'),
            Some(e @ ('\\' | '\'' | '"')) => out.push(e),
            Some(e) => return Err(format!("unknown escape '\\{e}' in string literal {s}")),
            None => return Err(format!("unterminated string literal {s}")),
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn msg(text: &str) -> MessageSpec {
        parse_message("pkg", "Test", "Test.msg", text).unwrap()
    }

    fn msg_err(text: &str) -> String {
        parse_message("pkg", "Test", "Test.msg", text)
            .unwrap_err()
            .to_string()
    }

    fn prim(p: Primitive, array: ArrayKind) -> FieldType {
        FieldType {
            base: BaseType::Primitive(p),
            array,
        }
    }

    #[test]
    fn comments_and_blank_lines() {
        let m =
            msg("# the message\n\n# above a\nint32 a  # trailing a\n\n  # detached\n\nint32 b\n");
        assert_eq!(m.doc, vec!["the message"]);
        assert_eq!(m.fields.len(), 2);
        assert_eq!(m.fields[0].doc, vec!["above a", "trailing a"]);
        assert!(m.fields[1].doc.is_empty());
        assert_eq!(m.fields[1].line, 8);
    }

    #[test]
    fn crlf_line_endings() {
        let m = msg("int32 a\r\nstring b \"x\"\r\n");
        assert_eq!(
            m.fields[1].default,
            Some(Value::Scalar(Literal::Str("x".into())))
        );
        assert_eq!(m.text, "int32 a\nstring b \"x\"\n");
    }

    #[test]
    fn all_primitive_types() {
        let names = [
            "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
            "int32", "uint32", "int64", "uint64", "string", "wstring",
        ];
        let text: String = names
            .iter()
            .enumerate()
            .map(|(i, n)| format!("{n} f{i}\n"))
            .collect();
        let m = msg(&text);
        for (field, name) in m.fields.iter().zip(names) {
            match &field.ty.base {
                BaseType::Primitive(p) => assert_eq!(p.to_string(), name),
                other => panic!("{other:?}"),
            }
            assert_eq!(field.ty.array, ArrayKind::None);
        }
    }

    #[test]
    fn bounded_strings() {
        let m = msg("string<=5 a\nwstring<=7 b\nstring<=3[<=2] c\n");
        assert_eq!(
            m.fields[0].ty,
            prim(Primitive::String(Some(5)), ArrayKind::None)
        );
        assert_eq!(
            m.fields[1].ty,
            prim(Primitive::WString(Some(7)), ArrayKind::None)
        );
        assert_eq!(
            m.fields[2].ty,
            prim(Primitive::String(Some(3)), ArrayKind::Bounded(2))
        );
    }

    #[test]
    fn arrays_and_sequences() {
        let m = msg("float64[3] a\nint8[<=4] b\nuint32[] c\n");
        assert_eq!(m.fields[0].ty.array, ArrayKind::Fixed(3));
        assert_eq!(m.fields[1].ty.array, ArrayKind::Bounded(4));
        assert_eq!(m.fields[2].ty.array, ArrayKind::Unbounded);
    }

    #[test]
    fn constants() {
        let m = msg("uint8 MODE_A=0\nint16 NEG = -3\nstring NAME=hello world\nstring Q=\"a, b\"\nbool FLAG=true\nfloat32 PI=3.5 # c\n");
        let c: Vec<(&str, &Literal)> = m
            .constants
            .iter()
            .map(|c| (c.name.as_str(), &c.value))
            .collect();
        assert_eq!(
            c,
            vec![
                ("MODE_A", &Literal::Int(0)),
                ("NEG", &Literal::Int(-3)),
                ("NAME", &Literal::Str("hello world".into())),
                ("Q", &Literal::Str("a, b".into())),
                ("FLAG", &Literal::Bool(true)),
                ("PI", &Literal::Float(3.5)),
            ]
        );
        assert_eq!(m.constants[5].doc, vec!["c"]);
        assert!(m.fields.is_empty());
    }

    #[test]
    fn default_values() {
        let m = msg("int32 a 5\nfloat64 b -1.5e3\nbool c false\nstring d 'it\\'s'\nint16[3] e [1, -2, 3]\nstring[] f [\"x, y\", 'z']\nfloat32[<=3] g []\nstring h plain text\n");
        let d: Vec<Option<Value>> = m.fields.iter().map(|f| f.default.clone()).collect();
        assert_eq!(d[0], Some(Value::Scalar(Literal::Int(5))));
        assert_eq!(d[1], Some(Value::Scalar(Literal::Float(-1500.0))));
        assert_eq!(d[2], Some(Value::Scalar(Literal::Bool(false))));
        assert_eq!(d[3], Some(Value::Scalar(Literal::Str("it's".into()))));
        assert_eq!(
            d[4],
            Some(Value::Array(vec![
                Literal::Int(1),
                Literal::Int(-2),
                Literal::Int(3)
            ]))
        );
        assert_eq!(
            d[5],
            Some(Value::Array(vec![
                Literal::Str("x, y".into()),
                Literal::Str("z".into())
            ]))
        );
        assert_eq!(d[6], Some(Value::Array(vec![])));
        assert_eq!(d[7], Some(Value::Scalar(Literal::Str("plain text".into()))));
    }

    #[test]
    fn nested_types() {
        let m = msg(
            "Foo a\nother_pkg/Bar b\nother_pkg/msg/Baz[] c\nHeader header\nstd_msgs/Header h2\n",
        );
        let refs: Vec<String> = m
            .fields
            .iter()
            .map(|f| match &f.ty.base {
                BaseType::Nested(r) => r.full_name(),
                _ => unreachable!(),
            })
            .collect();
        assert_eq!(
            refs,
            [
                "pkg/msg/Foo",
                "other_pkg/msg/Bar",
                "other_pkg/msg/Baz",
                "std_msgs/msg/Header",
                "std_msgs/msg/Header"
            ]
        );
        assert_eq!(m.fields[2].ty.array, ArrayKind::Unbounded);
    }

    #[test]
    fn service_split() {
        let s = parse_service(
            "pkg",
            "Do",
            "Do.srv",
            "# does it\n\nint32 MODE=1\nint32 a\n---\n# ok?\nbool ok\n",
        )
        .unwrap();
        assert_eq!(s.doc, vec!["does it"]);
        assert_eq!(s.request.name, "Do_Request");
        assert_eq!(s.request.full_name(), "pkg/srv/Do_Request");
        assert_eq!(s.request.constants[0].name, "MODE");
        assert_eq!(s.response.fields[0].name, "ok");
        assert_eq!(s.response.fields[0].line, 7);
        assert_eq!(s.response.text, "# ok?\nbool ok\n");
    }

    #[test]
    fn empty_service_halves() {
        let s = parse_service("pkg", "Ping", "Ping.srv", "---\n").unwrap();
        assert!(s.request.fields.is_empty() && s.response.fields.is_empty());
    }

    #[test]
    fn empty_message() {
        let m = msg("# nothing here\n");
        assert!(m.fields.is_empty());
        assert_eq!(m.doc, vec!["nothing here"]);
    }

    #[test]
    fn error_unknown_type() {
        assert_eq!(
            msg_err("\n\nfloat64 a\nflot64 b\n"),
            "Test.msg:4: unknown type 'flot64'"
        );
        assert_eq!(msg_err("Pkg/Foo a"), "Test.msg:1: unknown type 'Pkg/Foo'");
        assert_eq!(
            msg_err("pkg/srv/Foo a"),
            "Test.msg:1: unknown type 'pkg/srv/Foo'"
        );
    }

    #[test]
    fn error_bad_bounds() {
        assert_eq!(
            msg_err("int32[0] a"),
            "Test.msg:1: invalid array size '[0]' in 'int32[0]'"
        );
        assert_eq!(
            msg_err("int32[<=x] a"),
            "Test.msg:1: invalid sequence bound '[<=x]' in 'int32[<=x]'"
        );
        assert_eq!(
            msg_err("string<=0 a"),
            "Test.msg:1: invalid string bound in 'string<=0'"
        );
        assert_eq!(
            msg_err("int32]"),
            "Test.msg:1: missing field name after type 'int32]'"
        );
        assert_eq!(msg_err("int32] a"), "Test.msg:1: unknown type 'int32]'");
    }

    #[test]
    fn error_names() {
        assert_eq!(
            msg_err("int32 Bad"),
            "Test.msg:1: invalid field name 'Bad' (fields must be lower snake_case)"
        );
        assert_eq!(
            msg_err("int32 a__b"),
            "Test.msg:1: invalid field name 'a__b' (fields must be lower snake_case)"
        );
        assert_eq!(
            msg_err("int32 lower=1"),
            "Test.msg:1: invalid constant name 'lower' (constants must be UPPER_SNAKE_CASE)"
        );
        assert_eq!(
            msg_err("int32"),
            "Test.msg:1: missing field name after type 'int32'"
        );
        assert_eq!(
            msg_err("int32 a\nint32 a"),
            "Test.msg:2: duplicate name 'a' (first defined on line 1)"
        );
    }

    #[test]
    fn error_constant_types() {
        assert_eq!(
            msg_err("int32[2] A=1"),
            "Test.msg:1: constant 'A' must have a primitive, non-array type, not 'int32[2]'"
        );
        assert_eq!(
            msg_err("Foo A=1"),
            "Test.msg:1: constant 'A' must have a primitive, non-array type, not 'Foo'"
        );
        assert_eq!(
            msg_err("uint8 A=256"),
            "Test.msg:1: value 256 is out of range for uint8"
        );
        assert_eq!(
            msg_err("int8 A=-129"),
            "Test.msg:1: value -129 is out of range for int8"
        );
        assert_eq!(
            msg_err("int32 A=0x10"),
            "Test.msg:1: invalid int32 value '0x10' (expected a decimal integer)"
        );
        assert_eq!(msg_err("int32 A="), "Test.msg:1: missing value for int32");
    }

    #[test]
    fn error_default_values() {
        assert_eq!(
            msg_err("float64 a abc"),
            "Test.msg:1: invalid float64 value 'abc'"
        );
        assert_eq!(
            msg_err("float64 a inf"),
            "Test.msg:1: invalid float64 value 'inf'"
        );
        assert_eq!(
            msg_err("bool a yes"),
            "Test.msg:1: invalid bool value 'yes' (expected true, false, 1 or 0)"
        );
        assert_eq!(
            msg_err("int32[2] a [1, 2, 3]"),
            "Test.msg:1: default value has 3 elements but the array has 2"
        );
        assert_eq!(
            msg_err("int32[<=1] a [1, 2]"),
            "Test.msg:1: default value has 2 elements but the sequence is bounded to 1"
        );
        assert_eq!(
            msg_err("int32[] a 5"),
            "Test.msg:1: default value of an array must be written as [a, b, ...], not '5'"
        );
        assert_eq!(
            msg_err("int32[] a [1,,2]"),
            "Test.msg:1: empty element in array value '[1,,2]'"
        );
        assert_eq!(
            msg_err("string<=2 a \"abc\""),
            "Test.msg:1: string value 'abc' is longer than the bound 2 of string<=2"
        );
        assert_eq!(
            msg_err("string a \"abc"),
            "Test.msg:1: unterminated string literal \"abc"
        );
        // As in rosidl, `#` always starts a comment, even inside quotes.
        assert_eq!(
            msg_err("string A=\"x # y\""),
            "Test.msg:1: unterminated string literal \"x"
        );
        assert_eq!(
            msg_err("Foo a 1"),
            "Test.msg:1: field 'a' of message type 'Foo' cannot have a default value"
        );
        assert_eq!(
            msg_err("float32 a 1e39"),
            "Test.msg:1: value 1e39 is out of range for float32"
        );
    }

    #[test]
    fn error_service_separators() {
        let e = parse_service("pkg", "Do", "Do.srv", "int32 a\n").unwrap_err();
        assert_eq!(
            e.to_string(),
            "Do.srv: a .srv file needs a '---' line between request and response"
        );
        let e = parse_service("pkg", "Do", "Do.srv", "int32 a\n---\nint32 b\n---\n").unwrap_err();
        assert_eq!(e.to_string(), "Do.srv:4: unexpected second '---' separator");
        let e = parse_service("pkg", "Do", "Do.srv", "int32 a\n---\nflot64 b\n").unwrap_err();
        assert_eq!(e.to_string(), "Do.srv:3: unknown type 'flot64'");
    }
}
