//! What the simulator reports about the vehicle, and what it is told.

use serde::{Deserialize, Serialize};

use crate::error::{Result, SimError};
use crate::vehicle_model::VehicleModel;

/// Where one of the vehicle's rigid bodies is: its name (`chassis`, `axle fl`..`axle rr`,
/// `wheel fl`..`wheel rr`), position (m, world frame) and orientation quaternion
/// `[x, y, z, w]`. For recordings of episodes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BodyPose {
    /// Body name.
    pub name: &'static str,
    /// Centre of mass frame origin (m, world frame).
    pub position: [f32; 3],
    /// Orientation quaternion `[x, y, z, w]`.
    pub rotation: [f32; 4],
}

/// A drive command in physical units, held for one control step.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct DriveCommand {
    /// Desired linear speed along the heading (m/s, negative = reverse). Clipped to the
    /// model's `[-max_speed_reverse, max_speed_forward]`.
    pub speed: f32,
    /// Desired steering angle of the front wheels (rad, positive = left). Clipped to the
    /// model's lock.
    pub steering: f32,
}

impl DriveCommand {
    /// A command of `speed` m/s and `steering` rad.
    pub fn new(speed: f32, steering: f32) -> Self {
        Self { speed, steering }
    }

    /// Stop (brake) with the wheels straight.
    pub fn stop() -> Self {
        Self::default()
    }

    /// From the policy's normalised action: `speed` and `steering` in `[-1, 1]` (clipped),
    /// scaled to the model's limits (forward and reverse speed scale separately).
    pub fn from_normalized(speed: f32, steering: f32, model: &VehicleModel) -> Result<Self> {
        let cmd = Self::new(speed, steering);
        cmd.validate()?;
        let s = speed.clamp(-1.0, 1.0);
        let speed = if s >= 0.0 {
            s * model.drive.max_speed_forward
        } else {
            s * model.drive.max_speed_reverse
        };
        Ok(Self::new(
            speed,
            steering.clamp(-1.0, 1.0) * model.max_steering(),
        ))
    }

    /// Errors if either field is NaN or infinite.
    pub fn validate(&self) -> Result<()> {
        if !self.speed.is_finite() {
            return Err(SimError::InvalidCommand {
                field: "speed",
                value: self.speed,
            });
        }
        if !self.steering.is_finite() {
            return Err(SimError::InvalidCommand {
                field: "steering",
                value: self.steering,
            });
        }
        Ok(())
    }

    /// The command clipped to the model's limits.
    #[must_use]
    pub fn clipped(&self, model: &VehicleModel) -> Self {
        let max_steer = model.max_steering();
        Self {
            speed: self.speed.clamp(
                -model.drive.max_speed_reverse,
                model.drive.max_speed_forward,
            ),
            steering: self.steering.clamp(-max_steer, max_steer),
        }
    }
}

/// The vehicle's state after a step. World frame: z up; angles in radians.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct VehicleState {
    /// Simulated time since the spawn settled (s).
    pub time: f64,
    /// Chassis frame origin (centre of the chassis box) (m).
    pub position: [f32; 3],
    /// Chassis orientation quaternion `[x, y, z, w]`.
    pub orientation: [f32; 4],
    /// Roll about the body x axis (rad), intrinsic z-y-x (yaw, pitch, roll) convention.
    pub roll: f32,
    /// Pitch about the body y axis (rad); positive = nose down.
    pub pitch: f32,
    /// Heading about world z (rad), 0 = +x, counter-clockwise.
    pub yaw: f32,
    /// Chassis linear velocity (m/s, world frame).
    pub linear_velocity: [f32; 3],
    /// Chassis angular velocity (rad/s, world frame).
    pub angular_velocity: [f32; 3],
    /// Velocity along the chassis forward axis (m/s).
    pub speed: f32,
    /// Whether each wheel (fl, fr, rl, rr) touches the terrain.
    pub wheel_contacts: [bool; 4],
    /// Each wheel's spin rate about its axle (rad/s, positive = rolling forward).
    pub wheel_speeds: [f32; 4],
    /// Steering servo angle (rad).
    pub steering: f32,
    /// Angle between the chassis up axis and world up (rad).
    pub tilt: f32,
    /// `tilt` exceeds the configured roll-over threshold.
    pub flipped: bool,
    /// The chassis centre is over the terrain map.
    pub on_map: bool,
}

impl VehicleState {
    /// Every number in the state as raw bits, for bit-exact determinism checks.
    pub fn bit_pattern(&self) -> Vec<u64> {
        let mut out = vec![self.time.to_bits()];
        let f = [
            self.position.as_slice(),
            self.orientation.as_slice(),
            &[self.roll, self.pitch, self.yaw],
            self.linear_velocity.as_slice(),
            self.angular_velocity.as_slice(),
            &[self.speed, self.steering, self.tilt],
            self.wheel_speeds.as_slice(),
        ];
        out.extend(
            f.iter()
                .flat_map(|s| s.iter())
                .map(|v| u64::from(v.to_bits())),
        );
        out.extend(self.wheel_contacts.iter().map(|&c| u64::from(c)));
        out.push(u64::from(self.flipped));
        out
    }

    /// Number of wheels touching the terrain.
    pub fn wheels_in_contact(&self) -> usize {
        self.wheel_contacts.iter().filter(|&&c| c).count()
    }
}
