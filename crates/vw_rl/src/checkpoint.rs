//! Checkpoints: the run's config, the network, the optimiser state and everything else
//! the trainer needs to continue (normalisers, curriculum, log), in one directory that is
//! replaced atomically.
//!
//! Layout of `<run>/checkpoint/`:
//! - `config.toml`: the run's choices ([`TrainConfig::to_choices_toml`]), for people;
//! - `resolved_config.toml`: the [`TrainConfig`] with every key, what a resume reads;
//! - `manifest.json`: format, sizes and checksums of the weight files, the encoder's
//!   fingerprint, and the [`TrainerState`];
//! - `model.bpk`: actor-critic weights (burnpack);
//! - `optim.bpk`: Adam state (absent in an exported policy).
//!
//! A new checkpoint is written to `checkpoint.tmp`, the old one renamed `checkpoint.old`,
//! the new one renamed into place, the old one removed: a kill at any point leaves a
//! complete `checkpoint` or `checkpoint.old`, and [`find_checkpoint`] takes either.

use std::path::{Path, PathBuf};

use burn::module::Module;
use burn::optim::ModuleOptimizer;
use burn::tensor::{Bytes, Device};
use serde::{Deserialize, Serialize};
use vw_policy::ActorCritic;
pub use vw_policy::policy_dir::{
    CONFIG_FILE, FORMAT, FileSum, MANIFEST_FILE, MODEL_FILE, OPTIM_FILE, RESOLVED_CONFIG_FILE,
    VERSION,
};
use vw_policy::policy_dir::{check_manifest, load_network, run_table};

use crate::config::TrainConfig;
use crate::error::{Result, RlError};
use crate::state::TrainerState;

/// Checkpoint directory name inside a run directory.
pub const CHECKPOINT_DIR: &str = "checkpoint";

/// What `manifest.json` holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// Always [`FORMAT`].
    pub format: String,
    /// [`VERSION`] when this build wrote it (1 is read too).
    pub version: u32,
    /// Network input size.
    pub obs_dim: usize,
    /// Action size.
    pub act_dim: usize,
    /// The weights.
    pub model: FileSum,
    /// The optimiser state, if saved.
    pub optim: Option<FileSum>,
    /// Checksum of the frozen encoder's weights the policy was trained with.
    pub encoder_fnv1a64: String,
    /// Trainer state at the checkpoint.
    pub state: TrainerState,
}

/// A loaded checkpoint.
#[derive(Debug)]
pub struct Checkpoint {
    /// Where it was read from.
    pub dir: PathBuf,
    /// The run config.
    pub config: TrainConfig,
    /// Manifest and trainer state.
    pub manifest: Manifest,
    /// The network, on the device it was loaded to.
    pub model: ActorCritic,
    /// Optimiser state bytes (load them into a fresh Adam with `from_bytes`).
    pub optim: Option<Bytes>,
}

fn write(path: &Path, bytes: &[u8]) -> Result<()> {
    std::fs::write(path, bytes).map_err(|e| RlError::io("writing", path, e))
}

/// Writes a checkpoint directory `dir` (replacing any previous one atomically).
pub fn save_checkpoint(
    dir: &Path,
    config: &TrainConfig,
    model: &ActorCritic,
    optim: Option<&ModuleOptimizer>,
    encoder_fnv1a64: &str,
    state: &TrainerState,
) -> Result<()> {
    let name = dir
        .file_name()
        .map_or_else(|| "checkpoint".into(), |n| n.to_string_lossy().into_owned());
    let tmp = dir.with_file_name(format!("{name}.tmp"));
    let old = dir.with_file_name(format!("{name}.old"));
    if tmp.exists() {
        std::fs::remove_dir_all(&tmp).map_err(|e| RlError::io("removing", &tmp, e))?;
    }
    std::fs::create_dir_all(&tmp).map_err(|e| RlError::io("creating", &tmp, e))?;

    let serialise = |what: &str, e: String| {
        RlError::bad_checkpoint(&tmp, format!("cannot serialise the {what}: {e}"))
    };
    let model_bytes = model
        .clone()
        .into_record()
        .into_bytes()
        .map_err(|e| serialise("weights", e.to_string()))?;
    write(&tmp.join(MODEL_FILE), &model_bytes)?;
    let optim_sum = match optim {
        Some(o) => {
            let bytes = o
                .into_bytes()
                .map_err(|e| serialise("optimiser", e.to_string()))?;
            write(&tmp.join(OPTIM_FILE), &bytes)?;
            Some(FileSum::of(OPTIM_FILE, &bytes))
        }
        None => None,
    };
    let manifest = Manifest {
        format: FORMAT.into(),
        version: VERSION,
        obs_dim: model.obs_dim(),
        act_dim: model.act_dim(),
        model: FileSum::of(MODEL_FILE, &model_bytes),
        optim: optim_sum,
        encoder_fnv1a64: encoder_fnv1a64.into(),
        state: state.clone(),
    };
    let text = serde_json::to_string_pretty(&manifest)
        .map_err(|e| serialise("manifest", e.to_string()))?;
    write(&tmp.join(MANIFEST_FILE), text.as_bytes())?;
    write(
        &tmp.join(RESOLVED_CONFIG_FILE),
        config.to_toml()?.as_bytes(),
    )?;
    write(&tmp.join(CONFIG_FILE), config.to_choices_toml()?.as_bytes())?;

    if dir.exists() {
        if old.exists() {
            std::fs::remove_dir_all(&old).map_err(|e| RlError::io("removing", &old, e))?;
        }
        std::fs::rename(dir, &old).map_err(|e| RlError::io("renaming", dir, e))?;
    }
    std::fs::rename(&tmp, dir).map_err(|e| RlError::io("renaming", &tmp, e))?;
    if old.exists() {
        std::fs::remove_dir_all(&old).map_err(|e| RlError::io("removing", &old, e))?;
    }
    Ok(())
}

/// The newest complete checkpoint of a run directory (`checkpoint`, else the
/// `checkpoint.old` a kill mid-swap leaves), if any.
pub fn find_checkpoint(run_dir: &Path) -> Option<PathBuf> {
    let dir = run_dir.join(CHECKPOINT_DIR);
    let old = run_dir.join(format!("{CHECKPOINT_DIR}.old"));
    [dir, old]
        .into_iter()
        .find(|d| d.join(MANIFEST_FILE).is_file())
}

/// Reads and checks a checkpoint's config and manifest (no weights).
pub fn read_manifest(dir: &Path) -> Result<(TrainConfig, Manifest)> {
    let manifest_path = dir.join(MANIFEST_FILE);
    let text = std::fs::read_to_string(&manifest_path)
        .map_err(|e| RlError::io("reading", &manifest_path, e))?;
    let bad = |e: serde_json::Error| RlError::bad_checkpoint(&manifest_path, e.to_string());
    let mut value: serde_json::Value = serde_json::from_str(&text).map_err(bad)?;
    crate::migrate::upgrade_manifest_json(&mut value)?;
    let manifest: Manifest = serde_json::from_value(value).map_err(bad)?;
    check_manifest(
        &manifest_path,
        &manifest.format,
        manifest.version,
        manifest.obs_dim,
        &manifest.state.obs_rms,
    )?;
    if manifest.act_dim != vw_policy::ACT_DIM {
        return Err(RlError::bad_checkpoint(
            &manifest_path,
            format!(
                "{} action dimensions, the vehicle takes {}",
                manifest.act_dim,
                vw_policy::ACT_DIM
            ),
        ));
    }
    // The full config; one written before a field existed reads as what it was trained with.
    let (config_path, table) = run_table(dir, manifest.version)?;
    let config = TrainConfig::from_table(table, &config_path.display().to_string())
        .map_err(|e| RlError::bad_checkpoint(&config_path, e.to_string()))?;
    Ok((config, manifest))
}

/// Loads a checkpoint directory onto `device` (plain for inference, autodiff to train).
pub fn load_checkpoint(dir: &Path, device: &Device) -> Result<Checkpoint> {
    let (config, manifest) = read_manifest(dir)?;
    let model = load_network(
        dir,
        &manifest.model,
        (manifest.obs_dim, manifest.act_dim),
        &config.policy(),
        config.seed,
        device,
    )?;
    let optim = match &manifest.optim {
        Some(sum) => Some(Bytes::from_bytes_vec(sum.read_checked(dir)?)),
        None => None,
    };
    Ok(Checkpoint {
        dir: dir.to_path_buf(),
        config,
        manifest,
        model,
        optim,
    })
}
