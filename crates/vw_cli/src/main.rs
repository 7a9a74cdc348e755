//! `vw`: the Vertiwheel command line.

mod bench;
mod bench_clock;
mod bench_env;
mod bench_ppo;
mod bench_soak;
mod eval;
mod eval_terrain;
mod export;
mod record;
mod replay;
mod reproduce;
mod ros;
mod sim;
mod swae;
mod terrain;
mod train;
mod upgrade;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Vertiwheel: learning wheeled mobility on vertically challenging terrain.
#[derive(Debug, Parser)]
#[command(name = "vw", version, about)]
struct Cli {
    /// Asset directory (bundled scans); default `$VW_ASSET_DIR` or the repository's `assets/`.
    #[arg(long, global = true)]
    assets: Option<PathBuf>,
    /// On an error, also print the backtrace (captured when `RUST_BACKTRACE=1` or
    /// `RUST_LIB_BACKTRACE=1` is set); `VW_BACKTRACE=1` does the same.
    #[arg(short, long, global = true)]
    verbose: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Generate, blend, load and preview terrain.
    #[command(subcommand)]
    Terrain(terrain::TerrainCommand),
    /// Drive the simulated V4W rock crawler.
    #[command(subcommand)]
    Sim(sim::SimCommand),
    /// Benchmarks.
    #[command(subcommand)]
    Bench(bench::BenchCommand),
    /// Evaluate approaches over the paper's stages and trials (Table I).
    Eval(eval::EvalArgs),
    /// Export an end-to-end policy as one ONNX graph with its deployment parameters.
    Export(export::ExportArgs),
    /// The policy and the simulator on the V4W's ROS 1 topics (built with `--features ros`).
    #[command(subcommand)]
    Ros(ros::RosCommand),
    /// The whole pipeline: terrains, encoder, PPO with curriculum, Table I (the main job).
    Reproduce(reproduce::ReproduceArgs),
    /// Drive one trial of an evaluation again and record it (rerun .rrd, GIF).
    Replay(replay::ReplayArgs),
    /// Train the PPO policy through the curriculum (checkpoints, --resume).
    Train(train::TrainArgs),
    /// Pretrain, evaluate and benchmark the SWAE elevation encoder.
    #[command(subcommand)]
    Swae(swae::SwaeCommand),
    /// Rewrite run configs and checkpoints of an earlier layout in today's (loading
    /// already reads them; this makes the files say so).
    Upgrade(upgrade::UpgradeArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let verbose = cli.verbose || std::env::var_os("VW_BACKTRACE").is_some_and(|v| v == "1");
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{}", error_report(&e, verbose));
            ExitCode::FAILURE
        }
    }
}

/// `error: <message>` and one `caused by:` line per cause the lines above do not already
/// say; the backtrace only when asked for, so that a shell with `RUST_BACKTRACE=1` set
/// does not bury the message.
fn error_report(e: &anyhow::Error, verbose: bool) -> String {
    let lines = distinct_causes(e.chain().map(|c| c.to_string()));
    let mut text = format!("error: {}", lines.first().map_or("", String::as_str));
    for cause in lines.iter().skip(1) {
        text.push_str(&format!("\n  caused by: {cause}"));
    }
    if verbose {
        let bt = e.backtrace();
        if bt.status() == std::backtrace::BacktraceStatus::Captured {
            text.push_str(&format!("\n\nbacktrace:\n{bt}"));
        } else {
            text.push_str("\n\n(no backtrace captured: set RUST_BACKTRACE=1 as well)");
        }
    }
    text
}

/// The messages of an error chain, outermost first, without those whose text the message
/// printed before them already contains: many errors show their source in their own
/// message ("terrain: cannot access p.toml: No such file or directory") and also return
/// it as `source()`, so each cause would otherwise print once per layer.
fn distinct_causes(chain: impl IntoIterator<Item = String>) -> Vec<String> {
    let mut kept: Vec<String> = Vec::new();
    for message in chain {
        if kept
            .last()
            .is_none_or(|last| !last.contains(message.as_str()))
        {
            kept.push(message);
        }
    }
    kept
}

fn run(cli: Cli) -> anyhow::Result<()> {
    let assets = cli.assets.unwrap_or_else(vw_terrain::asset_dir);
    match cli.command {
        Command::Terrain(cmd) => terrain::run(cmd, &assets),
        Command::Sim(cmd) => sim::run(cmd, &assets),
        Command::Bench(cmd) => bench::run(cmd, &assets),
        Command::Eval(args) => eval::run(&args, &assets),
        Command::Export(args) => export::run(&args, &assets),
        Command::Ros(cmd) => ros::run(cmd, &assets),
        Command::Swae(cmd) => swae::run(cmd, &assets),
        Command::Replay(args) => replay::run(&args, &assets),
        Command::Train(args) => train::run(&args, &assets),
        Command::Upgrade(args) => upgrade::upgrade(&args),
        Command::Reproduce(args) => reproduce::run(&args, &assets),
    }
}

#[cfg(test)]
mod tests {
    use super::distinct_causes;

    fn strings(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn a_cause_already_in_the_message_above_prints_once() {
        let chain = strings(&[
            "environment: terrain: cannot access p.toml: No such file or directory (os error 2)",
            "terrain: cannot access p.toml: No such file or directory (os error 2)",
            "cannot access p.toml: No such file or directory (os error 2)",
            "No such file or directory (os error 2)",
        ]);
        assert_eq!(distinct_causes(chain.clone()), chain[..1]);
    }

    #[test]
    fn causes_that_add_something_are_all_kept() {
        let chain = strings(&["cannot train", "cannot read config.toml", "expected `=`"]);
        assert_eq!(distinct_causes(chain.clone()), chain);
        // Kept after a new line too: only the line just above is compared.
        let mixed = strings(&["load failed: disk", "checkpoint", "disk"]);
        assert_eq!(distinct_causes(mixed.clone()), mixed);
    }
}
