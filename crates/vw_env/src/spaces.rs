//! Observations, actions and the spaces that bound them.

use serde::{Deserialize, Serialize};

/// What the policy sees at each control step (paper 3.B.1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Observation {
    /// Angle from the vehicle's heading to the goal direction (rad, in `[-pi, pi]`,
    /// positive = goal to the left).
    pub heading_error: f32,
    /// Speed along the vehicle's heading (m/s, negative = reversing).
    pub speed: f32,
    /// Chassis roll (rad, as `StepInfo::roll`): what an IMU on the robot reads. Not in the
    /// paper's policy input; a policy uses it only with `experimental.tilt_input`.
    pub roll: f32,
    /// Chassis pitch (rad, as `StepInfo::pitch`). See `roll`.
    pub pitch: f32,
    /// The local elevation crop, `size * size` row-major (row 0 ahead, column 0 left),
    /// heights relative to the ground under the vehicle (m). See `vw_terrain::CropSampler`.
    pub crop: Vec<f32>,
}

/// A normalised action `[speed, steering]`, each in `[-1, 1]` (paper 3.B.2): +1 is the
/// vehicle's top forward speed / full left lock, -1 top reverse speed / full right lock.
pub type Action = [f32; 2];

/// Bounds of every observation component, as Gymnasium's `Box` spaces.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ObservationSpace {
    /// `[low, high]` of `heading_error` (rad).
    pub heading_error: [f32; 2],
    /// `[low, high]` of `speed` (m/s).
    pub speed: [f32; 2],
    /// `[low, high]` of every crop cell (m).
    pub crop: [f32; 2],
    /// `[low, high]` of `roll` and of `pitch` (rad).
    pub tilt: [f32; 2],
    /// Crop cells per side.
    pub crop_size: usize,
}

impl ObservationSpace {
    /// Whether `obs` lies inside the space (and has the right crop length).
    pub fn contains(&self, obs: &Observation) -> bool {
        let within = |v: f32, [lo, hi]: [f32; 2]| v.is_finite() && (lo..=hi).contains(&v);
        within(obs.heading_error, self.heading_error)
            && within(obs.speed, self.speed)
            && within(obs.roll, self.tilt)
            && within(obs.pitch, self.tilt)
            && obs.crop.len() == self.crop_size * self.crop_size
            && obs.crop.iter().all(|&v| within(v, self.crop))
    }
}

/// The action space: `Box(-1, 1, (2,))`.
pub const ACTION_LOW: Action = [-1.0, -1.0];
/// See [`ACTION_LOW`].
pub const ACTION_HIGH: Action = [1.0, 1.0];
