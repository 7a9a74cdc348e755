//! Start and goal sampling: where an episode begins and where it must end.

use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};
use vw_terrain::{Heightmap, Pose2};

use crate::error::{EnvError, Result};

/// How start/goal pairs are drawn. Lengths in metres, angles in degrees.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, documented::DocumentedFields)]
#[serde(default, deny_unknown_fields)]
pub struct TaskConfig {
    /// Straight-line start-to-goal distance range (m). Default `[2.0, 3.0]` (the paper).
    pub goal_distance: [f32; 2],
    /// Where `goal_distance` does not fit the terrain's valid area (a small real scan),
    /// tasks take the longest distance `d` that does, drawn from
    /// `[max(min_goal_distance, d - (hi - lo)), d]`, down to this minimum (m); below it
    /// is an error. Default 1.0: the smallest cleaned testbed scans fit about 1.2 m.
    pub min_goal_distance: f32,
    /// Success when the chassis centre is this close to the goal (m). Default 0.3.
    pub success_radius: f32,
    /// The start heading points at the goal plus a uniform error within +/- this (deg).
    /// Default 20.
    pub heading_noise_deg: f32,
    /// Start and goal keep at least this far from the map's edge (m). Default 0.25.
    pub edge_margin: f32,
    /// ... and at least this far from samples a terrain mask excludes (m). Default 0.15:
    /// the vehicle's half width, so a start's footprint lies on the valid area but for
    /// at most a few centimetres of its ends; with 0.25 the ragged edges and interior
    /// holes of the cleaned testbed scans left some without a 1 m task.
    pub exclusion_margin: f32,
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
            min_goal_distance: 1.0,
            success_radius: 0.3,
            heading_noise_deg: 20.0,
            edge_margin: 0.25,
            exclusion_margin: 0.15,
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
        if !(self.min_goal_distance.is_finite()
            && self.min_goal_distance > 0.0
            && self.min_goal_distance <= lo)
        {
            return Err(EnvError::config(
                "min_goal_distance",
                self.min_goal_distance,
                "need 0 < min_goal_distance <= goal_distance[0]",
            ));
        }
        let positive = [
            ("success_radius", self.success_radius),
            ("max_start_tilt_deg", self.max_start_tilt_deg),
            ("max_start_roughness", self.max_start_roughness),
            ("footprint", self.footprint[0].min(self.footprint[1])),
        ];
        for (name, v) in positive {
            vw_range::positive(name, v)?;
        }
        for (name, v) in [
            ("heading_noise_deg", self.heading_noise_deg),
            ("edge_margin", self.edge_margin),
            ("exclusion_margin", self.exclusion_margin),
        ] {
            vw_range::non_negative(name, v)?;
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

/// Draws a valid task on `map`: start and goal inside the margins and the valid area,
/// a distance apart from [`goal_range`], the start on ground level enough for the vehicle
/// to stand on, facing roughly the goal.
pub fn sample_task(map: &Heightmap, cfg: &TaskConfig, rng: &mut impl Rng) -> Result<Task> {
    cfg.validate()?;
    let [lo, hi] = goal_range(map, cfg)?;
    let area = ValidArea::new(map, cfg)?;
    let noise = cfg.heading_noise_deg.to_radians();
    let mut level_failures = 0;
    for _ in 0..cfg.max_attempts {
        let start = area.draw_start(rng);
        let d = rng.random_range(lo..=hi);
        let dir = rng.random_range(-std::f32::consts::PI..std::f32::consts::PI);
        let goal = [start[0] + d * dir.cos(), start[1] + d * dir.sin()];
        if !area.admits(goal) || !area.admits(start) {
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

/// Where starts and goals may lie: within `edge_margin` of no map edge and within
/// `exclusion_margin` of no excluded sample. On a masked map starts are drawn from the
/// admissible samples (`starts`); on an unmasked one uniformly within the margins.
struct ValidArea<'a> {
    map: &'a Heightmap,
    hx: f32,
    hy: f32,
    exclusion: f32,
    starts: Vec<[f32; 2]>,
}

impl<'a> ValidArea<'a> {
    fn new(map: &'a Heightmap, cfg: &TaskConfig) -> Result<Self> {
        let (margin, exclusion) = (cfg.edge_margin, cfg.exclusion_margin);
        let [ex, ey] = map.extent();
        let (hx, hy) = (0.5 * ex - margin, 0.5 * ey - margin);
        if hx <= 0.0 || hy <= 0.0 {
            return Err(EnvError::config(
                "edge_margin",
                margin,
                "leaves no room on this map",
            ));
        }
        let mut area = Self {
            map,
            hx,
            hy,
            exclusion,
            starts: Vec::new(),
        };
        if map.mask().is_some() {
            area.starts = (0..map.nx() * map.ny())
                .map(|i| map.sample_position(i % map.nx(), i / map.nx()))
                .filter(|&p| area.admits(p))
                .collect();
        }
        Ok(area)
    }

    /// A start candidate: uniform within the margins, or on a masked map an admissible
    /// sample moved uniformly within its cell (so starts are not tied to the grid).
    fn draw_start(&self, rng: &mut impl Rng) -> [f32; 2] {
        if self.map.mask().is_none() || self.starts.is_empty() {
            return [
                rng.random_range(-self.hx..=self.hx),
                rng.random_range(-self.hy..=self.hy),
            ];
        }
        let [dx, dy] = self.map.cell_size();
        let p = self.starts[rng.random_range(0..self.starts.len())];
        [
            p[0] + rng.random_range(-0.5..=0.5) * dx,
            p[1] + rng.random_range(-0.5..=0.5) * dy,
        ]
    }

    fn admits(&self, p: [f32; 2]) -> bool {
        p[0].abs() <= self.hx
            && p[1].abs() <= self.hy
            && (self.map.mask().is_none() || self.map.clearance(p[0], p[1]) >= self.exclusion)
    }
}

/// A distance `d` fits when at least this fraction of the probe's (admissible start,
/// direction) pairs put the goal `d` away inside the valid area: with the default 20 000
/// attempts that leaves about 200 candidates for the level-start test.
const MIN_FIT_FRACTION: f32 = 0.01;

/// Step (m) of the search for the longest distance that fits.
const FIT_STEP: f32 = 0.05;

/// The start-to-goal distance range tasks on `map` draw from: `goal_distance` when its
/// lower end fits (always so on an unmasked map whose margins' diagonal reaches it),
/// else the longest distance `d >= min_goal_distance` that fits, as
/// `[max(min_goal_distance, d - (hi - lo)), d]`. An error when nothing fits.
pub fn goal_range(map: &Heightmap, cfg: &TaskConfig) -> Result<[f32; 2]> {
    let area = ValidArea::new(map, cfg)?;
    let [lo, hi] = cfg.goal_distance;
    let reach = (2.0 * area.hx).hypot(2.0 * area.hy);
    if map.mask().is_none() && reach >= lo {
        return Ok([lo, hi]);
    }
    let probe = Probe::new(&area);
    if probe.fraction(lo) >= MIN_FIT_FRACTION {
        return Ok([lo, hi]);
    }
    let steps = ((lo - cfg.min_goal_distance) / FIT_STEP).floor() as usize;
    (1..=steps)
        .map(|k| lo - k as f32 * FIT_STEP)
        .chain(std::iter::once(cfg.min_goal_distance))
        .find(|&d| probe.fraction(d) >= MIN_FIT_FRACTION)
        .map(|d| [cfg.min_goal_distance.max(d - (hi - lo)), d])
        .ok_or(EnvError::NoValidTask {
            attempts: 0,
            reason: "no start/goal pair min_goal_distance apart fits the map's valid area",
        })
}

/// A fixed, deterministic set of admissible starts (a lattice over the map) and
/// directions, for measuring which distances fit without touching any RNG.
struct Probe<'a> {
    area: &'a ValidArea<'a>,
    starts: Vec<[f32; 2]>,
}

/// Lattice points per axis of the probe, and directions per start.
const PROBE_LATTICE: usize = 40;
const PROBE_DIRECTIONS: usize = 24;

impl<'a> Probe<'a> {
    fn new(area: &'a ValidArea<'a>) -> Self {
        let at = |k: usize, h: f32| -h + 2.0 * h * (k as f32 + 0.5) / PROBE_LATTICE as f32;
        let starts = (0..PROBE_LATTICE * PROBE_LATTICE)
            .map(|k| {
                [
                    at(k % PROBE_LATTICE, area.hx),
                    at(k / PROBE_LATTICE, area.hy),
                ]
            })
            .filter(|&p| area.admits(p))
            .collect();
        Self { area, starts }
    }

    /// Fraction of the (admissible lattice point, direction) pairs whose goal `d` away
    /// is admissible too (0 without admissible points).
    fn fraction(&self, d: f32) -> f32 {
        let hits = self
            .starts
            .iter()
            .flat_map(|s| {
                (0..PROBE_DIRECTIONS).map(move |j| {
                    let a = std::f32::consts::TAU * j as f32 / PROBE_DIRECTIONS as f32;
                    [s[0] + d * a.cos(), s[1] + d * a.sin()]
                })
            })
            .filter(|&g| self.area.admits(g))
            .count();
        hits as f32 / (self.starts.len() * PROBE_DIRECTIONS).max(1) as f32
    }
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
    fn masked_maps_keep_tasks_in_the_valid_area_and_shorten_them_to_fit() {
        // A 3 m x 3 m flat map of which only a 2.0 m x 1.0 m rectangle is valid.
        let map = Heightmap::flat(151, 151, [3.0, 3.0], 0.0).unwrap();
        let valid = (0..151 * 151)
            .map(|i| {
                let p = map.sample_position(i % 151, i / 151);
                p[0].abs() <= 1.0 && p[1].abs() <= 0.5
            })
            .collect();
        let map = map.with_mask(valid).unwrap();
        let cfg = TaskConfig::default();
        // Margins leave 1.7 m x 0.7 m (diagonal 1.84 m): 2 m does not fit, 1.5 m does.
        let [lo, hi] = goal_range(&map, &cfg).unwrap();
        assert!(lo == 1.0 && (1.5..1.84).contains(&hi), "{lo} {hi}");
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..25 {
            let t = sample_task(&map, &cfg, &mut rng).unwrap();
            assert!((lo..=hi).contains(&t.distance()), "{}", t.distance());
            for p in [[t.start.x, t.start.y], t.goal] {
                assert!(map.contains(p[0], p[1]) && map.clearance(p[0], p[1]) >= 0.15);
            }
        }
        // Nothing fits when the minimum is above what the area allows.
        let strict = TaskConfig {
            min_goal_distance: 1.99,
            ..cfg
        };
        assert!(matches!(
            goal_range(&map, &strict),
            Err(EnvError::NoValidTask { attempts: 0, .. })
        ));
    }

    #[test]
    fn a_minimum_goal_distance_above_the_range_is_refused_by_name() {
        for min in [2.5, 0.0, f32::NAN] {
            let cfg = TaskConfig {
                min_goal_distance: min,
                ..TaskConfig::default()
            };
            let err = cfg.validate().unwrap_err().to_string();
            assert!(
                err.contains("min_goal_distance") && err.contains("goal_distance[0]"),
                "{err}"
            );
        }
        assert!(TaskConfig::default().validate().is_ok());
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
