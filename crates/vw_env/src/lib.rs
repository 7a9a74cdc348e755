//! `RockCrawl-v0`: Vertiwheel's reinforcement-learning environment, with Gymnasium's
//! semantics (`reset(seed, options) -> (obs, info)`, `step(action) -> (obs, reward,
//! terminated, truncated, info)`).
//!
//! - [`RockCrawlEnv`]: one vehicle, one terrain, one task at a time.
//! - [`VecEnv`]: N environments stepped in parallel with an explicit autoreset rule.
//! - [`VarietyConfig`]: a new terrain per episode (generated courses, training scans).
//! - [`RewardConfig`]: the paper's reward, each term reported in [`StepInfo`];
//!   [`RewardShaping`]: extra terms for training experiments, off by default.
//! - [`check_env`]: the Gymnasium contract, checked.
//! - [`Policy`]: the interface every driver implements.

mod checker;
mod config;
mod env;
mod error;
mod info;
pub mod legacy;
mod policy;
mod reward;
mod shaping;
mod spaces;
mod task;
mod variety;
mod vector;

pub use checker::{CheckReport, check_env};
pub use config::{ENV_ID, EnvConfig, TerrainChoice};
pub use env::{ResetOptions, RockCrawlEnv, Step};
pub use error::{EnvError, Result};
pub use info::{ResetInfo, StepInfo, Termination};
pub use policy::{Policy, PolicyError};
pub use reward::{RewardConfig, RewardTerms, StepOutcome};
pub use shaping::{RewardShaping, TiltBasis};
pub use spaces::{ACTION_HIGH, ACTION_LOW, Action, Observation, ObservationSpace};
pub use task::{
    FootprintFit, Task, TaskConfig, footprint_fit, goal_range, sample_task, wrap_angle,
};
pub use variety::{MAX_POOL, MapKey, MapStream, VarietyConfig, VarietySources, mix_seed};
pub use vector::{EnvStep, VecEnv, VecStep, check_actions, step_and_autoreset};
