//! The action prior: a fixed controller whose action the actor's output is added to
//! (residual policy learning; Silver et al. 2018, Johannink et al. 2019).
//!
//! With the optimistic planner as prior, the actor's near-zero initial output (cleanrl's
//! 0.01 output gain) makes the untrained policy the planner itself, exactly, and PPO
//! learns only the correction: where to leave the straight line, when to slow down. A
//! behaviour-cloned copy of the planner (the warm start) is only approximately the planner
//! and measured worse than it on stages 3-4.

use serde::{Deserialize, Serialize};
use vw_env::{Observation, Policy, PolicyError};
use vw_planners::{OptimisticConfig, OptimisticPlanner, Recovering, RecoveryConfig, RecoveryPhase};

use crate::config::ACT_DIM;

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
    /// The optimistic planner with stuck recovery ([`Recovering`] at its defaults: after
    /// 1 s stopped, back out for 1 s and turn away for 0.8 s). Stateful: one per episode.
    OptimisticRecovery,
}

impl ActionPrior {
    /// A fresh controller of this prior (`None` for [`ActionPrior::None`]).
    pub fn controller(self) -> Option<PriorController> {
        let optimistic = OptimisticPlanner::new(OptimisticConfig::default());
        match self {
            Self::None => None,
            Self::Optimistic => Some(PriorController::Optimistic(optimistic)),
            Self::OptimisticRecovery => Some(PriorController::OptimisticRecovery(Recovering::new(
                optimistic,
                RecoveryConfig::default(),
            ))),
        }
    }
}

/// A prior's controller for one episode at a time.
#[derive(Debug)]
pub enum PriorController {
    /// [`ActionPrior::Optimistic`].
    Optimistic(OptimisticPlanner),
    /// [`ActionPrior::OptimisticRecovery`].
    OptimisticRecovery(Recovering<OptimisticPlanner>),
}

impl PriorController {
    /// Whether it is in scripted stuck recovery (backing out or turning away).
    pub fn in_recovery(&self) -> bool {
        matches!(self, Self::OptimisticRecovery(r) if r.phase() != RecoveryPhase::Driving)
    }

    fn policy(&mut self) -> &mut dyn Policy {
        match self {
            Self::Optimistic(p) => p,
            Self::OptimisticRecovery(p) => p,
        }
    }
}

impl Policy for PriorController {
    fn name(&self) -> &str {
        match self {
            Self::Optimistic(p) => p.name(),
            Self::OptimisticRecovery(p) => p.name(),
        }
    }

    fn reset(&mut self) {
        self.policy().reset();
    }

    fn act(&mut self, obs: &Observation) -> Result<vw_env::Action, PolicyError> {
        self.policy().act(obs)
    }
}

/// One prior controller per environment (or per evaluated episode), each reset when its
/// episode ends, so that stateful priors follow their own episode.
pub struct PriorBank {
    controllers: Vec<Option<PriorController>>,
    action_scale: [f32; ACT_DIM],
}

impl std::fmt::Debug for PriorBank {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("PriorBank")
            .field("len", &self.controllers.len())
            .field("action_scale", &self.action_scale)
            .finish()
    }
}

impl PriorBank {
    /// `n` fresh controllers of `prior`, whose actions are divided by `action_scale`.
    pub fn new(prior: ActionPrior, n: usize, action_scale: [f32; ACT_DIM]) -> Self {
        Self {
            controllers: (0..n).map(|_| prior.controller()).collect(),
            action_scale,
        }
    }

    /// Starts a new episode in slot `i`.
    pub fn reset(&mut self, i: usize) {
        if let Some(Some(c)) = self.controllers.get_mut(i) {
            c.reset();
        }
    }

    /// Slots whose controller is in scripted stuck recovery.
    pub fn in_recovery(&self) -> usize {
        self.controllers
            .iter()
            .flatten()
            .filter(|c| c.in_recovery())
            .count()
    }

    /// Starts a new episode in every slot.
    pub fn reset_all(&mut self) {
        self.controllers
            .iter_mut()
            .flatten()
            .for_each(|c| c.reset());
    }

    /// Prior action means `[obs.len(), ACT_DIM]`, row-major, in the policy's units (the
    /// environment's normalised action divided by `action_scale`, so that the sum with
    /// the actor's output is clipped and scaled like any policy output). Observation `i`
    /// goes to slot `i`; each call is one control step of every slot.
    /// Fails when a controller cannot act on its observation.
    pub fn means(&mut self, obs: &[Observation]) -> Result<Vec<f32>, PolicyError> {
        let actions = self.actions_at(0..obs.len(), obs)?;
        Ok(self.to_policy_units(actions))
    }

    /// Like [`PriorBank::means`], and also the same step's actions in the environment's
    /// units (`[obs.len(), ACT_DIM]`, before the division by `action_scale`; zero for
    /// [`ActionPrior::None`]). One control step of every slot, like `means`.
    pub fn means_and_actions(
        &mut self,
        obs: &[Observation],
    ) -> Result<(Vec<f32>, Vec<f32>), PolicyError> {
        let actions = self.actions_at(0..obs.len(), obs)?;
        Ok((self.to_policy_units(actions.clone()), actions))
    }

    /// Like [`PriorBank::means`] for some slots only: observation `k` goes to slot
    /// `slots[k]` (the final observations of the episodes that just ended).
    pub fn means_at(
        &mut self,
        slots: &[usize],
        obs: &[Observation],
    ) -> Result<Vec<f32>, PolicyError> {
        let actions = self.actions_at(slots.iter().copied(), obs)?;
        Ok(self.to_policy_units(actions))
    }

    /// One control step of the named slots: their actions in the environment's units,
    /// `[obs.len(), ACT_DIM]` row-major (zero where a slot has no controller).
    fn actions_at(
        &mut self,
        slots: impl IntoIterator<Item = usize>,
        obs: &[Observation],
    ) -> Result<Vec<f32>, PolicyError> {
        let mut out = Vec::with_capacity(obs.len() * ACT_DIM);
        for (i, o) in slots.into_iter().zip(obs) {
            match self.controllers.get_mut(i) {
                Some(Some(c)) => out.extend_from_slice(&c.act(o)?),
                _ => out.extend_from_slice(&[0.0; ACT_DIM]),
            }
        }
        Ok(out)
    }

    /// Environment-unit actions divided by `action_scale`, in place.
    fn to_policy_units(&self, mut actions: Vec<f32>) -> Vec<f32> {
        for a in actions.chunks_exact_mut(ACT_DIM) {
            a[0] /= self.action_scale[0];
            a[1] /= self.action_scale[1];
        }
        actions
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn obs(h: f32, speed: f32) -> Observation {
        Observation {
            heading_error: h,
            speed,
            roll: 0.0,
            pitch: 0.0,
            crop: vec![],
        }
    }

    #[test]
    fn none_is_zero_and_optimistic_is_the_planner_in_policy_units() {
        let o = [obs(0.0, 0.0), obs(0.25, 0.0), obs(-3.0, 0.0)];
        assert_eq!(
            PriorBank::new(ActionPrior::None, 3, [0.4, 1.0])
                .means(&o)
                .unwrap(),
            vec![0.0; 6]
        );
        let m = PriorBank::new(ActionPrior::Optimistic, 3, [0.4, 1.0])
            .means(&o)
            .unwrap();
        // Cruise 0.3 of top speed is 0.75 of a 0.4 speed scale; steering 2 per radian.
        let want = [0.75, 0.0, 0.75, 0.5, 0.75, -1.0];
        for (a, b) in m.iter().zip(want) {
            assert!((a - b).abs() < 1e-6, "{m:?}");
        }
    }

    #[test]
    fn recovery_prior_keeps_one_state_per_slot_and_resets_it() {
        let mut bank = PriorBank::new(ActionPrior::OptimisticRecovery, 2, [0.4, 1.0]);
        // Slot 0 drives, slot 1 stalls after the 1 s grace: after another second it backs out.
        for _ in 0..10 {
            bank.means(&[obs(0.0, 0.5), obs(0.0, 0.5)]).unwrap();
        }
        let mut last = Vec::new();
        for _ in 0..10 {
            last = bank.means(&[obs(0.0, 0.5), obs(0.0, 0.0)]).unwrap();
        }
        assert!(
            (last[0] - 0.75).abs() < 1e-6,
            "slot 0 still cruises: {last:?}"
        );
        assert!(last[2] < 0.0, "slot 1 reverses: {last:?}");
        bank.reset(1);
        let fresh = bank.means(&[obs(0.0, 0.5), obs(0.0, 0.0)]).unwrap();
        assert!(
            (fresh[2] - 0.75).abs() < 1e-6,
            "a new episode starts driving: {fresh:?}"
        );
    }

    #[test]
    fn means_and_actions_are_one_step_in_both_units() {
        let mut bank = PriorBank::new(ActionPrior::OptimisticRecovery, 2, [0.4, 1.0]);
        let mut twin = PriorBank::new(ActionPrior::OptimisticRecovery, 2, [1.0, 1.0]);
        let o = [obs(0.2, 0.5), obs(-0.1, 0.0)];
        for _ in 0..25 {
            let (means, actions) = bank.means_and_actions(&o).unwrap();
            assert_eq!(
                actions,
                twin.means(&o).unwrap(),
                "the actions are the planner's own"
            );
            assert_eq!(
                means,
                vec![actions[0] / 0.4, actions[1], actions[2] / 0.4, actions[3]]
            );
        }
        // Slot 1 has stalled for 2.5 s: both banks back it out, so the state advanced once per call.
        assert!(bank.means_and_actions(&o).unwrap().1[2] < 0.0);
        let none = PriorBank::new(ActionPrior::None, 2, [0.4, 1.0])
            .means_and_actions(&o)
            .unwrap();
        assert_eq!(none, (vec![0.0; 4], vec![0.0; 4]));
    }

    #[test]
    fn means_at_steps_only_the_named_slots() {
        let mut all = PriorBank::new(ActionPrior::OptimisticRecovery, 3, [0.4, 1.0]);
        let mut some = PriorBank::new(ActionPrior::OptimisticRecovery, 3, [0.4, 1.0]);
        let o = [obs(0.1, 0.5), obs(-0.2, 0.0), obs(0.3, 0.5)];
        for _ in 0..25 {
            let m = all.means(&o).unwrap();
            let s = some.means_at(&[1], &o[1..2]).unwrap();
            assert_eq!(s, m[2..4], "slot 1 follows its own episode either way");
        }
        // Slot 1 stalled for 2.5 s and backs out; slots 0 and 2 of `some` never stepped.
        assert!(all.means(&o).unwrap()[2] < 0.0);
        let fresh = some
            .means_at(&[0, 2], &[o[0].clone(), o[2].clone()])
            .unwrap();
        assert_eq!(
            fresh,
            [all.means(&o).unwrap()[0..2].to_vec(), vec![0.75, 0.6]].concat()
        );
    }
}
