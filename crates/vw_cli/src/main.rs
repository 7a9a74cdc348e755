//! `vw`: the Vertiwheel command line.

mod terrain;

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
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    let assets = cli.assets.unwrap_or_else(vw_terrain::asset_dir);
    match cli.command {
        Command::Terrain(cmd) => terrain::run(cmd, &assets),
    }
}
