//! Errors of the learning stack.

use std::path::PathBuf;

/// Result alias for `vw_swae`.
pub type Result<T> = std::result::Result<T, SwaeError>;

/// Everything that can go wrong while building data sets, training, saving or loading.
#[derive(Debug, thiserror::Error)]
pub enum SwaeError {
    /// A configuration value is out of range or not finite.
    #[error("invalid config value `{field}` = {value}: {reason}")]
    InvalidConfig {
        /// Dotted field name.
        field: String,
        /// The offending value, formatted.
        value: String,
        /// What is required.
        reason: String,
    },
    /// A config file could not be parsed.
    #[error("cannot parse config {origin}: {source}")]
    ConfigParse {
        /// Where the text came from.
        origin: String,
        /// The TOML error.
        #[source]
        source: Box<toml::de::Error>,
    },
    /// A config could not be serialised.
    #[error("cannot serialise {what}: {source}")]
    Serialize {
        /// What was being written.
        what: String,
        /// The TOML error.
        #[source]
        source: toml::ser::Error,
    },
    /// A file could not be read or written.
    #[error("{action} {path}: {source}")]
    Io {
        /// "reading", "writing", ...
        action: &'static str,
        /// The file.
        path: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// A crop data set file is malformed, truncated or corrupted.
    #[error("bad crop data set {path}: {reason}")]
    BadDataset {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// A checkpoint is malformed, corrupted or does not match the model it is loaded into.
    #[error("bad checkpoint {path}: {reason}")]
    BadCheckpoint {
        /// The checkpoint file or directory.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// Input of the wrong shape or with non-finite values.
    #[error("invalid input: {0}")]
    InvalidInput(String),
    /// Terrain could not be built or sampled.
    #[error("terrain: {0}")]
    Terrain(#[from] vw_terrain::TerrainError),
    /// Training diverged or produced non-finite numbers.
    #[error("training failed: {0}")]
    Training(String),
    /// A tensor could not be read back from the device.
    #[error("tensor read-back failed: {0}")]
    Tensor(String),
}

impl From<vw_range::RangeError> for SwaeError {
    fn from(e: vw_range::RangeError) -> Self {
        Self::invalid(e.field, e.value, e.rule.reason())
    }
}

impl SwaeError {
    /// Shorthand for [`SwaeError::InvalidConfig`].
    pub fn invalid(
        field: impl Into<String>,
        value: impl std::fmt::Display,
        reason: impl Into<String>,
    ) -> Self {
        Self::InvalidConfig {
            field: field.into(),
            value: value.to_string(),
            reason: reason.into(),
        }
    }

    pub(crate) fn io(
        action: &'static str,
        path: impl Into<PathBuf>,
        source: std::io::Error,
    ) -> Self {
        Self::Io {
            action,
            path: path.into(),
            source,
        }
    }
}
