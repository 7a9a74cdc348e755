//! PPO training, top to bottom: rollout on the vector env, GAE, clipped-surrogate epochs
//! (`trainer/update.rs`), curriculum, validation (`trainer/validation.rs`), log and checkpoints.

use std::collections::{BTreeMap, VecDeque};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use burn::module::Module;
use burn::optim::{AdamConfig, ModuleOptimizer};
use burn::tensor::Device;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};
use vw_env::{Action, Observation, Termination};
use vw_policy::tensors::{tensor2, to_vec};
use vw_policy::{ACT_DIM, ActorCritic, FeatureExtractor, PriorBank, RunningMeanStd, to_env_action};
use vw_swae::FrozenEncoder;

use crate::checkpoint::{CHECKPOINT_DIR, find_checkpoint, load_checkpoint, save_checkpoint};
use crate::config::TrainConfig;
use crate::curriculum::{CurriculumState, weight_key};
use crate::envs::{TrainingEnvs, mix_seed};
use crate::error::{HookError, Result, RlError};
use crate::gae::{GaeInput, compute_gae};
use crate::loss::HALF_LN_2PI;
use crate::noise::ar1_step;
use crate::normalize::RewardScaler;
use crate::record::IterationRecord;
use crate::warm_start::WarmStartSummary;

mod action_stats;
mod update;
mod validation;

use action_stats::ActionStats;

pub use validation::{BEST_DIR, VALIDATED_DIR, Validation, validated_dir};

/// ChaCha8 stream of the action noise.
pub const NOISE_STREAM: u64 = 40;
/// ChaCha8 stream of the minibatch order.
pub const SHUFFLE_STREAM: u64 = 41;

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

/// One rollout, `T x N` row-major.
struct Rollout {
    obs: Vec<f32>,
    actions: Vec<f32>,
    /// Prior action means `[T * N, ACT_DIM]`, added to the actor's output.
    priors: Vec<f32>,
    log_probs: Vec<f32>,
    rewards: Vec<f32>,
    values: Vec<f32>,
    terminated: Vec<bool>,
    truncated: Vec<bool>,
    final_values: Vec<f32>,
}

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
    next_x: Vec<f32>,
    /// Prior action means of the current observations `[num_envs, ACT_DIM]`.
    next_prior: Vec<f32>,
    /// The prior's controllers, one per environment.
    pub(crate) priors: PriorBank,
    ep_return: Vec<f32>,
    ep_len: Vec<usize>,
    /// Exploration noise of the last step `[num_envs, ACT_DIM]` (`ppo.noise_correlation`),
    /// `None` for an environment whose episode just started.
    noise_state: Vec<Option<[f32; ACT_DIM]>>,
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
        let features = FeatureExtractor::for_config(encoder, &config.ppo.policy());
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
            config.env.curriculum.weights.clone(),
        );
        let state = TrainerState {
            iteration: 0,
            global_step: 0,
            episodes: 0,
            obs_rms: RunningMeanStd::new(features.dim()),
            reward_scaler: RewardScaler::new(p.num_envs, p.gamma),
            curriculum,
            recent_returns: BTreeMap::new(),
            best_mean_return: BTreeMap::new(),
            wall_s: 0.0,
            log: Vec::new(),
            warm_start: None,
            validations: Vec::new(),
            best_iteration: None,
        };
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
        let features = FeatureExtractor::for_config(encoder, &ck.config.ppo.policy());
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
        let envs = TrainingEnvs::new(&config.env, assets, &weights)?;
        let priors = PriorBank::new(config.ppo.action_prior, n, config.ppo.action_scale);
        std::fs::create_dir_all(run_dir).map_err(|e| RlError::io("creating", run_dir, e))?;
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
            next_x: Vec::new(),
            next_prior: Vec::new(),
            priors,
            ep_return: vec![0.0; n],
            ep_len: vec![0; n],
            noise_state: vec![None; n],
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
        self.next_x = self.observe(&obs, &prior, true)?;
        self.next_prior = prior;
        self.ep_return.iter_mut().for_each(|r| *r = 0.0);
        self.ep_len.iter_mut().for_each(|l| *l = 0);
        self.noise_state.iter_mut().for_each(|e| *e = None);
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

    /// One iteration: rollout, advantages, update, curriculum step. Returns its record.
    pub fn iterate(&mut self) -> Result<IterationRecord> {
        let t0 = Instant::now();
        let p = self.config.ppo.clone();
        let (n, steps, d) = (p.num_envs, p.num_steps, self.features.dim());
        let iteration = self.state.iteration;
        let total_iterations = self.config.iterations();
        let lr = if p.anneal_lr {
            let frac = 1.0 - iteration as f64 / total_iterations as f64;
            p.learning_rate * frac
        } else {
            p.learning_rate
        };
        let mut noise = ChaCha8Rng::seed_from_u64(mix_seed(self.config.seed, iteration as u64));
        noise.set_stream(NOISE_STREAM);

        // Rollout with the current policy, on the plain device (no autodiff graph).
        let net = self.model()?.valid();
        let plain = self.device.clone().inner();
        let log_std: Vec<f32> = to_vec(net.log_std.val())?
            .into_iter()
            .map(|l| l.max(p.min_log_std))
            .collect();
        let std: Vec<f32> = log_std.iter().map(|l| l.exp()).collect();
        let lp_const: f32 = log_std.iter().sum::<f32>() + ACT_DIM as f32 * HALF_LN_2PI;
        let mut ro = Rollout {
            obs: Vec::with_capacity(steps * n * d),
            actions: Vec::with_capacity(steps * n * ACT_DIM),
            priors: Vec::with_capacity(steps * n * ACT_DIM),
            log_probs: Vec::with_capacity(steps * n),
            rewards: Vec::with_capacity(steps * n),
            values: Vec::with_capacity(steps * n),
            terminated: Vec::with_capacity(steps * n),
            truncated: Vec::with_capacity(steps * n),
            final_values: Vec::with_capacity(steps * n),
        };
        let mut finished_returns = Vec::new();
        let mut finished_lengths = Vec::new();
        let mut finished_successes = 0usize;
        let mut ends = [0usize; 5];
        let mut action_stats = ActionStats::default();
        for _ in 0..steps {
            let x = tensor2(self.next_x.clone(), n, d, &plain);
            let prior = tensor2(self.next_prior.clone(), n, ACT_DIM, &plain);
            let mean = to_vec(net.actor_mean(x.clone()) + prior)?;
            let values = to_vec(net.value(x))?;
            let mut actions: Vec<Action> = Vec::with_capacity(n);
            for (m, last) in mean.chunks_exact(ACT_DIM).zip(&mut self.noise_state) {
                let mut a = [0.0f32; ACT_DIM];
                let mut e = [0.0f32; ACT_DIM];
                let mut lp = -lp_const;
                for k in 0..ACT_DIM {
                    let xi: f32 = StandardNormal.sample(&mut noise);
                    let eps = ar1_step(last.map(|prev| prev[k]), xi, p.noise_correlation);
                    e[k] = eps;
                    a[k] = m[k] + std[k] * eps;
                    lp -= 0.5 * eps * eps;
                }
                *last = Some(e);
                // The unclipped sample is what the log-probability refers to.
                ro.actions.extend_from_slice(&a);
                ro.log_probs.push(lp);
                actions.push(to_env_action(a, p.action_scale));
            }
            let sampled = &ro.actions[ro.actions.len() - n * ACT_DIM..];
            action_stats.record(&mean, &self.next_prior, sampled, self.priors.in_recovery());
            ro.obs.extend_from_slice(&self.next_x);
            ro.priors.extend_from_slice(&self.next_prior);
            ro.values.extend_from_slice(&values);

            let step = self.envs.vec_mut().step(&actions)?;
            let mut rewards = step.rewards.clone();
            let done: Vec<bool> = step
                .terminated
                .iter()
                .zip(&step.truncated)
                .map(|(a, b)| *a || *b)
                .collect();
            // Episode bookkeeping on the raw reward.
            #[allow(clippy::needless_range_loop)] // i indexes six parallel arrays
            for i in 0..n {
                self.ep_return[i] += step.rewards[i];
                self.ep_len[i] += 1;
                if done[i] {
                    let w = self.envs.weights()[i];
                    let success = step.infos[i].success;
                    self.state.curriculum.record(w, success);
                    let window = self.config.curriculum.window;
                    let recent = self.state.recent_returns.entry(weight_key(w)).or_default();
                    recent.push_back(self.ep_return[i]);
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
                    finished_returns.push(self.ep_return[i]);
                    finished_lengths.push(self.ep_len[i] as f32);
                    finished_successes += usize::from(success);
                    let end = match &step.infos[i].termination {
                        Some(Termination::Goal) => 0,
                        Some(Termination::RolledOver) => 1,
                        Some(Termination::OffMap) => 2,
                        Some(Termination::Fault(_)) => 4,
                        None => 3,
                    };
                    ends[end] += 1;
                    self.noise_state[i] = None;
                    self.state.episodes += 1;
                    self.ep_return[i] = 0.0;
                    self.ep_len[i] = 0;
                }
            }
            // Bootstrap values of the truncated episodes' final observations.
            let mut final_values = vec![0.0f32; n];
            let trunc: Vec<usize> = (0..n).filter(|&i| step.truncated[i]).collect();
            if !trunc.is_empty() {
                let finals: Vec<Observation> = trunc
                    .iter()
                    .filter_map(|&i| step.final_obs[i].clone())
                    .collect();
                if finals.len() != trunc.len() {
                    return Err(RlError::Training(format!(
                        "{} truncated episodes but {} final observations to bootstrap from",
                        trunc.len(),
                        finals.len()
                    )));
                }
                // The ending episode's prior steps once more (its slot is reset below).
                let fp = if self.features.prior_input() {
                    self.priors.means_at(&trunc, &finals)?
                } else {
                    Vec::new()
                };
                let fx = self.observe(&finals, &fp, false)?;
                let fv = to_vec(net.value(tensor2(fx, finals.len(), d, &plain)))?;
                for (&i, v) in trunc.iter().zip(fv) {
                    final_values[i] = v;
                }
            }
            if p.norm_reward {
                self.state
                    .reward_scaler
                    .scale(&mut rewards, &done, p.reward_clip);
            }
            ro.rewards.extend_from_slice(&rewards);
            ro.terminated.extend_from_slice(&step.terminated);
            ro.truncated.extend_from_slice(&step.truncated);
            ro.final_values.extend_from_slice(&final_values);
            // A finished episode's slot now holds the next episode's first observation.
            for (i, &d) in done.iter().enumerate() {
                if d {
                    self.priors.reset(i);
                }
            }
            let prior = self.priors.means(&step.obs)?;
            self.next_x = self.observe(&step.obs, &prior, true)?;
            self.next_prior = prior;
        }
        let last_values = to_vec(net.value(tensor2(self.next_x.clone(), n, d, &plain)))?;
        let rollout_s = t0.elapsed().as_secs_f64();

        // Advantages.
        let (advantages, returns) = compute_gae(&GaeInput {
            num_envs: n,
            rewards: &ro.rewards,
            values: &ro.values,
            terminated: &ro.terminated,
            truncated: &ro.truncated,
            final_values: &ro.final_values,
            last_values: &last_values,
            gamma: p.gamma,
            lambda: p.gae_lambda,
        });
        let explained_variance = explained_variance(&ro.values, &returns);

        // Update.
        let t1 = Instant::now();
        let stats = self.update(&ro, &advantages, &returns, lr, iteration)?;
        let update_s = t1.elapsed().as_secs_f64();

        self.state.iteration += 1;
        self.state.global_step += (n * steps) as u64;
        let weight = self.state.curriculum.weight();
        let stage = self.state.curriculum.stage();
        let success_rate = self.state.curriculum.success_rate();
        if self.state.curriculum.update(total_iterations) {
            let weights = self.state.curriculum.env_weights(n);
            self.envs.set_weights(&weights)?;
            self.reset_envs()?;
        }
        let mean = |v: &[f32]| (!v.is_empty()).then(|| v.iter().sum::<f32>() / v.len() as f32);
        let k = stats.n.max(1) as f64;
        let shares = action_stats.means();
        let wall = self.started.elapsed().as_secs_f64() + self.state.wall_s;
        let record = IterationRecord {
            iteration: self.state.iteration,
            global_step: self.state.global_step,
            stage,
            weight,
            episodes: finished_returns.len(),
            goals: ends[0],
            rollovers: ends[1],
            off_map: ends[2],
            timeouts: ends[3],
            faults: ends[4],
            episodic_return: mean(&finished_returns),
            episode_length: mean(&finished_lengths),
            success_rate_window: success_rate,
            success_rate_iteration: (!finished_returns.is_empty())
                .then(|| finished_successes as f32 / finished_returns.len() as f32),
            learning_rate: lr,
            policy_loss: (stats.policy / k) as f32,
            value_loss: (stats.value / k) as f32,
            entropy: (stats.entropy / k) as f32,
            approx_kl: (stats.approx_kl / k) as f32,
            old_approx_kl: (stats.old_approx_kl / k) as f32,
            clipfrac: (stats.clipfrac / k) as f32,
            grad_norm: (stats.grad_norm / k) as f32,
            explained_variance,
            action_std: std.iter().sum::<f32>() / std.len() as f32,
            sps: ((n * steps) as f64 / (rollout_s + update_s)) as f32,
            rollout_s,
            update_s,
            update_samples: stats.samples,
            mean_abs_net_output: shares.net,
            mean_abs_prior: shares.prior,
            clipped_fraction: shares.clipped,
            recovery_fraction: shares.recovering,
            wall_s: wall,
        };
        self.state.log.push(record.clone());
        Ok(record)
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

/// `1 - Var(returns - values) / Var(returns)` (NaN where the returns are constant).
pub fn explained_variance(values: &[f32], returns: &[f32]) -> f32 {
    let var = |v: &mut dyn Iterator<Item = f32>| {
        let xs: Vec<f64> = v.map(f64::from).collect();
        let mean = xs.iter().sum::<f64>() / xs.len().max(1) as f64;
        xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / xs.len().max(1) as f64
    };
    let vy = var(&mut returns.iter().copied());
    if vy == 0.0 {
        return f32::NAN;
    }
    let vr = var(&mut returns.iter().zip(values).map(|(r, v)| r - v));
    (1.0 - vr / vy) as f32
}
