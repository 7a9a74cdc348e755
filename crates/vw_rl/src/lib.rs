//! Vertiwheel's reinforcement learning: PPO (clipped surrogate, GAE, observation
//! normalisation) over `[frozen SWAE latent, heading error, speed]`, trained through the
//! paper's four-stage difficulty curriculum (or an adaptive one).
//!
//! The modules in import order (each uses only those above it):
//! - [`error`](RlError);
//! - [`migrate`]: older layouts of configs and trainer states rewritten into today's, in
//!   memory;
//! - [`config`]: every hyper-parameter, with its default and why ([`experimental`]: the
//!   options beyond the paper, off by default);
//! - [`curriculum`]: stage / weight selection;
//! - [`envs`]: the vector environment over the curriculum's levels;
//! - [`gae`], [`loss`], [`noise`], [`normalize`]: advantages with time-limit
//!   bootstrapping, the Gaussian log-probability and clipped objective, temporally
//!   correlated exploration noise, reward scaling;
//! - [`train_log`]: one row of `train_log.csv` per iteration;
//! - [`state`]: what a run carries between iterations and saves;
//! - [`checkpoint`]: atomic save, checked load, resume;
//! - [`trainer`]: the loop, its files in loop order (rollout, advantages, update,
//!   curriculum step, log).
//!
//! From `vw_policy`: the features (observation -> feature row), the actor-critic network,
//! the observation statistics and the optional fixed controller the actor's output is
//! added to. The trained policy for evaluation and deployment is `vw_policy::Agent`, which
//! loads the checkpoints written here without this crate.

mod error;
pub mod migrate;

pub mod experimental;

pub mod config;
pub mod curriculum;
pub mod envs;
pub mod gae;
pub mod loss;
pub mod noise;
pub mod normalize;
pub mod train_log;

pub mod state;

pub mod checkpoint;

pub mod trainer;

pub use checkpoint::{CHECKPOINT_DIR, Checkpoint, find_checkpoint, load_checkpoint};
pub use config::{
    CurriculumConfig, LEARNER_KEY, PpoConfig, TrainConfig, ValidationConfig, WarmStartConfig,
    documented_defaults,
};
pub use curriculum::CurriculumState;
pub use error::{HookError, Result, RlError};
pub use experimental::{AdaptiveCurriculum, ExperimentalConfig};
pub use state::{TrainerState, Validation, WarmStartSummary};
pub use train_log::IterationRecord;
pub use trainer::{BEST_DIR, Trainer, VALIDATED_DIR, best_per_stage, validated_dir};
