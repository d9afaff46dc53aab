//! Why a simulation stopped.

use crate::integrate::{Dopri5Error, RosenbrockError};
use crate::model::distributed::DistributedError;
use thiserror::Error;

#[derive(Debug, Error)]
pub enum SimError {
    #[error("integration failed: {0}")]
    Integration(#[from] Dopri5Error),
    #[error("integration failed: {0}")]
    Stiff(#[from] RosenbrockError),
    #[error("the simulation diverged (non-finite state) at t = {0} s")]
    Diverged(f64),
    #[error("brake command at t = {t} s refused: {reason}")]
    Brake { t: f64, reason: String },
    #[error("distributed string: {0}")]
    Distributed(#[from] DistributedError),
    /// A run the plant cannot make as asked; the message says what to change.
    #[error("{0}")]
    Unsupported(String),
}
