//! The plotting error type.

use std::path::PathBuf;

/// What can go wrong while drawing or writing a figure.
#[derive(Debug, thiserror::Error)]
pub enum VizError {
    /// The drawing backend failed (an internal plotters error, stringified).
    #[error("drawing failed: {0}")]
    Draw(String),
    /// The PNG could not be written.
    #[error("cannot write figure {path}: {source}")]
    Write {
        /// The destination.
        path: PathBuf,
        /// The encoder's complaint.
        source: image::ImageError,
    },
    /// The figure was asked to be drawn at an unusable size.
    #[error("invalid figure size {0} x {1} px")]
    Size(u32, u32),
}

impl VizError {
    pub(crate) fn draw(e: impl std::fmt::Display) -> Self {
        Self::Draw(e.to_string())
    }
}
