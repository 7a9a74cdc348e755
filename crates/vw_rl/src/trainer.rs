//! PPO training. [`Trainer::iterate`] reads top to bottom like cleanrl's
//! `ppo_continuous_action.py`, and the files of `trainer/` follow it in loop order:
//! the policy frozen for the iteration (`sampler.rs`); 1. the rollout with its episode
//! bookkeeping and final values (`rollout.rs`); 2. the advantages (`advantages.rs`);
//! 3. the update (`update.rs`); 4. the curriculum step (`curriculum.rs`); 5. the log
//! record (`log.rs`). [`Trainer::run`] adds validation (`validation.rs`) and checkpoints;
//! the optional warm start (`warm_start.rs`) runs once before the first iteration.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use burn::module::Module;
use burn::optim::{AdamConfig, ModuleOptimizer};
use burn::tensor::Device;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use vw_env::Observation;
use vw_policy::{ACT_DIM, ActorCritic, FeatureExtractor, PriorBank};
use vw_swae::FrozenEncoder;

use crate::checkpoint::{CHECKPOINT_DIR, find_checkpoint, load_checkpoint, save_checkpoint};
use crate::config::TrainConfig;
use crate::curriculum::{CurriculumState, weight_key};
use crate::envs::TrainingEnvs;
use crate::error::{HookError, Result, RlError};
use crate::state::TrainerState;
use crate::train_log::IterationRecord;
use vw_env::mix_seed;

// Before the loop.
mod warm_start;

// One iteration, in order: the policy frozen for it, then steps 1 to 5.
mod sampler;

mod rollout;

mod advantages;

mod update;

mod curriculum;

mod log;

// After an iteration.
mod validation;

use log::IterationSummary;
use rollout::RolloutBuffer;
use sampler::Sampler;

pub use advantages::explained_variance;
pub use validation::{BEST_DIR, VALIDATED_DIR, validated_dir};
pub use warm_start::WARM_START_STREAM;

/// ChaCha8 stream of the action noise.
pub const NOISE_STREAM: u64 = 40;
/// ChaCha8 stream of the minibatch order.
pub const SHUFFLE_STREAM: u64 = 41;

/// Loads the run's frozen encoder and its weights' checksum.
pub fn load_encoder(config: &TrainConfig, assets: &Path) -> Result<(Arc<FrozenEncoder>, String)> {
    Ok(vw_policy::load_encoder(config.encoder.as_deref(), assets)?)
}

/// Called after each iteration (and its checkpoint) with the state, whose `log` ends with
/// the iteration's record (progress bars, live logs). An error it returns stops the run
/// with [`RlError::Hook`].
pub type IterationHook<'a> = &'a mut dyn FnMut(&TrainerState) -> std::result::Result<(), HookError>;

/// The PPO learner and its environments.
pub struct Trainer {
    pub(crate) config: TrainConfig,
    assets: PathBuf,
    run_dir: PathBuf,
    pub(crate) features: FeatureExtractor,
    encoder_sum: String,
    pub(crate) device: Device,
    model: Option<ActorCritic>,
    optim: ModuleOptimizer,
    pub(crate) envs: TrainingEnvs,
    /// The prior's controllers, one per environment.
    pub(crate) priors: PriorBank,
    /// The rollout's rows and what carries from one rollout to the next.
    buffer: RolloutBuffer,
    pub(crate) state: TrainerState,
    started: Instant,
}

impl std::fmt::Debug for Trainer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Trainer")
            .field("run_dir", &self.run_dir)
            .field("iteration", &self.state.iteration)
            .field("global_step", &self.state.global_step)
            .finish_non_exhaustive()
    }
}

impl Trainer {
    /// A fresh run writing to `run_dir`.
    pub fn new(config: TrainConfig, assets: &Path, run_dir: &Path) -> Result<Self> {
        config.validate()?;
        let (encoder, encoder_sum) = load_encoder(&config, assets)?;
        let features = FeatureExtractor::for_config(encoder, &config.policy());
        let device = Device::default().autodiff();
        let p = &config.ppo;
        let model = ActorCritic::new(
            features.dim(),
            ACT_DIM,
            &p.hidden,
            p.init_log_std,
            config.seed,
            &device,
        );
        let optim = AdamConfig::new().with_epsilon(p.adam_eps).init();
        let curriculum = CurriculumState::new(
            config.curriculum.clone(),
            config.experimental.adaptive_curriculum,
            config.env.curriculum.weights.clone(),
        );
        let state = TrainerState::new(features.dim(), p.num_envs, p.gamma, curriculum);
        let mut trainer = Self::assemble(
            config,
            assets,
            run_dir,
            features,
            encoder_sum,
            device,
            model,
            optim,
            state,
        )?;
        trainer.state.warm_start = trainer.warm_start()?;
        Ok(trainer)
    }

    pub(crate) fn take_model(&mut self) -> Result<ActorCritic> {
        self.model
            .take()
            .ok_or_else(|| RlError::Training("the network was lost in a failed step".into()))
    }

    pub(crate) fn put_model(&mut self, model: ActorCritic) {
        self.model = Some(model);
    }

    /// Continues the run in `run_dir` from its last checkpoint (same config).
    pub fn resume(assets: &Path, run_dir: &Path) -> Result<Self> {
        let dir = find_checkpoint(run_dir).ok_or_else(|| {
            RlError::bad_checkpoint(
                run_dir,
                "no checkpoint to resume from in this run directory",
            )
        })?;
        let device = Device::default().autodiff();
        let ck = load_checkpoint(&dir, &device)?;
        let (encoder, encoder_sum) = load_encoder(&ck.config, assets)?;
        if encoder_sum != ck.manifest.encoder_fnv1a64 {
            return Err(RlError::bad_checkpoint(
                &dir,
                format!(
                    "trained with encoder {}, but the configured encoder is {encoder_sum}",
                    ck.manifest.encoder_fnv1a64
                ),
            ));
        }
        let features = FeatureExtractor::for_config(encoder, &ck.config.policy());
        let mut optim = AdamConfig::new()
            .with_epsilon(ck.config.ppo.adam_eps)
            .init();
        if let Some(bytes) = ck.optim {
            optim = optim
                .from_bytes(bytes)
                .map_err(|e| RlError::bad_checkpoint(&dir, format!("optimiser state: {e}")))?;
        }
        let state = ck.manifest.state;
        if state.reward_scaler.returns.len() != ck.config.ppo.num_envs {
            return Err(RlError::bad_checkpoint(
                &dir,
                "reward statistics do not match ppo.num_envs",
            ));
        }
        Self::assemble(
            ck.config,
            assets,
            run_dir,
            features,
            encoder_sum,
            device,
            ck.model,
            optim,
            state,
        )
    }

    #[allow(clippy::too_many_arguments)]
    fn assemble(
        config: TrainConfig,
        assets: &Path,
        run_dir: &Path,
        features: FeatureExtractor,
        encoder_sum: String,
        device: Device,
        model: ActorCritic,
        optim: ModuleOptimizer,
        state: TrainerState,
    ) -> Result<Self> {
        let n = config.ppo.num_envs;
        let weights = state.curriculum.env_weights(n);
        let envs = TrainingEnvs::new(&config.env, config.experimental.reward, assets, &weights)?;
        let priors = PriorBank::new(config.ppo.action_prior, n, config.ppo.action_scale);
        std::fs::create_dir_all(run_dir).map_err(|e| RlError::io("creating", run_dir, e))?;
        let buffer = RolloutBuffer::new(n, config.ppo.num_steps, features.dim());
        let mut trainer = Self {
            config,
            assets: assets.to_path_buf(),
            run_dir: run_dir.to_path_buf(),
            features,
            encoder_sum,
            device,
            model: Some(model),
            optim,
            envs,
            priors,
            buffer,
            state,
            started: Instant::now(),
        };
        trainer.reset_envs()?;
        Ok(trainer)
    }

    /// Resets every environment with a seed derived from the run seed, the iteration and
    /// the curriculum's level changes; unfinished episodes are dropped.
    pub(crate) fn reset_envs(&mut self) -> Result<()> {
        let salt = (self.state.iteration as u64) << 16 | self.state.curriculum.changes() as u64;
        let obs = self.envs.reset(mix_seed(self.config.seed, salt))?;
        self.priors.reset_all();
        let prior = self.priors.means(&obs)?;
        self.buffer.next_x = self.observe(&obs, &prior, true)?;
        self.buffer.next_prior = prior;
        self.buffer.restart_episodes();
        self.state
            .reward_scaler
            .returns
            .iter_mut()
            .for_each(|g| *g = 0.0);
        Ok(())
    }

    /// Normalised features of `obs` (with `prior`, the prior's means for them, when the
    /// network takes them); `update` feeds them to the running statistics first.
    pub(crate) fn observe(
        &mut self,
        obs: &[Observation],
        prior: &[f32],
        update: bool,
    ) -> Result<Vec<f32>> {
        let mut x = self.features.features(obs, prior)?;
        if self.config.ppo.norm_obs {
            if update {
                self.state.obs_rms.update(&x, obs.len());
            }
            self.state
                .obs_rms
                .normalize(&mut x, self.config.ppo.obs_clip);
        }
        Ok(x)
    }

    fn model(&self) -> Result<&ActorCritic> {
        self.model
            .as_ref()
            .ok_or_else(|| RlError::Training("the network was lost in a failed step".into()))
    }

    /// The config.
    pub fn config(&self) -> &TrainConfig {
        &self.config
    }

    /// The frozen encoder the policy's features come from (benchmarks switch its path).
    pub fn encoder(&self) -> &FrozenEncoder {
        self.features.encoder()
    }

    /// The training environments (read-only: their weights and terrains).
    pub fn envs(&self) -> &TrainingEnvs {
        &self.envs
    }

    /// The state (log, curriculum, statistics).
    pub fn state(&self) -> &TrainerState {
        &self.state
    }

    /// Whether every iteration of the budget is done.
    pub fn is_done(&self) -> bool {
        self.state.iteration >= self.config.iterations()
    }

    /// Runs iterations until the budget is spent, checkpointing every
    /// `checkpoint_every` iterations and at the end.
    pub fn run(&mut self, hook: IterationHook<'_>) -> Result<()> {
        let every = self.config.validation.every;
        if every > 0 && self.state.validations.is_empty() {
            // The starting point (the warm-started policy) is a candidate too.
            self.validate()?;
        }
        while !self.is_done() {
            self.iterate()?;
            if every > 0 && (self.state.iteration.is_multiple_of(every) || self.is_done()) {
                self.validate()?;
            }
            if self
                .state
                .iteration
                .is_multiple_of(self.config.checkpoint_every)
                || self.is_done()
            {
                self.save()?;
            }
            hook(&self.state).map_err(|source| RlError::Hook {
                iteration: self.state.iteration,
                source,
            })?;
        }
        Ok(())
    }

    /// Writes `<run>/checkpoint` now.
    pub fn save(&self) -> Result<()> {
        let mut state = self.state.clone();
        state.wall_s += self.started.elapsed().as_secs_f64();
        save_checkpoint(
            &self.run_dir.join(CHECKPOINT_DIR),
            &self.config,
            &self.model()?.valid(),
            Some(&self.optim),
            &self.encoder_sum,
            &state,
        )
    }

    /// One iteration, top to bottom: freeze the policy, 1. rollout (episode bookkeeping
    /// and truncation bootstraps on the way), 2. advantages, 3. PPO update, 4. curriculum
    /// step, 5. log record. Returns the record.
    pub fn iterate(&mut self) -> Result<IterationRecord> {
        let t0 = Instant::now();
        let iteration = self.state.iteration;
        let learning_rate = self.learning_rate(iteration);
        let mut noise = ChaCha8Rng::seed_from_u64(mix_seed(self.config.seed, iteration as u64));
        noise.set_stream(NOISE_STREAM);
        let net = self.model()?.valid();
        let plain = self.device.clone().inner();
        let (d, min_log_std) = (self.features.dim(), self.config.ppo.min_log_std);
        let mut sampler = Sampler::new(net, plain, d, min_log_std, noise)?;

        let (tally, action_stats) = self.rollout(&mut sampler)?;
        let (gamma, lambda) = (self.config.ppo.gamma, self.config.ppo.gae_lambda);
        let (advantages, returns) = self.buffer.advantages(&sampler, gamma, lambda)?;
        let explained_variance = explained_variance(&self.buffer.values, &returns);
        let rollout_s = t0.elapsed().as_secs_f64();

        let t1 = Instant::now();
        let stats = self.update(&advantages, &returns, learning_rate, iteration)?;
        let update_s = t1.elapsed().as_secs_f64();

        self.state.iteration += 1;
        self.state.global_step += (self.config.ppo.num_envs * self.config.ppo.num_steps) as u64;
        let level = self.step_curriculum()?;
        Ok(self.log_iteration(&IterationSummary {
            level,
            tally,
            stats,
            actions: action_stats.means(),
            learning_rate,
            explained_variance,
            action_std: sampler.mean_std(),
            rollout_s,
            update_s,
        }))
    }

    /// The learning rate of `iteration`: `ppo.learning_rate`, annealed linearly to 0 over
    /// the run with `ppo.anneal_lr`.
    fn learning_rate(&self, iteration: usize) -> f64 {
        let p = &self.config.ppo;
        if p.anneal_lr {
            let frac = 1.0 - iteration as f64 / self.config.iterations() as f64;
            p.learning_rate * frac
        } else {
            p.learning_rate
        }
    }

    /// The best mean episode return per curriculum stage seen so far (`None` where no
    /// full window of episodes was driven at that stage's weight).
    pub fn best_mean_return_per_stage(&self) -> Vec<Option<f32>> {
        best_per_stage(&self.state, &self.config)
    }
}

/// See [`Trainer::best_mean_return_per_stage`].
pub fn best_per_stage(state: &TrainerState, config: &TrainConfig) -> Vec<Option<f32>> {
    config
        .env
        .curriculum
        .weights
        .iter()
        .map(|&w| state.best_mean_return.get(&weight_key(w)).copied())
        .collect()
}
