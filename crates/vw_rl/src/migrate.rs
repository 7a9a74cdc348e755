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
//! A key found in both places is an error, never a silent choice. Checkpoints of an older
//! format also get what they were trained with but did not write
//! ([`upgrade_checkpoint_config`]: `ppo.prior_input = false` before version 2,
//! `ppo.speed_output = "symmetric"` before version 3).
//!
//! Everything here rewrites a table or a JSON value in memory; `vw upgrade` (in `vw_cli`)
//! rewrites files with it.

use vw_env::legacy::take_reward_shaping;

use crate::error::{Result, RlError};

pub use vw_policy::policy_dir::upgrade_checkpoint_config;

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

#[cfg(test)]
mod tests {
    use super::*;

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
    fn an_old_run_table_moves_its_keys_into_experimental_and_drops_emptied_tables() {
        let mut t: toml::Table = toml::from_str(
            "[ppo]\ntilt_input = true\n[validation]\nkeep_each = true\n[curriculum]\nmode = \"threshold\"\n",
        )
        .unwrap();
        upgrade_run_table(&mut t).unwrap();
        let x = t["experimental"].as_table().unwrap();
        assert_eq!(x["tilt_input"].as_bool(), Some(true));
        assert_eq!(x["keep_each"].as_bool(), Some(true));
        assert!(!x.contains_key("adaptive_curriculum"), "{t}");
        for emptied in ["ppo", "validation", "curriculum"] {
            assert!(!t.contains_key(emptied), "{t}");
        }
    }

    #[test]
    fn old_checkpoint_formats_get_the_fields_they_trained_with() {
        let mut v1 = toml::Table::new();
        upgrade_checkpoint_config(1, &mut v1);
        let ppo = v1["ppo"].as_table().unwrap();
        assert_eq!(ppo["prior_input"].as_bool(), Some(false));
        assert_eq!(ppo["speed_output"].as_str(), Some("symmetric"));
        let mut v2: toml::Table = toml::from_str("[ppo]\nprior_input = true\n").unwrap();
        upgrade_checkpoint_config(2, &mut v2);
        assert_eq!(v2["ppo"]["prior_input"].as_bool(), Some(true));
        assert_eq!(v2["ppo"]["speed_output"].as_str(), Some("symmetric"));
        let mut v3: toml::Table = toml::from_str("[ppo]\nspeed_output = \"forward\"\n").unwrap();
        let before = v3.clone();
        upgrade_checkpoint_config(3, &mut v3);
        assert_eq!(v3, before);
    }
}
