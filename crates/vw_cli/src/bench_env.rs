//! `vw bench env`: environment control steps per second (physics, control, crop, reward),
//! a simulator profile (`--profile`, default `converged`, the default) beside the old
//! reference model (`sim.profile = "reference"`) in the same run; `--variety` times terrain
//! variety (a map drawn per episode) instead of the fixed generated course.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::Args;
use serde::Serialize;
use vw_env::{EnvConfig, Policy, ResetOptions, RockCrawlEnv, TerrainChoice, VarietyConfig, VecEnv};
use vw_planners::OptimisticPlanner;
use vw_sim::{SimConfig, SimProfile};
use vw_terrain::Heightmap;

use crate::bench_clock::{Stopwatch, median, rss_bytes};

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
    /// Simulator profile timed beside the old reference model: converged (the default),
    /// reference, fast or gold.
    #[arg(long, default_value = "converged")]
    profile: SimProfile,
    /// A simulator config TOML timed instead of `--profile` (`vw_sim::SimConfig`'s keys,
    /// `profile` naming the defaults they override).
    #[arg(long, conflicts_with = "profile")]
    sim_config: Option<PathBuf>,
    /// Terrain variety with its default settings (`[env.terrain] kind = "variety"`)
    /// instead of the generated course.
    #[arg(long)]
    variety: bool,
}

/// One simulator configuration's figures.
#[derive(Debug, Serialize)]
struct EnvTiming {
    /// Control steps per wall second, one environment on the calling thread (resets
    /// excluded from the time and from the count).
    steps_per_s_1env: f64,
    /// The same per CPU-second of that thread (robust to a loaded machine).
    steps_per_s_1env_cpu: f64,
    /// Median wall and CPU seconds of one timing run.
    wall_s: f64,
    cpu_s: Option<f64>,
    /// Episodes reset inside the timed runs (untimed), summed over the runs.
    resets: usize,
    /// Median wall time of one of those resets (ms): map draw, simulator rebuild on a new
    /// map, task sampling, spawn.
    reset_ms: f64,
    /// Control steps per wall second summed over the vector env on all cores
    /// (autoresets included: they are part of a vector step).
    steps_per_s_vector: f64,
    /// `steps_per_s_vector / steps_per_s_1env`.
    scaling: f64,
    /// Resident memory per vector-env environment (MiB): the process's growth when the
    /// vector env is built, over its environments.
    memory_per_env_mib: Option<f64>,
}

#[derive(Debug, Serialize)]
struct EnvBench {
    stage: usize,
    /// `generated` or `variety`.
    terrain: &'static str,
    /// The profile timed (`--profile`), or the one `--sim-config` starts from.
    profile: SimProfile,
    /// The simulator settings timed, every key.
    sim: SimConfig,
    /// `steps_per_s_1env` of that profile.
    env_steps_per_s_1env: f64,
    /// The same for the reference model, measured in the same run.
    reference_env_steps_per_s_1env: f64,
    /// Median over the timing runs of this profile's steps/s over the reference's, the
    /// two run alternately (so not quite `env_steps_per_s_1env / reference_...`).
    speedup_1env: f64,
    /// `steps_per_s_vector` of that profile.
    env_steps_per_s_vector: f64,
    /// Simulated seconds per wall second, one environment, that profile.
    real_time_factor_1env: f64,
    num_envs: usize,
    /// Rayon threads (cores) used by the vector env.
    threads: usize,
    timing: EnvTiming,
    reference: EnvTiming,
}

pub fn run(args: &EnvBenchArgs, assets: &Path) -> Result<()> {
    let sim = match &args.sim_config {
        Some(path) => read_sim_config(path)?,
        None => SimConfig::profile(args.profile),
    };
    let mut config = EnvConfig {
        sim,
        ..EnvConfig::stage(args.stage)
    };
    if args.variety {
        config.terrain = TerrainChoice::Variety(VarietyConfig::default());
    }
    let terrain = config.build_terrain(assets)?;
    let reference_config = EnvConfig {
        sim: SimConfig::reference(),
        ..config.clone()
    };
    // The single-env runs of the two alternate, so that a machine whose speed drifts
    // (shared cores) slows both alike; the speed-up is the median of the paired ratios.
    let mut one = OneEnv::new(args, &config, &terrain, assets)?;
    let mut reference_one = OneEnv::new(args, &reference_config, &terrain, assets)?;
    let mut ratios = Vec::new();
    for r in 0..args.repeats.max(1) {
        let wall = one.run(args, r)?;
        ratios.push(reference_one.run(args, r)? / wall);
    }
    let speedup_1env = median(&mut ratios);
    let timing = time_config(args, &config, one, assets)?;
    let reference = time_config(args, &reference_config, reference_one, assets)?;
    let result = EnvBench {
        stage: args.stage,
        terrain: if args.variety { "variety" } else { "generated" },
        profile: config.sim.profile,
        sim: config.sim,
        env_steps_per_s_1env: timing.steps_per_s_1env,
        reference_env_steps_per_s_1env: reference.steps_per_s_1env,
        speedup_1env,
        env_steps_per_s_vector: timing.steps_per_s_vector,
        real_time_factor_1env: timing.steps_per_s_1env * f64::from(config.sim.control_dt),
        num_envs: args.envs,
        threads: rayon::current_num_threads(),
        timing,
        reference,
    };
    if args.json {
        println!("{}", serde_json::to_string(&result)?);
    } else {
        print_text(args, &result);
    }
    Ok(())
}

/// One environment driven by the optimistic planner (so the vehicle really moves),
/// timed run by run.
struct OneEnv {
    env: RockCrawlEnv,
    policy: OptimisticPlanner,
    wall: Vec<f64>,
    cpu: Vec<f64>,
    resets: Vec<f64>,
}

impl OneEnv {
    fn new(
        args: &EnvBenchArgs,
        config: &EnvConfig,
        terrain: &Heightmap,
        assets: &Path,
    ) -> Result<Self> {
        let env = if args.variety {
            RockCrawlEnv::new(config.clone(), assets)?
        } else {
            RockCrawlEnv::with_terrain(config.clone(), terrain)?
        };
        Ok(Self {
            env,
            policy: OptimisticPlanner::default(),
            wall: Vec::new(),
            cpu: Vec::new(),
            resets: Vec::new(),
        })
    }

    /// Timing run `r` (`args.steps` control steps from reset seed `r`, resets untimed);
    /// returns its wall seconds.
    fn run(&mut self, args: &EnvBenchArgs, r: usize) -> Result<f64> {
        let (mut obs, _) = self.env.reset(Some(r as u64), ResetOptions::default())?;
        let mut watch = Stopwatch::new();
        watch.resume();
        for _ in 0..args.steps {
            let s = self.env.step(self.policy.act(&obs)?)?;
            obs = if s.terminated || s.truncated {
                watch.pause();
                let started = std::time::Instant::now();
                let first = self.env.reset(None, ResetOptions::default())?.0;
                self.resets.push(started.elapsed().as_secs_f64());
                watch.resume();
                first
            } else {
                s.obs
            };
        }
        watch.pause();
        self.wall.push(watch.wall_s());
        self.cpu.extend(watch.cpu_s());
        Ok(watch.wall_s())
    }
}

/// The figures of one configuration: its single-env runs (`one`, already timed), then the
/// vector env on every core.
fn time_config(
    args: &EnvBenchArgs,
    config: &EnvConfig,
    one: OneEnv,
    assets: &Path,
) -> Result<EnvTiming> {
    let repeats = args.repeats.max(1);
    let OneEnv {
        mut wall,
        mut cpu,
        mut resets,
        ..
    } = one;
    let wall_s = median(&mut wall);
    let cpu_s = (cpu.len() == repeats).then(|| median(&mut cpu));
    let one = args.steps as f64 / wall_s;

    // The vector env on every core.
    let before = rss_bytes();
    let mut venv = VecEnv::new(config, args.envs, assets)?;
    let memory_per_env_mib = before
        .zip(rss_bytes())
        .map(|(a, b)| b.saturating_sub(a) as f64 / args.envs.max(1) as f64 / 1_048_576.0);
    let mut vwall = Vec::new();
    for r in 0..repeats {
        let mut obs = venv.reset(Some(1000 + r as u64))?;
        let mut planners: Vec<OptimisticPlanner> = (0..args.envs)
            .map(|_| OptimisticPlanner::default())
            .collect();
        let mut watch = Stopwatch::new();
        watch.resume();
        for _ in 0..args.steps {
            let actions = planners
                .iter_mut()
                .zip(&obs)
                .map(|(p, o)| p.act(o))
                .collect::<Result<Vec<_>, _>>()?;
            obs = venv.step(&actions)?.obs;
        }
        watch.pause();
        vwall.push(watch.wall_s());
    }
    let vector = (args.steps * args.envs) as f64 / median(&mut vwall);
    Ok(EnvTiming {
        steps_per_s_1env: one,
        steps_per_s_1env_cpu: cpu_s.map_or(one, |c| args.steps as f64 / c),
        wall_s,
        cpu_s,
        resets: resets.len(),
        reset_ms: if resets.is_empty() {
            f64::NAN
        } else {
            1e3 * median(&mut resets)
        },
        steps_per_s_vector: vector,
        scaling: vector / one,
        memory_per_env_mib,
    })
}

/// A simulator config file, checked.
fn read_sim_config(path: &Path) -> Result<SimConfig> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let sim: SimConfig =
        toml::from_str(&text).with_context(|| format!("cannot parse {}", path.display()))?;
    sim.validate()
        .with_context(|| format!("invalid simulator config {}", path.display()))?;
    Ok(sim)
}

fn print_text(args: &EnvBenchArgs, r: &EnvBench) {
    println!(
        "RockCrawl-v0 stage {}, {} terrain ({} control steps per run, median of {}; resets untimed):",
        args.stage,
        r.terrain,
        args.steps,
        args.repeats.max(1)
    );
    let name = match &args.sim_config {
        Some(path) => path.display().to_string(),
        None => r.profile.name().to_string(),
    };
    for (name, t) in [(name.as_str(), &r.timing), ("reference", &r.reference)] {
        println!(
            "  {name:<9} 1 env: {:>7.0} env steps/s wall, {:>7.0} per CPU-second; \
             {} envs on {} threads: {:>7.0} env steps/s (scaling {:.2}x); {:.1} MiB per env; \
             reset {:.1} ms (median of {})",
            t.steps_per_s_1env,
            t.steps_per_s_1env_cpu,
            r.num_envs,
            r.threads,
            t.steps_per_s_vector,
            t.scaling,
            t.memory_per_env_mib.unwrap_or(f64::NAN),
            t.reset_ms,
            t.resets
        );
    }
    println!(
        "  profile / reference, 1 env: {:.2}x ({:.0}x real time)",
        r.speedup_1env, r.real_time_factor_1env
    );
}
