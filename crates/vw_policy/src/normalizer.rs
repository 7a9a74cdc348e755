//! Running statistics for observation normalisation (Gymnasium's
//! `NormalizeObservation`, as cleanrl uses it); the trained policy keeps its run's.

use serde::{Deserialize, Serialize};

/// Per-dimension running mean and variance (Chan et al.'s parallel update), in f64.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunningMeanStd {
    /// Mean per dimension.
    pub mean: Vec<f64>,
    /// Population variance per dimension.
    pub var: Vec<f64>,
    /// Samples seen (starts at a tiny epsilon, as Gymnasium's, so the first update wins).
    pub count: f64,
}

/// Added to the variance before the square root.
pub const VAR_EPS: f64 = 1e-8;

impl RunningMeanStd {
    /// Zero mean, unit variance over `dim` dimensions.
    pub fn new(dim: usize) -> Self {
        Self {
            mean: vec![0.0; dim],
            var: vec![1.0; dim],
            count: 1e-4,
        }
    }

    /// Dimensions.
    pub fn dim(&self) -> usize {
        self.mean.len()
    }

    /// Adds `rows` samples (`rows * dim` values, row-major).
    pub fn update(&mut self, batch: &[f32], rows: usize) {
        let d = self.dim();
        if rows == 0 || batch.len() != rows * d {
            return;
        }
        let n = rows as f64;
        let mut bmean = vec![0.0f64; d];
        for row in batch.chunks_exact(d) {
            for (m, &x) in bmean.iter_mut().zip(row) {
                *m += f64::from(x);
            }
        }
        bmean.iter_mut().for_each(|m| *m /= n);
        let mut bvar = vec![0.0f64; d];
        for row in batch.chunks_exact(d) {
            for ((v, &x), m) in bvar.iter_mut().zip(row).zip(&bmean) {
                *v += (f64::from(x) - m).powi(2);
            }
        }
        bvar.iter_mut().for_each(|v| *v /= n);
        let total = self.count + n;
        for k in 0..d {
            let delta = bmean[k] - self.mean[k];
            let m2 =
                self.var[k] * self.count + bvar[k] * n + delta * delta * self.count * n / total;
            self.mean[k] += delta * n / total;
            self.var[k] = m2 / total;
        }
        self.count = total;
    }

    /// `clip((x - mean) / sqrt(var + eps), -clip, clip)` in place, row by row.
    pub fn normalize(&self, batch: &mut [f32], clip: f32) {
        let d = self.dim();
        let inv: Vec<f64> = self
            .var
            .iter()
            .map(|v| 1.0 / (v + VAR_EPS).sqrt())
            .collect();
        for row in batch.chunks_exact_mut(d) {
            for (k, x) in row.iter_mut().enumerate() {
                let z = ((f64::from(*x) - self.mean[k]) * inv[k]) as f32;
                *x = z.clamp(-clip, clip);
            }
        }
    }

    /// Whether every statistic is finite (a loaded checkpoint is checked with this).
    pub fn is_finite(&self) -> bool {
        self.count.is_finite()
            && self.mean.iter().chain(&self.var).all(|v| v.is_finite())
            && self.var.iter().all(|&v| v >= 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn batched_updates_equal_the_whole_sample_statistics() {
        let data: Vec<f32> = (0..40).map(|i| ((i * 7) % 13) as f32 * 0.5 - 2.0).collect();
        let mut rms = RunningMeanStd::new(2);
        rms.update(&data[..16], 8);
        rms.update(&data[16..], 12);
        for k in 0..2 {
            let xs: Vec<f64> = data
                .iter()
                .skip(k)
                .step_by(2)
                .map(|&x| f64::from(x))
                .collect();
            let mean = xs.iter().sum::<f64>() / xs.len() as f64;
            let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / xs.len() as f64;
            assert!(
                (rms.mean[k] - mean).abs() < 1e-5,
                "{} vs {mean}",
                rms.mean[k]
            );
            assert!((rms.var[k] - var).abs() < 1e-4, "{} vs {var}", rms.var[k]);
        }
        let mut x = vec![rms.mean[0] as f32, 1e9];
        rms.normalize(&mut x, 5.0);
        assert!(x[0].abs() < 1e-6);
        assert_eq!(x[1], 5.0);
    }
}
