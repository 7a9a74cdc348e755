//! Where a learned policy's deterministic commands sit on their bounds, per stage, and what
//! the last 5 s of each failed trial commanded: the diagnosis behind the speed layouts in
//! docs/results/end_to_end.md.
//!
//!     cargo run --release --example action_bounds -- <policy dir> [trials per stage] [seed]
//!
//! Trials are `vw eval`'s (default 100 per stage at seed 9000, the held-out tasks). A speed
//! command counts as "at 0" within 1e-4 of standstill and "at top" within 1e-4 of the
//! highest speed the policy's action map can give; steering "at lock" within 1e-4 of +-1.

use std::path::Path;
use std::sync::Arc;

use vw_env::{Action, EnvConfig, Observation, ResetInfo, RockCrawlEnv, Step};
use vw_eval::{EvalConfig, StartJitter, TrialObserver, run_observed};
use vw_policy::{Agent, LearnedPolicy};

/// The environment actions of one trial and where the vehicle was after each.
#[derive(Default)]
struct Trace {
    actions: Vec<Action>,
    positions: Vec<[f32; 3]>,
}

impl TrialObserver for Trace {
    fn reset(&mut self, _env: &RockCrawlEnv, _obs: &Observation, _info: &ResetInfo) {}

    fn step(&mut self, _env: &RockCrawlEnv, action: Action, step: &Step) {
        self.actions.push(action);
        self.positions.push(step.info.position);
    }
}

/// Steps whose command sits at standstill, at the top speed, and at full lock.
#[derive(Default)]
struct Bounds {
    steps: usize,
    standstill: usize,
    top: usize,
    lock: usize,
}

impl Bounds {
    fn add(&mut self, a: Action, top: f32) {
        self.steps += 1;
        self.standstill += usize::from(a[0].abs() <= 1e-4);
        self.top += usize::from((a[0] - top).abs() <= 1e-4);
        self.lock += usize::from(a[1].abs() >= 1.0 - 1e-4);
    }

    fn share(&self, n: usize) -> f64 {
        100.0 * n as f64 / self.steps.max(1) as f64
    }
}

/// The last 5 s (50 control steps) of a failed trial: mean commands and distance moved.
fn tail_line(index: usize, end: &str, trace: &Trace) -> String {
    let k = trace.actions.len().saturating_sub(50);
    let tail = &trace.actions[k..];
    let n = tail.len().max(1) as f32;
    let speed = tail.iter().map(|a| a[0]).sum::<f32>() / n;
    let steer = tail.iter().map(|a| a[1]).sum::<f32>() / n;
    let (p0, p1) = (
        trace.positions[k],
        trace.positions[trace.positions.len() - 1],
    );
    let moved = (p1[0] - p0[0]).hypot(p1[1] - p0[1]);
    format!(
        "  trial {index:3} {end:11} speed {speed:5.2} steering {steer:+5.2} moved {moved:4.2} m"
    )
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let Some(dir) = args.first() else {
        return Err("usage: action_bounds <policy dir> [trials per stage] [seed]".into());
    };
    let trials: usize = args.get(1).map_or(Ok(100), |s| s.parse())?;
    let seed: u64 = args.get(2).map_or(Ok(9000), |s| s.parse())?;
    let assets = vw_terrain::asset_dir();
    let agent = Arc::new(Agent::load(Path::new(dir), &assets)?);
    let top = agent.action_map().to_env([1.0, 0.0])[0];
    let eval = EvalConfig {
        seed,
        trials,
        ..EvalConfig::default()
    };
    for stage in 1..=4 {
        let config = EnvConfig::stage(stage);
        let terrain = config.build_terrain(&assets)?;
        let mut env = RockCrawlEnv::with_terrain(config, &terrain)?;
        let mut bounds = Bounds::default();
        let mut failures = Vec::new();
        let jitter = StartJitter::default();
        for i in 0..trials {
            let mut policy = LearnedPolicy::new(Arc::clone(&agent), "rl");
            let mut trace = Trace::default();
            let seed = eval.trial_seed(stage, i);
            let r = run_observed(&mut env, &mut policy, i, seed, 0, &jitter, Some(&mut trace))?;
            trace.actions.iter().for_each(|&a| bounds.add(a, top));
            if !r.success {
                let end = r.termination.map_or("timeout".into(), |t| format!("{t:?}"));
                failures.push(tail_line(i, &end, &trace));
            }
        }
        println!(
            "stage {stage}: {} steps; speed at 0 {:.1} %, at top ({top:.2}) {:.1} %; steering at lock {:.1} %; {} failures",
            bounds.steps,
            bounds.share(bounds.standstill),
            bounds.share(bounds.top),
            bounds.share(bounds.lock),
            failures.len()
        );
        failures.iter().for_each(|f| println!("{f}"));
    }
    Ok(())
}
