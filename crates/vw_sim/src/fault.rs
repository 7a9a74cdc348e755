//! Fault containment: a physics blow-up becomes a [`SimFault`] value, never a panic.

use serde::{Deserialize, Serialize};

/// Limits beyond which the state counts as exploded.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, documented::DocumentedFields)]
#[serde(default, deny_unknown_fields)]
pub struct FaultConfig {
    /// Largest plausible body speed (m/s); default 50 (25x the top speed; a vehicle that
    /// drives off the map edge falls freely and reaches 20 m/s in 2 s).
    pub max_linear_speed: f32,
    /// Largest plausible body angular speed (rad/s); default 500 (wheels spin at ~35).
    pub max_angular_speed: f32,
    /// Largest plausible |position| coordinate (m); default 1000.
    pub max_position: f32,
}

impl Default for FaultConfig {
    fn default() -> Self {
        Self {
            max_linear_speed: 50.0,
            max_angular_speed: 500.0,
            max_position: 1000.0,
        }
    }
}

/// Why a simulation stopped being trustworthy.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum SimFault {
    /// A body's position, orientation or velocity is NaN or infinite.
    NonFinite {
        /// Which body (`chassis`, `wheel fl`, ...).
        body: String,
        /// Simulated time (s).
        time: f64,
    },
    /// A body moves absurdly fast.
    Exploded {
        /// Which body.
        body: String,
        /// Linear speed (m/s).
        linear_speed: f32,
        /// Angular speed (rad/s).
        angular_speed: f32,
        /// Simulated time (s).
        time: f64,
    },
    /// A body flew absurdly far.
    OutOfBounds {
        /// Which body.
        body: String,
        /// Position (m).
        position: [f32; 3],
        /// Simulated time (s).
        time: f64,
    },
    /// Rapier quarantined (disabled) bodies whose state became non-finite.
    Quarantined {
        /// Number of bodies quarantined.
        bodies: usize,
        /// Simulated time (s).
        time: f64,
    },
}

impl std::fmt::Display for SimFault {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SimFault::NonFinite { body, time } => {
                write!(f, "{body} state is not finite at t = {time:.3} s")
            }
            SimFault::Exploded {
                body,
                linear_speed,
                angular_speed,
                time,
            } => write!(
                f,
                "{body} exploded at t = {time:.3} s ({linear_speed:.1} m/s, {angular_speed:.1} rad/s)"
            ),
            SimFault::OutOfBounds {
                body,
                position,
                time,
            } => write!(
                f,
                "{body} out of bounds at t = {time:.3} s (at {:.1}, {:.1}, {:.1})",
                position[0], position[1], position[2]
            ),
            SimFault::Quarantined { bodies, time } => {
                write!(
                    f,
                    "{bodies} bodies quarantined by the solver at t = {time:.3} s"
                )
            }
        }
    }
}

/// One body's kinematic state, as checked.
#[derive(Debug, Clone, Copy)]
pub(crate) struct BodyKinematics {
    pub position: [f32; 3],
    pub rotation: [f32; 4],
    pub linvel: [f32; 3],
    pub angvel: [f32; 3],
}

impl FaultConfig {
    /// Checks one body; `None` if it is healthy.
    pub(crate) fn check(&self, body: &str, k: &BodyKinematics, time: f64) -> Option<SimFault> {
        let all_finite = k
            .position
            .iter()
            .chain(&k.rotation)
            .chain(&k.linvel)
            .chain(&k.angvel)
            .all(|v| v.is_finite());
        if !all_finite {
            return Some(SimFault::NonFinite {
                body: body.to_string(),
                time,
            });
        }
        let norm = |v: &[f32; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        let (lin, ang) = (norm(&k.linvel), norm(&k.angvel));
        if lin > self.max_linear_speed || ang > self.max_angular_speed {
            return Some(SimFault::Exploded {
                body: body.to_string(),
                linear_speed: lin,
                angular_speed: ang,
                time,
            });
        }
        if k.position.iter().any(|p| p.abs() > self.max_position) {
            return Some(SimFault::OutOfBounds {
                body: body.to_string(),
                position: k.position,
                time,
            });
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn healthy() -> BodyKinematics {
        BodyKinematics {
            position: [0.0, 0.0, 0.1],
            rotation: [0.0, 0.0, 0.0, 1.0],
            linvel: [1.0, 0.0, 0.0],
            angvel: [0.0, 0.0, 0.5],
        }
    }

    #[test]
    fn detects_nan_and_explosions() {
        let cfg = FaultConfig::default();
        assert!(cfg.check("chassis", &healthy(), 0.0).is_none());
        let mut k = healthy();
        k.linvel[1] = f32::NAN;
        assert!(matches!(
            cfg.check("chassis", &k, 1.0),
            Some(SimFault::NonFinite { .. })
        ));
        let mut k = healthy();
        k.angvel[2] = 1e4;
        assert!(matches!(
            cfg.check("chassis", &k, 1.0),
            Some(SimFault::Exploded { .. })
        ));
        let mut k = healthy();
        k.position[2] = -1e5;
        assert!(matches!(
            cfg.check("chassis", &k, 1.0),
            Some(SimFault::OutOfBounds { .. })
        ));
    }
}
