//! A trained Vertiwheel policy as one ONNX graph, for runtimes outside this repository
//! (ONNX Runtime on the robot's Jetson, tract, anything that reads ONNX opset 13).
//!
//! `export_policy` writes `policy.onnx` (the SWAE encoder, the latent standardisation,
//! the observation normaliser and the actor's mean, clipped and scaled: exactly what
//! `vw_policy::Agent` computes for an end-to-end policy) and `policy.toml` (the crop's
//! shape, the off-map value, the action scale, the vehicle's ranges). The graph is built
//! from ONNX's protobuf types as tract generates them from `onnx.proto` ([`onnx`]), from
//! weights read out of the burn modules ([`weights`]), node by node ([`graph`]).
//! [`runtime`] runs the written file with tract; the export checks it against the Rust
//! policy before it returns.
//!
//! A residual policy (`rl_residual`) adds its network's output to a planner with state
//! of its own; it is refused ([`ExportError::StatefulPrior`]), not exported in part.

mod error;
pub mod export;
pub mod graph;
pub mod onnx;
pub mod params;
pub mod runtime;
pub mod weights;

pub use error::{ExportError, Result};
pub use export::{
    Check, Exported, ONNX_FILE, PARAMS_FILE, TOLERANCE, export_checked, export_policy,
};
pub use graph::PolicyGraph;
pub use params::DeployParams;
pub use runtime::OnnxPolicy;
