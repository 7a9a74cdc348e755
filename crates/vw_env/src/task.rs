//! Start and goal sampling: where an episode begins and where it must end.

use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};
use vw_terrain::{Heightmap, Pose2};

use crate::error::{EnvError, Result};

/// How start/goal pairs are drawn. Lengths in metres, angles in degrees.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TaskConfig {
    /// Straight-line start-to-goal distance range (m). Default `[2.0, 3.0]` (the paper).
    pub goal_distance: [f32; 2],
    /// Success when the chassis centre is this close to the goal (m). Default 0.3.
    pub success_radius: f32,
    /// The start heading points at the goal plus a uniform error within +/- this (deg).
    /// Default 20.
    pub heading_noise_deg: f32,
    /// Start and goal keep at least this far from the map's edge (m). Default 0.25.
    pub edge_margin: f32,
    /// A start is valid only if the plane fitted to the ground under the vehicle's
    /// footprint tilts by at most this much (deg). Default 25.
    pub max_start_tilt_deg: f32,
    /// ... and the ground departs from that plane by at most this much (m): keeps starts
    /// off rock faces and out of crevices. Default 0.10 (on the stage-4 course about
    /// a third of the random poses pass; the median is 0.12).
    pub max_start_roughness: f32,
    /// Footprint checked at the start, `[length, width]` (m). Default `[0.45, 0.3]`.
    pub footprint: [f32; 2],
    /// Rejection-sampling budget. Default 20 000: on the scan-patch terrain at stage 4
    /// about 1 candidate in 400 passes, so 2000 left 1 seed in 100 without a task (a reset
    /// error); a seed whose task is found sooner gets the same task either way.
    pub max_attempts: usize,
}

impl Default for TaskConfig {
    fn default() -> Self {
        Self {
            goal_distance: [2.0, 3.0],
            success_radius: 0.3,
            heading_noise_deg: 20.0,
            edge_margin: 0.25,
            max_start_tilt_deg: 25.0,
            max_start_roughness: 0.10,
            footprint: [0.45, 0.3],
            max_attempts: 20_000,
        }
    }
}

impl TaskConfig {
    /// Checks every field.
    pub fn validate(&self) -> Result<()> {
        let [lo, hi] = self.goal_distance;
        if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo <= hi) {
            return Err(EnvError::config(
                "goal_distance",
                format!("{:?}", self.goal_distance),
                "need 0 < lo <= hi",
            ));
        }
        let positive = [
            ("success_radius", self.success_radius),
            ("max_start_tilt_deg", self.max_start_tilt_deg),
            ("max_start_roughness", self.max_start_roughness),
            ("footprint", self.footprint[0].min(self.footprint[1])),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(EnvError::config(name, v, "must be finite and > 0"));
            }
        }
        for (name, v) in [
            ("heading_noise_deg", self.heading_noise_deg),
            ("edge_margin", self.edge_margin),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(EnvError::config(name, v, "must be finite and >= 0"));
            }
        }
        if self.max_attempts == 0 {
            return Err(EnvError::config("max_attempts", 0, "must be > 0"));
        }
        Ok(())
    }
}

/// One episode's task.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Task {
    /// Where and facing which way the vehicle starts.
    pub start: Pose2,
    /// The goal `(x, y)`.
    pub goal: [f32; 2],
}

impl Task {
    /// Start-to-goal distance (m).
    pub fn distance(&self) -> f32 {
        (self.goal[0] - self.start.x).hypot(self.goal[1] - self.start.y)
    }
}

/// Draws a valid task on `map`: start and goal inside the margins, `goal_distance` apart,
/// the start on ground level enough for the vehicle to stand on, facing roughly the goal.
pub fn sample_task(map: &Heightmap, cfg: &TaskConfig, rng: &mut impl Rng) -> Result<Task> {
    cfg.validate()?;
    let [ex, ey] = map.extent();
    let (hx, hy) = (0.5 * ex - cfg.edge_margin, 0.5 * ey - cfg.edge_margin);
    if hx <= 0.0 || hy <= 0.0 {
        return Err(EnvError::config(
            "edge_margin",
            cfg.edge_margin,
            "leaves no room on this map",
        ));
    }
    let reach = (2.0 * hx).hypot(2.0 * hy);
    if reach < cfg.goal_distance[0] {
        return Err(EnvError::NoValidTask {
            attempts: 0,
            reason: "the map is smaller than the goal distance",
        });
    }
    let noise = cfg.heading_noise_deg.to_radians();
    let mut level_failures = 0;
    for _ in 0..cfg.max_attempts {
        let start = [rng.random_range(-hx..=hx), rng.random_range(-hy..=hy)];
        let d = rng.random_range(cfg.goal_distance[0]..=cfg.goal_distance[1]);
        let dir = rng.random_range(-std::f32::consts::PI..std::f32::consts::PI);
        let goal = [start[0] + d * dir.cos(), start[1] + d * dir.sin()];
        if goal[0].abs() > hx || goal[1].abs() > hy {
            continue;
        }
        let yaw = wrap_angle(dir + rng.random_range(-1.0..=1.0) * noise);
        let pose = Pose2::new(start[0], start[1], yaw);
        let fit = footprint_fit(map, pose, cfg.footprint);
        if fit.tilt_deg > cfg.max_start_tilt_deg || fit.roughness > cfg.max_start_roughness {
            level_failures += 1;
            continue;
        }
        return Ok(Task { start: pose, goal });
    }
    Err(EnvError::NoValidTask {
        attempts: cfg.max_attempts,
        reason: if level_failures > 0 {
            "no start smooth enough (raise max_start_tilt_deg / max_start_roughness)"
        } else {
            "no goal fits"
        },
    })
}

/// The ground under a vehicle footprint, summarised by a least-squares plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FootprintFit {
    /// Tilt of the fitted plane (deg).
    pub tilt_deg: f32,
    /// Largest departure of the ground from the plane (m).
    pub roughness: f32,
}

/// Fits a plane to the ground sampled on a 5 x 5 grid over the footprint at `pose`.
pub fn footprint_fit(map: &Heightmap, pose: Pose2, footprint: [f32; 2]) -> FootprintFit {
    let (s, c) = pose.yaw.sin_cos();
    let mut samples = [(0.0f32, 0.0f32, 0.0f32); 25];
    for (k, sample) in samples.iter_mut().enumerate() {
        let f = ((k / 5) as f32 / 4.0 - 0.5) * footprint[0];
        let l = ((k % 5) as f32 / 4.0 - 0.5) * footprint[1];
        *sample = (
            f,
            l,
            map.height_at_clamped(pose.x + c * f - s * l, pose.y + s * f + c * l),
        );
    }
    // The grid is symmetric, so the fit separates: h = mean + a f + b l.
    let mean = samples.iter().map(|p| p.2).sum::<f32>() / 25.0;
    let (sff, sll) = (
        samples.iter().map(|p| p.0 * p.0).sum::<f32>(),
        samples.iter().map(|p| p.1 * p.1).sum::<f32>(),
    );
    let a = samples.iter().map(|p| p.0 * p.2).sum::<f32>() / sff;
    let b = samples.iter().map(|p| p.1 * p.2).sum::<f32>() / sll;
    let roughness = samples
        .iter()
        .map(|p| (p.2 - mean - a * p.0 - b * p.1).abs())
        .fold(0.0, f32::max);
    FootprintFit {
        tilt_deg: a.hypot(b).atan().to_degrees(),
        roughness,
    }
}

/// `a` wrapped into `[-pi, pi]`.
pub fn wrap_angle(a: f32) -> f32 {
    let two_pi = std::f32::consts::TAU;
    let w = (a + std::f32::consts::PI).rem_euclid(two_pi) - std::f32::consts::PI;
    w.clamp(-std::f32::consts::PI, std::f32::consts::PI)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn tasks_respect_distance_margins_heading_and_level_start() {
        let map = vw_terrain::TerrainPreset::stage(4)
            .unwrap()
            .build(&vw_terrain::asset_dir())
            .unwrap();
        let cfg = TaskConfig::default();
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        for _ in 0..50 {
            let t = sample_task(&map, &cfg, &mut rng).unwrap();
            let d = t.distance();
            assert!((2.0..=3.0).contains(&d), "{d}");
            for (x, y) in [(t.start.x, t.start.y), (t.goal[0], t.goal[1])] {
                assert!(x.abs() <= 1.55 - 0.25 + 1e-6 && y.abs() <= 0.65 - 0.25 + 1e-6);
            }
            let to_goal = (t.goal[1] - t.start.y).atan2(t.goal[0] - t.start.x);
            assert!(wrap_angle(t.start.yaw - to_goal).abs() <= 20f32.to_radians() + 1e-5);
            let fit = footprint_fit(&map, t.start, cfg.footprint);
            assert!(fit.tilt_deg <= 25.0 && fit.roughness <= 0.10, "{fit:?}");
        }
    }

    #[test]
    fn footprint_fit_recovers_a_plane() {
        let map = Heightmap::from_fn(101, 101, [2.0, 2.0], |x, y| 0.3 * x - 0.4 * y).unwrap();
        let fit = footprint_fit(&map, Pose2::new(0.1, 0.2, 0.9), [0.45, 0.3]);
        assert!(
            (fit.tilt_deg - 0.5f32.atan().to_degrees()).abs() < 0.01 && fit.roughness < 1e-4,
            "{fit:?}"
        );
    }

    #[test]
    fn wrap_angle_stays_in_range() {
        for a in [-10.0f32, -3.2, 0.0, 3.2, 7.0, 100.0] {
            let w = wrap_angle(a);
            assert!((-std::f32::consts::PI..=std::f32::consts::PI).contains(&w));
            assert!(
                ((w - a) / std::f32::consts::TAU).fract().abs() < 1e-4
                    || ((w - a) / std::f32::consts::TAU).fract().abs() > 1.0 - 1e-4
            );
        }
    }

    #[test]
    fn impossible_tasks_are_errors() {
        let map = Heightmap::flat(11, 11, [1.0, 1.0], 0.0).unwrap();
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        assert!(matches!(
            sample_task(&map, &TaskConfig::default(), &mut rng),
            Err(EnvError::NoValidTask { .. })
        ));
    }
}
