//! Step 4 of an iteration, the curriculum step: the threshold (or adaptive) curriculum
//! reads the success window the rollout filled and may move every environment to the
//! next level, which restarts them.

use super::Trainer;
use crate::error::Result;

/// The curriculum level an iteration trained at, read before its curriculum step.
#[derive(Debug, Clone, Copy)]
pub(super) struct Level {
    pub(super) stage: usize,
    pub(super) weight: f32,
    pub(super) success_rate: Option<f32>,
}

impl Trainer {
    /// The curriculum's decision after an iteration: returns the level the iteration
    /// trained at; on a level change the environments move and restart.
    pub(super) fn step_curriculum(&mut self) -> Result<Level> {
        let curriculum = &self.state.curriculum;
        let level = Level {
            stage: curriculum.stage(),
            weight: curriculum.weight(),
            success_rate: curriculum.success_rate(),
        };
        if self.state.curriculum.update(self.config.iterations()) {
            let weights = self.state.curriculum.env_weights(self.config.ppo.num_envs);
            self.envs.set_weights(&weights)?;
            self.reset_envs()?;
        }
        Ok(level)
    }
}
