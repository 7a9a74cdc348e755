//! The PPO objective: clipped surrogate, (clipped) value loss, entropy bonus, and the
//! diagnostics cleanrl logs.

use burn::tensor::Tensor;

/// `0.5 * ln(2 pi)`.
pub(crate) const HALF_LN_2PI: f32 = 0.918_938_5;

/// Log-density `[B]` of `actions` `[B, A]` under `N(mean [B, A], exp(log_std [A]))`,
/// summed over action dimensions.
pub fn gaussian_log_prob(actions: Tensor<2>, mean: Tensor<2>, log_std: Tensor<1>) -> Tensor<1> {
    let [b, a] = mean.dims();
    let log_std = log_std.unsqueeze::<2>().expand([b, a]);
    let z = (actions - mean) * log_std.clone().neg().exp();
    let per_dim = z.square().mul_scalar(-0.5) - log_std.add_scalar(HALF_LN_2PI);
    per_dim.sum_dim(1).reshape([b])
}

/// Entropy of the diagonal Gaussian (the same for every state): `sum(log_std + 0.5 +
/// 0.5 ln 2 pi)`, shape `[1]`.
pub fn gaussian_entropy(log_std: Tensor<1>) -> Tensor<1> {
    log_std.add_scalar(0.5 + HALF_LN_2PI).sum()
}

/// Coefficients of the objective.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LossCoefficients {
    /// Surrogate (and value) clipping range.
    pub clip_coef: f32,
    /// Clip the value loss around the old values.
    pub clip_vloss: bool,
    /// Entropy bonus weight.
    pub ent_coef: f32,
    /// Value loss weight.
    pub vf_coef: f32,
}

/// One minibatch's inputs, each `[B]` (entropy `[1]`).
#[derive(Debug, Clone)]
pub struct LossInput {
    /// Log-probabilities of the stored actions under the current policy.
    pub new_log_prob: Tensor<1>,
    /// Log-probabilities when the actions were sampled.
    pub old_log_prob: Tensor<1>,
    /// Advantages (normalised if configured).
    pub advantages: Tensor<1>,
    /// Current critic values.
    pub new_values: Tensor<1>,
    /// Critic values at sampling time.
    pub old_values: Tensor<1>,
    /// GAE returns.
    pub returns: Tensor<1>,
    /// Policy entropy.
    pub entropy: Tensor<1>,
}

/// The objective and its parts (`[1]` tensors; `total` carries the gradient).
#[derive(Debug, Clone)]
pub struct LossOutput {
    /// `policy - ent_coef * entropy + vf_coef * value`.
    pub total: Tensor<1>,
    /// Clipped surrogate loss `mean(max(-A r, -A clip(r, 1-e, 1+e)))`.
    pub policy: Tensor<1>,
    /// `0.5 * mean(max((V - R)^2, (V_clip - R)^2))` (or unclipped).
    pub value: Tensor<1>,
    /// Mean entropy.
    pub entropy: Tensor<1>,
    /// `mean((r - 1) - ln r)` (Schulman's unbiased low-variance KL estimator).
    pub approx_kl: Tensor<1>,
    /// `mean(-ln r)`.
    pub old_approx_kl: Tensor<1>,
    /// Fraction of samples with `|r - 1| > clip_coef`.
    pub clipfrac: Tensor<1>,
}

/// PPO's loss on one minibatch.
pub fn ppo_loss(input: LossInput, c: LossCoefficients) -> LossOutput {
    let log_ratio = input.new_log_prob - input.old_log_prob;
    let ratio = log_ratio.clone().exp();
    let approx_kl = (ratio.clone().sub_scalar(1.0) - log_ratio.clone())
        .mean()
        .detach();
    let old_approx_kl = log_ratio.neg().mean().detach();
    let clipfrac = ratio
        .clone()
        .sub_scalar(1.0)
        .abs()
        .greater_elem(c.clip_coef)
        .float()
        .mean()
        .detach();

    let adv = input.advantages;
    let pg1 = adv.clone().neg() * ratio.clone();
    let pg2 = adv.neg() * ratio.clamp(1.0 - c.clip_coef, 1.0 + c.clip_coef);
    let policy = pg1.max_pair(pg2).mean();

    let unclipped = (input.new_values.clone() - input.returns.clone()).square();
    let value = if c.clip_vloss {
        let clipped = input.old_values.clone()
            + (input.new_values - input.old_values).clamp(-c.clip_coef, c.clip_coef);
        let clipped = (clipped - input.returns).square();
        unclipped.max_pair(clipped).mean().mul_scalar(0.5)
    } else {
        unclipped.mean().mul_scalar(0.5)
    };
    let entropy = input.entropy.mean();
    let total = policy.clone() - entropy.clone().mul_scalar(c.ent_coef)
        + value.clone().mul_scalar(c.vf_coef);
    LossOutput {
        total,
        policy,
        value,
        entropy,
        approx_kl,
        old_approx_kl,
        clipfrac,
    }
}

#[cfg(test)]
mod tests {
    use burn::tensor::{Device, TensorData};

    use super::*;

    fn t(v: &[f32]) -> Tensor<1> {
        Tensor::from_data(TensorData::new(v.to_vec(), [v.len()]), &Device::default())
    }

    fn s(x: Tensor<1>) -> f32 {
        x.into_scalar::<f32>()
    }

    /// Two samples, clip 0.2:
    /// - sample 0: ratio e^0.5 = 1.6487, A = 1: max(-1.6487, -1.2) = -1.2 (clipped)
    /// - sample 1: ratio e^-0.5 = 0.6065, A = -2: max(1.2131, 1.6) = 1.6 (clipped)
    ///
    /// policy = (-1.2 + 1.6) / 2 = 0.2. Values: new [1, 3], old [0.5, 3.5], returns [2, 2];
    /// clipped values [0.7, 3.3]: max(1, 1.69) = 1.69, max(1, 1.69) = 1.69, value =
    /// 0.5 * 1.69 = 0.845. Entropy 1.5: total = 0.2 - 0.01 * 1.5 + 0.5 * 0.845 = 0.6075.
    #[test]
    fn clipped_loss_matches_a_hand_computed_example() {
        let out = ppo_loss(
            LossInput {
                new_log_prob: t(&[0.0, -1.0]),
                old_log_prob: t(&[-0.5, -0.5]),
                advantages: t(&[1.0, -2.0]),
                new_values: t(&[1.0, 3.0]),
                old_values: t(&[0.5, 3.5]),
                returns: t(&[2.0, 2.0]),
                entropy: t(&[1.5]),
            },
            LossCoefficients {
                clip_coef: 0.2,
                clip_vloss: true,
                ent_coef: 0.01,
                vf_coef: 0.5,
            },
        );
        assert!((s(out.policy) - 0.2).abs() < 1e-5);
        assert!((s(out.value) - 0.845).abs() < 1e-5);
        assert!((s(out.total) - 0.6075).abs() < 1e-5);
        assert!((s(out.clipfrac) - 1.0).abs() < 1e-6);
        // approx_kl = mean(r - 1 - ln r) = ((1.6487 - 1 - 0.5) + (0.6065 - 1 + 0.5)) / 2
        let want = ((0.5f32.exp() - 1.5) + ((-0.5f32).exp() - 0.5)) / 2.0;
        assert!((s(out.approx_kl) - want).abs() < 1e-5);
    }

    /// Inside the clip range nothing is clipped: policy = -mean(A r).
    #[test]
    fn unclipped_region_is_the_plain_surrogate() {
        let out = ppo_loss(
            LossInput {
                new_log_prob: t(&[0.1, 0.0]),
                old_log_prob: t(&[0.0, 0.0]),
                advantages: t(&[2.0, 1.0]),
                new_values: t(&[0.0, 0.0]),
                old_values: t(&[0.0, 0.0]),
                returns: t(&[1.0, 3.0]),
                entropy: t(&[0.0]),
            },
            LossCoefficients {
                clip_coef: 0.2,
                clip_vloss: false,
                ent_coef: 0.0,
                vf_coef: 1.0,
            },
        );
        let want = -(2.0 * 0.1f32.exp() + 1.0) / 2.0;
        assert!((s(out.policy) - want).abs() < 1e-5);
        assert!((s(out.value) - 2.5).abs() < 1e-6);
        assert_eq!(s(out.clipfrac), 0.0);
    }

    #[test]
    fn gaussian_log_prob_and_entropy() {
        let device = Device::default();
        let a = Tensor::<2>::from_data(TensorData::new(vec![1.0f32, 0.0], [1, 2]), &device);
        let m = Tensor::<2>::from_data(TensorData::new(vec![0.0f32, 0.0], [1, 2]), &device);
        let ls = t(&[0.0, 2.0f32.ln()]);
        // N(0,1) at 1: -0.5 - 0.9189; N(0,2) at 0: -ln 2 - 0.9189.
        let want = -0.5 - 2.0 * HALF_LN_2PI - 2.0f32.ln();
        let lp = gaussian_log_prob(a, m, ls.clone())
            .into_data()
            .try_to_vec::<f32>()
            .unwrap();
        assert!((lp[0] - want).abs() < 1e-5, "{lp:?} vs {want}");
        let h = s(gaussian_entropy(ls));
        assert!((h - (2.0f32.ln() + 1.0 + 2.0 * HALF_LN_2PI)).abs() < 1e-5);
    }
}
