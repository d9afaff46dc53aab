//! What a parameter is: name, type, default, unit, range and description.
//!
//! Every parameter of the product is declared exactly once, with [`declare_params!`]. The ROS nodes
//! turn these declarations into parameter descriptors, the CLI into flags and help text, and the
//! params-file loader validates YAML against them, so the three can never disagree.

use std::borrow::Cow;
use std::fmt;

/// A parameter value, typed as ROS 2 types parameters.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Double(f64),
    Integer(i64),
    Bool(bool),
    Str(Cow<'static, str>),
    /// A ROS 2 `double[]`, e.g. the breakpoints of a gain schedule.
    DoubleArray(Cow<'static, [f64]>),
}

/// The field type of `double[]` parameters in [`declare_params!`] structs.
pub type DoubleArray = Vec<f64>;

impl Value {
    pub fn kind(&self) -> Kind {
        match self {
            Value::Double(_) => Kind::Double,
            Value::Integer(_) => Kind::Integer,
            Value::Bool(_) => Kind::Bool,
            Value::Str(_) => Kind::String,
            Value::DoubleArray(_) => Kind::DoubleArray,
        }
    }
}

/// Longest string, and most array elements, a value shows of itself in a message: a refusal
/// names what it refuses without echoing a megabyte back.
const SHOWN_CHARS: usize = 64;
const SHOWN_ELEMENTS: usize = 16;

/// A string as messages quote it: escaped (no control characters reach a log or a terminal)
/// and, when long, its first characters and its length.
pub fn quote(s: &str) -> String {
    let n = s.chars().count();
    if n <= SHOWN_CHARS {
        format!("'{}'", s.escape_debug())
    } else {
        let head: String = s.chars().take(SHOWN_CHARS).collect();
        format!("'{}...' ({n} characters)", head.escape_debug())
    }
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Value::Double(v) => write!(f, "{v}"),
            Value::Integer(v) => write!(f, "{v}"),
            Value::Bool(v) => write!(f, "{v}"),
            Value::Str(v) => f.write_str(&quote(v)),
            Value::DoubleArray(v) => {
                let items: Vec<String> = v
                    .iter()
                    .take(SHOWN_ELEMENTS)
                    .map(|x| x.to_string())
                    .collect();
                if v.len() > SHOWN_ELEMENTS {
                    write!(f, "[{}, ...] ({} elements)", items.join(", "), v.len())
                } else {
                    write!(f, "[{}]", items.join(", "))
                }
            }
        }
    }
}

/// A bound written the way people read it: plain for everyday magnitudes, `1e9` otherwise.
pub fn fmt_bound(x: f64) -> String {
    if x == 0.0 || (1e-3..1e6).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// The ROS 2 parameter type of a declaration.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Double,
    Integer,
    Bool,
    String,
    DoubleArray,
}

impl fmt::Display for Kind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Kind::Double => "double",
            Kind::Integer => "integer",
            Kind::Bool => "bool",
            Kind::String => "string",
            Kind::DoubleArray => "double[]",
        })
    }
}

/// The admissible values of a parameter; maps onto ROS 2 descriptor ranges.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Range {
    Any,
    /// Inclusive bounds, like `rcl_interfaces/FloatingPointRange`.
    Float {
        min: f64,
        max: f64,
    },
    /// Inclusive bounds, like `rcl_interfaces/IntegerRange`.
    Integer {
        min: i64,
        max: i64,
    },
    /// One of a fixed set of names.
    OneOf(&'static [&'static str]),
}

/// One parameter declaration.
#[derive(Debug, Clone, PartialEq)]
pub struct ParamSpec {
    /// Dotted ROS parameter name, e.g. `top_drive.inertia`.
    pub name: &'static str,
    pub default: Value,
    /// SI unit per REP-103 (`-` for dimensionless).
    pub unit: &'static str,
    pub range: Range,
    pub description: &'static str,
}

impl ParamSpec {
    pub fn kind(&self) -> Kind {
        self.default.kind()
    }

    /// Checks a candidate value against type and range, saying why it is refused.
    pub fn check(&self, value: &Value) -> Result<(), String> {
        if value.kind() != self.kind() {
            return Err(format!(
                "'{}' is a {} parameter, got {} {}",
                self.name,
                self.kind(),
                value.kind(),
                value
            ));
        }
        match (self.range, value) {
            (Range::Any, _) => Ok(()),
            (Range::Float { min, max }, Value::Double(v)) => {
                if v.is_finite() && *v >= min && *v <= max {
                    Ok(())
                } else {
                    Err(format!(
                        "'{}' = {v} {} is outside [{}, {}]",
                        self.name,
                        self.unit,
                        fmt_bound(min),
                        fmt_bound(max)
                    ))
                }
            }
            (Range::Float { min, max }, Value::DoubleArray(v)) => {
                match v
                    .iter()
                    .find(|x| !(x.is_finite() && **x >= min && **x <= max))
                {
                    None => Ok(()),
                    Some(bad) => Err(format!(
                        "'{}' element {bad} {} is outside [{}, {}]",
                        self.name,
                        self.unit,
                        fmt_bound(min),
                        fmt_bound(max)
                    )),
                }
            }
            (Range::Integer { min, max }, Value::Integer(v)) => {
                if *v >= min && *v <= max {
                    Ok(())
                } else {
                    Err(format!("'{}' = {v} is outside [{min}, {max}]", self.name))
                }
            }
            (Range::OneOf(names), Value::Str(s)) => {
                if names.contains(&s.as_ref()) {
                    Ok(())
                } else {
                    Err(format!(
                        "'{}' = {} is not one of: {}",
                        self.name,
                        quote(s),
                        names.join(", ")
                    ))
                }
            }
            _ => Ok(()),
        }
    }
}

/// Conversion from a validated [`Value`] to a field type of a parameter struct.
pub trait FromValue: Sized {
    fn from_value(v: &Value) -> Option<Self>;
}

impl FromValue for f64 {
    fn from_value(v: &Value) -> Option<Self> {
        match v {
            Value::Double(x) => Some(*x),
            _ => None,
        }
    }
}

impl FromValue for i64 {
    fn from_value(v: &Value) -> Option<Self> {
        match v {
            Value::Integer(x) => Some(*x),
            _ => None,
        }
    }
}

impl FromValue for bool {
    fn from_value(v: &Value) -> Option<Self> {
        match v {
            Value::Bool(x) => Some(*x),
            _ => None,
        }
    }
}

impl FromValue for String {
    fn from_value(v: &Value) -> Option<Self> {
        match v {
            Value::Str(x) => Some(x.to_string()),
            _ => None,
        }
    }
}

impl FromValue for DoubleArray {
    fn from_value(v: &Value) -> Option<Self> {
        match v {
            Value::DoubleArray(x) => Some(x.to_vec()),
            _ => None,
        }
    }
}

/// Conversion of a struct field back to a [`Value`].
pub trait IntoValue {
    fn into_value(self) -> Value;
}

impl IntoValue for f64 {
    fn into_value(self) -> Value {
        Value::Double(self)
    }
}
impl IntoValue for i64 {
    fn into_value(self) -> Value {
        Value::Integer(self)
    }
}
impl IntoValue for bool {
    fn into_value(self) -> Value {
        Value::Bool(self)
    }
}
impl IntoValue for DoubleArray {
    fn into_value(self) -> Value {
        Value::DoubleArray(Cow::Owned(self))
    }
}
impl IntoValue for String {
    fn into_value(self) -> Value {
        Value::Str(Cow::Owned(self))
    }
}

/// Declares the enum of a parameter that takes one of a fixed set of names: the names are
/// stated once, the parameter's range is `Range::OneOf(Enum::NAMES)`, and the value is the
/// enum from the moment a set is read, so that no code matches the text.
///
/// ```
/// use drill_core::param_enum;
///
/// param_enum! {
///     /// How to cut.
///     pub enum Cut { Fast = "fast", Slow = "slow" }
/// }
/// assert_eq!(Cut::NAMES, &["fast", "slow"]);
/// assert_eq!("slow".parse::<Cut>(), Ok(Cut::Slow));
/// assert_eq!("medium".parse::<Cut>().unwrap_err(), "'medium' is not one of: fast, slow");
/// ```
#[macro_export]
macro_rules! param_enum {
    (
        $(#[$meta:meta])*
        pub enum $name:ident {
            $( $(#[$vmeta:meta])* $variant:ident = $text:literal ),+ $(,)?
        }
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub enum $name {
            $( $(#[$vmeta])* $variant, )+
        }

        impl $name {
            /// Every name the parameter accepts, in declaration order.
            pub const NAMES: &'static [&'static str] = &[$($text),+];
            /// Every value, in the order of [`Self::NAMES`].
            pub const ALL: &'static [$name] = &[$($name::$variant),+];

            /// The name used in params files and on the command line.
            pub const fn name(self) -> &'static str {
                match self {
                    $( $name::$variant => $text, )+
                }
            }

            pub fn from_name(s: &str) -> Option<Self> {
                match s {
                    $( $text => Some($name::$variant), )+
                    _ => None,
                }
            }
        }

        impl std::fmt::Display for $name {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(self.name())
            }
        }

        impl std::str::FromStr for $name {
            type Err = String;
            fn from_str(s: &str) -> Result<Self, String> {
                Self::from_name(s)
                    .ok_or_else(|| format!("{} is not one of: {}", $crate::params::quote(s), Self::NAMES.join(", ")))
            }
        }

        impl $crate::params::FromValue for $name {
            fn from_value(v: &$crate::params::Value) -> Option<Self> {
                match v {
                    $crate::params::Value::Str(s) => Self::from_name(s),
                    _ => None,
                }
            }
        }

        impl $crate::params::IntoValue for $name {
            fn into_value(self) -> $crate::params::Value {
                $crate::params::Value::Str(std::borrow::Cow::Borrowed(self.name()))
            }
        }
    };
}

/// Declares a parameter struct and its [`ParamSpec`] table in one place.
///
/// ```
/// use drill_core::declare_params;
/// use drill_core::params::Range;
///
/// declare_params! {
///     pub struct Pid {
///         /// Proportional gain.
///         kp: f64 = "pid.kp", default 2.0, unit "N m s/rad", range Range::Float { min: 0.0, max: 1e9 };
///     }
/// }
/// declare_params! {
///     pub struct Example {
///         /// Upper inertia.
///         inertia: f64 = "top_drive.inertia", default 79.0, unit "kg m^2",
///             range Range::Float { min: 1e-6, max: 1e6 };
///     }
///     groups {
///         /// The loop's gains.
///         pid: Pid,
///     }
/// }
/// assert_eq!(Example::default().inertia, 79.0);
/// assert_eq!(Example::default().pid.kp, 2.0);
/// assert_eq!(Example::SPECS[0].description, "Upper inertia.");
/// assert_eq!(Example::specs().len(), 2);
/// ```
/// The doc comment of each field becomes its description. A `groups` section nests other
/// declared structs as fields: their parameters keep the names they declare, and `specs()`,
/// `param_set_of()`, `from_set` and `to_set` include them, so a set of related gains travels
/// as one value instead of being reassembled field by field.
#[macro_export]
macro_rules! declare_params {
    (
        $(#[$meta:meta])*
        pub struct $name:ident {
            $(
                #[doc = $desc:literal]
                $field:ident : $ty:ident = $key:literal,
                    default $def:expr, unit $unit:literal, range $range:expr;
            )*
        }
        $( groups {
            $(
                $(#[doc = $gdesc:literal])*
                $group:ident : $gty:ident,
            )*
        } )?
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, PartialEq)]
        pub struct $name {
            $( #[doc = $desc] pub $field: $ty, )*
            $($( $(#[doc = $gdesc])* pub $group: $gty, )*)?
        }

        impl $name {
            /// The declarations of this struct's own parameters (its groups' not included).
            pub const SPECS: &'static [$crate::params::ParamSpec] = &[
                $( $crate::params::ParamSpec {
                    name: $key,
                    default: $crate::declare_params!(@value $ty $def),
                    unit: $unit,
                    range: $range,
                    description: $desc.trim_ascii(),
                }, )*
            ];

            /// Every declaration, the groups' included.
            pub fn specs() -> Vec<&'static $crate::params::ParamSpec> {
                #[allow(unused_mut)]
                let mut v: Vec<&'static $crate::params::ParamSpec> = Self::SPECS.iter().collect();
                $($( v.extend($gty::specs()); )*)?
                v
            }

            /// Adds every declaration, the groups' included, to `set`.
            pub fn add_specs_to(set: &mut $crate::params::ParamSet) {
                set.extend(Self::SPECS);
                $($( $gty::add_specs_to(set); )*)?
            }

            /// A set of every declaration at its default (no cross-checks).
            pub fn param_set_of() -> $crate::params::ParamSet {
                let mut set = $crate::params::ParamSet::new(&[]);
                Self::add_specs_to(&mut set);
                set
            }

            /// Reads the struct out of a validated parameter set.
            pub fn from_set(set: &$crate::params::ParamSet) -> Self {
                Self {
                    $( $field: set.get_as::<$ty>($key), )*
                    $($( $group: $gty::from_set(set), )*)?
                }
            }

            /// Writes every field back into a parameter set (validated).
            pub fn to_set(&self, set: &mut $crate::params::ParamSet)
                -> Result<(), $crate::params::ParamError> {
                $( set.set($key, $crate::params::IntoValue::into_value(self.$field.clone()))?; )*
                $($( self.$group.to_set(set)?; )*)?
                Ok(())
            }
        }

        impl Default for $name {
            fn default() -> Self {
                Self::from_set(&Self::param_set_of())
            }
        }
    };
    (@value f64 $e:expr) => { $crate::params::Value::Double($e) };
    (@value i64 $e:expr) => { $crate::params::Value::Integer($e) };
    (@value bool $e:expr) => { $crate::params::Value::Bool($e) };
    (@value String $e:expr) => { $crate::params::Value::Str(std::borrow::Cow::Borrowed($e)) };
    (@value DoubleArray $e:expr) => { $crate::params::Value::DoubleArray(std::borrow::Cow::Borrowed(&$e)) };
    // A `param_enum!` type: the default is one of its variants.
    (@value $enum:ident $e:expr) => { $crate::params::Value::Str(std::borrow::Cow::Borrowed($enum::name($e))) };
}

#[cfg(test)]
mod quote_tests {
    use super::*;

    #[test]
    fn a_refusal_quotes_a_short_escaped_prefix_of_a_long_value() {
        let spec = ParamSpec {
            name: "controller.mode",
            default: Value::Str("a".into()),
            unit: "-",
            range: Range::OneOf(&["a", "b"]),
            description: "",
        };
        let huge = "x".repeat(60_000) + "\n";
        let e = spec.check(&Value::Str(huge.into())).unwrap_err();
        assert!(e.len() < 200, "{} bytes", e.len());
        assert!(
            e.contains("(60001 characters)") && e.contains("is not one of: a, b"),
            "{e}"
        );
        let e = spec
            .check(&Value::Str("bad\u{1b}[2Jvalue".into()))
            .unwrap_err();
        assert!(!e.contains('\u{1b}') && e.contains("\\u{1b}"), "{e}");
        let long: Vec<f64> = (0..1000).map(f64::from).collect();
        let shown = Value::DoubleArray(long.into()).to_string();
        assert!(
            shown.ends_with("...] (1000 elements)") && shown.len() < 120,
            "{shown}"
        );
        assert_eq!(Value::Str("fast".into()).to_string(), "'fast'");
    }
}
