//! The settings of a trained policy that driving needs: the slice of a run's `[ppo]`
//! table that shapes the network, its input and its output.

use serde::{Deserialize, Serialize};

use crate::action_map::{ActionMap, SpeedOutput};
use crate::error::{AgentError, Result};
use crate::prior::ActionPrior;

/// Action dimensions: `[speed, steering]`.
pub const ACT_DIM: usize = 2;
/// Most hidden layers a policy may have (a bound, so that a bad config is an error
/// rather than an allocation that aborts the process).
const MAX_LAYERS: usize = 16;
/// Widest hidden layer a policy may have.
const MAX_WIDTH: usize = 4096;

/// What a trained policy is, as its run's `[ppo]` table (and `experimental.tilt_input`)
/// records it (`vw_rl::PpoConfig` holds the same fields with their defaults and reasons;
/// this is the part a deployed policy reads). Every field is required but the two added
/// after the first release, which read as `false` when absent (their networks never saw
/// those inputs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PolicyConfig {
    /// Hidden layer widths of the actor and of the critic (tanh).
    pub hidden: Vec<usize>,
    /// Initial log standard deviation (shapes the parameter, not the deterministic action).
    pub init_log_std: f32,
    /// Scale from the actor's `[-1, 1]` outputs to the environment's `[speed, steering]`.
    pub action_scale: [f32; ACT_DIM],
    /// How the speed output maps onto the speed command (absent in checkpoints written
    /// before the field: `symmetric`, the layout they were trained with).
    #[serde(default)]
    pub speed_output: SpeedOutput,
    /// Fixed controller the actor's output is added to.
    pub action_prior: ActionPrior,
    /// The network also sees the prior's action mean (ignored without a prior).
    #[serde(default)]
    pub prior_input: bool,
    /// The network also sees the chassis roll and pitch (a run's `experimental.tilt_input`,
    /// so not read from `[ppo]`).
    #[serde(default, skip_deserializing)]
    pub tilt_input: bool,
    /// Observations are normalised with the run's running statistics.
    pub norm_obs: bool,
    /// Normalised observations are clipped to +-this.
    pub obs_clip: f32,
}

impl PolicyConfig {
    /// Whether feature rows carry the prior's action (a prior, and `prior_input`).
    pub fn feeds_prior(&self) -> bool {
        self.prior_input && self.action_prior != ActionPrior::None
    }

    /// From actor outputs to environment actions.
    pub fn action_map(&self) -> ActionMap {
        ActionMap::new(self.action_scale, self.speed_output)
    }

    /// Checks every field's range (field names as in the run's TOML, `ppo.` first).
    pub fn validate(&self) -> Result<()> {
        if self.speed_output != SpeedOutput::Symmetric && self.action_prior != ActionPrior::None {
            return Err(AgentError::config(
                "ppo.speed_output",
                self.speed_output.name(),
                "must be symmetric with an action prior (the prior's action is added in policy units)",
            ));
        }
        vw_range::positive("ppo.obs_clip", self.obs_clip)?;
        if !self.init_log_std.is_finite() {
            return Err(AgentError::config(
                "ppo.init_log_std",
                self.init_log_std,
                "must be finite",
            ));
        }
        if self
            .action_scale
            .iter()
            .any(|&a| !(a.is_finite() && a > 0.0 && a <= 1.0))
        {
            return Err(AgentError::config(
                "ppo.action_scale",
                format!("{:?}", self.action_scale),
                "each must be in (0, 1]",
            ));
        }
        if self.speed_output == SpeedOutput::Cruise
            && self.action_scale[0] > 1.0 - crate::action_map::CRUISE_SPEED
        {
            return Err(AgentError::config(
                "ppo.action_scale",
                format!("{:?}", self.action_scale),
                "the speed scale must be at most 0.7 with speed_output = \"cruise\" (0.3 + scale is its top speed)",
            ));
        }
        if self.hidden.is_empty()
            || self.hidden.len() > MAX_LAYERS
            || self.hidden.iter().any(|&w| w == 0 || w > MAX_WIDTH)
        {
            return Err(AgentError::config(
                "ppo.hidden",
                format!("{:?}", self.hidden),
                "needs 1 to 16 layers, every width in 1..=4096",
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config(hidden: Vec<usize>) -> PolicyConfig {
        PolicyConfig {
            hidden,
            init_log_std: -1.0,
            action_scale: [0.4, 1.0],
            speed_output: SpeedOutput::Symmetric,
            action_prior: ActionPrior::None,
            prior_input: false,
            tilt_input: false,
            norm_obs: true,
            obs_clip: 10.0,
        }
    }

    #[test]
    fn hidden_widths_are_bounded_before_anything_is_allocated() {
        assert!(config(vec![64, 64]).validate().is_ok());
        for bad in [vec![], vec![0], vec![1 << 32], vec![8; 17]] {
            let err = config(bad.clone()).validate().unwrap_err().to_string();
            assert!(err.contains("ppo.hidden"), "{bad:?}: {err}");
        }
    }

    #[test]
    fn a_forward_speed_output_is_refused_over_a_prior() {
        let mut c = config(vec![64]);
        c.speed_output = SpeedOutput::Forward;
        assert!(c.validate().is_ok());
        c.action_prior = ActionPrior::OptimisticRecovery;
        let err = c.validate().unwrap_err().to_string();
        assert!(err.contains("ppo.speed_output"), "{err}");
    }

    #[test]
    fn a_cruise_speed_must_not_pass_the_top_speed() {
        let mut c = config(vec![64]);
        c.speed_output = SpeedOutput::Cruise;
        c.action_scale = [0.7, 1.0];
        assert!(c.validate().is_ok());
        c.action_scale = [0.75, 1.0];
        let err = c.validate().unwrap_err().to_string();
        assert!(
            err.contains("ppo.action_scale") && err.contains("0.7"),
            "{err}"
        );
    }
}
