use std::fmt;

/// Every failure is reported against a file and a 1-based line, so a build
/// script can print it verbatim and an editor can jump to it. Line 0 means the
/// problem concerns the file as a whole (e.g. it could not be read).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Error {
    pub file: String,
    pub line: usize,
    pub message: String,
}

impl Error {
    pub fn new(file: impl Into<String>, line: usize, message: impl Into<String>) -> Self {
        Error {
            file: file.into(),
            line,
            message: message.into(),
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.line == 0 {
            write!(f, "{}: {}", self.file, self.message)
        } else {
            write!(f, "{}:{}: {}", self.file, self.line, self.message)
        }
    }
}

impl std::error::Error for Error {}
