//! The evaluation: every approach, every stage, the same seeded trials.

use std::path::Path;

use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use vw_env::{EnvConfig, RockCrawlEnv};
use vw_terrain::Heightmap;

use crate::approach::PolicyFactory;
use crate::error::{EvalError, Result};
use crate::paper::{PaperCell, paper_cell};
use crate::trial::{TrialResult, run_trial};

/// What to evaluate. Defaults: the paper's protocol, 4 stages x 25 trials.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EvalConfig {
    /// Stages to run (1-based). Default `[1, 2, 3, 4]`.
    pub stages: Vec<usize>,
    /// Trials per stage. Default 25.
    pub trials: usize,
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
    /// Successful trials.
    pub successes: usize,
    /// Trials run.
    pub trials: usize,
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
    /// The paper's numbers for this approach and stage, if any.
    pub paper: Option<PaperCell>,
    /// Every trial.
    pub trial_results: Vec<TrialResult>,
}

impl StageResult {
    fn from_trials(approach: &str, stage: usize, trial_results: Vec<TrialResult>) -> Self {
        let n = trial_results.len().max(1) as f32;
        let successes: Vec<&TrialResult> = trial_results.iter().filter(|t| t.success).collect();
        let mean_time_s = (!successes.is_empty())
            .then(|| successes.iter().map(|t| t.time_s).sum::<f32>() / successes.len() as f32);
        Self {
            stage,
            successes: successes.len(),
            trials: trial_results.len(),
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
            paper: paper_cell(approach, stage),
            trial_results,
        }
    }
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
            let trials: Vec<TrialResult> = (0..config.trials)
                .into_par_iter()
                .map(|i| {
                    let mut env = RockCrawlEnv::with_terrain(env_cfg.clone(), &terrain)?;
                    let mut policy = approach.make();
                    let result =
                        run_trial(&mut env, policy.as_mut(), i, config.trial_seed(stage, i));
                    progress();
                    result
                })
                .collect::<Result<_>>()?;
            out.stages
                .push(StageResult::from_trials(&out.name, stage, trials));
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
