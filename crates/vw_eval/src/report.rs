//! Writing the evaluation: Table I as Markdown, CSV and JSON, and trajectory plots.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::Serialize;
use vw_terrain::Heightmap;
use vw_viz::{Overlay, ReliefFigure};

use crate::common::{CommonSuccesses, PairedDifference, common_successes};
use crate::error::{Result, io_err};
use crate::evaluate::{
    ApproachResult, EvalReport, ExpectedSuccesses, StageResult, mean_with_interval,
};
use crate::paper::{PAPER_BEST_REWARD, PaperCell, paper_cell};

/// `report.json`: `{"seed", "trials", "stages": [{"stage", "w", "results": {approach:
/// {"trials", "successes", "tasks", "repeats", "expected_successes": {"mean", "low",
/// "high"}, "mean_time_s", "mean_roll_deg", "mean_pitch_deg", ...}}, "common_successes":
/// {"runs", "tasks", "tilt": {approach: {"mean_roll_deg", "mean_pitch_deg"}}, "first",
/// "difference": {other approach: {"roll_deg": {"mean", "low", "high"}, "pitch_deg":
/// {...}}}}}]}`; `trials` and `successes` count runs (tasks x repeats).
/// `common_successes` (the runs every approach completed) is left out with a single
/// approach.
/// Approaches are keyed in sorted order and nothing time-dependent is written, so the
/// same seed gives the same file byte for byte.
#[derive(Debug, Serialize)]
struct JsonReport {
    seed: u64,
    trials: usize,
    stages: Vec<JsonStage>,
    paper_best_reward_rl: [f32; 4],
}

#[derive(Debug, Serialize)]
struct JsonStage {
    stage: usize,
    w: Option<f32>,
    results: BTreeMap<String, JsonCell>,
    #[serde(skip_serializing_if = "Option::is_none")]
    common_successes: Option<CommonSuccesses>,
}

#[derive(Debug, Serialize)]
struct JsonCell {
    trials: usize,
    successes: usize,
    tasks: usize,
    repeats: usize,
    expected_successes: ExpectedSuccesses,
    mean_time_s: Option<f32>,
    mean_roll_deg: f32,
    mean_pitch_deg: f32,
    mean_return: f32,
    faults: usize,
    policy_errors: usize,
    paper: Option<PaperCell>,
}

/// Files written by [`write_report`].
#[derive(Debug, Clone)]
pub struct ReportFiles {
    /// `report.md`.
    pub markdown: PathBuf,
    /// `report.csv`.
    pub csv: PathBuf,
    /// `report.json`.
    pub json: PathBuf,
    /// `trials.json`.
    pub trials: PathBuf,
    /// Trajectory figures.
    pub plots: Vec<PathBuf>,
}

/// Writes `report.md`, `report.csv`, `report.json`, `trials.json` and one trajectory
/// figure per stage and approach under `dir/plots/`.
pub fn write_report(
    report: &EvalReport,
    terrains: &[(usize, Heightmap)],
    dir: &Path,
) -> Result<ReportFiles> {
    let plots_dir = dir.join("plots");
    std::fs::create_dir_all(&plots_dir).map_err(io_err(&plots_dir))?;
    let files = ReportFiles {
        markdown: dir.join("report.md"),
        csv: dir.join("report.csv"),
        json: dir.join("report.json"),
        trials: dir.join("trials.json"),
        plots: Vec::new(),
    };
    write(&files.markdown, &markdown(report))?;
    write(&files.csv, &csv(report))?;
    let summary = JsonReport {
        seed: report.config.seed,
        trials: report.config.trials,
        stages: report
            .config
            .stages
            .iter()
            .map(|&stage| JsonStage {
                stage,
                w: report.config.env.curriculum.weight(stage).ok(),
                results: report
                    .approaches
                    .iter()
                    .filter_map(|a| {
                        a.stages
                            .iter()
                            .find(|s| s.stage == stage)
                            .map(|s| (a.name.clone(), json_cell(s)))
                    })
                    .collect(),
                common_successes: common_successes(report, stage),
            })
            .collect(),
        paper_best_reward_rl: PAPER_BEST_REWARD,
    };
    write(&files.json, &serde_json::to_string_pretty(&summary)?)?;
    write(&files.trials, &serde_json::to_string(&report.approaches)?)?;
    let mut plots = Vec::new();
    for approach in &report.approaches {
        for stage in &approach.stages {
            if let Some((_, map)) = terrains.iter().find(|(s, _)| *s == stage.stage) {
                let path = plots_dir.join(format!("stage{}_{}.png", stage.stage, approach.name));
                trajectory_figure(map, &approach.name, stage).save_png(&path)?;
                plots.push(path);
            }
        }
    }
    Ok(ReportFiles { plots, ..files })
}

fn write(path: &Path, text: &str) -> Result<()> {
    std::fs::write(path, text).map_err(io_err(path))
}

fn json_cell(s: &StageResult) -> JsonCell {
    JsonCell {
        trials: s.trials,
        successes: s.successes,
        tasks: s.tasks,
        repeats: s.repeats,
        expected_successes: s.expected_successes(),
        mean_time_s: s.mean_time_s,
        mean_roll_deg: s.mean_abs_roll_deg,
        mean_pitch_deg: s.mean_abs_pitch_deg,
        mean_return: s.mean_return,
        faults: s.faults,
        policy_errors: s.policy_errors,
        paper: s.paper,
    }
}

/// `"25/25, 5.75 s, 1.19/1.26"`, the paper's cell format.
fn cell_text(successes: usize, trials: usize, time: Option<f32>, roll: f32, pitch: f32) -> String {
    let t = time.map_or("-".to_string(), |t| format!("{t:.2} s"));
    format!("{successes}/{trials}, {t}, {roll:.2}/{pitch:.2}")
}

/// The 95 % Wilson score interval of a binomial proportion (`(0, 1)` for no trials).
pub fn wilson_interval(successes: usize, trials: usize) -> (f64, f64) {
    if trials == 0 {
        return (0.0, 1.0);
    }
    const Z: f64 = 1.959_964;
    let n = trials as f64;
    let p = successes as f64 / n;
    let z2n = Z * Z / n;
    let centre = (p + z2n / 2.0) / (1.0 + z2n);
    let half = Z * (p * (1.0 - p) / n + z2n / (4.0 * n)).sqrt() / (1.0 + z2n);
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

/// The header row and rule of a table with one column per stage.
fn table_header(md: &mut String, stages: &[usize]) {
    let _ = write!(md, "| approach |");
    for s in stages {
        let _ = write!(md, " stage {s} |");
    }
    let _ = write!(md, "\n|---|");
    for _ in stages {
        let _ = write!(md, "---|");
    }
    md.push('\n');
}

/// `"21.4/25, 3.10 s, 5.12/4.80"`: expected successes out of the tasks when each task
/// ran several times.
fn expected_cell_text(s: &StageResult) -> String {
    let t = s
        .mean_time_s
        .map_or("-".to_string(), |t| format!("{t:.2} s"));
    format!(
        "{:.1}/{}, {t}, {:.2}/{:.2}",
        s.expected_successes().mean,
        s.tasks,
        s.mean_abs_roll_deg,
        s.mean_abs_pitch_deg
    )
}

/// Table I: successes, mean time of successes, mean |roll|/|pitch| in degrees.
pub fn markdown(report: &EvalReport) -> String {
    let stages: Vec<usize> = report.config.stages.clone();
    let repeated = report.config.repeats > 1;
    let mut md = String::new();
    let _ = writeln!(md, "# Evaluation: the paper's Table I\n");
    intro_paragraph(&mut md, report, repeated);
    table_header(&mut md, &stages);
    for a in &report.approaches {
        approach_rows(&mut md, a, &stages, repeated);
    }
    return_rows(&mut md, report, &stages);
    if repeated {
        repeated_tables(&mut md, report, &stages);
    } else {
        wilson_table(&mut md, report, &stages);
    }
    common_tilt_table(&mut md, report, &stages);
    faults_line(&mut md, report);
    policy_error_lines(&mut md, report);
    md
}

/// The paragraph under the title: how many tasks, the seed, and what a cell holds,
/// which differs when each task ran several times.
fn intro_paragraph(md: &mut String, report: &EvalReport, repeated: bool) {
    if repeated {
        let j = &report.config.start_jitter;
        let _ = writeln!(
            md,
            "{} tasks per stage, seed {}, same start/goal set for every approach; each task run {} \
             times, the first from its own start, the others from starts moved by up to {} m in x \
             and y and {} deg in heading. Cells: expected successes (each task's success \
             fraction over its runs, summed over tasks), mean traversal time of the successful \
             runs, mean |roll| / |pitch| (deg) over all runs. Rows marked *paper* are the \
             paper's own numbers.\n",
            report.config.trials,
            report.config.seed,
            report.config.repeats,
            j.position_m,
            j.yaw_deg
        );
    } else {
        let _ = writeln!(
            md,
            "{} trials per stage, seed {}, same start/goal set for every approach. Cells: successes, \
             mean traversal time of the successful trials, mean |roll| / |pitch| (deg). Rows marked \
             *paper* are the paper's own numbers.\n",
            report.config.trials, report.config.seed
        );
    }
}

/// One approach's row of Table I, followed by the paper's row for it when the paper
/// reports that approach on any of the stages.
fn approach_rows(md: &mut String, a: &ApproachResult, stages: &[usize], repeated: bool) {
    let _ = write!(md, "| {} |", a.name);
    for s in &a.stages {
        let text = if repeated {
            expected_cell_text(s)
        } else {
            cell_text(
                s.successes,
                s.trials,
                s.mean_time_s,
                s.mean_abs_roll_deg,
                s.mean_abs_pitch_deg,
            )
        };
        let _ = write!(md, " {text} |");
    }
    md.push('\n');
    if stages.iter().any(|&s| paper_cell(&a.name, s).is_some()) {
        let _ = write!(md, "| {} (*paper*) |", a.name);
        for &s in stages {
            let text = paper_cell(&a.name, s).map_or("-".to_string(), |p| {
                cell_text(
                    p.successes as usize,
                    25,
                    Some(p.mean_time_s),
                    p.mean_abs_roll_deg,
                    p.mean_abs_pitch_deg,
                )
            });
            let _ = write!(md, " {text} |");
        }
        md.push('\n');
    }
}

/// The last two rows of Table I: every approach's mean return per stage, and the
/// paper's best RL reward mean beside it.
fn return_rows(md: &mut String, report: &EvalReport, stages: &[usize]) {
    let _ = write!(md, "| mean return |");
    for &s in stages {
        let best = report
            .approaches
            .iter()
            .filter_map(|a| {
                a.stages
                    .iter()
                    .find(|r| r.stage == s)
                    .map(|r| format!("{}: {:.1}", a.name, r.mean_return))
            })
            .collect::<Vec<_>>()
            .join("; ");
        let _ = write!(md, " {best} |");
    }
    let _ = write!(md, "\n| best reward mean, RL (*paper*) |");
    for &s in stages {
        let v = s
            .checked_sub(1)
            .and_then(|i| PAPER_BEST_REWARD.get(i))
            .map_or("-".into(), |v| format!("{v:.1}"));
        let _ = write!(md, " {v} |");
    }
    md.push('\n');
}

/// The physics faults over every approach and stage, and where the plots are.
fn faults_line(md: &mut String, report: &EvalReport) {
    let faults: usize = report
        .approaches
        .iter()
        .flat_map(|a| &a.stages)
        .map(|s| s.faults)
        .sum();
    let _ = writeln!(
        md,
        "\nPhysics faults: {faults}. Trajectory plots: `plots/stage<k>_<approach>.png`."
    );
}

/// The trials a policy could not finish, one line per approach and stage with the first
/// message (every message is in `trials.json`); nothing when there are none.
fn policy_error_lines(md: &mut String, report: &EvalReport) {
    for a in &report.approaches {
        for s in a.stages.iter().filter(|s| s.policy_errors > 0) {
            let first = s
                .trial_results
                .iter()
                .find_map(|t| t.policy_error.as_deref())
                .unwrap_or_default();
            let _ = writeln!(
                md,
                "\n**Policy errors**: {} stage {}: {} of {} trials stopped because the policy \
                 could not act, counted as failures (first: {first}).",
                a.name, s.stage, s.policy_errors, s.trials
            );
        }
    }
}

/// With repeats: the expected successes' intervals, and each approach against the first
/// one on the same tasks.
fn repeated_tables(md: &mut String, report: &EvalReport, stages: &[usize]) {
    let _ = writeln!(
        md,
        "\nExpected successes with a 95 % interval over tasks (how far another set of tasks \
         may land):\n"
    );
    table_header(md, stages);
    for a in &report.approaches {
        let _ = write!(md, "| {} |", a.name);
        for s in &a.stages {
            let e = s.expected_successes();
            let _ = write!(md, " {:.1} ({:.1}-{:.1}) |", e.mean, e.low, e.high);
        }
        md.push('\n');
    }
    let Some((first, others)) = first_and_others(report) else {
        return;
    };
    let _ = writeln!(
        md,
        "\n{} minus each other approach, task by task on the same tasks: the difference of \
         expected successes with its paired 95 % interval (an interval clear of 0 orders the \
         two):\n",
        first.name
    );
    table_header(md, stages);
    for other in others {
        let _ = write!(md, "| {} - {} |", first.name, other.name);
        for (mine, theirs) in first.stages.iter().zip(&other.stages) {
            let (mean, half) = paired_difference(&mine.task_success(), &theirs.task_success());
            let _ = write!(
                md,
                " {mean:+.1} ({:+.1} to {:+.1}) |",
                mean - half,
                mean + half
            );
        }
        md.push('\n');
    }
}

/// The first approach and the others, when there are others to compare it with.
fn first_and_others(report: &EvalReport) -> Option<(&ApproachResult, &[ApproachResult])> {
    report
        .approaches
        .split_first()
        .filter(|(_, others)| !others.is_empty())
}

/// Sum over tasks of `a - b`, and the half-width of its 95 % normal interval.
pub fn paired_difference(a: &[f64], b: &[f64]) -> (f64, f64) {
    let d: Vec<f64> = a.iter().zip(b).map(|(x, y)| x - y).collect();
    let n = d.len().max(1) as f64;
    let (mean, half) = mean_with_interval(&d);
    (mean * n, half * n)
}

/// Without repeats: each success rate with its Wilson interval.
fn wilson_table(md: &mut String, report: &EvalReport, stages: &[usize]) {
    let _ = writeln!(
        md,
        "\nSuccess rate with its 95 % Wilson interval (how far a rerun on other start/goal \
         sets may land; two approaches whose intervals overlap are not shown apart):\n"
    );
    table_header(md, stages);
    for a in &report.approaches {
        let _ = write!(md, "| {} |", a.name);
        for s in &a.stages {
            let (lo, hi) = wilson_interval(s.successes, s.trials);
            let rate = s.successes as f64 / s.trials.max(1) as f64;
            let _ = write!(
                md,
                " {:.0} % ({:.0}-{:.0} %) |",
                100.0 * rate,
                100.0 * lo,
                100.0 * hi
            );
        }
        md.push('\n');
    }
}

/// With two approaches or more: roll and pitch over the runs that every approach
/// completed, the same tasks for all.
fn common_tilt_table(md: &mut String, report: &EvalReport, stages: &[usize]) {
    let common: Vec<Option<CommonSuccesses>> = stages
        .iter()
        .map(|&s| common_successes(report, s))
        .collect();
    if common.iter().all(Option::is_none) {
        return;
    }
    let _ = writeln!(
        md,
        "\nMean |roll| / |pitch| (deg) over the runs that every approach completed, the same \
         tasks for all (the table above averages over all runs, so it also counts which tasks \
         each approach fails, and failed runs tilt more):\n"
    );
    table_header(md, stages);
    let _ = write!(md, "| runs every approach completed |");
    for c in &common {
        let n = c.as_ref().map_or("-".to_string(), |c| c.runs.to_string());
        let _ = write!(md, " {n} |");
    }
    md.push('\n');
    for a in &report.approaches {
        let _ = write!(md, "| {} |", a.name);
        for c in &common {
            let text = c
                .as_ref()
                .and_then(|c| c.tilt.get(&a.name))
                .map_or("-".to_string(), |t| {
                    format!("{:.2}/{:.2}", t.mean_roll_deg, t.mean_pitch_deg)
                });
            let _ = write!(md, " {text} |");
        }
        md.push('\n');
    }
    common_tilt_difference_table(md, report, &common, stages);
}

/// The first approach minus each other one on the common runs, with intervals over tasks.
fn common_tilt_difference_table(
    md: &mut String,
    report: &EvalReport,
    common: &[Option<CommonSuccesses>],
    stages: &[usize],
) {
    let Some((first, others)) = first_and_others(report) else {
        return;
    };
    let _ = writeln!(
        md,
        "\n{} minus each other approach on those runs, run by run: the |roll| / |pitch| \
         difference (deg) with its 95 % interval over tasks (an interval clear of 0 orders \
         the two; `-` where the runs span fewer than 2 tasks):\n",
        first.name
    );
    table_header(md, stages);
    let interval =
        |d: &PairedDifference| format!("{:+.2} ({:+.2} to {:+.2})", d.mean, d.low, d.high);
    for other in others {
        let _ = write!(md, "| {} - {} |", first.name, other.name);
        for c in common {
            let text = c
                .as_ref()
                .and_then(|c| c.difference.get(&other.name))
                .map_or("-".to_string(), |d| {
                    format!("{} / {}", interval(&d.roll_deg), interval(&d.pitch_deg))
                });
            let _ = write!(md, " {text} |");
        }
        md.push('\n');
    }
}

/// One row per approach and stage, ours beside the paper's.
pub fn csv(report: &EvalReport) -> String {
    let mut out = String::from(
        "approach,stage,successes,trials,mean_time_s,mean_abs_roll_deg,mean_abs_pitch_deg,mean_return,faults,\
         paper_successes,paper_mean_time_s,paper_mean_abs_roll_deg,paper_mean_abs_pitch_deg,\
         tasks,repeats,expected_successes,policy_errors\n",
    );
    for a in &report.approaches {
        for s in &a.stages {
            let t = s.mean_time_s.map_or(String::new(), |t| format!("{t:.3}"));
            let p = s.paper.map_or(",,,".to_string(), |p| {
                format!(
                    "{},{:.2},{:.2},{:.2}",
                    p.successes, p.mean_time_s, p.mean_abs_roll_deg, p.mean_abs_pitch_deg
                )
            });
            let _ = writeln!(
                out,
                "{},{},{},{},{t},{:.3},{:.3},{:.1},{},{p},{},{},{:.3},{}",
                a.name,
                s.stage,
                s.successes,
                s.trials,
                s.mean_abs_roll_deg,
                s.mean_abs_pitch_deg,
                s.mean_return,
                s.faults,
                s.tasks,
                s.repeats,
                s.expected_successes().mean,
                s.policy_errors
            );
        }
    }
    out
}

/// Every trial's path over the stage's terrain: green succeeded, red failed; white
/// circles mark the goals (success radius), black dots the starts.
fn trajectory_figure<'a>(
    map: &'a Heightmap,
    approach: &str,
    stage: &StageResult,
) -> ReliefFigure<'a> {
    let title = format!(
        "Stage {}: {} ({}/{} successes)",
        stage.stage, approach, stage.successes, stage.trials
    );
    let mut fig = ReliefFigure::new(map).title(title);
    for (i, t) in stage.trial_results.iter().enumerate() {
        let rgb = if t.success {
            [40, 220, 60]
        } else {
            [230, 40, 40]
        };
        let legend = |s: &str| if i == 0 { s.to_string() } else { String::new() };
        fig = fig
            .overlay(Overlay::Circle {
                at: (t.task.goal[0], t.task.goal[1]),
                radius: 0.3,
                rgb: [255, 255, 255],
                label: legend("goal (0.3 m)"),
            })
            .overlay(Overlay::Circle {
                at: (t.task.start.x, t.task.start.y),
                radius: 0.02,
                rgb: [0, 0, 0],
                label: legend("start"),
            })
            .overlay(Overlay::Path {
                points: t.path.clone(),
                rgb,
                label: String::new(),
            });
    }
    fig
}

#[cfg(test)]
mod tests {
    use super::{paired_difference, wilson_interval};

    #[test]
    fn paired_difference_sums_the_task_differences_with_a_paired_interval() {
        // Differences 0.5, 0.0, 1.0, 0.5: sum 2.0; mean 0.5, sample sd sqrt(1/6), so the
        // half-width is 1.96 * sqrt(1/6) / 2 * 4 = 1.6003.
        let (sum, half) = paired_difference(&[1.0, 0.5, 1.0, 0.5], &[0.5, 0.5, 0.0, 0.0]);
        assert!((sum - 2.0).abs() < 1e-12, "{sum}");
        assert!((half - 1.6003).abs() < 1e-3, "{half}");
        // The same tasks won equally often: no difference and no spread.
        assert_eq!(paired_difference(&[0.5, 1.0], &[0.5, 1.0]), (0.0, 0.0));
    }

    #[test]
    fn wilson_interval_matches_the_textbook_values() {
        // 14 of 25: 0.371-0.733 (Wilson 1927; e.g. statsmodels' proportion_confint).
        let (lo, hi) = wilson_interval(14, 25);
        assert!(
            (lo - 0.3707).abs() < 1e-3 && (hi - 0.7333).abs() < 1e-3,
            "{lo} {hi}"
        );
        // 25 of 25 is not certainty: the lower end is 0.867.
        let (lo, hi) = wilson_interval(25, 25);
        assert!((lo - 0.8668).abs() < 1e-3 && hi == 1.0, "{lo} {hi}");
        assert_eq!(wilson_interval(0, 0), (0.0, 1.0));
    }
}
