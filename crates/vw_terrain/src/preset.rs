//! Terrain presets: named, versionable data files describing how to build a map.
//!
//! A preset is TOML: a source (generator config, image, or real scan), a seed and a
//! curriculum weight. The built-in ones live in `crates/vw_terrain/presets/` and are
//! compiled in; users write their own in the same format. Relative paths inside a preset
//! are resolved against the asset directory ([`crate::asset_dir`]).

use std::path::{Path, PathBuf};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::cleaned::CleanScan;
use crate::curriculum::interpolate;
use crate::error::{Result, TerrainError};
use crate::generator::{
    RockFieldConfig, ScanPatchConfig, generate_rock_field, generate_scan_patches,
};
use crate::heightmap::Heightmap;
use crate::image_io::{HeightRange, ImageGeometry, load_heightmap};
use crate::scan::{Scan, ScanConfig};
use crate::scan_clean::CleanConfig;

/// Where a preset's rugged map comes from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum TerrainSource {
    /// The boulder-field generator.
    RockField {
        /// Generator parameters (defaults: the paper's testbed).
        #[serde(default)]
        config: RockFieldConfig,
    },
    /// Patches of a real scan's rock field, tiled with random flips.
    ScanPatches {
        /// The scan file.
        scan: PathBuf,
        /// How to read the scan.
        #[serde(default)]
        scan_config: ScanConfig,
        /// Tiling parameters.
        #[serde(default)]
        config: ScanPatchConfig,
    },
    /// A heightmap image as it is.
    Image {
        /// BMP or PNG file.
        path: PathBuf,
        /// Extent and height range of the image.
        geometry: ImageGeometry,
    },
    /// A real scan with its no-data cells filled.
    Scan {
        /// The scan file.
        path: PathBuf,
        /// How to read the scan.
        #[serde(default)]
        config: ScanConfig,
        /// Keep only the rock field. Default true.
        #[serde(default = "yes")]
        crop_to_field: bool,
        /// How mapping artefacts are found and excluded (default: on, see
        /// [`CleanConfig`]). Excluded pixels are off the map; with `crop_to_field` the map
        /// is the bounding box of the kept pixels.
        #[serde(default)]
        clean: CleanConfig,
    },
}

fn yes() -> bool {
    true
}

fn one() -> f32 {
    1.0
}

/// A named recipe for a terrain: source, seed and curriculum weight.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TerrainPreset {
    /// Short name (`stage3`).
    pub name: String,
    /// One line for people.
    #[serde(default)]
    pub description: String,
    /// Seed of the generator's RNG (ChaCha8). Ignored by image and scan sources.
    #[serde(default)]
    pub seed: u64,
    /// Curriculum weight `w` of eq. 1 in `[0, 1]`: 0 is flat, 1 the rugged map. Default 1.
    #[serde(default = "one")]
    pub weight: f32,
    /// Where the rugged map comes from.
    pub source: TerrainSource,
}

/// The built-in presets, `(name, TOML)`.
const BUILTIN: &[(&str, &str)] = &[
    ("stage1", include_str!("../presets/stage1.toml")),
    ("stage2", include_str!("../presets/stage2.toml")),
    ("stage3", include_str!("../presets/stage3.toml")),
    ("stage4", include_str!("../presets/stage4.toml")),
    ("scan_patches", include_str!("../presets/scan_patches.toml")),
    (
        "testbed_scan_19",
        include_str!("../presets/testbed_scan_19.toml"),
    ),
];

impl TerrainPreset {
    /// Names of the built-in presets.
    pub fn builtin_names() -> Vec<&'static str> {
        BUILTIN.iter().map(|(n, _)| *n).collect()
    }

    /// A built-in preset by name.
    pub fn builtin(name: &str) -> Result<Self> {
        let (_, text) = BUILTIN.iter().find(|(n, _)| *n == name).ok_or_else(|| {
            TerrainError::UnknownPreset {
                name: name.to_string(),
                known: Self::builtin_names().join(", "),
            }
        })?;
        Self::from_toml(text, name)
    }

    /// The curriculum stage preset `stage{k}` (1-based).
    pub fn stage(stage: usize) -> Result<Self> {
        Self::builtin(&format!("stage{stage}"))
    }

    /// Parses preset TOML; `origin` names it in errors.
    pub fn from_toml(text: &str, origin: &str) -> Result<Self> {
        let preset: Self = toml::from_str(text).map_err(|e| TerrainError::PresetParse {
            origin: origin.to_string(),
            source: Box::new(e),
        })?;
        preset.validate()?;
        Ok(preset)
    }

    /// Reads a preset file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| TerrainError::io(path, e))?;
        Self::from_toml(&text, &path.display().to_string())
    }

    /// The preset as TOML (for saving next to generated maps).
    pub fn to_toml(&self) -> Result<String> {
        Ok(toml::to_string_pretty(self)?)
    }

    /// Checks the weight and the source's parameters.
    pub fn validate(&self) -> Result<()> {
        vw_range::unit("weight", self.weight)?;
        match &self.source {
            TerrainSource::RockField { config } => config.validate(),
            TerrainSource::ScanPatches {
                scan_config,
                config,
                ..
            } => {
                scan_config.validate()?;
                config.validate()
            }
            TerrainSource::Image { geometry, .. } => geometry.validate(),
            TerrainSource::Scan { config, clean, .. } => {
                config.validate()?;
                clean.validate()
            }
        }
    }

    /// The height range that pixel values span for this source (for saving images whose
    /// pixels mean the same heights at every curriculum stage).
    pub fn height_range(&self) -> HeightRange {
        match &self.source {
            TerrainSource::RockField { config } => HeightRange {
                min: 0.0,
                max: config.max_height,
            },
            TerrainSource::ScanPatches { config, .. } => HeightRange {
                min: 0.0,
                max: config.max_height,
            },
            TerrainSource::Image { geometry, .. } => geometry.height_range,
            TerrainSource::Scan { config, .. } => config.geometry.height_range,
        }
    }

    /// Builds the rugged end map `I_N` (weight not applied).
    pub fn build_rugged(&self, assets: &Path) -> Result<Heightmap> {
        self.validate()?;
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        match &self.source {
            TerrainSource::RockField { config } => generate_rock_field(config, &mut rng),
            TerrainSource::ScanPatches {
                scan,
                scan_config,
                config,
            } => {
                let field = Scan::load(resolve(assets, scan), scan_config)?.rock_field()?;
                generate_scan_patches(config, &field, &mut rng)
            }
            TerrainSource::Image { path, geometry } => {
                load_heightmap(resolve(assets, path), geometry)
            }
            TerrainSource::Scan {
                path,
                config,
                crop_to_field,
                clean,
            } if clean.enabled => {
                let scan = CleanScan::load(resolve(assets, path), config, clean)?;
                if *crop_to_field {
                    scan.rock_field()
                } else {
                    scan.heightmap()
                }
            }
            TerrainSource::Scan {
                path,
                config,
                crop_to_field,
                ..
            } => {
                let scan = Scan::load(resolve(assets, path), config)?;
                if *crop_to_field {
                    scan.rock_field()
                } else {
                    Ok(scan.heightmap().clone())
                }
            }
        }
    }

    /// Builds the terrain: the rugged map blended from flat by `weight` (eq. 1).
    pub fn build(&self, assets: &Path) -> Result<Heightmap> {
        interpolate(&self.build_rugged(assets)?, self.weight)
    }
}

/// A set of real scans sharing one geometry (the bundled testbed scans).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScanSet {
    /// Short name.
    pub name: String,
    /// Provenance, for people.
    #[serde(default)]
    pub description: String,
    /// Folder of the files, relative to the asset directory.
    pub directory: PathBuf,
    /// File names inside `directory`.
    pub files: Vec<String>,
    /// How every scan of the set is read.
    #[serde(default)]
    pub config: ScanConfig,
    /// How every scan of the set is cleaned.
    #[serde(default)]
    pub clean: CleanConfig,
}

impl ScanSet {
    /// The bundled testbed scans.
    pub fn testbed() -> Result<Self> {
        Self::from_toml(
            include_str!("../presets/testbed_scans.toml"),
            "testbed_scans",
        )
    }

    /// Parses scan-set TOML; `origin` names it in errors.
    pub fn from_toml(text: &str, origin: &str) -> Result<Self> {
        let set: Self = toml::from_str(text).map_err(|e| TerrainError::PresetParse {
            origin: origin.to_string(),
            source: Box::new(e),
        })?;
        set.config.validate()?;
        set.clean.validate()?;
        if set.files.is_empty() {
            return Err(TerrainError::invalid(
                "files",
                origin,
                "a scan set needs at least one file",
            ));
        }
        Ok(set)
    }

    /// Reads a scan-set file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| TerrainError::io(path, e))?;
        Self::from_toml(&text, &path.display().to_string())
    }

    /// A built-in scan set by name (`testbed`).
    pub fn builtin(name: &str) -> Result<Self> {
        match name {
            "testbed" => Self::testbed(),
            _ => Err(TerrainError::UnknownPreset {
                name: name.to_string(),
                known: "testbed".into(),
            }),
        }
    }

    /// Full paths of the scans, resolved against `assets`.
    pub fn paths(&self, assets: &Path) -> Vec<PathBuf> {
        let dir = resolve(assets, &self.directory);
        self.files.iter().map(|f| dir.join(f)).collect()
    }
}

fn resolve(assets: &Path, path: &Path) -> PathBuf {
    if path.is_absolute() {
        path.to_path_buf()
    } else {
        assets.join(path)
    }
}
