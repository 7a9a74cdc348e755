//! The paper's reward (section 3.E, Table II), term by term.

use serde::{Deserialize, Serialize};

use crate::error::Result;
use crate::shaping::RewardShaping;
#[cfg(doc)]
use crate::shaping::TiltBasis;

/// Reward weights. Defaults are the paper's Table II plus the original code's goal bonus
/// and failure penalty.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, documented::DocumentedFields)]
#[serde(default, deny_unknown_fields)]
pub struct RewardConfig {
    /// `w1`: reward per metre of progress toward the goal. Default 50.
    pub progress_weight: f32,
    /// `w2`: penalty when a control step makes less than `stuck_threshold` of progress.
    /// Default 10.
    pub stuck_penalty: f32,
    /// Progress below which a step counts as stuck (m per control step). Default 0.01.
    pub stuck_threshold: f32,
    /// `w3`: penalty per radian of roll or pitch beyond `tilt_threshold_deg`. Default 20.
    pub rollover_weight: f32,
    /// `alpha`: roll/pitch angle tolerated without penalty (deg). Default 30.
    pub tilt_threshold_deg: f32,
    /// `w4`: timeout penalty per metre still to go. Default 10.
    pub timeout_distance_weight: f32,
    /// `c`: fixed timeout penalty. Default 100.
    pub timeout_penalty: f32,
    /// Bonus on reaching the goal (the original code: 3000). Default 3000.
    pub goal_bonus: f32,
    /// Penalty on rolling over or leaving the map (the original code: 600). Default 600.
    pub failure_penalty: f32,
}

impl Default for RewardConfig {
    fn default() -> Self {
        Self {
            progress_weight: 50.0,
            stuck_penalty: 10.0,
            stuck_threshold: 0.01,
            rollover_weight: 20.0,
            tilt_threshold_deg: 30.0,
            timeout_distance_weight: 10.0,
            timeout_penalty: 100.0,
            goal_bonus: 3000.0,
            failure_penalty: 600.0,
        }
    }
}

impl RewardConfig {
    /// Checks that every weight is finite and non-negative.
    pub fn validate(&self) -> Result<()> {
        let fields = [
            ("progress_weight", self.progress_weight),
            ("stuck_penalty", self.stuck_penalty),
            ("stuck_threshold", self.stuck_threshold),
            ("rollover_weight", self.rollover_weight),
            ("tilt_threshold_deg", self.tilt_threshold_deg),
            ("timeout_distance_weight", self.timeout_distance_weight),
            ("timeout_penalty", self.timeout_penalty),
            ("goal_bonus", self.goal_bonus),
            ("failure_penalty", self.failure_penalty),
        ];
        for (name, v) in fields {
            vw_range::non_negative(name, v)?;
        }
        Ok(())
    }
}

/// Every term of one step's reward, reported separately (their sum is the reward).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct RewardTerms {
    /// `w1 * dd`.
    pub progress: f32,
    /// `-w2 * [dd < threshold]`.
    pub stuck: f32,
    /// `-w3 * sum(max(0, |theta| - alpha))` over roll and pitch (radians).
    pub rollover: f32,
    /// `-(w4 * d_remaining + c)` on the step the time limit is hit.
    pub timeout: f32,
    /// Goal bonus on success.
    pub goal: f32,
    /// Penalty on rolling over or leaving the map.
    pub failure: f32,
    /// `-tilt_weight * (|roll| + |pitch|)` (radians), times the metres travelled with
    /// [`TiltBasis::Metre`] ([`RewardShaping`]); 0 with the paper's reward.
    pub tilt: f32,
    /// `-speed_rate_weight * |d a0|` ([`RewardShaping`]); 0 with the paper's reward.
    pub action_rate: f32,
    /// `-tilt_rate_weight * (roll_rate^2 + pitch_rate^2)` ((rad/s)^2, [`RewardShaping`]);
    /// 0 with the paper's reward.
    pub tilt_rate: f32,
}

impl RewardTerms {
    /// The step's reward.
    pub fn total(&self) -> f32 {
        // The shaping terms last: with the paper's reward they are -0.0, which leaves the
        // sum's bits those of the paper's terms alone.
        self.progress
            + self.stuck
            + self.rollover
            + self.timeout
            + self.goal
            + self.failure
            + self.tilt
            + self.action_rate
            + self.tilt_rate
    }
}

/// What happened during one control step, as the reward needs it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOutcome {
    /// Decrease of the distance to the goal over the step (m).
    pub progress: f32,
    /// Roll (rad).
    pub roll: f32,
    /// Pitch (rad).
    pub pitch: f32,
    /// Distance still to go (m).
    pub distance: f32,
    /// Distance the chassis moved in the plane over the step (m).
    pub travelled: f32,
    /// `|change|` of the clipped normalised `[speed, steering]` command since the last
    /// step (0 on an episode's first step).
    pub action_change: [f32; 2],
    /// `[roll rate, pitch rate]` over the step (rad/s): the change of each angle since
    /// the last step (from the spawn pose on the first) over the control period.
    pub tilt_rate: [f32; 2],
    /// The goal was reached.
    pub success: bool,
    /// The vehicle rolled over or left the map.
    pub failure: bool,
    /// The time limit was reached without success or failure.
    pub timed_out: bool,
}

impl RewardConfig {
    /// The reward terms of one control step, the extra terms of `shaping` included.
    pub fn terms(&self, shaping: &RewardShaping, o: &StepOutcome) -> RewardTerms {
        let alpha = self.tilt_threshold_deg.to_radians();
        let excess = (o.roll.abs() - alpha).max(0.0) + (o.pitch.abs() - alpha).max(0.0);
        let extra = shaping.terms(o);
        RewardTerms {
            progress: self.progress_weight * o.progress,
            stuck: if o.progress < self.stuck_threshold {
                -self.stuck_penalty
            } else {
                0.0
            },
            rollover: -self.rollover_weight * excess,
            timeout: if o.timed_out {
                -(self.timeout_distance_weight * o.distance + self.timeout_penalty)
            } else {
                0.0
            },
            goal: if o.success { self.goal_bonus } else { 0.0 },
            failure: if o.failure {
                -self.failure_penalty
            } else {
                0.0
            },
            tilt: extra.tilt,
            action_rate: extra.action_rate,
            tilt_rate: extra.tilt_rate,
        }
    }
}

/// A level, unfinished step that made `progress` (m) over as much ground, for the tests
/// of the reward and of its shaping terms.
#[cfg(test)]
pub(crate) fn test_outcome(progress: f32) -> StepOutcome {
    StepOutcome {
        progress,
        roll: 0.0,
        pitch: 0.0,
        distance: 2.0,
        travelled: progress.abs(),
        action_change: [0.0; 2],
        tilt_rate: [0.0; 2],
        success: false,
        failure: false,
        timed_out: false,
    }
}

#[cfg(test)]
mod tests {
    use super::test_outcome as outcome;
    use super::*;

    fn paper(o: &StepOutcome) -> RewardTerms {
        RewardConfig::default().terms(&RewardShaping::default(), o)
    }

    #[test]
    fn progress_and_stuck_follow_the_paper() {
        let t = paper(&outcome(0.05));
        assert!((t.progress - 2.5).abs() < 1e-6 && t.stuck == 0.0);
        let t = paper(&outcome(0.005));
        assert!((t.progress - 0.25).abs() < 1e-6 && t.stuck == -10.0);
        // Moving away is negative progress and stuck.
        let t = paper(&outcome(-0.02));
        assert!((t.total() - (-1.0 - 10.0)).abs() < 1e-5);
    }

    #[test]
    fn tilt_beyond_alpha_is_penalised_per_radian() {
        let mut o = outcome(0.05);
        o.roll = 40f32.to_radians();
        o.pitch = -35f32.to_radians();
        assert!((paper(&o).rollover + 20.0 * 15f32.to_radians()).abs() < 1e-4);
        o.roll = 29f32.to_radians();
        o.pitch = 0.0;
        assert_eq!(paper(&o).rollover, 0.0);
    }

    #[test]
    fn paper_reward_total_is_unchanged_by_the_silent_terms() {
        let mut o = outcome(-0.0);
        o.roll = 0.3;
        o.action_change = [0.7, 0.2];
        o.tilt_rate = [0.9, -0.4];
        let t = paper(&o);
        let without = t.progress + t.stuck + t.rollover + t.timeout + t.goal + t.failure;
        assert_eq!(t.total().to_bits(), without.to_bits());
    }

    #[test]
    fn timeout_goal_and_failure_terms() {
        let mut o = outcome(0.05);
        o.timed_out = true;
        o.distance = 1.5;
        assert!((paper(&o).timeout + 115.0).abs() < 1e-4);
        let mut o = outcome(0.05);
        o.success = true;
        assert_eq!(paper(&o).goal, 3000.0);
        let mut o = outcome(0.0);
        o.failure = true;
        assert_eq!(paper(&o).failure, -600.0);
    }

    #[test]
    fn negative_or_nan_weights_are_rejected() {
        for bad in [
            RewardConfig {
                goal_bonus: f32::NAN,
                ..Default::default()
            },
            RewardConfig {
                stuck_penalty: -1.0,
                ..Default::default()
            },
            RewardConfig {
                rollover_weight: f32::INFINITY,
                ..Default::default()
            },
        ] {
            assert!(bad.validate().is_err(), "{bad:?}");
        }
        assert!(RewardConfig::default().validate().is_ok());
    }
}
