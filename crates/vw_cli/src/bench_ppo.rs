//! `vw bench ppo`: PPO update throughput, policy decision latency, and training steps/s.

use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result};
use clap::Args;
use serde::Serialize;
use vw_env::{EnvConfig, ResetOptions, RockCrawlEnv};
use vw_policy::{Agent, bundled_policy_dir};
use vw_rl::{TrainConfig, Trainer};
use vw_terrain::{CropSampler, Pose2};

#[derive(Debug, Args)]
pub struct PpoBenchArgs {
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
    /// Training iterations to time (default config, 16 envs x 128 steps each).
    #[arg(long, default_value_t = 4)]
    iterations: usize,
    /// Policy decisions to time.
    #[arg(long, default_value_t = 300)]
    decisions: usize,
}

#[derive(Debug, Serialize)]
struct PpoBench {
    iterations: usize,
    batch: usize,
    update_epochs: usize,
    /// Median over iterations of rollout env steps per second (all cores).
    rollout_steps_per_s: f64,
    /// Median samples per second through the optimiser (minibatch rows actually run /
    /// update time; the KL target can stop an update before `update_epochs`).
    update_samples_per_s: f64,
    /// Median epochs' worth of samples an update ran (`update_epochs` without a stop).
    update_epochs_run: f64,
    /// Median training env steps per second, rollout + update.
    train_steps_per_s: f64,
    /// Median share of an iteration spent in the update.
    update_fraction: f64,
    /// Median crop sampling time, one observation, one core (us).
    decision_crop_us: f64,
    /// Median encoder + MLP time for one observation, one core (us).
    decision_policy_us: f64,
    /// Their sum (us).
    decision_total_us: f64,
    /// Which policy was timed.
    policy: String,
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        f64::NAN
    } else {
        v[v.len() / 2]
    }
}

pub fn run(args: &PpoBenchArgs, assets: &Path) -> Result<()> {
    let dir = tempfile_dir()?;
    let mut config = TrainConfig::default();
    config.warm_start.samples = 0;
    let batch = config.ppo.batch_size();
    config.total_steps = (batch * args.iterations.max(1)) as u64;
    config.checkpoint_every = args.iterations.max(1);
    let epochs = config.ppo.update_epochs;
    let mut trainer = Trainer::new(config, assets, &dir)?;
    let (mut rollout, mut update, mut total, mut frac) = (vec![], vec![], vec![], vec![]);
    let mut epochs_run = vec![];
    for _ in 0..args.iterations.max(1) {
        let r = trainer.iterate()?;
        rollout.push(batch as f64 / r.rollout_s);
        update.push(r.update_samples as f64 / r.update_s);
        epochs_run.push(r.update_samples as f64 / batch as f64);
        total.push(batch as f64 / (r.rollout_s + r.update_s));
        frac.push(r.update_s / (r.rollout_s + r.update_s));
    }
    trainer.save()?;

    // Decision latency on one core: the bundled policy if there is one, else the
    // just-trained network (same architecture, same cost).
    let bundled = bundled_policy_dir(assets);
    let (policy_dir, policy) = if bundled.join(vw_rl::checkpoint::MANIFEST_FILE).is_file() {
        (bundled, "bundled".to_string())
    } else {
        (
            dir.join(vw_rl::CHECKPOINT_DIR),
            "untrained (no bundled policy)".to_string(),
        )
    };
    let agent = Agent::load(&policy_dir, assets)?;
    let env_config = EnvConfig::stage(4);
    let mut env = RockCrawlEnv::new(env_config.clone(), assets)?;
    let (obs, _) = env.reset(Some(1), ResetOptions::default())?;
    let sampler = CropSampler::new(env_config.crop)?;
    let terrain = env.terrain().clone();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .context("building a one-thread pool")?;
    let (crop_us, policy_us) = pool.install(|| -> Result<(f64, f64)> {
        let mut crop_t = Vec::with_capacity(args.decisions);
        let mut pol_t = Vec::with_capacity(args.decisions);
        let mut priors = agent.prior_bank(1);
        let mut buf = vec![0.0f32; sampler.len()];
        for k in 0..args.decisions.max(1) {
            let pose = Pose2 {
                x: 0.01 * (k % 50) as f32 - 0.25,
                y: 0.0,
                yaw: 0.1 * k as f32,
            };
            let t = Instant::now();
            sampler.sample_into(&terrain, pose, 0.0, &mut buf)?;
            crop_t.push(t.elapsed().as_secs_f64() * 1e6);
            let t = Instant::now();
            let a = agent.act_batch(std::slice::from_ref(&obs), &mut priors)?;
            pol_t.push(t.elapsed().as_secs_f64() * 1e6);
            std::hint::black_box(a);
        }
        Ok((median(&mut crop_t), median(&mut pol_t)))
    })?;
    let _ = std::fs::remove_dir_all(&dir);
    let b = PpoBench {
        iterations: args.iterations.max(1),
        batch,
        update_epochs: epochs,
        rollout_steps_per_s: median(&mut rollout),
        update_samples_per_s: median(&mut update),
        update_epochs_run: median(&mut epochs_run),
        train_steps_per_s: median(&mut total),
        update_fraction: median(&mut frac),
        decision_crop_us: crop_us,
        decision_policy_us: policy_us,
        decision_total_us: crop_us + policy_us,
        policy,
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&b)?);
    } else {
        println!(
            "PPO, default config ({} iterations of {} samples, {} epochs):",
            b.iterations, b.batch, b.update_epochs
        );
        println!(
            "  rollout            {:>9.0} env steps/s (all cores)",
            b.rollout_steps_per_s
        );
        println!(
            "  update             {:>9.0} samples/s through the optimiser ({:.1} of {} epochs run)",
            b.update_samples_per_s, b.update_epochs_run, b.update_epochs
        );
        println!(
            "  training overall   {:>9.0} env steps/s",
            b.train_steps_per_s
        );
        println!(
            "  update share       {:>9.1} % of an iteration",
            b.update_fraction * 100.0
        );
        println!(
            "decision, one observation, one core ({} policy): crop {:.1} us + encoder/MLP {:.1} us = {:.1} us",
            b.policy, b.decision_crop_us, b.decision_policy_us, b.decision_total_us
        );
    }
    Ok(())
}

fn tempfile_dir() -> Result<std::path::PathBuf> {
    let dir = std::env::temp_dir().join(format!("vw-bench-ppo-{}", std::process::id()));
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    Ok(dir)
}
