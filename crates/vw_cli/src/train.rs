//! `vw train`: PPO with the curriculum, checkpoints and resume; the curves PNG.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use vw_rl::{
    IterationRecord, TrainConfig, Trainer, TrainerState, best_per_stage, documented_defaults,
    find_checkpoint,
};

use vw_policy::Learner;
use vw_viz::palette::{BLUE, GREEN, ORANGE, RED};
use vw_viz::{ChartOptions, Curve, Panel, YAxis};

#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct TrainArgs {
    /// Without a subcommand, `vw train` trains.
    #[command(subcommand)]
    pub command: Option<TrainCommand>,
    /// Training config (TOML, see `vw_rl::TrainConfig`); default the documented defaults
    /// of `--learner`.
    #[arg(long, conflicts_with = "learner")]
    pub config: Option<PathBuf>,
    /// Without --config: whose defaults to train, rl (the paper's end-to-end learner) or
    /// rl_residual (a correction over the optimistic planner with stuck recovery).
    #[arg(long, value_parser = parse_learner)]
    pub learner: Option<Learner>,
    /// Run directory: config.toml, checkpoint/, train_log.csv, curves.png, summary.json.
    #[arg(long, default_value = "runs/train")]
    pub out: PathBuf,
    /// Continue the run in --out from its last checkpoint (its saved config is used).
    #[arg(long)]
    pub resume: bool,
    /// Overrides the config's seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Overrides the config's total environment steps.
    #[arg(long)]
    pub total_steps: Option<u64>,
    /// Overrides the curriculum: threshold (the paper's) or adaptive
    /// (`[experimental.adaptive_curriculum]`, its defaults unless the config sets them).
    #[arg(long)]
    pub curriculum: Option<String>,
}

/// What `vw train` does besides training.
#[derive(Debug, Subcommand)]
pub enum TrainCommand {
    /// Print every key of a learner's defaults under the first sentence of its doc, as
    /// TOML that reads back as those defaults (a run config sets only what it changes).
    Config {
        /// rl (the paper's end-to-end learner) or rl_residual.
        #[arg(long, value_parser = parse_learner, default_value = "rl")]
        learner: Learner,
    },
}

/// A learner's name as the CLI takes it.
pub fn parse_learner(name: &str) -> std::result::Result<Learner, String> {
    Learner::parse(name).ok_or_else(|| format!("unknown learner `{name}`: use rl or rl_residual"))
}

/// The config `args` select (file or a learner's defaults, then the overrides).
pub fn config_from(args: &TrainArgs) -> Result<TrainConfig> {
    let mut config = match &args.config {
        Some(p) => TrainConfig::from_file(p)?,
        None => TrainConfig::for_learner(args.learner.unwrap_or(Learner::Rl)),
    };
    if let Some(s) = args.seed {
        config.seed = s;
    }
    if let Some(t) = args.total_steps {
        config.total_steps = t;
    }
    if let Some(m) = &args.curriculum {
        let adaptive = &mut config.experimental.adaptive_curriculum;
        match m.as_str() {
            "threshold" => *adaptive = None,
            // A config's own adaptive parameters stay; otherwise the defaults.
            "adaptive" => *adaptive = Some(adaptive.unwrap_or_default()),
            other => bail!("unknown curriculum `{other}`: use threshold or adaptive"),
        }
    }
    config.validate()?;
    // `vw train` trains a named learner, `rl` or `rl_residual`: a config that is neither
    // (a warm start cloned from a planner without a prior) is refused, not trained as `rl`.
    config.learner().with_context(|| match &args.config {
        Some(p) => format!("{} is not a learner `vw train` trains", p.display()),
        None => "the config is not a learner `vw train` trains".to_string(),
    })?;
    Ok(config)
}

pub fn run(args: &TrainArgs, assets: &Path) -> Result<()> {
    if let Some(TrainCommand::Config { learner }) = &args.command {
        print!("{}", documented_defaults(*learner)?);
        return Ok(());
    }
    let trainer = if args.resume {
        if find_checkpoint(&args.out).is_none() {
            bail!(
                "--resume: no checkpoint in {} (start a run without --resume)",
                args.out.display()
            );
        }
        Trainer::resume(assets, &args.out)?
    } else {
        if find_checkpoint(&args.out).is_some() {
            bail!(
                "{} already holds a run; continue it with --resume or choose another --out",
                args.out.display()
            );
        }
        Trainer::new(config_from(args)?, assets, &args.out)?
    };
    train(trainer, &args.out)?;
    Ok(())
}

/// Runs `trainer` to the end of its budget with a progress bar, then writes the log, the
/// curves and the summary into `out`. Returns the final state's summary.
pub fn train(mut trainer: Trainer, out: &Path) -> Result<Summary> {
    let config = trainer.config().clone();
    // The run's choices; the checkpoint keeps every key (`resolved_config.toml`).
    std::fs::write(out.join("config.toml"), config.to_choices_toml()?)
        .with_context(|| format!("writing {}", out.join("config.toml").display()))?;
    let total = config.iterations() as u64;
    let done = trainer.state().iteration as u64;
    let bar = ProgressBar::new(total).with_style(
        ProgressStyle::with_template("{bar:30} {pos}/{len} it  {elapsed} (eta {eta})  {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_position(done);
    if let (0, Some(ws)) = (done, &trainer.state().warm_start) {
        println!(
            "warm start: {} as teacher on {} samples ({} of {} noisy teacher episodes \
             reached the goal); actor MSE {:.4} -> {:.4} (0 when the teacher is the prior)",
            ws.teacher,
            ws.samples,
            ws.teacher_goals,
            ws.teacher_episodes,
            ws.first_epoch_mse,
            ws.last_epoch_mse
        );
    }
    let log_path = out.join("train_log.csv");
    // TensorBoard event files beside the CSV, one record per iteration, flushed, so
    // `tensorboard --logdir <run>/tb` follows the run as it goes.
    let mut events = vw_record::EventWriter::create(&out.join("tb"))?;
    trainer.run(&mut |state: &TrainerState| {
        if let Some(line) = validation_line(state) {
            // println through `suspend`: a hidden bar (no terminal) would drop it.
            bar.suspend(|| println!("{line}"));
        }
        let Some(r) = state.log.last() else {
            return Ok(());
        };
        bar.set_position(r.iteration as u64);
        bar.set_message(progress_message(r));
        // The CSV is rewritten every iteration so a killed run keeps its log; a failed
        // write stops the run (the checkpoint of this iteration is already written).
        std::fs::write(&log_path, IterationRecord::csv(&state.log))
            .map_err(|e| format!("writing {}: {e}", log_path.display()))?;
        events
            .scalars(r.global_step, &tensorboard_scalars(r))
            .map_err(|e| e.to_string().into())
    })?;
    bar.finish_and_clear();
    let state = trainer.state();
    std::fs::write(&log_path, IterationRecord::csv(&state.log))
        .with_context(|| format!("writing {}", log_path.display()))?;
    curves_png(&out.join("curves.png"), &state.log)?;
    let summary = write_summary(state, &config, out)?;
    println!(
        "trained {} iterations ({} steps, {} episodes) in {:.0} s; final stage {} (w {:.2}); \
         best mean return per stage {:?}",
        summary.iterations,
        summary.global_step,
        summary.episodes,
        summary.wall_s,
        summary.final_stage,
        summary.final_weight,
        summary.best_mean_return_per_stage
    );
    Ok(summary)
}

/// The line printed when `state`'s last validation ran at its current iteration.
fn validation_line(state: &TrainerState) -> Option<String> {
    let v = state
        .validations
        .last()
        .filter(|v| v.iteration == state.iteration)?;
    let tilt: Vec<String> = v
        .mean_abs_roll_deg
        .iter()
        .zip(&v.mean_abs_pitch_deg)
        .map(|(r, p)| format!("{r:.2}/{p:.2}"))
        .collect();
    Some(format!(
        "validation at iteration {}: goals per stage {:?}, mean return {:.0}, \
         |roll|/|pitch| deg [{}]{}",
        v.iteration,
        v.successes,
        v.mean_return,
        tilt.join(", "),
        if state.best_iteration == Some(v.iteration) {
            " (best so far)"
        } else {
            ""
        }
    ))
}

/// The progress bar's message after iteration `r`.
fn progress_message(r: &IterationRecord) -> String {
    format!(
        "stage {} (w {:.2})  success {}  return {}  {:.0} steps/s",
        r.stage,
        r.weight,
        r.success_rate_window
            .map_or("-".into(), |s| format!("{:.0}%", s * 100.0)),
        r.episodic_return.map_or("-".into(), |v| format!("{v:.0}")),
        r.sps
    )
}

/// Writes `<out>/summary.json` from the final state and returns it.
fn write_summary(state: &TrainerState, config: &TrainConfig, out: &Path) -> Result<Summary> {
    let summary = Summary {
        iterations: state.iteration,
        global_step: state.global_step,
        episodes: state.episodes,
        final_stage: state.curriculum.stage(),
        final_weight: state.curriculum.weight(),
        best_mean_return_per_stage: best_per_stage(state, config),
        wall_s: state.log.last().map_or(0.0, |r| r.wall_s),
        best_iteration: state.best_iteration,
        validations: state.validations.clone(),
    };
    let text = serde_json::to_string_pretty(&summary)?;
    std::fs::write(out.join("summary.json"), text)
        .with_context(|| format!("writing {}", out.join("summary.json").display()))?;
    Ok(summary)
}

/// One iteration's curves as TensorBoard scalars, named as in `train_log.csv` (cleanrl's
/// `charts/...` and `losses/...` names), the empty (undefined) ones left out.
fn tensorboard_scalars(r: &IterationRecord) -> Vec<(&'static str, f32)> {
    IterationRecord::CSV_HEADER
        .split(',')
        .zip(
            r.csv_line()
                .split(',')
                .map(str::to_owned)
                .collect::<Vec<_>>(),
        )
        .filter(|(name, _)| !matches!(*name, "iteration" | "global_step"))
        .filter_map(|(name, value)| value.parse::<f32>().ok().map(|v| (name, v)))
        .collect()
}

/// What `summary.json` holds.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Summary {
    /// Iterations done.
    pub iterations: usize,
    /// Environment steps.
    pub global_step: u64,
    /// Episodes finished.
    pub episodes: u64,
    /// Curriculum stage at the end.
    pub final_stage: usize,
    /// Terrain weight at the end.
    pub final_weight: f32,
    /// Best mean return of a full curriculum window per stage (the paper's last row).
    pub best_mean_return_per_stage: Vec<Option<f32>>,
    /// Training wall time (s), over all resumed parts.
    pub wall_s: f64,
    /// Iteration of the policy kept in `best/` (`None` without validation).
    #[serde(default)]
    pub best_iteration: Option<usize>,
    /// Every validation: goals, mean return and mean |roll|/|pitch| per stage.
    #[serde(default)]
    pub validations: Vec<vw_rl::Validation>,
}

/// Reads one value of a record.
type Series = (&'static str, [u8; 3], fn(&IterationRecord) -> Option<f32>);

/// The training curves: one panel per diagnostic, against environment steps.
pub fn curves_png(path: &Path, log: &[IterationRecord]) -> Result<()> {
    let panels: [(&str, Vec<Series>); 6] = [
        (
            "episodic return",
            vec![("mean return", BLUE, |r| r.episodic_return)],
        ),
        (
            "success rate / curriculum",
            vec![
                ("success (window)", BLUE, |r| r.success_rate_window),
                ("success (iteration)", ORANGE, |r| r.success_rate_iteration),
                ("terrain weight w", RED, |r| Some(r.weight)),
            ],
        ),
        (
            "losses",
            vec![
                ("policy", BLUE, |r| Some(r.policy_loss)),
                ("value", ORANGE, |r| Some(r.value_loss)),
            ],
        ),
        (
            "approx KL / clip fraction",
            vec![
                ("approx_kl x 10", BLUE, |r| Some(r.approx_kl * 10.0)),
                ("clipfrac", ORANGE, |r| Some(r.clipfrac)),
            ],
        ),
        (
            "explained variance / entropy",
            vec![
                ("explained variance", BLUE, |r| {
                    Some(r.explained_variance).filter(|v| v.is_finite())
                }),
                ("action std", GREEN, |r| Some(r.action_std)),
            ],
        ),
        ("env steps/s", vec![("SPS", BLUE, |r| Some(r.sps))]),
    ];
    let x_max = log.last().map_or(1.0, |r| r.global_step as f32).max(1.0);
    let curve = |(name, rgb, f): Series| Curve {
        name: name.into(),
        rgb,
        points: log
            .iter()
            .filter_map(|r| {
                f(r).filter(|v| v.is_finite())
                    .map(|v| (r.global_step as f32, v))
            })
            .collect(),
    };
    let panels: Vec<Panel> = panels
        .into_iter()
        .map(|(title, series)| Panel {
            title: title.into(),
            x_desc: "environment steps".into(),
            y_desc: None,
            x_range: (0.0, x_max),
            y_axis: YAxis::Padded,
            y_label_area: None,
            curves: series.into_iter().map(curve).collect(),
        })
        .collect();
    let opts = ChartOptions {
        width: 1500,
        height: 820,
        rows: 2,
        cols: 3,
        title_size: 18,
        label_size: 12,
        margin: 10,
        x_label_area: 34,
        y_label_area: 56,
    };
    vw_viz::save_chart_png(path, &panels, &opts)
        .with_context(|| format!("drawing {}", path.display()))
}
