//! Step 3 of an iteration, the PPO update: clipped-surrogate epochs over shuffled
//! minibatches of the rollout buffer.

use burn::module::{Module, ModuleVisitor, Param};
use burn::optim::GradientsParams;
use burn::tensor::Tensor;
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;

use vw_policy::ACT_DIM;
use vw_policy::ActorCritic;
use vw_policy::tensors::{scalar, tensor1, tensor2};

use super::rollout::RolloutBuffer;
use super::{SHUFFLE_STREAM, Trainer};
use crate::error::{Result, RlError};
use crate::loss::{LossCoefficients, LossInput, gaussian_entropy, gaussian_log_prob, ppo_loss};
use vw_env::mix_seed;

/// Per-minibatch diagnostics summed over one update (`n` minibatches, `samples` rows);
/// the iteration's record divides them by `n`.
#[derive(Debug, Default, Clone, Copy)]
pub(super) struct UpdateStats {
    pub(super) policy: f64,
    pub(super) value: f64,
    pub(super) entropy: f64,
    pub(super) approx_kl: f64,
    pub(super) old_approx_kl: f64,
    pub(super) clipfrac: f64,
    pub(super) grad_norm: f64,
    pub(super) n: usize,
    pub(super) samples: usize,
}

/// Sums squared gradients over a module's parameters.
struct GradNorm<'a> {
    grads: &'a GradientsParams,
    sum_sq: f64,
}

impl ModuleVisitor for GradNorm<'_> {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        if let Some(g) = self.grads.get::<D>(param.id) {
            self.sum_sq += f64::from(g.square().sum().into_scalar::<f32>());
        }
    }
}

/// Multiplies every gradient by `scale`.
struct GradScale<'a> {
    grads: &'a mut GradientsParams,
    scale: f32,
}

impl ModuleVisitor for GradScale<'_> {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        if let Some(g) = self.grads.remove::<D>(param.id) {
            self.grads.register(param.id, g.mul_scalar(self.scale));
        }
    }
}

/// Clips the global gradient norm to `max_norm` (PyTorch's `clip_grad_norm_`); returns the
/// norm before clipping.
fn clip_global_norm(model: &ActorCritic, grads: &mut GradientsParams, max_norm: f32) -> f32 {
    let mut norm = GradNorm { grads, sum_sq: 0.0 };
    model.visit(&mut norm);
    let total = norm.sum_sq.sqrt() as f32;
    let scale = max_norm / (total + 1e-6);
    if scale < 1.0 {
        model.visit(&mut GradScale { grads, scale });
    }
    total
}

/// One minibatch's rows of a rollout, gathered for the loss.
struct Minibatch {
    x: Vec<f32>,
    actions: Vec<f32>,
    priors: Vec<f32>,
    /// Advantages, normalised over the minibatch with `ppo.norm_adv`.
    advantages: Vec<f32>,
    log_probs: Vec<f32>,
    values: Vec<f32>,
    returns: Vec<f32>,
}

impl Minibatch {
    /// Rows `idx` of `ro` (`d` features per row) and of the advantages and returns.
    fn gather(
        ro: &RolloutBuffer,
        advantages: &[f32],
        returns: &[f32],
        idx: &[usize],
        d: usize,
        norm_adv: bool,
    ) -> Self {
        let m = idx.len();
        let mut x = Vec::with_capacity(m * d);
        let mut a = Vec::with_capacity(m * ACT_DIM);
        let mut prior = Vec::with_capacity(m * ACT_DIM);
        let mut adv = Vec::with_capacity(m);
        for &j in idx {
            x.extend_from_slice(&ro.obs[j * d..(j + 1) * d]);
            a.extend_from_slice(&ro.actions[j * ACT_DIM..(j + 1) * ACT_DIM]);
            prior.extend_from_slice(&ro.priors[j * ACT_DIM..(j + 1) * ACT_DIM]);
            adv.push(advantages[j]);
        }
        if norm_adv {
            let mean = adv.iter().sum::<f32>() / m as f32;
            // Unbiased std, as torch.std.
            let var = adv.iter().map(|v| (v - mean).powi(2)).sum::<f32>() / (m - 1) as f32;
            let inv = 1.0 / (var.sqrt() + 1e-8);
            adv.iter_mut().for_each(|v| *v = (*v - mean) * inv);
        }
        let pick = |src: &[f32]| idx.iter().map(|&j| src[j]).collect::<Vec<f32>>();
        Self {
            x,
            actions: a,
            priors: prior,
            advantages: adv,
            log_probs: pick(&ro.log_probs),
            values: pick(&ro.values),
            returns: pick(returns),
        }
    }
}

impl Trainer {
    /// Runs `ppo.update_epochs` epochs over the rollout buffer with its `advantages` and
    /// `returns` (stopping early past `ppo.target_kl`) at learning rate `lr`; returns the
    /// summed minibatch diagnostics.
    pub(super) fn update(
        &mut self,
        advantages: &[f32],
        returns: &[f32],
        lr: f64,
        iteration: usize,
    ) -> Result<UpdateStats> {
        let p = self.config.ppo.clone();
        let d = self.features.dim();
        let mut order: Vec<usize> = (0..p.batch_size()).collect();
        let mut shuffle = ChaCha8Rng::seed_from_u64(mix_seed(self.config.seed, iteration as u64));
        shuffle.set_stream(SHUFFLE_STREAM);
        let mut stats = UpdateStats::default();
        'epochs: for _ in 0..p.update_epochs {
            order.shuffle(&mut shuffle);
            for idx in order.chunks(p.minibatch_size()) {
                if idx.len() < 2 {
                    continue;
                }
                let mb = Minibatch::gather(&self.buffer, advantages, returns, idx, d, p.norm_adv);
                let approx_kl = self.minibatch_step(mb, lr, iteration, &mut stats)?;
                if p.target_kl.is_some_and(|t| approx_kl > t) {
                    break 'epochs;
                }
            }
        }
        Ok(stats)
    }

    /// One optimiser step on the clipped-surrogate loss of `mb` (gradient norm clipped
    /// to `ppo.max_grad_norm`); adds its diagnostics to `stats` and returns its approximate
    /// KL divergence.
    fn minibatch_step(
        &mut self,
        mb: Minibatch,
        lr: f64,
        iteration: usize,
        stats: &mut UpdateStats,
    ) -> Result<f32> {
        let p = &self.config.ppo;
        let (min_log_std, max_grad_norm) = (p.min_log_std, p.max_grad_norm);
        let coef = LossCoefficients {
            clip_coef: p.clip_coef,
            clip_vloss: p.clip_vloss,
            ent_coef: p.ent_coef,
            vf_coef: p.vf_coef,
        };
        let (m, d) = (mb.advantages.len(), self.features.dim());
        let device = self.device.clone();
        let model = self.take_model()?;
        let xt = tensor2(mb.x, m, d, &device);
        let mean = model.actor_mean(xt.clone()) + tensor2(mb.priors, m, ACT_DIM, &device);
        let new_values = model.value(xt);
        let log_std = model.log_std.val().clamp_min(min_log_std);
        let new_log_prob = gaussian_log_prob(
            tensor2(mb.actions, m, ACT_DIM, &device),
            mean,
            log_std.clone(),
        );
        let out = ppo_loss(
            LossInput {
                new_log_prob,
                old_log_prob: tensor1(mb.log_probs, &device),
                advantages: tensor1(mb.advantages, &device),
                new_values,
                old_values: tensor1(mb.values, &device),
                returns: tensor1(mb.returns, &device),
                entropy: gaussian_entropy(log_std),
            },
            coef,
        );
        let total = scalar(out.total.clone())?;
        if !total.is_finite() {
            self.put_model(model);
            return Err(RlError::Training(format!(
                "non-finite loss at iteration {iteration}; lower ppo.learning_rate"
            )));
        }
        let approx_kl = scalar(out.approx_kl)?;
        stats.policy += f64::from(scalar(out.policy)?);
        stats.value += f64::from(scalar(out.value)?);
        stats.entropy += f64::from(scalar(out.entropy)?);
        stats.approx_kl += f64::from(approx_kl);
        stats.old_approx_kl += f64::from(scalar(out.old_approx_kl)?);
        stats.clipfrac += f64::from(scalar(out.clipfrac)?);
        stats.n += 1;
        stats.samples += m;
        let mut grads = GradientsParams::from_grads(out.total.backward(), &model);
        stats.grad_norm += f64::from(clip_global_norm(&model, &mut grads, max_grad_norm));
        let stepped = self.optim.step(lr, model, grads);
        self.put_model(stepped);
        Ok(approx_kl)
    }
}
