//! The one interface every driver implements: baselines, the learned agent, scripts.

use crate::spaces::{Action, Observation};

/// Maps observations to normalised actions, one control step at a time.
pub trait Policy: Send {
    /// Short name used in reports (`optimistic`, `naive`, `rl`).
    fn name(&self) -> &str;

    /// Called at the start of every episode (clear any memory).
    fn reset(&mut self) {}

    /// The action for `obs`: `[speed, steering]`, each in `[-1, 1]`.
    fn act(&mut self, obs: &Observation) -> Action;
}
