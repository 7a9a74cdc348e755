//! One trial: one policy drives one seeded task to its end.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use vw_env::{
    Action, Observation, Policy, ResetInfo, ResetOptions, RockCrawlEnv, Step, Task, Termination,
    sample_task,
};

use crate::error::Result;
use crate::jitter::StartJitter;

/// How one trial went.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrialResult {
    /// Index of the trial (its task) within its stage.
    pub index: usize,
    /// Which run of the task this is (0: the task as drawn; see `StartJitter`).
    pub repeat: usize,
    /// Seed the env was reset with (the same for every approach).
    pub seed: u64,
    /// Start and goal.
    pub task: Task,
    /// Reached the goal.
    pub success: bool,
    /// How it ended: a termination reason, or `None` for the time limit (or a policy
    /// error).
    pub termination: Option<Termination>,
    /// The policy could not act (its message and causes): the trial stopped there, a
    /// failure that is the policy's, not the vehicle's.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub policy_error: Option<String>,
    /// Episode time at the end (s): the traversal time when successful.
    pub time_s: f32,
    /// Mean |roll| over the trial's control steps (deg).
    pub mean_abs_roll_deg: f32,
    /// Mean |pitch| over the trial's control steps (deg).
    pub mean_abs_pitch_deg: f32,
    /// Mean |roll| over the path, each control step weighted by the planar distance it
    /// covered (deg): the ground crossed, whatever the pace (the time mean above counts a
    /// slow step over a rock as much as a fast one). The time mean when the vehicle did
    /// not move.
    pub path_mean_abs_roll_deg: f32,
    /// Mean |pitch| over the path, weighted as `path_mean_abs_roll_deg` (deg).
    pub path_mean_abs_pitch_deg: f32,
    /// Mean rate at which the chassis tilts, `sqrt(roll_rate^2 + pitch_rate^2)` from the
    /// change of roll and pitch over each control step (deg/s): how much it rocks.
    pub mean_tilt_rate_deg_s: f32,
    /// Sum of rewards.
    pub episode_return: f32,
    /// Chassis `(x, y)` after the reset and after every control step.
    pub path: Vec<(f32, f32)>,
}

/// Watches a trial as it runs (recordings): the reset, then every control step. It sees
/// the environment after each, so it can read the simulator's bodies.
pub trait TrialObserver {
    /// After the reset: the first observation and the task.
    fn reset(&mut self, env: &RockCrawlEnv, obs: &Observation, info: &ResetInfo);
    /// After each control step: the action the policy chose and what came of it.
    fn step(&mut self, env: &RockCrawlEnv, action: Action, step: &Step);
}

/// Runs `policy` on `env` from `reset(seed)` until the episode terminates or truncates.
pub fn run_trial(
    env: &mut RockCrawlEnv,
    policy: &mut dyn Policy,
    index: usize,
    seed: u64,
) -> Result<TrialResult> {
    run_repeat(env, policy, index, seed, 0, &StartJitter::default())
}

/// Runs repeat `repeat` of trial `index`: the task `reset(seed)` draws, its start moved
/// by `jitter` (not at all for repeat 0).
pub fn run_repeat(
    env: &mut RockCrawlEnv,
    policy: &mut dyn Policy,
    index: usize,
    seed: u64,
    repeat: usize,
    jitter: &StartJitter,
) -> Result<TrialResult> {
    run_observed(env, policy, index, seed, repeat, jitter, None)
}

/// [`run_repeat`], with `observer` (if any) told of the reset and of every step.
pub fn run_observed(
    env: &mut RockCrawlEnv,
    policy: &mut dyn Policy,
    index: usize,
    seed: u64,
    repeat: usize,
    jitter: &StartJitter,
    mut observer: Option<&mut dyn TrialObserver>,
) -> Result<TrialResult> {
    let options = if repeat == 0 {
        ResetOptions::default()
    } else {
        // The draw `reset(seed)` makes, without spawning the vehicle for it.
        let drawn = sample_task(
            env.terrain(),
            &env.config().task,
            &mut ChaCha8Rng::seed_from_u64(seed),
        )?;
        ResetOptions {
            task: Some(jitter.apply(drawn, seed, repeat)),
        }
    };
    let (mut obs, info) = env.reset(Some(seed), options)?;
    if let Some(o) = observer.as_deref_mut() {
        o.reset(env, &obs, &info);
    }
    policy.reset();
    let mut sums = Sums::new((info.position[0], info.position[1]));
    loop {
        let action = match policy.act(&obs) {
            Ok(a) => a,
            Err(e) => {
                let end = TrialEnd {
                    success: false,
                    termination: None,
                    policy_error: Some(e.chain()),
                    time_s: sums.time_s,
                };
                return Ok(sums.finish(index, repeat, seed, info.task, end));
            }
        };
        let step = env.step(action)?;
        if let Some(o) = observer.as_deref_mut() {
            o.step(env, action, &step);
        }
        sums.add(&step);
        if step.terminated || step.truncated {
            let end = TrialEnd {
                success: step.info.success,
                termination: step.info.termination,
                policy_error: None,
                time_s: step.info.time,
            };
            return Ok(sums.finish(index, repeat, seed, info.task, end));
        }
        obs = step.obs;
    }
}

/// How a trial ended.
struct TrialEnd {
    success: bool,
    termination: Option<Termination>,
    policy_error: Option<String>,
    time_s: f32,
}

/// Running sums over a trial's control steps.
struct Sums {
    steps: usize,
    roll: f64,
    pitch: f64,
    rate: f64,
    ret: f64,
    /// Distance-weighted sums of |roll| and |pitch| (deg m), and the distance (m).
    roll_path: f64,
    pitch_path: f64,
    distance: f64,
    time_s: f32,
    path: Vec<(f32, f32)>,
}

impl Sums {
    fn new(start: (f32, f32)) -> Self {
        Self {
            steps: 0,
            roll: 0.0,
            pitch: 0.0,
            rate: 0.0,
            ret: 0.0,
            roll_path: 0.0,
            pitch_path: 0.0,
            distance: 0.0,
            time_s: 0.0,
            path: vec![start],
        }
    }

    fn add(&mut self, step: &Step) {
        self.steps += 1;
        let (roll, pitch) = (
            f64::from(step.info.roll.abs().to_degrees()),
            f64::from(step.info.pitch.abs().to_degrees()),
        );
        self.roll += roll;
        self.pitch += pitch;
        let (last_x, last_y) = self.path[self.path.len() - 1];
        let ds = f64::from((step.info.position[0] - last_x).hypot(step.info.position[1] - last_y));
        self.roll_path += roll * ds;
        self.pitch_path += pitch * ds;
        self.distance += ds;
        let [roll_rate, pitch_rate] = step.info.tilt_rate;
        self.rate += f64::from(roll_rate.hypot(pitch_rate).to_degrees());
        self.ret += f64::from(step.reward);
        self.time_s = step.info.time;
        self.path
            .push((step.info.position[0], step.info.position[1]));
    }

    /// The trial's record; means over no steps (a policy that failed on its first
    /// observation) are 0.
    fn finish(
        self,
        index: usize,
        repeat: usize,
        seed: u64,
        task: Task,
        end: TrialEnd,
    ) -> TrialResult {
        let steps = self.steps.max(1) as f64;
        let path_mean = |sum: f64, time_sum: f64| {
            if self.distance > 1e-6 {
                (sum / self.distance) as f32
            } else {
                (time_sum / steps) as f32
            }
        };
        TrialResult {
            index,
            repeat,
            seed,
            task,
            success: end.success,
            termination: end.termination,
            policy_error: end.policy_error,
            time_s: end.time_s,
            mean_abs_roll_deg: (self.roll / steps) as f32,
            mean_abs_pitch_deg: (self.pitch / steps) as f32,
            path_mean_abs_roll_deg: path_mean(self.roll_path, self.roll),
            path_mean_abs_pitch_deg: path_mean(self.pitch_path, self.pitch),
            mean_tilt_rate_deg_s: (self.rate / steps) as f32,
            episode_return: self.ret as f32,
            path: self.path,
        }
    }
}
