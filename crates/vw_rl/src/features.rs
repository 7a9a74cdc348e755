//! The policy's input: `[frozen SWAE latent, heading error, speed]` per observation.

use std::sync::Arc;

use vw_env::Observation;
use vw_learn::FrozenEncoder;

use crate::error::{Result, RlError};

/// Turns observations into feature rows, encoding all crops in one batch.
#[derive(Debug, Clone)]
pub struct FeatureExtractor {
    encoder: Arc<FrozenEncoder>,
}

impl FeatureExtractor {
    /// Features from `encoder`'s latents.
    pub fn new(encoder: Arc<FrozenEncoder>) -> Self {
        Self { encoder }
    }

    /// The encoder.
    pub fn encoder(&self) -> &FrozenEncoder {
        &self.encoder
    }

    /// Values per row: the latent size + 2.
    pub fn dim(&self) -> usize {
        self.encoder.latent() + 2
    }

    /// Feature rows `[obs.len(), dim]`, row-major.
    pub fn features(&self, obs: &[Observation]) -> Result<Vec<f32>> {
        let n = obs.len();
        let len = self.encoder.crop_len();
        let mut crops = Vec::with_capacity(n * len);
        for o in obs {
            if o.crop.len() != len {
                return Err(RlError::InvalidInput(format!(
                    "a crop of {} values, the encoder takes {len}",
                    o.crop.len()
                )));
            }
            if !(o.heading_error.is_finite() && o.speed.is_finite()) {
                return Err(RlError::InvalidInput(format!(
                    "non-finite observation: heading error {}, speed {}",
                    o.heading_error, o.speed
                )));
            }
            crops.extend_from_slice(&o.crop);
        }
        let d = self.encoder.latent();
        let latents = self.encoder.encode_batch(&crops, n)?;
        let mut out = Vec::with_capacity(n * (d + 2));
        for (o, z) in obs.iter().zip(latents.chunks_exact(d)) {
            out.extend_from_slice(z);
            out.push(o.heading_error);
            out.push(o.speed);
        }
        Ok(out)
    }
}
