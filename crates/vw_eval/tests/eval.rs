//! The evaluation harness end to end, on small seeded trial sets.
#![allow(clippy::unwrap_used)] // test helpers

use vw_env::EnvConfig;
use vw_eval::{
    EvalConfig, Naive, Optimistic, OptimisticRecovery, PolicyFactory, evaluate, write_report,
};
use vw_terrain::{Curriculum, asset_dir};

/// Stage 1 of a one-stage curriculum with weight 0: the flat map `I_0`.
fn flat_config(trials: usize) -> EvalConfig {
    let env = EnvConfig {
        curriculum: Curriculum { weights: vec![0.0] },
        ..EnvConfig::default()
    };
    EvalConfig {
        stages: vec![1],
        trials,
        seed: 7,
        env,
        ..EvalConfig::default()
    }
}

#[test]
fn both_baselines_reach_every_goal_on_flat_terrain() {
    let (opt, naive) = (Optimistic::default(), Naive::default());
    let approaches: [&dyn PolicyFactory; 2] = [&opt, &naive];
    let (report, _) = evaluate(&flat_config(6), &approaches, &asset_dir(), &|| {}).unwrap();
    for a in &report.approaches {
        let s = &a.stages[0];
        assert_eq!(
            s.successes,
            6,
            "{}: {:?}",
            a.name,
            s.trial_results
                .iter()
                .map(|t| &t.termination)
                .collect::<Vec<_>>()
        );
        assert!(
            s.mean_abs_roll_deg < 1.0 && s.mean_abs_pitch_deg < 1.0,
            "flat ground: {} {}",
            s.mean_abs_roll_deg,
            s.mean_abs_pitch_deg
        );
        // Flat ground barely rocks the chassis (the start-up squat aside).
        for t in &s.trial_results {
            assert!(
                t.mean_tilt_rate_deg_s.is_finite() && t.mean_tilt_rate_deg_s < 10.0,
                "flat ground: {} deg/s",
                t.mean_tilt_rate_deg_s
            );
        }
        // 2-3 m at 0.63 m/s, minus the 0.3 m success radius.
        let t = s.mean_time_s.unwrap();
        assert!((2.5..5.0).contains(&t), "{t}");
    }
    for t in report
        .approaches
        .iter()
        .flat_map(|a| &a.stages[0].trial_results)
    {
        assert!(
            t.path_mean_abs_roll_deg < 1.0 && t.path_mean_abs_pitch_deg < 1.0,
            "flat ground, over the path: {t:?}"
        );
    }
    // The same start/goal set for every approach.
    let tasks = |i: usize| {
        report.approaches[i].stages[0]
            .trial_results
            .iter()
            .map(|t| t.task)
            .collect::<Vec<_>>()
    };
    assert_eq!(tasks(0), tasks(1));
}

#[test]
fn reports_are_byte_identical_for_the_same_seed_and_have_the_documented_shape() {
    let opt = Optimistic::default();
    let approaches: [&dyn PolicyFactory; 1] = [&opt];
    let cfg = EvalConfig {
        stages: vec![1, 2],
        trials: 3,
        seed: 11,
        env: EnvConfig::default(),
        ..EvalConfig::default()
    };
    let write = || {
        let (report, terrains) = evaluate(&cfg, &approaches, &asset_dir(), &|| {}).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let files = write_report(&report, &terrains, dir.path()).unwrap();
        assert_eq!(files.plots.len(), 2);
        (
            std::fs::read(&files.json).unwrap(),
            std::fs::read(&files.markdown).unwrap(),
            std::fs::read(&files.csv).unwrap(),
        )
    };
    let first = write();
    assert_eq!(first, write());
    let json: serde_json::Value = serde_json::from_slice(&first.0).unwrap();
    let stage = &json["stages"][1];
    assert_eq!(stage["stage"], 2);
    assert_eq!(stage["w"], 0.5);
    let cell = &stage["results"]["optimistic"];
    for key in [
        "trials",
        "successes",
        "mean_time_s",
        "mean_roll_deg",
        "mean_pitch_deg",
    ] {
        assert!(
            !cell[key].is_null() || key == "mean_time_s",
            "missing {key}"
        );
    }
    assert_eq!(cell["trials"], 3);
    // One approach: no common-successes block to compare.
    assert!(stage.get("common_successes").is_none(), "{stage}");
    let md = String::from_utf8(first.1).unwrap();
    assert!(
        md.contains("optimistic (*paper*)") && md.contains("25/25, 4.65 s, 1.36/1.50"),
        "{md}"
    );
    assert!(!md.contains("every approach completed"), "{md}");
}

/// With two approaches the report adds their roll and pitch over the runs both completed.
#[test]
fn reports_compare_tilt_over_the_runs_every_approach_completed() {
    let (opt, naive) = (Optimistic::default(), Naive::default());
    let approaches: [&dyn PolicyFactory; 2] = [&opt, &naive];
    let cfg = EvalConfig {
        stages: vec![3],
        trials: 6,
        seed: 11,
        ..EvalConfig::default()
    };
    let (report, terrains) = evaluate(&cfg, &approaches, &asset_dir(), &|| {}).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let files = write_report(&report, &terrains, dir.path()).unwrap();
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&files.json).unwrap()).unwrap();
    let common = &json["stages"][0]["common_successes"];
    let stages: Vec<_> = report.approaches.iter().map(|a| &a.stages[0]).collect();
    let both: Vec<usize> = (0..6)
        .filter(|&i| stages.iter().all(|s| s.trial_results[i].success))
        .collect();
    assert_eq!(common["runs"].as_u64(), Some(both.len() as u64), "{common}");
    assert!(
        !both.is_empty(),
        "stage 3, seed 11: no task both planners completed"
    );
    for a in &report.approaches {
        let trials = &a.stages[0].trial_results;
        let roll: f32 = both.iter().map(|&i| trials[i].mean_abs_roll_deg).sum();
        let got = common["tilt"][&a.name]["mean_roll_deg"].as_f64().unwrap();
        let want = f64::from(roll / both.len() as f32);
        assert!((got - want).abs() < 1e-5, "{}: {got} vs {want}", a.name);
    }
    // The first approach minus the other, run by run, with an interval over tasks.
    assert!(
        both.len() >= 2,
        "stage 3, seed 11: fewer than 2 common tasks"
    );
    assert_eq!(common["first"], "optimistic", "{common}");
    let d = &common["difference"]["naive"]["pitch_deg"];
    let pitch = |name: &str| common["tilt"][name]["mean_pitch_deg"].as_f64().unwrap();
    let (mean, low, high) = (
        d["mean"].as_f64().unwrap(),
        d["low"].as_f64().unwrap(),
        d["high"].as_f64().unwrap(),
    );
    assert!(
        (mean - (pitch("optimistic") - pitch("naive"))).abs() < 1e-4,
        "{common}"
    );
    assert!(low < mean && mean < high, "{common}");
    assert!(common["difference"].get("optimistic").is_none(), "{common}");
    let md = std::fs::read_to_string(&files.markdown).unwrap();
    assert!(
        md.contains(&format!(
            "| runs every approach completed | {} |",
            both.len()
        )),
        "{md}"
    );
    assert!(
        md.contains("optimistic minus each other approach on those runs")
            && md.contains(&format!(
                "| optimistic - naive | {:+.2} (",
                common["difference"]["naive"]["roll_deg"]["mean"]
                    .as_f64()
                    .unwrap()
            )),
        "{md}"
    );
}

/// Stage 4, trial 4 of the default evaluation (seed 2024): the optimistic planner wedges
/// against a rock and stands still for the rest of the 15 s; backing out and turning away
/// frees it and it reaches the goal. (Picked from the default evaluation's trials; should
/// the course or the physics change, pick another trial where the two differ so. On the
/// old reference physics it was trial 15, before the session-7 course stage 3, trial 11.)
#[test]
fn recovery_frees_the_optimistic_planner_stuck_on_stage4_trial_4() {
    let config = EvalConfig {
        stages: vec![4],
        ..EvalConfig::default()
    };
    let seed = config.trial_seed(4, 4);
    let env_cfg = EnvConfig::stage(4);
    let run = |factory: &dyn PolicyFactory| {
        let mut env = vw_env::RockCrawlEnv::new(env_cfg.clone(), &asset_dir()).unwrap();
        vw_eval::run_trial(&mut env, factory.make().as_mut(), 4, seed).unwrap()
    };
    let plain = run(&Optimistic::default());
    assert!(!plain.success && plain.termination.is_none(), "{plain:?}");
    let last = plain.path.len() - 1;
    let (a, b) = (plain.path[last - 50], plain.path[last]);
    let moved = (a.0 - b.0).hypot(a.1 - b.1);
    assert!(moved < 0.01, "stuck for its last 5 s: moved {moved} m");

    let recovering = run(&OptimisticRecovery::default());
    assert!(recovering.success, "{:?}", recovering.termination);
}

/// `repeats`: each task runs several times, the first from its own start and the others
/// from starts moved within `start_jitter`; the report turns the runs into expected
/// successes per task set.
#[test]
fn repeats_run_each_task_from_nearby_starts_and_report_expected_successes() {
    let opt = Optimistic::default();
    let approaches: [&dyn PolicyFactory; 1] = [&opt];
    let once = flat_config(2);
    let cfg = EvalConfig {
        repeats: 3,
        ..flat_config(2)
    };
    let (single, _) = evaluate(&once, &approaches, &asset_dir(), &|| {}).unwrap();
    let (report, terrains) = evaluate(&cfg, &approaches, &asset_dir(), &|| {}).unwrap();
    let s = &report.approaches[0].stages[0];
    assert_eq!((s.tasks, s.repeats, s.trials), (2, 3, 6));
    let first = &single.approaches[0].stages[0].trial_results;
    for (k, run) in s.trial_results.iter().enumerate() {
        assert_eq!((run.index, run.repeat), (k / 3, k % 3));
        let task = first[run.index].task;
        assert_eq!(run.task.goal, task.goal);
        let shift = (run.task.start.x - task.start.x).hypot(run.task.start.y - task.start.y);
        if run.repeat == 0 {
            // Repeat 0 is the paper's single run, bit for bit.
            assert_eq!(run, &first[run.index]);
        } else {
            assert!(shift > 0.0 && shift <= 0.01 * 2f32.sqrt() + 1e-6, "{shift}");
        }
    }
    // Flat ground: every run succeeds, so 2 of 2 expected, with no spread.
    let e = s.expected_successes();
    assert_eq!((e.mean, e.low, e.high), (2.0, 2.0, 2.0));
    let dir = tempfile::tempdir().unwrap();
    let files = write_report(&report, &terrains, dir.path()).unwrap();
    let md = std::fs::read_to_string(&files.markdown).unwrap();
    assert!(md.contains("| optimistic | 2.0/2, "), "{md}");
    assert!(
        md.contains("Expected successes with a 95 % interval"),
        "{md}"
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&files.json).unwrap()).unwrap();
    let cell = &json["stages"][0]["results"]["optimistic"];
    assert_eq!(
        (cell["tasks"].as_u64(), cell["repeats"].as_u64()),
        (Some(2), Some(3))
    );
    assert_eq!(cell["expected_successes"]["mean"].as_f64(), Some(2.0));

    let none = EvalConfig {
        repeats: 0,
        ..flat_config(2)
    };
    let err = evaluate(&none, &approaches, &asset_dir(), &|| {}).unwrap_err();
    assert!(err.to_string().contains("repeats"), "{err}");
    let nan = EvalConfig {
        start_jitter: vw_eval::StartJitter {
            position_m: f32::NAN,
            yaw_deg: 1.0,
        },
        ..flat_config(2)
    };
    let err = evaluate(&nan, &approaches, &asset_dir(), &|| {}).unwrap_err();
    assert!(err.to_string().contains("start_jitter"), "{err}");
}

/// The path means weight each step's |roll| and |pitch| by the distance the step covered:
/// recomputed here from a rollout of the same trial, step by step.
#[test]
fn path_means_weight_each_steps_tilt_by_the_distance_it_covered() {
    use vw_env::ResetOptions;
    let config = EvalConfig::default();
    let seed = config.trial_seed(3, 2);
    let mut env = vw_env::RockCrawlEnv::new(EnvConfig::stage(3), &asset_dir()).unwrap();
    let trial =
        vw_eval::run_trial(&mut env, Optimistic::default().make().as_mut(), 2, seed).unwrap();

    let mut policy = Optimistic::default().make();
    let (mut obs, info) = env.reset(Some(seed), ResetOptions::default()).unwrap();
    policy.reset();
    let mut last = info.position;
    let (mut pitch_weighted, mut pitch_sum, mut distance, mut steps) = (0.0f64, 0.0, 0.0, 0);
    loop {
        let step = env.step(policy.act(&obs).unwrap()).unwrap();
        let p = step.info.position;
        let ds = f64::from((p[0] - last[0]).hypot(p[1] - last[1]));
        let pitch = f64::from(step.info.pitch.abs().to_degrees());
        pitch_weighted += pitch * ds;
        pitch_sum += pitch;
        distance += ds;
        steps += 1;
        last = p;
        if step.terminated || step.truncated {
            break;
        }
        obs = step.obs;
    }
    assert!(distance > 1.0, "the planner drove {distance} m");
    let want = (pitch_weighted / distance) as f32;
    assert!(
        (trial.path_mean_abs_pitch_deg - want).abs() < 1e-4,
        "{} vs {want}",
        trial.path_mean_abs_pitch_deg
    );
    // On rocks the two means differ: the time mean counts the steps, not the metres.
    let time_mean = (pitch_sum / f64::from(steps)) as f32;
    assert!((trial.mean_abs_pitch_deg - time_mean).abs() < 1e-4);
    assert!(
        (trial.path_mean_abs_pitch_deg - trial.mean_abs_pitch_deg).abs() > 1e-3,
        "{trial:?}"
    );
}

/// Drives like the optimistic planner, then fails to act at step `fail_at`.
struct FailsAt {
    inner: vw_planners::OptimisticPlanner,
    steps: usize,
    fail_at: usize,
}

impl vw_env::Policy for FailsAt {
    fn name(&self) -> &str {
        "fails"
    }

    fn reset(&mut self) {
        self.steps = 0;
    }

    fn act(&mut self, obs: &vw_env::Observation) -> Result<vw_env::Action, vw_env::PolicyError> {
        self.steps += 1;
        if self.steps == self.fail_at {
            let cause = std::io::Error::other("the network's weights are gone");
            return Err(vw_env::PolicyError::caused_by("fails", cause));
        }
        self.inner.act(obs)
    }
}

struct FailsAtFactory(usize);

impl PolicyFactory for FailsAtFactory {
    fn name(&self) -> String {
        "fails".into()
    }

    fn make(&self) -> Box<dyn vw_env::Policy> {
        Box::new(FailsAt {
            inner: vw_planners::OptimisticPlanner::default(),
            steps: 0,
            fail_at: self.0,
        })
    }
}

/// A policy that cannot act ends its trial as a policy error with its message, counted
/// apart from the vehicle's outcomes and shown in the report; it is never driven on with
/// a made-up action.
#[test]
fn a_policy_error_is_its_own_outcome_with_its_message_in_the_report() {
    let config = flat_config(2);
    for fail_at in [1, 5] {
        let factory = FailsAtFactory(fail_at);
        let approaches: [&dyn PolicyFactory; 1] = [&factory];
        let (report, terrains) = evaluate(&config, &approaches, &asset_dir(), &|| {}).unwrap();
        let s = &report.approaches[0].stages[0];
        assert_eq!((s.successes, s.policy_errors, s.faults), (0, 2, 0));
        for t in &s.trial_results {
            let msg = t.policy_error.as_deref().unwrap();
            assert!(msg.contains("policy `fails` could not act"), "{msg}");
            assert_eq!(t.termination, None);
            // The steps before the failure are recorded; none after it.
            assert_eq!(
                t.path.len(),
                fail_at,
                "reset position + {} steps",
                fail_at - 1
            );
            assert!(t.mean_abs_pitch_deg.is_finite());
        }
        let dir = tempfile::tempdir().unwrap();
        write_report(&report, &terrains, dir.path()).unwrap();
        let md = std::fs::read_to_string(dir.path().join("report.md")).unwrap();
        assert!(
            md.contains("**Policy errors**: fails stage 1: 2 of 2 trials"),
            "{md}"
        );
        let json = std::fs::read_to_string(dir.path().join("report.json")).unwrap();
        assert!(json.contains("\"policy_errors\": 2"), "{json}");
    }
}
