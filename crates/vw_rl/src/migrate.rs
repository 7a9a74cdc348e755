//! Run configs and trainer states written before the `[experimental]` table, read into
//! today's layout so that old runs still load, resume and evaluate.
//!
//! | before | now |
//! |---|---|
//! | `env.reward.{tilt_weight, tilt_basis, speed_rate_weight, tilt_rate_weight, tilt_rate_basis}` | `experimental.reward.*` |
//! | `env.reward.steer_rate_weight` (no result used it) | removed: 0 is dropped, anything else is an error |
//! | `ppo.tilt_input` | `experimental.tilt_input` |
//! | `validation.keep_each` | `experimental.keep_each` |
//! | `curriculum.mode = "adaptive"` and `curriculum.adaptive_{start,step}`, `raise_above`, `lower_below` | `experimental.adaptive_curriculum.{start, step, raise_above, lower_below}` |
//! | `curriculum.mode = "threshold"` (and the adaptive keys beside it) | dropped: no `adaptive_curriculum` is the threshold curriculum |
//!
//! A key found in both places is an error, never a silent choice.

use std::path::{Path, PathBuf};

use vw_env::legacy::take_reward_shaping;
use vw_policy::checkpoint::CONFIG_FILE;

use crate::checkpoint::read_manifest;
use crate::config::TrainConfig;
use crate::error::{Result, RlError};

/// The old `[curriculum]` keys of the adaptive curriculum, and their names now.
const ADAPTIVE_KEYS: [(&str, &str); 4] = [
    ("adaptive_start", "start"),
    ("adaptive_step", "step"),
    ("raise_above", "raise_above"),
    ("lower_below", "lower_below"),
];

/// The sub-table `key` of `t`, created if absent; an error if `key` holds something else.
fn sub_table<'a>(t: &'a mut toml::Table, key: &str, path: &str) -> Result<&'a mut toml::Table> {
    t.entry(key)
        .or_insert_with(|| toml::Value::Table(toml::Table::new()))
        .as_table_mut()
        .ok_or_else(|| RlError::config(path, "not a table", "must be a table"))
}

/// Moves `value` to `to[key]`, refusing to overwrite (`path` names the destination).
fn put(to: &mut toml::Table, key: &str, value: toml::Value, path: &str) -> Result<()> {
    if to.contains_key(key) {
        return Err(RlError::config(
            path,
            value,
            "is set both in the old place and in [experimental]: keep one",
        ));
    }
    to.insert(key.to_string(), value);
    Ok(())
}

/// Reads an old curriculum table's mode and adaptive keys out of `curriculum`: the
/// adaptive curriculum's table if the mode was adaptive, `None` otherwise.
fn take_adaptive(curriculum: &mut toml::Table) -> Result<Option<toml::Table>> {
    let mode = curriculum.remove("mode");
    let mut adaptive = toml::Table::new();
    for (old, new) in ADAPTIVE_KEYS {
        if let Some(v) = curriculum.remove(old) {
            adaptive.insert(new.to_string(), v);
        }
    }
    match mode {
        None => Ok(None),
        Some(m) => match m.as_str() {
            Some("adaptive") => Ok(Some(adaptive)),
            Some("threshold") => Ok(None),
            _ => Err(RlError::config(
                "curriculum.mode",
                m,
                "must be threshold or adaptive",
            )),
        },
    }
}

/// Removes the tables the move left empty (an empty table means its defaults anyway).
fn drop_emptied(t: &mut toml::Table) {
    if let Some(toml::Value::Table(env)) = t.get_mut("env")
        && env
            .get("reward")
            .and_then(toml::Value::as_table)
            .is_some_and(|r| r.is_empty())
    {
        env.remove("reward");
    }
    for key in ["env", "ppo", "validation", "curriculum"] {
        if t.get(key)
            .and_then(toml::Value::as_table)
            .is_some_and(|x| x.is_empty())
        {
            t.remove(key);
        }
    }
}

/// Rewrites a run config's table in place from any earlier layout to today's.
pub fn upgrade_run_table(t: &mut toml::Table) -> Result<()> {
    let mut moved: Vec<(&str, toml::Value)> = Vec::new();
    if let Some(toml::Value::Table(env)) = t.get_mut("env")
        && let Some(toml::Value::Table(reward)) = env.get_mut("reward")
    {
        let shaping = take_reward_shaping(reward)?;
        if !shaping.is_empty() {
            moved.push(("reward", toml::Value::Table(shaping)));
        }
    }
    if let Some(toml::Value::Table(ppo)) = t.get_mut("ppo")
        && let Some(v) = ppo.remove("tilt_input")
    {
        moved.push(("tilt_input", v));
    }
    if let Some(toml::Value::Table(validation)) = t.get_mut("validation")
        && let Some(v) = validation.remove("keep_each")
    {
        moved.push(("keep_each", v));
    }
    if let Some(toml::Value::Table(curriculum)) = t.get_mut("curriculum")
        && let Some(adaptive) = take_adaptive(curriculum)?
    {
        moved.push(("adaptive_curriculum", toml::Value::Table(adaptive)));
    }
    if moved.is_empty() {
        return Ok(());
    }
    drop_emptied(t);
    let experimental = sub_table(t, "experimental", "experimental")?;
    for (key, value) in moved {
        put(experimental, key, value, "experimental")?;
    }
    Ok(())
}

/// Rewrites a checkpoint manifest's trainer state in place: the curriculum state's
/// config loses the old mode and adaptive keys, and an adaptive run's parameters move to
/// the state's `adaptive`.
pub fn upgrade_manifest_json(manifest: &mut serde_json::Value) -> Result<()> {
    let Some(state) = manifest.pointer_mut("/state/curriculum") else {
        return Ok(());
    };
    let Some(config) = state.get_mut("config").and_then(|c| c.as_object_mut()) else {
        return Ok(());
    };
    let mode = config.remove("mode");
    let mut adaptive = serde_json::Map::new();
    for (old, new) in ADAPTIVE_KEYS {
        if let Some(v) = config.remove(old) {
            adaptive.insert(new.to_string(), v);
        }
    }
    if mode.as_ref().and_then(serde_json::Value::as_str) == Some("adaptive") {
        if state.get("adaptive").is_some_and(|a| !a.is_null()) {
            return Err(RlError::config(
                "state.curriculum.adaptive",
                "set twice",
                "is set both in the old place and the new: keep one",
            ));
        }
        state["adaptive"] = serde_json::Value::Object(adaptive);
    }
    Ok(())
}

/// Rewrites one run config file in today's layout, keeping every other key, its order
/// and its value as they are; says whether it changed anything.
fn upgrade_config_file(path: &Path) -> Result<bool> {
    let text = std::fs::read_to_string(path).map_err(|e| RlError::io("reading", path, e))?;
    let origin = path.display().to_string();
    let parse = |message: String| RlError::ConfigParse {
        origin: origin.clone(),
        message,
    };
    let table: toml::Table = toml::from_str(&text).map_err(|e| parse(e.to_string()))?;
    let mut upgraded = table.clone();
    upgrade_run_table(&mut upgraded)?;
    if upgraded == table {
        return Ok(false);
    }
    let new = toml::to_string_pretty(&upgraded).map_err(|e| parse(e.to_string()))?;
    // What is written must load, and mean what the old file meant.
    if TrainConfig::from_toml(&new, &origin)? != TrainConfig::from_toml(&text, &origin)? {
        return Err(parse("the upgraded config would read differently".into()));
    }
    vw_files::write_atomic(path, new.as_bytes())
        .map_err(|e| RlError::io(e.action, &e.path, e.source))?;
    Ok(true)
}

/// Rewrites a run config (`.toml`) or the `config.toml` of a checkpoint / exported
/// policy directory of an earlier layout in today's; returns the files it rewrote (none
/// if they were current). A checkpoint's `manifest.json` is left as it is: loading reads
/// its older trainer state ([`upgrade_manifest_json`]), and rewriting would re-print its
/// numbers.
pub fn upgrade_files(path: &Path) -> Result<Vec<PathBuf>> {
    let file = if path.is_dir() {
        read_manifest(path)?;
        path.join(CONFIG_FILE)
    } else if path.extension().is_some_and(|e| e == "toml") {
        path.to_path_buf()
    } else {
        return Err(RlError::config(
            "path",
            path.display(),
            "is neither a run config (.toml) nor a checkpoint directory",
        ));
    };
    Ok(if upgrade_config_file(&file)? {
        vec![file]
    } else {
        Vec::new()
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experimental::AdaptiveCurriculum;
    use vw_env::TiltBasis;

    const OLD: &str = r#"
total_steps = 4096
[env.reward]
goal_bonus = 3000.0
tilt_rate_weight = 100.0
tilt_rate_basis = "metre"
steer_rate_weight = 0.0
[ppo]
tilt_input = true
[curriculum]
mode = "adaptive"
window = 20
adaptive_start = 0.5
adaptive_step = 0.1
raise_above = 0.9
lower_below = 0.4
[validation]
keep_each = true
"#;

    #[test]
    fn an_old_run_config_reads_with_every_value_in_its_new_place() {
        let c = TrainConfig::from_toml(OLD, "old.toml").unwrap();
        let x = &c.experimental;
        assert!(x.tilt_input && x.keep_each);
        assert_eq!(x.reward.tilt_rate_weight, 100.0);
        assert_eq!(x.reward.tilt_rate_basis, TiltBasis::Metre);
        assert_eq!(
            x.adaptive_curriculum,
            Some(AdaptiveCurriculum {
                start: 0.5,
                step: 0.1,
                raise_above: 0.9,
                lower_below: 0.4,
            })
        );
        assert_eq!((c.curriculum.window, c.total_steps), (20, 4096));
        assert_eq!(c.curriculum_name(), "adaptive");
        // Written back, it is today's layout and reads the same.
        let text = c.to_toml().unwrap();
        assert!(!text.contains("adaptive_start") && text.contains("[experimental"));
        assert_eq!(TrainConfig::from_toml(&text, "new.toml").unwrap(), c);
    }

    #[test]
    fn a_threshold_run_drops_the_unused_adaptive_keys() {
        let old = OLD.replace("mode = \"adaptive\"", "mode = \"threshold\"");
        let c = TrainConfig::from_toml(&old, "old.toml").unwrap();
        assert_eq!(c.experimental.adaptive_curriculum, None);
        assert_eq!(c.curriculum_name(), "threshold");
    }

    #[test]
    fn a_key_in_both_places_or_a_removed_one_in_use_is_an_error() {
        let both = format!("{OLD}[experimental]\ntilt_input = false\n");
        let e = TrainConfig::from_toml(&both, "both.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("both"), "{e}");
        let steer = OLD.replace("steer_rate_weight = 0.0", "steer_rate_weight = 2.0");
        let e = TrainConfig::from_toml(&steer, "s.toml")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("steer_rate_weight") && e.contains("removed"),
            "{e}"
        );
        for bad in ["mode = \"sideways\"", "mode = 5"] {
            let mode = OLD.replace("mode = \"adaptive\"", bad);
            let e = TrainConfig::from_toml(&mode, "m.toml")
                .unwrap_err()
                .to_string();
            assert!(e.contains("curriculum.mode"), "{e}");
        }
    }

    #[test]
    fn an_old_manifest_state_moves_the_adaptive_parameters() {
        let mut m = serde_json::json!({"state": {"curriculum": {"config": {
            "mode": "adaptive", "window": 50, "adaptive_start": 0.3, "adaptive_step": 0.05,
            "raise_above": 0.8, "lower_below": 0.5, "replay_fraction": 0.25}}}});
        upgrade_manifest_json(&mut m).unwrap();
        let c = &m["state"]["curriculum"];
        assert_eq!(c["config"].as_object().unwrap().len(), 2, "{c}");
        assert_eq!(c["adaptive"]["start"], 0.3);
        let mut threshold = serde_json::json!({"state": {"curriculum": {"config": {
            "mode": "threshold", "adaptive_start": 0.25}}}});
        upgrade_manifest_json(&mut threshold).unwrap();
        assert!(threshold["state"]["curriculum"].get("adaptive").is_none());
    }

    #[test]
    fn upgrading_a_file_keeps_its_other_lines_and_a_current_one_untouched() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("run.toml");
        std::fs::write(&path, OLD).unwrap();
        assert_eq!(upgrade_files(&path).unwrap(), vec![path.clone()]);
        let new = std::fs::read_to_string(&path).unwrap();
        assert!(new.starts_with("total_steps = 4096\n"), "{new}");
        assert!(!new.contains("seed ="), "no defaults are written in: {new}");
        assert!(upgrade_files(&path).unwrap().is_empty());
        let e = upgrade_files(&dir.path().join("x.json"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("neither"), "{e}");
    }
}
