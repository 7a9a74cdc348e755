//! `vw reproduce`: the paper's pipeline in one command, from nothing to Table I.
//!
//! 1. stage terrains (heightmaps + previews) -> `<out>/terrain/`;
//! 2. the SWAE encoder: the bundled one, or pretrained afresh with `--pretrain-swae`
//!    -> `<out>/swae/`;
//! 3. PPO through the curriculum -> `<out>/train/` (checkpoints; `--resume` continues);
//! 4. evaluation on 4 stages x 25 trials of the trained learner (the paper's end-to-end
//!    `rl` by default), the other learner as bundled, optimistic_recovery (the residual's
//!    prior), and the paper's optimistic and naive planners -> `<out>/report.md`,
//!    `report.csv`, `report.json` (the shape `vw eval` writes), `trials.json`, `plots/`.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::Args;
use serde::Serialize;
use vw_eval::{EvalConfig, Naive, Optimistic, OptimisticRecovery, PolicyFactory};
use vw_policy::Learner;
use vw_rl::{TrainConfig, Trainer, find_checkpoint};

use crate::eval::{learned_factory, run_eval};
use crate::terrain::{RuggedSource, StagesArgs, stages};
use crate::train::{TrainArgs, config_from, train};

#[derive(Debug, Args)]
pub struct ReproduceArgs {
    /// Output directory.
    #[arg(long, default_value = "runs/reproduce")]
    out: PathBuf,
    /// Training config (TOML); default the documented defaults of `--learner`.
    #[arg(long, conflicts_with = "learner")]
    config: Option<PathBuf>,
    /// Without --config: which learner to train, rl (the paper's end-to-end learner, the
    /// default) or rl_residual.
    #[arg(long, value_parser = crate::train::parse_learner)]
    learner: Option<Learner>,
    /// Overrides the training seed.
    #[arg(long)]
    seed: Option<u64>,
    /// Overrides the training budget (environment steps).
    #[arg(long)]
    total_steps: Option<u64>,
    /// Curriculum: threshold (the paper's) or adaptive.
    #[arg(long)]
    curriculum: Option<String>,
    /// Pretrain a new SWAE encoder instead of reusing the bundled one (about 5 minutes).
    #[arg(long)]
    pretrain_swae: bool,
    /// Continue an interrupted run in --out (training resumes from its last checkpoint).
    #[arg(long)]
    resume: bool,
    /// Evaluation trials per stage.
    #[arg(long, default_value_t = 25)]
    trials: usize,
    /// Evaluation seed (distinct from the training seeds).
    #[arg(long, default_value_t = 2024)]
    eval_seed: u64,
}

/// Wall time of each phase, written to `<out>/timing.json`.
#[derive(Debug, Default, Serialize)]
struct Timing {
    terrain_s: f64,
    swae_s: f64,
    train_s: f64,
    eval_s: f64,
    total_s: f64,
}

pub fn run(args: &ReproduceArgs, assets: &Path) -> Result<()> {
    let start = Instant::now();
    let mut timing = Timing::default();
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let train_dir = args.out.join("train");
    if find_checkpoint(&train_dir).is_some() && !args.resume {
        bail!(
            "{} already holds a training run; continue it with --resume or choose another --out",
            train_dir.display()
        );
    }

    println!(
        "[1/4] stage terrains -> {}",
        args.out.join("terrain").display()
    );
    let t = Instant::now();
    stages(
        &StagesArgs {
            out: args.out.join("terrain"),
            seed: None,
            source: RuggedSource::RockField,
        },
        assets,
    )?;
    timing.terrain_s = t.elapsed().as_secs_f64();

    let train_args = TrainArgs {
        command: None,
        config: args.config.clone(),
        learner: args.learner,
        out: train_dir.clone(),
        resume: args.resume,
        seed: args.seed,
        total_steps: args.total_steps,
        curriculum: args.curriculum.clone(),
    };
    let mut config = config_from(&train_args)?;
    // Fail before training, not after it, on a run no report row can name.
    let learner = config.learner()?;
    let t = Instant::now();
    encoder_phase(args, &mut config, assets)?;
    timing.swae_s = t.elapsed().as_secs_f64();

    let t = Instant::now();
    train_phase(args, config, &train_dir, assets)?;
    timing.train_s = t.elapsed().as_secs_f64();

    let t = Instant::now();
    eval_phase(args, learner, &train_dir, assets)?;
    timing.eval_s = t.elapsed().as_secs_f64();
    timing.total_s = start.elapsed().as_secs_f64();
    std::fs::write(
        args.out.join("timing.json"),
        serde_json::to_string_pretty(&timing)?,
    )?;
    println!(
        "reproduced in {:.1} min (terrain {:.0} s, swae {:.0} s, training {:.0} s, evaluation {:.0} s)",
        timing.total_s / 60.0,
        timing.terrain_s,
        timing.swae_s,
        timing.train_s,
        timing.eval_s
    );
    Ok(())
}

/// Step 2: with `--pretrain-swae`, trains an encoder into `<out>/swae` (kept on
/// `--resume`) and points `config` at it; else the bundled one stays.
fn encoder_phase(args: &ReproduceArgs, config: &mut TrainConfig, assets: &Path) -> Result<()> {
    if !args.pretrain_swae {
        println!(
            "[2/4] reusing the bundled SWAE encoder ({}; --pretrain-swae trains a new one)",
            vw_swae::bundled_encoder_dir(assets).display()
        );
        return Ok(());
    }
    let swae_dir = args.out.join("swae");
    println!(
        "[2/4] pretraining the SWAE encoder -> {}",
        swae_dir.display()
    );
    if !(args.resume && swae_dir.join("weights.bpk").is_file()) {
        crate::swae::train_cmd(
            &crate::swae::TrainArgs {
                config: None,
                data: None,
                out: swae_dir.clone(),
                epochs: None,
                seed: None,
                quiet: false,
            },
            assets,
        )?;
    }
    config.encoder = Some(std::path::absolute(&swae_dir).unwrap_or(swae_dir));
    Ok(())
}

/// Step 3: PPO through the curriculum into `train_dir`, resumed when asked and possible.
fn train_phase(
    args: &ReproduceArgs,
    config: TrainConfig,
    train_dir: &Path,
    assets: &Path,
) -> Result<()> {
    println!(
        "[3/4] PPO, {} curriculum, {} steps -> {}",
        config.curriculum_name(),
        config.total_steps,
        train_dir.display()
    );
    let trainer = if args.resume && find_checkpoint(train_dir).is_some() {
        Trainer::resume(assets, train_dir)?
    } else {
        Trainer::new(config, assets, train_dir)?
    };
    train(trainer, train_dir)?;
    Ok(())
}

/// Step 4: Table I. The trained `learner` (its best validated policy, else the last
/// checkpoint), the other learner as bundled, and the three planners.
fn eval_phase(
    args: &ReproduceArgs,
    learner: Learner,
    train_dir: &Path,
    assets: &Path,
) -> Result<()> {
    let other = match learner {
        Learner::Rl => Learner::RlResidual,
        Learner::RlResidual => Learner::Rl,
    };
    println!(
        "[4/4] evaluation: {learner} (trained), {other} (bundled), optimistic_recovery, \
         optimistic, naive -> {}",
        args.out.display()
    );
    // The best validated policy (held-out tasks, never the evaluation's), else the last.
    let best = train_dir.join(vw_rl::BEST_DIR);
    let policy = if best.join(vw_rl::checkpoint::MANIFEST_FILE).is_file() {
        best
    } else {
        train_dir.join(vw_rl::CHECKPOINT_DIR)
    };
    println!("evaluating the policy in {}", policy.display());
    let trained = learned_factory(Some(&policy), assets, learner)?;
    let bundled = learned_factory(None, assets, other)?;
    let (rl, residual) = match learner {
        Learner::Rl => (&trained, &bundled),
        Learner::RlResidual => (&bundled, &trained),
    };
    let recovering = OptimisticRecovery::default();
    let optimistic = Optimistic::default();
    let naive = Naive::default();
    let approaches: [&dyn PolicyFactory; 5] = [rl, residual, &recovering, &optimistic, &naive];
    let eval = EvalConfig {
        stages: vec![1, 2, 3, 4],
        trials: args.trials,
        seed: args.eval_seed,
        env: vw_env::EnvConfig::default(),
        ..EvalConfig::default()
    };
    run_eval(&eval, &approaches, assets, &args.out)
}
