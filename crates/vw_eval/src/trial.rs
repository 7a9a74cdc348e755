//! One trial: one policy drives one seeded task to its end.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use vw_env::{Policy, ResetOptions, RockCrawlEnv, Task, Termination, sample_task};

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
    /// How it ended: a termination reason, or `None` for the time limit.
    pub termination: Option<Termination>,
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
    policy.reset();
    let mut path = vec![(info.position[0], info.position[1])];
    let (mut roll_sum, mut pitch_sum, mut steps, mut ret) = (0.0f64, 0.0f64, 0usize, 0.0f64);
    let mut rate_sum = 0.0f64;
    // Distance-weighted sums of |roll| and |pitch|, and the distance.
    let (mut roll_path, mut pitch_path, mut distance) = (0.0f64, 0.0f64, 0.0f64);
    loop {
        let action = policy.act(&obs);
        let step = env.step(action)?;
        steps += 1;
        let (roll, pitch) = (
            f64::from(step.info.roll.abs().to_degrees()),
            f64::from(step.info.pitch.abs().to_degrees()),
        );
        roll_sum += roll;
        pitch_sum += pitch;
        let (last_x, last_y) = path[path.len() - 1];
        let ds = f64::from((step.info.position[0] - last_x).hypot(step.info.position[1] - last_y));
        roll_path += roll * ds;
        pitch_path += pitch * ds;
        distance += ds;
        let [roll_rate, pitch_rate] = step.info.tilt_rate;
        rate_sum += f64::from(roll_rate.hypot(pitch_rate).to_degrees());
        ret += f64::from(step.reward);
        path.push((step.info.position[0], step.info.position[1]));
        if step.terminated || step.truncated {
            let path_mean = |sum: f64, time_sum: f64| {
                if distance > 1e-6 {
                    (sum / distance) as f32
                } else {
                    (time_sum / steps as f64) as f32
                }
            };
            return Ok(TrialResult {
                index,
                repeat,
                seed,
                task: info.task,
                success: step.info.success,
                termination: step.info.termination,
                time_s: step.info.time,
                mean_abs_roll_deg: (roll_sum / steps as f64) as f32,
                mean_abs_pitch_deg: (pitch_sum / steps as f64) as f32,
                path_mean_abs_roll_deg: path_mean(roll_path, roll_sum),
                path_mean_abs_pitch_deg: path_mean(pitch_path, pitch_sum),
                mean_tilt_rate_deg_s: (rate_sum / steps as f64) as f32,
                episode_return: ret as f32,
                path,
            });
        }
        obs = step.obs;
    }
}
