//! From the actor's outputs to the environment's normalised `[speed, steering]`: each
//! output clipped to `[-1, 1]`, then an affine map per dimension (`gain * a + offset`).

use serde::{Deserialize, Serialize};

use crate::config::ACT_DIM;

/// How the actor's speed output maps onto the vehicle's speed command.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SpeedOutput {
    /// `speed = a * scale`: `[-scale, scale]`, centred on standstill, reverse included.
    /// The layout of every policy trained before this field existed (the default when a
    /// checkpoint's config lacks it).
    #[default]
    Symmetric,
    /// `speed = (a + 1) / 2 * scale`: `[0, scale]`, forward only, an output of 0 is half
    /// the range. A Gaussian mean torn between "drive on" and "back up" then no longer
    /// averages into standstill (the original's code ships a forward-only variant).
    Forward,
    /// `speed = CRUISE_SPEED + a * scale`: `[0.3 - scale, 0.3 + scale]`, centred on the
    /// optimistic planner's cruise (an output of 0 drives on at 0.3); reverse only when
    /// `scale > 0.3`, and then the torn mean of "drive on" and "back up" still moves
    /// forward. `scale` must stay at most 0.7 so the top is a speed the vehicle has.
    Cruise,
}

/// The normalised speed an output of 0 commands under [`SpeedOutput::Cruise`]: the
/// optimistic planner's default `cruise_speed`.
pub const CRUISE_SPEED: f32 = 0.3;

impl SpeedOutput {
    /// The name used in configs.
    pub fn name(self) -> &'static str {
        match self {
            SpeedOutput::Symmetric => "symmetric",
            SpeedOutput::Forward => "forward",
            SpeedOutput::Cruise => "cruise",
        }
    }
}

/// The per-dimension affine map after the clip: `env = gain * clip(a, -1, 1) + offset`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActionMap {
    /// Multiplier per action dimension.
    pub gain: [f32; ACT_DIM],
    /// Added after the multiplication (zero but for the forward and cruise speeds).
    pub offset: [f32; ACT_DIM],
}

impl ActionMap {
    /// The map of a run's `ppo.action_scale` and `ppo.speed_output`.
    pub fn new(scale: [f32; ACT_DIM], speed: SpeedOutput) -> Self {
        match speed {
            SpeedOutput::Symmetric => Self {
                gain: scale,
                offset: [0.0; ACT_DIM],
            },
            SpeedOutput::Forward => Self {
                gain: [0.5 * scale[0], scale[1]],
                offset: [0.5 * scale[0], 0.0],
            },
            SpeedOutput::Cruise => Self {
                gain: scale,
                offset: [CRUISE_SPEED, 0.0],
            },
        }
    }

    /// The environment action for an actor output.
    pub fn to_env(&self, a: [f32; ACT_DIM]) -> vw_env::Action {
        [
            a[0].clamp(-1.0, 1.0) * self.gain[0] + self.offset[0],
            a[1].clamp(-1.0, 1.0) * self.gain[1] + self.offset[1],
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ALL: [SpeedOutput; 3] = [
        SpeedOutput::Symmetric,
        SpeedOutput::Forward,
        SpeedOutput::Cruise,
    ];

    #[test]
    fn symmetric_is_the_clipped_scale() {
        let m = ActionMap::new([0.4, 1.0], SpeedOutput::Symmetric);
        assert_eq!(m.to_env([0.5, -0.25]), [0.2, -0.25]);
        assert_eq!(m.to_env([-3.0, 7.0]), [-0.4, 1.0]);
        assert_eq!(m.to_env([0.0, 0.0]), [0.0, 0.0]);
    }

    #[test]
    fn forward_never_reverses_and_centres_on_half_the_range() {
        let m = ActionMap::new([0.6, 1.0], SpeedOutput::Forward);
        // Hand-computed: (a + 1) / 2 * 0.6.
        assert_eq!(m.to_env([-1.0, 0.0])[0], 0.0);
        assert!((m.to_env([0.0, 0.0])[0] - 0.3).abs() < 1e-7);
        assert!((m.to_env([1.0, 0.0])[0] - 0.6).abs() < 1e-7);
        assert_eq!(m.to_env([-5.0, 0.0])[0], 0.0, "clipped before the map");
        assert_eq!(m.to_env([0.3, -0.5])[1], -0.5, "steering keeps its scale");
    }

    #[test]
    fn cruise_centres_on_the_planners_cruise_and_reverses_past_it() {
        let m = ActionMap::new([0.5, 1.0], SpeedOutput::Cruise);
        // Hand-computed: 0.3 + 0.5 a.
        assert!((m.to_env([0.0, 0.0])[0] - 0.3).abs() < 1e-7);
        assert!((m.to_env([-1.0, 0.0])[0] + 0.2).abs() < 1e-7);
        assert!((m.to_env([1.0, 0.0])[0] - 0.8).abs() < 1e-7);
        assert!(
            (m.to_env([-0.5, 0.0])[0] - 0.05).abs() < 1e-7,
            "the torn mean drives on"
        );
        assert_eq!(
            m.to_env([9.0, 0.0]),
            m.to_env([1.0, 0.0]),
            "clipped before the map"
        );
        assert_eq!(
            CRUISE_SPEED,
            vw_planners::OptimisticConfig::default().cruise_speed
        );
    }

    #[derive(Debug, Deserialize)]
    struct Named {
        s: SpeedOutput,
    }

    #[test]
    fn config_names_round_trip() {
        for speed in ALL {
            let w: Named = toml::from_str(&format!("s = \"{}\"", speed.name())).unwrap();
            assert_eq!(w.s, speed);
        }
        assert!(toml::from_str::<Named>("s = \"reverse\"").is_err());
    }
}
