//! The action prior: a fixed controller whose action the actor's output is added to
//! (residual policy learning; Silver et al. 2018, Johannink et al. 2019).
//!
//! With the optimistic planner as prior, the actor's near-zero initial output (cleanrl's
//! 0.01 output gain) makes the untrained policy the planner itself, exactly, and PPO
//! learns only the correction: where to leave the straight line, when to slow down. A
//! behaviour-cloned copy of the planner (the warm start) is only approximately the planner
//! and measured worse than it on stages 3-4.

use serde::{Deserialize, Serialize};
use vw_env::{Observation, Policy};
use vw_planners::{OptimisticConfig, OptimisticPlanner};

use crate::trainer::ACT_DIM;

/// What the actor's mean is added to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ActionPrior {
    /// Nothing: the actor's output is the action mean (the paper, cleanrl).
    #[default]
    None,
    /// The optimistic planner at its documented defaults (cruise 30 % of top speed,
    /// steering 2 per radian of heading error).
    Optimistic,
}

impl ActionPrior {
    /// Prior action means `[obs.len(), ACT_DIM]`, row-major, in the policy's units (the
    /// environment's normalised action divided by `action_scale`, so that the sum with
    /// the actor's output is clipped and scaled like any policy output).
    pub fn means(self, obs: &[Observation], action_scale: [f32; ACT_DIM]) -> Vec<f32> {
        match self {
            Self::None => vec![0.0; obs.len() * ACT_DIM],
            Self::Optimistic => {
                let mut planner = OptimisticPlanner::new(OptimisticConfig::default());
                obs.iter()
                    .flat_map(|o| {
                        let a = planner.act(o);
                        [a[0] / action_scale[0], a[1] / action_scale[1]]
                    })
                    .collect()
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn obs(h: f32) -> Observation {
        Observation {
            heading_error: h,
            speed: 0.0,
            crop: vec![],
        }
    }

    #[test]
    fn none_is_zero_and_optimistic_is_the_planner_in_policy_units() {
        let o = [obs(0.0), obs(0.25), obs(-3.0)];
        assert_eq!(ActionPrior::None.means(&o, [0.4, 1.0]), vec![0.0; 6]);
        let m = ActionPrior::Optimistic.means(&o, [0.4, 1.0]);
        // Cruise 0.3 of top speed is 0.75 of a 0.4 speed scale; steering 2 per radian.
        let want = [0.75, 0.0, 0.75, 0.5, 0.75, -1.0];
        for (a, b) in m.iter().zip(want) {
            assert!((a - b).abs() < 1e-6, "{m:?}");
        }
    }
}
