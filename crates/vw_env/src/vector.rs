//! N environments stepped in parallel on all cores.

use std::path::Path;

use rayon::prelude::*;

use crate::config::{EnvConfig, TerrainChoice};
use crate::env::{ResetOptions, RockCrawlEnv};
use crate::error::{EnvError, Result};
use crate::info::StepInfo;
use crate::spaces::{Action, Observation, ObservationSpace};
use crate::variety::{MapStream, VarietySources};

/// The result of stepping every environment once.
#[derive(Debug, Clone, PartialEq)]
pub struct VecStep {
    /// Observation per environment: after autoreset, the *first* observation of the new
    /// episode for environments that just finished.
    pub obs: Vec<Observation>,
    /// Reward per environment.
    pub rewards: Vec<f32>,
    /// Terminated flags.
    pub terminated: Vec<bool>,
    /// Truncated flags.
    pub truncated: Vec<bool>,
    /// Step info per environment (of the step that was taken, before any reset).
    pub infos: Vec<StepInfo>,
    /// For environments that just finished: their final observation, needed to bootstrap
    /// `V(final_obs)` after a truncation. `None` elsewhere.
    pub final_obs: Vec<Option<Observation>>,
}

/// One environment's part of a [`VecStep`]: `(obs, reward, terminated, truncated, info,
/// final_obs)`.
pub type EnvStep = (Observation, f32, bool, bool, StepInfo, Option<Observation>);

impl FromIterator<EnvStep> for VecStep {
    /// Gathers the environments' parts in order.
    fn from_iter<I: IntoIterator<Item = EnvStep>>(iter: I) -> Self {
        let iter = iter.into_iter();
        let n = iter.size_hint().0;
        let mut out = VecStep {
            obs: Vec::with_capacity(n),
            rewards: Vec::with_capacity(n),
            terminated: Vec::with_capacity(n),
            truncated: Vec::with_capacity(n),
            infos: Vec::with_capacity(n),
            final_obs: Vec::with_capacity(n),
        };
        for (obs, reward, terminated, truncated, info, final_obs) in iter {
            out.obs.push(obs);
            out.rewards.push(reward);
            out.terminated.push(terminated);
            out.truncated.push(truncated);
            out.infos.push(info);
            out.final_obs.push(final_obs);
        }
        out
    }
}

/// Errors unless there is one action per environment and every value is finite.
pub fn check_actions(num_envs: usize, actions: &[Action]) -> Result<()> {
    if actions.len() != num_envs {
        return Err(EnvError::ActionCount {
            expected: num_envs,
            got: actions.len(),
        });
    }
    if let Some(bad) = actions.iter().find(|a| !a.iter().all(|v| v.is_finite())) {
        return Err(EnvError::InvalidAction { action: *bad });
    }
    Ok(())
}

/// One environment's step under same-step autoreset (see [`VecEnv`]): a finished
/// episode is reset at once, its last observation in `final_obs`.
pub fn step_and_autoreset(env: &mut RockCrawlEnv, action: Action) -> Result<EnvStep> {
    let step = env.step(action)?;
    if !(step.terminated || step.truncated) {
        return Ok((step.obs, step.reward, false, false, step.info, None));
    }
    let (first, _) = env.reset(None, ResetOptions::default())?;
    Ok((
        first,
        step.reward,
        step.terminated,
        step.truncated,
        step.info,
        Some(step.obs),
    ))
}

/// Environments that step together, in parallel (rayon).
///
/// Autoreset rule ("same-step", as Stable-Baselines3's `VecEnv`): when an environment
/// terminates or truncates, it is reset at once inside the same `step` call; the
/// returned `obs` is the new episode's first observation and the finished episode's last
/// one is in `final_obs`. Rewards, flags and infos belong to the step that was taken.
/// Environment `i` is seeded with `seed + i` at `reset(Some(seed))`; its later automatic
/// resets continue its own RNG stream, so a run is reproducible from one seed.
#[derive(Debug)]
pub struct VecEnv {
    envs: Vec<RockCrawlEnv>,
}

impl VecEnv {
    /// `n` environments on one shared terrain built from `config`; with terrain variety,
    /// environment `i` draws from map stream `i` (its own courses, the scans shared).
    pub fn new(config: &EnvConfig, n: usize, assets: &Path) -> Result<Self> {
        if n == 0 {
            return Err(EnvError::config("num_envs", 0, "must be > 0"));
        }
        if let TerrainChoice::Variety(variety) = &config.terrain {
            config.validate()?;
            let sources = VarietySources::load(variety, assets)?;
            let weight = config.curriculum.weight(config.stage)?;
            let envs = (0..n as u64)
                .into_par_iter()
                .map(|i| {
                    let maps = MapStream::new(sources.clone(), i, weight)?;
                    RockCrawlEnv::with_maps(config.clone(), maps)
                })
                .collect::<Result<_>>()?;
            return Ok(Self { envs });
        }
        let terrain = config.build_terrain(assets)?;
        let envs = (0..n)
            .map(|_| RockCrawlEnv::with_terrain(config.clone(), &terrain))
            .collect::<Result<_>>()?;
        Ok(Self { envs })
    }

    /// A vector of already built environments, each on its own terrain (e.g. a mix of
    /// curriculum stages). Errors if `envs` is empty.
    pub fn from_envs(envs: Vec<RockCrawlEnv>) -> Result<Self> {
        if envs.is_empty() {
            return Err(EnvError::config("num_envs", 0, "must be > 0"));
        }
        Ok(Self { envs })
    }

    /// Number of environments.
    pub fn len(&self) -> usize {
        self.envs.len()
    }

    /// Always false: a vector env holds at least one environment.
    pub fn is_empty(&self) -> bool {
        self.envs.is_empty()
    }

    /// The environments (read-only).
    pub fn envs(&self) -> &[RockCrawlEnv] {
        &self.envs
    }

    /// The environments, e.g. to set their terrain weights
    /// ([`RockCrawlEnv::set_terrain_weight`]).
    pub fn envs_mut(&mut self) -> &mut [RockCrawlEnv] {
        &mut self.envs
    }

    /// Observation bounds (the same for every environment).
    pub fn observation_space(&self) -> ObservationSpace {
        self.envs[0].observation_space()
    }

    /// Resets every environment; `Some(seed)` seeds environment `i` with `seed + i`.
    pub fn reset(&mut self, seed: Option<u64>) -> Result<Vec<Observation>> {
        self.envs
            .par_iter_mut()
            .enumerate()
            .map(|(i, env)| {
                Ok(env
                    .reset(
                        seed.map(|s| s.wrapping_add(i as u64)),
                        ResetOptions::default(),
                    )?
                    .0)
            })
            .collect()
    }

    /// Steps every environment with its action, autoresetting finished ones.
    pub fn step(&mut self, actions: &[Action]) -> Result<VecStep> {
        check_actions(self.envs.len(), actions)?;
        let results: Vec<EnvStep> = self
            .envs
            .par_iter_mut()
            .zip(actions.par_iter())
            .map(|(env, &action)| step_and_autoreset(env, action))
            .collect::<Result<_>>()?;
        Ok(results.into_iter().collect())
    }
}
