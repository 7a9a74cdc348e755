//! Every hyper-parameter of a training run, in one TOML-serialisable struct, saved with
//! each checkpoint. Defaults follow cleanrl's `ppo_continuous_action.py` except where a doc
//! line says why not.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};
use vw_env::EnvConfig;

use crate::error::{Result, RlError};
use crate::experimental::ExperimentalConfig;
use vw_policy::{ActionMap, ActionPrior, Learner, PolicyConfig, SpeedOutput};
use vw_range::{non_negative, positive, unit};

mod key_docs;
mod toml_file;

pub use key_docs::documented_defaults;
pub use toml_file::LEARNER_KEY;

/// Most samples per rollout (`num_envs * num_steps`): far beyond any run on one machine,
/// and the product cannot overflow.
pub const MAX_BATCH: usize = 1 << 24;
/// PPO hyper-parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, documented::DocumentedFields)]
#[serde(default, deny_unknown_fields)]
pub struct PpoConfig {
    /// Adam learning rate at the start. Default 3e-4 (cleanrl).
    pub learning_rate: f64,
    /// Anneal the learning rate linearly to 0 over the run. Default true.
    pub anneal_lr: bool,
    /// Adam epsilon. Default 1e-5 (cleanrl; PyTorch's 1e-8 is less stable for PPO).
    pub adam_eps: f32,
    /// Parallel environments. Default 16 (cleanrl: 1; more envs decorrelate the batch and
    /// keep both cores busy).
    pub num_envs: usize,
    /// Control steps per environment per rollout. Default 128 (batch 16 x 128 = 2048, as
    /// cleanrl's 1 x 2048).
    pub num_steps: usize,
    /// Discount. Default 0.99.
    pub gamma: f32,
    /// GAE lambda. Default 0.95.
    pub gae_lambda: f32,
    /// Minibatches per epoch. Default 8 (minibatch 256; cleanrl: 32 of 64): many small
    /// steps on one noisy rollout moved the policy too far
    /// (docs/results/notebook/config-history.md).
    pub num_minibatches: usize,
    /// Optimisation epochs per rollout. Default 10.
    pub update_epochs: usize,
    /// Normalise advantages per minibatch. Default true.
    pub norm_adv: bool,
    /// Surrogate clipping coefficient. Default 0.2.
    pub clip_coef: f32,
    /// Clip the value loss around the old values. Default true.
    pub clip_vloss: bool,
    /// Entropy bonus coefficient. Default 0.001 (cleanrl: 0; a small bonus keeps the
    /// steering noise from collapsing before the stage-4 terrain is seen).
    pub ent_coef: f32,
    /// Value loss coefficient. Default 0.5.
    pub vf_coef: f32,
    /// Global gradient-norm clip. Default 0.5.
    pub max_grad_norm: f32,
    /// Stop the epochs early when the approximate KL passes this. Default 0.02 (cleanrl:
    /// none; it keeps each update small, docs/results/notebook/config-history.md).
    pub target_kl: Option<f32>,
    /// Hidden layer widths of the actor and of the critic (tanh). Default [64, 64].
    pub hidden: Vec<usize>,
    /// Initial log standard deviation of the actions. Default -1.2 (std 0.30; cleanrl: 0,
    /// which at a +-1 action bound saturates the throttle half the time and, on a course
    /// 1.3 m wide, steers most episodes off the map before anything is learned).
    pub init_log_std: f32,
    /// Floor of the log standard deviation. Default -2.3 (std 0.1). Not in cleanrl: on a
    /// course 1.3 m wide PPO shrinks the noise until learning stops without a floor
    /// (docs/results/notebook/config-history.md).
    pub min_log_std: f32,
    /// Correlation of the exploration noise from one control step to the next, per
    /// action dimension: `eps_t = rho * eps_(t-1) + sqrt(1 - rho^2) * xi_t`, restarted at
    /// each episode. Default 0.9 (cleanrl: 0, white noise). Each step's noise is still
    /// N(0, std^2), so the log-probabilities PPO uses are unchanged; correlated noise
    /// drives the vehicle along a different line for a while instead of jittering about
    /// the same one (colored noise in PPO: Hollenstein et al., AAAI 2024). 0.9 is a
    /// correlation time of about 1 s at the 0.1 s control step (measured against white
    /// noise: docs/results/notebook/config-history.md).
    pub noise_correlation: f32,
    /// Scale from the policy's `[-1, 1]` outputs to the environment's normalised
    /// `[speed, steering]` (see `speed_output` for how the speed uses it). Default
    /// [0.6, 1.0]: with the forward-only speed, at most 60 % of the V4W's top speed
    /// (1.26 m/s), and an output of 0 is 30 %, the optimistic planner's cruise. Not in the
    /// paper, which does not state its speed range; with the full range PPO first learns
    /// to race across the easy stages and then has to unlearn it on the rough ones.
    /// `rl_residual` keeps [0.4, 1.0] with the symmetric speed.
    pub action_scale: [f32; 2],
    /// How the speed output maps onto the speed command ([`SpeedOutput`]). Default
    /// `forward`: `(a + 1) / 2 * scale`, never reverse. With `symmetric` (`a * scale`,
    /// centred on standstill, the layout before this field) the deterministic policy
    /// stalls: a Gaussian mean torn between "drive on" and "back up" sits at zero
    /// (docs/results/end_to_end.md). `cruise` (`0.3 + a * scale`) centres on the planners'
    /// cruise and reverses when `scale > 0.3`. `rl_residual` keeps `symmetric`, which its
    /// prior needs.
    pub speed_output: SpeedOutput,
    /// Fixed controller the actor's output is added to ([`ActionPrior`]). Default `none`:
    /// the paper's actor, the network alone maps the observation to the action (the `rl`
    /// learner). `optimistic_recovery` is residual policy learning over the optimistic
    /// planner with scripted stuck recovery (the `rl_residual` learner,
    /// [`TrainConfig::for_learner`]); PPO then starts from that controller exactly and
    /// learns corrections.
    pub action_prior: ActionPrior,
    /// The actor and critic also see the prior's action mean (policy units, 2 values after
    /// the speed), as residual policy learning feeds the base action: the recovering
    /// prior has phases (driving, backing out, turning) that nothing else in the
    /// observation shows. Default false; `rl_residual` sets it. Ignored without a prior.
    /// Version-1 checkpoints (before the field) read as false.
    pub prior_input: bool,
    /// Normalise observations with running statistics. Default true.
    pub norm_obs: bool,
    /// Clip normalised observations to +-this. Default 10.
    pub obs_clip: f32,
    /// Scale rewards by the running std of the discounted return. Default true.
    pub norm_reward: bool,
    /// Clip scaled rewards to +-this. Default 10.
    pub reward_clip: f32,
}

impl Default for PpoConfig {
    fn default() -> Self {
        Self {
            learning_rate: 3e-4,
            anneal_lr: true,
            adam_eps: 1e-5,
            num_envs: 16,
            num_steps: 128,
            gamma: 0.99,
            gae_lambda: 0.95,
            num_minibatches: 8,
            update_epochs: 10,
            norm_adv: true,
            clip_coef: 0.2,
            clip_vloss: true,
            ent_coef: 0.001,
            vf_coef: 0.5,
            max_grad_norm: 0.5,
            target_kl: Some(0.02),
            hidden: vec![64, 64],
            init_log_std: -1.2,
            min_log_std: -2.3,
            noise_correlation: 0.9,
            action_scale: [0.6, 1.0],
            speed_output: SpeedOutput::Forward,
            action_prior: ActionPrior::None,
            prior_input: false,
            norm_obs: true,
            obs_clip: 10.0,
            norm_reward: true,
            reward_clip: 10.0,
        }
    }
}

impl PpoConfig {
    /// The fields that define the trained policy (what `vw_policy` reads back), with
    /// `tilt_input` from the run's `[experimental]` table.
    pub fn policy(&self, tilt_input: bool) -> PolicyConfig {
        PolicyConfig {
            hidden: self.hidden.clone(),
            init_log_std: self.init_log_std,
            action_scale: self.action_scale,
            speed_output: self.speed_output,
            action_prior: self.action_prior,
            prior_input: self.prior_input,
            tilt_input,
            norm_obs: self.norm_obs,
            obs_clip: self.obs_clip,
        }
    }

    /// From actor outputs to environment actions (`action_scale` and `speed_output`).
    pub fn action_map(&self) -> ActionMap {
        ActionMap::new(self.action_scale, self.speed_output)
    }

    /// Whether the network's input ends with the prior's action (`prior_input` with a prior).
    pub fn feeds_prior(&self) -> bool {
        self.policy(false).feeds_prior()
    }

    /// Samples per rollout (`num_envs * num_steps`; at most [`MAX_BATCH`] once validated).
    pub fn batch_size(&self) -> usize {
        self.num_envs * self.num_steps
    }

    /// Samples per minibatch.
    pub fn minibatch_size(&self) -> usize {
        self.batch_size() / self.num_minibatches.max(1)
    }

    /// Checks every field.
    pub fn validate(&self) -> Result<()> {
        positive("ppo.learning_rate", self.learning_rate)?;
        positive("ppo.adam_eps", self.adam_eps)?;
        positive("ppo.clip_coef", self.clip_coef)?;
        positive("ppo.max_grad_norm", self.max_grad_norm)?;
        positive("ppo.reward_clip", self.reward_clip)?;
        unit("ppo.gamma", self.gamma)?;
        unit("ppo.gae_lambda", self.gae_lambda)?;
        non_negative("ppo.ent_coef", self.ent_coef)?;
        non_negative("ppo.vf_coef", self.vf_coef)?;
        if !(self.min_log_std.is_finite() && self.min_log_std <= self.init_log_std) {
            return Err(RlError::config(
                "ppo.min_log_std",
                self.min_log_std,
                "must be finite and <= ppo.init_log_std",
            ));
        }
        if !(0.0..1.0).contains(&self.noise_correlation) {
            return Err(RlError::config(
                "ppo.noise_correlation",
                self.noise_correlation,
                "must be in [0, 1)",
            ));
        }
        self.policy(false).validate()?;
        if let Some(kl) = self.target_kl {
            positive("ppo.target_kl", kl)?;
        }
        for (name, v) in [
            ("ppo.num_envs", self.num_envs),
            ("ppo.num_steps", self.num_steps),
            ("ppo.num_minibatches", self.num_minibatches),
            ("ppo.update_epochs", self.update_epochs),
        ] {
            if v == 0 {
                return Err(RlError::config(name, v, "must be > 0"));
            }
        }
        if self
            .num_envs
            .checked_mul(self.num_steps)
            .is_none_or(|b| b > MAX_BATCH)
        {
            return Err(RlError::config(
                "ppo.num_steps",
                self.num_steps,
                "times ppo.num_envs must be at most 16777216 samples per rollout",
            ));
        }
        if self.minibatch_size() < 2 {
            return Err(RlError::config(
                "ppo.num_minibatches",
                self.num_minibatches,
                "leaves fewer than 2 samples per minibatch",
            ));
        }
        Ok(())
    }
}

/// The paper's difficulty curriculum: fixed stages, promoted when the recent success rate
/// passes the stage's threshold (the adaptive alternative is
/// [`ExperimentalConfig::adaptive_curriculum`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, documented::DocumentedFields)]
#[serde(default, deny_unknown_fields)]
pub struct CurriculumConfig {
    /// Episodes of the current level the success rate is measured over. Default 50 (the
    /// original's 10 promotes on luck: with 16 envs, 10 episodes finish within a second).
    pub window: usize,
    /// Success rate that promotes out of stage k (one per stage but the last), measured on
    /// the training episodes, i.e. with exploration noise. Default [0.8, 0.75, 0.65] (the
    /// original: 1.0, 1.0, 0.8 over 10 episodes): noisy episodes rarely pass the original's
    /// thresholds, which stalls the curriculum (docs/results/notebook/config-history.md).
    pub thresholds: Vec<f32>,
    /// Also promote after this fraction of the run's iterations spent at
    /// one stage, so a fixed budget always reaches the last stage (the original trained
    /// until the thresholds were met, for days). Default 0.2: at most 60 % of the budget
    /// before stage 4. None = thresholds only.
    pub max_stage_fraction: Option<f32>,
    /// Fraction of the environments that keep driving on easier levels than the current
    /// one, uniformly drawn, so that the policy does not forget them. Default 0.25.
    pub replay_fraction: f32,
}

impl Default for CurriculumConfig {
    fn default() -> Self {
        Self {
            window: 50,
            thresholds: vec![0.8, 0.75, 0.65],
            max_stage_fraction: Some(0.2),
            replay_fraction: 0.25,
        }
    }
}

impl CurriculumConfig {
    /// Checks every field against a curriculum of `stages` stages (the thresholds only
    /// when they are used, `staged`).
    pub fn validate(&self, stages: usize, staged: bool) -> Result<()> {
        if self.window == 0 {
            return Err(RlError::config("curriculum.window", 0, "must be > 0"));
        }
        if staged && self.thresholds.len() + 1 < stages {
            return Err(RlError::config(
                "curriculum.thresholds",
                format!("{:?}", self.thresholds),
                "needs one threshold per stage except the last",
            ));
        }
        for &t in &self.thresholds {
            unit("curriculum.thresholds", t)?;
        }
        unit("curriculum.replay_fraction", self.replay_fraction)?;
        if let Some(f) = self.max_stage_fraction
            && !(f.is_finite() && f > 0.0 && f <= 1.0)
        {
            return Err(RlError::config(
                "curriculum.max_stage_fraction",
                f,
                "must be in (0, 1]",
            ));
        }
        Ok(())
    }
}

/// Optional warm start: behaviour cloning of a teacher before PPO (the prior itself for
/// `rl_residual`, the optimistic planner without one). Not in the paper, which trains from
/// scratch; a run with no prior and a warm start is neither learner, since a planner
/// taught it. `samples = 0` (the default) is the paper's from-scratch training.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, documented::DocumentedFields)]
#[serde(default, deny_unknown_fields)]
pub struct WarmStartConfig {
    /// Teacher samples, collected with the environments spread over every stage.
    /// Default 0: no warm start, the paper's from-scratch training (`rl`); `rl_residual`
    /// takes 8192.
    pub samples: usize,
    /// Std of the Gaussian noise added to the executed teacher actions (the labels stay
    /// clean), so the data covers the states a slightly-off policy visits (DART).
    /// Default 0.3.
    pub action_noise: f32,
    /// Passes over the samples. Default 30.
    pub epochs: usize,
    /// Minibatch size. Default 256.
    pub minibatch: usize,
    /// Adam learning rate of the cloning. Default 1e-3.
    pub learning_rate: f64,
}

impl Default for WarmStartConfig {
    fn default() -> Self {
        Self {
            samples: 0,
            action_noise: 0.3,
            epochs: 30,
            minibatch: 256,
            learning_rate: 1e-3,
        }
    }
}

impl WarmStartConfig {
    /// Checks every field.
    pub fn validate(&self) -> Result<()> {
        non_negative("warm_start.action_noise", self.action_noise)?;
        positive("warm_start.learning_rate", self.learning_rate)?;
        if self.samples > 0 && (self.epochs == 0 || self.minibatch < 2) {
            return Err(RlError::config(
                "warm_start",
                format!("epochs {}, minibatch {}", self.epochs, self.minibatch),
                "needs epochs > 0 and minibatch >= 2",
            ));
        }
        Ok(())
    }
}

/// Periodic validation of the deterministic policy on held-out tasks; the best one is
/// kept as the run's policy (`<run>/best/`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, documented::DocumentedFields)]
#[serde(default, deny_unknown_fields)]
pub struct ValidationConfig {
    /// Validate every this many iterations (0 = never; the last checkpoint is the policy).
    /// Default 20.
    pub every: usize,
    /// Trials per curriculum stage. Default 50: with few tasks the best of 20 validations
    /// is mostly the luckiest (docs/results/notebook/config-history.md).
    pub trials: usize,
    /// Base seed of the validation tasks (distinct from training and from the evaluation's
    /// 2024). Default 7000.
    pub seed: u64,
}

impl Default for ValidationConfig {
    fn default() -> Self {
        Self {
            every: 20,
            trials: 50,
            seed: 7000,
        }
    }
}

/// A whole training run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, documented::DocumentedFields)]
#[serde(default, deny_unknown_fields)]
pub struct TrainConfig {
    /// Seed of the network initialisation, the action noise, the minibatch order and the
    /// environments' tasks. Default 1.
    pub seed: u64,
    /// Environment steps (all environments together). Default 800 000 (about 15 minutes on
    /// two cores).
    pub total_steps: u64,
    /// Write a checkpoint every this many iterations (and at the end). Default 10.
    pub checkpoint_every: usize,
    /// Frozen SWAE encoder directory; none = the bundled one (`<assets>/swae`).
    pub encoder: Option<PathBuf>,
    /// The training environment (its `stage` is ignored: the curriculum sets the terrain).
    /// Default the paper's, reward included (failure penalty 600; a larger training
    /// penalty taught PPO to time out instead: docs/results/notebook/config-history.md).
    pub env: EnvConfig,
    /// PPO.
    pub ppo: PpoConfig,
    /// Curriculum.
    pub curriculum: CurriculumConfig,
    /// Behaviour-cloning warm start.
    pub warm_start: WarmStartConfig,
    /// Best-policy selection on held-out tasks.
    pub validation: ValidationConfig,
    /// Options beyond the paper, all off by default ([`ExperimentalConfig`]).
    pub experimental: ExperimentalConfig,
}

impl Default for TrainConfig {
    fn default() -> Self {
        Self {
            seed: 1,
            total_steps: 800_000,
            checkpoint_every: 10,
            encoder: None,
            env: EnvConfig::default(),
            ppo: PpoConfig::default(),
            curriculum: CurriculumConfig::default(),
            warm_start: WarmStartConfig::default(),
            validation: ValidationConfig::default(),
            experimental: ExperimentalConfig::default(),
        }
    }
}

impl TrainConfig {
    /// The defaults of `learner`: [`TrainConfig::default`] is the paper's end-to-end `rl`;
    /// `rl_residual` adds the optimistic planner with stuck recovery as the action prior,
    /// feeds its action to the network, and warm-starts on 8192 samples of it.
    pub fn for_learner(learner: Learner) -> Self {
        let mut config = Self::default();
        if learner == Learner::RlResidual {
            // The prior's action is added in policy units: the symmetric speed it was
            // designed with.
            config.ppo.speed_output = SpeedOutput::Symmetric;
            config.ppo.action_scale = [0.4, 1.0];
            config.ppo.action_prior = ActionPrior::OptimisticRecovery;
            config.ppo.prior_input = true;
            config.warm_start.samples = 8192;
        }
        config
    }

    /// Which learner this run trains (an error for a run that is neither: no prior but a
    /// planner-cloned warm start).
    pub fn learner(&self) -> Result<Learner> {
        Learner::of(self.ppo.action_prior, Some(self.warm_start.samples)).map_err(|e| {
            RlError::config(
                "warm_start.samples",
                self.warm_start.samples,
                &e.to_string(),
            )
        })
    }

    /// Checks every field.
    pub fn validate(&self) -> Result<()> {
        self.env.validate()?;
        self.ppo.validate()?;
        let adaptive = self.experimental.adaptive_curriculum.is_some();
        self.curriculum
            .validate(self.env.curriculum.len(), !adaptive)?;
        self.experimental.validate()?;
        self.warm_start.validate()?;
        if self.total_steps < self.ppo.batch_size() as u64 {
            return Err(RlError::config(
                "total_steps",
                self.total_steps,
                "must cover at least one rollout (ppo.num_envs * ppo.num_steps)",
            ));
        }
        if self.checkpoint_every == 0 {
            return Err(RlError::config("checkpoint_every", 0, "must be > 0"));
        }
        Ok(())
    }

    /// What the trained policy is: `[ppo]`'s network fields and the experimental inputs.
    pub fn policy(&self) -> PolicyConfig {
        self.ppo.policy(self.experimental.tilt_input)
    }

    /// The curriculum's name: `threshold` (the paper's) or `adaptive`.
    pub fn curriculum_name(&self) -> &'static str {
        if self.experimental.adaptive_curriculum.is_some() {
            "adaptive"
        } else {
            "threshold"
        }
    }

    /// Iterations (rollout + update) of the run.
    pub fn iterations(&self) -> usize {
        (self.total_steps / self.ppo.batch_size() as u64) as usize
    }
}
