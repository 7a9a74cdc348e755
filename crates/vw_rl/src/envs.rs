//! The training environments: one vector env whose members may drive on different
//! curriculum levels, each level's terrain blended once and cached; with terrain variety,
//! member `i` draws its maps from stream `i`, blended at its level's weight.

use std::collections::BTreeMap;
use std::path::Path;

use vw_env::{
    EnvConfig, MapStream, Observation, RewardShaping, RockCrawlEnv, TerrainChoice, VarietySources,
    VecEnv,
};
use vw_terrain::{Heightmap, interpolate};

use crate::curriculum::weight_key;
use crate::error::Result;

/// The blended terrain of each weight, built on first use.
#[derive(Debug)]
struct TerrainCache {
    rugged: Heightmap,
    maps: BTreeMap<i32, Heightmap>,
}

impl TerrainCache {
    fn get(&mut self, w: f32) -> Result<&Heightmap> {
        let key = weight_key(w);
        if !self.maps.contains_key(&key) {
            let map = interpolate(&self.rugged, w)?;
            self.maps.insert(key, map);
        }
        Ok(&self.maps[&key])
    }
}

/// Environments for PPO's rollouts.
#[derive(Debug)]
pub struct TrainingEnvs {
    base: EnvConfig,
    shaping: RewardShaping,
    /// The blended maps of one fixed terrain; `None` with terrain variety.
    cache: Option<TerrainCache>,
    weights: Vec<f32>,
    vec: VecEnv,
}

fn build(
    base: &EnvConfig,
    shaping: RewardShaping,
    cache: &mut TerrainCache,
    weights: &[f32],
) -> Result<VecEnv> {
    let mut envs = Vec::with_capacity(weights.len());
    for &w in weights {
        let mut env = RockCrawlEnv::with_terrain(base.clone(), cache.get(w)?)?;
        env.set_reward_shaping(shaping)?;
        envs.push(env);
    }
    Ok(VecEnv::from_envs(envs)?)
}

impl TrainingEnvs {
    /// Environments at `weights` (one per environment) blended from `base`'s rugged
    /// terrain (paper eq. 1: `w * rugged`), or from their own map streams with variety;
    /// rewarded with `shaping`'s extra terms.
    pub fn new(
        base: &EnvConfig,
        shaping: RewardShaping,
        assets: &Path,
        weights: &[f32],
    ) -> Result<Self> {
        base.validate()?;
        let (cache, vec) = if let TerrainChoice::Variety(variety) = &base.terrain {
            let sources = VarietySources::load(variety, assets)?;
            let mut envs = Vec::with_capacity(weights.len());
            for (i, &w) in weights.iter().enumerate() {
                let maps = MapStream::new(sources.clone(), i as u64, w)?;
                let mut env = RockCrawlEnv::with_maps(base.clone(), maps)?;
                env.set_reward_shaping(shaping)?;
                envs.push(env);
            }
            (None, VecEnv::from_envs(envs)?)
        } else {
            let mut cache = TerrainCache {
                rugged: base.terrain_preset()?.build_rugged(assets)?,
                maps: BTreeMap::new(),
            };
            let vec = build(base, shaping, &mut cache, weights)?;
            (Some(cache), vec)
        };
        Ok(Self {
            base: base.clone(),
            shaping,
            cache,
            weights: weights.to_vec(),
            vec,
        })
    }

    /// Moves the environments to new weights (call `reset` afterwards): rebuilt on the
    /// cached blends, or, with variety, their map streams set to the new weights.
    pub fn set_weights(&mut self, weights: &[f32]) -> Result<()> {
        match &mut self.cache {
            Some(cache) => self.vec = build(&self.base, self.shaping, cache, weights)?,
            None => {
                for (env, &w) in self.vec.envs_mut().iter_mut().zip(weights) {
                    env.set_terrain_weight(w)?;
                }
            }
        }
        self.weights = weights.to_vec();
        Ok(())
    }

    /// The terrain weight of each environment.
    pub fn weights(&self) -> &[f32] {
        &self.weights
    }

    /// The vector env (read-only: e.g. each member's terrain).
    pub fn vec(&self) -> &VecEnv {
        &self.vec
    }

    /// The vector env.
    pub fn vec_mut(&mut self) -> &mut VecEnv {
        &mut self.vec
    }

    /// Resets every environment, environment `i` with seed `seed + i`.
    pub fn reset(&mut self, seed: u64) -> Result<Vec<Observation>> {
        Ok(self.vec.reset(Some(seed))?)
    }
}
