//! Episode bookkeeping: raw returns and lengths of the running episodes, and for those
//! that end, the curriculum's success window, the per-level return windows (the paper's
//! best mean return) and the iteration's counts by termination kind.

use vw_env::{StepInfo, Termination};

use super::Trainer;
use crate::curriculum::weight_key;
use crate::error::Result;

/// How the episodes that ended in one rollout went.
#[derive(Debug, Default)]
pub(super) struct EpisodeTally {
    /// Raw return of each.
    pub(super) returns: Vec<f32>,
    /// Length of each (control steps).
    pub(super) lengths: Vec<f32>,
    /// How many reached the goal.
    pub(super) successes: usize,
    /// Counts by termination kind.
    pub(super) ends: Ends,
}

/// Episode counts by how they ended.
#[derive(Debug, Default, Clone, Copy)]
pub(super) struct Ends {
    pub(super) goals: usize,
    pub(super) rollovers: usize,
    pub(super) off_map: usize,
    /// Hit the time limit (truncated).
    pub(super) timeouts: usize,
    /// Cut short by a physics fault (truncated, bootstrapped from the last valid
    /// observation).
    pub(super) faults: usize,
}

impl Ends {
    /// Counts one episode that ended with `termination` (`None`: the time limit).
    fn count(&mut self, termination: Option<&Termination>) {
        let slot = match termination {
            Some(Termination::Goal) => &mut self.goals,
            Some(Termination::RolledOver) => &mut self.rollovers,
            Some(Termination::OffMap) => &mut self.off_map,
            Some(Termination::Fault(_)) => &mut self.faults,
            None => &mut self.timeouts,
        };
        *slot += 1;
    }
}

/// The curriculum level an iteration trained at, read before its curriculum step.
#[derive(Debug, Clone, Copy)]
pub(super) struct Level {
    pub(super) stage: usize,
    pub(super) weight: f32,
    pub(super) success_rate: Option<f32>,
}

impl Trainer {
    /// Adds one step's raw `rewards` to the running episodes and closes those `done`:
    /// curriculum success, return window of their level, counts in `tally`; their
    /// exploration noise restarts with the next episode.
    pub(super) fn end_episodes(
        &mut self,
        rewards: &[f32],
        done: &[bool],
        infos: &[StepInfo],
        tally: &mut EpisodeTally,
    ) {
        for (i, (&d, info)) in done.iter().zip(infos).enumerate() {
            self.ep_return[i] += rewards[i];
            self.ep_len[i] += 1;
            if !d {
                continue;
            }
            let w = self.envs.weights()[i];
            self.state.curriculum.record(w, info.success);
            self.record_return(w, self.ep_return[i]);
            tally.returns.push(self.ep_return[i]);
            tally.lengths.push(self.ep_len[i] as f32);
            tally.successes += usize::from(info.success);
            tally.ends.count(info.termination.as_ref());
            self.noise_state[i] = None;
            self.state.episodes += 1;
            self.ep_return[i] = 0.0;
            self.ep_len[i] = 0;
        }
    }

    /// Pushes an episode's return into the window of its terrain weight `w`; a full
    /// window's mean raises that weight's best mean return.
    fn record_return(&mut self, w: f32, episode_return: f32) {
        let window = self.config.curriculum.window;
        let recent = self.state.recent_returns.entry(weight_key(w)).or_default();
        recent.push_back(episode_return);
        while recent.len() > window {
            recent.pop_front();
        }
        if recent.len() == window {
            let mean = recent.iter().sum::<f32>() / window as f32;
            let best = self
                .state
                .best_mean_return
                .entry(weight_key(w))
                .or_insert(f32::NEG_INFINITY);
            *best = best.max(mean);
        }
    }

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
