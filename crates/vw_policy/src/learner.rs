//! Which learned approach a trained policy is, and so the name its report rows carry.
//!
//! The names are fixed by what the policy is, not by who trained it: `rl` is the paper's
//! end-to-end learner (the network alone maps the observation to the action), and
//! `rl_residual` is a network whose output is added to a hand-written controller. A policy
//! loaded under the wrong name is an error, so the names cannot drift.

use std::fmt;
use std::path::{Path, PathBuf};

use crate::error::{AgentError, Result};
use crate::prior::ActionPrior;

/// A learned approach.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Learner {
    /// The paper's learner: PPO from scratch on `[SWAE latent, heading error, speed]` to
    /// `[speed, steering]`; no planner as prior, teacher or warm start.
    Rl,
    /// A learned correction added to the optimistic planner with scripted stuck recovery
    /// (residual policy learning; not the paper's method).
    RlResidual,
}

impl Learner {
    /// Both learners, in report order.
    pub const ALL: [Self; 2] = [Self::Rl, Self::RlResidual];

    /// The approach name: CLI, report rows, Python.
    pub fn name(self) -> &'static str {
        match self {
            Self::Rl => "rl",
            Self::RlResidual => "rl_residual",
        }
    }

    /// The learner called `name`, if any.
    pub fn parse(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|l| l.name() == name)
    }

    /// One line for reports: what the row is.
    pub fn describe(self) -> &'static str {
        match self {
            Self::Rl => {
                "the paper's end-to-end learner: PPO maps [SWAE latent, heading error, speed] \
                 to [speed, steering], no planner anywhere"
            }
            Self::RlResidual => {
                "a PPO correction added to the optimistic planner with scripted stuck \
                 recovery (residual; not the paper's method)"
            }
        }
    }

    /// Where the bundled policy of this learner lives inside an asset directory.
    pub fn bundled_dir(self, assets: &Path) -> PathBuf {
        match self {
            Self::Rl => assets.join("policy"),
            Self::RlResidual => assets.join("policy_residual"),
        }
    }

    /// What a policy trained with `prior` and `teacher_samples` behaviour-cloning samples
    /// is (`None` samples: the run's config does not say). Errors for a policy that is
    /// neither: no prior but a planner-cloned warm start, or an unknown warm start.
    pub fn of(prior: ActionPrior, teacher_samples: Option<usize>) -> Result<Self> {
        match (prior, teacher_samples) {
            (ActionPrior::None, Some(0)) => Ok(Self::Rl),
            (ActionPrior::None, Some(n)) => Err(AgentError::NotALearner(format!(
                "warm-started by cloning the optimistic planner ({n} samples): neither the \
                 end-to-end `rl` (no planner as teacher) nor `rl_residual` (a planner prior)"
            ))),
            (ActionPrior::None, None) => Err(AgentError::NotALearner(
                "its config has no [warm_start] table, so whether a planner taught it is \
                 unknown"
                    .into(),
            )),
            (_, _) => Ok(Self::RlResidual),
        }
    }

    /// Checks that a policy which is `actual` may run under this name.
    pub fn expect(self, actual: Self, dir: &Path) -> Result<()> {
        if self == actual {
            return Ok(());
        }
        Err(AgentError::WrongLearner {
            dir: dir.to_path_buf(),
            asked: self.name(),
            actual: actual.name(),
        })
    }
}

impl fmt::Display for Learner {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_follow_what_the_policy_is() {
        assert_eq!(
            Learner::of(ActionPrior::None, Some(0)).ok(),
            Some(Learner::Rl)
        );
        for prior in [ActionPrior::Optimistic, ActionPrior::OptimisticRecovery] {
            for samples in [Some(0), Some(8192), None] {
                assert_eq!(Learner::of(prior, samples).ok(), Some(Learner::RlResidual));
            }
        }
        assert!(Learner::of(ActionPrior::None, Some(8192)).is_err());
        assert!(Learner::of(ActionPrior::None, None).is_err());
    }

    #[test]
    fn names_round_trip_and_a_wrong_name_is_refused() {
        for l in Learner::ALL {
            assert_eq!(Learner::parse(l.name()), Some(l));
        }
        assert_eq!(Learner::parse("ppo"), None);
        let err = Learner::Rl
            .expect(Learner::RlResidual, Path::new("p"))
            .unwrap_err()
            .to_string();
        assert!(err.contains("rl_residual"), "{err}");
        assert!(
            Learner::RlResidual
                .expect(Learner::RlResidual, Path::new("p"))
                .is_ok()
        );
    }
}
