//! The policy's input: `[frozen SWAE latent, heading error, speed]` per observation, then
//! with `ppo.prior_input` the action prior's mean, then with `experimental.tilt_input` the roll and
//! pitch.

use std::sync::Arc;

use vw_env::Observation;
use vw_swae::FrozenEncoder;

use crate::config::{ACT_DIM, PolicyConfig};
use crate::error::{AgentError, Result};

/// Turns observations into feature rows, encoding all crops in one batch.
#[derive(Debug, Clone)]
pub struct FeatureExtractor {
    encoder: Arc<FrozenEncoder>,
    prior_input: bool,
    tilt_input: bool,
}

impl FeatureExtractor {
    /// Features from `encoder`'s latents, followed by the prior's action when
    /// `prior_input` (see [`PolicyConfig::feeds_prior`]), then roll and pitch when
    /// `tilt_input`.
    pub fn new(encoder: Arc<FrozenEncoder>, prior_input: bool, tilt_input: bool) -> Self {
        Self {
            encoder,
            prior_input,
            tilt_input,
        }
    }

    /// The rows a policy's config asks for: the prior's action when it feeds one, the
    /// tilt with `tilt_input`.
    pub fn for_config(encoder: Arc<FrozenEncoder>, config: &PolicyConfig) -> Self {
        Self::new(encoder, config.feeds_prior(), config.tilt_input)
    }

    /// The encoder.
    pub fn encoder(&self) -> &FrozenEncoder {
        &self.encoder
    }

    /// Whether rows end with the prior's action.
    pub fn prior_input(&self) -> bool {
        self.prior_input
    }

    /// Whether rows end with the chassis roll and pitch (`experimental.tilt_input`).
    pub fn tilt_input(&self) -> bool {
        self.tilt_input
    }

    /// Values per row: the latent size + 2 (+ 2 with the prior's action, + 2 with tilt).
    pub fn dim(&self) -> usize {
        self.encoder.latent()
            + 2
            + if self.prior_input { ACT_DIM } else { 0 }
            + if self.tilt_input { 2 } else { 0 }
    }

    /// Feature rows `[obs.len(), dim]`, row-major. `prior` holds the prior's means
    /// `[obs.len(), ACT_DIM]` (`PriorBank::means`), used only with `prior_input`.
    pub fn features(&self, obs: &[Observation], prior: &[f32]) -> Result<Vec<f32>> {
        let n = obs.len();
        let len = self.encoder.crop_len();
        if self.prior_input && prior.len() != n * ACT_DIM {
            return Err(AgentError::InvalidInput(format!(
                "{} prior values for {n} observations, need {}",
                prior.len(),
                n * ACT_DIM
            )));
        }
        let mut crops = Vec::with_capacity(n * len);
        for o in obs {
            if o.crop.len() != len {
                return Err(AgentError::InvalidInput(format!(
                    "a crop of {} values, the encoder takes {len}",
                    o.crop.len()
                )));
            }
            if ![o.heading_error, o.speed, o.roll, o.pitch]
                .iter()
                .all(|v| v.is_finite())
            {
                return Err(AgentError::InvalidInput(format!(
                    "non-finite observation: heading error {}, speed {}, roll {}, pitch {}",
                    o.heading_error, o.speed, o.roll, o.pitch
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
            if self.tilt_input {
                out.push(o.roll);
                out.push(o.pitch);
            }
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn obs(len: usize, roll: f32, pitch: f32) -> Observation {
        Observation {
            heading_error: 0.3,
            speed: 0.5,
            roll,
            pitch,
            crop: vec![0.01; len],
        }
    }

    #[test]
    fn tilt_input_appends_roll_and_pitch_after_the_prior() {
        let encoder = Arc::new(FrozenEncoder::load_bundled(&vw_terrain::asset_dir()).unwrap());
        let d = encoder.latent();
        let len = encoder.crop_len();
        let paper = FeatureExtractor::new(encoder.clone(), true, false);
        let tilted = FeatureExtractor::new(encoder, true, true);
        assert_eq!(tilted.dim(), paper.dim() + 2);
        let o = [obs(len, 0.1, -0.2), obs(len, -0.05, 0.4)];
        let prior = [0.75, 0.0, 0.75, 0.1];
        let a = paper.features(&o, &prior).unwrap();
        let b = tilted.features(&o, &prior).unwrap();
        for i in 0..2 {
            let row = &b[i * tilted.dim()..(i + 1) * tilted.dim()];
            // The same latent, heading, speed and prior as without tilt, then the tilt.
            assert_eq!(
                &row[..paper.dim()],
                &a[i * paper.dim()..(i + 1) * paper.dim()]
            );
            assert_eq!(&row[d + 4..], &[o[i].roll, o[i].pitch]);
        }
        let err = tilted
            .features(&[obs(len, f32::NAN, 0.0)], &prior[..2])
            .unwrap_err();
        assert!(err.to_string().contains("roll NaN"), "{err}");
    }
}
