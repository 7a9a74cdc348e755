//! What `reset` and `step` report besides observation and reward.

use serde::{Deserialize, Serialize};

use crate::reward::RewardTerms;
use crate::task::Task;

/// Why an episode terminated.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Termination {
    /// Reached the goal.
    Goal,
    /// Tilted past the simulator's flip threshold.
    RolledOver,
    /// The chassis left the terrain map.
    OffMap,
    /// The physics blew up (NaN, absurd velocity); the message says how.
    Fault(String),
}

/// Per-step diagnostics: every reward term separately, and the vehicle's attitude.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StepInfo {
    /// The reward, term by term; `terms.total()` is the step's reward.
    pub terms: RewardTerms,
    /// Roll (rad).
    pub roll: f32,
    /// Pitch (rad).
    pub pitch: f32,
    /// `[roll rate, pitch rate]` over this step (rad/s): the change of each angle since
    /// the last step (from the spawn pose on the first) over the control period.
    pub tilt_rate: [f32; 2],
    /// Distance from the chassis centre to the goal (m).
    pub distance_to_goal: f32,
    /// Decrease of that distance over this step (m).
    pub progress: f32,
    /// The goal was reached on this step.
    pub success: bool,
    /// Episode time at the end of the step (s).
    pub time: f32,
    /// Chassis position `[x, y, z]` (m).
    pub position: [f32; 3],
    /// Why the episode terminated on this step, if it did.
    pub termination: Option<Termination>,
}

/// What `reset` reports.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ResetInfo {
    /// The episode's start and goal.
    pub task: Task,
    /// The seed the environment's RNG was (re)seeded with, if `reset` got one.
    pub seed: Option<u64>,
    /// Chassis position after settling `[x, y, z]` (m).
    pub position: [f32; 3],
    /// Distance to the goal at the start (m).
    pub distance_to_goal: f32,
}
