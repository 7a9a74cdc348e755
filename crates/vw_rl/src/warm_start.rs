//! Behaviour cloning of the optimistic planner before PPO (see [`WarmStartConfig`]).
//!
//! [`WarmStartConfig`]: crate::WarmStartConfig

use burn::optim::{AdamConfig, GradientsParams};
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};
use vw_env::{Action, Policy};
use vw_planners::OptimisticPlanner;

use crate::envs::mix_seed;
use crate::error::{Result, RlError};
use crate::trainer::{ACT_DIM, Trainer, tensor2};

/// ChaCha8 stream of the warm start's action noise and minibatch order.
pub const WARM_START_STREAM: u64 = 42;

/// What the warm start did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WarmStartSummary {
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

impl Trainer {
    /// Collects teacher samples on the current environments, fits the actor's mean to the
    /// teacher's actions, and resets the environments. The observation statistics learn
    /// from the teacher's data too.
    pub(crate) fn warm_start(&mut self) -> Result<Option<WarmStartSummary>> {
        let ws = self.config.warm_start.clone();
        if ws.samples == 0 {
            return Ok(None);
        }
        let n = self.config.ppo.num_envs;
        let d = self.features.dim();
        let mut rng = ChaCha8Rng::seed_from_u64(mix_seed(self.config.seed, u64::MAX));
        rng.set_stream(WARM_START_STREAM);
        let noise = Normal::new(0.0f32, ws.action_noise.max(1e-6)).map_err(|e| {
            RlError::config("warm_start.action_noise", ws.action_noise, &e.to_string())
        })?;
        let mut teacher = OptimisticPlanner::default();
        let mut xs: Vec<f32> = Vec::with_capacity(ws.samples * d);
        let mut ys: Vec<f32> = Vec::with_capacity(ws.samples * ACT_DIM);
        let (mut episodes, mut goals) = (0usize, 0usize);
        let mut obs = self.envs.reset(mix_seed(self.config.seed, u64::MAX - 1))?;
        while ys.len() < ws.samples * ACT_DIM {
            let x = self.observe(&obs, true)?;
            let mut executed: Vec<Action> = Vec::with_capacity(n);
            for o in &obs {
                let label = teacher.act(o);
                ys.extend_from_slice(&label);
                executed.push([
                    (label[0] + noise.sample(&mut rng)).clamp(-1.0, 1.0),
                    (label[1] + noise.sample(&mut rng)).clamp(-1.0, 1.0),
                ]);
            }
            xs.extend_from_slice(&x);
            let step = self.envs.vec_mut().step(&executed)?;
            for (i, info) in step.infos.iter().enumerate() {
                if step.terminated[i] || step.truncated[i] {
                    episodes += 1;
                    goals += usize::from(info.success);
                }
            }
            obs = step.obs;
        }
        let rows = ys.len() / ACT_DIM;

        let device = self.device.clone();
        let mut optim = AdamConfig::new().init();
        let mut order: Vec<usize> = (0..rows).collect();
        let (mut first, mut last) = (f32::NAN, f32::NAN);
        for epoch in 0..ws.epochs {
            order.shuffle(&mut rng);
            let (mut sum, mut count) = (0.0f64, 0usize);
            for idx in order.chunks(ws.minibatch) {
                let m = idx.len();
                let mut x = Vec::with_capacity(m * d);
                let mut y = Vec::with_capacity(m * ACT_DIM);
                for &j in idx {
                    x.extend_from_slice(&xs[j * d..(j + 1) * d]);
                    y.extend_from_slice(&ys[j * ACT_DIM..(j + 1) * ACT_DIM]);
                }
                let model = self.take_model()?;
                let pred = model.actor_mean(tensor2(x, m, d, &device));
                let loss = (pred - tensor2(y, m, ACT_DIM, &device)).square().mean();
                let value = loss
                    .clone()
                    .try_into_scalar::<f32>()
                    .map_err(|e| RlError::Tensor(format!("{e:?}")))?;
                if !value.is_finite() {
                    self.put_model(model);
                    return Err(RlError::Training(
                        "non-finite behaviour-cloning loss; lower warm_start.learning_rate".into(),
                    ));
                }
                sum += f64::from(value) * m as f64;
                count += m;
                let grads = GradientsParams::from_grads(loss.backward(), &model);
                self.put_model(optim.step(ws.learning_rate, model, grads));
            }
            let mse = (sum / count.max(1) as f64) as f32;
            if epoch == 0 {
                first = mse;
            }
            last = mse;
        }
        self.reset_envs()?;
        Ok(Some(WarmStartSummary {
            samples: rows,
            teacher_episodes: episodes,
            teacher_goals: goals,
            first_epoch_mse: first,
            last_epoch_mse: last,
        }))
    }
}
