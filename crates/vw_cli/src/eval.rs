//! `vw eval`: the paper's Table I for any set of approaches.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use vw_env::EnvConfig;
use vw_eval::{EvalConfig, Naive, Optimistic, PolicyFactory, evaluate, write_report};

#[derive(Debug, Args)]
pub struct EvalArgs {
    /// Approaches, comma-separated: optimistic, naive, rl (the bundled policy).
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
    /// Base seed of the trials' start/goal set.
    #[arg(long, default_value_t = 2024)]
    seed: u64,
    /// Environment config (TOML); default the paper's.
    #[arg(long)]
    env_config: Option<PathBuf>,
    /// Baseline parameters (TOML with `[optimistic]` and/or `[naive]` tables); default
    /// the documented defaults of `OptimisticConfig` / `NaiveConfig`.
    #[arg(long)]
    planner_config: Option<PathBuf>,
}

/// The `--planner-config` file.
#[derive(Debug, Default, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
struct PlannerConfig {
    optimistic: vw_planners::OptimisticConfig,
    naive: vw_planners::NaiveConfig,
}

pub fn run(args: &EvalArgs, assets: &Path) -> Result<()> {
    let env = match &args.env_config {
        Some(p) => EnvConfig::from_file(p)?,
        None => EnvConfig::default(),
    };
    let config = EvalConfig {
        stages: args.stages.clone(),
        trials: args.trials,
        seed: args.seed,
        env,
    };
    let planners: PlannerConfig = match &args.planner_config {
        Some(p) => {
            let text =
                std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
            toml::from_str(&text).with_context(|| format!("parsing {}", p.display()))?
        }
        None => PlannerConfig::default(),
    };
    let optimistic = Optimistic(planners.optimistic);
    let naive = Naive(planners.naive);
    let mut approaches: Vec<&dyn PolicyFactory> = Vec::new();
    for name in &args.approach {
        match name.trim() {
            "optimistic" => approaches.push(&optimistic),
            "naive" => approaches.push(&naive),
            "rl" => bail!(
                "approach `rl`: no trained policy is bundled yet (PPO training lands with issue 6)"
            ),
            other => bail!("unknown approach `{other}`: use optimistic, naive or rl"),
        }
    }
    let total = (config.trials * config.stages.len() * approaches.len()) as u64;
    let bar = ProgressBar::new(total).with_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} trials  {elapsed} (eta {eta})")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let (report, terrains) = evaluate(&config, &approaches, assets, &|| bar.inc(1))?;
    bar.finish_and_clear();
    println!("evaluated {total} trials in {:.1} s", report.wall_time_s);
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let files = write_report(&report, &terrains, &args.out)?;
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
