//! Vertiwheel's trained policy for driving, without the trainer: what evaluation, the
//! Python package and a robot load.
//!
//! An observation becomes an action in four steps, one module each:
//! - [`features`]: `[frozen SWAE latent, heading error, speed]` (plus the prior's action
//!   and the tilt when the run asked for them);
//! - [`normalizer`]: the run's running observation statistics, clipped;
//! - [`network`]: the actor's mean (the critic rides along in the weights);
//! - [`prior`]: the fixed controller a residual policy's output is added to, if any;
//!
//! [`agent`] ties them together and loads them from a checkpoint or exported policy
//! ([`policy_dir`]); [`config`] is the slice of the run's config that defines a policy;
//! [`learner`] names what a policy is (`rl` or `rl_residual`).

pub mod action_map;
pub mod agent;
pub mod config;
mod error;
pub mod features;
pub mod learner;
pub mod network;
pub mod normalizer;
pub mod policy_dir;
pub mod prior;
pub mod tensors;

pub use action_map::{ActionMap, CRUISE_SPEED, SpeedOutput};
pub use agent::{Agent, LearnedPolicy, load_encoder};
pub use config::{ACT_DIM, PolicyConfig};
pub use error::{AgentError, Result};
pub use features::FeatureExtractor;
pub use learner::Learner;
pub use network::ActorCritic;
pub use normalizer::RunningMeanStd;
pub use policy_dir::{PolicyCheckpoint, load_policy_checkpoint};
pub use prior::{ActionPrior, PriorBank, PriorController};
