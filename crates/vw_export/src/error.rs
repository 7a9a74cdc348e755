//! Errors of exporting a policy to ONNX and of running the exported file.

use std::path::PathBuf;

/// What can go wrong while exporting or running an exported policy.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// The policy directory could not be loaded (missing, truncated, corrupted).
    #[error("cannot load the policy: {0}")]
    Policy(#[from] vw_policy::AgentError),
    /// The encoder checkpoint could not be loaded.
    #[error("cannot load the encoder: {0}")]
    Encoder(#[from] vw_swae::SwaeError),
    /// The policy's environment settings (crop, vehicle) could not be read.
    #[error("cannot read the policy's environment settings: {0}")]
    Env(#[from] vw_env::EnvError),
    /// The policy adds its network's output to a controller with state of its own
    /// (the residual policy): a single stateless graph cannot hold it.
    #[error(
        "{} is a residual policy over the `{prior}` controller, which keeps state between \
         steps (stuck timers, a recovery manoeuvre) and is not a network: the ONNX file \
         would hold only the correction, not the policy. Export an end-to-end (`rl`) policy",
        dir.display()
    )]
    StatefulPrior {
        /// The policy directory.
        dir: PathBuf,
        /// The prior's name in the config.
        prior: String,
    },
    /// The policy's parts do not fit together (sizes, layer kinds).
    #[error("cannot export the weights: {0}")]
    Weights(String),
    /// Reading or writing a file failed.
    #[error("{action} {}: {source}", path.display())]
    Io {
        /// What was being done.
        action: &'static str,
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// `policy.toml` is missing a field or out of range.
    #[error("bad deployment parameters {}: {reason}", path.display())]
    BadParams {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// The ONNX runtime (tract) could not load or run the file.
    #[error("ONNX runtime: {0}")]
    Runtime(String),
    /// Bad input to a call (wrong lengths, NaN).
    #[error("invalid input: {0}")]
    InvalidInput(String),
    /// The written file does not reproduce the policy it was exported from.
    #[error(
        "the exported graph disagrees with the Rust policy: {worst} on observation {index} \
         (tolerance {tolerance})"
    )]
    Mismatch {
        /// Largest absolute difference of an action component.
        worst: f32,
        /// The observation it occurred on.
        index: usize,
        /// The tolerance.
        tolerance: f32,
    },
}

impl ExportError {
    /// An [`ExportError::Io`] error.
    pub fn io(action: &'static str, path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::Io {
            action,
            path: path.into(),
            source,
        }
    }
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, ExportError>;
