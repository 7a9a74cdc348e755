//! Reward terms beyond the paper, for training experiments only. They are not part of
//! [`EnvConfig`](crate::EnvConfig): a run sets them in its `[experimental.reward]` table
//! and the trainer hands them to each environment with
//! [`RockCrawlEnv::set_reward_shaping`](crate::RockCrawlEnv::set_reward_shaping). Every
//! weight defaults to 0, which is the paper's reward exactly.

use serde::{Deserialize, Serialize};

use crate::error::Result;
use crate::reward::StepOutcome;

/// Weights of the extra reward terms. Defaults: all 0 (the paper's reward).
#[derive(
    Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, documented::DocumentedFields,
)]
#[serde(default, deny_unknown_fields)]
pub struct RewardShaping {
    /// Penalty per radian of `|roll| + |pitch|`, at any angle, charged per `tilt_basis`.
    /// The paper's reward tolerates tilt up to `alpha` without cost, so nothing in it asks
    /// for a level ride. Default 0.
    pub tilt_weight: f32,
    /// What `tilt_weight` is charged per. Default `step`.
    pub tilt_basis: TiltBasis,
    /// Penalty per unit change of the normalised speed command from one control step to
    /// the next (`|a0_t - a0_{t-1}|`, the command clipped to `[-1, 1]`; nothing on an
    /// episode's first step): a chassis pitches when it speeds up or brakes. Default 0.
    pub speed_rate_weight: f32,
    /// Penalty per (rad/s)^2 of the chassis' roll rate plus pitch rate, squared, charged
    /// per `tilt_rate_basis` (rates: the change of roll and pitch over the control step
    /// divided by its length). Over the same bumps a faster drive rocks faster, so this
    /// asks for slowing down where the chassis rocks rather than for another line.
    /// Default 0.
    pub tilt_rate_weight: f32,
    /// What `tilt_rate_weight` is charged per. Default `step`. Per step the charge also
    /// pays for ending the episode sooner, which can hurry the policy; per metre it does
    /// not.
    pub tilt_rate_basis: TiltBasis,
}

/// What a tilt charge is charged per.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TiltBasis {
    /// Per control step: a faster drive over the same ground pays less.
    #[default]
    Step,
    /// Per metre the chassis travels (in the plane): the charge integrated along the path,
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

/// One step's extra terms, each `-0.0` with the paper's reward.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ShapingTerms {
    pub tilt: f32,
    pub action_rate: f32,
    pub tilt_rate: f32,
}

impl RewardShaping {
    /// Whether every weight is 0: the paper's reward.
    pub fn is_paper(&self) -> bool {
        self.tilt_weight == 0.0 && self.speed_rate_weight == 0.0 && self.tilt_rate_weight == 0.0
    }

    /// Checks that every weight is finite and non-negative (names as in a run's TOML).
    pub fn validate(&self) -> Result<()> {
        for (name, v) in [
            ("experimental.reward.tilt_weight", self.tilt_weight),
            (
                "experimental.reward.speed_rate_weight",
                self.speed_rate_weight,
            ),
            (
                "experimental.reward.tilt_rate_weight",
                self.tilt_rate_weight,
            ),
        ] {
            vw_range::non_negative(name, v)?;
        }
        Ok(())
    }

    /// The extra terms of one control step.
    pub(crate) fn terms(&self, o: &StepOutcome) -> ShapingTerms {
        let [roll_rate, pitch_rate] = o.tilt_rate;
        ShapingTerms {
            tilt: -self.tilt_weight
                * (o.roll.abs() + o.pitch.abs())
                * self.tilt_basis.per(o.travelled),
            action_rate: -self.speed_rate_weight * o.action_change[0],
            tilt_rate: -self.tilt_rate_weight
                * (roll_rate * roll_rate + pitch_rate * pitch_rate)
                * self.tilt_rate_basis.per(o.travelled),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reward::{RewardConfig, RewardTerms, test_outcome as outcome};

    fn terms(shaping: RewardShaping, o: &StepOutcome) -> RewardTerms {
        RewardConfig::default().terms(&shaping, o)
    }

    #[test]
    fn tilt_weight_charges_every_radian_of_roll_and_pitch() {
        let mut o = outcome(0.05);
        o.roll = 8f32.to_radians();
        o.pitch = -5f32.to_radians();
        let paper = terms(RewardShaping::default(), &o);
        assert_eq!(paper.tilt, 0.0);
        let shaping = RewardShaping {
            tilt_weight: 10.0,
            ..Default::default()
        };
        let t = terms(shaping, &o);
        assert!((t.tilt + 10.0 * 13f32.to_radians()).abs() < 1e-5);
        // Below alpha the paper's term stays silent; only the extra one charges.
        assert_eq!(t.rollover, 0.0);
        assert!((t.total() - (paper.total() + t.tilt)).abs() < 1e-5);
    }

    #[test]
    fn tilt_per_metre_scales_with_the_distance_travelled_not_the_time() {
        let shaping = RewardShaping {
            tilt_weight: 100.0,
            tilt_basis: TiltBasis::Metre,
            ..Default::default()
        };
        let mut o = outcome(0.05);
        o.roll = 0.1;
        o.pitch = -0.1;
        o.travelled = 0.08;
        let fast = terms(shaping, &o).tilt;
        assert!((fast + 100.0 * 0.2 * 0.08).abs() < 1e-5);
        // Twice as slow over the same metre: each step pays half, the metre the same.
        o.travelled = 0.04;
        assert!((2.0 * terms(shaping, &o).tilt - fast).abs() < 1e-6);
        o.travelled = 0.0;
        assert_eq!(terms(shaping, &o).tilt, 0.0);
    }

    #[test]
    fn speed_rate_charges_the_speed_command_change_only() {
        let mut o = outcome(0.05);
        o.action_change = [0.4, 0.1];
        let paper = terms(RewardShaping::default(), &o);
        assert_eq!(paper.action_rate, 0.0);
        let shaping = RewardShaping {
            speed_rate_weight: 20.0,
            ..Default::default()
        };
        let t = terms(shaping, &o);
        assert!((t.action_rate + 20.0 * 0.4).abs() < 1e-5);
        assert!((t.total() - (paper.total() + t.action_rate)).abs() < 1e-5);
        o.action_change = [0.0, 0.9];
        assert_eq!(terms(shaping, &o).action_rate, 0.0);
    }

    #[test]
    fn tilt_rate_per_metre_charges_the_ground_covered_not_the_time_taken() {
        let per = |basis| RewardShaping {
            tilt_rate_weight: 2.0,
            tilt_rate_basis: basis,
            ..Default::default()
        };
        let mut o = outcome(0.05);
        o.tilt_rate = [0.6, -0.8];
        o.travelled = 0.07;
        let metre = terms(per(TiltBasis::Metre), &o).tilt_rate;
        assert!((metre + 2.0 * 1.0 * 0.07).abs() < 1e-6, "{metre}");
        // Half the speed over the same bumps: half the rates, half the distance per
        // step, two steps for the same ground. Per metre the ground then costs a
        // quarter; per step, half.
        let step = terms(per(TiltBasis::Step), &o).tilt_rate;
        o.tilt_rate = [0.3, -0.4];
        o.travelled = 0.035;
        let slow_metre = 2.0 * terms(per(TiltBasis::Metre), &o).tilt_rate;
        let slow_step = 2.0 * terms(per(TiltBasis::Step), &o).tilt_rate;
        assert!(
            (slow_metre - metre / 4.0).abs() < 1e-6,
            "{slow_metre} {metre}"
        );
        assert!((slow_step - step / 2.0).abs() < 1e-6, "{slow_step} {step}");
        // Standing still costs nothing per metre.
        o.travelled = 0.0;
        assert_eq!(terms(per(TiltBasis::Metre), &o).tilt_rate, 0.0);
    }

    #[test]
    fn tilt_rate_charges_the_squared_roll_and_pitch_rates() {
        let mut o = outcome(0.05);
        o.tilt_rate = [0.5, -1.5];
        let shaping = RewardShaping {
            tilt_rate_weight: 2.0,
            ..Default::default()
        };
        let t = terms(shaping, &o);
        assert!((t.tilt_rate + 2.0 * (0.25 + 2.25)).abs() < 1e-5);
        // Twice the rate over half the time: twice the charge for the same rocking.
        o.tilt_rate = [1.0, -3.0];
        assert!((terms(shaping, &o).tilt_rate - 4.0 * t.tilt_rate).abs() < 1e-4);
    }

    #[test]
    fn negative_or_nan_weights_are_rejected_with_their_table_name() {
        let bad = [
            RewardShaping {
                tilt_weight: f32::NAN,
                ..Default::default()
            },
            RewardShaping {
                speed_rate_weight: f32::INFINITY,
                ..Default::default()
            },
            RewardShaping {
                tilt_rate_weight: -1.0,
                ..Default::default()
            },
        ];
        for s in bad {
            let e = s.validate().unwrap_err().to_string();
            assert!(e.contains("experimental.reward."), "{e}");
        }
        assert!(RewardShaping::default().validate().is_ok());
        assert!(RewardShaping::default().is_paper());
    }
}
