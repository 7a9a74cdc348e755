//! The sliced Wasserstein distance (Kolouri et al., 2018) between two equally sized sample
//! sets, the regulariser of the SWAE loss.

use burn::tensor::{Device, Tensor, TensorData};
use rand::{Rng, RngExt};
use rand_distr::{Distribution, StandardNormal};

use crate::config::Prior;

/// `mean over projections and samples of |sort(a theta) - sort(b theta)|^p`: the Monte-Carlo
/// estimate of SW_p^p between the empirical distributions of the rows of `a` and `b`
/// (`[N, d]` each), with `theta` `[d, L]` unit projection directions as columns.
///
/// Differentiable in `a` (and `b`) through the sort.
pub fn sliced_wasserstein(a: Tensor<2>, b: Tensor<2>, theta: Tensor<2>, p: f32) -> Tensor<1> {
    let pa = a.matmul(theta.clone()).sort(0);
    let pb = b.matmul(theta).sort(0);
    let diff = pa - pb;
    if (p - 2.0).abs() < f32::EPSILON {
        diff.square().mean()
    } else if (p - 1.0).abs() < f32::EPSILON {
        diff.abs().mean()
    } else {
        diff.abs().powf_scalar(p).mean()
    }
}

/// `l` random unit directions in `dim` dimensions, as the columns of a `[dim, l]` matrix
/// (row-major values).
pub fn random_projections(rng: &mut impl Rng, dim: usize, l: usize) -> Vec<f32> {
    let mut cols: Vec<f32> = (0..dim * l).map(|_| StandardNormal.sample(rng)).collect();
    for j in 0..l {
        let norm = (0..dim)
            .map(|i| cols[i * l + j].powi(2))
            .sum::<f32>()
            .sqrt()
            .max(1e-12);
        for i in 0..dim {
            cols[i * l + j] /= norm;
        }
    }
    cols
}

/// `n` samples of `prior` in `dim` dimensions (row-major `[n, dim]`).
pub fn prior_samples(rng: &mut impl Rng, prior: Prior, n: usize, dim: usize) -> Vec<f32> {
    match prior {
        Prior::Normal => (0..n * dim).map(|_| StandardNormal.sample(rng)).collect(),
        Prior::Uniform => (0..n * dim)
            .map(|_| rng.random::<f32>() * 2.0 - 1.0)
            .collect(),
    }
}

/// A `[rows, cols]` tensor of `values` on `device`.
pub fn matrix(values: Vec<f32>, rows: usize, cols: usize, device: &Device) -> Tensor<2> {
    Tensor::from_data(TensorData::new(values, [rows, cols]), device)
}
