//! Episode bookkeeping: raw returns and lengths of the running episodes, and for those
//! that end, the curriculum's success window, the per-level return windows (the paper's
//! best mean return) and the iteration's counts by termination kind.

use vw_env::{StepInfo, Termination};

use crate::curriculum::weight_key;
use crate::trainer::Trainer;

/// How the episodes that ended in one rollout went.
#[derive(Debug, Default)]
pub(in crate::trainer) struct EpisodeTally {
    /// Raw return of each.
    pub(in crate::trainer) returns: Vec<f32>,
    /// Length of each (control steps).
    pub(in crate::trainer) lengths: Vec<f32>,
    /// How many reached the goal.
    pub(in crate::trainer) successes: usize,
    /// Counts by termination kind.
    pub(in crate::trainer) ends: Ends,
}

/// Episode counts by how they ended.
#[derive(Debug, Default, Clone, Copy)]
pub(in crate::trainer) struct Ends {
    pub(in crate::trainer) goals: usize,
    pub(in crate::trainer) rollovers: usize,
    pub(in crate::trainer) off_map: usize,
    /// Hit the time limit (truncated).
    pub(in crate::trainer) timeouts: usize,
    /// Cut short by a physics fault (truncated, bootstrapped from the last valid
    /// observation).
    pub(in crate::trainer) faults: usize,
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

impl Trainer {
    /// Adds one step's raw `rewards` to the running episodes and closes those `done`:
    /// curriculum success, return window of their level, counts in `tally`; their
    /// exploration noise restarts with the next episode.
    pub(in crate::trainer) fn end_episodes(
        &mut self,
        rewards: &[f32],
        done: &[bool],
        infos: &[StepInfo],
        tally: &mut EpisodeTally,
    ) {
        for (i, (&d, info)) in done.iter().zip(infos).enumerate() {
            self.buffer.ep_return[i] += rewards[i];
            self.buffer.ep_len[i] += 1;
            if !d {
                continue;
            }
            let w = self.envs.weights()[i];
            self.state.curriculum.record(w, info.success);
            self.record_return(w, self.buffer.ep_return[i]);
            tally.returns.push(self.buffer.ep_return[i]);
            tally.lengths.push(self.buffer.ep_len[i] as f32);
            tally.successes += usize::from(info.success);
            tally.ends.count(info.termination.as_ref());
            self.buffer.noise_state[i] = None;
            self.state.episodes += 1;
            self.buffer.ep_return[i] = 0.0;
            self.buffer.ep_len[i] = 0;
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
}
