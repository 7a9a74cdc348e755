//! `vw bench env`: environment control steps per second (physics, control, crop, reward).

use std::path::Path;
use std::time::Instant;

use anyhow::Result;
use clap::Args;
use serde::Serialize;
use vw_env::{EnvConfig, Policy, ResetOptions, RockCrawlEnv, VecEnv};
use vw_planners::OptimisticPlanner;

use crate::bench::thread_cpu_s;

#[derive(Debug, Args)]
pub struct EnvBenchArgs {
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
    /// Curriculum stage.
    #[arg(long, default_value_t = 4)]
    stage: usize,
    /// Control steps per environment per timing run.
    #[arg(long, default_value_t = 300)]
    steps: usize,
    /// Timing runs (the median is reported).
    #[arg(long, default_value_t = 3)]
    repeats: usize,
    /// Environments in the vector env.
    #[arg(long, default_value_t = 8)]
    envs: usize,
}

#[derive(Debug, Serialize)]
struct EnvBench {
    stage: usize,
    /// Control steps per wall second, one environment on the calling thread.
    env_steps_per_s_1env: f64,
    /// The same per CPU-second of that thread (robust to a loaded machine).
    env_steps_per_s_1env_cpu: f64,
    /// Control steps per wall second summed over the vector env on all cores.
    env_steps_per_s_vector: f64,
    /// Environments in the vector env.
    num_envs: usize,
    /// Rayon threads (cores) used by the vector env.
    threads: usize,
    /// `env_steps_per_s_vector / env_steps_per_s_1env`.
    scaling: f64,
    /// Simulated seconds per wall second, one environment.
    real_time_factor_1env: f64,
}

pub fn run(args: &EnvBenchArgs, assets: &Path) -> Result<()> {
    let config = EnvConfig::stage(args.stage);
    let terrain = config.build_terrain(assets)?;
    let dt = f64::from(config.sim.control_dt);
    let repeats = args.repeats.max(1);

    // One environment, driven by the optimistic planner so the vehicle really moves.
    let mut env = RockCrawlEnv::with_terrain(config.clone(), &terrain)?;
    let mut policy = OptimisticPlanner::default();
    let mut wall = Vec::new();
    let mut cpu = Vec::new();
    for r in 0..repeats {
        let (mut obs, _) = env.reset(Some(r as u64), ResetOptions::default())?;
        let (t0, c0) = (Instant::now(), thread_cpu_s());
        for _ in 0..args.steps {
            let s = env.step(policy.act(&obs)?)?;
            obs = if s.terminated || s.truncated {
                env.reset(None, ResetOptions::default())?.0
            } else {
                s.obs
            };
        }
        wall.push(t0.elapsed().as_secs_f64());
        cpu.push(thread_cpu_s().zip(c0).map(|(a, b)| a - b));
    }
    let one = args.steps as f64 / median(&mut wall);
    let mut cpu_s: Vec<f64> = cpu.into_iter().flatten().collect();
    let one_cpu = if cpu_s.is_empty() {
        one
    } else {
        args.steps as f64 / median(&mut cpu_s)
    };

    // The vector env on every core.
    let mut venv = VecEnv::new(&config, args.envs, assets)?;
    let mut vwall = Vec::new();
    for r in 0..repeats {
        let mut obs = venv.reset(Some(1000 + r as u64))?;
        let mut planners: Vec<OptimisticPlanner> = (0..args.envs)
            .map(|_| OptimisticPlanner::default())
            .collect();
        let t0 = Instant::now();
        for _ in 0..args.steps {
            let actions = planners
                .iter_mut()
                .zip(&obs)
                .map(|(p, o)| p.act(o))
                .collect::<Result<Vec<_>, _>>()?;
            obs = venv.step(&actions)?.obs;
        }
        vwall.push(t0.elapsed().as_secs_f64());
    }
    let vector = (args.steps * args.envs) as f64 / median(&mut vwall);
    let result = EnvBench {
        stage: args.stage,
        env_steps_per_s_1env: one,
        env_steps_per_s_1env_cpu: one_cpu,
        env_steps_per_s_vector: vector,
        num_envs: args.envs,
        threads: rayon::current_num_threads(),
        scaling: vector / one,
        real_time_factor_1env: one * dt,
    };
    if args.json {
        println!("{}", serde_json::to_string(&result)?);
    } else {
        println!(
            "RockCrawl-v0 stage {} ({} control steps per run, median of {repeats}):",
            args.stage, args.steps
        );
        println!(
            "  1 env:      {:>8.0} env steps/s wall, {:>8.0} per CPU-second ({:.0}x real time)",
            one, one_cpu, result.real_time_factor_1env
        );
        println!(
            "  {} envs:    {:>8.0} env steps/s on {} threads (scaling {:.2}x)",
            args.envs, vector, result.threads, result.scaling
        );
    }
    Ok(())
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}
