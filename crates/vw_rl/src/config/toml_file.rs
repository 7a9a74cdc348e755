//! A run config as TOML: read as its keys laid over the defaults of the learner it names,
//! written either whole (what a checkpoint resumes from) or as its choices (the learner
//! and the keys that differ from its defaults, what a person reads).

use std::path::Path;

use toml::{Table, Value};
use vw_files::toml_table::{diff, merge};
use vw_policy::Learner;
use vw_sim::{SimConfig, SimProfile};

use super::TrainConfig;
use crate::error::{Result, RlError};
use crate::migrate::upgrade_run_table;

/// The key naming the learner whose defaults a run config starts from
/// ([`TrainConfig::for_learner`]); a config without it starts from `rl`'s
/// ([`TrainConfig::default`]).
pub const LEARNER_KEY: &str = "learner";

/// The comment a config of choices starts with.
const CHOICES_HEADER: &str = "# This run's choices: its learner and the keys that differ from the \
learner's defaults.\n# `vw train config --learner <learner>` prints every key with its \
default and doc.\n\n";

impl TrainConfig {
    /// Parses and validates TOML ([`TrainConfig::from_table`]); `origin` names it in errors.
    pub fn from_toml(text: &str, origin: &str) -> Result<Self> {
        Self::from_table(Self::parse_table(text, origin)?, origin)
    }

    /// Parses TOML into a table (not yet a config); `origin` names it in errors.
    pub fn parse_table(text: &str, origin: &str) -> Result<Table> {
        toml::from_str(text).map_err(|e| parse_error(origin, &e))
    }

    /// Reads and validates a parsed config: an older layout is read into today's
    /// ([`upgrade_run_table`]), then its keys are laid over the defaults of the learner
    /// it names ([`LEARNER_KEY`]), which it must then be; `origin` names it in errors.
    pub fn from_table(mut table: Table, origin: &str) -> Result<Self> {
        upgrade_run_table(&mut table)?;
        let named = match table.remove(LEARNER_KEY) {
            None => None,
            Some(Value::String(name)) => Some(Learner::parse(&name).ok_or_else(|| {
                RlError::config(
                    LEARNER_KEY,
                    format!("{name:?}"),
                    "must be rl or rl_residual",
                )
            })?),
            Some(other) => {
                return Err(RlError::config(
                    LEARNER_KEY,
                    other,
                    "must be a string, rl or rl_residual",
                ));
            }
        };
        let mut merged = defaults_table(named.unwrap_or(Learner::Rl))?;
        merge(&mut merged, table);
        let cfg: Self = merged
            .try_into()
            .map_err(|e: toml::de::Error| parse_error(origin, &e))?;
        cfg.validate()?;
        if let Some(named) = named {
            let actual = cfg.learner()?;
            if actual != named {
                return Err(RlError::config(
                    LEARNER_KEY,
                    named.name(),
                    &format!(
                        "the config's [ppo] and [warm_start] keys make it {}",
                        actual.name()
                    ),
                ));
            }
        }
        Ok(cfg)
    }

    /// Reads a TOML file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| RlError::io("reading", path, e))?;
        Self::from_toml(&text, &path.display().to_string())
    }

    /// The config as TOML, every key.
    pub fn to_toml(&self) -> Result<String> {
        toml::to_string_pretty(self).map_err(|e| serialise_error(e.to_string()))
    }

    /// The run's choices as TOML: [`LEARNER_KEY`] (for a config that is a learner) and
    /// the keys that differ from that learner's defaults, `[env.sim]`'s from the defaults
    /// of its `profile` (written when it is not the default profile). It reads back as
    /// this config exactly, or this is an error.
    pub fn to_choices_toml(&self) -> Result<String> {
        let learner = self.learner().ok();
        let mut base = defaults_table(learner.unwrap_or(Learner::Rl))?;
        let profile = self.env.sim.profile;
        if let Some(Value::Table(env)) = base.get_mut("env") {
            env.insert("sim".into(), table_of(&SimConfig::profile(profile))?.into());
        }
        let (mut choices, missing) = diff(&table_of(self)?, &base);
        if !missing.is_empty() {
            return Err(serialise_error(format!(
                "{} unset where the defaults set it: TOML cannot say so",
                missing.join(", ")
            )));
        }
        if profile != SimProfile::default() {
            keep_profile(&mut choices, profile)?;
        }
        let mut out = Table::new();
        if let Some(l) = learner {
            out.insert(LEARNER_KEY.into(), l.name().into());
        }
        out.extend(choices);
        // Arrays on one line: a file of a few choices reads best that way.
        let body = toml::to_string(&out).map_err(|e| serialise_error(e.to_string()))?;
        let text = format!("{CHOICES_HEADER}{body}");
        if Self::from_toml(&text, "the run's choices")? != *self {
            return Err(serialise_error("its choices read back differently".into()));
        }
        Ok(text)
    }
}

/// `learner`'s defaults as a table, `[env.sim]` left out: the simulator's keys start from
/// the defaults of their own `profile` (`SimConfig`'s reader), so the default profile's
/// must not lie under a `profile = "fast"`. No learner changes the simulator.
fn defaults_table(learner: Learner) -> Result<Table> {
    let mut t = table_of(&TrainConfig::for_learner(learner))?;
    if let Some(Value::Table(env)) = t.get_mut("env") {
        env.remove("sim");
    }
    Ok(t)
}

/// `choices` with `[env.sim]`'s `profile` first, whatever else differs.
fn keep_profile(choices: &mut Table, profile: SimProfile) -> Result<()> {
    let env = choices
        .entry("env")
        .or_insert(Value::Table(Table::new()))
        .as_table_mut()
        .ok_or_else(|| serialise_error("[env] is not a table".into()))?;
    let old = match env.remove("sim") {
        Some(Value::Table(t)) => t,
        _ => Table::new(),
    };
    let mut sim = Table::new();
    let name = Value::try_from(profile).map_err(|e| serialise_error(e.to_string()))?;
    sim.insert("profile".into(), name);
    sim.extend(old);
    env.insert("sim".into(), sim.into());
    Ok(())
}

/// `value` as the table its TOML text reads as, so that an `f32` compares and prints as
/// its text (`0.4`), not as its `f64` widening (`0.4000000059604645`).
pub(super) fn table_of<T: serde::Serialize>(value: &T) -> Result<Table> {
    let text = toml::to_string(value).map_err(|e| serialise_error(e.to_string()))?;
    toml::from_str(&text).map_err(|e| serialise_error(e.to_string()))
}

fn serialise_error(message: String) -> RlError {
    RlError::ConfigWrite(message)
}

/// A config text or table that does not read (`origin` names it).
fn parse_error(origin: &str, e: &toml::de::Error) -> RlError {
    RlError::ConfigParse {
        origin: origin.into(),
        message: e.to_string(),
    }
}
