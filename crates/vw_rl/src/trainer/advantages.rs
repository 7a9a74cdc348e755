//! Step 2 of an iteration, the advantages: GAE over the rollout buffer, bootstrapped past
//! its last step from the critic's values of the environments' current observations
//! (truncated episodes bootstrap from their final observations' values, stored during
//! the rollout; `crate::gae` keeps the three kinds of end apart).

use super::rollout::RolloutBuffer;
use super::sampler::Sampler;
use crate::error::Result;
use crate::gae::{GaeInput, compute_gae};

impl RolloutBuffer {
    /// Advantages and returns `[T * N]` of the rollout (GAE with discount `gamma` and
    /// `lambda`), the critic of `sampler` valuing the observations after its last step.
    pub(super) fn advantages(
        &self,
        sampler: &Sampler,
        gamma: f32,
        lambda: f32,
    ) -> Result<(Vec<f32>, Vec<f32>)> {
        let last_values = sampler.values(self.next_x.clone(), self.num_envs())?;
        Ok(compute_gae(&GaeInput {
            num_envs: self.num_envs(),
            rewards: &self.rewards,
            values: &self.values,
            terminated: &self.terminated,
            truncated: &self.truncated,
            final_values: &self.final_values,
            last_values: &last_values,
            gamma,
            lambda,
        }))
    }
}

/// `1 - Var(returns - values) / Var(returns)` (NaN where the returns are constant).
pub fn explained_variance(values: &[f32], returns: &[f32]) -> f32 {
    let var = |v: &mut dyn Iterator<Item = f32>| {
        let xs: Vec<f64> = v.map(f64::from).collect();
        let mean = xs.iter().sum::<f64>() / xs.len().max(1) as f64;
        xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / xs.len().max(1) as f64
    };
    let vy = var(&mut returns.iter().copied());
    if vy == 0.0 {
        return f32::NAN;
    }
    let vr = var(&mut returns.iter().zip(values).map(|(r, v)| r - v));
    (1.0 - vr / vy) as f32
}
