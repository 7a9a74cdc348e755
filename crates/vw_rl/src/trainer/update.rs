//! The PPO update: clipped-surrogate epochs over shuffled minibatches of one rollout.

use burn::module::{Module, ModuleVisitor, Param};
use burn::optim::GradientsParams;
use burn::tensor::Tensor;
use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;

use vw_policy::ACT_DIM;
use vw_policy::ActorCritic;
use vw_policy::tensors::{scalar, tensor1, tensor2};

use super::{Rollout, SHUFFLE_STREAM, Trainer};
use crate::envs::mix_seed;
use crate::error::{Result, RlError};
use crate::loss::{LossCoefficients, LossInput, gaussian_entropy, gaussian_log_prob, ppo_loss};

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

impl Trainer {
    /// Runs `ppo.update_epochs` epochs over `ro` (stopping early past `ppo.target_kl`) at
    /// learning rate `lr`; returns the summed minibatch diagnostics.
    pub(super) fn update(
        &mut self,
        ro: &Rollout,
        advantages: &[f32],
        returns: &[f32],
        lr: f64,
        iteration: usize,
    ) -> Result<UpdateStats> {
        let p = self.config.ppo.clone();
        let d = self.features.dim();
        let batch = p.batch_size();
        let mb = p.minibatch_size();
        let coef = LossCoefficients {
            clip_coef: p.clip_coef,
            clip_vloss: p.clip_vloss,
            ent_coef: p.ent_coef,
            vf_coef: p.vf_coef,
        };
        let mut order: Vec<usize> = (0..batch).collect();
        let mut shuffle = ChaCha8Rng::seed_from_u64(mix_seed(self.config.seed, iteration as u64));
        shuffle.set_stream(SHUFFLE_STREAM);
        let mut stats = UpdateStats::default();
        let device = self.device.clone();
        'epochs: for _ in 0..p.update_epochs {
            order.shuffle(&mut shuffle);
            for idx in order.chunks(mb) {
                if idx.len() < 2 {
                    continue;
                }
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
                if p.norm_adv {
                    let mean = adv.iter().sum::<f32>() / m as f32;
                    // Unbiased std, as torch.std.
                    let var = adv.iter().map(|v| (v - mean).powi(2)).sum::<f32>() / (m - 1) as f32;
                    let inv = 1.0 / (var.sqrt() + 1e-8);
                    adv.iter_mut().for_each(|v| *v = (*v - mean) * inv);
                }
                let pick = |src: &[f32]| idx.iter().map(|&j| src[j]).collect::<Vec<f32>>();
                let model = self.take_model()?;
                let xt = tensor2(x, m, d, &device);
                let mean = model.actor_mean(xt.clone()) + tensor2(prior, m, ACT_DIM, &device);
                let new_values = model.value(xt);
                let log_std = model.log_std.val().clamp_min(p.min_log_std);
                let new_log_prob =
                    gaussian_log_prob(tensor2(a, m, ACT_DIM, &device), mean, log_std.clone());
                let out = ppo_loss(
                    LossInput {
                        new_log_prob,
                        old_log_prob: tensor1(pick(&ro.log_probs), &device),
                        advantages: tensor1(adv, &device),
                        new_values,
                        old_values: tensor1(pick(&ro.values), &device),
                        returns: tensor1(pick(returns), &device),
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
                stats.grad_norm += f64::from(clip_global_norm(&model, &mut grads, p.max_grad_norm));
                let stepped = self.optim.step(lr, model, grads);
                self.put_model(stepped);
                if p.target_kl.is_some_and(|t| approx_kl > t) {
                    break 'epochs;
                }
            }
        }
        Ok(stats)
    }
}
