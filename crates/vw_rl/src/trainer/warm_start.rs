//! Before the first iteration: behaviour cloning of the optimistic planner (see
//! [`WarmStartConfig`]).
//!
//! [`WarmStartConfig`]: crate::WarmStartConfig

use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer};
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use vw_env::{Action, Policy as _};
use vw_policy::tensors::{tensor1, tensor2};
use vw_policy::{ACT_DIM, ActionPrior, PriorBank};

use super::Trainer;
use crate::config::WarmStartConfig;
use crate::error::{Result, RlError};
use crate::state::{WarmStartSummary, default_teacher};
use vw_env::mix_seed;

/// ChaCha8 stream of the warm start's action noise and minibatch order.
pub const WARM_START_STREAM: u64 = 42;

/// The teacher's samples: feature rows, labels (the actor's target outputs) and the
/// (scaled) rewards and done flags of the steps, all `T x N` row-major.
struct TeacherSamples {
    xs: Vec<f32>,
    ys: Vec<f32>,
    rewards: Vec<f32>,
    dones: Vec<bool>,
    /// Episodes the noisy teacher finished, and how many reached the goal.
    episodes: usize,
    goals: usize,
}

impl Trainer {
    /// Collects teacher samples with the environments spread evenly over every curriculum
    /// stage (so the cloned actor learns to drive whatever the elevation latent says, and
    /// the observation and reward statistics see every stage), fits the actor's mean to the
    /// teacher's actions and the critic to the teacher's discounted (scaled) returns, then
    /// puts the environments back on the curriculum's levels.
    pub(crate) fn warm_start(&mut self) -> Result<Option<WarmStartSummary>> {
        let ws = self.config.warm_start.clone();
        if ws.samples == 0 {
            return Ok(None);
        }
        let n = self.config.ppo.num_envs;
        let mut rng = ChaCha8Rng::seed_from_u64(mix_seed(self.config.seed, u64::MAX));
        rng.set_stream(WARM_START_STREAM);
        let stage_weights = self.config.env.curriculum.weights.clone();
        let spread: Vec<f32> = (0..n)
            .map(|i| stage_weights[i % stage_weights.len()])
            .collect();
        self.envs.set_weights(&spread)?;
        let (teacher, samples) = self.collect_teacher_samples(&ws, &mut rng)?;
        let targets = returns_to_go(&samples.rewards, &samples.dones, n, self.config.ppo.gamma);
        let (first, last) = self.fit_teacher(&samples, &targets, &ws, &mut rng)?;
        let weights = self.state.curriculum.env_weights(n);
        self.envs.set_weights(&weights)?;
        self.reset_envs()?;
        Ok(Some(WarmStartSummary {
            teacher,
            samples: targets.len(),
            teacher_episodes: samples.episodes,
            teacher_goals: samples.goals,
            first_epoch_mse: first,
            last_epoch_mse: last,
        }))
    }

    /// Drives the noisy teacher until `ws.samples` rows are collected; returns the
    /// teacher's name and its samples. The teacher is the prior itself when there is one
    /// (the actor's labels are then zero and only the critic learns; the prior's own
    /// actions are the labels), else the optimistic planner, stepped beside the (zero)
    /// prior.
    fn collect_teacher_samples(
        &mut self,
        ws: &WarmStartConfig,
        rng: &mut ChaCha8Rng,
    ) -> Result<(String, TeacherSamples)> {
        let n = self.config.ppo.num_envs;
        let d = self.features.dim();
        let noise = Normal::new(0.0f32, ws.action_noise.max(1e-6)).map_err(|e| {
            RlError::config("warm_start.action_noise", ws.action_noise, &e.to_string())
        })?;
        let teacher_kind = match self.config.ppo.action_prior {
            ActionPrior::None => ActionPrior::Optimistic,
            prior => prior,
        };
        let mut separate_teacher = (self.config.ppo.action_prior == ActionPrior::None)
            .then(|| PriorBank::new(teacher_kind, n, [1.0; ACT_DIM]));
        let teacher_name = teacher_kind
            .controller()
            .map_or_else(default_teacher, |c| c.name().to_string());
        let mut s = TeacherSamples {
            xs: Vec::with_capacity(ws.samples * d),
            ys: Vec::with_capacity(ws.samples * ACT_DIM),
            rewards: Vec::with_capacity(ws.samples),
            dones: Vec::with_capacity(ws.samples),
            episodes: 0,
            goals: 0,
        };
        let mut obs = self.envs.reset(mix_seed(self.config.seed, u64::MAX - 1))?;
        self.priors.reset_all();
        while s.ys.len() < ws.samples * ACT_DIM {
            let (prior, labels) = match separate_teacher.as_mut() {
                Some(teacher) => (self.priors.means(&obs)?, teacher.means(&obs)?),
                None => self.priors.means_and_actions(&obs)?,
            };
            let x = self.observe(&obs, &prior, true)?;
            let executed = self.label_and_perturb(&labels, &prior, &noise, rng, &mut s.ys);
            s.xs.extend_from_slice(&x);
            let step = self.envs.vec_mut().step(&executed)?;
            let done: Vec<bool> = (0..n)
                .map(|i| step.terminated[i] || step.truncated[i])
                .collect();
            for (i, (info, &d)) in step.infos.iter().zip(&done).enumerate() {
                if d {
                    if let Some(teacher) = separate_teacher.as_mut() {
                        teacher.reset(i);
                    }
                    self.priors.reset(i);
                    s.episodes += 1;
                    s.goals += usize::from(info.success);
                }
            }
            let mut r = step.rewards.clone();
            if self.config.ppo.norm_reward {
                let clip = self.config.ppo.reward_clip;
                self.state.reward_scaler.scale(&mut r, &done, clip);
            }
            s.rewards.extend_from_slice(&r);
            s.dones.extend_from_slice(&done);
            obs = step.obs;
        }
        Ok((teacher_name, s))
    }

    /// Pushes each environment's label onto `ys` and returns the actions executed: the
    /// teacher's, with Gaussian `noise`.
    fn label_and_perturb(
        &self,
        labels: &[f32],
        prior: &[f32],
        noise: &Normal<f32>,
        rng: &mut ChaCha8Rng,
        ys: &mut Vec<f32>,
    ) -> Vec<Action> {
        let scale = self.config.ppo.action_scale;
        let mut executed: Vec<Action> = Vec::with_capacity(labels.len() / ACT_DIM);
        for (label, p) in labels
            .chunks_exact(ACT_DIM)
            .zip(prior.chunks_exact(ACT_DIM))
        {
            // The label is the actor's output: in the policy's units (before
            // `action_scale`), less the prior's mean (zero with the optimistic prior).
            ys.push((label[0] / scale[0]).clamp(-1.0, 1.0) - p[0]);
            ys.push((label[1] / scale[1]).clamp(-1.0, 1.0) - p[1]);
            executed.push([
                (label[0] + noise.sample(rng)).clamp(-1.0, 1.0),
                (label[1] + noise.sample(rng)).clamp(-1.0, 1.0),
            ]);
        }
        executed
    }

    /// `ws.epochs` epochs of supervised minibatches: the actor's mean against the labels,
    /// the critic against `targets`. Returns the actor's mean squared error of the first
    /// and the last epoch.
    fn fit_teacher(
        &mut self,
        s: &TeacherSamples,
        targets: &[f32],
        ws: &WarmStartConfig,
        rng: &mut ChaCha8Rng,
    ) -> Result<(f32, f32)> {
        let d = self.features.dim();
        let mut optim = AdamConfig::new().init();
        let mut order: Vec<usize> = (0..targets.len()).collect();
        let (mut first, mut last) = (f32::NAN, f32::NAN);
        for epoch in 0..ws.epochs {
            order.shuffle(rng);
            let (mut sum, mut count) = (0.0f64, 0usize);
            for idx in order.chunks(ws.minibatch) {
                let m = idx.len();
                let mut x = Vec::with_capacity(m * d);
                let mut y = Vec::with_capacity(m * ACT_DIM);
                let mut v = Vec::with_capacity(m);
                for &j in idx {
                    x.extend_from_slice(&s.xs[j * d..(j + 1) * d]);
                    y.extend_from_slice(&s.ys[j * ACT_DIM..(j + 1) * ACT_DIM]);
                    v.push(targets[j]);
                }
                let mse = self.cloning_step(&mut optim, x, y, v, ws.learning_rate)?;
                sum += f64::from(mse) * m as f64;
                count += m;
            }
            let mse = (sum / count.max(1) as f64) as f32;
            if epoch == 0 {
                first = mse;
            }
            last = mse;
        }
        Ok((first, last))
    }

    /// One optimiser step on a minibatch of `m` rows: actor MSE against the labels `y`
    /// plus half the critic's MSE against the returns `v`. Returns the actor's MSE.
    fn cloning_step(
        &mut self,
        optim: &mut ModuleOptimizer,
        x: Vec<f32>,
        y: Vec<f32>,
        v: Vec<f32>,
        lr: f64,
    ) -> Result<f32> {
        let (m, d) = (v.len(), self.features.dim());
        let device = self.device.clone();
        let model = self.take_model()?;
        let xt = tensor2(x, m, d, &device);
        let pred = model.actor_mean(xt.clone());
        let actor_loss = (pred - tensor2(y, m, ACT_DIM, &device)).square().mean();
        let critic_loss = (model.value(xt) - tensor1(v, &device)).square().mean();
        let loss = actor_loss.clone() + critic_loss.mul_scalar(0.5);
        let value = actor_loss
            .try_into_scalar::<f32>()
            .map_err(|e| RlError::Tensor(format!("{e:?}")))?;
        if !value.is_finite() {
            self.put_model(model);
            return Err(RlError::Training(
                "non-finite behaviour-cloning loss; lower warm_start.learning_rate".into(),
            ));
        }
        let grads = GradientsParams::from_grads(loss.backward(), &model);
        self.put_model(optim.step(lr, model, grads));
        Ok(value)
    }
}

/// Discounted returns-to-go per environment of `T x n` row-major `rewards`, restarting
/// after each done; the episodes cut by the end of the collection are bootstrapped with
/// 0, a small bias the PPO iterations correct.
fn returns_to_go(rewards: &[f32], dones: &[bool], n: usize, gamma: f32) -> Vec<f32> {
    let rows = rewards.len();
    let mut targets = vec![0.0f32; rows];
    for i in 0..n {
        let mut g = 0.0f32;
        for t in (0..rows / n).rev() {
            let k = t * n + i;
            if dones[k] {
                g = 0.0;
            }
            g = rewards[k] + gamma * g;
            targets[k] = g;
        }
    }
    targets
}
