//! Errors of the RL stack.

use std::path::PathBuf;

/// What an iteration hook may fail with.
pub type HookError = Box<dyn std::error::Error + Send + Sync>;

/// Everything that can go wrong while training or running a policy.
#[derive(Debug, thiserror::Error)]
pub enum RlError {
    /// The environment failed (bad config, physics fault, missing terrain file).
    #[error(transparent)]
    Env(#[from] vw_env::EnvError),
    /// A terrain could not be built.
    #[error(transparent)]
    Terrain(#[from] vw_terrain::TerrainError),
    /// The encoder failed to load or run.
    #[error(transparent)]
    Swae(#[from] vw_swae::SwaeError),
    /// The policy (features, prior, network, its files) failed.
    #[error(transparent)]
    Agent(#[from] vw_policy::AgentError),
    /// The action prior's controller could not act.
    #[error(transparent)]
    Prior(#[from] vw_env::PolicyError),
    /// The caller's per-iteration hook failed (writing the log, say); the run stops
    /// there, its last checkpoint intact.
    #[error("after iteration {iteration}: {source}")]
    Hook {
        /// The iteration just done.
        iteration: usize,
        /// What the hook returned.
        source: HookError,
    },
    /// A config value is out of range.
    #[error("invalid config `{field}` = {value}: {reason}")]
    Config {
        /// Dotted field name.
        field: String,
        /// The offending value, printed.
        value: String,
        /// What is expected.
        reason: String,
    },
    /// A config file could not be parsed.
    #[error("cannot parse {origin}: {message}")]
    ConfigParse {
        /// File name or "string".
        origin: String,
        /// The parser's message.
        message: String,
    },
    /// A config could not be written as TOML (or its choices would not read back as it).
    #[error("cannot write the run config as TOML: {0}")]
    ConfigWrite(String),
    /// Reading or writing a file failed.
    #[error("{action} {}: {source}", path.display())]
    Io {
        /// What was being done ("reading", "writing", ...).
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
    /// Training diverged (non-finite loss or parameters).
    #[error("training failed: {0}")]
    Training(String),
    /// Bad input to a library call (wrong lengths, NaN).
    #[error("invalid input: {0}")]
    InvalidInput(String),
}

impl From<vw_range::RangeError> for RlError {
    fn from(e: vw_range::RangeError) -> Self {
        Self::Config {
            field: e.field,
            value: e.value,
            reason: e.rule.reason().into(),
        }
    }
}

impl RlError {
    /// A [`RlError::Config`] error.
    pub fn config(field: &str, value: impl std::fmt::Display, reason: &str) -> Self {
        Self::Config {
            field: field.into(),
            value: value.to_string(),
            reason: reason.into(),
        }
    }

    /// A [`RlError::Io`] error.
    pub fn io(action: &'static str, path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::Io {
            action,
            path: path.into(),
            source,
        }
    }

    /// A [`RlError::BadCheckpoint`] error.
    pub fn bad_checkpoint(path: impl Into<PathBuf>, reason: impl Into<String>) -> Self {
        Self::BadCheckpoint {
            path: path.into(),
            reason: reason.into(),
        }
    }
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, RlError>;
