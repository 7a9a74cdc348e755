//! The Gymnasium contract, checked (as `gymnasium.utils.env_checker.check_env`).

use crate::env::{ResetOptions, RockCrawlEnv, Step};
use crate::error::{EnvError, Result};
use crate::info::Termination;
use crate::spaces::{Action, Observation};
use crate::task::Task;

/// What the checker exercised.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CheckReport {
    /// Control steps taken in all.
    pub steps: usize,
}

/// A fixed, varied action sequence: forward, turning both ways, reversing.
const SCRIPT: [Action; 6] = [
    [0.6, 0.0],
    [0.6, 0.5],
    [0.4, -0.7],
    [1.0, 0.0],
    [-0.5, 0.2],
    [0.3, 1.0],
];

/// Checks `env` against the contract: seeded resets reproduce, rollouts are bit-for-bit
/// deterministic, observations stay in the declared space, reward equals the sum of its
/// reported terms, `terminated` and `truncated` are exclusive, truncation happens exactly
/// at the time limit, out-of-range actions are clipped, NaN actions are errors that leave
/// the env usable, and stepping a finished episode is an error.
pub fn check_env(env: &mut RockCrawlEnv, seed: u64, steps: usize) -> Result<CheckReport> {
    let fail = |what: String| Err(EnvError::Check(what));
    let space = env.observation_space();

    // Seeded resets reproduce.
    let (a, info_a) = env.reset(Some(seed), ResetOptions::default())?;
    let (b, info_b) = env.reset(Some(seed), ResetOptions::default())?;
    if obs_bits(&a) != obs_bits(&b) || info_a.task != info_b.task {
        return fail(format!(
            "reset(seed={seed}) twice gave different observations or tasks"
        ));
    }
    if !space.contains(&a) {
        return fail("the reset observation lies outside the observation space".into());
    }

    // Rollouts are deterministic and well-formed.
    let first = rollout(env, seed, steps)?;
    let second = rollout(env, seed, steps)?;
    if first.len() != second.len()
        || first
            .iter()
            .zip(&second)
            .any(|(x, y)| step_bits(x) != step_bits(y))
    {
        return fail("two rollouts from the same seed and actions differ".into());
    }
    let max_steps = env.config().max_steps();
    for (i, s) in first.iter().enumerate() {
        if !space.contains(&s.obs) {
            return fail(format!(
                "step {i}: observation outside the observation space"
            ));
        }
        if s.reward.to_bits() != s.info.terms.total().to_bits() {
            return fail(format!(
                "step {i}: reward {} is not the sum of its terms",
                s.reward
            ));
        }
        if s.terminated && s.truncated {
            return fail(format!("step {i}: terminated and truncated at once"));
        }
        let fault = matches!(s.info.termination, Some(Termination::Fault(_)));
        if s.truncated && !fault && i + 1 != max_steps {
            return fail(format!(
                "step {i}: truncated before the time limit ({max_steps} steps)"
            ));
        }
        if s.terminated != (s.info.termination.is_some() && !fault) || (fault && !s.truncated) {
            return fail(format!(
                "step {i}: `terminated`/`truncated` disagree with info.termination"
            ));
        }
    }

    // Clipping: an out-of-range action acts as its clipped value.
    env.reset(Some(seed), ResetOptions::default())?;
    let wild = env.step([5.0, -7.0])?;
    env.reset(Some(seed), ResetOptions::default())?;
    let clipped = env.step([1.0, -1.0])?;
    if step_bits(&wild) != step_bits(&clipped) {
        return fail("an out-of-range action was not clipped to the action space".into());
    }

    // NaN is an error that leaves the env usable.
    if !matches!(
        env.step([f32::NAN, 0.0]),
        Err(EnvError::InvalidAction { .. })
    ) {
        return fail("a NaN action was not rejected".into());
    }
    env.step([0.5, 0.0])?;

    // A finished episode cannot be stepped.
    let start = env.task().map(|t| t.start).unwrap_or_default();
    let at_goal = Task {
        start,
        goal: [start.x, start.y],
    };
    env.reset(
        Some(seed),
        ResetOptions {
            task: Some(at_goal),
        },
    )?;
    let done = env.step([0.0, 0.0])?;
    if !done.terminated || !done.info.success {
        return fail("an episode that starts on its goal did not terminate with success".into());
    }
    if !matches!(env.step([0.0, 0.0]), Err(EnvError::NeedsReset(_))) {
        return fail("stepping a finished episode was not an error".into());
    }
    Ok(CheckReport {
        steps: first.len() + second.len() + 4,
    })
}

fn rollout(env: &mut RockCrawlEnv, seed: u64, steps: usize) -> Result<Vec<Step>> {
    env.reset(Some(seed), ResetOptions::default())?;
    let mut out = Vec::with_capacity(steps);
    for i in 0..steps {
        let s = env.step(SCRIPT[i % SCRIPT.len()])?;
        let done = s.terminated || s.truncated;
        out.push(s);
        if done {
            break;
        }
    }
    Ok(out)
}

fn obs_bits(o: &Observation) -> Vec<u32> {
    let mut v = vec![o.heading_error.to_bits(), o.speed.to_bits()];
    v.extend(o.crop.iter().map(|c| c.to_bits()));
    v
}

fn step_bits(s: &Step) -> (Vec<u32>, u32, bool, bool) {
    (
        obs_bits(&s.obs),
        s.reward.to_bits(),
        s.terminated,
        s.truncated,
    )
}
