//! Shared fixtures: an end-to-end policy trained for two iterations through the real
//! trainer and checkpoint writer, and observations recorded from real episodes.

#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use vw_env::{EnvConfig, Observation, Policy, ResetOptions, RockCrawlEnv};
use vw_planners::{OptimisticConfig, OptimisticPlanner};
use vw_rl::{PpoConfig, TrainConfig, Trainer, ValidationConfig};

pub fn assets() -> PathBuf {
    vw_terrain::asset_dir()
}

/// 2 iterations of 2 envs x 16 steps, no prior (the paper's end-to-end learner).
pub fn tiny_config(tilt_input: bool) -> TrainConfig {
    TrainConfig {
        seed: 11,
        total_steps: 64,
        checkpoint_every: 2,
        ppo: PpoConfig {
            num_envs: 2,
            num_steps: 16,
            num_minibatches: 2,
            update_epochs: 2,
            action_prior: vw_policy::ActionPrior::None,
            prior_input: false,
            ..PpoConfig::default()
        },
        experimental: vw_rl::ExperimentalConfig {
            tilt_input,
            ..Default::default()
        },
        validation: ValidationConfig {
            every: 0,
            ..ValidationConfig::default()
        },
        ..TrainConfig::default()
    }
}

/// Trains `config` into a fresh directory under `root` and returns its checkpoint.
pub fn train(config: TrainConfig, root: &Path) -> PathBuf {
    let run = root.join(format!("run-tilt{}", config.experimental.tilt_input));
    let mut trainer = Trainer::new(config, &assets(), &run).unwrap();
    trainer.run(&mut |_| Ok(())).unwrap();
    trainer.save().unwrap();
    vw_rl::find_checkpoint(&run).unwrap()
}

/// The end-to-end fixture policy (trained once per test binary).
pub fn policy() -> &'static Path {
    static DIR: OnceLock<(tempfile::TempDir, PathBuf)> = OnceLock::new();
    let (_, dir) = DIR.get_or_init(|| {
        let root = tempfile::tempdir().unwrap();
        let dir = train(tiny_config(false), root.path());
        (root, dir)
    });
    dir
}

/// Copies a policy directory's files into `to`.
pub fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap() {
        let entry = entry.unwrap();
        if entry.file_type().unwrap().is_file() {
            std::fs::copy(entry.path(), to.join(entry.file_name())).unwrap();
        }
    }
}

/// `per_stage` observations from each of the four stages: the optimistic planner drives
/// episodes (tasks from seeds 0, 1, ...) and every `every`-th observation is kept.
pub fn recorded_observations(per_stage: usize, every: usize) -> Vec<Observation> {
    let mut out = Vec::with_capacity(4 * per_stage);
    for stage in 1..=4 {
        let mut env = RockCrawlEnv::new(EnvConfig::stage(stage), &assets()).unwrap();
        let mut planner = OptimisticPlanner::new(OptimisticConfig::default());
        let mut kept = 0;
        let mut seed = 0;
        while kept < per_stage {
            let (mut obs, _) = env.reset(Some(seed), ResetOptions::default()).unwrap();
            planner.reset();
            seed += 1;
            for step in 0.. {
                if step % every == 0 && kept < per_stage {
                    out.push(obs.clone());
                    kept += 1;
                }
                let s = env.step(planner.act(&obs).unwrap()).unwrap();
                obs = s.obs;
                if s.terminated || s.truncated {
                    break;
                }
            }
        }
    }
    out
}
