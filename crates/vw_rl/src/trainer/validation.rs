//! Validation of the deterministic policy on fixed tasks, and keeping the best one.

use std::sync::Arc;

use burn::module::Module;

use super::Trainer;
use crate::checkpoint::save_checkpoint;
use crate::error::{Result, RlError};
use crate::state::Validation;

/// Directory of the best validated policy inside a run directory.
pub const BEST_DIR: &str = "best";

/// Directory, inside a run directory, of every validated policy when
/// `experimental.keep_each` is set: `validated/iter_<iteration, 4 digits>/`.
pub const VALIDATED_DIR: &str = "validated";

/// Where the policy validated after `iteration` iterations is kept (`keep_each`).
#[must_use]
pub fn validated_dir(run_dir: &std::path::Path, iteration: usize) -> std::path::PathBuf {
    run_dir
        .join(VALIDATED_DIR)
        .join(format!("iter_{iteration:04}"))
}

impl Trainer {
    /// Runs the deterministic policy on the validation tasks of every stage (the paper's
    /// reward) and, if it beats every earlier validation, exports it to `<run>/best/`;
    /// with `experimental.keep_each`, every validated policy also to `validated_dir`.
    pub fn validate(&mut self) -> Result<Validation> {
        let v = &self.config.validation;
        let stages: Vec<usize> = (1..=self.config.env.curriculum.len()).collect();
        let mut env = vw_env::EnvConfig {
            reward: vw_env::RewardConfig::default(),
            ..self.config.env.clone()
        };
        env.stage = 1;
        let eval = vw_eval::EvalConfig {
            stages,
            trials: v.trials.max(1),
            seed: v.seed,
            env,
            ..vw_eval::EvalConfig::default()
        };
        let net = self.model()?.valid();
        let agent = vw_policy::Agent::from_parts(
            self.features.clone(),
            net.clone(),
            self.config.ppo.norm_obs.then(|| self.state.obs_rms.clone()),
            &self.config.policy(),
            Some(self.config.warm_start.samples),
        );
        // The row is internal (only its numbers are kept); a run that is neither learner
        // still validates.
        let factory = vw_eval::LearnedPolicyFactory::new(Arc::new(agent), "candidate");
        let (report, _) = vw_eval::evaluate(&eval, &[&factory], &self.assets, &|| {})
            .map_err(|e| RlError::Training(format!("validation: {e}")))?;
        let stages = &report.approaches[0].stages;
        // A policy that cannot act is a bug to stop on, not a validation score.
        if let Some(msg) = stages
            .iter()
            .flat_map(|s| &s.trial_results)
            .find_map(|t| t.policy_error.as_deref())
        {
            return Err(RlError::Training(format!("validation: {msg}")));
        }
        let n: usize = stages.iter().map(|s| s.trials).sum();
        let validation = Validation {
            iteration: self.state.iteration,
            successes: stages.iter().map(|s| s.successes).collect(),
            mean_return: stages
                .iter()
                .map(|s| s.mean_return * s.trials as f32)
                .sum::<f32>()
                / n.max(1) as f32,
            mean_abs_roll_deg: stages.iter().map(|s| s.mean_abs_roll_deg).collect(),
            mean_abs_pitch_deg: stages.iter().map(|s| s.mean_abs_pitch_deg).collect(),
        };
        let better = self
            .state
            .validations
            .iter()
            .all(|old| validation.score() > old.score());
        self.state.validations.push(validation.clone());
        let mut targets = Vec::new();
        if better {
            self.state.best_iteration = Some(validation.iteration);
            targets.push(self.run_dir.join(BEST_DIR));
        }
        if self.config.experimental.keep_each {
            targets.push(validated_dir(&self.run_dir, validation.iteration));
        }
        if !targets.is_empty() {
            let mut state = self.state.clone();
            state.wall_s += self.started.elapsed().as_secs_f64();
            for dir in &targets {
                save_checkpoint(dir, &self.config, &net, None, &self.encoder_sum, &state)?;
            }
        }
        Ok(validation)
    }
}
