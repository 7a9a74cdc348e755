//! The evaluation's error type.

use std::path::PathBuf;

/// What can go wrong while evaluating or reporting.
#[derive(Debug, thiserror::Error)]
pub enum EvalError {
    /// The environment failed (terrain, simulator, task sampling).
    #[error("environment: {0}")]
    Env(#[from] vw_env::EnvError),
    /// A figure could not be drawn.
    #[error("plot: {0}")]
    Viz(#[from] vw_viz::VizError),
    /// A report file could not be written.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// JSON (de)serialisation failed.
    #[error("json: {0}")]
    Json(#[from] serde_json::Error),
    /// An approach name that is not known.
    #[error("unknown approach `{0}`: use optimistic, naive, rl or a policy file")]
    UnknownApproach(String),
    /// A trial's recording could not be made or written.
    #[error("recording: {0}")]
    Record(String),
    /// A configuration value is out of range.
    #[error("invalid eval config `{field}`: {reason}")]
    InvalidConfig {
        /// Field name.
        field: &'static str,
        /// The rule it breaks.
        reason: String,
    },
}

/// Shorthand for results of this crate.
pub type Result<T> = std::result::Result<T, EvalError>;

pub(crate) fn io_err(path: &std::path::Path) -> impl FnOnce(std::io::Error) -> EvalError + '_ {
    move |source| EvalError::Io {
        path: path.to_path_buf(),
        source,
    }
}
