//! Reward scaling (Gymnasium's `NormalizeReward`, as cleanrl uses it). The observation
//! statistics belong to the policy: `vw_policy::RunningMeanStd`.

use serde::{Deserialize, Serialize};
use vw_policy::RunningMeanStd;
use vw_policy::normalizer::VAR_EPS;

/// Divides rewards by the running standard deviation of each environment's discounted
/// return (Gymnasium's `NormalizeReward`), then clips them.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RewardScaler {
    /// Discounted return so far, per environment.
    pub returns: Vec<f64>,
    /// Statistics of those returns.
    pub stats: RunningMeanStd,
    /// Discount of the return.
    pub gamma: f64,
}

impl RewardScaler {
    /// A scaler over `num_envs` environments.
    pub fn new(num_envs: usize, gamma: f32) -> Self {
        Self {
            returns: vec![0.0; num_envs],
            stats: RunningMeanStd::new(1),
            gamma: f64::from(gamma),
        }
    }

    /// Scales one vector step's rewards in place; `done[i]` ends environment `i`'s return.
    pub fn scale(&mut self, rewards: &mut [f32], done: &[bool], clip: f32) {
        let returns: Vec<f32> = self
            .returns
            .iter_mut()
            .zip(rewards.iter())
            .map(|(g, &r)| {
                *g = *g * self.gamma + f64::from(r);
                *g as f32
            })
            .collect();
        self.stats.update(&returns, returns.len());
        let std = (self.stats.var[0] + VAR_EPS).sqrt();
        for ((r, g), &d) in rewards.iter_mut().zip(self.returns.iter_mut()).zip(done) {
            *r = ((f64::from(*r) / std) as f32).clamp(-clip, clip);
            if d {
                *g = 0.0;
            }
        }
    }

    /// The current divisor.
    pub fn std(&self) -> f64 {
        (self.stats.var[0] + VAR_EPS).sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reward_scaler_resets_the_return_at_episode_end() {
        let mut s = RewardScaler::new(2, 0.5);
        let mut r = vec![1.0, 2.0];
        s.scale(&mut r, &[false, true], 10.0);
        assert_eq!(s.returns, vec![1.0, 0.0]);
        let mut r = vec![1.0, 2.0];
        s.scale(&mut r, &[false, false], 10.0);
        assert_eq!(s.returns, vec![1.5, 2.0]);
        assert!(r.iter().all(|v| v.is_finite() && *v > 0.0));
    }
}
