//! `vw upgrade`: run configs and checkpoints of an earlier layout rewritten in today's
//! (the rewrites themselves are `vw_rl::migrate`'s, in memory; this writes the files).

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Args;
use vw_rl::TrainConfig;
use vw_rl::checkpoint::{CONFIG_FILE, MANIFEST_FILE, RESOLVED_CONFIG_FILE, VERSION, read_manifest};
use vw_rl::migrate::upgrade_run_table;

/// `vw upgrade`: run configs and checkpoints rewritten in today's layout.
#[derive(Debug, Args)]
pub struct UpgradeArgs {
    /// Run configs (`.toml`) or checkpoint / exported policy directories.
    #[arg(required = true)]
    pub paths: Vec<PathBuf>,
}

pub fn upgrade(args: &UpgradeArgs) -> Result<()> {
    for path in &args.paths {
        let changed =
            upgrade_files(path).with_context(|| format!("upgrading {}", path.display()))?;
        if changed.is_empty() {
            println!("{}: already in today's layout", path.display());
        }
        for file in changed {
            println!("rewrote {}", file.display());
        }
    }
    Ok(())
}

/// Rewrites a run config (`.toml`) or a checkpoint / exported policy directory of an
/// earlier layout in today's; returns the files it rewrote (none if they were current).
fn upgrade_files(path: &Path) -> Result<Vec<PathBuf>> {
    if path.is_dir() {
        return upgrade_checkpoint(path);
    }
    if path.extension().is_none_or(|e| e != "toml") {
        bail!(
            "{} is neither a run config (.toml) nor a checkpoint directory",
            path.display()
        );
    }
    Ok(if upgrade_config_file(path)? {
        vec![path.to_path_buf()]
    } else {
        Vec::new()
    })
}

/// A checkpoint of a format before [`VERSION`] in today's: its full config into
/// `resolved_config.toml`, the manifest's `version` raised (only that line changes:
/// loading reads the older trainer state, `vw_rl::migrate::upgrade_manifest_json`, and
/// rewriting would re-print its numbers), then `config.toml` as the run's choices. In
/// that order, every file a kill leaves behind loads as the same run.
fn upgrade_checkpoint(dir: &Path) -> Result<Vec<PathBuf>> {
    let (config, manifest) = read_manifest(dir)?;
    if manifest.version == VERSION {
        return rewrite_stale_choices(dir, &config);
    }
    let resolved = dir.join(RESOLVED_CONFIG_FILE);
    vw_files::write_atomic(&resolved, config.to_toml()?.as_bytes())?;
    let manifest_path = dir.join(MANIFEST_FILE);
    let text = std::fs::read_to_string(&manifest_path)
        .with_context(|| format!("reading {}", manifest_path.display()))?;
    let raised = raise_version(&text, manifest.version)
        .with_context(|| format!("raising the version of {}", manifest_path.display()))?;
    vw_files::write_atomic(&manifest_path, raised.as_bytes())?;
    let choices = dir.join(CONFIG_FILE);
    vw_files::write_atomic(&choices, config.to_choices_toml()?.as_bytes())?;
    if read_manifest(dir)?.0 != config {
        bail!(
            "{}: the upgraded checkpoint reads differently",
            dir.display()
        );
    }
    Ok(vec![resolved, manifest_path, choices])
}

/// A checkpoint of today's format whose `config.toml` no longer reads as the config it
/// resumes from (written when another simulator profile was the default, whose keys it
/// left out): the choices rewritten from `resolved_config.toml`, which is the authority.
fn rewrite_stale_choices(dir: &Path, config: &TrainConfig) -> Result<Vec<PathBuf>> {
    let choices = dir.join(CONFIG_FILE);
    if choices.exists() && TrainConfig::from_file(&choices).ok().as_ref() == Some(config) {
        return Ok(Vec::new());
    }
    vw_files::write_atomic(&choices, config.to_choices_toml()?.as_bytes())?;
    Ok(vec![choices])
}

/// A manifest's text with its top-level `"version": <from>` set to [`VERSION`], all else
/// byte for byte (checked: the JSON differs in that value alone).
fn raise_version(text: &str, from: u32) -> Result<String> {
    let old = format!("\"version\": {from}");
    let new = format!("\"version\": {VERSION}");
    let raised = text.replacen(&old, &new, 1);
    let mut want: serde_json::Value = serde_json::from_str(text)?;
    want["version"] = VERSION.into();
    if serde_json::from_str::<serde_json::Value>(&raised)? != want {
        bail!("its top-level `{old}` is not where this rewrite looks for it");
    }
    Ok(raised)
}

/// Rewrites one run config file in today's layout, keeping every other key, its order
/// and its value as they are; says whether it changed anything.
fn upgrade_config_file(path: &Path) -> Result<bool> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let origin = path.display().to_string();
    let table = TrainConfig::parse_table(&text, &origin)?;
    let mut upgraded = table.clone();
    upgrade_run_table(&mut upgraded)?;
    if upgraded == table {
        return Ok(false);
    }
    let new =
        toml::to_string_pretty(&upgraded).with_context(|| format!("writing {origin} back"))?;
    // What is written must load, and mean what the old file meant.
    if TrainConfig::from_toml(&new, &origin)? != TrainConfig::from_toml(&text, &origin)? {
        bail!("{origin}: the upgraded config would read differently");
    }
    vw_files::write_atomic(path, new.as_bytes())?;
    Ok(true)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;

    const OLD: &str =
        "total_steps = 4096\n[ppo]\ntilt_input = true\n[validation]\nkeep_each = true\n";

    #[test]
    fn upgrading_a_file_keeps_its_other_lines_and_a_current_one_untouched() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("run.toml");
        std::fs::write(&path, OLD).unwrap();
        assert_eq!(upgrade_files(&path).unwrap(), vec![path.clone()]);
        let new = std::fs::read_to_string(&path).unwrap();
        assert!(new.starts_with("total_steps = 4096\n"), "{new}");
        assert!(new.contains("[experimental]"), "{new}");
        assert!(!new.contains("seed ="), "no defaults are written in: {new}");
        assert!(upgrade_files(&path).unwrap().is_empty());
        let e = upgrade_files(&dir.path().join("x.json"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("neither"), "{e}");
    }

    #[test]
    fn raising_a_manifest_version_changes_that_value_alone() {
        let text = "{\n  \"format\": \"vertiwheel-ppo\",\n  \"version\": 3,\n  \"state\": {\"x\": 1e-5}\n}";
        let raised = raise_version(text, 3).unwrap();
        assert_eq!(
            raised,
            text.replace("\"version\": 3", &format!("\"version\": {VERSION}"))
        );
        assert!(
            raised.contains("1e-5"),
            "numbers are not re-printed: {raised}"
        );
        // A manifest whose top-level version is not the one named is refused.
        let nested = "{\"state\": {\"version\": 3}, \"version\": 2}";
        assert!(raise_version(nested, 3).is_err());
    }
}
