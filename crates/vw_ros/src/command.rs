//! The V4W's `cmd_vel` convention (RobotiXX/v4w_robot): `linear.x` is the speed in m/s,
//! clamped to +-3 by the robot, and `angular.z` the normalised steering in `[-1, 1]`
//! (+1 full left lock), not a yaw rate.

use vw_env::Action;

use crate::error::{Result, RosError};

/// The robot's own clamp on `linear.x` (m/s).
pub const V4W_MAX_SPEED: f64 = 3.0;

/// Speeds the policy's normalised speed spans (the vehicle model's).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpeedRange {
    /// m/s at normalised speed +1.
    pub forward_m_s: f32,
    /// m/s (positive) at normalised speed -1.
    pub reverse_m_s: f32,
}

impl SpeedRange {
    /// The range of a vehicle model.
    pub fn of(model: &vw_sim::VehicleModel) -> Self {
        Self {
            forward_m_s: model.drive.max_speed_forward,
            reverse_m_s: model.drive.max_speed_reverse,
        }
    }
}

/// `[linear.x (m/s), angular.z (normalised steering)]` for a normalised action.
pub fn to_cmd_vel(action: Action, range: SpeedRange) -> [f64; 2] {
    let s = action[0].clamp(-1.0, 1.0);
    let speed = if s >= 0.0 {
        s * range.forward_m_s
    } else {
        s * range.reverse_m_s
    };
    [
        f64::from(speed).clamp(-V4W_MAX_SPEED, V4W_MAX_SPEED),
        f64::from(action[1].clamp(-1.0, 1.0)),
    ]
}

/// The normalised action a `cmd_vel` asks for, as the robot reads it (speed clamped to
/// +-3 m/s, then to the vehicle's range; steering clipped to `[-1, 1]`). NaN is an error.
pub fn from_cmd_vel(linear_x: f64, angular_z: f64, range: SpeedRange) -> Result<Action> {
    for (field, v) in [("linear.x", linear_x), ("angular.z", angular_z)] {
        if !v.is_finite() {
            return Err(RosError::Invalid {
                field,
                value: v.to_string(),
                reason: "must be finite",
            });
        }
    }
    let v = linear_x.clamp(-V4W_MAX_SPEED, V4W_MAX_SPEED) as f32;
    let speed = if v >= 0.0 {
        v / range.forward_m_s
    } else {
        v / range.reverse_m_s
    };
    Ok([speed.clamp(-1.0, 1.0), (angular_z as f32).clamp(-1.0, 1.0)])
}

#[cfg(test)]
mod tests {
    use super::*;

    const V4W: SpeedRange = SpeedRange {
        forward_m_s: 2.1,
        reverse_m_s: 0.8,
    };

    #[test]
    fn speeds_scale_separately_forward_and_back_and_steering_passes_through() {
        assert_eq!(
            to_cmd_vel([0.5, -0.25], V4W),
            [f64::from(0.5f32 * 2.1), -0.25]
        );
        let [v, s] = to_cmd_vel([-1.0, 2.0], V4W);
        assert!((v + 0.8).abs() < 1e-6 && s == 1.0);
        let a = from_cmd_vel(1.05, 0.3, V4W).unwrap();
        assert!((a[0] - 0.5).abs() < 1e-6 && (a[1] - 0.3).abs() < 1e-6);
        assert_eq!(from_cmd_vel(-9.0, -4.0, V4W).unwrap(), [-1.0, -1.0]);
        assert!(from_cmd_vel(f64::NAN, 0.0, V4W).is_err());
    }
}
