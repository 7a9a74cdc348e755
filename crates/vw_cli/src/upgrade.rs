//! `vw upgrade`: run configs and checkpoints of an earlier layout rewritten in today's
//! (the rewrites themselves are `vw_rl::migrate`'s, in memory; this writes the files).

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Args;
use vw_rl::TrainConfig;
use vw_rl::checkpoint::{CONFIG_FILE, read_manifest};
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

/// Rewrites a run config (`.toml`) or the `config.toml` of a checkpoint / exported
/// policy directory of an earlier layout in today's; returns the files it rewrote (none
/// if they were current). A checkpoint's `manifest.json` is left as it is: loading reads
/// its older trainer state (`vw_rl::migrate::upgrade_manifest_json`), and rewriting would
/// re-print its numbers.
fn upgrade_files(path: &Path) -> Result<Vec<PathBuf>> {
    let file = if path.is_dir() {
        read_manifest(path)?;
        path.join(CONFIG_FILE)
    } else if path.extension().is_some_and(|e| e == "toml") {
        path.to_path_buf()
    } else {
        bail!(
            "{} is neither a run config (.toml) nor a checkpoint directory",
            path.display()
        );
    };
    Ok(if upgrade_config_file(&file)? {
        vec![file]
    } else {
        Vec::new()
    })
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
}
