//! Errors of loading and running a trained policy.

use std::path::PathBuf;

/// What can go wrong while loading a policy or computing its actions.
#[derive(Debug, thiserror::Error)]
pub enum AgentError {
    /// The encoder failed to load or run.
    #[error(transparent)]
    Swae(#[from] vw_swae::SwaeError),
    /// The action prior's controller could not act.
    #[error(transparent)]
    Prior(#[from] vw_env::PolicyError),
    /// A policy setting is out of range.
    #[error("invalid config `{field}` = {value}: {reason}")]
    Config {
        /// Dotted field name.
        field: String,
        /// The offending value, printed.
        value: String,
        /// What is expected.
        reason: String,
    },
    /// Reading a file failed.
    #[error("{action} {}: {source}", path.display())]
    Io {
        /// What was being done ("reading", ...).
        action: &'static str,
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// A checkpoint or exported policy is missing a part, corrupted or inconsistent.
    #[error("bad checkpoint {}: {reason}", path.display())]
    BadCheckpoint {
        /// The checkpoint directory or file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// A tensor operation failed (shape or dtype mismatch inside burn).
    #[error("tensor error: {0}")]
    Tensor(String),
    /// Bad input to a library call (wrong lengths, NaN).
    #[error("invalid input: {0}")]
    InvalidInput(String),
    /// A policy that is neither learned approach (see `Learner::of`).
    #[error("not a learned approach this build names: {0}")]
    NotALearner(String),
    /// A policy asked for under the other learner's name.
    #[error(
        "{} holds an `{actual}` policy, not `{asked}`: evaluate it as `{actual}`",
        dir.display()
    )]
    WrongLearner {
        /// The policy directory.
        dir: PathBuf,
        /// The name it was asked for under.
        asked: &'static str,
        /// What it is.
        actual: &'static str,
    },
}

impl From<vw_range::RangeError> for AgentError {
    fn from(e: vw_range::RangeError) -> Self {
        Self::config(&e.field, e.value, e.rule.reason())
    }
}

impl AgentError {
    /// An [`AgentError::Config`] error.
    pub fn config(field: &str, value: impl std::fmt::Display, reason: &str) -> Self {
        Self::Config {
            field: field.into(),
            value: value.to_string(),
            reason: reason.into(),
        }
    }

    /// An [`AgentError::Io`] error.
    pub fn io(action: &'static str, path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::Io {
            action,
            path: path.into(),
            source,
        }
    }

    /// An [`AgentError::BadCheckpoint`] error.
    pub fn bad_checkpoint(path: impl Into<PathBuf>, reason: impl Into<String>) -> Self {
        Self::BadCheckpoint {
            path: path.into(),
            reason: reason.into(),
        }
    }
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, AgentError>;
