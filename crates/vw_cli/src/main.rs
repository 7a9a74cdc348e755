//! `vw`: the Vertiwheel command line.

mod bench;
mod bench_env;
mod bench_ppo;
mod eval;
mod reproduce;
mod sim;
mod swae;
mod terrain;
mod train;

use std::path::PathBuf;

use clap::{Parser, Subcommand};

/// Vertiwheel: learning wheeled mobility on vertically challenging terrain.
#[derive(Debug, Parser)]
#[command(name = "vw", version, about)]
struct Cli {
    /// Asset directory (bundled scans); default `$VW_ASSET_DIR` or the repository's `assets/`.
    #[arg(long, global = true)]
    assets: Option<PathBuf>,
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
    /// The whole pipeline: terrains, encoder, PPO with curriculum, Table I (the main job).
    Reproduce(reproduce::ReproduceArgs),
    /// Train the PPO policy through the curriculum (checkpoints, --resume).
    Train(train::TrainArgs),
    /// Pretrain, evaluate and benchmark the SWAE elevation encoder.
    #[command(subcommand)]
    Swae(swae::SwaeCommand),
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    let assets = cli.assets.unwrap_or_else(vw_terrain::asset_dir);
    match cli.command {
        Command::Terrain(cmd) => terrain::run(cmd, &assets),
        Command::Sim(cmd) => sim::run(cmd, &assets),
        Command::Bench(cmd) => bench::run(cmd, &assets),
        Command::Eval(args) => eval::run(&args, &assets),
        Command::Swae(cmd) => swae::run(cmd, &assets),
        Command::Train(args) => train::run(&args, &assets),
        Command::Reproduce(args) => reproduce::run(&args, &assets),
    }
}
