//! SWAE checkpoints: a directory holding
//!
//! - `config.toml`: the full [`SwaeConfig`] the network was trained with (feed it back to
//!   `vw swae train --config` to retrain);
//! - `encoder.toml`: the manifest: format version, crop size, latent size, latent
//!   normalisation statistics, the weights file's length and FNV-1a 64 checksum, and a
//!   training summary;
//! - `weights.bpk`: encoder + decoder parameters in burn's burnpack format.
//!
//! Loading checks everything it can and fails with [`SwaeError::BadCheckpoint`] (never a
//! panic) on a missing, truncated, corrupted or mismatched file.

use std::path::{Path, PathBuf};

use burn::module::Module;
use burn::store::ModuleRecord;
use burn::tensor::{Bytes, Device};
use serde::{Deserialize, Serialize};

use crate::config::SwaeConfig;
use crate::error::{Result, SwaeError};
use crate::eval::LatentNorm;
use crate::model::Swae;
use crate::write_atomic;
use vw_files::fnv1a64;

/// Manifest `format` value.
pub const FORMAT: &str = "vertiwheel-swae";
/// Manifest `version` this build writes and reads.
pub const VERSION: u32 = 1;
/// File names inside a checkpoint directory.
pub const CONFIG_FILE: &str = "config.toml";
/// Manifest file name.
pub const MANIFEST_FILE: &str = "encoder.toml";
/// Weights file name.
pub const WEIGHTS_FILE: &str = "weights.bpk";

/// What training produced, recorded in the manifest for people and reports.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrainingSummary {
    /// Epochs run.
    pub epochs: usize,
    /// Optimiser steps.
    pub steps: usize,
    /// Training crops.
    pub train_crops: usize,
    /// Mean loss of the last epoch.
    pub final_loss: f32,
    /// Held-out reconstruction RMSE after the last epoch (m), if measured.
    pub heldout_rmse_m: Option<f32>,
    /// Wall time of training (s).
    pub wall_s: f64,
    /// Crate version that trained it (`vw_learn_version` in manifests written before the
    /// crate was named `vw_swae`).
    #[serde(alias = "vw_learn_version")]
    pub vw_swae_version: String,
    /// Fingerprint of the terrains the training crops came from (hex; see
    /// [`crate::dataset::fingerprint`]).
    pub terrain_fingerprint: String,
}

/// The `encoder.toml` manifest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// Always [`FORMAT`].
    pub format: String,
    /// [`VERSION`].
    pub version: u32,
    /// Crop side the encoder takes (cells).
    pub crop_size: usize,
    /// Latent size.
    pub latent: usize,
    /// Weights file name, relative to the directory.
    pub weights: String,
    /// Length of the weights file (bytes).
    pub weights_bytes: u64,
    /// FNV-1a 64 checksum of the weights file, hex.
    pub weights_fnv1a64: String,
    /// Latent normalisation statistics.
    pub norm: LatentNorm,
    /// Training summary.
    #[serde(default)]
    pub training: TrainingSummary,
}

/// A loaded checkpoint.
#[derive(Debug)]
pub struct Checkpoint {
    /// The training config.
    pub config: SwaeConfig,
    /// The manifest.
    pub manifest: Manifest,
    /// The network, on the device it was loaded onto.
    pub model: Swae,
}

impl Checkpoint {
    /// Latent statistics.
    pub fn norm(&self) -> &LatentNorm {
        &self.manifest.norm
    }
}

/// Writes a checkpoint directory (created if needed; each file written atomically).
pub fn save_checkpoint(
    dir: impl AsRef<Path>,
    config: &SwaeConfig,
    model: &Swae,
    norm: &LatentNorm,
    training: TrainingSummary,
) -> Result<()> {
    let dir = dir.as_ref();
    config.validate()?;
    norm.validate(config.model.latent)?;
    std::fs::create_dir_all(dir).map_err(|e| SwaeError::io("creating", dir, e))?;
    let bytes = model
        .clone()
        .into_record()
        .into_bytes()
        .map_err(|e| SwaeError::BadCheckpoint {
            path: dir.to_path_buf(),
            reason: format!("cannot serialise weights: {e}"),
        })?;
    let bytes: &[u8] = &bytes;
    let manifest = Manifest {
        format: FORMAT.into(),
        version: VERSION,
        crop_size: config.dataset.crop.size,
        latent: config.model.latent,
        weights: WEIGHTS_FILE.into(),
        weights_bytes: bytes.len() as u64,
        weights_fnv1a64: format!("{:016x}", fnv1a64(bytes)),
        norm: norm.clone(),
        training,
    };
    let manifest_text =
        toml::to_string_pretty(&manifest).map_err(|source| SwaeError::Serialize {
            what: "checkpoint manifest".into(),
            source,
        })?;
    write_atomic(&dir.join(WEIGHTS_FILE), bytes)?;
    write_atomic(&dir.join(CONFIG_FILE), config.to_toml()?.as_bytes())?;
    write_atomic(&dir.join(MANIFEST_FILE), manifest_text.as_bytes())?;
    Ok(())
}

fn bad(path: &Path, reason: impl Into<String>) -> SwaeError {
    SwaeError::BadCheckpoint {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

fn read(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|e| SwaeError::io("reading", path, e))
}

/// Reads and checks the config and manifest of a checkpoint directory (no weights).
pub fn read_manifest(dir: impl AsRef<Path>) -> Result<(SwaeConfig, Manifest)> {
    let dir = dir.as_ref();
    let config_path = dir.join(CONFIG_FILE);
    let manifest_path = dir.join(MANIFEST_FILE);
    let config_text =
        String::from_utf8(read(&config_path)?).map_err(|_| bad(&config_path, "not UTF-8 text"))?;
    let config = SwaeConfig::from_toml(&config_text, &config_path.display().to_string())
        .map_err(|e| bad(&config_path, e.to_string()))?;
    let manifest_text = String::from_utf8(read(&manifest_path)?)
        .map_err(|_| bad(&manifest_path, "not UTF-8 text"))?;
    let manifest: Manifest =
        toml::from_str(&manifest_text).map_err(|e| bad(&manifest_path, e.to_string()))?;
    if manifest.format != FORMAT {
        return Err(bad(
            &manifest_path,
            format!("format `{}`, expected `{FORMAT}`", manifest.format),
        ));
    }
    if manifest.version != VERSION {
        return Err(bad(
            &manifest_path,
            format!("version {}, this build reads {VERSION}", manifest.version),
        ));
    }
    if manifest.latent != config.model.latent {
        return Err(bad(
            &manifest_path,
            format!(
                "latent size {} but {CONFIG_FILE} says {}",
                manifest.latent, config.model.latent
            ),
        ));
    }
    if manifest.crop_size != config.dataset.crop.size {
        return Err(bad(
            &manifest_path,
            format!(
                "crop size {} but {CONFIG_FILE} says {}",
                manifest.crop_size, config.dataset.crop.size
            ),
        ));
    }
    manifest
        .norm
        .validate(manifest.latent)
        .map_err(|e| bad(&manifest_path, e.to_string()))?;
    if Path::new(&manifest.weights).components().count() != 1 {
        return Err(bad(&manifest_path, "weights must be a plain file name"));
    }
    Ok((config, manifest))
}

/// Loads a checkpoint directory onto `device` (plain, or autodiff to continue training).
pub fn load_checkpoint(dir: impl AsRef<Path>, device: &Device) -> Result<Checkpoint> {
    let dir = dir.as_ref();
    let (config, manifest) = read_manifest(dir)?;
    let weights_path: PathBuf = dir.join(&manifest.weights);
    let bytes = read(&weights_path)?;
    if bytes.len() as u64 != manifest.weights_bytes {
        return Err(bad(
            &weights_path,
            format!(
                "{} bytes, the manifest says {} (truncated or replaced)",
                bytes.len(),
                manifest.weights_bytes
            ),
        ));
    }
    let sum = format!("{:016x}", fnv1a64(&bytes));
    if sum != manifest.weights_fnv1a64 {
        return Err(bad(
            &weights_path,
            format!(
                "checksum {sum}, the manifest says {}: the file is corrupted",
                manifest.weights_fnv1a64
            ),
        ));
    }
    let record = ModuleRecord::from_bytes(Bytes::from_bytes_vec(bytes))
        .map_err(|e| bad(&weights_path, e.to_string()))?;
    let fresh = Swae::new(&config.model, manifest.crop_size, config.seed, device)
        .map_err(|e| bad(&dir.join(CONFIG_FILE), e.to_string()))?;
    let model = fresh.try_load_record(record).map_err(|e| {
        bad(
            &weights_path,
            format!("does not fit the configured network: {e}"),
        )
    })?;
    Ok(Checkpoint {
        config,
        manifest,
        model,
    })
}
