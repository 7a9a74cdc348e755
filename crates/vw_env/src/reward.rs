//! The paper's reward (section 3.E, Table II), term by term.

use serde::{Deserialize, Serialize};

use crate::error::{EnvError, Result};

/// Reward weights. Defaults are the paper's Table II plus the original code's goal bonus
/// and failure penalty.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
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
    /// Beyond the paper: penalty per radian of `|roll| + |pitch|`, at any angle, charged
    /// per `tilt_basis`. The paper's reward tolerates tilt up to `alpha` without cost, so
    /// nothing in it asks for a level ride. Default 0: the paper's reward.
    pub tilt_weight: f32,
    /// What `tilt_weight` is charged per. Default `step`.
    pub tilt_basis: TiltBasis,
    /// Beyond the paper: penalty per unit change of the normalised speed command from
    /// one control step to the next (`|a0_t - a0_{t-1}|`, the command clipped to
    /// `[-1, 1]`; nothing on an episode's first step). A chassis pitches when it speeds
    /// up or brakes; the planners hold a constant cruise. Default 0: the paper's reward.
    pub speed_rate_weight: f32,
    /// Beyond the paper: the same for the normalised steering command (`a1`). Default 0.
    pub steer_rate_weight: f32,
    /// Beyond the paper: penalty per (rad/s)^2 of the chassis' roll rate plus pitch rate,
    /// squared, charged per control step (the rates are the change of roll and pitch over
    /// the step divided by its length). Over the same bumps a faster drive tilts faster,
    /// and the square makes it pay more per metre, so unlike a charge on the tilt itself
    /// this asks for slowing down where the chassis rocks, not for another line.
    /// Default 0: the paper's reward.
    pub tilt_rate_weight: f32,
    /// What `tilt_rate_weight` is charged per. Default `step`. Per step, the charge also
    /// pays for ending the episode sooner, which can hurry the policy (docs/results);
    /// per metre it does not, and the charge per metre still grows with
    /// the square of the speed over the same bumps.
    pub tilt_rate_basis: TiltBasis,
}

/// What the tilt penalty is charged per.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TiltBasis {
    /// Per control step: a faster drive over the same ground pays less.
    #[default]
    Step,
    /// Per metre the chassis travels (in the plane): the tilt integrated along the path,
    /// so speed neither pays nor saves, and a level line is cheaper than a rough one.
    Metre,
}

impl TiltBasis {
    /// The factor a per-step charge is scaled by: 1 per step, the metres `travelled`
    /// over the step per metre.
    fn per(self, travelled: f32) -> f32 {
        match self {
            Self::Step => 1.0,
            Self::Metre => travelled,
        }
    }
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
            tilt_weight: 0.0,
            tilt_basis: TiltBasis::Step,
            speed_rate_weight: 0.0,
            steer_rate_weight: 0.0,
            tilt_rate_weight: 0.0,
            tilt_rate_basis: TiltBasis::Step,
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
            ("tilt_weight", self.tilt_weight),
            ("speed_rate_weight", self.speed_rate_weight),
            ("steer_rate_weight", self.steer_rate_weight),
            ("tilt_rate_weight", self.tilt_rate_weight),
        ];
        for (name, v) in fields {
            if !(v.is_finite() && v >= 0.0) {
                return Err(EnvError::config(name, v, "must be finite and >= 0"));
            }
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
    /// [`TiltBasis::Metre`]; 0 with the paper's reward.
    pub tilt: f32,
    /// `-(speed_rate_weight * |d a0| + steer_rate_weight * |d a1|)`; 0 with the paper's
    /// reward.
    pub action_rate: f32,
    /// `-tilt_rate_weight * (roll_rate^2 + pitch_rate^2)` ((rad/s)^2); 0 with the paper's
    /// reward.
    pub tilt_rate: f32,
}

impl RewardTerms {
    /// The step's reward.
    pub fn total(&self) -> f32 {
        // `tilt`, `action_rate` and `tilt_rate` last: with the paper's reward they are
        // -0.0, which leaves the sum's bits as they were before the terms existed.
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
    /// The reward terms of one control step.
    pub fn terms(&self, o: &StepOutcome) -> RewardTerms {
        let alpha = self.tilt_threshold_deg.to_radians();
        let excess = (o.roll.abs() - alpha).max(0.0) + (o.pitch.abs() - alpha).max(0.0);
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
            tilt: -self.tilt_weight
                * (o.roll.abs() + o.pitch.abs())
                * self.tilt_basis.per(o.travelled),
            action_rate: -(self.speed_rate_weight * o.action_change[0]
                + self.steer_rate_weight * o.action_change[1]),
            tilt_rate: -self.tilt_rate_weight
                * (o.tilt_rate[0] * o.tilt_rate[0] + o.tilt_rate[1] * o.tilt_rate[1])
                * self.tilt_rate_basis.per(o.travelled),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn outcome(progress: f32) -> StepOutcome {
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

    #[test]
    fn progress_and_stuck_follow_the_paper() {
        let r = RewardConfig::default();
        let t = r.terms(&outcome(0.05));
        assert!((t.progress - 2.5).abs() < 1e-6 && t.stuck == 0.0);
        let t = r.terms(&outcome(0.005));
        assert!((t.progress - 0.25).abs() < 1e-6 && t.stuck == -10.0);
        // Moving away is negative progress and stuck.
        let t = r.terms(&outcome(-0.02));
        assert!((t.total() - (-1.0 - 10.0)).abs() < 1e-5);
    }

    #[test]
    fn tilt_beyond_alpha_is_penalised_per_radian() {
        let r = RewardConfig::default();
        let mut o = outcome(0.05);
        o.roll = 40f32.to_radians();
        o.pitch = -35f32.to_radians();
        let t = r.terms(&o);
        assert!((t.rollover + 20.0 * 15f32.to_radians()).abs() < 1e-4);
        o.roll = 29f32.to_radians();
        o.pitch = 0.0;
        assert_eq!(r.terms(&o).rollover, 0.0);
    }

    #[test]
    fn tilt_weight_charges_every_radian_of_roll_and_pitch() {
        let mut o = outcome(0.05);
        o.roll = 8f32.to_radians();
        o.pitch = -5f32.to_radians();
        let paper = RewardConfig::default().terms(&o);
        assert_eq!(paper.tilt, 0.0);
        let r = RewardConfig {
            tilt_weight: 10.0,
            ..Default::default()
        };
        let t = r.terms(&o);
        assert!((t.tilt + 10.0 * 13f32.to_radians()).abs() < 1e-5);
        // Below alpha the paper's term stays silent; only the new one charges.
        assert_eq!(t.rollover, 0.0);
        assert!((t.total() - (paper.total() + t.tilt)).abs() < 1e-5);
    }

    #[test]
    fn tilt_per_metre_scales_with_the_distance_travelled_not_the_time() {
        let r = RewardConfig {
            tilt_weight: 100.0,
            tilt_basis: TiltBasis::Metre,
            ..Default::default()
        };
        let mut o = outcome(0.05);
        o.roll = 0.1;
        o.pitch = -0.1;
        o.travelled = 0.08;
        assert!((r.terms(&o).tilt + 100.0 * 0.2 * 0.08).abs() < 1e-5);
        // Twice as slow over the same metre: each step pays half, the metre the same.
        let fast = r.terms(&o).tilt;
        o.travelled = 0.04;
        assert!((2.0 * r.terms(&o).tilt - fast).abs() < 1e-6);
        o.travelled = 0.0;
        assert_eq!(r.terms(&o).tilt, 0.0);
    }

    #[test]
    fn action_rate_charges_each_command_change_by_its_own_weight() {
        let mut o = outcome(0.05);
        o.action_change = [0.4, 0.1];
        let paper = RewardConfig::default().terms(&o);
        assert_eq!(paper.action_rate, 0.0);
        let r = RewardConfig {
            speed_rate_weight: 20.0,
            steer_rate_weight: 5.0,
            ..Default::default()
        };
        let t = r.terms(&o);
        assert!((t.action_rate + (20.0 * 0.4 + 5.0 * 0.1)).abs() < 1e-5);
        assert!((t.total() - (paper.total() + t.action_rate)).abs() < 1e-5);
        o.action_change = [0.0; 2];
        assert_eq!(r.terms(&o).action_rate, 0.0);
    }

    #[test]
    fn tilt_rate_per_metre_charges_the_ground_covered_not_the_time_taken() {
        let per = |basis| RewardConfig {
            tilt_rate_weight: 2.0,
            tilt_rate_basis: basis,
            ..Default::default()
        };
        let mut o = outcome(0.05);
        o.tilt_rate = [0.6, -0.8];
        o.travelled = 0.07;
        let metre = per(TiltBasis::Metre).terms(&o).tilt_rate;
        assert!((metre + 2.0 * 1.0 * 0.07).abs() < 1e-6, "{metre}");
        // Half the speed over the same bumps: half the rates, half the distance per
        // step, two steps for the same ground. Per metre the ground then costs a
        // quarter; per step, half.
        let step = per(TiltBasis::Step).terms(&o).tilt_rate;
        o.tilt_rate = [0.3, -0.4];
        o.travelled = 0.035;
        let slow_metre = 2.0 * per(TiltBasis::Metre).terms(&o).tilt_rate;
        let slow_step = 2.0 * per(TiltBasis::Step).terms(&o).tilt_rate;
        assert!(
            (slow_metre - metre / 4.0).abs() < 1e-6,
            "{slow_metre} {metre}"
        );
        assert!((slow_step - step / 2.0).abs() < 1e-6, "{slow_step} {step}");
        // Standing still costs nothing per metre.
        o.travelled = 0.0;
        assert_eq!(per(TiltBasis::Metre).terms(&o).tilt_rate, 0.0);
    }

    #[test]
    fn tilt_rate_charges_the_squared_roll_and_pitch_rates() {
        let mut o = outcome(0.05);
        o.tilt_rate = [0.5, -1.5];
        let paper = RewardConfig::default().terms(&o);
        assert_eq!(paper.tilt_rate, 0.0);
        let r = RewardConfig {
            tilt_rate_weight: 2.0,
            ..Default::default()
        };
        let t = r.terms(&o);
        assert!((t.tilt_rate + 2.0 * (0.25 + 2.25)).abs() < 1e-5);
        assert!((t.total() - (paper.total() + t.tilt_rate)).abs() < 1e-5);
        // Twice the rate over half the time: twice the charge for the same rocking.
        o.tilt_rate = [1.0, -3.0];
        assert!((r.terms(&o).tilt_rate - 4.0 * t.tilt_rate).abs() < 1e-4);
    }

    #[test]
    fn paper_reward_total_is_unchanged_by_the_silent_terms() {
        let mut o = outcome(-0.0);
        o.roll = 0.3;
        o.action_change = [0.7, 0.2];
        o.tilt_rate = [0.9, -0.4];
        let t = RewardConfig::default().terms(&o);
        let without = t.progress + t.stuck + t.rollover + t.timeout + t.goal + t.failure;
        assert_eq!(t.total().to_bits(), without.to_bits());
    }

    #[test]
    fn timeout_goal_and_failure_terms() {
        let r = RewardConfig::default();
        let mut o = outcome(0.05);
        o.timed_out = true;
        o.distance = 1.5;
        assert!((r.terms(&o).timeout + 115.0).abs() < 1e-4);
        let mut o = outcome(0.05);
        o.success = true;
        assert_eq!(r.terms(&o).goal, 3000.0);
        let mut o = outcome(0.0);
        o.failure = true;
        assert_eq!(r.terms(&o).failure, -600.0);
    }

    #[test]
    fn negative_or_nan_weights_are_rejected() {
        assert!(
            RewardConfig {
                goal_bonus: f32::NAN,
                ..Default::default()
            }
            .validate()
            .is_err()
        );
        assert!(
            RewardConfig {
                tilt_weight: f32::NAN,
                ..Default::default()
            }
            .validate()
            .is_err()
        );
        assert!(
            RewardConfig {
                speed_rate_weight: f32::INFINITY,
                ..Default::default()
            }
            .validate()
            .is_err()
        );
        assert!(
            RewardConfig {
                tilt_rate_weight: f32::NAN,
                ..Default::default()
            }
            .validate()
            .is_err()
        );
        assert!(
            RewardConfig {
                stuck_penalty: -1.0,
                ..Default::default()
            }
            .validate()
            .is_err()
        );
    }
}
