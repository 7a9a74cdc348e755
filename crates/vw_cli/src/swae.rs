//! `vw swae ...`: SWAE elevation-encoder data sets, pretraining, evaluation and benchmark.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use vw_swae::dataset::{build_sources, dataset_paths, fingerprint};
use vw_swae::eval::reconstruct;
use vw_swae::swae_dir::{CONFIG_FILE, load_checkpoint};
use vw_swae::{
    CropDataset, Device, EpochRecord, EvalReport, FrozenEncoder, SwaeConfig, TrainingSummary,
    evaluate, generate_datasets, save_checkpoint, train,
};
use vw_viz::palette::{BLUE, GREEN, ORANGE, RED};
use vw_viz::{ChartOptions, Colormap, Curve, Panel, TileOptions, TilePair, YAxis};

use crate::bench_clock::median;

#[derive(Debug, Subcommand)]
pub enum SwaeCommand {
    /// Sample the training and held-out crop sets and write them as `.vwcrops` files.
    Dataset(DatasetArgs),
    /// Pretrain the encoder; writes the checkpoint, config, training log (CSV + PNG) and
    /// the held-out evaluation.
    Train(TrainArgs),
    /// Held-out reconstruction RMSE (m) vs the crop-mean baseline, and a PNG of crops beside
    /// their reconstructions.
    Eval(EvalArgs),
    /// Encoder forward cost (microseconds per crop) at several batch sizes: burn against
    /// the fast kernel, and the fast kernel stage by stage.
    Bench(BenchArgs),
    /// Print the default configuration (TOML).
    Config,
}

#[derive(Debug, Args)]
pub struct DatasetArgs {
    /// Config TOML (its `[dataset]` and `seed` are used); default: the built-in defaults.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Output directory (`train.vwcrops`, `heldout.vwcrops`).
    #[arg(long, default_value = "runs/swae-data")]
    out: PathBuf,
}

#[derive(Debug, Args)]
pub struct TrainArgs {
    /// Config TOML; default: the built-in defaults (those of the bundled encoder).
    #[arg(long)]
    pub(crate) config: Option<PathBuf>,
    /// Crop set directory: loaded if it holds both `.vwcrops` files, else sampled and saved
    /// there. Without it the crops are sampled in memory.
    #[arg(long)]
    pub(crate) data: Option<PathBuf>,
    /// Checkpoint directory to write.
    #[arg(long, default_value = "runs/swae")]
    pub(crate) out: PathBuf,
    /// Override the config's epochs.
    #[arg(long)]
    pub(crate) epochs: Option<usize>,
    /// Override the config's seed.
    #[arg(long)]
    pub(crate) seed: Option<u64>,
    /// No progress bar.
    #[arg(long)]
    pub(crate) quiet: bool,
}

#[derive(Debug, Args)]
pub struct EvalArgs {
    /// Checkpoint directory; default the bundled encoder, `<assets>/swae`.
    #[arg(long)]
    model: Option<PathBuf>,
    /// Crop set directory holding `heldout.vwcrops`; default: re-sample the held-out set
    /// the checkpoint's config describes (same seed, same crops).
    #[arg(long)]
    data: Option<PathBuf>,
    /// Where to write `eval.md`, `eval.json` and `reconstructions.png`; default the
    /// checkpoint directory.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Crops shown in the PNG.
    #[arg(long, default_value_t = 8)]
    show: usize,
}

#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Checkpoint directory; default the bundled encoder.
    #[arg(long)]
    model: Option<PathBuf>,
    /// Batch sizes to time.
    #[arg(long, value_delimiter = ',', default_value = "1,16,64")]
    batches: Vec<usize>,
    /// Timed seconds per batch size, shared by the repeats of both paths and the stage
    /// profile.
    #[arg(long, default_value_t = 3.0)]
    seconds: f64,
    /// Worker threads for the tensor backend (1 = one core; the fast kernel always runs
    /// on the calling thread).
    #[arg(long, default_value_t = 1)]
    threads: usize,
    /// Timed repeats per batch size and path (the table shows their median).
    #[arg(long, default_value_t = 7)]
    repeats: usize,
}

pub fn run(cmd: SwaeCommand, assets: &Path) -> Result<()> {
    match cmd {
        SwaeCommand::Dataset(a) => dataset(&a, assets),
        SwaeCommand::Train(a) => train_cmd(&a, assets),
        SwaeCommand::Eval(a) => eval_cmd(&a, assets),
        SwaeCommand::Bench(a) => bench(&a, assets),
        SwaeCommand::Config => {
            print!("{}", SwaeConfig::default().to_toml()?);
            Ok(())
        }
    }
}

fn load_config(path: Option<&Path>) -> Result<SwaeConfig> {
    Ok(match path {
        Some(p) => SwaeConfig::from_file(p)?,
        None => SwaeConfig::default(),
    })
}

fn sample_sets(config: &SwaeConfig, assets: &Path) -> Result<(CropDataset, CropDataset)> {
    let t = Instant::now();
    let sets = generate_datasets(&config.dataset, assets, config.seed)
        .context("sampling crops from the stage terrains and scans")?;
    eprintln!(
        "sampled {} training + {} held-out crops in {:.1} s",
        sets.0.len(),
        sets.1.len(),
        t.elapsed().as_secs_f64()
    );
    Ok(sets)
}

fn dataset(a: &DatasetArgs, assets: &Path) -> Result<()> {
    let config = load_config(a.config.as_deref())?;
    let (train_set, heldout) = sample_sets(&config, assets)?;
    std::fs::create_dir_all(&a.out).with_context(|| format!("creating {}", a.out.display()))?;
    let (tp, hp) = dataset_paths(&a.out);
    train_set.save(&tp)?;
    heldout.save(&hp)?;
    println!("wrote {} and {}", tp.display(), hp.display());
    Ok(())
}

fn matches_config(set: &CropDataset, config: &SwaeConfig, want: usize) -> bool {
    set.size() == config.dataset.crop.size && set.seed() == config.seed && set.len() == want
}

pub(crate) fn train_cmd(a: &TrainArgs, assets: &Path) -> Result<()> {
    let mut config = load_config(a.config.as_deref())?;
    if let Some(e) = a.epochs {
        config.train.epochs = e;
    }
    if let Some(s) = a.seed {
        config.seed = s;
    }
    config.validate()?;
    let (train_set, heldout) = match &a.data {
        Some(dir) => load_or_sample_sets(dir, &config, assets)?,
        None => sample_sets(&config, assets)?,
    };

    let bs = config.train.batch_size.min(train_set.len());
    let total = (train_set.len() / bs.max(1) * config.train.epochs) as u64;
    let bar = progress_bar(total, a.quiet)?;
    let device = Device::default();
    let trained = train(&config, &train_set, Some(&heldout), &device, |p| {
        bar.set_position(p.step as u64);
        if p.step % 10 == 0 {
            bar.set_message(format!(
                "epoch {}/{} loss {:.4} (mse {:.4}, swd {:.4})",
                p.epoch, p.epochs, p.last.loss, p.last.mse, p.last.swd
            ));
        }
    })?;
    bar.finish_and_clear();
    let last = trained.log.last().context("no epoch ran")?;
    let summary = TrainingSummary {
        epochs: config.train.epochs,
        steps: last.steps,
        train_crops: train_set.len(),
        final_loss: last.losses.loss,
        heldout_rmse_m: last.heldout_rmse_m,
        wall_s: trained.wall_s,
        vw_swae_version: env!("CARGO_PKG_VERSION").into(),
        terrain_fingerprint: format!("{:016x}", train_set.terrain_fingerprint()),
    };
    save_checkpoint(&a.out, &config, &trained.model, &trained.norm, summary)?;
    write_log(&a.out, &trained.log)?;
    print_epochs(&trained.log);
    let report = evaluate(&trained.model, &config.model, &heldout, &device)?;
    write_eval(
        &a.out,
        &report,
        &config,
        &trained.model,
        &heldout,
        8,
        &device,
    )?;
    println!(
        "trained in {:.1} s; held-out RMSE {:.1} mm vs crop-mean baseline {:.1} mm; wrote {}",
        trained.wall_s,
        report.overall.rmse_m * 1e3,
        report.overall.mean_baseline_rmse_m * 1e3,
        a.out.display()
    );
    Ok(())
}

/// The crop sets in `dir` if it holds both (refused unless they match `config` and the
/// current terrain), else freshly sampled ones, saved there.
fn load_or_sample_sets(
    dir: &Path,
    config: &SwaeConfig,
    assets: &Path,
) -> Result<(CropDataset, CropDataset)> {
    let (tp, hp) = dataset_paths(dir);
    if !(tp.exists() && hp.exists()) {
        let (t, h) = sample_sets(config, assets)?;
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        t.save(&tp)?;
        h.save(&hp)?;
        return Ok((t, h));
    }
    let t = CropDataset::load(&tp)?;
    let h = CropDataset::load(&hp)?;
    if !matches_config(&t, config, config.dataset.train_crops)
        || !matches_config(&h, config, config.dataset.heldout_crops)
    {
        bail!(
            "the crop sets in {} (seed {}, {} + {} crops of {}) do not match the \
             config (seed {}, {} + {} of {}); use another --data directory",
            dir.display(),
            t.seed(),
            t.len(),
            h.len(),
            t.size(),
            config.seed,
            config.dataset.train_crops,
            config.dataset.heldout_crops,
            config.dataset.crop.size
        );
    }
    let (sources, _) = build_sources(&config.dataset, assets)?;
    let now = fingerprint(&sources);
    if t.terrain_fingerprint() != now || h.terrain_fingerprint() != now {
        bail!(
            "the crop sets in {} were sampled from other terrain (fingerprint \
             {:016x}, the current stages and scans give {now:016x}); delete them \
             or use another --data directory",
            dir.display(),
            t.terrain_fingerprint()
        );
    }
    eprintln!(
        "loaded {} + {} crops from {}",
        t.len(),
        h.len(),
        dir.display()
    );
    Ok((t, h))
}

/// The training progress bar over `total` steps (hidden with `--quiet`).
fn progress_bar(total: u64, quiet: bool) -> Result<ProgressBar> {
    let bar = if quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(total)
    };
    bar.set_style(
        ProgressStyle::with_template(
            "{elapsed_precise} [{bar:30}] {pos}/{len} steps, ETA {eta} {msg}",
        )?
        .progress_chars("=> "),
    );
    Ok(bar)
}

/// One line per epoch on stderr: losses, RMSE, wall time.
fn print_epochs(log: &[EpochRecord]) {
    for r in log {
        eprintln!(
            "epoch {:>3}: loss {:.4}  mse {:.4}  swd {:.4}  train RMSE {:.1} mm  held-out {:.1} mm  ({:.0} s)",
            r.epoch,
            r.losses.loss,
            r.losses.mse,
            r.losses.swd,
            r.train_rmse_m * 1e3,
            r.heldout_rmse_m.unwrap_or(f32::NAN) * 1e3,
            r.wall_s
        );
    }
}

fn write_log(dir: &Path, log: &[EpochRecord]) -> Result<()> {
    let mut csv = String::from(EpochRecord::CSV_HEADER);
    csv.push('\n');
    for r in log {
        csv.push_str(&r.csv_line());
        csv.push('\n');
    }
    let p = dir.join("train_log.csv");
    std::fs::write(&p, csv).with_context(|| format!("writing {}", p.display()))?;
    loss_png(&dir.join("loss.png"), log)
}

/// Reads one number from a log record.
type Metric = fn(&EpochRecord) -> f32;

/// Loss terms (log scale) and RMSE (mm) per epoch, side by side.
fn loss_png(path: &Path, log: &[EpochRecord]) -> Result<()> {
    let x_range = (1.0, log.len().max(2) as f32);
    let curve = |name: &str, rgb: [u8; 3], f: Metric| Curve {
        name: name.into(),
        rgb,
        points: log.iter().map(|r| (r.epoch as f32, f(r))).collect(),
    };
    let loss = Panel {
        title: "SWAE training loss".into(),
        x_desc: "epoch".into(),
        y_desc: Some("loss (log)".into()),
        x_range,
        y_axis: YAxis::Log,
        y_label_area: Some(60),
        curves: vec![
            curve("total loss", BLUE, |r| r.losses.loss),
            curve("MSE (scaled)", ORANGE, |r| r.losses.mse),
            curve("sliced W2^2", GREEN, |r| r.losses.swd),
        ],
    };
    let heldout = log
        .iter()
        .filter_map(|r| r.heldout_rmse_m.map(|v| (r.epoch as f32, v * 1e3)));
    let rmse = Panel {
        title: "Reconstruction RMSE".into(),
        x_desc: "epoch".into(),
        y_desc: Some("RMSE (mm)".into()),
        x_range,
        y_axis: YAxis::FromZero,
        y_label_area: Some(50),
        curves: vec![
            curve("training (epoch mean)", BLUE, |r| r.train_rmse_m * 1e3),
            Curve {
                name: "held-out (end of epoch)".into(),
                rgb: RED,
                points: heldout.collect(),
            },
        ],
    };
    vw_viz::save_chart_png(path, &[loss, rmse], &ChartOptions::default())
        .with_context(|| format!("drawing {}", path.display()))
}

/// Crops (top row) above their reconstructions (bottom row), each pair on its own colour
/// range, with the pair's RMSE.
fn reconstructions_png(path: &Path, set: &CropDataset, recon: &[f32], show: usize) -> Result<()> {
    let n = show.min(set.len()).max(1);
    let len = set.crop_len();
    // Spread the shown crops over the set (it is in sampling order, sources mixed).
    let pairs: Vec<TilePair<'_>> = (0..n)
        .map(|k| k * set.len() / n)
        .map(|i| {
            let crop = set.crop(i);
            let rec = &recon[i * len..(i + 1) * len];
            let lo = crop.iter().copied().fold(f32::INFINITY, f32::min);
            let hi = crop.iter().copied().fold(f32::NEG_INFINITY, f32::max);
            let rmse = (crop
                .iter()
                .zip(rec)
                .map(|(a, b)| (a - b).powi(2))
                .sum::<f32>()
                / len as f32)
                .sqrt();
            let name = &set.source_names()[usize::from(set.sources()[i])];
            TilePair {
                top: crop,
                bottom: rec,
                top_caption: format!("{name} {:.0} mm", (hi - lo) * 1e3),
                bottom_caption: format!("RMSE {:.1} mm", rmse * 1e3),
            }
        })
        .collect();
    let opts = TileOptions {
        size: set.size(),
        scale: 3,
        title: "Held-out crops (top) and SWAE reconstructions (bottom); heading up, colours \
                per pair"
            .into(),
        row_labels: ["crop".into(), "reconstruction".into()],
        colormap: Colormap::Viridis,
    };
    vw_viz::save_tile_pairs_png(path, &pairs, &opts)
        .with_context(|| format!("drawing {}", path.display()))
}

fn write_eval(
    dir: &Path,
    report: &EvalReport,
    config: &SwaeConfig,
    model: &vw_swae::Swae,
    heldout: &CropDataset,
    show: usize,
    device: &Device,
) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let md = format!(
        "# SWAE held-out reconstruction\n\n{} held-out crops of {} x {} cells ({} m cells), \
         seed {}; heights relative to the ground under the vehicle.\n\n{}\n\
         The crop-mean baseline predicts every cell as its crop's mean height; the zero \
         baseline predicts the ground height under the vehicle.\n",
        heldout.len(),
        heldout.size(),
        heldout.size(),
        config.dataset.crop.cell_size,
        heldout.seed(),
        report.to_markdown()
    );
    std::fs::write(dir.join("eval.md"), md).context("writing eval.md")?;
    std::fs::write(dir.join("eval.json"), serde_json::to_string_pretty(report)?)
        .context("writing eval.json")?;
    let recon = reconstruct(
        model,
        &config.model,
        heldout.crops(),
        heldout.size(),
        device,
    )?;
    reconstructions_png(&dir.join("reconstructions.png"), heldout, &recon, show)
}

fn eval_cmd(a: &EvalArgs, assets: &Path) -> Result<()> {
    let dir = a
        .model
        .clone()
        .unwrap_or_else(|| vw_swae::bundled_encoder_dir(assets));
    let device = Device::default();
    let ck = load_checkpoint(&dir, &device)
        .with_context(|| format!("loading the checkpoint in {}", dir.display()))?;
    let heldout = match &a.data {
        Some(d) => CropDataset::load(dataset_paths(d).1)?,
        None => {
            eprintln!(
                "re-sampling the held-out set of {}",
                dir.join(CONFIG_FILE).display()
            );
            sample_sets(&ck.config, assets)?.1
        }
    };
    if heldout.size() != ck.manifest.crop_size {
        bail!(
            "held-out crops are {0} x {0}, the encoder takes {1} x {1}",
            heldout.size(),
            ck.manifest.crop_size
        );
    }
    let report = evaluate(&ck.model, &ck.config.model, &heldout, &device)?;
    let out = a.out.clone().unwrap_or_else(|| dir.clone());
    write_eval(
        &out, &report, &ck.config, &ck.model, &heldout, a.show, &device,
    )?;
    print!("{}", report.to_markdown());
    println!(
        "wrote {}/eval.md, eval.json, reconstructions.png",
        out.display()
    );
    Ok(())
}

fn bench(a: &BenchArgs, assets: &Path) -> Result<()> {
    let dir = a
        .model
        .clone()
        .unwrap_or_else(|| vw_swae::bundled_encoder_dir(assets));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.threads.max(1))
        .build()?;
    let repeats = a.repeats.max(1);
    // Each batch size: `repeats` slots per path, then one for the stage profile.
    let slot = a.seconds / (2 * repeats + 1) as f64;
    pool.install(|| -> Result<()> {
        let enc = FrozenEncoder::load(&dir)
            .with_context(|| format!("loading the encoder in {}", dir.display()))?;
        println!(
            "SWAE encoder forward, {0}x{0} crop -> latent {1}: burn ({2} backend thread(s)) vs \
             the fast kernel ({3}, one thread); wall-clock us per crop, median of {repeats} \
             repeats of >= {4:.2} s, the two paths alternating:",
            enc.crop_size(),
            enc.latent(),
            a.threads.max(1),
            enc.kernel(),
            slot,
        );
        println!("| batch | burn | fast | burn / fast |\n|---|---|---|---|");
        let mut profiles = Vec::new();
        for &b in &a.batches {
            if b == 0 {
                continue;
            }
            // Deterministic bumpy crops (m).
            let crops: Vec<f32> = (0..b * enc.crop_len())
                .map(|i| 0.1 * ((i as f32) * 0.37).sin() * ((i as f32) * 0.011).cos())
                .collect();
            let mut out = vec![0.0f32; b * enc.latent()];
            for _ in 0..3 {
                enc.encode_batch_reference_into(&crops, b, &mut out)?;
                enc.encode_batch_into(&crops, b, &mut out)?;
            }
            let (mut burn, mut fast) = (Vec::new(), Vec::new());
            for _ in 0..repeats {
                burn.push(per_crop(slot, b, || {
                    enc.encode_batch_reference_into(&crops, b, &mut out)
                })?);
                fast.push(per_crop(slot, b, || {
                    enc.encode_batch_into(&crops, b, &mut out)
                })?);
            }
            let (burn, fast) = (median(&mut burn), median(&mut fast));
            println!("| {b} | {burn:.1} | {fast:.1} | {:.1} |", burn / fast);
            // Stage times of the fast kernel, summed over the calls of one slot.
            let mut times = vw_swae::LayerTimes::default();
            let (t, mut calls) = (Instant::now(), 0usize);
            while t.elapsed().as_secs_f64() < slot || calls < 3 {
                times.add(&enc.encode_batch_profiled(&crops, b, &mut out)?);
                calls += 1;
            }
            profiles.push((b, times, calls * b));
        }
        print_stages(&profiles);
        Ok(())
    })
}

/// Wall-clock us per crop of `f` (one call = `b` crops), called for at least
/// `seconds` and 3 times.
fn per_crop(seconds: f64, b: usize, mut f: impl FnMut() -> vw_swae::Result<()>) -> Result<f64> {
    let t = Instant::now();
    let mut calls = 0u64;
    while t.elapsed().as_secs_f64() < seconds || calls < 3 {
        f()?;
        calls += 1;
    }
    Ok(t.elapsed().as_secs_f64() * 1e6 / (calls as f64 * b as f64))
}

/// The fast kernel's stage table: `(batch, summed times, crops timed)` per batch size.
fn print_stages(profiles: &[(usize, vw_swae::LayerTimes, usize)]) {
    if let Some((_, first, _)) = profiles.first() {
        println!("\nFast kernel by stage (us per crop, mean over one slot of calls):");
        let head: Vec<String> = profiles
            .iter()
            .map(|(b, _, _)| format!("batch {b}"))
            .collect();
        println!("| stage | {} |", head.join(" | "));
        println!("|---|{}", "---|".repeat(profiles.len()));
        let us = |d: std::time::Duration, n: usize| d.as_secs_f64() * 1e6 / n as f64;
        for (k, (name, _)) in first.stages().iter().enumerate() {
            let row: Vec<String> = profiles
                .iter()
                .map(|(_, t, n)| format!("{:.2}", us(t.stages()[k].1, *n)))
                .collect();
            println!("| {name} | {} |", row.join(" | "));
        }
        let row: Vec<String> = profiles
            .iter()
            .map(|(_, t, n)| format!("{:.2}", us(t.total(), *n)))
            .collect();
        println!("| total | {} |", row.join(" | "));
    }
}
