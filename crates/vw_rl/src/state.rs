//! What a run carries from one iteration to the next besides the weights and the
//! optimiser: statistics, curriculum, log, warm-start and validation records. Saved in
//! every checkpoint's `manifest.json`, so a resumed run continues exactly.

use std::collections::{BTreeMap, VecDeque};

use serde::{Deserialize, Serialize};
use vw_policy::RunningMeanStd;

use crate::curriculum::CurriculumState;
use crate::normalize::RewardScaler;
use crate::train_log::IterationRecord;

/// Everything besides weights and optimiser that a resumed run needs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainerState {
    /// Iterations completed.
    pub iteration: usize,
    /// Environment steps taken.
    pub global_step: u64,
    /// Episodes finished.
    pub episodes: u64,
    /// Observation statistics (used by the exported policy too).
    pub obs_rms: RunningMeanStd,
    /// Reward scaling statistics.
    pub reward_scaler: RewardScaler,
    /// The curriculum.
    pub curriculum: CurriculumState,
    /// Latest episode returns per terrain weight (key: `w * 1000`).
    pub recent_returns: BTreeMap<i32, VecDeque<f32>>,
    /// Best mean of a full window of returns per terrain weight (the paper's last row).
    pub best_mean_return: BTreeMap<i32, f32>,
    /// Training wall time before this process (s).
    pub wall_s: f64,
    /// The log, one record per iteration.
    pub log: Vec<IterationRecord>,
    /// The behaviour-cloning warm start, if the run had one.
    #[serde(default)]
    pub warm_start: Option<WarmStartSummary>,
    /// Validation results `(iteration, successes per stage, mean return)`.
    #[serde(default)]
    pub validations: Vec<Validation>,
    /// Iteration of the best validation so far (saved in `<run>/best/`).
    #[serde(default)]
    pub best_iteration: Option<usize>,
}

impl TrainerState {
    /// The state of a run before its first iteration: `obs_dim` features, `num_envs`
    /// reward-scaling slots with discount `gamma`.
    pub fn new(obs_dim: usize, num_envs: usize, gamma: f32, curriculum: CurriculumState) -> Self {
        Self {
            iteration: 0,
            global_step: 0,
            episodes: 0,
            obs_rms: RunningMeanStd::new(obs_dim),
            reward_scaler: RewardScaler::new(num_envs, gamma),
            curriculum,
            recent_returns: BTreeMap::new(),
            best_mean_return: BTreeMap::new(),
            wall_s: 0.0,
            log: Vec::new(),
            warm_start: None,
            validations: Vec::new(),
            best_iteration: None,
        }
    }
}

/// The teacher the warm start clones when a run's config does not name one (runs saved
/// before the field existed had only this one).
pub(crate) fn default_teacher() -> String {
    "optimistic".into()
}

/// What the behaviour-cloning warm start did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WarmStartSummary {
    /// The teacher's name (`optimistic`, `optimistic_recovery`); runs saved before the
    /// field existed read as `optimistic`, their only teacher.
    #[serde(default = "default_teacher")]
    pub teacher: String,
    /// Teacher samples.
    pub samples: usize,
    /// Episodes the (noisy) teacher finished while collecting, and how many reached the goal.
    pub teacher_episodes: usize,
    /// See `teacher_episodes`.
    pub teacher_goals: usize,
    /// Mean squared error of the actor's mean against the labels, first and last epoch.
    pub first_epoch_mse: f32,
    /// See `first_epoch_mse`.
    pub last_epoch_mse: f32,
}

/// One validation of the deterministic policy.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Validation {
    /// Iterations completed when it ran.
    pub iteration: usize,
    /// Goals per stage.
    pub successes: Vec<usize>,
    /// Mean return (paper's reward) over all trials.
    pub mean_return: f32,
    /// Mean |roll| per stage (deg; mean over trials of each trial's mean), as in Table I.
    /// Empty in checkpoints written before it was recorded.
    #[serde(default)]
    pub mean_abs_roll_deg: Vec<f32>,
    /// Mean |pitch| per stage (deg), as `mean_abs_roll_deg`.
    #[serde(default)]
    pub mean_abs_pitch_deg: Vec<f32>,
}

impl Validation {
    /// Ordering key: total goals, then mean return.
    pub(crate) fn score(&self) -> (usize, f32) {
        (self.successes.iter().sum(), self.mean_return)
    }
}
