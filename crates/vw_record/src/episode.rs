//! One episode as data: the terrain, the vehicle's bodies at every control step, what
//! the policy saw and did, and how the episode ended.

use serde::Serialize;
use vw_env::{Action, Observation, ResetInfo, RockCrawlEnv, Step};
use vw_eval::{TrialObserver, TrialResult};
use vw_sim::{Simulator, VehicleState};
use vw_terrain::Heightmap;

use crate::error::{RecordError, Result};

/// The vehicle's geometry, for drawing it (m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct VehicleShape {
    /// Chassis box half extents (x forward, y left, z up).
    pub chassis_half_extents: [f32; 3],
    /// Wheel radius.
    pub wheel_radius: f32,
    /// Wheel (tyre) width.
    pub wheel_width: f32,
}

impl VehicleShape {
    /// The shape of the simulator's vehicle.
    pub fn of(sim: &Simulator) -> Self {
        let m = sim.model();
        Self {
            chassis_half_extents: m.chassis.half_extents,
            wheel_radius: m.wheel.radius,
            wheel_width: m.wheel.width,
        }
    }
}

/// What the episode is: where it came from and how it ended.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EpisodeMeta {
    /// `eval` (a trial of `vw eval` / `vw replay`) or `sim` (`vw sim drive`).
    pub source: String,
    /// Approach (eval) or command script (sim).
    pub approach: String,
    /// 1-based stage (0 when not an evaluation stage).
    pub stage: usize,
    /// Trial index within the stage.
    pub index: usize,
    /// Run of the task (0: the task as drawn).
    pub repeat: usize,
    /// The env's reset seed.
    pub seed: u64,
    /// Start `[x, y, yaw]` (m, m, rad).
    pub start: [f32; 3],
    /// Goal `[x, y]` (m); `None` without one (sim drives).
    pub goal: Option<[f32; 2]>,
    /// Goal radius (m).
    pub goal_radius: f32,
    /// Control step (s).
    pub control_dt: f32,
    /// Reached the goal.
    pub success: bool,
    /// How it ended: `goal`, `rolled_over`, `off_map`, `fault: ...`, `time_limit`, or
    /// `policy_error: ...`.
    pub termination: String,
    /// Sum of rewards (0 for sim drives).
    pub episode_return: f32,
    /// The vehicle's geometry.
    pub vehicle: VehicleShape,
}

/// One control step's state: frame 0 is the reset, frame `k` the state after step `k`.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Episode time (s).
    pub time: f32,
    /// The nine bodies' `[x, y, z, qx, qy, qz, qw]`, in [`BODY_NAMES`] order.
    pub bodies: Vec<[f32; 7]>,
    /// Chassis roll (rad).
    pub roll: f32,
    /// Chassis pitch (rad).
    pub pitch: f32,
    /// Chassis heading (rad).
    pub yaw: f32,
    /// The crop the policy saw at this frame (row-major, `crop_size^2`); empty when
    /// there is no policy (sim drives).
    pub crop: Vec<f32>,
}

/// What one control step did: the action that led to the next frame, and its reward.
#[derive(Debug, Clone, PartialEq)]
pub struct StepRecord {
    /// The action the policy chose, as sent (`[speed, steering]`, normalised, before
    /// the env's clipping); for sim drives the command (m/s, rad).
    pub action: [f32; 2],
    /// Reward of the step.
    pub reward: f32,
    /// Each reward term, in [`EpisodeRecord::term_names`] order.
    pub terms: Vec<f32>,
}

/// Body names in recording order (the simulator's order).
pub const BODY_NAMES: [&str; 9] = [
    "chassis", "axle fl", "axle fr", "axle rl", "axle rr", "wheel fl", "wheel fr", "wheel rl",
    "wheel rr",
];

/// A whole episode.
#[derive(Debug, Clone, PartialEq)]
pub struct EpisodeRecord {
    /// Where it came from and how it ended.
    pub meta: EpisodeMeta,
    /// The terrain.
    pub terrain: Heightmap,
    /// Crop cells per side (0 without crops).
    pub crop_size: usize,
    /// Names of the reward terms (the fields of `vw_env::RewardTerms`).
    pub term_names: Vec<String>,
    /// Frames 0..=S.
    pub frames: Vec<Frame>,
    /// Steps 1..=S.
    pub steps: Vec<StepRecord>,
}

/// Reward terms as `(name, value)` pairs, from their serialised form so that a new term
/// is recorded without touching this crate.
fn term_pairs(step: &Step) -> Vec<(String, f32)> {
    match serde_json::to_value(step.info.terms) {
        Ok(serde_json::Value::Object(map)) => map
            .into_iter()
            .map(|(k, v)| (k, v.as_f64().unwrap_or(f64::NAN) as f32))
            .collect(),
        _ => Vec::new(),
    }
}

fn frame(sim: &Simulator, state: &VehicleState, crop: Vec<f32>) -> Result<Frame> {
    let bodies = sim
        .body_poses()?
        .iter()
        .map(|b| {
            let [x, y, z] = b.position;
            let [qx, qy, qz, qw] = b.rotation;
            [x, y, z, qx, qy, qz, qw]
        })
        .collect();
    Ok(Frame {
        time: state.time as f32,
        bodies,
        roll: state.roll,
        pitch: state.pitch,
        yaw: state.yaw,
        crop,
    })
}

/// Records a trial as it runs ([`TrialObserver`]); [`EpisodeRecorder::finish`] gives
/// the episode. A failure to read the simulator is kept and reported at the end.
#[derive(Debug)]
pub struct EpisodeRecorder {
    meta: EpisodeMeta,
    terrain: Heightmap,
    crop_size: usize,
    term_names: Vec<String>,
    frames: Vec<Frame>,
    steps: Vec<StepRecord>,
    error: Option<RecordError>,
}

impl EpisodeRecorder {
    /// A recorder for a trial on `terrain`; `meta`'s outcome fields are filled in by
    /// [`EpisodeRecorder::finish`].
    pub fn new(meta: EpisodeMeta, terrain: Heightmap) -> Self {
        Self {
            meta,
            terrain,
            crop_size: 0,
            term_names: Vec::new(),
            frames: Vec::new(),
            steps: Vec::new(),
            error: None,
        }
    }

    fn push_frame(&mut self, env: &RockCrawlEnv, crop: &[f32]) {
        if self.error.is_some() {
            return;
        }
        let sim = env.simulator();
        let made = sim
            .state()
            .map_err(RecordError::from)
            .and_then(|s| frame(sim, &s, crop.to_vec()));
        match made {
            Ok(f) => self.frames.push(f),
            Err(e) => self.error = Some(e),
        }
    }

    /// The episode, with the trial's outcome.
    pub fn finish(mut self, result: &TrialResult) -> Result<EpisodeRecord> {
        if let Some(e) = self.error {
            return Err(e);
        }
        if self.frames.is_empty() {
            return Err(RecordError::Empty);
        }
        self.meta.success = result.success;
        self.meta.episode_return = result.episode_return;
        self.meta.termination = match (&result.termination, &result.policy_error) {
            (_, Some(e)) => format!("policy_error: {e}"),
            (Some(vw_env::Termination::Fault(f)), None) => format!("fault: {f}"),
            (Some(t), None) => serde_json::to_value(t)?
                .as_str()
                .unwrap_or("unknown")
                .to_string(),
            (None, None) => "time_limit".into(),
        };
        Ok(EpisodeRecord {
            meta: self.meta,
            terrain: self.terrain,
            crop_size: self.crop_size,
            term_names: self.term_names,
            frames: self.frames,
            steps: self.steps,
        })
    }
}

impl TrialObserver for EpisodeRecorder {
    fn reset(&mut self, env: &RockCrawlEnv, obs: &Observation, info: &ResetInfo) {
        self.frames.clear();
        self.steps.clear();
        let t = info.task;
        self.meta.start = [t.start.x, t.start.y, t.start.yaw];
        self.meta.goal = Some(t.goal);
        self.meta.goal_radius = env.config().task.success_radius;
        self.meta.control_dt = env.config().sim.control_dt;
        self.meta.vehicle = VehicleShape::of(env.simulator());
        self.crop_size = env.config().crop.size;
        self.push_frame(env, &obs.crop);
    }

    fn step(&mut self, env: &RockCrawlEnv, action: Action, step: &Step) {
        let pairs = term_pairs(step);
        if self.term_names.is_empty() {
            self.term_names = pairs.iter().map(|(k, _)| k.clone()).collect();
        }
        self.steps.push(StepRecord {
            action,
            reward: step.reward,
            terms: pairs.into_iter().map(|(_, v)| v).collect(),
        });
        self.push_frame(env, &step.obs.crop);
    }
}

/// A recorder for `vw sim drive`: frames from the simulator, the commands as actions.
#[derive(Debug)]
pub struct DriveRecorder {
    record: EpisodeRecord,
}

impl DriveRecorder {
    /// Starts with the spawned state.
    pub fn new(meta: EpisodeMeta, sim: &Simulator, start: &VehicleState) -> Result<Self> {
        let meta = EpisodeMeta {
            vehicle: VehicleShape::of(sim),
            control_dt: sim.config().control_dt,
            ..meta
        };
        Ok(Self {
            record: EpisodeRecord {
                meta,
                terrain: sim.terrain().clone(),
                crop_size: 0,
                term_names: Vec::new(),
                frames: vec![frame(sim, start, Vec::new())?],
                steps: Vec::new(),
            },
        })
    }

    /// After one control step under `command` (`[speed m/s, steering rad]`).
    pub fn step(&mut self, sim: &Simulator, command: [f32; 2], state: &VehicleState) -> Result<()> {
        self.record.steps.push(StepRecord {
            action: command,
            reward: 0.0,
            terms: Vec::new(),
        });
        self.record.frames.push(frame(sim, state, Vec::new())?);
        Ok(())
    }

    /// The drive, ended as `termination` says.
    pub fn finish(mut self, termination: &str) -> EpisodeRecord {
        self.record.meta.termination = termination.to_string();
        self.record
    }
}
