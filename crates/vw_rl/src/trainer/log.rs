//! Step 5 of an iteration, the log: the iteration's record (cleanrl's TensorBoard
//! scalars) from what the rollout, the bookkeeping and the update measured.

use super::Trainer;
use super::curriculum::Level;
use super::rollout::{ActionMeans, EpisodeTally};
use super::update::UpdateStats;
use crate::train_log::IterationRecord;

/// What one iteration measured, gathered for its record.
pub(super) struct IterationSummary {
    pub(super) level: Level,
    pub(super) tally: EpisodeTally,
    pub(super) stats: UpdateStats,
    pub(super) actions: ActionMeans,
    pub(super) learning_rate: f64,
    pub(super) explained_variance: f32,
    pub(super) action_std: f32,
    pub(super) rollout_s: f64,
    pub(super) update_s: f64,
}

impl Trainer {
    /// Appends the record of the iteration just completed to the log and returns it.
    pub(super) fn log_iteration(&mut self, s: &IterationSummary) -> IterationRecord {
        let mean = |v: &[f32]| (!v.is_empty()).then(|| v.iter().sum::<f32>() / v.len() as f32);
        let per_minibatch = |sum: f64| (sum / s.stats.n.max(1) as f64) as f32;
        let rows = self.config.ppo.num_envs * self.config.ppo.num_steps;
        let episodes = s.tally.returns.len();
        let record = IterationRecord {
            iteration: self.state.iteration,
            global_step: self.state.global_step,
            stage: s.level.stage,
            weight: s.level.weight,
            episodes,
            goals: s.tally.ends.goals,
            rollovers: s.tally.ends.rollovers,
            off_map: s.tally.ends.off_map,
            timeouts: s.tally.ends.timeouts,
            faults: s.tally.ends.faults,
            episodic_return: mean(&s.tally.returns),
            episode_length: mean(&s.tally.lengths),
            success_rate_window: s.level.success_rate,
            success_rate_iteration: (episodes > 0)
                .then(|| s.tally.successes as f32 / episodes as f32),
            learning_rate: s.learning_rate,
            policy_loss: per_minibatch(s.stats.policy),
            value_loss: per_minibatch(s.stats.value),
            entropy: per_minibatch(s.stats.entropy),
            approx_kl: per_minibatch(s.stats.approx_kl),
            old_approx_kl: per_minibatch(s.stats.old_approx_kl),
            clipfrac: per_minibatch(s.stats.clipfrac),
            grad_norm: per_minibatch(s.stats.grad_norm),
            explained_variance: s.explained_variance,
            action_std: s.action_std,
            sps: (rows as f64 / (s.rollout_s + s.update_s)) as f32,
            rollout_s: s.rollout_s,
            update_s: s.update_s,
            update_samples: s.stats.samples,
            mean_abs_net_output: s.actions.net,
            mean_abs_prior: s.actions.prior,
            clipped_fraction: s.actions.clipped,
            recovery_fraction: s.actions.recovering,
            wall_s: self.started.elapsed().as_secs_f64() + self.state.wall_s,
        };
        self.state.log.push(record.clone());
        record
    }
}
