//! The actor-critic: two tanh MLPs over the normalised features and a state-independent
//! log standard deviation (cleanrl's `Agent`).

use burn::module::{Module, Param};
use burn::nn::Linear;
use burn::tensor::{Device, Tensor, TensorData};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// ChaCha8 stream of the weight initialisation.
pub const INIT_STREAM: u64 = 30;

/// Features `[B, obs_dim]` -> action means `[B, act_dim]` and values `[B]`.
#[derive(Module, Debug)]
pub struct ActorCritic {
    actor: Vec<Linear>,
    critic: Vec<Linear>,
    /// Log standard deviation of each action dimension `[act_dim]`.
    pub log_std: Param<Tensor<1>>,
}

/// Orthogonal matrix `[rows, cols]` (orthonormal columns if rows >= cols, rows otherwise)
/// times `gain`, from Gram-Schmidt on Gaussian samples.
fn orthogonal(rng: &mut ChaCha8Rng, rows: usize, cols: usize, gain: f32) -> Vec<f32> {
    let (tall, short) = (rows.max(cols), rows.min(cols));
    // `short` vectors of length `tall`, made orthonormal.
    let mut q: Vec<Vec<f64>> = Vec::with_capacity(short);
    while q.len() < short {
        let mut v: Vec<f64> = (0..tall).map(|_| StandardNormal.sample(rng)).collect();
        for u in &q {
            let dot: f64 = v.iter().zip(u).map(|(a, b)| a * b).sum();
            v.iter_mut().zip(u).for_each(|(a, b)| *a -= dot * b);
        }
        let norm = v.iter().map(|a| a * a).sum::<f64>().sqrt();
        if norm > 1e-6 {
            v.iter_mut().for_each(|a| *a /= norm);
            q.push(v);
        }
    }
    let mut w = vec![0.0f32; rows * cols];
    for (j, u) in q.iter().enumerate() {
        for (i, &x) in u.iter().enumerate() {
            // rows >= cols: vector j is column j; otherwise it is row j.
            let idx = if rows >= cols {
                i * cols + j
            } else {
                j * cols + i
            };
            w[idx] = (x * f64::from(gain)) as f32;
        }
    }
    w
}

fn linear(rng: &mut ChaCha8Rng, din: usize, dout: usize, gain: f32, device: &Device) -> Linear {
    Linear {
        weight: Param::from_data(
            TensorData::new(orthogonal(rng, din, dout, gain), [din, dout]),
            device,
        ),
        bias: Some(Param::from_data(
            TensorData::new(vec![0.0f32; dout], [dout]),
            device,
        )),
    }
}

fn mlp(
    rng: &mut ChaCha8Rng,
    din: usize,
    hidden: &[usize],
    dout: usize,
    out_gain: f32,
    device: &Device,
) -> Vec<Linear> {
    let mut layers = Vec::with_capacity(hidden.len() + 1);
    let mut d = din;
    for &h in hidden {
        layers.push(linear(rng, d, h, std::f32::consts::SQRT_2, device));
        d = h;
    }
    layers.push(linear(rng, d, dout, out_gain, device));
    layers
}

fn forward_mlp(layers: &[Linear], x: Tensor<2>) -> Tensor<2> {
    let last = layers.len().saturating_sub(1);
    layers.iter().enumerate().fold(x, |h, (i, layer)| {
        let y = layer.forward(h);
        if i < last { y.tanh() } else { y }
    })
}

impl ActorCritic {
    /// A fresh network: orthogonal weights with gain sqrt(2) in hidden layers, 0.01 on the
    /// actor's output and 1 on the critic's (cleanrl's `layer_init`), zero biases, and
    /// `log_std = init_log_std`.
    pub fn new(
        obs_dim: usize,
        act_dim: usize,
        hidden: &[usize],
        init_log_std: f32,
        seed: u64,
        device: &Device,
    ) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(INIT_STREAM);
        let actor = mlp(&mut rng, obs_dim, hidden, act_dim, 0.01, device);
        let critic = mlp(&mut rng, obs_dim, hidden, 1, 1.0, device);
        let log_std = Param::from_data(
            TensorData::new(vec![init_log_std; act_dim], [act_dim]),
            device,
        );
        Self {
            actor,
            critic,
            log_std,
        }
    }

    /// Input features.
    pub fn obs_dim(&self) -> usize {
        self.actor.first().map_or(0, |l| l.weight.val().dims()[0])
    }

    /// Action dimensions.
    pub fn act_dim(&self) -> usize {
        self.log_std.val().dims()[0]
    }

    /// The actor's layers, input first: tanh after each but the last (the ONNX export
    /// copies their weights).
    pub fn actor_layers(&self) -> &[Linear] {
        &self.actor
    }

    /// Action means `[B, act_dim]` of features `[B, obs_dim]`.
    pub fn actor_mean(&self, x: Tensor<2>) -> Tensor<2> {
        forward_mlp(&self.actor, x)
    }

    /// Values `[B]` of features `[B, obs_dim]`.
    pub fn value(&self, x: Tensor<2>) -> Tensor<1> {
        let v = forward_mlp(&self.critic, x);
        let b = v.dims()[0];
        v.reshape([b])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orthogonal_init_has_orthonormal_columns_or_rows() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for (rows, cols) in [(6, 3), (3, 6), (4, 4)] {
            let w = orthogonal(&mut rng, rows, cols, 2.0);
            let (n, len) = if rows >= cols {
                (cols, rows)
            } else {
                (rows, cols)
            };
            let vecs: Vec<Vec<f32>> = (0..n)
                .map(|j| {
                    (0..len)
                        .map(|i| {
                            if rows >= cols {
                                w[i * cols + j]
                            } else {
                                w[j * cols + i]
                            }
                        })
                        .collect()
                })
                .collect();
            for a in 0..n {
                for b in 0..n {
                    let dot: f32 = vecs[a].iter().zip(&vecs[b]).map(|(x, y)| x * y).sum();
                    let want = if a == b { 4.0 } else { 0.0 };
                    assert!((dot - want).abs() < 1e-4, "{rows}x{cols}: {dot} vs {want}");
                }
            }
        }
    }

    #[test]
    fn shapes_and_initial_outputs() {
        let device = Device::default();
        let net = ActorCritic::new(5, 2, &[8, 8], -0.5, 1, &device);
        assert_eq!((net.obs_dim(), net.act_dim()), (5, 2));
        let x = Tensor::<2>::from_data(TensorData::new(vec![0.5f32; 15], [3, 5]), &device);
        let mean = net.actor_mean(x.clone());
        assert_eq!(mean.dims(), [3, 2]);
        assert_eq!(net.value(x).dims(), [3]);
        // The 0.01 output gain keeps the first actions near zero.
        let m = mean.into_data().try_to_vec::<f32>().unwrap();
        assert!(m.iter().all(|v| v.abs() < 0.1), "{m:?}");
    }
}
