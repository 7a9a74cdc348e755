//! The simulator's error type.

use std::path::PathBuf;

use crate::fault::SimFault;

/// Result alias for the simulator.
pub type Result<T, E = SimError> = std::result::Result<T, E>;

/// Everything that can go wrong in the simulator. Every variant names its input.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// A file could not be read or written.
    #[error("cannot access {path}: {source}")]
    Io {
        /// The file in question.
        path: PathBuf,
        /// The underlying OS error.
        source: std::io::Error,
    },
    /// A vehicle model file is not valid TOML or does not have the model's fields.
    #[error("cannot parse vehicle model {origin}: {message}")]
    ModelParse {
        /// Where the text came from.
        origin: String,
        /// The parser's complaint.
        message: String,
    },
    /// A vehicle model number is out of range (NaN, negative mass, ...).
    #[error("invalid vehicle model {origin}: {field} = {value}: {reason}")]
    InvalidModel {
        /// Where the model came from.
        origin: String,
        /// Dotted field name, e.g. `suspension.stiffness`.
        field: String,
        /// The offending value.
        value: f32,
        /// What it must be.
        reason: String,
    },
    /// A simulator configuration value is out of range.
    #[error("invalid simulator config: {field} = {value}: {reason}")]
    InvalidConfig {
        /// Field name, e.g. `physics_dt`.
        field: String,
        /// The offending value, printed.
        value: String,
        /// What it must be.
        reason: String,
    },
    /// A drive command is not a finite number.
    #[error("invalid drive command: {field} = {value} (must be finite)")]
    InvalidCommand {
        /// `speed` or `steering`.
        field: &'static str,
        /// The offending value.
        value: f32,
    },
    /// A spawn pose is off the terrain or not finite.
    #[error("invalid spawn pose ({x}, {y}, yaw {yaw}): {reason}")]
    InvalidSpawn {
        /// x (m).
        x: f32,
        /// y (m).
        y: f32,
        /// Heading (rad).
        yaw: f32,
        /// Why.
        reason: String,
    },
    /// The simulator was stepped or queried before [`crate::Simulator::spawn`].
    #[error("no vehicle yet: call Simulator::spawn first")]
    NotSpawned,
    /// A command script could not be parsed.
    #[error("command script {origin}, line {line}: {message}")]
    Script {
        /// Where the script came from.
        origin: String,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// The terrain could not be turned into a collider.
    #[error("terrain: {0}")]
    Terrain(String),
    /// The physics state blew up; the episode is over (see [`SimFault`]).
    #[error("physics fault: {0}")]
    Fault(SimFault),
}

impl From<vw_range::RangeError> for SimError {
    fn from(e: vw_range::RangeError) -> Self {
        Self::InvalidConfig {
            field: e.field,
            value: e.value,
            reason: e.rule.reason().into(),
        }
    }
}
