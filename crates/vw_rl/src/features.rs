//! The policy's input: `[frozen SWAE latent, heading error, speed]` per observation, and,
//! with `ppo.prior_input`, the action prior's mean after them.

use std::sync::Arc;

use vw_env::Observation;
use vw_learn::FrozenEncoder;

use crate::error::{Result, RlError};
use crate::trainer::ACT_DIM;

/// Turns observations into feature rows, encoding all crops in one batch.
#[derive(Debug, Clone)]
pub struct FeatureExtractor {
    encoder: Arc<FrozenEncoder>,
    prior_input: bool,
}

impl FeatureExtractor {
    /// Features from `encoder`'s latents, followed by the prior's action when
    /// `prior_input` (see `PpoConfig::feeds_prior`).
    pub fn new(encoder: Arc<FrozenEncoder>, prior_input: bool) -> Self {
        Self {
            encoder,
            prior_input,
        }
    }

    /// The encoder.
    pub fn encoder(&self) -> &FrozenEncoder {
        &self.encoder
    }

    /// Whether rows end with the prior's action.
    pub fn prior_input(&self) -> bool {
        self.prior_input
    }

    /// Values per row: the latent size + 2 (+ 2 with the prior's action).
    pub fn dim(&self) -> usize {
        self.encoder.latent() + 2 + if self.prior_input { ACT_DIM } else { 0 }
    }

    /// Feature rows `[obs.len(), dim]`, row-major. `prior` holds the prior's means
    /// `[obs.len(), ACT_DIM]` (`PriorBank::means`), used only with `prior_input`.
    pub fn features(&self, obs: &[Observation], prior: &[f32]) -> Result<Vec<f32>> {
        let n = obs.len();
        let len = self.encoder.crop_len();
        if self.prior_input && prior.len() != n * ACT_DIM {
            return Err(RlError::InvalidInput(format!(
                "{} prior values for {n} observations, need {}",
                prior.len(),
                n * ACT_DIM
            )));
        }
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
        let mut out = Vec::with_capacity(n * self.dim());
        for (i, (o, z)) in obs.iter().zip(latents.chunks_exact(d)).enumerate() {
            out.extend_from_slice(z);
            out.push(o.heading_error);
            out.push(o.speed);
            if self.prior_input {
                out.extend_from_slice(&prior[i * ACT_DIM..(i + 1) * ACT_DIM]);
            }
        }
        Ok(out)
    }
}
