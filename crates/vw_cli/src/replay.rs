//! `vw replay`: one trial of an evaluation driven again and recorded, as a rerun
//! recording (`.rrd`) and/or an animated GIF. Trials are deterministic, so the replay
//! is the trial; with `--eval DIR` it is checked against that evaluation's
//! `trials.json`.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Args;
use vw_env::{EnvConfig, RockCrawlEnv};
use vw_eval::{
    EvalConfig, Naive, Optimistic, OptimisticRecovery, PolicyFactory, StartJitter, TrialKey,
    run_observed,
};
use vw_policy::Learner;
use vw_record::{EpisodeRecorder, trial_meta, trial_stem};

use crate::record::{Outputs, write_outputs};

#[derive(Debug, Args)]
pub struct ReplayArgs {
    /// The approach: optimistic, naive, optimistic_recovery, rl or rl_residual.
    #[arg(long, default_value = "rl")]
    approach: String,
    /// Stage (1-4).
    #[arg(long, default_value_t = 4)]
    stage: usize,
    /// Trial (task) index within the stage, from 0.
    #[arg(long, default_value_t = 0)]
    trial: usize,
    /// Run of the task (0: the task as drawn; see `vw eval --repeats`).
    #[arg(long, default_value_t = 0)]
    repeat: usize,
    /// Largest start shift (m) and heading turn (deg) of a repeat, as in `vw eval`.
    #[arg(long, default_value_t = StartJitter::default(), value_parser = crate::eval::parse_start_jitter, allow_hyphen_values = true)]
    start_jitter: StartJitter,
    /// Base seed of the evaluation's tasks (`vw eval --seed`).
    #[arg(long, default_value_t = 2024)]
    seed: u64,
    /// An evaluation's output directory: the replay must match its `trials.json`.
    #[arg(long)]
    eval: Option<PathBuf>,
    /// Output directory for `stage<k>_<approach>_<trial>.rrd` / `.gif`.
    #[arg(long, default_value = "runs/replay")]
    out: PathBuf,
    /// Also write an animated top-down replay (GIF).
    #[arg(long)]
    gif: bool,
    /// Only the GIF: no rerun recording (which needs Python with rerun-sdk).
    #[arg(long, requires = "gif")]
    no_rrd: bool,
    /// Every N-th control step a GIF frame.
    #[arg(long, default_value_t = 1)]
    gif_stride: usize,
    /// Keep the episode file (`.vwep`) the recording is made from.
    #[arg(long)]
    keep_episode: bool,
    /// Environment config (TOML); default the paper's.
    #[arg(long)]
    env_config: Option<PathBuf>,
    /// Baseline parameters (TOML), as `vw eval --planner-config`.
    #[arg(long)]
    planner_config: Option<PathBuf>,
    /// The policy `rl` means (default the bundled one).
    #[arg(long)]
    policy: Option<PathBuf>,
    /// The policy `rl_residual` means (default the bundled one).
    #[arg(long)]
    residual_policy: Option<PathBuf>,
}

/// A fresh-policy factory for `name`.
fn factory(args: &ReplayArgs, assets: &Path) -> Result<Box<dyn PolicyFactory>> {
    let planners = crate::eval::load_planners(args.planner_config.as_deref())?;
    Ok(match args.approach.trim() {
        "optimistic" => Box::new(Optimistic(planners.optimistic)),
        "naive" => Box::new(Naive(planners.naive)),
        "optimistic_recovery" => {
            Box::new(OptimisticRecovery(planners.optimistic, planners.recovery))
        }
        "rl" => Box::new(crate::eval::learned_factory(
            args.policy.as_deref(),
            assets,
            Learner::Rl,
        )?),
        "rl_residual" => Box::new(crate::eval::learned_factory(
            args.residual_policy.as_deref(),
            assets,
            Learner::RlResidual,
        )?),
        other => bail!(
            "unknown approach `{other}`: use optimistic, naive, optimistic_recovery, rl or \
             rl_residual"
        ),
    })
}

/// The chassis path of this trial as `<dir>/trials.json` recorded it.
fn recorded_path(dir: &Path, key: &TrialKey) -> Result<Vec<(f32, f32)>> {
    let path = dir.join("trials.json");
    let text =
        std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    let approaches: serde_json::Value =
        serde_json::from_str(&text).with_context(|| format!("parsing {}", path.display()))?;
    let found = approaches
        .as_array()
        .into_iter()
        .flatten()
        .filter(|a| a["name"] == key.approach.as_str())
        .flat_map(|a| a["stages"].as_array().into_iter().flatten())
        .filter(|s| s["stage"] == key.stage)
        .flat_map(|s| s["trial_results"].as_array().into_iter().flatten())
        .find(|t| t["index"] == key.index && t["repeat"] == key.repeat)
        .with_context(|| {
            format!(
                "{} has no trial {} (repeat {}) of `{}` at stage {}",
                path.display(),
                key.index,
                key.repeat,
                key.approach,
                key.stage
            )
        })?;
    let path_xy: Vec<(f32, f32)> = serde_json::from_value(found["path"].clone())
        .with_context(|| format!("reading the path of the trial in {}", path.display()))?;
    let seed = found["seed"].as_u64().unwrap_or(u64::MAX);
    if seed != key.seed {
        bail!(
            "{} ran trial {} with seed {seed}, this replay with {} (pass that evaluation's --seed)",
            path.display(),
            key.index,
            key.seed
        );
    }
    Ok(path_xy)
}

pub fn run(args: &ReplayArgs, assets: &Path) -> Result<()> {
    let approach = factory(args, assets)?;
    let env_cfg = EnvConfig {
        stage: args.stage,
        ..crate::eval::load_env_config(args.env_config.as_deref())?
    };
    let eval = EvalConfig {
        seed: args.seed,
        ..EvalConfig::default()
    };
    let key = TrialKey {
        approach: approach.name(),
        stage: args.stage,
        index: args.trial,
        repeat: args.repeat,
        seed: eval.trial_seed(args.stage, args.trial),
    };
    args.start_jitter.validate()?;
    let terrain = env_cfg.build_terrain(assets)?;
    let mut env = RockCrawlEnv::with_terrain(env_cfg, &terrain)?;
    let mut recorder = EpisodeRecorder::new(trial_meta(&key), terrain);
    let mut policy = approach.make();
    let result = run_observed(
        &mut env,
        policy.as_mut(),
        key.index,
        key.seed,
        key.repeat,
        &args.start_jitter,
        Some(&mut recorder),
    )?;
    if let Some(dir) = &args.eval {
        let recorded = recorded_path(dir, &key)?;
        let same = recorded.len() == result.path.len()
            && recorded
                .iter()
                .zip(&result.path)
                .all(|(a, b)| (a.0 - b.0).abs() <= 1e-5 && (a.1 - b.1).abs() <= 1e-5);
        if !same {
            bail!(
                "the replay of trial {} drove another path than {} recorded ({} vs {} steps): \
                 pass the evaluation's --env-config, --planner-config and policies",
                key.index,
                dir.display(),
                result.path.len(),
                recorded.len()
            );
        }
    }
    let record = recorder.finish(&result)?;
    let outputs = Outputs {
        rrd: !args.no_rrd,
        gif: args.gif,
        gif_stride: args.gif_stride,
        keep_episode: args.keep_episode,
    };
    let files = write_outputs(&record, &args.out, &trial_stem(&key), &outputs)?;
    println!(
        "trial {} of `{}` at stage {}: {} after {:.1} s ({} steps)",
        key.index,
        key.approach,
        key.stage,
        record.meta.termination,
        result.time_s,
        record.steps.len()
    );
    for f in files {
        let size = std::fs::metadata(&f).map_or(0, |m| m.len());
        println!("wrote {} ({:.1} MB)", f.display(), size as f64 / 1e6);
    }
    Ok(())
}
