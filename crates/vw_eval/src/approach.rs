//! The drivers under evaluation, and how to make a fresh one per trial.

use std::sync::Arc;

use vw_env::Policy;
use vw_planners::{
    NaiveConfig, NaivePlanner, OptimisticConfig, OptimisticPlanner, Recovering, RecoveryConfig,
};
use vw_policy::{Agent, LearnedPolicy};

/// Makes a fresh policy for each trial (trials run in parallel, each with its own).
pub trait PolicyFactory: Sync {
    /// Name in reports (`optimistic`, `naive`, `rl`).
    fn name(&self) -> String;
    /// A new policy.
    fn make(&self) -> Box<dyn Policy>;
}

/// The paper's optimistic planner.
#[derive(Debug, Clone, Copy, Default)]
pub struct Optimistic(pub OptimisticConfig);

impl PolicyFactory for Optimistic {
    fn name(&self) -> String {
        "optimistic".into()
    }

    fn make(&self) -> Box<dyn Policy> {
        Box::new(OptimisticPlanner::new(self.0))
    }
}

/// The paper's naive elevation planner.
#[derive(Debug, Clone, Copy, Default)]
pub struct Naive(pub NaiveConfig);

impl PolicyFactory for Naive {
    fn name(&self) -> String {
        "naive".into()
    }

    fn make(&self) -> Box<dyn Policy> {
        Box::new(NaivePlanner::new(self.0))
    }
}

/// Not one of the paper's baselines: the optimistic planner with stuck recovery
/// ([`Recovering`]), the learned agent's default action prior, so that reports can show
/// what the learning adds to it.
#[derive(Debug, Clone, Copy, Default)]
pub struct OptimisticRecovery(pub OptimisticConfig, pub RecoveryConfig);

impl PolicyFactory for OptimisticRecovery {
    fn name(&self) -> String {
        "optimistic_recovery".into()
    }

    fn make(&self) -> Box<dyn Policy> {
        Box::new(Recovering::new(OptimisticPlanner::new(self.0), self.1))
    }
}

/// A trained policy ([`Agent`]): a fresh [`LearnedPolicy`] per trial, all sharing one
/// agent, under the report name it was given.
#[derive(Debug, Clone)]
pub struct LearnedPolicyFactory {
    agent: Arc<Agent>,
    name: String,
}

impl LearnedPolicyFactory {
    /// Trials of `agent` reported as `name`.
    pub fn new(agent: Arc<Agent>, name: impl Into<String>) -> Self {
        Self {
            agent,
            name: name.into(),
        }
    }

    /// The shared agent.
    pub fn agent(&self) -> &Arc<Agent> {
        &self.agent
    }
}

impl PolicyFactory for LearnedPolicyFactory {
    fn name(&self) -> String {
        self.name.clone()
    }

    fn make(&self) -> Box<dyn Policy> {
        Box::new(LearnedPolicy::new(self.agent.clone(), self.name.clone()))
    }
}
