//! Reading the policy out of a training checkpoint or an exported policy directory.
//!
//! Layout of the directory (the trainer, `vw_rl::checkpoint`, writes it):
//! - `config.toml`: the run's choices, for people: its learner and the keys that differ
//!   from that learner's defaults (before version 4: every key; then it is what is read);
//! - `resolved_config.toml` (version 4 on): the run config with every key, what the
//!   loaders read ([`read_run_table`]), so that a change of defaults never changes a
//!   trained run; its `seed`, `encoder` and the [`PolicyConfig`] fields of `[ppo]` are
//!   read here, the rest belongs to the trainer;
//! - `manifest.json`: format, sizes and checksums of the weight files, the encoder's
//!   fingerprint, and the trainer's state, of which the observation statistics
//!   (`state.obs_rms`) are read here;
//! - `model.bpk`: actor-critic weights (burnpack);
//! - `optim.bpk`: Adam state (absent in an exported policy; not read here).

use std::path::{Path, PathBuf};

use burn::module::Module;
use burn::store::ModuleRecord;
use burn::tensor::{Bytes, Device};
use serde::{Deserialize, Serialize};
use vw_files::fnv1a64;

use crate::config::{ACT_DIM, PolicyConfig};
use crate::error::{AgentError, Result};
use crate::network::ActorCritic;
use crate::normalizer::RunningMeanStd;

/// The run's choices (every key before version 4).
pub const CONFIG_FILE: &str = "config.toml";
/// The run config with every key (version 4 on).
pub const RESOLVED_CONFIG_FILE: &str = "resolved_config.toml";
/// Manifest and trainer state.
pub const MANIFEST_FILE: &str = "manifest.json";
/// Network weights.
pub const MODEL_FILE: &str = "model.bpk";
/// Optimiser state.
pub const OPTIM_FILE: &str = "optim.bpk";
/// Format tag of the manifest.
pub const FORMAT: &str = "vertiwheel-ppo";
/// Manifest version this build writes. Version 1 (before `ppo.prior_input`) is read
/// too, with `prior_input` false: its networks never saw the prior's action. Versions 1
/// and 2 (before `ppo.speed_output`) read as `symmetric`, the layout they were trained with.
/// Versions before 4 keep every key in `config.toml` and have no `resolved_config.toml`.
pub const VERSION: u32 = 4;

/// The file a checkpoint of format `version` keeps its full run config in.
pub fn run_config_file(version: u32) -> &'static str {
    if version >= 4 {
        RESOLVED_CONFIG_FILE
    } else {
        CONFIG_FILE
    }
}

/// The full run config of a checkpoint of format `version` in `dir`, parsed, with what
/// its version did not write filled in ([`upgrade_checkpoint_config`]), and the file it
/// was read from.
pub fn run_table(dir: &Path, version: u32) -> Result<(PathBuf, toml::Table)> {
    let path = dir.join(run_config_file(version));
    let text = std::fs::read_to_string(&path).map_err(|e| AgentError::io("reading", &path, e))?;
    let mut table: toml::Table =
        toml::from_str(&text).map_err(|e| AgentError::bad_checkpoint(&path, e.to_string()))?;
    upgrade_checkpoint_config(version, &mut table);
    Ok((path, table))
}

/// [`run_table`] of the checkpoint or exported policy in `dir`, its version read from
/// the manifest (for readers that need only the config, such as the exporter's `[env]`).
pub fn read_run_table(dir: &Path) -> Result<(PathBuf, toml::Table)> {
    #[derive(Deserialize)]
    struct Version {
        version: u32,
    }
    let manifest_path = dir.join(MANIFEST_FILE);
    let text = std::fs::read_to_string(&manifest_path)
        .map_err(|e| AgentError::io("reading", &manifest_path, e))?;
    let m: Version = serde_json::from_str(&text)
        .map_err(|e| AgentError::bad_checkpoint(&manifest_path, e.to_string()))?;
    check_version(&manifest_path, m.version)?;
    run_table(dir, m.version)
}

/// Size and checksum of one binary file.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct FileSum {
    /// File name inside the checkpoint directory.
    pub file: String,
    /// Bytes.
    pub bytes: u64,
    /// FNV-1a 64 of the contents, hex.
    pub fnv1a64: String,
}

impl FileSum {
    /// The entry of `bytes` saved as `file`.
    pub fn of(file: &str, bytes: &[u8]) -> Self {
        Self {
            file: file.into(),
            bytes: bytes.len() as u64,
            fnv1a64: format!("{:016x}", fnv1a64(bytes)),
        }
    }

    /// The file's bytes from `dir`, after checking its name, length and checksum.
    pub fn read_checked(&self, dir: &Path) -> Result<Vec<u8>> {
        if Path::new(&self.file).components().count() != 1 {
            return Err(AgentError::bad_checkpoint(dir, "file names must be plain"));
        }
        let path = dir.join(&self.file);
        let bytes = std::fs::read(&path).map_err(|e| AgentError::io("reading", &path, e))?;
        if bytes.len() as u64 != self.bytes {
            return Err(AgentError::bad_checkpoint(
                &path,
                format!(
                    "{} bytes, the manifest says {} (truncated or replaced)",
                    bytes.len(),
                    self.bytes
                ),
            ));
        }
        let sum = format!("{:016x}", fnv1a64(&bytes));
        if sum != self.fnv1a64 {
            return Err(AgentError::bad_checkpoint(
                &path,
                format!(
                    "checksum {sum}, the manifest says {}: the file is corrupted",
                    self.fnv1a64
                ),
            ));
        }
        Ok(bytes)
    }
}

/// A manifest version this build reads (`path` names the manifest in errors).
fn check_version(path: &Path, version: u32) -> Result<()> {
    if (1..=VERSION).contains(&version) {
        Ok(())
    } else {
        Err(AgentError::bad_checkpoint(
            path,
            format!("version {version}, this build reads 1 to {VERSION}"),
        ))
    }
}

/// Checks a manifest's format tag, version and observation statistics (`path` names the
/// manifest in errors).
pub fn check_manifest(
    path: &Path,
    format: &str,
    version: u32,
    obs_dim: usize,
    obs_rms: &RunningMeanStd,
) -> Result<()> {
    if format != FORMAT {
        return Err(AgentError::bad_checkpoint(
            path,
            format!("format `{format}`, expected `{FORMAT}`"),
        ));
    }
    check_version(path, version)?;
    if !obs_rms.is_finite() {
        return Err(AgentError::bad_checkpoint(
            path,
            "non-finite observation statistics",
        ));
    }
    if obs_rms.dim() != obs_dim {
        return Err(AgentError::bad_checkpoint(
            path,
            format!(
                "observation statistics over {} values, the network takes {obs_dim}",
                obs_rms.dim()
            ),
        ));
    }
    Ok(())
}

/// The actor-critic of `dir`'s weights file `model` (checked), shaped by `config`.
pub fn load_network(
    dir: &Path,
    model: &FileSum,
    (obs_dim, act_dim): (usize, usize),
    config: &PolicyConfig,
    seed: u64,
    device: &Device,
) -> Result<ActorCritic> {
    let bytes = model.read_checked(dir)?;
    let model_path = dir.join(&model.file);
    let record = ModuleRecord::from_bytes(Bytes::from_bytes_vec(bytes))
        .map_err(|e| AgentError::bad_checkpoint(&model_path, e.to_string()))?;
    let fresh = ActorCritic::new(
        obs_dim,
        act_dim,
        &config.hidden,
        config.init_log_std,
        seed,
        device,
    );
    fresh.try_load_record(record).map_err(|e| {
        AgentError::bad_checkpoint(
            &model_path,
            format!("does not fit the configured network: {e}"),
        )
    })
}

/// The manifest fields a policy needs (the trainer's state besides `obs_rms` is skipped).
#[derive(Debug, Deserialize)]
struct ManifestView {
    format: String,
    version: u32,
    obs_dim: usize,
    act_dim: usize,
    model: FileSum,
    encoder_fnv1a64: String,
    state: StateView,
}

#[derive(Debug, Deserialize)]
struct StateView {
    obs_rms: RunningMeanStd,
}

/// The run-config fields a policy needs.
#[derive(Debug, Deserialize)]
struct RunView {
    seed: u64,
    #[serde(default)]
    encoder: Option<PathBuf>,
    ppo: PpoView,
    #[serde(default)]
    experimental: ExperimentalView,
    #[serde(default)]
    warm_start: Option<WarmStartView>,
}

/// `[ppo]`: the policy's fields, and `tilt_input` where runs before `[experimental]`
/// kept it.
#[derive(Debug, Deserialize)]
struct PpoView {
    #[serde(flatten)]
    policy: PolicyConfig,
    #[serde(default)]
    tilt_input: Option<bool>,
}

/// The `[experimental]` fields a policy needs (`vw_rl::ExperimentalConfig` holds them
/// all with their reasons).
#[derive(Debug, Default, Deserialize)]
struct ExperimentalView {
    /// The network also sees the chassis roll and pitch.
    #[serde(default)]
    tilt_input: Option<bool>,
}

impl RunView {
    /// The policy's config: `[ppo]`'s fields with `tilt_input` from `[experimental]`,
    /// or from `[ppo]` where runs before that table kept it (not both).
    fn policy(&self) -> std::result::Result<PolicyConfig, String> {
        let mut config = self.ppo.policy.clone();
        match (self.ppo.tilt_input, self.experimental.tilt_input) {
            (Some(_), Some(_)) => {
                return Err("tilt_input is set in both [ppo] and [experimental]".into());
            }
            (old, new) => config.tilt_input = new.or(old).unwrap_or(false),
        }
        Ok(config)
    }
}

/// The warm start's size: whether a planner taught the policy.
#[derive(Debug, Deserialize)]
struct WarmStartView {
    samples: usize,
}

/// A trained policy as read from its directory.
#[derive(Debug)]
pub struct PolicyCheckpoint {
    /// Where it was read from.
    pub dir: PathBuf,
    /// What the policy is.
    pub config: PolicyConfig,
    /// The encoder directory the run named (`None`: the bundled one).
    pub encoder: Option<PathBuf>,
    /// Checksum of the encoder weights it was trained with.
    pub encoder_fnv1a64: String,
    /// Observation statistics of the run.
    pub obs_rms: RunningMeanStd,
    /// The network.
    pub model: ActorCritic,
    /// Behaviour-cloning samples of the optimistic planner before PPO (`None`: the config
    /// has no `[warm_start]` table).
    pub teacher_samples: Option<usize>,
}

/// Writes into a checkpoint's run config (`run`, the parsed `config.toml`) what a
/// checkpoint of format `version` was trained with but did not write: version 1 had no
/// `ppo.prior_input` (it trained without, `false`), versions before 3 no
/// `ppo.speed_output` (today's `symmetric`). Both loaders of a checkpoint, this crate's
/// and the trainer's (`vw_rl::checkpoint`), call it; a `ppo` that is not a table is left
/// for deserialisation to refuse.
pub fn upgrade_checkpoint_config(version: u32, run: &mut toml::Table) {
    let mut set = |key: &str, value: toml::Value| {
        let ppo = run
            .entry("ppo")
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        if let Some(ppo) = ppo.as_table_mut() {
            ppo.insert(key.to_string(), value);
        }
    };
    if version == 1 {
        set("prior_input", toml::Value::Boolean(false));
    }
    if version < 3 {
        set("speed_output", toml::Value::String("symmetric".into()));
    }
}

/// Reads the policy of a checkpoint or exported policy directory onto `device`: sizes and
/// checksums first, then the config's policy fields, then the weights.
pub fn load_policy_checkpoint(dir: &Path, device: &Device) -> Result<PolicyCheckpoint> {
    let manifest_path = dir.join(MANIFEST_FILE);
    let text = std::fs::read_to_string(&manifest_path)
        .map_err(|e| AgentError::io("reading", &manifest_path, e))?;
    let m: ManifestView = serde_json::from_str(&text)
        .map_err(|e| AgentError::bad_checkpoint(&manifest_path, e.to_string()))?;
    check_manifest(
        &manifest_path,
        &m.format,
        m.version,
        m.obs_dim,
        &m.state.obs_rms,
    )?;
    if m.act_dim != ACT_DIM {
        return Err(AgentError::bad_checkpoint(
            &manifest_path,
            format!(
                "{} action dimensions, the vehicle takes {ACT_DIM}",
                m.act_dim
            ),
        ));
    }
    let (config_path, table) = run_table(dir, m.version)?;
    let bad = |e: toml::de::Error| AgentError::bad_checkpoint(&config_path, e.to_string());
    let run: RunView = table.try_into().map_err(bad)?;
    let config = run
        .policy()
        .map_err(|e| AgentError::bad_checkpoint(&config_path, e))?;
    config
        .validate()
        .map_err(|e| AgentError::bad_checkpoint(&config_path, e.to_string()))?;
    let model = load_network(
        dir,
        &m.model,
        (m.obs_dim, m.act_dim),
        &config,
        run.seed,
        device,
    )?;
    Ok(PolicyCheckpoint {
        dir: dir.to_path_buf(),
        config,
        encoder: run.encoder,
        encoder_fnv1a64: m.encoder_fnv1a64,
        obs_rms: m.state.obs_rms,
        model,
        teacher_samples: run.warm_start.map(|w| w.samples),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const PPO: &str = "seed = 1\n[ppo]\nhidden = [64, 64]\ninit_log_std = -1.2\n\
        action_scale = [0.4, 1.0]\naction_prior = \"none\"\nnorm_obs = true\nobs_clip = 10.0\n";

    fn policy(text: &str) -> std::result::Result<PolicyConfig, String> {
        toml::from_str::<RunView>(text).unwrap().policy()
    }

    #[test]
    fn tilt_input_is_read_from_experimental_or_from_an_old_ppo_table_but_not_both() {
        assert!(!policy(PPO).unwrap().tilt_input);
        let new = format!("{PPO}[experimental]\ntilt_input = true\n");
        assert!(policy(&new).unwrap().tilt_input);
        let old = PPO.replace("obs_clip = 10.0\n", "obs_clip = 10.0\ntilt_input = true\n");
        assert!(policy(&old).unwrap().tilt_input);
        let both = format!("{old}[experimental]\ntilt_input = false\n");
        assert!(policy(&both).unwrap_err().contains("both"));
    }
}
