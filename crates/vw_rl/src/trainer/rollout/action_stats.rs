//! What a rollout's actions were made of: the network's share against the prior's, how
//! often the action box clipped them, and how often the prior was in stuck recovery. For
//! `rl` (no prior) the prior's share and the recovery fraction are 0.

use vw_policy::ACT_DIM;

/// Sums over one rollout; [`ActionStats::means`] turns them into the logged figures.
#[derive(Debug, Default)]
pub(in crate::trainer) struct ActionStats {
    net_abs: f64,
    prior_abs: f64,
    clipped: usize,
    recovering: usize,
    actions: usize,
}

/// The logged figures of one rollout.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(in crate::trainer) struct ActionMeans {
    /// Mean |network output| per action component (policy units).
    pub net: f32,
    /// Mean |prior action| per action component (policy units).
    pub prior: f32,
    /// Fraction of the sampled actions with a component outside `[-1, 1]`.
    pub clipped: f32,
    /// Fraction of the environment steps the prior spent in stuck recovery.
    pub recovering: f32,
}

impl ActionStats {
    /// One control step of every environment: the actor's means (prior included),
    /// the priors, the sampled actions (all `[n, ACT_DIM]` row-major) and how many
    /// environments' priors were recovering.
    pub(in crate::trainer) fn record(
        &mut self,
        means: &[f32],
        priors: &[f32],
        sampled: &[f32],
        recovering: usize,
    ) {
        for (m, p) in means.iter().zip(priors) {
            self.net_abs += f64::from((m - p).abs());
            self.prior_abs += f64::from(p.abs());
        }
        for a in sampled.chunks_exact(ACT_DIM) {
            self.clipped += usize::from(a.iter().any(|v| v.abs() > 1.0));
            self.actions += 1;
        }
        self.recovering += recovering;
    }

    /// The figures (zeros before any step).
    pub(in crate::trainer) fn means(&self) -> ActionMeans {
        let n = self.actions.max(1) as f64;
        let components = n * ACT_DIM as f64;
        ActionMeans {
            net: (self.net_abs / components) as f32,
            prior: (self.prior_abs / components) as f32,
            clipped: (self.clipped as f64 / n) as f32,
            recovering: (self.recovering as f64 / n) as f32,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shares_clipping_and_recovery_are_counted_per_action() {
        let mut s = ActionStats::default();
        // Two environments: net output (0.2, -0.4) over prior (0.5, 0.1); then a net
        // output of (0, 0) over prior (-0.3, 0.3); the second sample leaves the box.
        s.record(
            &[0.7, -0.3, -0.3, 0.3],
            &[0.5, 0.1, -0.3, 0.3],
            &[0.9, -0.2, -1.2, 0.3],
            1,
        );
        let m = s.means();
        assert!((m.net - 0.15).abs() < 1e-6, "{m:?}");
        assert!((m.prior - 0.3).abs() < 1e-6, "{m:?}");
        assert!((m.clipped - 0.5).abs() < 1e-6, "{m:?}");
        assert!((m.recovering - 0.5).abs() < 1e-6, "{m:?}");
    }
}
