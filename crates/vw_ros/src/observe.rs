//! The policy's observation on the robot: the GridMap resampled into the heading-aligned
//! crop the policy was trained on, the heading error to the goal and the speed.

use vw_env::{Observation, wrap_angle};
use vw_terrain::{CropConfig, CropSampler, OffMap, Pose2};

use crate::error::{Result, RosError};
use crate::fill::{FillConfig, fill_nearest, to_heightmap};
use crate::gridmap::GridCells;

/// The vehicle as odometry reports it, in the map's frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleState {
    /// Position `[x, y]` (m).
    pub position: [f64; 2],
    /// Heading (rad, counter-clockwise from +x).
    pub yaw: f32,
    /// Roll and pitch (rad).
    pub tilt: [f32; 2],
    /// Speed along the heading (m/s, negative reversing).
    pub speed: f32,
}

/// Roll, pitch and yaw (rad, ZYX) of a unit quaternion `[x, y, z, w]`.
pub fn euler(q: [f64; 4]) -> [f32; 3] {
    let [x, y, z, w] = q;
    let roll = (2.0 * (w * x + y * z)).atan2(1.0 - 2.0 * (x * x + y * y));
    let pitch = (2.0 * (w * y - z * x)).clamp(-1.0, 1.0).asin();
    let yaw = (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z));
    [roll as f32, pitch as f32, yaw as f32]
}

/// Builds observations from decoded maps.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observer {
    /// The policy's crop (size, cell, off-map height).
    pub crop: CropConfig,
    /// The NaN rule.
    pub fill: FillConfig,
}

impl Observer {
    /// The observation at `state` heading for `goal` (both in the map's frame) on `cells`
    /// (consumed: its NaN cells are filled). An error when the vehicle is off the map or
    /// no observed cell lies within the fill radius of it.
    pub fn observe(
        &self,
        mut cells: GridCells,
        state: &VehicleState,
        goal: [f64; 2],
    ) -> Result<Observation> {
        let radius = (self.fill.fill_radius_m / cells.resolution).ceil().max(1.0) as usize;
        fill_nearest(&mut cells, radius);
        // The observed (or filled) cell under the vehicle.
        let res = f64::from(cells.resolution);
        let (x, y) = (state.position[0], state.position[1]);
        let i = ((cells.centre[0] + 0.5 * cells.rows as f64 * res - x) / res).floor();
        let j = ((cells.centre[1] + 0.5 * cells.cols as f64 * res - y) / res).floor();
        if !(0.0..cells.rows as f64).contains(&i) || !(0.0..cells.cols as f64).contains(&j) {
            return Err(RosError::Unusable(format!(
                "the vehicle at ({x:.2}, {y:.2}) is off the elevation map centred at \
                 ({:.2}, {:.2})",
                cells.centre[0], cells.centre[1]
            )));
        }
        let under = cells.values[i as usize * cells.cols + j as usize];
        if !under.is_finite() {
            return Err(RosError::Unusable(format!(
                "no observed elevation within {} m of the vehicle",
                self.fill.fill_radius_m
            )));
        }
        let off_map = match self.crop.off_map {
            OffMap::Height(h) => h,
            OffMap::Clamp => 0.0,
        };
        let map = to_heightmap(&cells, under + off_map)?;
        // Relative to the map centre, the height grid's origin.
        let local = [(x - cells.centre[0]) as f32, (y - cells.centre[1]) as f32];
        let reference = map.height_at_clamped(local[0], local[1]);
        let crop_config = CropConfig {
            off_map: OffMap::Height(reference + off_map),
            ..self.crop
        };
        let sampler = CropSampler::new(crop_config)
            .map_err(|e| RosError::Unusable(format!("crop config: {e}")))?;
        let crop = sampler
            .sample(&map, Pose2::new(local[0], local[1], state.yaw), reference)
            .map_err(|e| RosError::Unusable(format!("crop: {e}")))?;
        let bearing = ((goal[1] - state.position[1]).atan2(goal[0] - state.position[0])) as f32;
        Ok(Observation {
            heading_error: wrap_angle(bearing - state.yaw),
            speed: state.speed,
            roll: state.tilt[0],
            pitch: state.tilt[1],
            crop,
        })
    }
}
