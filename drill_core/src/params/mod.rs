//! Parameter declarations, validated sets and the params-file loader.

mod file;
mod set;
mod spec;

pub use file::{
    apply_file, apply_text, parse_entries, parse_scalar, parse_value, read_entries,
    section_matches, Entry, ParamsFileError,
};
pub use set::{CrossCheck, ParamError, ParamSet};
pub use spec::{
    fmt_bound, quote, DoubleArray, FromValue, IntoValue, Kind, ParamSpec, Range, Value,
};
