//! `vw terrain ...`: terrain generation, blending, scans and previews.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand, ValueEnum};
use serde::Serialize;
use vw_terrain::{
    Curriculum, HeightRange, Heightmap, HeightmapStats, ImageGeometry, Scan, ScanSet,
    TerrainPreset, blend, load_heightmap, save_heightmap,
};
use vw_viz::ReliefFigure;

#[derive(Debug, Subcommand)]
pub enum TerrainCommand {
    /// Build the four curriculum stages and write each as PNG16, BMP, preview and preset.
    Stages(StagesArgs),
    /// Build one terrain from a preset.
    Generate(GenerateArgs),
    /// Blend two heightmap images: (1 - w) * start + w * end (paper eq. 1).
    Blend(BlendArgs),
    /// Load a real scan, fill its no-data cells, optionally crop to the rock field.
    Scan(ScanArgs),
    /// Write a shaded-relief PNG of a heightmap image.
    Preview(PreviewArgs),
    /// List the built-in presets and bundled scans.
    List,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum RuggedSource {
    /// The boulder-field generator (presets stage1..stage4).
    RockField,
    /// Patches of real testbed scan 19 (preset scan_patches).
    ScanPatches,
}

#[derive(Debug, Args)]
pub struct StagesArgs {
    /// Output directory.
    #[arg(long, default_value = "runs/terrain")]
    pub(crate) out: PathBuf,
    /// Override the presets' seed.
    #[arg(long)]
    pub(crate) seed: Option<u64>,
    /// Where the rugged end map comes from.
    #[arg(long, value_enum, default_value_t = RuggedSource::RockField)]
    pub(crate) source: RuggedSource,
}

#[derive(Debug, Args)]
pub struct GenerateArgs {
    /// Built-in preset name (see `vw terrain list`).
    #[arg(long, conflicts_with = "preset_file")]
    preset: Option<String>,
    /// A preset TOML file.
    #[arg(long)]
    preset_file: Option<PathBuf>,
    /// Override the preset's seed.
    #[arg(long)]
    seed: Option<u64>,
    /// Override the preset's curriculum weight (0 = flat, 1 = rugged).
    #[arg(long)]
    weight: Option<f32>,
    /// Output heightmap (.png = 16-bit, .bmp = 8-bit).
    #[arg(long)]
    out: PathBuf,
    /// Also write a shaded-relief preview PNG here.
    #[arg(long)]
    preview: Option<PathBuf>,
}

/// How to lay an image onto the ground.
#[derive(Debug, Args)]
pub struct GeometryArgs {
    /// Extent `X,Y` in metres.
    #[arg(long, value_parser = parse_pair, default_value = "3.1,1.3", allow_hyphen_values = true)]
    extent: (f32, f32),
    /// Height range `MIN,MAX` in metres (pixel 0 and full scale).
    #[arg(long, value_parser = parse_pair, default_value = "0,0.5", allow_hyphen_values = true)]
    height_range: (f32, f32),
}

impl GeometryArgs {
    fn geometry(&self) -> ImageGeometry {
        ImageGeometry {
            extent: [self.extent.0, self.extent.1],
            height_range: HeightRange {
                min: self.height_range.0,
                max: self.height_range.1,
            },
        }
    }
}

#[derive(Debug, Args)]
pub struct BlendArgs {
    /// Start image (`I_0`).
    #[arg(long)]
    start: PathBuf,
    /// End image (`I_N`).
    #[arg(long)]
    end: PathBuf,
    /// Weight w in [0, 1].
    #[arg(long)]
    weight: f32,
    #[command(flatten)]
    geometry: GeometryArgs,
    /// Output heightmap (.png = 16-bit, .bmp = 8-bit).
    #[arg(long)]
    out: PathBuf,
    /// Also write a shaded-relief preview PNG here.
    #[arg(long)]
    preview: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct ScanArgs {
    /// Scan file, or the name of a bundled testbed scan (`scan_19`).
    scan: String,
    /// Keep only the rock field.
    #[arg(long)]
    crop_field: bool,
    /// Output heightmap (.png = 16-bit, .bmp = 8-bit).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Shaded-relief preview PNG.
    #[arg(long)]
    preview: Option<PathBuf>,
}

#[derive(Debug, Args)]
pub struct PreviewArgs {
    /// Heightmap image (BMP or PNG).
    input: PathBuf,
    #[command(flatten)]
    geometry: GeometryArgs,
    /// Output PNG.
    #[arg(long)]
    out: PathBuf,
}

pub fn run(cmd: TerrainCommand, assets: &Path) -> Result<()> {
    match cmd {
        TerrainCommand::Stages(args) => stages(&args, assets),
        TerrainCommand::Generate(args) => generate(&args, assets),
        TerrainCommand::Blend(args) => blend_images(&args),
        TerrainCommand::Scan(args) => scan(&args, assets),
        TerrainCommand::Preview(args) => {
            let map = load_heightmap(&args.input, &args.geometry.geometry())?;
            let title = format!("{}", args.input.display());
            write_preview(&map, &args.out, &title, None)
        }
        TerrainCommand::List => list(assets),
    }
}

/// One line of the stage summary.
#[derive(Debug, Serialize)]
struct StageSummary {
    stage: usize,
    weight: f32,
    heightmap_png16: PathBuf,
    heightmap_bmp: PathBuf,
    preview: PathBuf,
    stats: HeightmapStats,
}

pub(crate) fn stages(args: &StagesArgs, assets: &Path) -> Result<()> {
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let curriculum = Curriculum::default();
    let mut summary = Vec::new();
    for stage in 1..=curriculum.len() {
        let mut preset = match args.source {
            RuggedSource::RockField => TerrainPreset::stage(stage)?,
            RuggedSource::ScanPatches => {
                let mut p = TerrainPreset::builtin("scan_patches")?;
                p.name = format!("scan_patches_stage{stage}");
                p.weight = curriculum.weight(stage)?;
                p
            }
        };
        if let Some(seed) = args.seed {
            preset.seed = seed;
        }
        let map = preset
            .build(assets)
            .with_context(|| format!("building stage {stage}"))?;
        let range = preset.height_range();
        let base = args.out.join(format!("stage{stage}"));
        let (png, bmp, preview) = (
            base.with_extension("png"),
            base.with_extension("bmp"),
            args.out.join(format!("stage{stage}_preview.png")),
        );
        save_heightmap(&map, &png, range, None)?;
        save_heightmap(&map, &bmp, range, None)?;
        std::fs::write(base.with_extension("toml"), preset.to_toml()?)?;
        let title = format!("{} (w = {:.2})", preset.description, preset.weight);
        // One colour scale for all stages, so the figures compare at a glance.
        write_preview(&map, &preview, &title, Some(range))?;
        let stats = map.stats();
        println!("stage {stage}  w={:.2}  {stats}", preset.weight);
        summary.push(StageSummary {
            stage,
            weight: preset.weight,
            heightmap_png16: png,
            heightmap_bmp: bmp,
            preview,
            stats,
        });
    }
    let json = args.out.join("stages.json");
    std::fs::write(&json, serde_json::to_string_pretty(&summary)?)?;
    println!(
        "wrote {} (heightmaps, previews, presets, summary)",
        args.out.display()
    );
    Ok(())
}

fn generate(args: &GenerateArgs, assets: &Path) -> Result<()> {
    let mut preset = match (&args.preset, &args.preset_file) {
        (Some(name), _) => TerrainPreset::builtin(name)?,
        (None, Some(file)) => TerrainPreset::from_file(file)?,
        (None, None) => bail!("give --preset NAME or --preset-file FILE (see `vw terrain list`)"),
    };
    if let Some(seed) = args.seed {
        preset.seed = seed;
    }
    if let Some(w) = args.weight {
        preset.weight = w;
    }
    let map = preset.build(assets)?;
    let range = preset.height_range();
    save_heightmap(&map, &args.out, range, None)?;
    println!("{}: {}", args.out.display(), map.stats());
    if let Some(p) = &args.preview {
        write_preview(
            &map,
            p,
            &format!("{} (w = {:.2})", preset.name, preset.weight),
            Some(range),
        )?;
    }
    Ok(())
}

fn blend_images(args: &BlendArgs) -> Result<()> {
    let geometry = args.geometry.geometry();
    let start = load_heightmap(&args.start, &geometry)?;
    let end = load_heightmap(&args.end, &geometry)?;
    let map = blend(&start, &end, args.weight)?;
    save_heightmap(&map, &args.out, geometry.height_range, None)?;
    println!("{}: {}", args.out.display(), map.stats());
    if let Some(p) = &args.preview {
        let r = geometry.height_range;
        write_preview(&map, p, &format!("blend w = {:.2}", args.weight), Some(r))?;
    }
    Ok(())
}

fn scan(args: &ScanArgs, assets: &Path) -> Result<()> {
    let set = ScanSet::testbed()?;
    let path = resolve_scan(&args.scan, &set, assets);
    let scan = Scan::load(&path, &set.config)?;
    let field = scan.field();
    println!(
        "{}: rock field {} x {} px at ({}, {}), {} no-data pixels filled",
        path.display(),
        field.width,
        field.height,
        field.col,
        field.row,
        scan.filled_pixels().len()
    );
    let map = if args.crop_field {
        scan.rock_field()?
    } else {
        scan.heightmap().clone()
    };
    println!("  {}", map.stats());
    if let Some(out) = &args.out {
        save_heightmap(&map, out, set.config.geometry.height_range, None)?;
    }
    if let Some(p) = &args.preview {
        write_preview(&map, p, &format!("{}", path.display()), None)?;
    }
    Ok(())
}

fn list(assets: &Path) -> Result<()> {
    println!("built-in terrain presets:");
    for name in TerrainPreset::builtin_names() {
        let p = TerrainPreset::builtin(name)?;
        println!("  {name:<18} w={:.2}  {}", p.weight, p.description);
    }
    let set = ScanSet::testbed()?;
    println!(
        "bundled scans ({}): {}",
        set.description,
        set.paths(assets).len()
    );
    for path in set.paths(assets) {
        let mark = if path.exists() { "" } else { "  (missing)" };
        println!("  {}{mark}", path.display());
    }
    Ok(())
}

/// A bundled scan name (`scan_19`) or a path.
fn resolve_scan(name: &str, set: &ScanSet, assets: &Path) -> PathBuf {
    let file = if name.ends_with(".bmp") {
        name.to_string()
    } else {
        format!("{name}.bmp")
    };
    set.paths(assets)
        .into_iter()
        .find(|p| p.file_name().is_some_and(|f| f.to_string_lossy() == file))
        .unwrap_or_else(|| PathBuf::from(name))
}

fn write_preview(
    map: &Heightmap,
    path: &Path,
    title: &str,
    range: Option<HeightRange>,
) -> Result<()> {
    let mut fig = ReliefFigure::new(map).title(title);
    if let Some(r) = range {
        fig = fig.height_range(r.min, r.max);
    }
    fig.save_png(path)
        .with_context(|| format!("writing preview {}", path.display()))
}

fn parse_pair(s: &str) -> std::result::Result<(f32, f32), String> {
    let (a, b) = s
        .split_once(',')
        .ok_or_else(|| format!("expected `A,B`, got `{s}`"))?;
    let parse = |v: &str| v.trim().parse::<f32>().map_err(|e| format!("`{v}`: {e}"));
    Ok((parse(a)?, parse(b)?))
}
