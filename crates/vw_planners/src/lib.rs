//! The paper's baselines (section 4.A), both behind [`vw_env::Policy`]:
//!
//! - [`OptimisticPlanner`]: assumes flat terrain; steers the heading error to zero at a
//!   constant cruise speed.
//! - [`NaivePlanner`]: reads the local elevation crop, splits the part ahead into five
//!   regions and drives toward the one most like the ground the vehicle stands on.
//!
//! Beyond the paper, [`Recovering`] wraps any driver with a back-out-and-turn manoeuvre
//! for when the vehicle is stuck; the learned agent's default action prior is the
//! optimistic planner so wrapped.

use vw_env::{Observation, PolicyError};

mod config;
mod naive;
mod optimistic;
mod recovery;

pub use config::{ConfigError, PlannersConfig};
pub use naive::{NaiveConfig, NaivePlanner, RegionScore};
pub use optimistic::{OptimisticConfig, OptimisticPlanner};
pub use recovery::{Recovering, RecoveryConfig, RecoveryPhase};

/// The observation's heading error, or a [`PolicyError`] of `policy` if it is not finite
/// (steering toward NaN would be no action at all).
pub(crate) fn heading_error(policy: &str, obs: &Observation) -> Result<f32, PolicyError> {
    if obs.heading_error.is_finite() {
        Ok(obs.heading_error)
    } else {
        Err(PolicyError::new(
            policy,
            format!("heading error {} is not finite", obs.heading_error),
        ))
    }
}

/// Proportional normalised steering toward `angle` (rad): `gain * angle`, clipped to `[-1, 1]`.
pub(crate) fn steer_toward(angle: f32, gain: f32) -> f32 {
    (gain * angle).clamp(-1.0, 1.0)
}
