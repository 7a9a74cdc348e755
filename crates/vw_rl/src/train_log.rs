//! One line of the training log per iteration (cleanrl's TensorBoard scalars).

use serde::{Deserialize, Serialize};

/// Diagnostics of one PPO iteration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IterationRecord {
    /// Iterations completed, from 1.
    pub iteration: usize,
    /// Environment steps so far.
    pub global_step: u64,
    /// Curriculum stage during the iteration.
    pub stage: usize,
    /// Terrain weight of the current level.
    pub weight: f32,
    /// Episodes that ended in the iteration (all levels).
    pub episodes: usize,
    /// Of those: reached the goal.
    pub goals: usize,
    /// Of those: rolled over.
    pub rollovers: usize,
    /// Of those: left the map.
    pub off_map: usize,
    /// Of those: hit the time limit.
    pub timeouts: usize,
    /// Of those: cut short by a physics fault (bootstrapped as truncated, from the last
    /// valid observation). Records saved before the field read 0.
    #[serde(default)]
    pub faults: usize,
    /// `charts/episodic_return`: mean raw return of those episodes.
    pub episodic_return: Option<f32>,
    /// `charts/episodic_length`: their mean length (control steps).
    pub episode_length: Option<f32>,
    /// Success rate over the curriculum window at the current level.
    pub success_rate_window: Option<f32>,
    /// Success rate of the episodes that ended in the iteration.
    pub success_rate_iteration: Option<f32>,
    /// `charts/learning_rate`.
    pub learning_rate: f64,
    /// `losses/policy_loss`.
    pub policy_loss: f32,
    /// `losses/value_loss`.
    pub value_loss: f32,
    /// `losses/entropy`.
    pub entropy: f32,
    /// `losses/approx_kl`.
    pub approx_kl: f32,
    /// `losses/old_approx_kl`.
    pub old_approx_kl: f32,
    /// `losses/clipfrac`.
    pub clipfrac: f32,
    /// Mean global gradient norm before clipping.
    pub grad_norm: f32,
    /// `losses/explained_variance`.
    pub explained_variance: f32,
    /// Mean action standard deviation.
    pub action_std: f32,
    /// `charts/SPS`: environment steps per second of wall time (rollout + update).
    pub sps: f32,
    /// Seconds of the rollout.
    pub rollout_s: f64,
    /// Seconds of the update.
    pub update_s: f64,
    /// Samples that went through the optimiser in the update (minibatch rows summed over
    /// the epochs run; fewer than `update_epochs` x batch when the KL target stopped it).
    /// Records saved before the field read 0.
    #[serde(default)]
    pub update_samples: usize,
    /// Mean |network output| per action component in the rollout (policy units: the
    /// actor's mean less the prior's). Records saved before the field read 0.
    #[serde(default)]
    pub mean_abs_net_output: f32,
    /// Mean |prior action| per action component (0 without a prior).
    #[serde(default)]
    pub mean_abs_prior: f32,
    /// Fraction of the rollout's sampled actions with a component outside `[-1, 1]`,
    /// which the environment receives clipped.
    #[serde(default)]
    pub clipped_fraction: f32,
    /// Fraction of the rollout's steps the prior spent in stuck recovery (0 without one).
    #[serde(default)]
    pub recovery_fraction: f32,
    /// Training wall time so far (s).
    pub wall_s: f64,
}

fn opt(v: Option<f32>) -> String {
    v.map_or(String::new(), |x| format!("{x:.4}"))
}

impl IterationRecord {
    /// CSV header matching [`csv_line`](Self::csv_line).
    pub const CSV_HEADER: &'static str = "iteration,global_step,stage,w,episodes,goals,rollovers,off_map,timeouts,faults,\
charts/episodic_return,charts/episodic_length,success_rate_window,success_rate_iteration,\
charts/learning_rate,losses/policy_loss,losses/value_loss,losses/entropy,losses/approx_kl,\
losses/old_approx_kl,losses/clipfrac,grad_norm,losses/explained_variance,action_std,\
charts/SPS,rollout_s,update_s,net_abs,prior_abs,clipped_fraction,recovery_fraction,wall_s";

    /// One CSV line (no newline).
    pub fn csv_line(&self) -> String {
        format!(
            "{},{},{},{:.3},{},{},{},{},{},{},{},{},{},{},{:.3e},{:.5},{:.5},{:.5},{:.6},{:.6},{:.4},{:.4},{:.4},{:.4},{:.1},{:.3},{:.3},{:.4},{:.4},{:.4},{:.4},{:.1}",
            self.iteration,
            self.global_step,
            self.stage,
            self.weight,
            self.episodes,
            self.goals,
            self.rollovers,
            self.off_map,
            self.timeouts,
            self.faults,
            opt(self.episodic_return),
            opt(self.episode_length),
            opt(self.success_rate_window),
            opt(self.success_rate_iteration),
            self.learning_rate,
            self.policy_loss,
            self.value_loss,
            self.entropy,
            self.approx_kl,
            self.old_approx_kl,
            self.clipfrac,
            self.grad_norm,
            self.explained_variance,
            self.action_std,
            self.sps,
            self.rollout_s,
            self.update_s,
            self.mean_abs_net_output,
            self.mean_abs_prior,
            self.clipped_fraction,
            self.recovery_fraction,
            self.wall_s
        )
    }

    /// The whole log as CSV text.
    pub fn csv(log: &[Self]) -> String {
        let mut out = String::from(Self::CSV_HEADER);
        out.push('\n');
        for r in log {
            out.push_str(&r.csv_line());
            out.push('\n');
        }
        out
    }
}
