//! Temporally correlated exploration noise (`ppo.noise_correlation`).

/// One step of a stationary AR(1) process with unit variance:
/// `rho * prev + sqrt(1 - rho^2) * xi` for standard normal `xi`, or `xi` itself at an
/// episode's first step (`prev` `None`) and for white noise (`rho` 0). Every step is then
/// N(0, 1), so a Gaussian policy's per-step log-probability is unchanged.
pub fn ar1_step(prev: Option<f32>, xi: f32, rho: f32) -> f32 {
    match prev {
        Some(p) if rho > 0.0 => rho * p + (1.0 - rho * rho).sqrt() * xi,
        _ => xi,
    }
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, StandardNormal};

    use super::*;

    #[test]
    fn unit_variance_and_lag_one_correlation_rho() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for rho in [0.0f32, 0.5, 0.9] {
            let mut prev = None;
            let xs: Vec<f64> = (0..200_000)
                .map(|_| {
                    let x = ar1_step(prev, StandardNormal.sample(&mut rng), rho);
                    prev = Some(x);
                    f64::from(x)
                })
                .collect();
            let n = xs.len() as f64;
            let mean = xs.iter().sum::<f64>() / n;
            let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
            let lag1 = xs
                .windows(2)
                .map(|w| (w[0] - mean) * (w[1] - mean))
                .sum::<f64>()
                / (n - 1.0)
                / var;
            assert!((var - 1.0).abs() < 0.05, "rho {rho}: variance {var}");
            assert!(
                (lag1 - f64::from(rho)).abs() < 0.02,
                "rho {rho}: lag-1 {lag1}"
            );
        }
    }

    #[test]
    fn white_noise_and_episode_starts_pass_the_sample_through() {
        assert_eq!(ar1_step(Some(5.0), 0.25, 0.0), 0.25);
        assert_eq!(ar1_step(None, 0.25, 0.9), 0.25);
    }
}
