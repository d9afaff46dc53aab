//! Build-time support for drill_msgs: reads ROS 2 `.msg`/`.srv` files, computes
//! their REP-2011 RIHS01 hashes and ros2msg definitions, and writes Rust types.
//!
//! Typical use from a build script:
//! ```no_run
//! let mut reg = drill_msgs_codegen::Registry::new();
//! let files = reg.load_package_dir("my_msgs", "msgs_dir".as_ref()).unwrap();
//! reg.validate().unwrap();
//! let opts = drill_msgs_codegen::RustOptions::new("crate");
//! let code = drill_msgs_codegen::rust_gen::generate_messages(&reg, "my_msgs", &opts).unwrap();
//! # let _ = (files, code);
//! ```

pub mod ast;
pub mod definition;
mod error;
pub mod hash;
pub mod parse;
pub mod rust_gen;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

pub use ast::{MessageSpec, ServiceSpec};
pub use error::Error;
pub use rust_gen::RustOptions;

/// All known messages and services, keyed by REP-2011 type name
/// (`pkg/msg/Name`, `pkg/srv/Name`).
#[derive(Debug, Default, Clone)]
pub struct Registry {
    messages: BTreeMap<String, MessageSpec>,
    services: BTreeMap<String, ServiceSpec>,
}

impl Registry {
    pub fn new() -> Self {
        Self::default()
    }

    pub fn add_message(&mut self, spec: MessageSpec) -> Result<(), Error> {
        let name = spec.full_name();
        if let Some(prev) = self.messages.get(&name) {
            return Err(Error::new(
                &spec.file,
                0,
                format!("{name} is already defined by {}", prev.file),
            ));
        }
        self.messages.insert(name, spec);
        Ok(())
    }

    pub fn add_service(&mut self, spec: ServiceSpec) -> Result<(), Error> {
        let name = spec.full_name();
        if let Some(prev) = self.services.get(&name) {
            return Err(Error::new(
                &spec.file,
                0,
                format!("{name} is already defined by {}", prev.file),
            ));
        }
        self.services.insert(name, spec);
        Ok(())
    }

    pub fn add_message_text(
        &mut self,
        package: &str,
        name: &str,
        file: &str,
        text: &str,
    ) -> Result<(), Error> {
        self.add_message(parse::parse_message(package, name, file, text)?)
    }

    pub fn add_service_text(
        &mut self,
        package: &str,
        name: &str,
        file: &str,
        text: &str,
    ) -> Result<(), Error> {
        self.add_service(parse::parse_service(package, name, file, text)?)
    }

    /// Reads `dir/msg/*.msg` and `dir/srv/*.srv` as interfaces of `package`
    /// and returns the files read, sorted, so build scripts can watch them.
    pub fn load_package_dir(&mut self, package: &str, dir: &Path) -> Result<Vec<PathBuf>, Error> {
        let mut read = Vec::new();
        for (sub, ext) in [("msg", "msg"), ("srv", "srv")] {
            for path in list_files(&dir.join(sub), ext)? {
                let file = path.display().to_string();
                let text = std::fs::read_to_string(&path)
                    .map_err(|e| Error::new(&file, 0, e.to_string()))?;
                let stem = path
                    .file_stem()
                    .and_then(|s| s.to_str())
                    .ok_or_else(|| Error::new(&file, 0, "file name is not valid UTF-8"))?;
                if !stem.starts_with(|c: char| c.is_ascii_uppercase())
                    || !stem.chars().all(|c| c.is_ascii_alphanumeric())
                {
                    return Err(Error::new(
                        &file,
                        0,
                        format!("interface name '{stem}' must be UpperCamelCase"),
                    ));
                }
                if ext == "msg" {
                    self.add_message_text(package, stem, &file, &text)?;
                } else {
                    self.add_service_text(package, stem, &file, &text)?;
                }
                read.push(path);
            }
        }
        Ok(read)
    }

    /// Looks up a message, including the request/response halves of services
    /// (`pkg/srv/Name_Request`).
    pub fn message(&self, full_name: &str) -> Option<&MessageSpec> {
        if let Some(m) = self.messages.get(full_name) {
            return Some(m);
        }
        let (service, half) = full_name.rsplit_once('_')?;
        let srv = self.services.get(service)?;
        match half {
            "Request" => Some(&srv.request),
            "Response" => Some(&srv.response),
            _ => None,
        }
    }

    pub fn service(&self, full_name: &str) -> Option<&ServiceSpec> {
        self.services.get(full_name)
    }

    pub fn messages_of<'a>(
        &'a self,
        package: &'a str,
    ) -> impl Iterator<Item = &'a MessageSpec> + 'a {
        self.messages.values().filter(move |m| m.package == package)
    }

    pub fn services_of<'a>(
        &'a self,
        package: &'a str,
    ) -> impl Iterator<Item = &'a ServiceSpec> + 'a {
        self.services.values().filter(move |s| s.package == package)
    }

    pub fn packages(&self) -> Vec<String> {
        let mut p: Vec<String> = self
            .messages
            .values()
            .map(|m| m.package.clone())
            .chain(self.services.values().map(|s| s.package.clone()))
            .collect();
        p.sort();
        p.dedup();
        p
    }

    /// Checks that every nested type exists and that no type contains itself,
    /// reporting the offending field's line.
    pub fn validate(&self) -> Result<(), Error> {
        let all_specs = self.messages.values().chain(
            self.services
                .values()
                .flat_map(|s| [&s.request, &s.response]),
        );
        for spec in all_specs {
            for field in &spec.fields {
                if let ast::BaseType::Nested(r) = &field.ty.base {
                    if !self.messages.contains_key(&r.full_name()) {
                        return Err(Error::new(
                            &spec.file,
                            field.line,
                            format!("unknown type '{r}'"),
                        ));
                    }
                }
            }
        }
        for spec in self.messages.values() {
            self.check_not_recursive(spec, &mut Vec::new())?;
        }
        if let Some(srv) = self.services.values().next() {
            if !self.messages.contains_key(hash::SERVICE_EVENT_INFO) {
                return Err(Error::new(
                    &srv.file,
                    0,
                    format!(
                        "services need {} (for the _Event type) among the known messages",
                        hash::SERVICE_EVENT_INFO
                    ),
                ));
            }
        }
        Ok(())
    }

    fn check_not_recursive<'a>(
        &'a self,
        spec: &'a MessageSpec,
        stack: &mut Vec<String>,
    ) -> Result<(), Error> {
        let name = spec.full_name();
        stack.push(name);
        for field in &spec.fields {
            if let ast::BaseType::Nested(r) = &field.ty.base {
                let nested = r.full_name();
                if stack.contains(&nested) {
                    return Err(Error::new(
                        &spec.file,
                        field.line,
                        format!(
                            "type '{r}' contains itself ({} -> {nested})",
                            stack.join(" -> ")
                        ),
                    ));
                }
                if let Some(m) = self.messages.get(&nested) {
                    self.check_not_recursive(m, stack)?;
                }
            }
        }
        stack.pop();
        Ok(())
    }
}

fn list_files(dir: &Path, ext: &str) -> Result<Vec<PathBuf>, Error> {
    if !dir.exists() {
        return Ok(Vec::new());
    }
    let entries = std::fs::read_dir(dir)
        .map_err(|e| Error::new(dir.display().to_string(), 0, e.to_string()))?;
    let mut files = Vec::new();
    for entry in entries {
        let path = entry
            .map_err(|e| Error::new(dir.display().to_string(), 0, e.to_string()))?
            .path();
        if path.extension().and_then(|e| e.to_str()) == Some(ext) {
            files.push(path);
        }
    }
    // Sorted so that generated code does not depend on directory order.
    files.sort();
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validate_reports_unknown_nested_type_with_line() {
        let mut r = Registry::new();
        r.add_message_text("p", "A", "A.msg", "int32 a\n\nMissing b\n")
            .unwrap();
        assert_eq!(
            r.validate().unwrap_err().to_string(),
            "A.msg:3: unknown type 'p/Missing'"
        );
    }

    #[test]
    fn validate_reports_recursion() {
        let mut r = Registry::new();
        r.add_message_text("p", "A", "A.msg", "B b\n").unwrap();
        r.add_message_text("p", "B", "B.msg", "int8 x\nA[] a\n")
            .unwrap();
        assert_eq!(
            r.validate().unwrap_err().to_string(),
            "B.msg:2: type 'p/A' contains itself (p/msg/A -> p/msg/B -> p/msg/A)"
        );
    }

    #[test]
    fn services_need_service_event_info() {
        let mut r = Registry::new();
        r.add_service_text("p", "S", "S.srv", "---\n").unwrap();
        assert_eq!(
            r.validate().unwrap_err().to_string(),
            "S.srv: services need service_msgs/msg/ServiceEventInfo (for the _Event type) among the known messages"
        );
    }

    #[test]
    fn duplicate_definitions_are_rejected() {
        let mut r = Registry::new();
        r.add_message_text("p", "A", "one/A.msg", "int8 x\n")
            .unwrap();
        let e = r
            .add_message_text("p", "A", "two/A.msg", "int8 x\n")
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            "two/A.msg: p/msg/A is already defined by one/A.msg"
        );
    }

    #[test]
    fn load_package_dir_reads_sorted_files_and_reports_paths() {
        let dir =
            std::env::temp_dir().join(format!("drill_msgs_codegen_test_{}", std::process::id()));
        std::fs::create_dir_all(dir.join("msg")).unwrap();
        std::fs::create_dir_all(dir.join("srv")).unwrap();
        std::fs::write(dir.join("msg/B.msg"), "int8 x\n").unwrap();
        std::fs::write(dir.join("msg/A.msg"), "B b\n").unwrap();
        std::fs::write(dir.join("msg/notes.txt"), "ignored").unwrap();
        std::fs::write(dir.join("srv/S.srv"), "---\n").unwrap();
        let mut r = Registry::new();
        let files = r.load_package_dir("p", &dir).unwrap();
        let names: Vec<_> = files
            .iter()
            .map(|f| f.file_name().unwrap().to_str().unwrap())
            .collect();
        assert_eq!(names, ["A.msg", "B.msg", "S.srv"]);
        assert!(r.message("p/msg/A").is_some() && r.service("p/srv/S").is_some());

        std::fs::write(dir.join("msg/C.msg"), "# c\n\nfloat64 a\nflot64 b\n").unwrap();
        let e = Registry::new().load_package_dir("p", &dir).unwrap_err();
        assert_eq!(
            e.to_string(),
            format!(
                "{}:4: unknown type 'flot64'",
                dir.join("msg/C.msg").display()
            )
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn service_halves_are_messages() {
        let mut r = Registry::new();
        r.add_service_text("p", "S", "S.srv", "int8 a\n---\nint8 b\n")
            .unwrap();
        assert_eq!(r.message("p/srv/S_Request").unwrap().fields[0].name, "a");
        assert_eq!(r.message("p/srv/S_Response").unwrap().fields[0].name, "b");
        assert!(r.message("p/srv/S_Event").is_none());
    }
}
