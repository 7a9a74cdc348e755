//! `RockCrawl-v0`: drive from a start to a goal 2-3 m away across rough terrain.

use std::path::Path;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use vw_sim::{DriveCommand, SimError, Simulator, VehicleState};
use vw_terrain::{CropSampler, Heightmap, Pose2};

use crate::config::{EnvConfig, TerrainChoice};
use crate::error::{EnvError, Result};
use crate::info::{ResetInfo, StepInfo, Termination};
use crate::reward::{RewardTerms, StepOutcome};
use crate::shaping::RewardShaping;
use crate::spaces::{ACTION_HIGH, ACTION_LOW, Action, Observation, ObservationSpace};
use crate::task::{Task, sample_task, wrap_angle};
use crate::variety::{MapStream, VarietySources};

/// Options of one `reset` (Gymnasium's `options`).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ResetOptions {
    /// Use this task instead of sampling one.
    pub task: Option<Task>,
}

/// One `step`'s result, with Gymnasium's semantics: `terminated` when the episode ended
/// in a terminal state of the task (goal, roll-over, off the map), `truncated` when
/// something outside the task cut it short: the time limit, or a physics fault (then
/// `obs` is the last valid observation, the faulted state having none, and
/// `info.termination` says `Fault`). Never both.
#[derive(Debug, Clone, PartialEq)]
pub struct Step {
    /// Observation after the step.
    pub obs: Observation,
    /// Reward of the step (`info.terms.total()`).
    pub reward: f32,
    /// Reached a terminal state of the task.
    pub terminated: bool,
    /// Hit the time limit, or the simulator faulted.
    pub truncated: bool,
    /// Diagnostics, every reward term included.
    pub info: StepInfo,
}

/// The environment. Build with [`RockCrawlEnv::new`], then `reset` and `step`.
#[derive(Debug)]
pub struct RockCrawlEnv {
    config: EnvConfig,
    /// Extra reward terms (training experiments; the paper's reward by default).
    shaping: RewardShaping,
    sim: Simulator,
    sampler: CropSampler,
    rng: ChaCha8Rng,
    episode: Option<Episode>,
    /// With terrain variety: the maps each reset draws from (`None`: one fixed terrain).
    maps: Option<MapStream>,
}

/// The running episode.
#[derive(Debug, Clone)]
struct Episode {
    task: Task,
    distance: f32,
    steps: usize,
    done: bool,
    last_obs: Observation,
    last_position: [f32; 3],
    /// The clipped normalised command of the last step (`None` before the first).
    last_action: Option<Action>,
    /// `[roll, pitch]` at the end of the last step (at the spawn before the first; rad).
    last_tilt: [f32; 2],
}

impl RockCrawlEnv {
    /// Builds the environment, its terrain made from the bundled data in `assets` (with
    /// terrain variety, its maps on stream 0).
    pub fn new(config: EnvConfig, assets: &Path) -> Result<Self> {
        if let TerrainChoice::Variety(variety) = &config.terrain {
            config.validate()?;
            let weight = config.curriculum.weight(config.stage)?;
            let maps = MapStream::new(VarietySources::load(variety, assets)?, 0, weight)?;
            return Self::with_maps(config, maps);
        }
        let terrain = config.build_terrain(assets)?;
        Self::with_terrain(config, &terrain)
    }

    /// Builds the environment on terrain variety: every reset draws its map from `maps`.
    /// Until the first reset the terrain is the map `reset(Some(0))` draws.
    pub fn with_maps(config: EnvConfig, mut maps: MapStream) -> Result<Self> {
        let rng = ChaCha8Rng::seed_from_u64(0);
        let key = maps.draw(&mut rng.clone());
        let terrain = maps.enter(key)?.ok_or(EnvError::config(
            "terrain",
            "variety",
            "a fresh map stream has no map",
        ))?;
        let mut env = Self::with_terrain(config, &terrain)?;
        env.maps = Some(maps);
        Ok(env)
    }

    /// Builds the environment on a terrain made elsewhere (shared by a vector env).
    pub fn with_terrain(config: EnvConfig, terrain: &Heightmap) -> Result<Self> {
        config.validate()?;
        let sim = Simulator::new(terrain, config.vehicle()?, config.sim)?;
        let sampler = CropSampler::new(config.crop)?;
        Ok(Self {
            config,
            shaping: RewardShaping::default(),
            sim,
            sampler,
            rng: ChaCha8Rng::seed_from_u64(0),
            episode: None,
            maps: None,
        })
    }

    /// The terrain variety's maps, if the env has them.
    pub fn maps(&self) -> Option<&MapStream> {
        self.maps.as_ref()
    }

    /// With terrain variety, the curriculum weight of the maps from the next reset on; an
    /// error on an env with one fixed terrain (build another env for another weight).
    pub fn set_terrain_weight(&mut self, weight: f32) -> Result<()> {
        match &mut self.maps {
            Some(maps) => maps.set_weight(weight),
            None => Err(EnvError::config(
                "terrain",
                "fixed",
                "only terrain variety changes its weight in place",
            )),
        }
    }

    /// With terrain variety, draws this episode's map and moves the simulator onto it.
    fn next_map(&mut self) -> Result<()> {
        let Some(maps) = &mut self.maps else {
            return Ok(());
        };
        let key = maps.draw(&mut self.rng);
        if let Some(terrain) = maps.enter(key)? {
            self.sim = Simulator::new(&terrain, self.sim.model().clone(), self.config.sim)?;
        }
        Ok(())
    }

    /// The configuration.
    pub fn config(&self) -> &EnvConfig {
        &self.config
    }

    /// Adds the extra reward terms of `shaping` from the next step on (a training
    /// experiment's `[experimental.reward]`; the default is the paper's reward).
    pub fn set_reward_shaping(&mut self, shaping: RewardShaping) -> Result<()> {
        shaping.validate()?;
        self.shaping = shaping;
        Ok(())
    }

    /// The extra reward terms in use.
    pub fn reward_shaping(&self) -> &RewardShaping {
        &self.shaping
    }

    /// The terrain.
    pub fn terrain(&self) -> &Heightmap {
        self.sim.terrain()
    }

    /// The simulator (read-only: for the vehicle model and state).
    pub fn simulator(&self) -> &Simulator {
        &self.sim
    }

    /// The current episode's task, if one is running.
    pub fn task(&self) -> Option<Task> {
        self.episode.as_ref().map(|e| e.task)
    }

    /// Bounds of the observations this env produces.
    pub fn observation_space(&self) -> ObservationSpace {
        let model = self.sim.model();
        // Generous speed bounds: the vehicle can exceed its commanded limits downhill.
        let vmax = 3.0
            * model
                .drive
                .max_speed_forward
                .max(model.drive.max_speed_reverse);
        // Crop heights are relative to the ground under the vehicle; the off-map value
        // is an absolute height, so the span covers both. Variety's maps all lie between
        // the flat floor at 0 and the highest rugged point.
        let (lo, hi) = match &self.maps {
            Some(maps) => (0.0, maps.max_height()),
            None => (self.terrain().min(), self.terrain().max()),
        };
        let off = match self.config.crop.off_map {
            vw_terrain::OffMap::Height(h) => h,
            vw_terrain::OffMap::Clamp => lo,
        };
        let span = (hi.max(off) - lo.min(off)) + 1e-3;
        ObservationSpace {
            heading_error: [-std::f32::consts::PI, std::f32::consts::PI],
            speed: [-vmax, vmax],
            crop: [-span, span],
            tilt: [-std::f32::consts::PI, std::f32::consts::PI],
            crop_size: self.config.crop.size,
        }
    }

    /// `[low, high]` of each action component.
    pub fn action_space(&self) -> (Action, Action) {
        (ACTION_LOW, ACTION_HIGH)
    }

    /// Starts an episode. With `Some(seed)` the env's RNG is reseeded (same seed, same
    /// map, same task, same rollout); with `None` it continues its stream (the first
    /// reset of a fresh env without a seed uses seed 0). With terrain variety the map is
    /// drawn first, then the task on it.
    pub fn reset(
        &mut self,
        seed: Option<u64>,
        options: ResetOptions,
    ) -> Result<(Observation, ResetInfo)> {
        if let Some(s) = seed {
            self.rng = ChaCha8Rng::seed_from_u64(s);
        }
        self.next_map()?;
        let task = match options.task {
            Some(t) => t,
            None => sample_task(self.sim.terrain(), &self.config.task, &mut self.rng)?,
        };
        let state = self.sim.spawn(task.start)?;
        let distance = distance_to(&state, task.goal);
        let obs = self.observe(&state, task.goal)?;
        self.episode = Some(Episode {
            task,
            distance,
            steps: 0,
            done: false,
            last_obs: obs.clone(),
            last_position: state.position,
            last_action: None,
            last_tilt: [state.roll, state.pitch],
        });
        Ok((
            obs,
            ResetInfo {
                task,
                seed,
                position: state.position,
                distance_to_goal: distance,
            },
        ))
    }

    /// Advances one control step with a normalised action (clipped to `[-1, 1]`; NaN is
    /// an error and leaves the episode untouched).
    pub fn step(&mut self, action: Action) -> Result<Step> {
        if !action.iter().all(|a| a.is_finite()) {
            return Err(EnvError::InvalidAction { action });
        }
        let episode = self.running()?;
        let (goal, last_action) = (episode.task.goal, episode.last_action);
        // The command as the drive receives it, clipped to the action box.
        let applied: Action =
            std::array::from_fn(|i| action[i].clamp(ACTION_LOW[i], ACTION_HIGH[i]));
        let action_change = match last_action {
            Some(last) => [(applied[0] - last[0]).abs(), (applied[1] - last[1]).abs()],
            None => [0.0; 2],
        };
        let simulated = self.simulate(applied)?;
        // A faulted state has no observation: the last valid one stands.
        let obs = match &simulated {
            Simulated::State(s) => self.observe(s, goal)?,
            Simulated::Fault(_) => self.running()?.last_obs.clone(),
        };
        let Some(episode) = self.episode.as_mut() else {
            return Err(EnvError::NeedsReset("before the first reset"));
        };
        episode.steps += 1;
        episode.last_action = Some(applied);
        let time = episode.steps as f32 * self.config.sim.control_dt;
        let (info, terminated, truncated) = match simulated {
            Simulated::State(s) => {
                let motion = episode.advance(&s, goal, self.config.sim.control_dt);
                let steps = episode.steps;
                step_info(
                    &self.config,
                    &self.shaping,
                    &s,
                    &motion,
                    action_change,
                    steps,
                    time,
                )
            }
            // A physics fault ends the episode without reward, as a truncation: it is the
            // simulator's failure, not a state of the task, and the state it left is not
            // trustworthy (the observation is the last valid one).
            Simulated::Fault(fault) => (fault_info(episode, fault, time), false, true),
        };
        episode.done = terminated || truncated;
        episode.last_obs = obs.clone();
        Ok(Step {
            obs,
            reward: info.terms.total(),
            terminated,
            truncated,
            info,
        })
    }

    /// The running episode: an error before the first reset and after the episode ended.
    fn running(&self) -> Result<&Episode> {
        let episode = self
            .episode
            .as_ref()
            .ok_or(EnvError::NeedsReset("before the first reset"))?;
        if episode.done {
            return Err(EnvError::NeedsReset("after the episode ended"));
        }
        Ok(episode)
    }

    /// Drives the simulator one control step with the clipped command. A physics fault is
    /// an outcome of the step (the episode is truncated), any other simulator error is an
    /// error of the env.
    fn simulate(&mut self, applied: Action) -> Result<Simulated> {
        let command = DriveCommand::from_normalized(applied[0], applied[1], self.sim.model())?;
        match self.sim.step(command) {
            Ok(state) => Ok(Simulated::State(state)),
            Err(SimError::Fault(f)) => Ok(Simulated::Fault(f.to_string())),
            Err(e) => Err(e.into()),
        }
    }

    fn observe(&self, state: &VehicleState, goal: [f32; 2]) -> Result<Observation> {
        let [x, y, _] = state.position;
        let bearing = (goal[1] - y).atan2(goal[0] - x);
        let terrain = self.terrain();
        let mut crop = vec![0.0; self.sampler.len()];
        let reference = terrain.height_at_clamped(x, y);
        self.sampler
            .sample_into(terrain, Pose2::new(x, y, state.yaw), reference, &mut crop)?;
        Ok(Observation {
            heading_error: wrap_angle(bearing - state.yaw),
            speed: state.speed,
            roll: state.roll,
            pitch: state.pitch,
            crop,
        })
    }
}

fn distance_to(state: &VehicleState, goal: [f32; 2]) -> f32 {
    (goal[0] - state.position[0]).hypot(goal[1] - state.position[1])
}

/// What one control step of the simulator left: the vehicle's state, or a physics
/// fault's message.
enum Simulated {
    State(VehicleState),
    Fault(String),
}

/// How the vehicle moved over one step: the new distance to the goal, the progress
/// towards it, the distance covered in the plane, and the roll and pitch rates (rad/s).
struct Motion {
    distance: f32,
    progress: f32,
    travelled: f32,
    tilt_rate: [f32; 2],
}

impl Episode {
    /// Measures the step's motion against the last distance, position and tilt, then
    /// makes `s` the new reference for the next step.
    fn advance(&mut self, s: &VehicleState, goal: [f32; 2], dt: f32) -> Motion {
        let distance = distance_to(s, goal);
        let progress = self.distance - distance;
        let travelled =
            (s.position[0] - self.last_position[0]).hypot(s.position[1] - self.last_position[1]);
        let tilt_rate = [
            wrap_angle(s.roll - self.last_tilt[0]) / dt,
            wrap_angle(s.pitch - self.last_tilt[1]) / dt,
        ];
        self.distance = distance;
        self.last_position = s.position;
        self.last_tilt = [s.roll, s.pitch];
        Motion {
            distance,
            progress,
            travelled,
            tilt_rate,
        }
    }
}

/// The task's terminal states, checked in this order: at the goal, rolled over, off the
/// map.
fn termination(s: &VehicleState, distance: f32, radius: f32) -> Option<Termination> {
    if distance <= radius {
        Some(Termination::Goal)
    } else if s.flipped {
        Some(Termination::RolledOver)
    } else if !s.on_map {
        Some(Termination::OffMap)
    } else {
        None
    }
}

/// The info of a step that left a valid state, its reward terms included, with whether
/// it ended the episode in a terminal state (`terminated`) or at the time limit after
/// `steps` steps of `time` seconds in all (`truncated`).
fn step_info(
    config: &EnvConfig,
    shaping: &RewardShaping,
    s: &VehicleState,
    motion: &Motion,
    action_change: [f32; 2],
    steps: usize,
    time: f32,
) -> (StepInfo, bool, bool) {
    let termination = termination(s, motion.distance, config.task.success_radius);
    let terminated = termination.is_some();
    let truncated = !terminated && steps >= config.max_steps();
    let outcome = StepOutcome {
        progress: motion.progress,
        roll: s.roll,
        pitch: s.pitch,
        distance: motion.distance,
        travelled: motion.travelled,
        action_change,
        tilt_rate: motion.tilt_rate,
        success: termination == Some(Termination::Goal),
        failure: matches!(
            termination,
            Some(Termination::RolledOver | Termination::OffMap)
        ),
        timed_out: truncated,
    };
    let info = StepInfo {
        terms: config.reward.terms(shaping, &outcome),
        roll: s.roll,
        pitch: s.pitch,
        tilt_rate: motion.tilt_rate,
        distance_to_goal: motion.distance,
        progress: motion.progress,
        success: outcome.success,
        time,
        position: s.position,
        termination,
    };
    (info, terminated, truncated)
}

/// The info of a step that faulted: no reward, the episode's last valid distance and
/// position, and the fault's message as the termination.
fn fault_info(episode: &Episode, fault: String, time: f32) -> StepInfo {
    StepInfo {
        terms: RewardTerms::default(),
        roll: 0.0,
        pitch: 0.0,
        tilt_rate: [0.0; 2],
        distance_to_goal: episode.distance,
        progress: 0.0,
        success: false,
        time,
        position: episode.last_position,
        termination: Some(Termination::Fault(fault)),
    }
}
