//! One evaluation per terrain of a set (real scans, presets): a Table I per terrain and a
//! summary of successes summed over the stages, with the task lengths each terrain gave.

use std::path::{Path, PathBuf};

use serde::Serialize;
use vw_env::TerrainChoice;
use vw_terrain::Heightmap;

use crate::approach::PolicyFactory;
use crate::error::{Result, io_err};
use crate::evaluate::{EvalConfig, EvalReport, evaluate};
use crate::report::{markdown, write_report};

/// One terrain to evaluate on.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TerrainCase {
    /// Short name (a file stem): the report's sub-directory.
    pub name: String,
    /// What the environment builds.
    pub terrain: TerrainChoice,
}

/// The start-to-goal distances (m) of a terrain's tasks, over every stage.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TaskLengths {
    /// Tasks counted.
    pub tasks: usize,
    /// Shortest.
    pub min: f32,
    /// Median.
    pub median: f32,
    /// Longest.
    pub max: f32,
}

impl TaskLengths {
    /// The distances of the drawn tasks (first run of each) of the report's first approach.
    pub fn of(report: &EvalReport) -> Self {
        let mut d: Vec<f32> = report
            .approaches
            .first()
            .into_iter()
            .flat_map(|a| &a.stages)
            .flat_map(|s| &s.trial_results)
            .filter(|t| t.repeat == 0)
            .map(|t| t.task.distance())
            .collect();
        d.sort_by(f32::total_cmp);
        let at = |q: f32| d.get(((d.len().max(1) - 1) as f32 * q) as usize).copied();
        Self {
            tasks: d.len(),
            min: at(0.0).unwrap_or(f32::NAN),
            median: at(0.5).unwrap_or(f32::NAN),
            max: at(1.0).unwrap_or(f32::NAN),
        }
    }
}

/// One terrain's evaluation.
#[derive(Debug, Clone, Serialize)]
pub struct TerrainResult {
    /// The terrain.
    pub case: TerrainCase,
    /// Its Table I.
    pub report: EvalReport,
    /// Its tasks' lengths.
    pub task_lengths: TaskLengths,
    /// The stage terrains, for the trajectory figures.
    #[serde(skip)]
    pub terrains: Vec<(usize, Heightmap)>,
}

/// Evaluates `approaches` on every terrain of `cases` with `config` (its env's terrain
/// replaced by each case's), the same seeded trials on each.
pub fn evaluate_terrains(
    config: &EvalConfig,
    cases: &[TerrainCase],
    approaches: &[&dyn PolicyFactory],
    assets: &Path,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<TerrainResult>> {
    cases
        .iter()
        .map(|case| {
            let mut cfg = config.clone();
            cfg.env.terrain = case.terrain.clone();
            let (report, terrains) = evaluate(&cfg, approaches, assets, progress)?;
            Ok(TerrainResult {
                case: case.clone(),
                task_lengths: TaskLengths::of(&report),
                report,
                terrains,
            })
        })
        .collect()
}

/// The summary table: per terrain, the task lengths and each approach's successes per
/// stage and summed; a last row sums every terrain.
pub fn terrain_summary_markdown(results: &[TerrainResult]) -> String {
    let Some(first) = results.first() else {
        return "No terrain evaluated.\n".into();
    };
    let names: Vec<&str> = first
        .report
        .approaches
        .iter()
        .map(|a| a.name.as_str())
        .collect();
    let stages = &first.report.config.stages;
    let mut out = format!(
        "Successes per stage ({}) and summed, {} tasks per stage; task lengths in m \
         (min / median / max).\n\n| terrain | task length |",
        stages
            .iter()
            .map(|s| format!("stage {s}"))
            .collect::<Vec<_>>()
            .join(", "),
        first.report.config.trials
    );
    for n in &names {
        out.push_str(&format!(" {n} |"));
    }
    out.push_str(&format!("\n|---|---|{}\n", "---|".repeat(names.len())));
    let mut totals = vec![0usize; names.len()];
    let mut runs = 0;
    for r in results {
        let l = r.task_lengths;
        out.push_str(&format!(
            "| {} | {:.2} / {:.2} / {:.2} |",
            r.case.name, l.min, l.median, l.max
        ));
        for (k, a) in r.report.approaches.iter().enumerate() {
            let per: Vec<String> = a.stages.iter().map(|s| s.successes.to_string()).collect();
            let sum: usize = a.stages.iter().map(|s| s.successes).sum();
            totals[k] += sum;
            out.push_str(&format!(" {} = **{sum}** |", per.join(" + ")));
        }
        runs += r
            .report
            .approaches
            .first()
            .map_or(0, |a| a.stages.iter().map(|s| s.trials).sum::<usize>());
        out.push('\n');
    }
    out.push_str(&format!("| all ({runs} runs each) | |"));
    for t in totals {
        out.push_str(&format!(" **{t}** |"));
    }
    out.push('\n');
    out
}

/// The summary as CSV: one row per terrain, approach and stage.
pub fn terrain_summary_csv(results: &[TerrainResult]) -> String {
    let mut out = String::from(
        "terrain,approach,stage,successes,trials,task_length_min,task_length_median,task_length_max\n",
    );
    for r in results {
        let l = r.task_lengths;
        for a in &r.report.approaches {
            for s in &a.stages {
                out.push_str(&format!(
                    "{},{},{},{},{},{:.3},{:.3},{:.3}\n",
                    r.case.name, a.name, s.stage, s.successes, s.trials, l.min, l.median, l.max
                ));
            }
        }
    }
    out
}

/// Writes each terrain's report under `dir/<name>/` and `summary.md`, `summary.csv` and
/// `summary.json` in `dir`; returns the summary's Markdown path.
pub fn write_terrain_reports(results: &[TerrainResult], dir: &Path) -> Result<PathBuf> {
    for r in results {
        let sub = dir.join(&r.case.name);
        std::fs::create_dir_all(&sub).map_err(io_err(&sub))?;
        write_report(&r.report, &r.terrains, &sub)?;
    }
    let mut md = terrain_summary_markdown(results);
    for r in results {
        md.push_str(&format!("\n## {}\n\n{}", r.case.name, markdown(&r.report)));
    }
    let path = dir.join("summary.md");
    std::fs::write(&path, md).map_err(io_err(&path))?;
    let csv = dir.join("summary.csv");
    std::fs::write(&csv, terrain_summary_csv(results)).map_err(io_err(&csv))?;
    let json = dir.join("summary.json");
    let rows: Vec<_> = results
        .iter()
        .map(|r| (&r.case, r.task_lengths, &r.report.approaches))
        .map(|(case, lengths, approaches)| {
            serde_json::json!({
                "terrain": case,
                "task_lengths": lengths,
                "successes": approaches.iter().map(|a| {
                    (a.name.clone(), a.stages.iter().map(|s| (s.stage, s.successes)).collect::<Vec<_>>())
                }).collect::<std::collections::BTreeMap<_, _>>(),
            })
        })
        .collect();
    std::fs::write(&json, serde_json::to_string_pretty(&rows)?).map_err(io_err(&json))?;
    Ok(path)
}
