//! Training options beyond the paper, each off in every default, in one `[experimental]`
//! table of the run config. Each is here because a committed result measured it
//! (docs/results/ABLATIONS.md); none is part of the `rl` or `rl_residual` learners.
//!
//! ```toml
//! [experimental]
//! tilt_input = false        # roll and pitch as policy input (ablations imu_*)
//! keep_each = false         # export every validated policy
//!
//! [experimental.reward]     # extra reward terms, all 0 = the paper's reward
//! tilt_weight = 0.0         # tilt*, metre*
//! tilt_basis = "step"
//! speed_rate_weight = 0.0   # rate*, speed30*
//! tilt_rate_weight = 0.0    # trate*
//! tilt_rate_basis = "step"
//!
//! [experimental.adaptive_curriculum]   # present: the adaptive curriculum
//! start = 0.25              # (docs/results/reproduce_adaptive)
//! step = 0.05
//! raise_above = 0.8
//! lower_below = 0.5
//! ```

use serde::{Deserialize, Serialize};
use vw_env::RewardShaping;

use vw_range::{positive, unit};

use crate::error::{Result, RlError};

/// The `[experimental]` table. Default: every option off (the paper's setting).
#[derive(
    Debug, Clone, PartialEq, Default, Serialize, Deserialize, documented::DocumentedFields,
)]
#[serde(default, deny_unknown_fields)]
pub struct ExperimentalConfig {
    /// The actor and critic also see the chassis roll and pitch (rad, 2 values at the end
    /// of the row), as an IMU on the robot reads them. The paper's input is the elevation
    /// map, heading error and speed; the map's heights are relative to the ground under
    /// the vehicle, so the policy cannot tell how far it already leans. Default false.
    pub tilt_input: bool,
    /// Also export every validated policy to `<run>/validated/iter_<NNNN>/` (about 70 kB
    /// each), to study or re-select checkpoints after training; the run itself is
    /// unchanged. Default false.
    pub keep_each: bool,
    /// Extra reward terms ([`RewardShaping`]), handed to every training environment.
    /// Validation still scores the paper's reward. Default: none.
    pub reward: RewardShaping,
    /// The paper's future work: the interpolation weight `w` moves continuously up or
    /// down with the recent success rate instead of the threshold stages. Default none
    /// (the paper's threshold curriculum, `[curriculum]`).
    pub adaptive_curriculum: Option<AdaptiveCurriculum>,
}

/// The adaptive curriculum's parameters (it shares `[curriculum]`'s `window` and
/// `replay_fraction`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, documented::DocumentedFields)]
#[serde(default, deny_unknown_fields)]
pub struct AdaptiveCurriculum {
    /// The first weight. Default 0.25 (stage 1).
    pub start: f32,
    /// Change of `w` per decision. Default 0.05.
    pub step: f32,
    /// Raise `w` when the recent success rate is above this. Default 0.8.
    pub raise_above: f32,
    /// Lower `w` when the recent success rate is below this. Default 0.5.
    pub lower_below: f32,
}

impl Default for AdaptiveCurriculum {
    fn default() -> Self {
        Self {
            start: 0.25,
            step: 0.05,
            raise_above: 0.8,
            lower_below: 0.5,
        }
    }
}

impl AdaptiveCurriculum {
    /// Checks every field (names as in the run's TOML).
    pub fn validate(&self) -> Result<()> {
        let at = |k: &str| format!("experimental.adaptive_curriculum.{k}");
        unit(&at("start"), self.start)?;
        unit(&at("raise_above"), self.raise_above)?;
        unit(&at("lower_below"), self.lower_below)?;
        positive(&at("step"), self.step)?;
        if self.lower_below > self.raise_above {
            return Err(RlError::config(
                "experimental.adaptive_curriculum.lower_below",
                self.lower_below,
                "must not exceed raise_above",
            ));
        }
        Ok(())
    }
}

impl ExperimentalConfig {
    /// Whether every option is off: the paper's setting.
    pub fn is_off(&self) -> bool {
        *self == Self::default()
    }

    /// Checks every field.
    pub fn validate(&self) -> Result<()> {
        self.reward.validate()?;
        if let Some(a) = &self.adaptive_curriculum {
            a.validate()?;
        }
        Ok(())
    }
}
