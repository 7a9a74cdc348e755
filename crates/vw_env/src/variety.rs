//! Terrain variety (`[env.terrain] kind = "variety"`): a rugged map drawn per episode,
//! either a freshly seeded boulder course or patches of a real training scan, so a
//! policy does not learn one course by heart. The drawn map is blended from flat at the
//! environment's weight (paper eq. 1) like every other source, so the curriculum works.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use vw_terrain::{
    CleanScan, Heightmap, RockFieldConfig, ScanPatchConfig, ScanSet, TerrainPreset, TerrainSource,
    generate_rock_field, generate_scan_patches, interpolate, is_held_out, training_scans,
};

use crate::error::{EnvError, Result};

/// Most generated courses one environment keeps (about 160 kB each at 1 cm).
pub const MAX_POOL: usize = 256;

/// Parameters of terrain variety.
///
/// Scan episodes tile patches of the scan's *cleaned* rock field over the generated
/// course's 3.1 m x 1.3 m, rather than drive the cleaned field itself: ten fixed fields
/// would be ten maps, with tasks of 1-1.8 m; patches give a new map each episode with the
/// course's 2-3 m tasks, and the cleaning keeps walls and streaks out of the patches.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct VarietyConfig {
    /// Fraction of episodes on a generated boulder course, in [0, 1]; the others drive on
    /// patches of a training scan. Default 0.5.
    pub generated_fraction: f32,
    /// Bundled testbed scans, by number (`scan_NN.bmp`), that scan episodes are tiled
    /// from, one drawn per episode. A held-out scan (`vw_terrain::HELD_OUT_SCANS`) is an
    /// error. Default: every training scan (1-9 and 19).
    pub scans: Vec<u32>,
    /// Generated courses per environment, 1..=256. Course `k` of an environment is a pure
    /// function of `seed`, the environment's stream and `k`; it is generated the first
    /// time an episode draws it (about 45 ms) and kept, and each generated episode draws
    /// one uniformly. Default 32. Scan maps need no pool: tiling one takes about 2 ms.
    pub pool: usize,
    /// Seed of the generated courses. Default 0.
    pub seed: u64,
    /// The boulder generator. Default: the stage presets' calibrated course (only the
    /// seed changes).
    pub rock_field: Option<RockFieldConfig>,
    /// The scan-patch tiling. Default: the `scan_patches` preset's (0.6 m patches, 0.1 m
    /// seams, 3.1 m x 1.3 m).
    pub scan_patches: ScanPatchConfig,
}

impl Default for VarietyConfig {
    fn default() -> Self {
        Self {
            generated_fraction: 0.5,
            // The compiled-in scan list always parses; were it not to, validation says so.
            scans: training_scans().unwrap_or_default(),
            pool: 32,
            seed: 0,
            rock_field: None,
            scan_patches: ScanPatchConfig::default(),
        }
    }
}

impl VarietyConfig {
    /// Checks every field; a held-out scan is an error.
    pub fn validate(&self) -> Result<()> {
        let f = self.generated_fraction;
        vw_range::unit("terrain.generated_fraction", f)?;
        if !(1..=MAX_POOL).contains(&self.pool) {
            return Err(EnvError::config(
                "terrain.pool",
                self.pool,
                "must be in 1..=256",
            ));
        }
        if f < 1.0 && self.scans.is_empty() {
            return Err(EnvError::config(
                "terrain.scans",
                "[]",
                "scan episodes (generated_fraction < 1) need at least one scan",
            ));
        }
        let bundled = vw_terrain::testbed_scans()?;
        for &n in &self.scans {
            if is_held_out(n) {
                return Err(EnvError::config(
                    "terrain.scans",
                    n,
                    "is a held-out scan (vw_terrain::HELD_OUT_SCANS: 10, 11, 12): no policy trains on it",
                ));
            }
            if !bundled.contains(&n) {
                return Err(EnvError::config(
                    "terrain.scans",
                    n,
                    "is not a bundled testbed scan (1-12, 19)",
                ));
            }
        }
        if let Some(rf) = &self.rock_field {
            rf.validate()?;
        }
        Ok(self.scan_patches.validate()?)
    }
}

/// Which map an episode drew.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum MapKey {
    /// Generated course `k` of the environment's pool.
    Generated(usize),
    /// Patches of testbed scan `scan`, tiled with `seed`.
    ScanPatches {
        /// The scan's number.
        scan: u32,
        /// The tiling's seed.
        seed: u64,
    },
}

/// What every environment of a vector env shares: the config and the cleaned rock fields
/// of the scans (loaded once, about 90 ms each).
#[derive(Debug)]
pub struct VarietySources {
    config: VarietyConfig,
    rock_field: RockFieldConfig,
    scans: Vec<Heightmap>,
}

impl VarietySources {
    /// Validates `config` and loads its scans from `assets`.
    pub fn load(config: &VarietyConfig, assets: &Path) -> Result<Arc<Self>> {
        config.validate()?;
        let rock_field = match &config.rock_field {
            Some(rf) => rf.clone(),
            None => match TerrainPreset::stage(4)?.source {
                TerrainSource::RockField { config } => config,
                _ => RockFieldConfig::default(),
            },
        };
        let set = ScanSet::testbed()?;
        let scans = config
            .scans
            .iter()
            .map(|&n| {
                let scan = CleanScan::load(set.path_of(assets, n)?, &set.config, &set.clean)?;
                Ok(scan.rock_field()?)
            })
            .collect::<Result<_>>()?;
        Ok(Arc::new(Self {
            config: config.clone(),
            rock_field,
            scans,
        }))
    }

    /// The highest point any rugged map can have (m); every map's floor is 0.
    pub fn max_height(&self) -> f32 {
        self.rock_field
            .max_height
            .max(self.config.scan_patches.max_height)
    }
}

/// One environment's maps: its pool of generated courses, the weight they are blended at,
/// and the map of the current episode.
#[derive(Debug)]
pub struct MapStream {
    sources: Arc<VarietySources>,
    stream: u64,
    weight: f32,
    courses: BTreeMap<usize, Heightmap>,
    current: Option<(MapKey, f32)>,
    switches: usize,
}

impl MapStream {
    /// The maps of stream `stream` (a vector env gives environment `i` stream `i`),
    /// blended at `weight`.
    pub fn new(sources: Arc<VarietySources>, stream: u64, weight: f32) -> Result<Self> {
        check_weight(weight)?;
        Ok(Self {
            sources,
            stream,
            weight,
            courses: BTreeMap::new(),
            current: None,
            switches: 0,
        })
    }

    /// The curriculum weight `w` of the maps (eq. 1).
    pub fn weight(&self) -> f32 {
        self.weight
    }

    /// Sets the weight of the maps drawn from the next reset on.
    pub fn set_weight(&mut self, weight: f32) -> Result<()> {
        check_weight(weight)?;
        self.weight = weight;
        Ok(())
    }

    /// The current episode's map.
    pub fn current(&self) -> Option<MapKey> {
        self.current.map(|(key, _)| key)
    }

    /// How many resets moved to another map than the episode before's.
    pub fn switches(&self) -> usize {
        self.switches
    }

    /// The highest point of any map of the stream (m; the floor is 0).
    pub fn max_height(&self) -> f32 {
        self.sources.max_height()
    }

    /// Draws the next episode's map from `rng`.
    pub fn draw(&self, rng: &mut impl Rng) -> MapKey {
        let c = &self.sources.config;
        if rng.random::<f32>() < c.generated_fraction {
            MapKey::Generated(rng.random_range(0..c.pool))
        } else {
            let i = rng.random_range(0..c.scans.len());
            MapKey::ScanPatches {
                scan: c.scans[i],
                seed: rng.random(),
            }
        }
    }

    /// Makes `key` the current map: `Some(blended map)` when it differs from the last
    /// one (map or weight), `None` when the last map stands.
    pub fn enter(&mut self, key: MapKey) -> Result<Option<Heightmap>> {
        if self.current == Some((key, self.weight)) {
            return Ok(None);
        }
        if self.current.is_some_and(|(last, _)| last != key) {
            self.switches += 1;
        }
        let weight = self.weight;
        let map = match key {
            MapKey::Generated(k) => interpolate(self.course(k)?, weight)?,
            MapKey::ScanPatches { scan, seed } => {
                let s = &self.sources;
                let i = s
                    .config
                    .scans
                    .iter()
                    .position(|&n| n == scan)
                    .ok_or_else(|| {
                        EnvError::config("terrain.scans", scan, "is not among the variety's scans")
                    })?;
                let mut rng = ChaCha8Rng::seed_from_u64(seed);
                let patches = generate_scan_patches(&s.config.scan_patches, &s.scans[i], &mut rng)?;
                interpolate(&patches, weight)?
            }
        };
        self.current = Some((key, weight));
        Ok(Some(map))
    }

    /// Generated course `k` of the pool, built on first use and kept.
    fn course(&mut self, k: usize) -> Result<&Heightmap> {
        let s = &self.sources;
        if !self.courses.contains_key(&k) {
            let seed = mix_seed(mix_seed(s.config.seed, self.stream), k as u64);
            let course = generate_rock_field(&s.rock_field, &mut ChaCha8Rng::seed_from_u64(seed))?;
            self.courses.insert(k, course);
        }
        Ok(&self.courses[&k])
    }
}

fn check_weight(w: f32) -> Result<()> {
    Ok(vw_range::unit("weight", w)?)
}

/// A 64-bit mix of two values (splitmix64's finaliser), for deriving seeds.
pub fn mix_seed(a: u64, b: u64) -> u64 {
    let mut z = a ^ b.wrapping_mul(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}
