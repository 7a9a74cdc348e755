//! Vertiwheel's reinforcement learning: PPO (clipped surrogate, GAE, observation
//! normalisation) over `[frozen SWAE latent, heading error, speed]`, trained through the
//! paper's four-stage difficulty curriculum (or an adaptive one).
//!
//! Read it top to bottom like cleanrl's `ppo_continuous_action.py`:
//! - [`config`]: every hyper-parameter, with its default and why ([`experimental`]: the
//!   options beyond the paper, off by default; [`migrate`]: older layouts read into today's);
//! - `vw_policy::features`: observation -> feature row;
//! - `vw_policy::network`: the actor-critic;
//! - [`loss`]: Gaussian log-probability and the clipped objective;
//! - [`gae`]: advantages with time-limit bootstrapping;
//! - [`normalize`]: reward scaling (observation statistics: `vw_policy::normalizer`);
//! - `vw_policy::prior`: the optional fixed controller the actor's output is added to;
//! - [`noise`]: optional temporally correlated exploration noise;
//! - [`curriculum`]: stage / weight selection;
//! - [`warm_start`]: optional behaviour cloning of the optimistic planner;
//! - [`trainer`]: the loop;
//! - [`checkpoint`]: atomic save, checked load, resume;
//!
//! The trained policy for evaluation and deployment is `vw_policy::Agent`, which loads
//! the checkpoints written here without this crate.

pub mod checkpoint;
pub mod config;
pub mod curriculum;
pub mod envs;
mod error;
pub mod experimental;
pub mod gae;
pub mod loss;
pub mod migrate;
pub mod noise;
pub mod normalize;
pub mod record;
pub mod trainer;
pub mod warm_start;

pub use checkpoint::{CHECKPOINT_DIR, Checkpoint, find_checkpoint, load_checkpoint};
pub use config::{CurriculumConfig, PpoConfig, TrainConfig, ValidationConfig, WarmStartConfig};
pub use curriculum::CurriculumState;
pub use error::{HookError, Result, RlError};
pub use experimental::{AdaptiveCurriculum, ExperimentalConfig};
pub use record::IterationRecord;
pub use trainer::{
    BEST_DIR, Trainer, TrainerState, VALIDATED_DIR, Validation, best_per_stage, validated_dir,
};
