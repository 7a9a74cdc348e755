//! Bootstrap values for GAE: `V(final observation)` of the episodes truncated by the time
//! limit or by a physics fault (the environment hands back the last valid observation),
//! `V(next observation)` after the rollout's last step, then the advantages.

use vw_env::Observation;

use super::Trainer;
use super::rollout::{Rollout, Sampler};
use crate::error::{Result, RlError};
use crate::gae::{GaeInput, compute_gae};

impl Trainer {
    /// The value of each truncated episode's final observation (0 for the others).
    pub(super) fn final_values(
        &mut self,
        sampler: &Sampler,
        truncated: &[bool],
        final_obs: &[Option<Observation>],
    ) -> Result<Vec<f32>> {
        let mut final_values = vec![0.0f32; truncated.len()];
        let trunc: Vec<usize> = (0..truncated.len()).filter(|&i| truncated[i]).collect();
        if trunc.is_empty() {
            return Ok(final_values);
        }
        let finals: Vec<Observation> = trunc.iter().filter_map(|&i| final_obs[i].clone()).collect();
        if finals.len() != trunc.len() {
            return Err(RlError::Training(format!(
                "{} truncated episodes but {} final observations to bootstrap from",
                trunc.len(),
                finals.len()
            )));
        }
        // The ending episode's prior steps once more (its slot is reset after).
        let fp = if self.features.prior_input() {
            self.priors.means_at(&trunc, &finals)?
        } else {
            Vec::new()
        };
        let fx = self.observe(&finals, &fp, false)?;
        let fv = sampler.values(fx, finals.len())?;
        for (&i, v) in trunc.iter().zip(fv) {
            final_values[i] = v;
        }
        Ok(final_values)
    }

    /// Advantages and returns of `ro` (GAE), bootstrapped past its last step from the
    /// environments' current observations.
    pub(super) fn advantages(
        &self,
        sampler: &Sampler,
        ro: &Rollout,
    ) -> Result<(Vec<f32>, Vec<f32>)> {
        let p = &self.config.ppo;
        let last_values = sampler.values(self.next_x.clone(), p.num_envs)?;
        Ok(compute_gae(&GaeInput {
            num_envs: p.num_envs,
            rewards: &ro.rewards,
            values: &ro.values,
            terminated: &ro.terminated,
            truncated: &ro.truncated,
            final_values: &ro.final_values,
            last_values: &last_values,
            gamma: p.gamma,
            lambda: p.gae_lambda,
        }))
    }
}
