//! Roll and pitch on common ground: the runs that every approach completed.
//!
//! Table I's mean |roll| / |pitch| is over all runs, so it mixes how an approach rides
//! with which tasks it fails (failed runs tilt more) and how hard the tasks it gets
//! through are. Over the runs that every approach completed, the tasks are the same for
//! all, and the means compare the ride alone.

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

/// The runs of one stage that every approach completed, and each approach's tilt on them.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CommonSuccesses {
    /// Runs (task, repeat) that every approach completed.
    pub runs: usize,
    /// Each approach's tilt over those runs, by name; empty when `runs` is 0.
    pub tilt: BTreeMap<String, CommonTilt>,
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
    let mut tilt = BTreeMap::new();
    if !common.is_empty() {
        let n = common.len() as f32;
        for (a, s) in report.approaches.iter().zip(&stages) {
            let on_common = s
                .trial_results
                .iter()
                .filter(|t| common.contains(&(t.index, t.repeat)));
            let (roll, pitch) = on_common.fold((0.0f32, 0.0f32), |(r, p), t| {
                (r + t.mean_abs_roll_deg, p + t.mean_abs_pitch_deg)
            });
            tilt.insert(
                a.name.clone(),
                CommonTilt {
                    mean_roll_deg: roll / n,
                    mean_pitch_deg: pitch / n,
                },
            );
        }
    }
    Some(CommonSuccesses {
        runs: common.len(),
        tilt,
    })
}

#[cfg(test)]
mod tests {
    use super::common_successes;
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
            time_s: 3.0,
            mean_abs_roll_deg: roll,
            mean_abs_pitch_deg: pitch,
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
