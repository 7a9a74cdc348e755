//! `policy.toml`: what a runtime needs besides the graph to feed it and to turn its
//! output into commands: the crop's shape, the off-map value, the action scale, the
//! vehicle's speed and steering ranges, the control period and where the file came from.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{ExportError, Result};

/// Format tag of `policy.toml`.
pub const FORMAT: &str = "vertiwheel-onnx-policy";
/// Version of `policy.toml` this build writes and reads.
pub const VERSION: u32 = 1;

/// The elevation crop the graph's `crop` input takes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CropParams {
    /// Cells per side (`crop` is `[N, size, size]`).
    pub size: usize,
    /// Cell spacing (m).
    pub cell_size_m: f32,
    /// Absolute height (m) a cell off the map reads as, before it is made relative to
    /// the ground under the vehicle like every cell; `None`: the nearest edge's height.
    pub off_map_height_m: Option<f32>,
    /// How cells are laid out (text for people).
    pub layout: String,
}

/// The graph's `action` output.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActionParams {
    /// The actor's output is clipped to `[-1, 1]`, multiplied by this and `offset` added
    /// (already inside the graph), so `action[i]` lies in
    /// `[offset[i] - scale[i], offset[i] + scale[i]]`.
    pub scale: [f32; 2],
    /// Added after the scale: zero but for a speed output that is not symmetric
    /// (`ppo.speed_output = "forward"`, speed in `[0, 2 * scale[0]]`; `"cruise"`, speed
    /// in `0.3 -+ scale[0]`). Absent in files written before it: zero.
    #[serde(default)]
    pub offset: [f32; 2],
    /// Top forward speed (m/s) a normalised speed of +1 commands.
    pub max_speed_forward_m_s: f32,
    /// Top reverse speed (m/s) a normalised speed of -1 commands.
    pub max_speed_reverse_m_s: f32,
    /// Steering angle (deg) a normalised steering of +1 (left) commands.
    pub max_steering_deg: f32,
    /// Seconds between decisions the policy was trained at.
    pub control_period_s: f32,
}

/// Where the graph came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SourceParams {
    /// The policy directory exported.
    pub policy_dir: String,
    /// FNV-1a 64 of the policy's `model.bpk`.
    pub model_fnv1a64: String,
    /// FNV-1a 64 of the SWAE encoder weights inside the graph.
    pub encoder_fnv1a64: String,
}

/// The whole of `policy.toml`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DeployParams {
    /// Always [`FORMAT`].
    pub format: String,
    /// [`VERSION`].
    pub version: u32,
    /// The ONNX file beside it.
    pub onnx_file: String,
    /// The graph's inputs, in order.
    pub inputs: Vec<String>,
    /// The graph's output.
    pub output: String,
    /// The crop input.
    pub crop: CropParams,
    /// The action output.
    pub action: ActionParams,
    /// Provenance.
    pub source: SourceParams,
}

impl DeployParams {
    /// Reads and checks `path`.
    pub fn read(path: &Path) -> Result<Self> {
        let text =
            std::fs::read_to_string(path).map_err(|e| ExportError::io("reading", path, e))?;
        let bad = |reason: String| ExportError::BadParams {
            path: path.to_path_buf(),
            reason,
        };
        let p: Self = toml::from_str(&text).map_err(|e| bad(e.to_string()))?;
        if p.format != FORMAT || p.version != VERSION {
            return Err(bad(format!(
                "format `{}` version {}, this build reads `{FORMAT}` version {VERSION}",
                p.format, p.version
            )));
        }
        p.validate().map_err(bad)?;
        Ok(p)
    }

    /// Checks every range; the reason names the field.
    pub fn validate(&self) -> std::result::Result<(), String> {
        let positive = |v: f32| v.is_finite() && v > 0.0;
        if self.crop.size < 2 || !positive(self.crop.cell_size_m) {
            return Err(format!(
                "crop.size {} / crop.cell_size_m {}: need >= 2 cells and a finite spacing > 0",
                self.crop.size, self.crop.cell_size_m
            ));
        }
        if self.crop.off_map_height_m.is_some_and(|h| !h.is_finite()) {
            return Err("crop.off_map_height_m must be finite".into());
        }
        if !self.action.scale.iter().all(|&s| positive(s) && s <= 1.0) {
            return Err(format!(
                "action.scale {:?}: each in (0, 1]",
                self.action.scale
            ));
        }
        let a = &self.action;
        if ![
            a.max_speed_forward_m_s,
            a.max_speed_reverse_m_s,
            a.max_steering_deg,
            a.control_period_s,
        ]
        .into_iter()
        .all(positive)
        {
            return Err("action: speeds, steering angle and period must be finite and > 0".into());
        }
        Ok(())
    }

    /// Writes it as TOML to `path` (atomically).
    pub fn write(&self, path: &Path) -> Result<()> {
        let text = toml::to_string_pretty(self)
            .map_err(|e| ExportError::Weights(format!("cannot serialise policy.toml: {e}")))?;
        crate::export::write_atomic(path, text.as_bytes())
    }
}
