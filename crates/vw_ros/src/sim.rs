//! The simulated V4W behind the robot's interfaces, free of ROS: a course task driven
//! from `cmd_vel` at the robot's 50 Hz with its 0.5 s fallback to a stop, the odometry it
//! reports and the elevation map elevation_mapping_cupy would publish around it.

use std::path::Path;

use vw_env::{EnvConfig, ResetOptions, RockCrawlEnv, Task, Termination};

/// How a simulated episode ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Within the task's success radius of the goal.
    Goal,
    /// Rolled over, left the map or faulted (the environment's termination).
    Failed(Termination),
    /// The episode's time limit passed.
    Timeout,
}

impl Outcome {
    /// One word for logs and the result line.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Goal => "goal",
            Self::Failed(Termination::RolledOver) => "rolled_over",
            Self::Failed(Termination::OffMap) => "off_map",
            Self::Failed(_) => "fault",
            Self::Timeout => "timeout",
        }
    }
}

use crate::command::{SpeedRange, from_cmd_vel};
use crate::error::{Result, RosError};
use crate::gridmap::{GridCells, GridMapLayer};
use crate::observe::VehicleState;

/// The simulator bridge's settings (defaults: the V4W's).
#[derive(Debug, Clone, PartialEq)]
pub struct SimBridgeConfig {
    /// Curriculum stage of the course (1-4). Default 2.
    pub stage: usize,
    /// Reset seed of the task: `vw eval`'s trial seed for the trial to run.
    pub seed: u64,
    /// Control rate of the robot's drive loop (Hz). Default 50.
    pub control_hz: f64,
    /// Without a `cmd_vel` for this long (s) the robot stops (AUTO falls back to
    /// MANUAL). Default 0.5.
    pub cmd_timeout_s: f64,
    /// Elevation map cells per side. Default 360.
    pub map_cells: usize,
    /// Elevation map cell size (m). Default 0.008 (2.88 m across).
    pub map_resolution: f32,
    /// Cells under the chassis footprint (the task's, 0.45 x 0.3 m) are published NaN,
    /// as the robot's own map leaves them. Default true.
    pub nan_footprint: bool,
}

impl Default for SimBridgeConfig {
    fn default() -> Self {
        Self {
            stage: 2,
            seed: 0,
            control_hz: 50.0,
            cmd_timeout_s: 0.5,
            map_cells: 360,
            map_resolution: 0.008,
            nan_footprint: true,
        }
    }
}

/// A running simulated episode.
#[derive(Debug)]
pub struct SimBridge {
    env: RockCrawlEnv,
    config: SimBridgeConfig,
    range: SpeedRange,
    task: Task,
    /// Last command (normalised) and the sim time it arrived.
    command: Option<(f64, vw_env::Action)>,
    time: f64,
    outcome: Option<Outcome>,
}

impl SimBridge {
    /// The task of `config.seed` on stage `config.stage`, the vehicle settled at its start.
    pub fn new(config: SimBridgeConfig, assets: &Path) -> Result<Self> {
        if !(config.control_hz.is_finite() && config.control_hz >= 1.0) {
            return Err(RosError::Invalid {
                field: "control_hz",
                value: config.control_hz.to_string(),
                reason: "must be >= 1",
            });
        }
        let mut env_config = EnvConfig::stage(config.stage);
        env_config.sim.control_dt = (1.0 / config.control_hz) as f32;
        let mut env = RockCrawlEnv::new(env_config, assets)?;
        let (_, info) = env.reset(Some(config.seed), ResetOptions::default())?;
        let range = SpeedRange::of(&env.config().vehicle()?);
        Ok(Self {
            env,
            config,
            range,
            task: info.task,
            command: None,
            time: 0.0,
            outcome: None,
        })
    }

    /// The task (start, goal).
    pub fn task(&self) -> Task {
        self.task
    }

    /// Simulated time since the start (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// How the episode ended, once it has.
    pub fn outcome(&self) -> Option<&Outcome> {
        self.outcome.as_ref()
    }

    /// A `cmd_vel` received now.
    pub fn command(&mut self, linear_x: f64, angular_z: f64) -> Result<()> {
        self.command = Some((self.time, from_cmd_vel(linear_x, angular_z, self.range)?));
        Ok(())
    }

    /// One control period with the last command, or a stop when it is older than the
    /// timeout. Returns the episode's end once it has ended.
    pub fn step(&mut self) -> Result<Option<&Outcome>> {
        if self.outcome.is_some() {
            return Ok(self.outcome.as_ref());
        }
        let action = match self.command {
            Some((t, a)) if self.time - t <= self.config.cmd_timeout_s => a,
            _ => [0.0, 0.0],
        };
        let s = self.env.step(action)?;
        self.time += 1.0 / self.config.control_hz;
        if s.terminated || s.truncated {
            self.outcome = Some(match s.info.termination {
                Some(Termination::Goal) => Outcome::Goal,
                Some(t) => Outcome::Failed(t),
                None => Outcome::Timeout,
            });
        }
        Ok(self.outcome.as_ref())
    }

    /// The vehicle now, with its full pose for the odometry message.
    pub fn vehicle(&self) -> Result<(VehicleState, vw_sim::VehicleState)> {
        let s = self.env.simulator().state()?;
        Ok((
            VehicleState {
                position: [f64::from(s.position[0]), f64::from(s.position[1])],
                yaw: s.yaw,
                tilt: [s.roll, s.pitch],
                speed: s.speed,
            },
            s,
        ))
    }

    /// The elevation map around the vehicle: `map_cells` square at `map_resolution`,
    /// centred on the cell under the vehicle, stored as grid_map's circular buffer
    /// (each world cell keeps its buffer slot as the map moves, so the start index
    /// changes as the vehicle drives); cells off the course, and under the chassis
    /// footprint when asked, are NaN.
    pub fn map_layer(&self) -> Result<GridMapLayer> {
        let (v, _) = self.vehicle()?;
        let n = self.config.map_cells;
        let res = self.config.map_resolution;
        let r = f64::from(res);
        let (gx, gy) = (
            (v.position[0] / r).round() as i64,
            (v.position[1] / r).round() as i64,
        );
        let mut cells = GridCells {
            rows: n,
            cols: n,
            resolution: res,
            centre: [gx as f64 * r, gy as f64 * r],
            values: vec![f32::NAN; n * n],
        };
        let terrain = self.env.terrain();
        let [fl, fw] = self.env.config().task.footprint;
        let (sin, cos) = v.yaw.sin_cos();
        for i in 0..n {
            for j in 0..n {
                let [x, y] = cells.position(i, j);
                let (dx, dy) = ((x - v.position[0]) as f32, (y - v.position[1]) as f32);
                let (along, across) = (cos * dx + sin * dy, -sin * dx + cos * dy);
                let under = along.abs() <= 0.5 * fl && across.abs() <= 0.5 * fw;
                if !(self.config.nan_footprint && under) {
                    cells.values[i * n + j] =
                        terrain.height_at(x as f32, y as f32).unwrap_or(f32::NAN);
                }
            }
        }
        let wrap = |g: i64| (-g).rem_euclid(n as i64) as u16;
        GridMapLayer::encode(&cells, [wrap(gx), wrap(gy)])
    }
}
