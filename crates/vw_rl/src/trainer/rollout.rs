//! The rollout: `num_steps` steps of every environment with the current policy, on the
//! plain device (no autodiff graph), stored `T x N` row-major for GAE and the update.

use burn::tensor::Device;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use vw_env::Action;
use vw_policy::tensors::{tensor2, to_vec};
use vw_policy::{ACT_DIM, ActorCritic};

use super::Trainer;
use super::action_stats::ActionStats;
use super::episodes::EpisodeTally;
use crate::error::Result;
use crate::loss::HALF_LN_2PI;
use crate::noise::ar1_step;

/// One rollout, `T x N` row-major.
pub(super) struct Rollout {
    pub(super) obs: Vec<f32>,
    pub(super) actions: Vec<f32>,
    /// Prior action means `[T * N, ACT_DIM]`, added to the actor's output.
    pub(super) priors: Vec<f32>,
    pub(super) log_probs: Vec<f32>,
    pub(super) rewards: Vec<f32>,
    pub(super) values: Vec<f32>,
    pub(super) terminated: Vec<bool>,
    pub(super) truncated: Vec<bool>,
    /// `V(final observation)` of the episodes truncated at each step, 0 elsewhere.
    pub(super) final_values: Vec<f32>,
}

impl Rollout {
    /// Empty buffers for `rows` steps of `d` features.
    fn with_capacity(rows: usize, d: usize) -> Self {
        Self {
            obs: Vec::with_capacity(rows * d),
            actions: Vec::with_capacity(rows * ACT_DIM),
            priors: Vec::with_capacity(rows * ACT_DIM),
            log_probs: Vec::with_capacity(rows),
            rewards: Vec::with_capacity(rows),
            values: Vec::with_capacity(rows),
            terminated: Vec::with_capacity(rows),
            truncated: Vec::with_capacity(rows),
            final_values: Vec::with_capacity(rows),
        }
    }
}

/// The policy a rollout samples from: the network frozen for the iteration, its action
/// standard deviation (`log_std` floored at `ppo.min_log_std`) and the action noise.
pub(super) struct Sampler {
    net: ActorCritic,
    device: Device,
    d: usize,
    pub(super) std: Vec<f32>,
    /// `sum(log_std) + ACT_DIM * ln(2 pi) / 2`, the Gaussian log-density's constant.
    lp_const: f32,
    noise: ChaCha8Rng,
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
    fn means_and_values(&self, x: &[f32], prior: &[f32], n: usize) -> Result<(Vec<f32>, Vec<f32>)> {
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

impl Trainer {
    /// Drives `ppo.num_steps` steps of every environment; returns the rollout, how the
    /// episodes that ended went, and what the actions were made of.
    pub(super) fn rollout(
        &mut self,
        sampler: &mut Sampler,
    ) -> Result<(Rollout, EpisodeTally, ActionStats)> {
        let (n, steps) = (self.config.ppo.num_envs, self.config.ppo.num_steps);
        let mut ro = Rollout::with_capacity(steps * n, self.features.dim());
        let mut tally = EpisodeTally::default();
        let mut action_stats = ActionStats::default();
        for _ in 0..steps {
            self.rollout_step(sampler, &mut ro, &mut tally, &mut action_stats)?;
        }
        Ok((ro, tally, action_stats))
    }

    /// One step of every environment: sample, step, close finished episodes, bootstrap
    /// the truncated ones, scale the rewards, observe the next step.
    fn rollout_step(
        &mut self,
        sampler: &mut Sampler,
        ro: &mut Rollout,
        tally: &mut EpisodeTally,
        action_stats: &mut ActionStats,
    ) -> Result<()> {
        let n = self.config.ppo.num_envs;
        let (mean, values) = sampler.means_and_values(&self.next_x, &self.next_prior, n)?;
        let actions = self.sample_actions(sampler, &mean, ro);
        let sampled = &ro.actions[ro.actions.len() - n * ACT_DIM..];
        action_stats.record(&mean, &self.next_prior, sampled, self.priors.in_recovery());
        ro.obs.extend_from_slice(&self.next_x);
        ro.priors.extend_from_slice(&self.next_prior);
        ro.values.extend_from_slice(&values);

        let step = self.envs.vec_mut().step(&actions)?;
        let mut rewards = step.rewards.clone();
        let done: Vec<bool> = step
            .terminated
            .iter()
            .zip(&step.truncated)
            .map(|(a, b)| *a || *b)
            .collect();
        self.end_episodes(&step.rewards, &done, &step.infos, tally);
        let final_values = self.final_values(sampler, &step.truncated, &step.final_obs)?;
        if self.config.ppo.norm_reward {
            let clip = self.config.ppo.reward_clip;
            self.state.reward_scaler.scale(&mut rewards, &done, clip);
        }
        ro.rewards.extend_from_slice(&rewards);
        ro.terminated.extend_from_slice(&step.terminated);
        ro.truncated.extend_from_slice(&step.truncated);
        ro.final_values.extend_from_slice(&final_values);
        // A finished episode's slot now holds the next episode's first observation.
        for (i, &d) in done.iter().enumerate() {
            if d {
                self.priors.reset(i);
            }
        }
        let prior = self.priors.means(&step.obs)?;
        self.next_x = self.observe(&step.obs, &prior, true)?;
        self.next_prior = prior;
        Ok(())
    }

    /// Samples one action per environment around `mean` (`[n, ACT_DIM]`), with the
    /// (optionally AR(1)-correlated) exploration noise; stores the unclipped samples and
    /// their log-probabilities in `ro` and returns the environment's (scaled) actions.
    fn sample_actions(
        &mut self,
        sampler: &mut Sampler,
        mean: &[f32],
        ro: &mut Rollout,
    ) -> Vec<Action> {
        let p = &self.config.ppo;
        let map = p.action_map();
        let mut actions: Vec<Action> = Vec::with_capacity(p.num_envs);
        for (m, last) in mean.chunks_exact(ACT_DIM).zip(&mut self.noise_state) {
            let mut a = [0.0f32; ACT_DIM];
            let mut e = [0.0f32; ACT_DIM];
            let mut lp = -sampler.lp_const;
            for k in 0..ACT_DIM {
                let xi: f32 = StandardNormal.sample(&mut sampler.noise);
                let eps = ar1_step(last.map(|prev| prev[k]), xi, p.noise_correlation);
                e[k] = eps;
                a[k] = m[k] + sampler.std[k] * eps;
                lp -= 0.5 * eps * eps;
            }
            *last = Some(e);
            // The unclipped sample is what the log-probability refers to.
            ro.actions.extend_from_slice(&a);
            ro.log_probs.push(lp);
            actions.push(map.to_env(a));
        }
        actions
    }
}
