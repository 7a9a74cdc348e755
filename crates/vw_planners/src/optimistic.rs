//! The optimistic planner: flat-terrain assumption, head for the goal.

use serde::{Deserialize, Serialize};
use vw_env::{Action, Observation, Policy, PolicyError};

use crate::{heading_error, steer_toward};

/// Parameters of the optimistic planner.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OptimisticConfig {
    /// Normalised cruise speed in `[0, 1]`: 0.3 is 0.63 m/s on the V4W (2.1 m/s top),
    /// which covers the paper's 2-3 m tasks in about its reported 4.7 s. Default 0.3.
    pub cruise_speed: f32,
    /// Normalised steering per radian of heading error. Default 2.0 (with the V4W's
    /// 30 deg lock the wheels then turn by about the heading error, up to full lock).
    pub steering_gain: f32,
}

impl Default for OptimisticConfig {
    fn default() -> Self {
        Self {
            cruise_speed: 0.3,
            steering_gain: 2.0,
        }
    }
}

/// Drives at a constant speed, steering proportionally to the heading error.
#[derive(Debug, Clone, Default)]
pub struct OptimisticPlanner {
    config: OptimisticConfig,
}

impl OptimisticPlanner {
    /// A planner with `config`.
    pub fn new(config: OptimisticConfig) -> Self {
        Self { config }
    }
}

impl Policy for OptimisticPlanner {
    fn name(&self) -> &str {
        "optimistic"
    }

    /// Fails only on a non-finite heading error; the crop is not read.
    fn act(&mut self, obs: &Observation) -> Result<Action, PolicyError> {
        let heading = heading_error(self.name(), obs)?;
        Ok([
            self.config.cruise_speed,
            steer_toward(heading, self.config.steering_gain),
        ])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steers_toward_the_goal_at_cruise_speed() {
        let mut p = OptimisticPlanner::default();
        let obs = |h| Observation {
            heading_error: h,
            speed: 0.0,
            roll: 0.0,
            pitch: 0.0,
            crop: vec![],
        };
        assert_eq!(p.act(&obs(0.0)).unwrap(), [0.3, 0.0]);
        assert!(p.act(&obs(0.2)).unwrap()[1] > 0.0 && p.act(&obs(-0.2)).unwrap()[1] < 0.0);
        assert_eq!(p.act(&obs(3.0)).unwrap()[1], 1.0);
        let err = p.act(&obs(f32::NAN)).unwrap_err();
        assert!(err.to_string().contains("heading error NaN"), "{err}");
    }
}
