//! The policy of one iteration, frozen before its rollout: the network on the plain
//! device (no autodiff graph), its action standard deviation (`log_std` floored at
//! `ppo.min_log_std`) and the action noise. The rollout samples from it; the advantages
//! take their bootstrap values from its critic.

use burn::tensor::Device;
use rand_chacha::ChaCha8Rng;
use vw_policy::tensors::{tensor2, to_vec};
use vw_policy::{ACT_DIM, ActorCritic};

use crate::error::Result;
use crate::loss::HALF_LN_2PI;

/// The policy a rollout samples from.
pub(super) struct Sampler {
    net: ActorCritic,
    device: Device,
    d: usize,
    /// Action standard deviation per component.
    pub(super) std: Vec<f32>,
    /// `sum(log_std) + ACT_DIM * ln(2 pi) / 2`, the Gaussian log-density's constant.
    pub(super) lp_const: f32,
    /// The action noise (`NOISE_STREAM` of the iteration's seed).
    pub(super) noise: ChaCha8Rng,
}

impl Sampler {
    /// Freezes `net` (moved to the plain `device`) for a rollout of `d`-feature rows.
    pub(super) fn new(
        net: ActorCritic,
        device: Device,
        d: usize,
        min_log_std: f32,
        noise: ChaCha8Rng,
    ) -> Result<Self> {
        let log_std: Vec<f32> = to_vec(net.log_std.val())?
            .into_iter()
            .map(|l| l.max(min_log_std))
            .collect();
        let std = log_std.iter().map(|l| l.exp()).collect();
        let lp_const = log_std.iter().sum::<f32>() + ACT_DIM as f32 * HALF_LN_2PI;
        Ok(Self {
            net,
            device,
            d,
            std,
            lp_const,
            noise,
        })
    }

    /// The actor's means (prior added) and the critic's values for `n` feature rows.
    pub(super) fn means_and_values(
        &self,
        x: &[f32],
        prior: &[f32],
        n: usize,
    ) -> Result<(Vec<f32>, Vec<f32>)> {
        let x = tensor2(x.to_vec(), n, self.d, &self.device);
        let prior = tensor2(prior.to_vec(), n, ACT_DIM, &self.device);
        let mean = to_vec(self.net.actor_mean(x.clone()) + prior)?;
        Ok((mean, to_vec(self.net.value(x))?))
    }

    /// The critic's values for `rows` feature rows.
    pub(super) fn values(&self, x: Vec<f32>, rows: usize) -> Result<Vec<f32>> {
        Ok(to_vec(self.net.value(tensor2(
            x,
            rows,
            self.d,
            &self.device,
        )))?)
    }

    /// Mean action standard deviation (logged).
    pub(super) fn mean_std(&self) -> f32 {
        self.std.iter().sum::<f32>() / self.std.len() as f32
    }
}
