//! The planners' config file (`vw eval --planner-config`): one table per planner, each
//! checked against its documented ranges.

use serde::{Deserialize, Serialize};

use crate::{NaiveConfig, OptimisticConfig, RecoveryConfig};

/// A planner config that does not parse or is out of range.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// Not TOML, or not this config's keys and types.
    #[error("cannot parse the planner config {origin}: {message}")]
    Parse {
        /// The file, or what the text came from.
        origin: String,
        /// The parser's message.
        message: String,
    },
    /// A value outside its range.
    #[error("invalid planner config: {field} = {value}: {reason}")]
    Invalid {
        /// `table.key`.
        field: String,
        /// The value as given.
        value: String,
        /// The allowed range.
        reason: &'static str,
    },
}

/// The `--planner-config` file: `[optimistic]`, `[naive]` and `[recovery]`, every key
/// optional (its documented default).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlannersConfig {
    /// The optimistic planner.
    pub optimistic: OptimisticConfig,
    /// The naive planner.
    pub naive: NaiveConfig,
    /// Stuck recovery (`optimistic_recovery`).
    pub recovery: RecoveryConfig,
}

impl PlannersConfig {
    /// Parses and validates TOML; `origin` names it in errors.
    pub fn from_toml(text: &str, origin: &str) -> Result<Self, ConfigError> {
        let config: Self = toml::from_str(text).map_err(|e| ConfigError::Parse {
            origin: origin.into(),
            message: e.to_string(),
        })?;
        config.validate()?;
        Ok(config)
    }

    /// Checks every table.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.optimistic.validate()?;
        self.naive.validate()?;
        self.recovery.validate()
    }
}

/// `value` must be finite and in `lo..=hi`; `reason` says so in the error.
fn check(
    field: &str,
    value: f32,
    (lo, hi): (f32, f32),
    reason: &'static str,
) -> Result<(), ConfigError> {
    if value.is_finite() && (lo..=hi).contains(&value) {
        Ok(())
    } else {
        Err(ConfigError::Invalid {
            field: field.into(),
            value: value.to_string(),
            reason,
        })
    }
}

const UNIT: ((f32, f32), &str) = ((0.0, 1.0), "must be in [0, 1]");
const GAIN: ((f32, f32), &str) = ((0.0, 100.0), "must be in [0, 100]");

impl OptimisticConfig {
    /// Checks every field against its documented range.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check("optimistic.cruise_speed", self.cruise_speed, UNIT.0, UNIT.1)?;
        check(
            "optimistic.steering_gain",
            self.steering_gain,
            GAIN.0,
            GAIN.1,
        )
    }
}

impl NaiveConfig {
    /// Checks every field against its documented range.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check("naive.cruise_speed", self.cruise_speed, UNIT.0, UNIT.1)?;
        check("naive.steering_gain", self.steering_gain, GAIN.0, GAIN.1)?;
        if !(1..=32).contains(&self.regions) {
            return Err(ConfigError::Invalid {
                field: "naive.regions".into(),
                value: self.regions.to_string(),
                reason: "must be in 1..=32 (the 64-cell crop splits into at most 32)",
            });
        }
        check("naive.std_weight", self.std_weight, GAIN.0, GAIN.1)?;
        check("naive.goal_weight", self.goal_weight, GAIN.0, GAIN.1)?;
        check(
            "naive.turn_around_deg",
            self.turn_around_deg,
            (0.0, 180.0),
            "must be in [0, 180] deg",
        )
    }
}

impl RecoveryConfig {
    /// Checks every field against its documented range.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check(
            "recovery.stopped_speed",
            self.stopped_speed,
            (0.0, 10.0),
            "must be in [0, 10] m/s",
        )?;
        for (field, v) in [
            ("recovery.stuck_time_s", self.stuck_time_s),
            ("recovery.grace_s", self.grace_s),
            ("recovery.reverse_time_s", self.reverse_time_s),
            ("recovery.turn_time_s", self.turn_time_s),
        ] {
            check(field, v, (0.0, 3600.0), "must be in [0, 3600] s")?;
        }
        check("recovery.reverse_speed", self.reverse_speed, UNIT.0, UNIT.1)?;
        check("recovery.turn_speed", self.turn_speed, UNIT.0, UNIT.1)?;
        let dt = ((0.001, 10.0), "must be in [0.001, 10] s");
        check("recovery.control_dt_s", self.control_dt_s, dt.0, dt.1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_defaults_are_valid_and_bad_values_are_named() {
        PlannersConfig::default().validate().unwrap();
        let err = PlannersConfig::from_toml("[naive]\nregions = 0\n", "p.toml").unwrap_err();
        assert!(err.to_string().contains("naive.regions = 0"), "{err}");
        let err =
            PlannersConfig::from_toml("[optimistic]\ncruise_speed = nan\n", "p.toml").unwrap_err();
        assert_eq!(
            err.to_string(),
            "invalid planner config: optimistic.cruise_speed = NaN: must be in [0, 1]"
        );
        let err = PlannersConfig::from_toml("[recovery]\nspeed = 1\n", "p.toml").unwrap_err();
        assert!(err.to_string().contains("p.toml") && err.to_string().contains("unknown field"));
    }
}
