//! Step 1 of an iteration, the rollout: `ppo.num_steps` steps of every environment with
//! the frozen policy ([`Sampler`]), stored `T x N` row-major in the [`RolloutBuffer`].
//! On the way: the episodes that end are booked (`rollout/episodes.rs`), the truncated
//! ones get the value of their final observation for GAE, and the actions' make-up is
//! tallied for the log (`rollout/action_stats.rs`).

use rand_distr::{Distribution, StandardNormal};
use vw_env::{Action, Observation};
use vw_policy::{ACT_DIM, ActionMap};

use super::Trainer;
use super::sampler::Sampler;
use crate::error::{Result, RlError};
use crate::noise::ar1_step;

mod action_stats;
mod episodes;

pub(super) use action_stats::{ActionMeans, ActionStats};
pub(super) use episodes::EpisodeTally;

/// One rollout's rows, `T x N` row-major, and what carries from one rollout to the next
/// (the environments' current features, the running episodes, the noise state).
pub(super) struct RolloutBuffer {
    /// Normalised features `[T * N, d]`.
    pub(super) obs: Vec<f32>,
    /// Unclipped sampled actions `[T * N, ACT_DIM]` (policy units).
    pub(super) actions: Vec<f32>,
    /// Prior action means `[T * N, ACT_DIM]`, added to the actor's output.
    pub(super) priors: Vec<f32>,
    /// Log-probabilities of the actions `[T * N]`.
    pub(super) log_probs: Vec<f32>,
    /// Rewards, scaled with `ppo.norm_reward` `[T * N]`.
    pub(super) rewards: Vec<f32>,
    /// Critic values `[T * N]`.
    pub(super) values: Vec<f32>,
    /// Episode ended by the task (goal, rollover, off the map) `[T * N]`.
    pub(super) terminated: Vec<bool>,
    /// Episode cut by the time limit or a physics fault `[T * N]`.
    pub(super) truncated: Vec<bool>,
    /// `V(final observation)` of the episodes truncated at each step, 0 elsewhere `[T * N]`.
    pub(super) final_values: Vec<f32>,
    /// Normalised features of the environments' current observations `[N, d]`.
    pub(super) next_x: Vec<f32>,
    /// Prior action means of the current observations `[N, ACT_DIM]`.
    pub(super) next_prior: Vec<f32>,
    /// Raw return so far of each running episode `[N]`.
    pub(super) ep_return: Vec<f32>,
    /// Length so far (control steps) of each running episode `[N]`.
    pub(super) ep_len: Vec<usize>,
    /// Exploration noise of the last step `[N, ACT_DIM]` (`ppo.noise_correlation`),
    /// `None` for an environment whose episode just started.
    pub(super) noise_state: Vec<Option<[f32; ACT_DIM]>>,
}

impl RolloutBuffer {
    /// Empty buffers for `steps` steps of `n` environments with `d` features.
    pub(super) fn new(n: usize, steps: usize, d: usize) -> Self {
        let rows = n * steps;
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
            next_x: Vec::new(),
            next_prior: Vec::new(),
            ep_return: vec![0.0; n],
            ep_len: vec![0; n],
            noise_state: vec![None; n],
        }
    }

    /// Environments.
    pub(super) fn num_envs(&self) -> usize {
        self.ep_len.len()
    }

    /// Empties the rows for the next rollout; what carries over stays.
    fn clear_rows(&mut self) {
        self.obs.clear();
        self.actions.clear();
        self.priors.clear();
        self.log_probs.clear();
        self.rewards.clear();
        self.values.clear();
        self.terminated.clear();
        self.truncated.clear();
        self.final_values.clear();
    }

    /// Forgets the running episodes (the environments were reset): their returns,
    /// lengths and noise restart.
    pub(super) fn restart_episodes(&mut self) {
        self.ep_return.iter_mut().for_each(|r| *r = 0.0);
        self.ep_len.iter_mut().for_each(|l| *l = 0);
        self.noise_state.iter_mut().for_each(|e| *e = None);
    }

    /// Samples one action per environment around `mean` (`[n, ACT_DIM]`), with the
    /// (optionally AR(1)-correlated) exploration noise; stores the unclipped samples and
    /// their log-probabilities and returns the environment's (scaled) actions.
    fn sample_actions(
        &mut self,
        sampler: &mut Sampler,
        mean: &[f32],
        map: &ActionMap,
        noise_correlation: f32,
    ) -> Vec<Action> {
        let mut actions: Vec<Action> = Vec::with_capacity(self.num_envs());
        for (m, last) in mean.chunks_exact(ACT_DIM).zip(&mut self.noise_state) {
            let mut a = [0.0f32; ACT_DIM];
            let mut e = [0.0f32; ACT_DIM];
            let mut lp = -sampler.lp_const;
            for k in 0..ACT_DIM {
                let xi: f32 = StandardNormal.sample(&mut sampler.noise);
                let eps = ar1_step(last.map(|prev| prev[k]), xi, noise_correlation);
                e[k] = eps;
                a[k] = m[k] + sampler.std[k] * eps;
                lp -= 0.5 * eps * eps;
            }
            *last = Some(e);
            // The unclipped sample is what the log-probability refers to.
            self.actions.extend_from_slice(&a);
            self.log_probs.push(lp);
            actions.push(map.to_env(a));
        }
        actions
    }
}

impl Trainer {
    /// Drives `ppo.num_steps` steps of every environment into `self.buffer`; returns how
    /// the episodes that ended went and what the actions were made of.
    pub(super) fn rollout(&mut self, sampler: &mut Sampler) -> Result<(EpisodeTally, ActionStats)> {
        self.buffer.clear_rows();
        let mut tally = EpisodeTally::default();
        let mut action_stats = ActionStats::default();
        for _ in 0..self.config.ppo.num_steps {
            self.rollout_step(sampler, &mut tally, &mut action_stats)?;
        }
        Ok((tally, action_stats))
    }

    /// One step of every environment: sample, step, close finished episodes, bootstrap
    /// the truncated ones, scale the rewards, observe the next step.
    fn rollout_step(
        &mut self,
        sampler: &mut Sampler,
        tally: &mut EpisodeTally,
        action_stats: &mut ActionStats,
    ) -> Result<()> {
        let n = self.config.ppo.num_envs;
        let p = &self.config.ppo;
        let ro = &mut self.buffer;
        let (mean, values) = sampler.means_and_values(&ro.next_x, &ro.next_prior, n)?;
        let actions = ro.sample_actions(sampler, &mean, &p.action_map(), p.noise_correlation);
        let sampled = &ro.actions[ro.actions.len() - n * ACT_DIM..];
        action_stats.record(&mean, &ro.next_prior, sampled, self.priors.in_recovery());
        ro.obs.extend_from_slice(&ro.next_x);
        ro.priors.extend_from_slice(&ro.next_prior);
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
        let ro = &mut self.buffer;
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
        self.buffer.next_x = self.observe(&step.obs, &prior, true)?;
        self.buffer.next_prior = prior;
        Ok(())
    }

    /// The value of each truncated episode's final observation (0 for the others): the
    /// time limit or a physics fault cut it, so GAE bootstraps from it (the environment
    /// hands back the last valid observation).
    fn final_values(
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
}
