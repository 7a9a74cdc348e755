//! `vw bench soak`: a long run of the vector env over every curriculum stage with random
//! and learned actions, sampling the process's resident memory, counting episode ends by
//! kind, physics faults and panics. It fails if memory grows past a bound or anything
//! panicked.

use std::fmt::Write as _;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail, ensure};
use clap::Args;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use vw_env::{Action, EnvConfig, Observation, Termination, VecEnv, VecStep};
use vw_policy::{Agent, PriorBank};
use vw_sim::{SimConfig, SimProfile};

use crate::bench_clock::rss_bytes;

const STAGES: usize = 4;

#[derive(Debug, Args)]
pub struct SoakArgs {
    /// Env steps in all (summed over the environments).
    #[arg(long, default_value_t = 1_000_000)]
    steps: u64,
    /// Environments in each stage's vector env.
    #[arg(long, default_value_t = 8)]
    envs: usize,
    /// Env steps per block. Each block drives one stage with one kind of action, in
    /// rotation (stages 1-4 random, then stages 1-4 learned); memory is sampled after it.
    #[arg(long, default_value_t = 10_000)]
    sample_every: u64,
    /// Blocks before the first memory sample that counts (allocator and cache warm-up);
    /// the default is one rotation.
    #[arg(long, default_value_t = 8)]
    warmup_blocks: usize,
    /// Largest spread of resident memory after warm-up, (max - min) / min; more fails.
    #[arg(long, default_value_t = 0.05)]
    max_spread: f64,
    /// Policy directory of the learned actions [default: ASSETS/policy, the bundled rl].
    #[arg(long)]
    policy: Option<PathBuf>,
    /// Simulator profile of every stage: converged (the env's default), reference, fast
    /// or gold.
    #[arg(long, default_value = "converged")]
    profile: SimProfile,
    /// Seed of the random actions and of each stage's first reset.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Write the memory samples here as CSV.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
}

/// How episodes ended, summed.
#[derive(Debug, Default, Clone, Copy, Serialize)]
struct Ends {
    goal: u64,
    rolled_over: u64,
    off_map: u64,
    /// Physics faults (the episode is truncated; not a state of the task).
    fault: u64,
    /// Time limit.
    timeout: u64,
}

/// One memory sample, taken after a block.
#[derive(Debug, Serialize)]
struct Sample {
    block: usize,
    env_steps: u64,
    stage: usize,
    actions: &'static str,
    rss_mib: f64,
    wall_s: f64,
    ends: Ends,
    panics: u64,
}

#[derive(Debug, Serialize)]
struct SoakReport {
    env_steps: u64,
    wall_s: f64,
    env_steps_per_s: f64,
    num_envs: usize,
    threads: usize,
    profile: SimProfile,
    policy: String,
    /// Resident memory before the first block (MiB).
    rss_start_mib: f64,
    /// Resident memory after warm-up: first counted sample, min, max, last (MiB).
    rss_after_warmup_mib: f64,
    rss_min_mib: f64,
    rss_max_mib: f64,
    rss_last_mib: f64,
    /// (max - min) / min over the counted samples.
    rss_spread: f64,
    /// (last - first) / first over the counted samples.
    rss_growth: f64,
    ends: Ends,
    panics: u64,
    panic_messages: Vec<String>,
    samples: Vec<Sample>,
}

/// One stage's vector env and the state carried between its blocks.
struct StageRun {
    venv: VecEnv,
    obs: Vec<Observation>,
    priors: PriorBank,
}

pub fn run(args: &SoakArgs, assets: &Path) -> Result<()> {
    ensure!(args.steps > 0, "--steps must be > 0");
    ensure!(args.envs > 0, "--envs must be > 0");
    ensure!(args.sample_every > 0, "--sample-every must be > 0");
    vw_range::non_negative("--max-spread", args.max_spread)?;
    let blocks = args.steps.div_ceil(args.sample_every) as usize;
    ensure!(
        blocks > args.warmup_blocks,
        "{blocks} blocks of {} steps leave no sample after {} warm-up blocks: raise --steps",
        args.sample_every,
        args.warmup_blocks
    );
    let policy_dir = args.policy.clone().unwrap_or_else(|| assets.join("policy"));
    let agent = Agent::load(&policy_dir, assets)
        .with_context(|| format!("loading the policy {}", policy_dir.display()))?;
    let rss = || rss_bytes().context("resident memory needs /proc/self/status (Linux)");
    let rss_start = rss()?;
    let mut stages = (1..=STAGES)
        .map(|s| new_stage_run(args, s, &agent, assets))
        .collect::<Result<Vec<_>>>()?;
    let mut rng = ChaCha8Rng::seed_from_u64(args.seed);
    let (mut samples, mut ends, mut panics) = (Vec::new(), Ends::default(), 0_u64);
    let mut panic_messages = Vec::new();
    let (t0, mut done) = (Instant::now(), 0_u64);
    for block in 0..blocks {
        let stage = block % STAGES + 1;
        let learned = (block / STAGES) % 2 == 1;
        let steps = args.sample_every.min(args.steps - done);
        let run = &mut stages[stage - 1];
        for _ in 0..steps.div_ceil(args.envs as u64) {
            let actions = if learned {
                agent.act_batch(&run.obs, &mut run.priors)?
            } else {
                random_actions(&mut rng, args.envs)
            };
            match catch_unwind(AssertUnwindSafe(|| run.venv.step(&actions))) {
                Ok(step) => count_step(run, step?, &mut ends),
                Err(payload) => {
                    panics += 1;
                    panic_messages.push(panic_text(payload.as_ref()));
                    *run = new_stage_run(args, stage, &agent, assets)?;
                }
            }
            done += args.envs as u64;
        }
        let sample = Sample {
            block,
            env_steps: done,
            stage,
            actions: if learned { "learned" } else { "random" },
            rss_mib: mib(rss()?),
            wall_s: t0.elapsed().as_secs_f64(),
            ends,
            panics,
        };
        if !args.json {
            print_sample(&sample, blocks);
        }
        samples.push(sample);
    }
    let report = summarise(args, &agent, rss_start, t0, samples, panic_messages)?;
    if let Some(path) = &args.out {
        write_csv(path, &report.samples)?;
    }
    if args.json {
        println!("{}", serde_json::to_string(&report)?);
    } else {
        print_summary(&report);
    }
    verdict(
        args.max_spread,
        report.panics,
        report.panic_messages.first(),
        report.rss_spread,
    )
}

fn new_stage_run(args: &SoakArgs, stage: usize, agent: &Agent, assets: &Path) -> Result<StageRun> {
    let config = EnvConfig {
        sim: SimConfig::profile(args.profile),
        ..EnvConfig::stage(stage)
    };
    let mut venv = VecEnv::new(&config, args.envs, assets)?;
    let obs = venv.reset(Some(args.seed.wrapping_add(1000 * stage as u64)))?;
    let priors = agent.prior_bank(args.envs);
    Ok(StageRun { venv, obs, priors })
}

/// Uniform actions in [-1, 1]^2, a fresh draw every step.
fn random_actions(rng: &mut ChaCha8Rng, n: usize) -> Vec<Action> {
    (0..n)
        .map(|_| [rng.random_range(-1.0..=1.0), rng.random_range(-1.0..=1.0)])
        .collect()
}

/// Counts the episodes that ended in `step` and carries its observations on; a finished
/// episode's prior controller (if any) starts afresh with the autoreset episode.
fn count_step(run: &mut StageRun, step: VecStep, ends: &mut Ends) {
    for (i, info) in step.infos.iter().enumerate() {
        match &info.termination {
            Some(Termination::Goal) => ends.goal += 1,
            Some(Termination::RolledOver) => ends.rolled_over += 1,
            Some(Termination::OffMap) => ends.off_map += 1,
            Some(Termination::Fault(_)) => ends.fault += 1,
            None if step.truncated[i] => ends.timeout += 1,
            None => continue,
        }
        run.priors.reset(i);
    }
    run.obs = step.obs;
}

fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| (*s).to_owned())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic without a message".to_owned())
}

fn mib(bytes: u64) -> f64 {
    bytes as f64 / 1_048_576.0
}

fn summarise(
    args: &SoakArgs,
    agent: &Agent,
    rss_start: u64,
    t0: Instant,
    samples: Vec<Sample>,
    panic_messages: Vec<String>,
) -> Result<SoakReport> {
    let counted = &samples[args.warmup_blocks..];
    let rss: Vec<f64> = counted.iter().map(|s| s.rss_mib).collect();
    let (min, max) = rss.iter().fold((f64::INFINITY, 0.0_f64), |(lo, hi), &r| {
        (lo.min(r), hi.max(r))
    });
    let (first, last) = (rss[0], rss[rss.len() - 1]);
    let last_sample = samples.last().context("the soak ran no block")?;
    let wall_s = t0.elapsed().as_secs_f64();
    Ok(SoakReport {
        env_steps: last_sample.env_steps,
        wall_s,
        env_steps_per_s: last_sample.env_steps as f64 / wall_s,
        num_envs: args.envs,
        threads: rayon::current_num_threads(),
        profile: args.profile,
        policy: agent.dir().display().to_string(),
        rss_start_mib: mib(rss_start),
        rss_after_warmup_mib: first,
        rss_min_mib: min,
        rss_max_mib: max,
        rss_last_mib: last,
        rss_spread: (max - min) / min,
        rss_growth: (last - first) / first,
        ends: last_sample.ends,
        panics: last_sample.panics,
        panic_messages,
        samples,
    })
}

fn write_csv(path: &Path, samples: &[Sample]) -> Result<()> {
    let mut text = String::from(
        "block,env_steps,stage,actions,rss_mib,wall_s,goal,rolled_over,off_map,fault,timeout,panics\n",
    );
    for s in samples {
        let e = &s.ends;
        writeln!(
            text,
            "{},{},{},{},{:.2},{:.2},{},{},{},{},{},{}",
            s.block,
            s.env_steps,
            s.stage,
            s.actions,
            s.rss_mib,
            s.wall_s,
            e.goal,
            e.rolled_over,
            e.off_map,
            e.fault,
            e.timeout,
            s.panics
        )?;
    }
    std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))
}

fn print_sample(s: &Sample, blocks: usize) {
    println!(
        "block {:>3}/{blocks}  stage {}  {:<7}  {:>8} steps  {:>7.1} MiB  {:>7.0} s  \
         goal {} rolled {} off-map {} fault {} timeout {}  panics {}",
        s.block + 1,
        s.stage,
        s.actions,
        s.env_steps,
        s.rss_mib,
        s.wall_s,
        s.ends.goal,
        s.ends.rolled_over,
        s.ends.off_map,
        s.ends.fault,
        s.ends.timeout,
        s.panics
    );
}

fn print_summary(r: &SoakReport) {
    println!(
        "soak: {} env steps in {:.0} s ({:.0} steps/s, {} envs per stage, {} threads, {} \
         profile, learned actions from {})",
        r.env_steps,
        r.wall_s,
        r.env_steps_per_s,
        r.num_envs,
        r.threads,
        r.profile.name(),
        r.policy
    );
    println!(
        "  resident memory: {:.1} MiB at the start, {:.1} after warm-up, then {:.1}-{:.1}, \
         last {:.1}: spread {:.2} %, growth {:+.2} %",
        r.rss_start_mib,
        r.rss_after_warmup_mib,
        r.rss_min_mib,
        r.rss_max_mib,
        r.rss_last_mib,
        100.0 * r.rss_spread,
        100.0 * r.rss_growth
    );
    let e = &r.ends;
    println!(
        "  episodes: goal {}, rolled over {}, off map {}, fault {}, timeout {}; panics {}",
        e.goal, e.rolled_over, e.off_map, e.fault, e.timeout, r.panics
    );
    for m in &r.panic_messages {
        println!("  panic: {m}");
    }
}

/// The soak's checks: no panic, and resident memory after warm-up within `max_spread`.
fn verdict(max_spread: f64, panics: u64, first_panic: Option<&String>, spread: f64) -> Result<()> {
    if panics > 0 {
        bail!(
            "{panics} panics in the soak (first: {})",
            first_panic.map_or("", String::as_str)
        );
    }
    if spread > max_spread {
        bail!(
            "resident memory spread {:.2} % after warm-up exceeds --max-spread {:.2} %",
            100.0 * spread,
            100.0 * max_spread
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::verdict;

    #[test]
    fn a_panic_or_a_memory_spread_past_the_limit_fails_the_soak() {
        assert!(verdict(0.05, 0, None, 0.05).is_ok());
        let panic = "index out of bounds".to_string();
        let err = verdict(0.05, 2, Some(&panic), 0.0).unwrap_err().to_string();
        assert!(
            err.contains("2 panics") && err.contains("index out of bounds"),
            "{err}"
        );
        let err = verdict(0.05, 0, None, 0.06).unwrap_err().to_string();
        assert!(err.contains("6.00 %") && err.contains("5.00 %"), "{err}");
    }
}
