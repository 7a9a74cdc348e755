//! The naive planner with an elevation heuristic (paper 4.A.2).
//!
//! The exact rule implemented here (the paper gives it in one sentence):
//! 1. The crop is `n x n` (row 0 ahead, column 0 left). Its front half, rows `0..n/2`, is
//!    split by columns into five equal regions (boundaries at `k * n / 5`).
//! 2. The reference region has the same size and is centred on the vehicle (rows
//!    `n/4..3n/4`, columns centred on `n/2`).
//! 3. For each front region `k`: the mean `m_k` and standard deviation `s_k` of its
//!    heights, and the direction `a_k` from the vehicle to the region's centre.
//! 4. Cost `c_k = |m_k - m_ref| + std_weight * s_k + goal_weight * |a_k - heading_error|`:
//!    most similar mean, lowest spread, and (the paper's "while heading to the goal")
//!    a preference for regions toward the goal. The region of least cost wins.
//! 5. Steer toward the winner's direction (proportional, clipped) at the cruise speed.
//!    When the goal is behind (|heading error| > `turn_around_deg`) no region ahead
//!    helps: steer toward the goal as the optimistic planner would.

use serde::{Deserialize, Serialize};
use vw_env::{Action, Observation, Policy, PolicyError};

use crate::{heading_error, steer_toward};

/// Parameters of the naive planner.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NaiveConfig {
    /// Normalised cruise speed in `[0, 1]`. Default 0.3 (as the optimistic planner).
    pub cruise_speed: f32,
    /// Normalised steering per radian toward the chosen region. Default 2.0.
    pub steering_gain: f32,
    /// Number of front regions. Default 5 (the paper).
    pub regions: usize,
    /// Weight of a region's height spread (dimensionless). Default 2.0 (calibrated with
    /// the stage presets: 1.0 and 3.0 both did worse on stages 3 and 4).
    pub std_weight: f32,
    /// Cost per radian between a region's direction and the goal's (m/rad). Default 0.1
    /// (0.05 and 0.2 did no better on the calibrated stages; see docs/results/).
    pub goal_weight: f32,
    /// Beyond this heading error (deg) the goal is behind: steer straight at it. Default 90.
    pub turn_around_deg: f32,
}

impl Default for NaiveConfig {
    fn default() -> Self {
        Self {
            cruise_speed: 0.3,
            steering_gain: 2.0,
            regions: 5,
            std_weight: 2.0,
            goal_weight: 0.1,
            turn_around_deg: 90.0,
        }
    }
}

/// A front region's statistics and cost, for diagnostics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RegionScore {
    /// Direction from the vehicle to the region's centre (rad, positive = left).
    pub direction: f32,
    /// Mean height (m, relative to the ground under the vehicle).
    pub mean: f32,
    /// Standard deviation of height (m).
    pub std_dev: f32,
    /// The rule's cost (lower is better).
    pub cost: f32,
}

/// Steers toward the front region that looks most like the ground underfoot.
#[derive(Debug, Clone, Default)]
pub struct NaivePlanner {
    config: NaiveConfig,
}

impl NaivePlanner {
    /// A planner with `config`.
    pub fn new(config: NaiveConfig) -> Self {
        Self { config }
    }

    /// Scores every front region of `obs`'s crop (empty if the crop is not square or too
    /// small to split).
    pub fn score_regions(&self, obs: &Observation) -> Vec<RegionScore> {
        let n = (obs.crop.len() as f64).sqrt() as usize;
        let k = self.config.regions.max(1);
        if n * n != obs.crop.len() || n < 2 * k {
            return Vec::new();
        }
        let centre = (n as f32 - 1.0) / 2.0;
        let rows_front = 0..n / 2;
        (0..k)
            .map(|i| {
                let cols = i * n / k..(i + 1) * n / k;
                let width = cols.len();
                let (mean, std_dev) = stats(&obs.crop, n, rows_front.clone(), cols.clone());
                // Same-size region centred on the vehicle.
                let c0 = (n - width) / 2;
                let (ref_mean, _) = stats(&obs.crop, n, n / 4..n / 4 + n / 2, c0..c0 + width);
                let ahead = centre - (rows_front.start + rows_front.end - 1) as f32 / 2.0;
                // Direction from the exact (fractional) region centre, so the middle
                // region points straight ahead although 64 does not split into 5.
                let left = centre - ((i as f32 + 0.5) * n as f32 / k as f32 - 0.5);
                let direction = left.atan2(ahead);
                let cost = (mean - ref_mean).abs()
                    + self.config.std_weight * std_dev
                    + self.config.goal_weight * (direction - obs.heading_error).abs();
                RegionScore {
                    direction,
                    mean,
                    std_dev,
                    cost,
                }
            })
            .collect()
    }
}

impl Policy for NaivePlanner {
    fn name(&self) -> &str {
        "naive"
    }

    /// Fails on a non-finite heading error, and on a crop that is not square, too small
    /// to split into the regions, or holds a non-finite height (no region could be
    /// scored, and driving on without the map would be a different planner).
    fn act(&mut self, obs: &Observation) -> Result<Action, PolicyError> {
        let cfg = self.config;
        let heading = heading_error(self.name(), obs)?;
        let target = if heading.abs() > cfg.turn_around_deg.to_radians() {
            heading
        } else {
            if let Some(h) = obs.crop.iter().find(|h| !h.is_finite()) {
                return Err(PolicyError::new(
                    self.name(),
                    format!("crop height {h} is not finite"),
                ));
            }
            self.score_regions(obs)
                .into_iter()
                .min_by(|a, b| a.cost.total_cmp(&b.cost))
                .map(|best| best.direction)
                .ok_or_else(|| {
                    PolicyError::new(
                        self.name(),
                        format!(
                            "a crop of {} cells is not a square of at least {} x {0}: no regions to score",
                            obs.crop.len(),
                            2 * cfg.regions.max(1)
                        ),
                    )
                })?
        };
        Ok([cfg.cruise_speed, steer_toward(target, cfg.steering_gain)])
    }
}

/// Mean and standard deviation of `crop[rows][cols]`.
fn stats(
    crop: &[f32],
    n: usize,
    rows: std::ops::Range<usize>,
    cols: std::ops::Range<usize>,
) -> (f32, f32) {
    let (mut sum, mut sq, mut count) = (0.0f64, 0.0f64, 0usize);
    for r in rows {
        for &v in &crop[r * n + cols.start..r * n + cols.end] {
            sum += f64::from(v);
            sq += f64::from(v) * f64::from(v);
            count += 1;
        }
    }
    let mean = sum / count.max(1) as f64;
    let var = (sq / count.max(1) as f64 - mean * mean).max(0.0);
    (mean as f32, var.sqrt() as f32)
}

#[cfg(test)]
mod tests {
    use super::*;

    const N: usize = 64;

    fn obs_with(f: impl Fn(usize, usize) -> f32, heading_error: f32) -> Observation {
        Observation {
            heading_error,
            speed: 0.0,
            roll: 0.0,
            pitch: 0.0,
            crop: (0..N * N).map(|i| f(i / N, i % N)).collect(),
        }
    }

    #[test]
    fn on_flat_ground_it_heads_for_the_goal_region() {
        let mut p = NaivePlanner::default();
        let a = p.act(&obs_with(|_, _| 0.0, 0.0)).unwrap();
        assert_eq!(a[1], 0.0, "middle region, straight on");
        let scores = p.score_regions(&obs_with(|_, _| 0.0, 0.0));
        assert_eq!(scores.len(), 5);
        assert!(
            scores[0].direction > 0.0 && scores[4].direction < 0.0,
            "left to right"
        );
    }

    #[test]
    fn it_avoids_a_boulder_straight_ahead() {
        // A 0.3 m rock 0.3-0.6 m straight ahead: go around it.
        let rock = |r: usize, c: usize| {
            if r < N / 4 && (20..44).contains(&c) {
                0.3
            } else {
                0.0
            }
        };
        let mut p = NaivePlanner::default();
        let a = p.act(&obs_with(rock, 0.0)).unwrap();
        assert!(a[1].abs() > 0.3, "must steer away from the rock: {a:?}");
    }

    #[test]
    fn it_prefers_the_smooth_side() {
        // Ahead-left rough (a 10 cm checkerboard), ahead-right and underfoot flat: the
        // roughness outweighs the detour (goal_weight), so it goes right.
        let rough = |r: usize, c: usize| {
            if r < N / 4 && c < N / 2 && (r + c).is_multiple_of(2) {
                0.1
            } else {
                0.0
            }
        };
        let a = NaivePlanner::default().act(&obs_with(rough, 0.0)).unwrap();
        assert!(a[1] < 0.0, "{a:?}");
    }

    #[test]
    fn a_goal_behind_overrides_the_terrain() {
        let a = NaivePlanner::default()
            .act(&obs_with(|_, _| 0.0, 3.0))
            .unwrap();
        assert_eq!(a[1], 1.0);
    }

    #[test]
    fn a_crop_it_cannot_read_is_an_error_not_a_guess() {
        let mut p = NaivePlanner::default();
        let mut short = obs_with(|_, _| 0.0, 0.0);
        short.crop.truncate(N * N - 1);
        let err = p.act(&short).unwrap_err();
        assert!(
            err.to_string().contains("4095 cells is not a square"),
            "{err}"
        );
        let mut nan = obs_with(|_, _| 0.0, 0.0);
        nan.crop[7] = f32::NAN;
        let err = p.act(&nan).unwrap_err();
        assert!(err.to_string().contains("crop height NaN"), "{err}");
        assert_eq!(err.policy, "naive");
    }
}
