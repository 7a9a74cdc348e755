//! The terrain crate's error type.

use std::path::PathBuf;

/// Everything that can go wrong while building, loading or saving terrain.
///
/// Every variant names the offending input so that a user can fix it without a debugger.
#[derive(Debug, thiserror::Error)]
pub enum TerrainError {
    /// A file could not be read or written.
    #[error("cannot access {path}: {source}")]
    Io {
        /// The file in question.
        path: PathBuf,
        /// The underlying OS error.
        source: std::io::Error,
    },
    /// The bytes are not a decodable BMP/PNG image (unknown format, truncated, corrupt).
    #[error("cannot decode image {origin}: {source}")]
    Decode {
        /// Where the bytes came from (a path, or `<memory>`).
        origin: String,
        /// The decoder's complaint.
        source: image::ImageError,
    },
    /// An image could not be encoded.
    #[error("cannot encode image {path}: {source}")]
    Encode {
        /// The destination file.
        path: PathBuf,
        /// The encoder's complaint.
        source: image::ImageError,
    },
    /// The file extension does not name a format we write.
    #[error("unsupported output format for {path}: use .bmp (8-bit) or .png (8/16-bit)")]
    UnsupportedFormat {
        /// The destination file.
        path: PathBuf,
    },
    /// A grid needs at least 2 x 2 samples to define a surface.
    #[error("heightmap grid {nx} x {ny} is too small: at least 2 x 2 samples are needed")]
    GridTooSmall {
        /// Samples along x.
        nx: usize,
        /// Samples along y.
        ny: usize,
    },
    /// The number of heights does not match the grid size.
    #[error("heightmap data has {len} values but the grid {nx} x {ny} needs {expected}")]
    SizeMismatch {
        /// Samples along x.
        nx: usize,
        /// Samples along y.
        ny: usize,
        /// `nx * ny`.
        expected: usize,
        /// The length actually given.
        len: usize,
    },
    /// Extents must be finite and strictly positive.
    #[error("invalid extent {x} m x {y} m: both must be finite and > 0")]
    InvalidExtent {
        /// Extent along x, in metres.
        x: f32,
        /// Extent along y, in metres.
        y: f32,
    },
    /// A height range must be finite with `min < max`.
    #[error("invalid height range [{min}, {max}] m: both must be finite with min < max")]
    InvalidHeightRange {
        /// Lower bound, in metres.
        min: f32,
        /// Upper bound, in metres.
        max: f32,
    },
    /// A height is NaN or infinite.
    #[error("height at grid cell ({ix}, {iy}) is not finite ({value})")]
    NonFiniteHeight {
        /// Column.
        ix: usize,
        /// Row.
        iy: usize,
        /// The bad value.
        value: f32,
    },
    /// Two maps that must share a grid do not.
    #[error("grids differ: {a} vs {b}")]
    GridMismatch {
        /// Description of the first grid.
        a: String,
        /// Description of the second grid.
        b: String,
    },
    /// A configuration value is out of its documented range.
    #[error("invalid parameter `{name}` = {value}: {reason}")]
    InvalidParameter {
        /// The parameter's name as it appears in the config file.
        name: String,
        /// Its value, printed.
        value: String,
        /// The rule it breaks.
        reason: &'static str,
    },
    /// A scan holds no recognisable rock field.
    #[error("no rock field found in scan {origin}: {reason}")]
    NoRockField {
        /// The scan.
        origin: String,
        /// Why detection failed.
        reason: String,
    },
    /// A scan file is not in the format its config describes (size, pixel depth), or
    /// holds no data at all.
    #[error("scan {origin} is not a usable scan: {reason}")]
    ScanFormat {
        /// The scan.
        origin: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A preset file is not valid TOML for a terrain preset.
    #[error("invalid preset {origin}: {source}")]
    PresetParse {
        /// The preset's name or path.
        origin: String,
        /// The parser's complaint (with line and column).
        source: Box<toml::de::Error>,
    },
    /// A preset could not be serialised.
    #[error("cannot serialise preset: {0}")]
    PresetSerialize(#[from] toml::ser::Error),
    /// No built-in preset has this name.
    #[error("unknown terrain preset `{name}`; built-in presets: {known}")]
    UnknownPreset {
        /// The name asked for.
        name: String,
        /// Comma-separated list of the names that exist.
        known: String,
    },
}

/// Shorthand for results of this crate.
pub type Result<T> = std::result::Result<T, TerrainError>;

impl From<vw_range::RangeError> for TerrainError {
    fn from(e: vw_range::RangeError) -> Self {
        Self::InvalidParameter {
            name: e.field,
            value: e.value,
            reason: e.rule.reason(),
        }
    }
}

impl TerrainError {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::Io {
            path: path.into(),
            source,
        }
    }

    pub(crate) fn invalid(
        name: &'static str,
        value: impl std::fmt::Display,
        reason: &'static str,
    ) -> Self {
        Self::InvalidParameter {
            name: name.into(),
            value: value.to_string(),
            reason,
        }
    }
}
