//! The environment's error type.

use std::path::PathBuf;

/// What can go wrong while building, resetting or stepping an environment.
#[derive(Debug, thiserror::Error)]
pub enum EnvError {
    /// The terrain could not be built or loaded.
    #[error("terrain: {0}")]
    Terrain(#[from] vw_terrain::TerrainError),
    /// The simulator rejected a setting or a spawn.
    #[error("simulator: {0}")]
    Sim(#[from] vw_sim::SimError),
    /// An action holds NaN or infinity.
    #[error("invalid action {action:?}: every component must be finite")]
    InvalidAction {
        /// The offending action.
        action: [f32; 2],
    },
    /// A vector-env call got the wrong number of actions.
    #[error("expected {expected} actions (one per environment), got {got}")]
    ActionCount {
        /// Number of environments.
        expected: usize,
        /// Actions given.
        got: usize,
    },
    /// `step` was called before `reset`, or after the episode ended.
    #[error("step called {0}: call reset first")]
    NeedsReset(&'static str),
    /// A configuration value is out of its documented range.
    #[error("invalid env config `{field}` = {value}: {reason}")]
    InvalidConfig {
        /// Field name as in the TOML file.
        field: String,
        /// Its value, printed.
        value: String,
        /// The rule it breaks.
        reason: &'static str,
    },
    /// No valid start/goal pair was found on the terrain.
    #[error("no valid start/goal found after {attempts} attempts: {reason}")]
    NoValidTask {
        /// How many samples were tried.
        attempts: usize,
        /// What kept failing.
        reason: &'static str,
    },
    /// A config file could not be read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// A config file is not valid TOML for an env config.
    #[error("invalid env config {origin}: {message}")]
    ConfigParse {
        /// File or name.
        origin: String,
        /// The parser's message (line and column included).
        message: String,
    },
    /// The env checker found a violation of the Gymnasium contract.
    #[error("env check failed: {0}")]
    Check(String),
}

/// Shorthand for results of this crate.
pub type Result<T> = std::result::Result<T, EnvError>;

impl From<vw_range::RangeError> for EnvError {
    fn from(e: vw_range::RangeError) -> Self {
        Self::InvalidConfig {
            field: e.field,
            value: e.value,
            reason: e.rule.reason(),
        }
    }
}

impl EnvError {
    pub(crate) fn config(
        field: &'static str,
        value: impl std::fmt::Display,
        reason: &'static str,
    ) -> Self {
        Self::InvalidConfig {
            field: field.into(),
            value: value.to_string(),
            reason,
        }
    }
}
