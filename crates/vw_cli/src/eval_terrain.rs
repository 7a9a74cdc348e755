//! `vw eval --terrain ...`: the evaluation on each of a set of terrains (real scans,
//! scan sets, presets), one Table I per terrain plus a summary.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use indicatif::{ProgressBar, ProgressStyle};
use vw_env::TerrainChoice;
use vw_eval::{EvalConfig, PolicyFactory, TerrainCase, evaluate_terrains, write_terrain_reports};
use vw_terrain::{ScanSet, TerrainPreset};

/// Expands `--terrain` items into cases: a `.bmp`/`.png` file is a scan (cleaned,
/// cropped to its rock field); a `.toml` file is a scan set (with `directory` and
/// `files`) or a terrain preset; a bare name is a built-in scan set (`testbed`) or a
/// built-in preset.
pub fn terrain_cases(items: &[String], assets: &Path) -> Result<Vec<TerrainCase>> {
    let mut cases = Vec::new();
    for item in items.iter().map(|s| s.trim()).filter(|s| !s.is_empty()) {
        let path = from_cwd(item)?;
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("bmp" | "png") => cases.push(scan_case(&path)),
            Some("toml") => {
                let text = std::fs::read_to_string(&path)
                    .with_context(|| format!("reading {}", path.display()))?;
                if text.contains("files") && text.contains("directory") {
                    let set = ScanSet::from_toml(&text, item)?;
                    cases.extend(set_cases(&set, assets));
                } else {
                    TerrainPreset::from_toml(&text, item)?;
                    cases.push(TerrainCase {
                        name: stem(&path),
                        terrain: TerrainChoice::PresetFile { path },
                    });
                }
            }
            Some(other) => bail!(
                "--terrain {item}: unknown file type .{other} (use a .bmp/.png scan, a .toml \
                 scan set or preset, or a built-in name)"
            ),
            None => match ScanSet::builtin(item) {
                Ok(set) => cases.extend(set_cases(&set, assets)),
                Err(_) => {
                    TerrainPreset::builtin(item).with_context(|| {
                        format!("--terrain {item}: not a file, scan set (testbed) or preset")
                    })?;
                    cases.push(TerrainCase {
                        name: item.to_string(),
                        terrain: TerrainChoice::Preset { name: item.into() },
                    });
                }
            },
        }
    }
    if cases.is_empty() {
        bail!("--terrain names no terrain");
    }
    let mut names: Vec<&str> = cases.iter().map(|c| c.name.as_str()).collect();
    names.sort_unstable();
    if let Some(w) = names.windows(2).find(|w| w[0] == w[1]) {
        bail!("--terrain names `{}` twice", w[0]);
    }
    Ok(cases)
}

/// A file named on the command line is the user's, relative to the working directory
/// (the env config resolves relative paths against the asset directory, which suits
/// paths written in config files); one that is not there relative to it is left as
/// given, so `terrain/testbed/scan_19.bmp` still finds the bundled scan.
fn from_cwd(item: &str) -> Result<PathBuf> {
    let path = PathBuf::from(item);
    if path.is_relative() && path.exists() {
        return std::path::absolute(&path).with_context(|| format!("--terrain {item}"));
    }
    Ok(path)
}

fn stem(path: &Path) -> String {
    path.file_stem()
        .map_or_else(|| "terrain".into(), |s| s.to_string_lossy().into_owned())
}

fn scan_case(path: &Path) -> TerrainCase {
    TerrainCase {
        name: stem(path),
        terrain: TerrainChoice::Scan {
            path: path.to_path_buf(),
            config: vw_terrain::ScanConfig::default(),
            clean: vw_terrain::CleanConfig::default(),
        },
    }
}

fn set_cases(set: &ScanSet, assets: &Path) -> Vec<TerrainCase> {
    set.paths(assets)
        .into_iter()
        .map(|path| TerrainCase {
            name: stem(&path),
            terrain: TerrainChoice::Scan {
                path,
                config: set.config.clone(),
                clean: set.clean,
            },
        })
        .collect()
}

/// Evaluates `approaches` on every terrain `items` names; writes `out/<terrain>/report.*`
/// and `out/summary.{md,csv,json}` and prints the summary.
pub fn run_terrains(
    config: &EvalConfig,
    items: &[String],
    approaches: &[&dyn PolicyFactory],
    assets: &Path,
    out: &Path,
) -> Result<()> {
    let cases = terrain_cases(items, assets)?;
    let total =
        (cases.len() * config.trials * config.repeats * config.stages.len() * approaches.len())
            as u64;
    let bar = ProgressBar::new(total).with_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} trials  {elapsed} (eta {eta})")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let started = std::time::Instant::now();
    let results = evaluate_terrains(config, &cases, approaches, assets, &|| bar.inc(1))?;
    bar.finish_and_clear();
    println!(
        "evaluated {total} trials on {} terrains in {:.1} s",
        cases.len(),
        started.elapsed().as_secs_f64()
    );
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let summary = write_terrain_reports(&results, out)?;
    print!("{}", vw_eval::terrain_summary_markdown(&results));
    println!("\nwrote {} and one report per terrain", summary.display());
    Ok(())
}
