//! Environment configuration: which terrain, which task, which reward, which physics.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use vw_sim::{SimConfig, VehicleModel};
use vw_terrain::{
    CleanConfig, CropConfig, Curriculum, Heightmap, ScanConfig, TerrainPreset, TerrainSource,
};

use crate::error::{EnvError, Result};
use crate::legacy::upgrade_env_table;
use crate::reward::RewardConfig;
use crate::task::TaskConfig;
use crate::variety::VarietyConfig;

/// The environment's versioned id, as registered with Gymnasium.
pub const ENV_ID: &str = "RockCrawl-v0";

/// Where the rugged end map of the curriculum comes from; the stage's weight `w` blends
/// it from flat (paper eq. 1) whatever the source.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, documented::DocumentedFields)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum TerrainChoice {
    /// The generated boulder course (presets `stage1`..`stage4`).
    Generated,
    /// Tiled patches of the real testbed scan 19 (preset `scan_patches`).
    ScanPatches,
    /// A real testbed scan's rock field (preset `testbed_scan_19`).
    RealScan,
    /// Any built-in preset by name.
    Preset {
        /// Preset name (see `vw terrain list`).
        name: String,
    },
    /// A preset file.
    PresetFile {
        /// Path to the TOML preset.
        path: PathBuf,
    },
    /// A real scan file in the testbed format (or as `config` describes), cleaned and
    /// cropped to its rock field (a `kind = "scan"` preset with default settings).
    Scan {
        /// The scan (BMP or PNG); relative paths resolve against the asset directory.
        path: PathBuf,
        /// How to read it. Default: the testbed format.
        #[serde(default)]
        config: ScanConfig,
        /// How its artefacts are excluded. Default: on, see `CleanConfig`.
        #[serde(default)]
        clean: CleanConfig,
    },
    /// A new map every episode: a seeded boulder course or patches of a training scan
    /// (see [`VarietyConfig`]), for training. Training's validation and
    /// [`EnvConfig::build_terrain`] use the generated course, Table I's, as the one fixed
    /// map; `vw eval` and `vw replay` refuse it.
    Variety(VarietyConfig),
}

/// Everything that defines an environment. Defaults: stage 1 of the generated course,
/// the paper's task, reward and 15 s limit, the bundled V4W at 200 Hz physics / 10 Hz control.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, documented::DocumentedFields)]
#[serde(default, deny_unknown_fields)]
pub struct EnvConfig {
    /// Curriculum stage, 1-based (weights from `curriculum`). Default 1.
    pub stage: usize,
    /// Curriculum weights per stage. Default `[0.25, 0.5, 0.75, 1.0]`.
    pub curriculum: Curriculum,
    /// Rugged-map source. Default generated.
    pub terrain: TerrainChoice,
    /// Overrides the terrain preset's seed (a different course). Default none.
    pub terrain_seed: Option<u64>,
    /// Episode time limit `T` (s). Default 15.
    pub episode_seconds: f32,
    /// Start/goal sampling.
    pub task: TaskConfig,
    /// Reward weights.
    pub reward: RewardConfig,
    /// Local elevation crop.
    pub crop: CropConfig,
    /// Physics and low-level control.
    pub sim: SimConfig,
    /// Vehicle model file; `None` is the bundled V4W.
    pub vehicle_model: Option<PathBuf>,
}

impl Default for EnvConfig {
    fn default() -> Self {
        Self {
            stage: 1,
            curriculum: Curriculum::default(),
            terrain: TerrainChoice::Generated,
            terrain_seed: None,
            episode_seconds: 15.0,
            task: TaskConfig::default(),
            reward: RewardConfig::default(),
            crop: CropConfig::default(),
            sim: SimConfig::default(),
            vehicle_model: None,
        }
    }
}

impl EnvConfig {
    /// The default config at `stage`.
    pub fn stage(stage: usize) -> Self {
        Self {
            stage,
            ..Self::default()
        }
    }

    /// Checks every field (the simulator and model are checked when built).
    pub fn validate(&self) -> Result<()> {
        self.curriculum.weight(self.stage).map_err(|_| {
            EnvError::config(
                "stage",
                self.stage,
                "must be between 1 and the number of curriculum stages",
            )
        })?;
        vw_range::positive("episode_seconds", self.episode_seconds)?;
        if let TerrainChoice::Variety(variety) = &self.terrain {
            variety.validate()?;
        }
        self.task.validate()?;
        self.reward.validate()
    }

    /// Parses TOML (an older layout is read into today's: [`upgrade_env_table`]);
    /// `origin` names it in errors.
    pub fn from_toml(text: &str, origin: &str) -> Result<Self> {
        let parse = |e: toml::de::Error| EnvError::ConfigParse {
            origin: origin.to_string(),
            message: e.to_string(),
        };
        let mut table: toml::Table = toml::from_str(text).map_err(parse)?;
        upgrade_env_table(&mut table)?;
        let cfg: Self = table.try_into().map_err(parse)?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// Reads a TOML file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| EnvError::Io {
            path: path.into(),
            source,
        })?;
        Self::from_toml(&text, &path.display().to_string())
    }

    /// The config as TOML (saved next to runs).
    pub fn to_toml(&self) -> Result<String> {
        toml::to_string_pretty(self).map_err(|e| EnvError::ConfigParse {
            origin: "serialise".into(),
            message: e.to_string(),
        })
    }

    /// The terrain preset this config selects, weight set to the stage's.
    pub fn terrain_preset(&self) -> Result<TerrainPreset> {
        let mut preset = match &self.terrain {
            TerrainChoice::Generated | TerrainChoice::Variety(_) => TerrainPreset::stage(4)?,
            TerrainChoice::ScanPatches => TerrainPreset::builtin("scan_patches")?,
            TerrainChoice::RealScan => TerrainPreset::builtin("testbed_scan_19")?,
            TerrainChoice::Preset { name } => TerrainPreset::builtin(name)?,
            TerrainChoice::PresetFile { path } => TerrainPreset::from_file(path)?,
            TerrainChoice::Scan {
                path,
                config,
                clean,
            } => TerrainPreset {
                name: path.display().to_string(),
                description: String::new(),
                seed: 0,
                weight: 1.0,
                source: TerrainSource::Scan {
                    path: path.clone(),
                    config: config.clone(),
                    crop_to_field: true,
                    clean: *clean,
                },
            },
        };
        preset.weight = self.curriculum.weight(self.stage)?;
        if let Some(seed) = self.terrain_seed {
            preset.seed = seed;
        }
        Ok(preset)
    }

    /// Builds the stage's terrain (bundled data from `assets`).
    pub fn build_terrain(&self, assets: &Path) -> Result<Heightmap> {
        self.validate()?;
        Ok(self.terrain_preset()?.build(assets)?)
    }

    /// Loads the vehicle model.
    pub fn vehicle(&self) -> Result<VehicleModel> {
        Ok(match &self.vehicle_model {
            Some(path) => VehicleModel::from_file(path)?,
            None => VehicleModel::v4w()?,
        })
    }

    /// Control steps per episode (`T / control_dt`, rounded).
    pub fn max_steps(&self) -> usize {
        (f64::from(self.episode_seconds) / f64::from(self.sim.control_dt)).round() as usize
    }
}
