//! The training environments: one vector env whose members may drive on different
//! curriculum levels, each level's terrain blended once and cached.

use std::collections::BTreeMap;
use std::path::Path;

use vw_env::{EnvConfig, Observation, RewardShaping, RockCrawlEnv, VecEnv};
use vw_terrain::{Heightmap, interpolate};

use crate::curriculum::weight_key;
use crate::error::Result;

/// A 64-bit mix (splitmix64's finaliser) for deriving reset seeds.
pub fn mix_seed(a: u64, b: u64) -> u64 {
    let mut z = a ^ b.wrapping_mul(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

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
    cache: TerrainCache,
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
    /// terrain (paper eq. 1: `w * rugged`), rewarded with `shaping`'s extra terms.
    pub fn new(
        base: &EnvConfig,
        shaping: RewardShaping,
        assets: &Path,
        weights: &[f32],
    ) -> Result<Self> {
        base.validate()?;
        let mut cache = TerrainCache {
            rugged: base.terrain_preset()?.build_rugged(assets)?,
            maps: BTreeMap::new(),
        };
        let vec = build(base, shaping, &mut cache, weights)?;
        Ok(Self {
            base: base.clone(),
            shaping,
            cache,
            weights: weights.to_vec(),
            vec,
        })
    }

    /// Rebuilds the environments at new weights (call `reset` afterwards).
    pub fn set_weights(&mut self, weights: &[f32]) -> Result<()> {
        self.vec = build(&self.base, self.shaping, &mut self.cache, weights)?;
        self.weights = weights.to_vec();
        Ok(())
    }

    /// The terrain weight of each environment.
    pub fn weights(&self) -> &[f32] {
        &self.weights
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
