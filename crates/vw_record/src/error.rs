//! The recording crate's error type.

use std::path::PathBuf;

/// What can go wrong while recording an episode or writing training curves.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// JSON (de)serialisation failed.
    #[error("json: {0}")]
    Json(#[from] serde_json::Error),
    /// An episode file is not one (bad magic, version, header or array sizes).
    #[error("{path} is not a valid episode file: {reason}")]
    BadEpisode {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// An episode has nothing to record (no frame).
    #[error("episode has no frames")]
    Empty,
    /// The simulator could not report the vehicle's bodies.
    #[error("simulator: {0}")]
    Sim(#[from] vw_sim::SimError),
    /// The GIF could not be drawn or encoded.
    #[error("gif: {0}")]
    Viz(#[from] vw_viz::VizError),
    /// The Python converter to .rrd failed or is not installed.
    #[error("{0}")]
    Converter(String),
    /// A TensorBoard event file is malformed.
    #[error("{path}: bad event record at byte {offset}: {reason}")]
    BadEvents {
        /// The file.
        path: PathBuf,
        /// Byte offset of the record.
        offset: u64,
        /// What is wrong.
        reason: String,
    },
}

/// Shorthand for results of this crate.
pub type Result<T> = std::result::Result<T, RecordError>;

pub(crate) fn io_err(path: &std::path::Path) -> impl FnOnce(std::io::Error) -> RecordError + '_ {
    move |source| RecordError::Io {
        path: path.to_path_buf(),
        source,
    }
}
