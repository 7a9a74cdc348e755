//! Canned physics scenarios: small terrains, a spawn pose and a command script. The
//! property tests, the fidelity check and the benchmarks all run these.

use std::time::Instant;

use vw_terrain::{Heightmap, Pose2};

use crate::config::SimConfig;
use crate::error::{Result, SimError};
use crate::script::CommandScript;
use crate::sim::Simulator;
use crate::state::VehicleState;
use crate::vehicle_model::VehicleModel;

/// A terrain, a start pose and a script.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Short name.
    pub name: String,
    /// The terrain.
    pub terrain: Heightmap,
    /// Where the vehicle spawns.
    pub spawn: Pose2,
    /// What it is told to do.
    pub script: CommandScript,
}

/// What happened in a scenario run.
#[derive(Debug, Clone)]
pub struct ScenarioOutcome {
    /// State after spawning and settling.
    pub start: VehicleState,
    /// State after every control step (the last is the final state).
    pub trajectory: Vec<VehicleState>,
    /// Physics steps run (settling excluded).
    pub physics_steps: u64,
    /// Wall-clock seconds for the driving part.
    pub wall_s: f64,
}

impl ScenarioOutcome {
    /// The final state.
    pub fn end(&self) -> &VehicleState {
        self.trajectory.last().unwrap_or(&self.start)
    }

    /// Physics steps per wall-clock second.
    pub fn steps_per_s(&self) -> f64 {
        self.physics_steps as f64 / self.wall_s.max(1e-9)
    }

    /// The largest |y| deviation from the start while x advanced up to `distance` m.
    pub fn lateral_drift_over(&self, distance: f32) -> f32 {
        let (x0, y0) = (self.start.position[0], self.start.position[1]);
        self.trajectory
            .iter()
            .take_while(|s| s.position[0] - x0 <= distance)
            .map(|s| (s.position[1] - y0).abs())
            .fold(0.0, f32::max)
    }
}

fn terrain(r: std::result::Result<Heightmap, vw_terrain::TerrainError>) -> Result<Heightmap> {
    r.map_err(|e| SimError::Terrain(e.to_string()))
}

fn script(text: &str, name: &str) -> Result<CommandScript> {
    CommandScript::parse(text, name)
}

impl Scenario {
    /// A scenario from parts.
    pub fn new(name: &str, terrain: Heightmap, spawn: Pose2, script: CommandScript) -> Self {
        Self {
            name: name.to_string(),
            terrain,
            spawn,
            script,
        }
    }

    /// Flat ground (6 x 1.2 m, 2 cm cells): 1 m/s straight for 4 s.
    pub fn straight() -> Result<Self> {
        let map = terrain(Heightmap::with_cell_size([6.0, 1.2], 0.02, 0.0))?;
        Ok(Self::new(
            "straight",
            map,
            Pose2::new(-2.5, 0.0, 0.0),
            script("4.0 1.0 0\n", "straight")?,
        ))
    }

    /// A rounded ridge `height` m high (cosine-squared profile, 0.3 m base) across the
    /// path at x = 0, approached at 0.5 m/s for 3.5 s.
    pub fn rounded_rock(height: f32) -> Result<Self> {
        let half_base = 0.15;
        let map = terrain(Heightmap::from_fn(201, 61, [4.0, 1.2], |x, _| {
            if x.abs() < half_base {
                let c = (std::f32::consts::FRAC_PI_2 * x / half_base).cos();
                height * c * c
            } else {
                0.0
            }
        }))?;
        Ok(Self::new(
            "rounded_rock",
            map,
            Pose2::new(-0.6, 0.0, 0.0),
            script("3.5 0.5 0\n", "rounded_rock")?,
        ))
    }

    /// A vertical step `height` m high at x = 0 (1 cm cells, so the face is a 1 cm wide
    /// ramp), approached at 0.5 m/s for 3.5 s.
    pub fn step(height: f32) -> Result<Self> {
        let map = terrain(Heightmap::from_fn(301, 101, [3.0, 1.0], |x, _| {
            if x >= 0.0 { height } else { 0.0 }
        }))?;
        Ok(Self::new(
            "step",
            map,
            Pose2::new(-0.5, 0.0, 0.0),
            script("3.5 0.5 0\n", "step")?,
        ))
    }

    /// A ramp of `slope_deg` starting at x = 0, climbed at 0.8 m/s for 4 s.
    pub fn slope(slope_deg: f32) -> Result<Self> {
        let t = slope_deg.to_radians().tan();
        let map = terrain(Heightmap::from_fn(201, 61, [4.0, 1.2], |x, _| {
            (x + 0.8).max(0.0) * t
        }))?;
        Ok(Self::new(
            "slope",
            map,
            Pose2::new(-1.4, 0.0, 0.0),
            script("4.0 0.8 0\n", "slope")?,
        ))
    }

    /// The scenario on the map `map` from `spawn` with `script`.
    pub fn on_map(name: &str, map: Heightmap, spawn: Pose2, script: CommandScript) -> Self {
        Self::new(name, map, spawn, script)
    }

    /// Spawns, settles and runs the script.
    pub fn run(&self, model: &VehicleModel, config: &SimConfig) -> Result<ScenarioOutcome> {
        let mut sim = Simulator::new(&self.terrain, model.clone(), *config)?;
        self.run_in(&mut sim)
    }

    /// Runs the scenario in an existing simulator built on this scenario's terrain.
    pub fn run_in(&self, sim: &mut Simulator) -> Result<ScenarioOutcome> {
        let start = sim.spawn(self.spawn)?;
        let commands = self.script.control_steps(sim.config().control_dt);
        let mut trajectory = Vec::with_capacity(commands.len());
        let t0 = Instant::now();
        for cmd in commands {
            trajectory.push(sim.step(cmd)?);
        }
        Ok(ScenarioOutcome {
            start,
            trajectory,
            physics_steps: sim.physics_steps(),
            wall_s: t0.elapsed().as_secs_f64(),
        })
    }
}

/// Difference between two final states: position (m) and orientation (rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StateDifference {
    /// Euclidean distance between the chassis positions (m).
    pub position: f32,
    /// Angle of the relative rotation between the chassis orientations (rad).
    pub angle: f32,
}

impl StateDifference {
    /// `a` versus `b`.
    pub fn between(a: &VehicleState, b: &VehicleState) -> Self {
        let d: f32 = (0..3)
            .map(|i| (a.position[i] - b.position[i]).powi(2))
            .sum::<f32>()
            .sqrt();
        let dot: f32 = (0..4).map(|i| a.orientation[i] * b.orientation[i]).sum();
        let angle = 2.0 * dot.abs().clamp(0.0, 1.0).acos();
        Self { position: d, angle }
    }
}
