//! `vw eval`: the paper's Table I for any set of approaches.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Context, Result, bail};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use vw_env::EnvConfig;
use vw_eval::LearnedPolicyFactory;
use vw_eval::{EvalConfig, Naive, Optimistic, OptimisticRecovery, PolicyFactory, write_report};
use vw_planners::PlannersConfig;
use vw_policy::{Agent, Learner};

#[derive(Debug, Args)]
pub struct EvalArgs {
    /// Approaches, comma-separated: optimistic, naive (the paper's baselines), rl (the
    /// paper's end-to-end learner), rl_residual (a learned correction over
    /// optimistic_recovery), and optimistic_recovery (not in the paper: the optimistic
    /// planner with scripted stuck recovery).
    #[arg(long, value_delimiter = ',', default_value = "optimistic,naive")]
    approach: Vec<String>,
    /// Output directory for report.md/csv/json, trials.json and plots/.
    #[arg(long, default_value = "runs/eval")]
    out: PathBuf,
    /// Trials per stage.
    #[arg(long, default_value_t = 25)]
    trials: usize,
    /// Stages, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "1,2,3,4")]
    stages: Vec<usize>,
    /// Runs of each task (1: the paper's protocol). With more, runs after the first start
    /// from the task's start moved by up to `--start-jitter`, and the table shows expected
    /// successes (each task's success fraction, summed) with intervals and paired
    /// differences against the first approach.
    #[arg(long, default_value_t = 1)]
    repeats: usize,
    /// Largest start shift (m, in x and in y) and heading turn (deg) of a repeat.
    #[arg(long, default_value_t = vw_eval::StartJitter::default(), value_parser = parse_start_jitter, allow_hyphen_values = true)]
    start_jitter: vw_eval::StartJitter,
    /// Base seed of the trials' start/goal set.
    #[arg(long, default_value_t = 2024)]
    seed: u64,
    /// Environment config (TOML); default the paper's.
    #[arg(long)]
    env_config: Option<PathBuf>,
    /// Baseline parameters (TOML with `[optimistic]`, `[naive]` and/or `[recovery]`
    /// tables); default the documented defaults of `OptimisticConfig` / `NaiveConfig` /
    /// `RecoveryConfig`.
    #[arg(long)]
    planner_config: Option<PathBuf>,
    /// The policy `rl` means: a checkpoint or exported policy directory of the end-to-end
    /// learner (e.g. `runs/train/checkpoint`); default the bundled one, `<assets>/policy`.
    #[arg(long)]
    policy: Option<PathBuf>,
    /// The policy `rl_residual` means; default the bundled one, `<assets>/policy_residual`.
    #[arg(long)]
    residual_policy: Option<PathBuf>,
    /// Evaluate on each of these terrains instead of the env config's, comma-separated:
    /// scan files (.bmp/.png, cleaned), scan sets or presets (.toml), built-in names
    /// (`testbed`: the 13 bundled scans). One report per terrain in `--out/<name>/` and
    /// a summary in `--out/summary.md`.
    #[arg(long, value_delimiter = ',')]
    terrain: Vec<String>,
    /// Record every trial as a rerun recording, `--out/recordings/stage<k>_<approach>_<i>.rrd`
    /// (needs Python with the pinned rerun-sdk: see `vw replay` and the README).
    #[arg(long, conflicts_with = "terrain")]
    record: bool,
}

/// `"POSITION_M,YAW_DEG"`, e.g. `0.01,1`; the range check is `StartJitter::validate`'s.
pub fn parse_start_jitter(text: &str) -> std::result::Result<vw_eval::StartJitter, String> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    let [position, yaw] = parts.as_slice() else {
        return Err(format!(
            "expected POSITION_M,YAW_DEG (e.g. 0.01,1), got `{text}`"
        ));
    };
    let number = |s: &str| {
        s.parse::<f32>()
            .map_err(|e| format!("`{s}` in `{text}` is not a number: {e}"))
    };
    Ok(vw_eval::StartJitter {
        position_m: number(position)?,
        yaw_deg: number(yaw)?,
    })
}

/// Loads the `learner` policy in `dir` (default its bundled one), refusing one that is
/// the other learner, with a message that says where a policy comes from when there is
/// none.
pub fn load_agent(dir: Option<&Path>, assets: &Path, learner: Learner) -> Result<Agent> {
    let dir = dir.map_or_else(|| learner.bundled_dir(assets), Path::to_path_buf);
    if !dir.join(vw_policy::policy_dir::MANIFEST_FILE).is_file() {
        bail!(
            "no trained policy in {} (train one with `vw train` or `vw reproduce`, or pass \
             --policy DIR / --residual-policy DIR)",
            dir.display()
        );
    }
    Agent::load_as(&dir, assets, learner)
        .with_context(|| format!("loading the `{learner}` policy in {}", dir.display()))
}

/// A report row for the `learner` policy in `dir` (default its bundled one).
pub fn learned_factory(
    dir: Option<&Path>,
    assets: &Path,
    learner: Learner,
) -> Result<LearnedPolicyFactory> {
    let agent = load_agent(dir, assets, learner)?;
    Ok(LearnedPolicyFactory::new(Arc::new(agent), learner.name()))
}

/// The baselines' parameters from a `--planner-config` file, or their documented defaults.
pub fn load_planners(path: Option<&Path>) -> Result<PlannersConfig> {
    let Some(p) = path else {
        return Ok(PlannersConfig::default());
    };
    let text = std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
    Ok(PlannersConfig::from_toml(&text, &p.display().to_string())?)
}

/// The `--env-config` file's environment (default the paper's), refused if its terrain
/// changes every episode: a trial needs the one map its start and goal were drawn on.
pub fn load_env_config(path: Option<&Path>) -> Result<EnvConfig> {
    let Some(p) = path else {
        return Ok(EnvConfig::default());
    };
    let env = EnvConfig::from_file(p)?;
    if matches!(env.terrain, vw_env::TerrainChoice::Variety(_)) {
        bail!(
            "{}: terrain kind `variety` is a training option (a new map every episode); \
             evaluate on a fixed terrain: another kind, or `--terrain`",
            p.display()
        );
    }
    Ok(env)
}

pub fn run(args: &EvalArgs, assets: &Path) -> Result<()> {
    let env = load_env_config(args.env_config.as_deref())?;
    let config = EvalConfig {
        stages: args.stages.clone(),
        trials: args.trials,
        repeats: args.repeats,
        start_jitter: args.start_jitter,
        seed: args.seed,
        env,
    };
    let planners = load_planners(args.planner_config.as_deref())?;
    let optimistic = Optimistic(planners.optimistic);
    let naive = Naive(planners.naive);
    let recovering = OptimisticRecovery(planners.optimistic, planners.recovery);
    let names: Vec<&str> = args.approach.iter().map(|a| a.trim()).collect();
    let mut learned = Vec::new();
    for learner in Learner::ALL {
        if names.contains(&learner.name()) {
            let dir = match learner {
                Learner::Rl => args.policy.as_deref(),
                Learner::RlResidual => args.residual_policy.as_deref(),
            };
            learned.push(learned_factory(dir, assets, learner)?);
        }
    }
    let mut approaches: Vec<&dyn PolicyFactory> = Vec::new();
    for name in names {
        match name {
            "optimistic" => approaches.push(&optimistic),
            "naive" => approaches.push(&naive),
            "optimistic_recovery" => approaches.push(&recovering),
            other => match learned.iter().find(|l| l.name() == other) {
                Some(l) => approaches.push(l),
                None => bail!(
                    "unknown approach `{other}`: use optimistic, naive, rl, rl_residual or \
                     optimistic_recovery"
                ),
            },
        }
    }
    if !args.terrain.is_empty() {
        return crate::eval_terrain::run_terrains(
            &config,
            &args.terrain,
            &approaches,
            assets,
            &args.out,
        );
    }
    if args.record {
        return run_eval_recorded(&config, &approaches, assets, &args.out);
    }
    run_eval(&config, &approaches, assets, &args.out)
}

/// Evaluates `approaches`, writes the report files into `out` and prints the table.
pub fn run_eval(
    config: &EvalConfig,
    approaches: &[&dyn PolicyFactory],
    assets: &Path,
    out: &Path,
) -> Result<()> {
    evaluate_and_report(config, approaches, assets, out, None)
}

/// [`run_eval`], every trial recorded into `out/recordings/` (episode files during the
/// evaluation, converted to `.rrd` in one Python process after it).
pub fn run_eval_recorded(
    config: &EvalConfig,
    approaches: &[&dyn PolicyFactory],
    assets: &Path,
    out: &Path,
) -> Result<()> {
    let dir = out.join("recordings");
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    // The converter starts now, so its Python start-up and each trial's conversion
    // overlap the evaluation.
    let converter = vw_record::StreamConverter::start()?;
    let recorder = vw_record::EvalRecorder::new(&dir, |_| true).with_converter(converter);
    evaluate_and_report(config, approaches, assets, out, Some(&recorder))?;
    let t0 = std::time::Instant::now();
    let rrds = recorder.finish().context("writing the rerun recordings")?;
    let bytes: u64 = rrds
        .iter()
        .filter_map(|r| std::fs::metadata(r).ok())
        .map(|m| m.len())
        .sum();
    println!(
        "wrote {} rerun recordings to {} ({:.1} MB, {:.2} MB per trial; {:.1} s after the \
         evaluation); open one with `rerun FILE.rrd`",
        rrds.len(),
        dir.display(),
        bytes as f64 / 1e6,
        bytes as f64 / 1e6 / rrds.len().max(1) as f64,
        t0.elapsed().as_secs_f64()
    );
    Ok(())
}

fn evaluate_and_report(
    config: &EvalConfig,
    approaches: &[&dyn PolicyFactory],
    assets: &Path,
    out: &Path,
    recorder: Option<&dyn vw_eval::TrialRecorder>,
) -> Result<()> {
    let total = (config.trials * config.repeats * config.stages.len() * approaches.len()) as u64;
    let bar = ProgressBar::new(total).with_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} trials  {elapsed} (eta {eta})")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let (report, terrains) =
        vw_eval::evaluate_recorded(config, approaches, assets, &|| bar.inc(1), recorder)?;
    bar.finish_and_clear();
    println!("evaluated {total} trials in {:.1} s", report.wall_time_s);
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let files = write_report(&report, &terrains, out)?;
    print!("{}", vw_eval::markdown(&report));
    println!(
        "\nwrote {}, {}, {} and {} plots",
        files.markdown.display(),
        files.csv.display(),
        files.json.display(),
        files.plots.len()
    );
    Ok(())
}
