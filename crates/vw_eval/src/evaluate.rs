//! The evaluation: every approach, every stage, the same seeded trials.

use std::path::Path;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use vw_env::{EnvConfig, RockCrawlEnv};
use vw_terrain::Heightmap;

use crate::approach::PolicyFactory;
use crate::error::{EvalError, Result};
use crate::jitter::StartJitter;
use crate::paper::{PaperCell, paper_cell};
use crate::trial::{TrialObserver, TrialResult, run_observed};

/// What to evaluate. Defaults: the paper's protocol, 4 stages x 25 trials.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EvalConfig {
    /// Stages to run (1-based). Default `[1, 2, 3, 4]`.
    pub stages: Vec<usize>,
    /// Trials (tasks) per stage. Default 25.
    pub trials: usize,
    /// Runs of each task. Default 1, the paper's protocol. With more, each task's
    /// outcome becomes a success probability: repeat `r > 0` starts from the task's start
    /// moved by `start_jitter`.
    pub repeats: usize,
    /// How far a repeat may move the start. Default 1 cm and 1 deg.
    pub start_jitter: StartJitter,
    /// Base seed of the trials' tasks (distinct from any training seed). Default 2024.
    pub seed: u64,
    /// The environment (its `stage` is set per stage).
    pub env: EnvConfig,
}

impl Default for EvalConfig {
    fn default() -> Self {
        Self {
            stages: vec![1, 2, 3, 4],
            trials: 25,
            repeats: 1,
            start_jitter: StartJitter::default(),
            seed: 2024,
            env: EnvConfig::default(),
        }
    }
}

impl EvalConfig {
    /// The reset seed of trial `index` at `stage`: the same for every approach.
    pub fn trial_seed(&self, stage: usize, index: usize) -> u64 {
        self.seed
            .wrapping_mul(1_000_003)
            .wrapping_add((stage * 10_000 + index) as u64)
    }

    fn validate(&self) -> Result<()> {
        if self.trials == 0 {
            return Err(EvalError::InvalidConfig {
                field: "trials",
                reason: "must be > 0".into(),
            });
        }
        if self.repeats == 0 {
            return Err(EvalError::InvalidConfig {
                field: "repeats",
                reason: "must be > 0".into(),
            });
        }
        self.start_jitter.validate()?;
        if self.stages.is_empty() {
            return Err(EvalError::InvalidConfig {
                field: "stages",
                reason: "at least one stage".into(),
            });
        }
        Ok(())
    }
}

/// One approach on one stage: the paper's metrics and the trials behind them.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StageResult {
    /// 1-based stage.
    pub stage: usize,
    /// Successful runs.
    pub successes: usize,
    /// Runs: tasks x repeats.
    pub trials: usize,
    /// Tasks (distinct start/goal pairs).
    pub tasks: usize,
    /// Runs of each task.
    pub repeats: usize,
    /// Mean traversal time of the successful trials (s); `None` without success.
    pub mean_time_s: Option<f32>,
    /// Mean over trials of each trial's mean |roll| (deg).
    pub mean_abs_roll_deg: f32,
    /// Mean over trials of each trial's mean |pitch| (deg).
    pub mean_abs_pitch_deg: f32,
    /// Mean episode return.
    pub mean_return: f32,
    /// Trials ended by a physics fault (should be 0).
    pub faults: usize,
    /// Trials the policy could not finish because it failed to act (should be 0; the
    /// messages are in `trial_results`).
    pub policy_errors: usize,
    /// The paper's numbers for this approach and stage, if any.
    pub paper: Option<PaperCell>,
    /// Every run, ordered by task, then repeat.
    pub trial_results: Vec<TrialResult>,
}

/// Expected successes out of the stage's tasks and a 95 % interval for it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ExpectedSuccesses {
    /// Sum over tasks of the task's success fraction over its repeats.
    pub mean: f64,
    /// Lower end: normal approximation over tasks (the repeats of one task are not
    /// independent draws, so the tasks are the sampling unit).
    pub low: f64,
    /// Upper end.
    pub high: f64,
}

impl StageResult {
    /// Each task's success fraction over its repeats, by task index.
    pub fn task_success(&self) -> Vec<f64> {
        let mut wins = vec![0usize; self.tasks];
        let mut runs = vec![0usize; self.tasks];
        for t in &self.trial_results {
            if let (Some(w), Some(r)) = (wins.get_mut(t.index), runs.get_mut(t.index)) {
                *w += usize::from(t.success);
                *r += 1;
            }
        }
        wins.iter()
            .zip(&runs)
            .map(|(&w, &r)| w as f64 / r.max(1) as f64)
            .collect()
    }

    /// Expected successes out of `tasks`, with a 95 % interval over tasks.
    pub fn expected_successes(&self) -> ExpectedSuccesses {
        let p = self.task_success();
        let n = p.len().max(1) as f64;
        let (mean, half) = mean_with_interval(&p);
        ExpectedSuccesses {
            mean: mean * n,
            low: ((mean - half) * n).max(0.0),
            high: ((mean + half) * n).min(n),
        }
    }

    fn from_trials(
        approach: &str,
        stage: usize,
        tasks: usize,
        trial_results: Vec<TrialResult>,
    ) -> Self {
        let n = trial_results.len().max(1) as f32;
        let successes: Vec<&TrialResult> = trial_results.iter().filter(|t| t.success).collect();
        let mean_time_s = (!successes.is_empty())
            .then(|| successes.iter().map(|t| t.time_s).sum::<f32>() / successes.len() as f32);
        Self {
            stage,
            successes: successes.len(),
            trials: trial_results.len(),
            tasks,
            repeats: trial_results.len() / tasks.max(1),
            mean_time_s,
            mean_abs_roll_deg: trial_results
                .iter()
                .map(|t| t.mean_abs_roll_deg)
                .sum::<f32>()
                / n,
            mean_abs_pitch_deg: trial_results
                .iter()
                .map(|t| t.mean_abs_pitch_deg)
                .sum::<f32>()
                / n,
            mean_return: trial_results.iter().map(|t| t.episode_return).sum::<f32>() / n,
            faults: trial_results
                .iter()
                .filter(|t| matches!(t.termination, Some(vw_env::Termination::Fault(_))))
                .count(),
            policy_errors: trial_results
                .iter()
                .filter(|t| t.policy_error.is_some())
                .count(),
            paper: paper_cell(approach, stage),
            trial_results,
        }
    }
}

/// The mean of per-task values and the half-width of its 95 % normal interval, the
/// tasks being the sampling unit.
pub(crate) fn mean_with_interval(values: &[f64]) -> (f64, f64) {
    let n = values.len().max(1) as f64;
    let mean = values.iter().sum::<f64>() / n;
    let var = values.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
    (mean, 1.959_964 * (var / n).sqrt())
}

/// One approach across the stages.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ApproachResult {
    /// Approach name.
    pub name: String,
    /// One entry per evaluated stage.
    pub stages: Vec<StageResult>,
}

/// The whole evaluation.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EvalReport {
    /// What was run.
    pub config: EvalConfig,
    /// Results per approach.
    pub approaches: Vec<ApproachResult>,
    /// Wall time of the evaluation (s).
    pub wall_time_s: f64,
}

/// Runs every approach on every configured stage over the same seeded trials, in
/// parallel across trials. `progress` is called once per finished trial.
pub fn evaluate(
    config: &EvalConfig,
    approaches: &[&dyn PolicyFactory],
    assets: &Path,
    progress: &(dyn Fn() + Sync),
) -> Result<(EvalReport, Vec<(usize, Heightmap)>)> {
    evaluate_recorded(config, approaches, assets, progress, None)
}

/// Which run of the evaluation a trial is.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct TrialKey {
    /// Approach name.
    pub approach: String,
    /// 1-based stage.
    pub stage: usize,
    /// Task index within the stage.
    pub index: usize,
    /// Run of the task (0: the task as drawn).
    pub repeat: usize,
    /// The env's reset seed.
    pub seed: u64,
}

/// A trial's observer that also finishes the record once the trial is over.
pub trait TrialRecording: TrialObserver + Send {
    /// Called once with the trial's result; an error stops the evaluation.
    fn finish(
        self: Box<Self>,
        result: &TrialResult,
    ) -> std::result::Result<(), Box<dyn std::error::Error + Send + Sync>>;
}

/// Decides which trials are recorded and makes their recordings.
pub trait TrialRecorder: Sync {
    /// A recording for the trial `key` on `terrain`, or `None` to leave it unrecorded.
    fn start(&self, key: &TrialKey, terrain: &Heightmap) -> Option<Box<dyn TrialRecording + '_>>;
}

/// [`evaluate`], with the trials that `recorder` picks watched and recorded.
pub fn evaluate_recorded(
    config: &EvalConfig,
    approaches: &[&dyn PolicyFactory],
    assets: &Path,
    progress: &(dyn Fn() + Sync),
    recorder: Option<&dyn TrialRecorder>,
) -> Result<(EvalReport, Vec<(usize, Heightmap)>)> {
    config.validate()?;
    let started = std::time::Instant::now();
    let mut terrains = Vec::with_capacity(config.stages.len());
    let mut results: Vec<ApproachResult> = approaches
        .iter()
        .map(|a| ApproachResult {
            name: a.name(),
            stages: Vec::new(),
        })
        .collect();
    for &stage in &config.stages {
        let env_cfg = EnvConfig {
            stage,
            ..config.env.clone()
        };
        let terrain = env_cfg.build_terrain(assets)?;
        for (approach, out) in approaches.iter().zip(results.iter_mut()) {
            let trials: Vec<TrialResult> = (0..config.trials * config.repeats)
                .into_par_iter()
                .map(|run| {
                    let (i, repeat) = (run / config.repeats, run % config.repeats);
                    let mut env = RockCrawlEnv::with_terrain(env_cfg.clone(), &terrain)?;
                    let mut policy = approach.make();
                    let key = TrialKey {
                        approach: out.name.clone(),
                        stage,
                        index: i,
                        repeat,
                        seed: config.trial_seed(stage, i),
                    };
                    let mut recording = recorder.and_then(|r| r.start(&key, &terrain));
                    let result = run_observed(
                        &mut env,
                        policy.as_mut(),
                        i,
                        key.seed,
                        repeat,
                        &config.start_jitter,
                        recording
                            .as_deref_mut()
                            .map(|r| r as &mut dyn TrialObserver),
                    );
                    if let (Some(rec), Ok(r)) = (recording, &result) {
                        rec.finish(r)
                            .map_err(|e| EvalError::Record(e.to_string()))?;
                    }
                    progress();
                    result
                })
                .collect::<Result<_>>()?;
            out.stages.push(StageResult::from_trials(
                &out.name,
                stage,
                config.trials,
                trials,
            ));
        }
        terrains.push((stage, terrain));
    }
    let report = EvalReport {
        config: config.clone(),
        approaches: results,
        wall_time_s: started.elapsed().as_secs_f64(),
    };
    Ok((report, terrains))
}
