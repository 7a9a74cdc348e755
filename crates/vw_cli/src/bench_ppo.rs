//! `vw bench ppo`: PPO update throughput, policy decision latency, and training steps/s.

use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result};
use clap::Args;
use serde::Serialize;
use vw_env::{EnvConfig, Observation, ResetOptions, RockCrawlEnv};
use vw_policy::{Agent, Learner};
use vw_rl::{TrainConfig, Trainer};
use vw_terrain::{CropSampler, Pose2};

use crate::bench_clock::median;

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
    /// Simulator profile of the timed training, beside the old reference model:
    /// converged (the default), reference, fast or gold.
    #[arg(long, default_value = "converged")]
    profile: vw_sim::SimProfile,
}

#[derive(Debug, Serialize)]
struct PpoBench {
    iterations: usize,
    batch: usize,
    update_epochs: usize,
    /// Median over iterations of rollout env steps per second (all cores; env, encoder
    /// and policy).
    rollout_steps_per_s: f64,
    /// The same with the reference simulator (`sim.profile = "reference"`) and the
    /// encoder on its burn reference path, same run.
    reference_rollout_steps_per_s: f64,
    /// `rollout_steps_per_s / reference_rollout_steps_per_s`.
    rollout_speedup: f64,
    /// Median samples per second through the optimiser (minibatch rows actually run /
    /// update time; the KL target can stop an update before `update_epochs`).
    update_samples_per_s: f64,
    /// Median epochs' worth of samples an update ran (`update_epochs` without a stop).
    update_epochs_run: f64,
    /// Median training env steps per second, rollout + update.
    train_steps_per_s: f64,
    /// Median share of an iteration spent in the update.
    update_fraction: f64,
    /// Median crop sampling time of one decision, one core (us).
    decision_crop_us: f64,
    /// Median encoder + MLP (+ prior) time of one decision, one core (us).
    decision_policy_us: f64,
    /// Median time of the whole decision, state -> crop -> observation -> encoder ->
    /// actor, on the states of a real stage-4 episode, one core (us).
    decision_total_us: f64,
    /// Which policy was timed.
    policy: String,
    /// Every training figure of the reference run.
    reference: TrainTiming,
}

/// The agent drives a stage-4 episode; its vehicle states are then turned into
/// decisions again on one core, each timed as the robot would run it: the crop from the
/// state, the observation, then the encoder and the actor. Medians (us) of the crop, the
/// rest, and the whole decision.
fn decision_latency(agent: &Agent, assets: &Path, decisions: usize) -> Result<(f64, f64, f64)> {
    let env_config = EnvConfig::stage(4);
    let mut env = RockCrawlEnv::new(env_config.clone(), assets)?;
    let mut states = Vec::new();
    let mut priors = agent.prior_bank(1);
    let mut seed = 1;
    let (mut obs, _) = env.reset(Some(seed), ResetOptions::default())?;
    while states.len() < decisions.max(1) {
        let goal = env.task().map_or([0.0, 0.0], |t| t.goal);
        states.push((env.simulator().state()?, goal));
        let a = agent.act_batch(std::slice::from_ref(&obs), &mut priors)?;
        let step = env.step(a[0])?;
        obs = if step.terminated || step.truncated {
            seed += 1;
            priors.reset_all();
            env.reset(Some(seed), ResetOptions::default())?.0
        } else {
            step.obs
        };
    }
    let sampler = CropSampler::new(env_config.crop)?;
    let terrain = env.terrain().clone();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .context("building a one-thread pool")?;
    pool.install(|| {
        let (mut crop_t, mut pol_t, mut total_t) = (vec![], vec![], vec![]);
        let mut priors = agent.prior_bank(1);
        for (state, goal) in &states {
            let t0 = Instant::now();
            let [x, y, _] = state.position;
            let mut crop = vec![0.0f32; sampler.len()];
            let ground = terrain.height_at_clamped(x, y);
            sampler.sample_into(&terrain, Pose2::new(x, y, state.yaw), ground, &mut crop)?;
            let bearing = (goal[1] - y).atan2(goal[0] - x);
            let obs = Observation {
                heading_error: vw_env::wrap_angle(bearing - state.yaw),
                speed: state.speed,
                roll: state.roll,
                pitch: state.pitch,
                crop,
            };
            let t1 = Instant::now();
            let a = agent.act_batch(std::slice::from_ref(&obs), &mut priors)?;
            let t2 = Instant::now();
            std::hint::black_box(a);
            crop_t.push((t1 - t0).as_secs_f64() * 1e6);
            pol_t.push((t2 - t1).as_secs_f64() * 1e6);
            total_t.push((t2 - t0).as_secs_f64() * 1e6);
        }
        Ok((
            median(&mut crop_t),
            median(&mut pol_t),
            median(&mut total_t),
        ))
    })
}

/// Medians of timed training iterations.
#[derive(Debug, Serialize)]
struct TrainTiming {
    rollout_steps_per_s: f64,
    update_samples_per_s: f64,
    update_epochs_run: f64,
    train_steps_per_s: f64,
    update_fraction: f64,
}

/// Times `iterations` PPO iterations of `config` in a fresh run directory under `dir`,
/// the encoder on its burn reference path with `reference_encoder`.
fn time_training(
    mut config: TrainConfig,
    iterations: usize,
    assets: &Path,
    dir: &Path,
    reference_encoder: bool,
) -> Result<TrainTiming> {
    config.warm_start.samples = 0;
    let batch = config.ppo.batch_size();
    config.total_steps = (batch * iterations) as u64;
    config.checkpoint_every = iterations;
    let mut trainer = Trainer::new(config, assets, dir)?;
    trainer.encoder().use_reference_path(reference_encoder);
    let (mut rollout, mut update, mut total, mut frac) = (vec![], vec![], vec![], vec![]);
    let mut epochs_run = vec![];
    for _ in 0..iterations {
        let r = trainer.iterate()?;
        rollout.push(batch as f64 / r.rollout_s);
        update.push(r.update_samples as f64 / r.update_s);
        epochs_run.push(r.update_samples as f64 / batch as f64);
        total.push(batch as f64 / (r.rollout_s + r.update_s));
        frac.push(r.update_s / (r.rollout_s + r.update_s));
    }
    trainer.save()?;
    Ok(TrainTiming {
        rollout_steps_per_s: median(&mut rollout),
        update_samples_per_s: median(&mut update),
        update_epochs_run: median(&mut epochs_run),
        train_steps_per_s: median(&mut total),
        update_fraction: median(&mut frac),
    })
}

pub fn run(args: &PpoBenchArgs, assets: &Path) -> Result<()> {
    let dir = tempfile_dir()?;
    let iterations = args.iterations.max(1);
    let mut config = TrainConfig::default();
    config.env.sim = vw_sim::SimConfig::profile(args.profile);
    let batch = config.ppo.batch_size();
    let epochs = config.ppo.update_epochs;
    let mut reference_config = config.clone();
    reference_config.env.sim = vw_sim::SimConfig::reference();
    let timing = time_training(config, iterations, assets, &dir, false)?;
    let reference = time_training(
        reference_config,
        iterations,
        assets,
        &dir.join("reference"),
        true,
    )?;

    // Decision latency on one core: the bundled policy if there is one, else the
    // just-trained network (same architecture, same cost).
    let bundled = Learner::Rl.bundled_dir(assets);
    let (policy_dir, policy) = if bundled.join(vw_policy::policy_dir::MANIFEST_FILE).is_file() {
        (bundled, "bundled".to_string())
    } else {
        (
            dir.join(vw_rl::CHECKPOINT_DIR),
            "untrained (no bundled policy)".to_string(),
        )
    };
    let agent = Agent::load(&policy_dir, assets)?;
    let (crop_us, policy_us, total_us) = decision_latency(&agent, assets, args.decisions)?;
    let _ = std::fs::remove_dir_all(&dir);
    let b = PpoBench {
        iterations,
        batch,
        update_epochs: epochs,
        rollout_steps_per_s: timing.rollout_steps_per_s,
        reference_rollout_steps_per_s: reference.rollout_steps_per_s,
        rollout_speedup: timing.rollout_steps_per_s / reference.rollout_steps_per_s,
        update_samples_per_s: timing.update_samples_per_s,
        update_epochs_run: timing.update_epochs_run,
        train_steps_per_s: timing.train_steps_per_s,
        update_fraction: timing.update_fraction,
        reference,
        decision_crop_us: crop_us,
        decision_policy_us: policy_us,
        decision_total_us: total_us,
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
            "  rollout            {:>9.0} env steps/s (all cores); reference (simulator and encoder) {:.0} ({:.2}x)",
            b.rollout_steps_per_s, b.reference_rollout_steps_per_s, b.rollout_speedup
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
