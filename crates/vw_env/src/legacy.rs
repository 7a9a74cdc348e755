//! Keys of earlier config layouts, moved into today's so that old files still load.
//!
//! Earlier releases kept the extra reward terms ([`RewardShaping`](crate::RewardShaping))
//! in `[reward]`; they now belong to a training run's `[experimental.reward]`, and an
//! environment config holds the paper's reward only.

use crate::error::{EnvError, Result};

/// The extra reward terms' keys as `[reward]` held them.
pub const SHAPING_KEYS: [&str; 5] = [
    "tilt_weight",
    "tilt_basis",
    "speed_rate_weight",
    "tilt_rate_weight",
    "tilt_rate_basis",
];

/// A key that no result used, removed: 0 is dropped, anything else is an error.
const REMOVED_KEY: &str = "steer_rate_weight";

/// Takes the extra reward terms out of an old `[reward]` table and returns them as a
/// `[experimental.reward]` table (empty if there were none).
pub fn take_reward_shaping(reward: &mut toml::Table) -> Result<toml::Table> {
    if let Some(v) = reward.remove(REMOVED_KEY)
        && v.as_float() != Some(0.0)
        && v.as_integer() != Some(0)
    {
        return Err(EnvError::config(
            "reward.steer_rate_weight",
            v,
            "was removed (no result used it); delete the key",
        ));
    }
    let mut shaping = toml::Table::new();
    for key in SHAPING_KEYS {
        if let Some(v) = reward.remove(key) {
            shaping.insert(key.to_string(), v);
        }
    }
    Ok(shaping)
}

/// Whether a `[experimental.reward]` table leaves the paper's reward as it is (every
/// weight 0; the bases then do not matter).
pub fn is_paper_shaping(shaping: &toml::Table) -> bool {
    shaping
        .iter()
        .filter(|(k, _)| k.ends_with("_weight"))
        .all(|(_, v)| v.as_float() == Some(0.0) || v.as_integer() == Some(0))
}

/// Reads an environment config's TOML into today's layout: the extra reward terms of an
/// old `[reward]` table are dropped when they are 0 (the paper's reward, which is what
/// they meant), and are an error otherwise (they can only be set in a training run).
pub fn upgrade_env_table(table: &mut toml::Table) -> Result<()> {
    let Some(toml::Value::Table(reward)) = table.get_mut("reward") else {
        return Ok(());
    };
    let shaping = take_reward_shaping(reward)?;
    if !is_paper_shaping(&shaping) {
        return Err(EnvError::config(
            "reward",
            toml::Value::Table(shaping),
            "extra reward terms are set in a training run's [experimental.reward], \
             not in an environment config",
        ));
    }
    Ok(())
}
