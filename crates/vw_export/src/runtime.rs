//! Running an exported `policy.onnx` with tract, a pure-Rust ONNX runtime: what the tests
//! hold against the Rust policy, and what a deployment without burn could use.

use std::path::Path;
use std::sync::Arc;

use tract_onnx::prelude::{
    Framework, InferenceModel, InferenceModelExt, IntoRunnable, IntoTValue, Tensor, TractError,
    TypedRunnableModel, tvec,
};
use vw_env::{Action, Observation};

use crate::error::{ExportError, Result};

fn runtime(what: &str, e: &TractError) -> ExportError {
    ExportError::Runtime(format!("{what}: {e:#}"))
}

/// A loaded, optimised `policy.onnx`.
#[derive(Debug, Clone)]
pub struct OnnxPolicy {
    plan: Arc<TypedRunnableModel>,
    crop_size: usize,
    tilt_input: bool,
}

impl OnnxPolicy {
    /// Loads and optimises `path` for crops of side `crop_size` (from `policy.toml`);
    /// `tilt_input` says whether the graph takes roll and pitch.
    pub fn load(path: &Path, crop_size: usize, tilt_input: bool) -> Result<Self> {
        let model = tract_onnx::onnx()
            .model_for_path(path)
            .map_err(|e| runtime(&format!("reading {}", path.display()), &e))?;
        Self::from_model(model, &path.display().to_string(), crop_size, tilt_input)
    }

    /// [`load`](Self::load) from the graph's bytes (an export checks its graph before it
    /// writes it).
    pub fn from_bytes(bytes: &[u8], crop_size: usize, tilt_input: bool) -> Result<Self> {
        let model = tract_onnx::onnx()
            .model_for_read(&mut &bytes[..])
            .map_err(|e| runtime("reading the exported graph", &e))?;
        Self::from_model(model, "the exported graph", crop_size, tilt_input)
    }

    fn from_model(
        model: InferenceModel,
        name: &str,
        crop_size: usize,
        tilt_input: bool,
    ) -> Result<Self> {
        let want = 3 + if tilt_input { 2 } else { 0 };
        let inputs = model.inputs.len();
        if inputs != want {
            return Err(ExportError::Runtime(format!(
                "{name} has {inputs} inputs, a policy {} tilt takes {want}",
                if tilt_input { "with" } else { "without" }
            )));
        }
        let plan = model
            .into_optimized()
            .and_then(|m| m.into_runnable())
            .map_err(|e| runtime("optimising the graph", &e))?;
        Ok(Self {
            plan,
            crop_size,
            tilt_input,
        })
    }

    /// Actions for a batch of observations, one graph run.
    pub fn act(&self, obs: &[Observation]) -> Result<Vec<Action>> {
        let n = obs.len();
        let s = self.crop_size;
        if n == 0 {
            return Ok(Vec::new());
        }
        let mut crops = Vec::with_capacity(n * s * s);
        for o in obs {
            if o.crop.len() != s * s {
                return Err(ExportError::InvalidInput(format!(
                    "a crop of {} values, the graph takes {s} x {s}",
                    o.crop.len()
                )));
            }
            crops.extend_from_slice(&o.crop);
        }
        let column = |f: fn(&Observation) -> f32| -> Result<Tensor> {
            let v: Vec<f32> = obs.iter().map(f).collect();
            Tensor::from_shape(&[n, 1], &v).map_err(|e| runtime("building an input", &e))
        };
        let crop =
            Tensor::from_shape(&[n, s, s], &crops).map_err(|e| runtime("building the crop", &e))?;
        let mut inputs = tvec![
            crop.into_tvalue(),
            column(|o| o.heading_error)?.into_tvalue(),
            column(|o| o.speed)?.into_tvalue(),
        ];
        if self.tilt_input {
            inputs.push(column(|o| o.roll)?.into_tvalue());
            inputs.push(column(|o| o.pitch)?.into_tvalue());
        }
        let out = self
            .plan
            .run(inputs)
            .map_err(|e| runtime("running the graph", &e))?;
        let first = out
            .first()
            .ok_or_else(|| ExportError::Runtime("the graph returned no output".into()))?;
        let values: Vec<f32> = first
            .to_plain_array_view::<f32>()
            .map_err(|e| runtime("reading the action", &e))?
            .iter()
            .copied()
            .collect();
        if values.len() != n * 2 {
            return Err(ExportError::Runtime(format!(
                "{} action values for {n} observations",
                values.len()
            )));
        }
        Ok(values.chunks_exact(2).map(|a| [a[0], a[1]]).collect())
    }
}
