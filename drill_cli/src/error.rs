//! The error of every subcommand, and the exit status it gives.

use drill_core::nodes::ModelError;
use drill_core::params::ParamsFileError;
use drill_core::sim::request::RunError;
use drill_core::sim::SimError;
use thiserror::Error;

#[derive(Debug, Error)]
pub enum CliError {
    /// A bad flag value: exit status 2, like clap's own usage errors.
    #[error("{0}")]
    Usage(String),
    #[error(transparent)]
    ParamsFile(#[from] ParamsFileError),
    #[error(transparent)]
    Sim(#[from] SimError),
    #[error("{0}")]
    Io(String),
}

impl From<ModelError> for CliError {
    fn from(e: ModelError) -> Self {
        match e {
            ModelError::Param(m) => CliError::Usage(m),
            ModelError::ParamsFile(f) => CliError::ParamsFile(f),
        }
    }
}

impl From<RunError> for CliError {
    fn from(e: RunError) -> Self {
        match e {
            RunError::Usage(m) => CliError::Usage(m),
            RunError::ParamsFile(f) => CliError::ParamsFile(f),
            RunError::Sim(s) => CliError::Sim(s),
        }
    }
}

impl CliError {
    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::Usage(_) | CliError::ParamsFile(_) => 2,
            CliError::Sim(_) | CliError::Io(_) => 1,
        }
    }
}
