//! Roll and pitch on common ground: the runs that every approach completed.
//!
//! Table I's mean |roll| / |pitch| is over all runs, so it mixes how an approach rides
//! with which tasks it fails (failed runs tilt more) and how hard the tasks it gets
//! through are. Over the runs that every approach completed, the tasks are the same for
//! all, and the means compare the ride alone.
//!
//! How far apart two approaches ride is then a paired question: run by run on the same
//! ground, the first approach's tilt minus the other's. Repeats of one task land on
//! nearly the same ground, so they are not independent; the interval treats the task as
//! the sampling unit (a cluster-robust interval over tasks).

use std::collections::{BTreeMap, BTreeSet};

use serde::Serialize;

use crate::evaluate::{EvalReport, StageResult};

/// One approach's mean tilt over the common runs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CommonTilt {
    /// Mean over the common runs of each run's mean |roll| (deg).
    pub mean_roll_deg: f32,
    /// Mean over the common runs of each run's mean |pitch| (deg).
    pub mean_pitch_deg: f32,
}

/// A paired mean difference with its 95 % interval (deg).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PairedDifference {
    /// Mean over the common runs of the per-run difference: the difference of the two
    /// approaches' [`CommonTilt`] means.
    pub mean: f32,
    /// Lower end of the 95 % interval.
    pub low: f32,
    /// Upper end of the 95 % interval.
    pub high: f32,
}

/// The first approach minus another, on the common runs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TiltDifference {
    /// Mean |roll| difference (deg).
    pub roll_deg: PairedDifference,
    /// Mean |pitch| difference (deg).
    pub pitch_deg: PairedDifference,
}

/// The runs of one stage that every approach completed, and each approach's tilt on them.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CommonSuccesses {
    /// Runs (task, repeat) that every approach completed.
    pub runs: usize,
    /// Tasks those runs belong to.
    pub tasks: usize,
    /// Each approach's tilt over those runs, by name; empty when `runs` is 0.
    pub tilt: BTreeMap<String, CommonTilt>,
    /// The approach the differences are taken from: the first one evaluated.
    pub first: String,
    /// `first` minus each other approach, by the other's name; empty when the runs
    /// span fewer than 2 tasks (no interval over tasks can be drawn).
    pub difference: BTreeMap<String, TiltDifference>,
}

/// The common successes of `stage`; `None` with fewer than two approaches (there is
/// nothing to compare) or when an approach did not run the stage.
pub fn common_successes(report: &EvalReport, stage: usize) -> Option<CommonSuccesses> {
    if report.approaches.len() < 2 {
        return None;
    }
    let stages = report
        .approaches
        .iter()
        .map(|a| a.stages.iter().find(|s| s.stage == stage))
        .collect::<Option<Vec<_>>>()?;
    let completed = |s: &StageResult| -> BTreeSet<(usize, usize)> {
        s.trial_results
            .iter()
            .filter(|t| t.success)
            .map(|t| (t.index, t.repeat))
            .collect()
    };
    let (first, others) = stages.split_first()?;
    let mut common = completed(first);
    for s in others {
        let theirs = completed(s);
        common.retain(|k| theirs.contains(k));
    }
    // Each approach's (|roll|, |pitch|) on the common runs, keyed by (task, repeat), so
    // the approaches' runs line up one to one (and in the order the trials ran).
    let on_common: Vec<BTreeMap<(usize, usize), (f32, f32)>> = stages
        .iter()
        .map(|s| {
            s.trial_results
                .iter()
                .filter(|t| common.contains(&(t.index, t.repeat)))
                .map(|t| {
                    (
                        (t.index, t.repeat),
                        (t.mean_abs_roll_deg, t.mean_abs_pitch_deg),
                    )
                })
                .collect()
        })
        .collect();
    let mut tilt = BTreeMap::new();
    if !common.is_empty() {
        let n = common.len() as f32;
        for (a, runs) in report.approaches.iter().zip(&on_common) {
            let (roll, pitch) = runs
                .values()
                .fold((0.0f32, 0.0f32), |(r, p), t| (r + t.0, p + t.1));
            tilt.insert(
                a.name.clone(),
                CommonTilt {
                    mean_roll_deg: roll / n,
                    mean_pitch_deg: pitch / n,
                },
            );
        }
    }
    let tasks: BTreeSet<usize> = common.iter().map(|&(task, _)| task).collect();
    let mut difference = BTreeMap::new();
    if tasks.len() >= 2
        && let Some((mine, others)) = on_common.split_first()
    {
        for (a, theirs) in report.approaches.iter().skip(1).zip(others) {
            let diff = |pick: fn(&(f32, f32)) -> f32| {
                let d: Vec<(usize, f64)> = mine
                    .iter()
                    .zip(theirs)
                    .map(|((key, m), (_, t))| (key.0, f64::from(pick(m) - pick(t))))
                    .collect();
                clustered_mean(&d)
            };
            difference.insert(
                a.name.clone(),
                TiltDifference {
                    roll_deg: diff(|r| r.0),
                    pitch_deg: diff(|r| r.1),
                },
            );
        }
    }
    Some(CommonSuccesses {
        runs: common.len(),
        tasks: tasks.len(),
        tilt,
        first: report.approaches[0].name.clone(),
        difference,
    })
}

/// The mean of `(task, value)` pairs and its 95 % interval, tasks as clusters: with
/// `S_t` the sum and `n_t` the count of task `t`'s values, `N` all values and `T` the
/// tasks, the variance of the mean `m` is `T / (T - 1) * sum_t (S_t - n_t m)^2 / N^2`.
/// With one value per task this is the usual `s^2 / N`.
fn clustered_mean(values: &[(usize, f64)]) -> PairedDifference {
    let mut sums: BTreeMap<usize, (f64, f64)> = BTreeMap::new();
    for &(task, v) in values {
        let e = sums.entry(task).or_default();
        e.0 += v;
        e.1 += 1.0;
    }
    let n = values.len().max(1) as f64;
    let t = sums.len() as f64;
    let mean = sums.values().map(|s| s.0).sum::<f64>() / n;
    let spread: f64 = sums.values().map(|s| (s.0 - s.1 * mean).powi(2)).sum();
    let var = t / (t - 1.0).max(1.0) * spread / (n * n);
    let half = 1.959_964 * var.sqrt();
    PairedDifference {
        mean: mean as f32,
        low: (mean - half) as f32,
        high: (mean + half) as f32,
    }
}

#[cfg(test)]
mod tests {
    use super::{clustered_mean, common_successes};
    use crate::evaluate::{ApproachResult, EvalConfig, EvalReport, StageResult};
    use crate::trial::TrialResult;
    use vw_env::Task;
    use vw_terrain::Pose2;

    fn run(index: usize, success: bool, roll: f32, pitch: f32) -> TrialResult {
        TrialResult {
            index,
            repeat: 0,
            seed: index as u64,
            task: Task {
                start: Pose2::new(0.0, 0.0, 0.0),
                goal: [2.0, 0.0],
            },
            success,
            termination: None,
            policy_error: None,
            time_s: 3.0,
            mean_abs_roll_deg: roll,
            mean_abs_pitch_deg: pitch,
            path_mean_abs_roll_deg: roll,
            path_mean_abs_pitch_deg: pitch,
            mean_tilt_rate_deg_s: 0.0,
            episode_return: 0.0,
            path: Vec::new(),
        }
    }

    fn approach(name: &str, trial_results: Vec<TrialResult>) -> ApproachResult {
        ApproachResult {
            name: name.into(),
            stages: vec![StageResult {
                stage: 3,
                successes: trial_results.iter().filter(|t| t.success).count(),
                trials: trial_results.len(),
                tasks: trial_results.len(),
                repeats: 1,
                mean_time_s: None,
                mean_abs_roll_deg: 0.0,
                mean_abs_pitch_deg: 0.0,
                mean_return: 0.0,
                faults: 0,
                policy_errors: 0,
                paper: None,
                trial_results,
            }],
        }
    }

    fn report(approaches: Vec<ApproachResult>) -> EvalReport {
        EvalReport {
            config: EvalConfig::default(),
            approaches,
            wall_time_s: 0.0,
        }
    }

    #[test]
    fn tilt_is_averaged_over_the_runs_every_approach_completed() {
        // a completes tasks 0, 1, 3; b completes 1, 2, 3: the common runs are 1 and 3.
        let a = approach(
            "a",
            vec![
                run(0, true, 1.0, 1.0),
                run(1, true, 2.0, 4.0),
                run(2, false, 20.0, 20.0),
                run(3, true, 4.0, 6.0),
            ],
        );
        let b = approach(
            "b",
            vec![
                run(0, false, 30.0, 30.0),
                run(1, true, 3.0, 1.0),
                run(2, true, 9.0, 9.0),
                run(3, true, 5.0, 3.0),
            ],
        );
        let c = common_successes(&report(vec![a, b]), 3).unwrap();
        assert_eq!(c.runs, 2);
        assert_eq!(
            (c.tilt["a"].mean_roll_deg, c.tilt["a"].mean_pitch_deg),
            (3.0, 5.0)
        );
        assert_eq!(
            (c.tilt["b"].mean_roll_deg, c.tilt["b"].mean_pitch_deg),
            (4.0, 2.0)
        );
        // a minus b, run by run: roll -1 and -1, pitch +3 and +3; no spread.
        assert_eq!((c.tasks, c.first.as_str()), (2, "a"));
        let d = c.difference["b"];
        assert_eq!(
            (d.roll_deg.mean, d.roll_deg.low, d.roll_deg.high),
            (-1.0, -1.0, -1.0)
        );
        assert_eq!(
            (d.pitch_deg.mean, d.pitch_deg.low, d.pitch_deg.high),
            (3.0, 3.0, 3.0)
        );
        assert!(!c.difference.contains_key("a"));
    }

    #[test]
    fn the_difference_interval_counts_each_task_once_however_often_it_was_run() {
        // Task 0 run twice (1 and 3), tasks 1 and 2 once (2 and 6): N = 4, mean 3; the
        // task sums minus n_t * mean are -2, -1, +3, so the variance of the mean is
        // 3/2 * 14 / 16 = 1.3125 and the half-width 1.96 * sqrt(1.3125) = 2.2454.
        let d = clustered_mean(&[(0, 1.0), (0, 3.0), (1, 2.0), (2, 6.0)]);
        assert!((d.mean - 3.0).abs() < 1e-6, "{d:?}");
        assert!((d.high - d.mean - 2.2454).abs() < 1e-3, "{d:?}");
        assert!((d.mean - d.low - 2.2454).abs() < 1e-3, "{d:?}");
        // One run per task: the usual interval, s^2 / N = (14 / 3) / 4.
        let d = clustered_mean(&[(0, 1.0), (1, 3.0), (2, 2.0), (3, 6.0)]);
        let half = 1.959_964 * (14.0f64 / 3.0 / 4.0).sqrt();
        assert!((f64::from(d.high - d.mean) - half).abs() < 1e-5, "{d:?}");
    }

    #[test]
    fn repeats_of_one_task_line_up_run_by_run_and_one_task_draws_no_interval() {
        let repeated = |r: usize, t: TrialResult| TrialResult { repeat: r, ..t };
        // Task 0 twice, task 1 once, listed out of order for b: pairs by (task, repeat).
        let a = approach(
            "a",
            vec![
                run(0, true, 2.0, 2.0),
                repeated(1, run(0, true, 4.0, 4.0)),
                run(1, true, 6.0, 6.0),
            ],
        );
        let b = approach(
            "b",
            vec![
                run(1, true, 5.0, 5.0),
                repeated(1, run(0, true, 1.0, 1.0)),
                run(0, true, 1.0, 1.0),
            ],
        );
        let c = common_successes(&report(vec![a.clone(), b.clone()]), 3).unwrap();
        assert_eq!((c.runs, c.tasks), (3, 2));
        // Differences 1, 3 (task 0) and 1 (task 1): mean 5/3.
        assert!((c.difference["b"].roll_deg.mean - 5.0 / 3.0).abs() < 1e-6);
        // Only task 0 in common: the runs are compared, but no interval over tasks.
        let only0 = |x: &ApproachResult| {
            let mut x = x.clone();
            x.stages[0].trial_results.retain(|t| t.index == 0);
            x
        };
        let c = common_successes(&report(vec![only0(&a), only0(&b)]), 3).unwrap();
        assert_eq!((c.runs, c.tasks), (2, 1));
        assert!(c.difference.is_empty());
        assert_eq!(c.tilt["a"].mean_roll_deg, 3.0);
    }

    #[test]
    fn no_common_run_or_a_single_approach_leaves_nothing_to_compare() {
        let a = approach("a", vec![run(0, true, 1.0, 1.0), run(1, false, 1.0, 1.0)]);
        let b = approach("b", vec![run(0, false, 1.0, 1.0), run(1, true, 1.0, 1.0)]);
        let c = common_successes(&report(vec![a.clone(), b]), 3).unwrap();
        assert_eq!(c.runs, 0);
        assert!(c.tilt.is_empty());
        assert!(common_successes(&report(vec![a.clone()]), 3).is_none());
        // A stage that was not run.
        assert!(common_successes(&report(vec![a.clone(), a]), 2).is_none());
    }
}
