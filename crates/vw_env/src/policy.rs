//! The one interface every driver implements: baselines, the learned agent, scripts.

use crate::spaces::{Action, Observation};

/// Why a policy could not act on an observation (a wrong-sized crop, a network that
/// failed to run): the driver stops the episode and reports it, it never substitutes an
/// action. Its message names the policy; the cause, if any, is its
/// [`source`](std::error::Error::source), so that error reporters print each once.
#[derive(Debug, thiserror::Error)]
#[error("policy `{policy}` could not act{}", message.as_deref().map(|m| format!(": {m}")).unwrap_or_default())]
pub struct PolicyError {
    /// The policy's [`Policy::name`].
    pub policy: String,
    /// What went wrong, when the policy says so itself.
    pub message: Option<String>,
    /// The underlying error, if any.
    #[source]
    pub source: Option<Box<dyn std::error::Error + Send + Sync + 'static>>,
}

impl PolicyError {
    /// An error of `policy` with a message and no underlying cause.
    pub fn new(policy: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            policy: policy.into(),
            message: Some(message.into()),
            source: None,
        }
    }

    /// An error of `policy` caused by `source`.
    pub fn caused_by(
        policy: impl Into<String>,
        source: impl std::error::Error + Send + Sync + 'static,
    ) -> Self {
        Self {
            policy: policy.into(),
            message: None,
            source: Some(Box::new(source)),
        }
    }

    /// The message and every cause, `": "`-separated, for one-line reports.
    pub fn chain(&self) -> String {
        let mut text = self.to_string();
        let mut cause = std::error::Error::source(self);
        while let Some(c) = cause {
            text.push_str(": ");
            text.push_str(&c.to_string());
            cause = c.source();
        }
        text
    }
}

/// Maps observations to normalised actions, one control step at a time.
pub trait Policy: Send {
    /// Short name used in reports (`optimistic`, `naive`, `rl`).
    fn name(&self) -> &str;

    /// Called at the start of every episode (clear any memory).
    fn reset(&mut self) {}

    /// The action for `obs`: `[speed, steering]`, each in `[-1, 1]`, or why there is none.
    fn act(&mut self, obs: &Observation) -> Result<Action, PolicyError>;
}
