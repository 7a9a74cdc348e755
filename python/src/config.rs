//! Python keyword arguments -> [`vw_env::EnvConfig`], and where the bundled data lives.

use std::path::{Path, PathBuf};

use pyo3::prelude::*;
use vw_env::{EnvConfig, TerrainChoice};
use vw_terrain::{TerrainPreset, TerrainSource};

use crate::errors::{Kind, env_err, err};

/// The keyword arguments every constructor takes, gathered.
#[derive(Debug, Clone, Default)]
pub struct ConfigArgs {
    /// Curriculum stage, 1-based.
    pub stage: Option<i64>,
    /// Terrain source (see [`terrain_choice`]).
    pub terrain: Option<String>,
    /// Overrides the terrain preset's seed.
    pub terrain_seed: Option<u64>,
    /// Episode time limit (s).
    pub episode_seconds: Option<f32>,
    /// A whole `EnvConfig` as TOML (the file format of `vw eval --env-config`).
    pub config_toml: Option<String>,
}

/// Maps a `terrain=` string to the Rust choice:
/// `"generated"` (the boulder course of stages 1-4), `"scan_patches"` (tiled patches of
/// real scan 19), `"real_scan"` (the real scan 19 rock field), a path ending in `.toml`
/// (a preset file), or any other built-in preset name (`vw terrain list`).
pub fn terrain_choice(terrain: &str) -> PyResult<TerrainChoice> {
    let t = terrain.trim();
    Ok(match t {
        "" => {
            return Err(err(
                Kind::Config,
                "terrain must be \"generated\", \"scan_patches\", \"real_scan\", a preset name or a .toml preset path",
            ));
        }
        "generated" => TerrainChoice::Generated,
        "scan_patches" => TerrainChoice::ScanPatches,
        "real_scan" => TerrainChoice::RealScan,
        p if p.ends_with(".toml") => TerrainChoice::PresetFile { path: p.into() },
        name => {
            if !TerrainPreset::builtin_names().contains(&name) {
                return Err(err(
                    Kind::Config,
                    format!(
                        "unknown terrain {name:?}: use \"generated\", \"scan_patches\", \
                         \"real_scan\", a path to a .toml preset, or a built-in preset ({})",
                        TerrainPreset::builtin_names().join(", ")
                    ),
                ));
            }
            TerrainChoice::Preset { name: name.into() }
        }
    })
}

impl ConfigArgs {
    /// The config: `config_toml` (or the defaults), then each keyword that was given.
    pub fn build(&self) -> PyResult<EnvConfig> {
        let mut cfg = match &self.config_toml {
            Some(text) => {
                EnvConfig::from_toml(text, "config").map_err(|e| env_err("invalid config", &e))?
            }
            None => EnvConfig::default(),
        };
        if let Some(stage) = self.stage {
            let n = cfg.curriculum.weights.len();
            if stage < 1 || stage as usize > n {
                return Err(err(
                    Kind::Config,
                    format!("invalid stage {stage}: the curriculum has stages 1 to {n}"),
                ));
            }
            cfg.stage = stage as usize;
        }
        if let Some(t) = &self.terrain {
            cfg.terrain = terrain_choice(t)?;
        }
        if let Some(seed) = self.terrain_seed {
            cfg.terrain_seed = Some(seed);
        }
        if let Some(s) = self.episode_seconds {
            cfg.episode_seconds = s;
        }
        cfg.validate().map_err(|e| env_err("invalid config", &e))?;
        Ok(cfg)
    }
}

/// The asset directory to use: `assets` if given (it must exist), else
/// [`vw_terrain::asset_dir`] (`$VW_ASSET_DIR`, the checkout this was built in, `./assets`).
pub fn resolve_assets(assets: Option<PathBuf>) -> PyResult<PathBuf> {
    match assets {
        Some(dir) if dir.is_dir() => Ok(dir),
        Some(dir) => Err(err(
            Kind::Asset,
            format!("asset directory {} does not exist", dir.display()),
        )),
        None => Ok(vw_terrain::asset_dir()),
    }
}

/// Checks up front that the files the terrain needs exist, to fail with a message that
/// says how to fix it rather than the terrain loader's bare I/O error.
pub fn check_terrain_files(cfg: &EnvConfig, assets: &Path) -> PyResult<()> {
    let preset = cfg
        .terrain_preset()
        .map_err(|e| env_err("cannot select the terrain", &e))?;
    let file = match &preset.source {
        TerrainSource::ScanPatches { scan, .. } => Some(scan),
        TerrainSource::Image { path, .. } | TerrainSource::Scan { path, .. } => Some(path),
        TerrainSource::RockField { .. } => None,
    };
    // Relative paths in a preset are resolved against the asset directory.
    if let Some(path) = file.map(|f| assets.join(f))
        && !path.is_file()
    {
        return Err(err(
            Kind::Asset,
            format!(
                "terrain {:?} needs the scan {}, which does not exist: pass assets=DIR \
                 (or set VW_ASSET_DIR) to a directory holding terrain/testbed/*.bmp, \
                 e.g. the repository's assets/",
                preset.name,
                path.display()
            ),
        ));
    }
    Ok(())
}

/// The asset directory the Rust core falls back to (`$VW_ASSET_DIR`, the checkout it was
/// built in, or `./assets`).
#[pyfunction]
pub fn default_asset_dir() -> String {
    vw_terrain::asset_dir().display().to_string()
}

/// Names of the built-in terrain presets.
#[pyfunction]
pub fn terrain_presets() -> Vec<&'static str> {
    TerrainPreset::builtin_names()
}

/// The default environment config as TOML (every field, with its default).
#[pyfunction]
pub fn default_config_toml() -> PyResult<String> {
    EnvConfig::default()
        .to_toml()
        .map_err(|e| env_err("cannot serialise the config", &e))
}
