//! The vector env's environments and its two autoreset modes.
//!
//! `same_step` is `vw_env::VecEnv`'s rule (a finished environment is reset inside the
//! step that finished it; its last observation travels in `final_obs`). `next_step` is
//! Gymnasium's default and what RLlib's `SingleAgentEnvRunner` assumes: the finishing
//! step returns the last observation itself, and the environment's *next* step ignores
//! its action and returns the new episode's first observation with reward 0 and no
//! flags. Either way environment `i` plays the same episodes from the same seed.

use std::path::Path;

use pyo3::prelude::*;
use rayon::prelude::*;
use vw_env::{
    Action, EnvConfig, ObservationSpace, ResetInfo, ResetOptions, RewardTerms, RockCrawlEnv,
    StepInfo, VecStep,
};

use crate::errors::{Kind, err};

/// When a finished environment is reset.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Autoreset {
    /// Inside the step that finished it.
    SameStep,
    /// On the step after it (that step's action is ignored).
    NextStep,
}

impl Autoreset {
    /// `"same_step"` or `"next_step"`; anything else is a `ConfigError`.
    pub fn parse(mode: &str) -> PyResult<Self> {
        match mode {
            "same_step" => Ok(Self::SameStep),
            "next_step" => Ok(Self::NextStep),
            other => Err(err(
                Kind::Config,
                format!("unknown autoreset_mode {other:?}: use \"same_step\" or \"next_step\""),
            )),
        }
    }

    /// Its name, as Gymnasium's `AutoresetMode` values spell it.
    pub fn name(self) -> &'static str {
        match self {
            Self::SameStep => "same_step",
            Self::NextStep => "next_step",
        }
    }
}

/// The info of a `next_step` reset step: no reward, the start's position and distance.
fn reset_step_info(info: &ResetInfo, roll: f32, pitch: f32) -> StepInfo {
    StepInfo {
        terms: RewardTerms::default(),
        roll,
        pitch,
        tilt_rate: [0.0, 0.0],
        distance_to_goal: info.distance_to_goal,
        progress: 0.0,
        success: false,
        time: 0.0,
        position: info.position,
        termination: None,
    }
}

/// `n` environments on one terrain, stepped in parallel on the current rayon pool.
#[derive(Debug)]
pub struct Envs {
    envs: Vec<RockCrawlEnv>,
    mode: Autoreset,
    /// `next_step`: environments whose last step finished their episode.
    finished: Vec<bool>,
    /// `next_step`: the seed the next resets take (environment `i`: `seed + i`), set by
    /// [`Envs::reset_on_next_step`]; None continues each environment's stream.
    next_seed: Option<u64>,
}

/// One environment's step: `(obs, reward, terminated, truncated, info, final_obs)`.
type One = vw_env::EnvStep;

impl Envs {
    /// `n` environments on one shared terrain built from `config`; `n >= 1` (the
    /// Python constructor refuses 0 before it gets here).
    pub fn new(
        config: &EnvConfig,
        n: usize,
        assets: &Path,
        mode: Autoreset,
    ) -> vw_env::Result<Self> {
        let terrain = config.build_terrain(assets)?;
        let envs = (0..n)
            .map(|_| RockCrawlEnv::with_terrain(config.clone(), &terrain))
            .collect::<vw_env::Result<_>>()?;
        Ok(Self {
            envs,
            mode,
            finished: vec![false; n],
            next_seed: None,
        })
    }

    /// Number of environments.
    pub fn len(&self) -> usize {
        self.envs.len()
    }

    /// The environments (read-only).
    pub fn envs(&self) -> &[RockCrawlEnv] {
        &self.envs
    }

    /// The autoreset mode.
    pub fn mode(&self) -> Autoreset {
        self.mode
    }

    /// Observation bounds (the same for every environment).
    pub fn observation_space(&self) -> ObservationSpace {
        self.envs[0].observation_space()
    }

    /// Resets every environment; `Some(seed)` seeds environment `i` with `seed + i`.
    pub fn reset(&mut self, seed: Option<u64>) -> vw_env::Result<Vec<vw_env::Observation>> {
        self.finished.iter_mut().for_each(|f| *f = false);
        self.next_seed = None;
        self.envs
            .par_iter_mut()
            .enumerate()
            .map(|(i, env)| {
                let seed = seed.map(|s| s.wrapping_add(i as u64));
                Ok(env.reset(seed, ResetOptions::default())?.0)
            })
            .collect()
    }

    /// `next_step`: every environment resets on the next step, environment `i` seeded
    /// with `seed + i` (how a stage change starts its first episodes).
    pub fn reset_on_next_step(&mut self, seed: u64) {
        self.finished.iter_mut().for_each(|f| *f = true);
        self.next_seed = Some(seed);
    }

    /// Steps every environment with its action under the autoreset mode.
    pub fn step(&mut self, actions: &[Action]) -> vw_env::Result<VecStep> {
        vw_env::check_actions(self.envs.len(), actions)?;
        let (mode, seed) = (self.mode, self.next_seed.take());
        let results: Vec<One> = self
            .envs
            .par_iter_mut()
            .zip(self.finished.par_iter_mut())
            .zip(actions.par_iter())
            .enumerate()
            .map(|(i, ((env, finished), &action))| {
                let seed = seed.map(|s| s.wrapping_add(i as u64));
                step_one(env, finished, action, mode, seed)
            })
            .collect::<vw_env::Result<_>>()?;
        Ok(results.into_iter().collect())
    }
}

/// One environment's step (see the module doc for the two modes); `seed` reseeds a
/// `next_step` reset.
fn step_one(
    env: &mut RockCrawlEnv,
    finished: &mut bool,
    action: Action,
    mode: Autoreset,
    seed: Option<u64>,
) -> vw_env::Result<One> {
    if *finished {
        // next_step: this step is the reset; the action is ignored.
        *finished = false;
        let (first, info) = env.reset(seed, ResetOptions::default())?;
        let step_info = reset_step_info(&info, first.roll, first.pitch);
        return Ok((first, 0.0, false, false, step_info, None));
    }
    if mode == Autoreset::SameStep {
        return vw_env::step_and_autoreset(env, action);
    }
    // next_step: a finished episode returns its last observation; the next call resets.
    let step = env.step(action)?;
    *finished = step.terminated || step.truncated;
    Ok((
        step.obs,
        step.reward,
        step.terminated,
        step.truncated,
        step.info,
        None,
    ))
}
