//! A validated collection of parameter values, keyed by their declarations.

use super::spec::{FromValue, ParamSpec, Value};
use std::collections::BTreeMap;
use thiserror::Error;

#[derive(Debug, Error, Clone, PartialEq)]
pub enum ParamError {
    #[error("unknown parameter {}", super::spec::quote(.0))]
    Unknown(String),
    #[error("{0}")]
    Invalid(String),
}

/// Parameter values that all satisfy their declarations.
///
/// A set that is refused leaves the old value in place: validation happens before the write.
#[derive(Debug, Clone)]
pub struct ParamSet {
    specs: BTreeMap<&'static str, &'static ParamSpec>,
    values: BTreeMap<&'static str, Value>,
    checks: Vec<CrossCheck>,
}

/// A rule over several parameters (e.g. schedule arrays of equal length), run after every
/// change; a change that breaks it is refused whole. A closure, so that a node can check its
/// own parameters against something fixed at its start (the controller against the plant's
/// drive).
#[derive(Clone)]
pub struct CrossCheck(std::sync::Arc<dyn Fn(&ParamSet) -> Result<(), String> + Send + Sync>);

impl std::fmt::Debug for CrossCheck {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("CrossCheck")
    }
}

impl ParamSet {
    /// A set holding every default of `specs`.
    pub fn new(specs: &'static [ParamSpec]) -> Self {
        let mut set = Self {
            specs: BTreeMap::new(),
            values: BTreeMap::new(),
            checks: Vec::new(),
        };
        set.extend(specs);
        set
    }

    /// Adds more declarations (e.g. the controller's beside the plant's), at their defaults.
    pub fn extend(&mut self, specs: &'static [ParamSpec]) {
        for s in specs {
            self.specs.insert(s.name, s);
            self.values.insert(s.name, s.default.clone());
        }
    }

    /// Adds a cross-parameter rule; the current values must already satisfy it.
    pub fn add_check(
        &mut self,
        check: impl Fn(&ParamSet) -> Result<(), String> + Send + Sync + 'static,
    ) {
        debug_assert!(check(self).is_ok(), "defaults break a cross-check");
        self.checks.push(CrossCheck(std::sync::Arc::new(check)));
    }

    /// The first cross-check the current values break, if any.
    pub fn check(&self) -> Result<(), String> {
        self.checks.iter().try_for_each(|c| (c.0)(self))
    }

    pub fn spec(&self, name: &str) -> Option<&'static ParamSpec> {
        self.specs.get(name).copied()
    }

    pub fn specs(&self) -> impl Iterator<Item = &'static ParamSpec> + '_ {
        self.specs.values().copied()
    }

    pub fn get(&self, name: &str) -> Option<&Value> {
        self.values.get(name)
    }

    /// Typed read of a declared parameter.
    ///
    /// # Panics
    /// If `name` is not declared or has another type: both are programming errors, caught by the
    /// tests that build every parameter struct from its defaults.
    pub fn get_as<T: FromValue>(&self, name: &str) -> T {
        self.values
            .get(name)
            .and_then(T::from_value)
            .unwrap_or_else(|| panic!("parameter '{name}' is not declared with this type"))
    }

    /// Validates and stores one value. Integers are accepted for double parameters, since YAML
    /// and command lines write `79` as readily as `79.0`.
    pub fn set(&mut self, name: &str, value: Value) -> Result<(), ParamError> {
        self.set_many(&[(name.to_string(), value)])
    }

    /// Validates and stores several values at once, all or nothing: each against its own
    /// declaration, then the whole set against the cross-checks.
    pub fn set_many(&mut self, changes: &[(String, Value)]) -> Result<(), ParamError> {
        let mut staged = self.values.clone();
        for (name, value) in changes {
            let (key, value) = self.validated(name, value.clone())?;
            staged.insert(key, value);
        }
        let before = std::mem::replace(&mut self.values, staged);
        if let Err(err) = self.check() {
            self.values = before;
            return Err(ParamError::Invalid(err));
        }
        Ok(())
    }

    /// Checks one value against its declaration, converting integers for double parameters.
    pub fn validated(&self, name: &str, value: Value) -> Result<(&'static str, Value), ParamError> {
        let spec = self
            .specs
            .get(name)
            .ok_or_else(|| ParamError::Unknown(name.to_string()))?;
        let value = match (&spec.default, value) {
            (Value::Double(_), Value::Integer(i)) => Value::Double(i as f64),
            (_, v) => v,
        };
        spec.check(&value).map_err(ParamError::Invalid)?;
        Ok((spec.name, value))
    }
}
