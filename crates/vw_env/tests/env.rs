//! RockCrawl-v0 against the Gymnasium contract and the paper's task and reward.
#![allow(clippy::unwrap_used)] // test helpers: a failure to build the env is a test failure

use vw_env::{
    EnvConfig, EnvError, ResetOptions, RewardShaping, RockCrawlEnv, Task, Termination,
    TerrainChoice, TiltBasis, VecEnv, check_env,
};
use vw_terrain::{Pose2, asset_dir};

fn env(stage: usize) -> RockCrawlEnv {
    RockCrawlEnv::new(EnvConfig::stage(stage), &asset_dir()).unwrap()
}

#[test]
fn env_checker_passes_on_every_stage() {
    for stage in 1..=4 {
        let mut e = env(stage);
        let report = check_env(&mut e, 100 + stage as u64, 12)
            .unwrap_or_else(|err| panic!("stage {stage}: {err}"));
        assert!(report.steps > 20);
    }
}

/// The env on the scan-patch terrain at `stage`.
fn scan_patches_env(stage: usize) -> RockCrawlEnv {
    let cfg = EnvConfig {
        stage,
        terrain: TerrainChoice::ScanPatches,
        ..EnvConfig::default()
    };
    RockCrawlEnv::new(cfg, &asset_dir()).unwrap()
}

#[test]
fn env_checker_passes_on_scan_terrain() {
    let mut e = scan_patches_env(4);
    check_env(&mut e, 5, 8).unwrap();
}

/// Regression: with a 2000-candidate budget these seeds found no start smooth enough on
/// the stage-4 scan patches (the Python env checker's unseeded reset hit one, 1 in 100).
#[test]
fn scan_patches_stage4_seeds_that_ran_out_of_candidates_now_reset() {
    let mut e = scan_patches_env(4);
    for seed in [125, 194, 274] {
        e.reset(Some(seed), ResetOptions::default())
            .unwrap_or_else(|err| panic!("seed {seed}: {err}"));
    }
}

#[test]
fn standing_still_times_out_at_t_with_the_paper_penalty() {
    let mut e = env(1);
    let (_, info) = e.reset(Some(3), ResetOptions::default()).unwrap();
    let mut last = None;
    for i in 0..150 {
        let s = e.step([0.0, 0.0]).unwrap();
        assert!(!s.terminated, "step {i}: {:?}", s.info.termination);
        // Not moving is "stuck": -w2 every step.
        assert_eq!(s.info.terms.stuck, -10.0);
        if i < 149 {
            assert!(!s.truncated && s.info.terms.timeout == 0.0);
        }
        last = Some(s);
    }
    let s = last.unwrap();
    assert!(s.truncated, "the 150th step (15 s) truncates");
    let d = s.info.distance_to_goal;
    assert!(
        (d - info.distance_to_goal).abs() < 0.05,
        "the vehicle stayed put"
    );
    assert!((s.info.terms.timeout + (10.0 * d + 100.0)).abs() < 1e-3);
    assert!((s.info.time - 15.0).abs() < 1e-4);
    assert!(matches!(e.step([0.0, 0.0]), Err(EnvError::NeedsReset(_))));
}

#[test]
fn driving_at_the_goal_on_flat_ground_succeeds_with_the_bonus() {
    let cfg = EnvConfig {
        stage: 1,
        terrain: TerrainChoice::Preset {
            name: "stage1".into(),
        },
        ..EnvConfig::default()
    };
    let mut e = RockCrawlEnv::new(cfg, &asset_dir()).unwrap();
    // A short hop: 0.8 m straight ahead, over the stage-1 rocks (about 1/4 scale).
    let task = Task {
        start: Pose2::new(-0.8, 0.0, 0.0),
        goal: [0.0, 0.0],
    };
    e.reset(Some(1), ResetOptions { task: Some(task) }).unwrap();
    let mut total = 0.0;
    for _ in 0..150 {
        let s = e.step([0.35, 0.0]).unwrap();
        total += s.reward;
        assert_eq!(s.reward, s.info.terms.total());
        if s.terminated || s.truncated {
            assert_eq!(s.info.termination, Some(Termination::Goal), "{:?}", s.info);
            assert!(s.info.success && s.info.terms.goal == 3000.0);
            assert!(total > 3000.0);
            return;
        }
    }
    panic!("did not reach a goal 0.8 m ahead in 15 s");
}

/// The stage's env with the extra reward terms of `shaping`.
fn shaped_env(stage: usize, shaping: RewardShaping) -> RockCrawlEnv {
    let mut e = env(stage);
    e.set_reward_shaping(shaping).unwrap();
    e
}

#[test]
fn tilt_weight_charges_the_reported_roll_and_pitch_on_rough_ground() {
    let mut e = shaped_env(
        4,
        RewardShaping {
            tilt_weight: 10.0,
            ..Default::default()
        },
    );
    e.reset(Some(11), ResetOptions::default()).unwrap();
    let mut charged = 0;
    for _ in 0..30 {
        let s = e.step([0.5, 0.2]).unwrap();
        let tilt = s.info.roll.abs() + s.info.pitch.abs();
        assert!(
            (s.info.terms.tilt + 10.0 * tilt).abs() < 1e-5,
            "{:?}",
            s.info.terms
        );
        assert_eq!(s.reward, s.info.terms.total());
        charged += usize::from(s.info.terms.tilt < 0.0);
        if s.terminated || s.truncated {
            break;
        }
    }
    assert!(charged > 0, "a stage-4 drive never tilted");
    // Per metre: the same tilt times the distance the chassis moved over the step.
    let mut e = shaped_env(
        4,
        RewardShaping {
            tilt_weight: 10.0,
            tilt_basis: TiltBasis::Metre,
            ..Default::default()
        },
    );
    let (_, info) = e.reset(Some(11), ResetOptions::default()).unwrap();
    let mut last = info.position;
    for _ in 0..10 {
        let s = e.step([0.5, 0.2]).unwrap();
        let moved = (s.info.position[0] - last[0]).hypot(s.info.position[1] - last[1]);
        let tilt = s.info.roll.abs() + s.info.pitch.abs();
        assert!((s.info.terms.tilt + 10.0 * tilt * moved).abs() < 1e-5);
        last = s.info.position;
    }
    // The paper's reward (the default) leaves the term at zero.
    let mut e = env(4);
    e.reset(Some(11), ResetOptions::default()).unwrap();
    assert_eq!(e.step([0.5, 0.2]).unwrap().info.terms.tilt, 0.0);
}

#[test]
fn speed_rate_charges_the_change_of_the_clipped_speed_command_from_the_second_step() {
    let mut e = shaped_env(
        2,
        RewardShaping {
            speed_rate_weight: 20.0,
            ..Default::default()
        },
    );
    e.reset(Some(3), ResetOptions::default()).unwrap();
    // The first step has nothing to change from; beyond [-1, 1] the command is clipped.
    let actions = [[0.5, 0.2], [0.5, 0.2], [1.7, -0.3], [0.2, -0.3]];
    let expected = [0.0, 0.0, 20.0 * 0.5, 20.0 * 0.8];
    for (a, want) in actions.into_iter().zip(expected) {
        let s = e.step(a).unwrap();
        assert!(
            (s.info.terms.action_rate + want).abs() < 1e-5,
            "{a:?}: {:?}",
            s.info.terms
        );
        assert_eq!(s.reward, s.info.terms.total());
    }
    // A new episode starts with no previous command.
    e.reset(Some(4), ResetOptions::default()).unwrap();
    assert_eq!(e.step([-1.0, 1.0]).unwrap().info.terms.action_rate, 0.0);
    // The paper's reward (the default) leaves the term at zero.
    let mut e = env(2);
    e.reset(Some(3), ResetOptions::default()).unwrap();
    e.step([0.5, 0.2]).unwrap();
    assert_eq!(e.step([-0.5, -0.2]).unwrap().info.terms.action_rate, 0.0);
}

#[test]
fn tilt_rate_charges_the_squared_change_of_roll_and_pitch_since_the_last_step() {
    let mut e = shaped_env(
        4,
        RewardShaping {
            tilt_rate_weight: 2.0,
            ..Default::default()
        },
    );
    let dt = e.config().sim.control_dt;
    e.reset(Some(11), ResetOptions::default()).unwrap();
    let first = e.step([0.5, 0.2]).unwrap();
    let mut last = (first.info.roll, first.info.pitch);
    let mut charged = 0;
    for _ in 0..30 {
        let s = e.step([0.5, 0.2]).unwrap();
        let (dr, dp) = ((s.info.roll - last.0) / dt, (s.info.pitch - last.1) / dt);
        let want = -2.0 * (dr * dr + dp * dp);
        assert!(
            (s.info.terms.tilt_rate - want).abs() < 1e-4 * (1.0 + want.abs()),
            "{:?} against {want}",
            s.info.terms
        );
        assert_eq!(s.reward, s.info.terms.total());
        charged += usize::from(s.info.terms.tilt_rate < 0.0);
        last = (s.info.roll, s.info.pitch);
        if s.terminated || s.truncated {
            break;
        }
    }
    assert!(
        charged > 5,
        "a stage-4 drive barely rocked: {charged} steps"
    );
    // The paper's reward (the default) leaves the term at zero.
    let mut e = env(4);
    e.reset(Some(11), ResetOptions::default()).unwrap();
    for _ in 0..5 {
        assert_eq!(e.step([0.5, 0.2]).unwrap().info.terms.tilt_rate, 0.0);
    }
}

#[test]
fn observation_carries_the_roll_and_pitch_that_info_reports() {
    let mut e = env(4);
    let (obs, _) = e.reset(Some(11), ResetOptions::default()).unwrap();
    assert!(e.observation_space().contains(&obs));
    let mut tilted = false;
    for _ in 0..15 {
        let s = e.step([0.5, 0.2]).unwrap();
        assert_eq!((s.obs.roll, s.obs.pitch), (s.info.roll, s.info.pitch));
        assert!(e.observation_space().contains(&s.obs));
        tilted |= s.obs.roll != 0.0 && s.obs.pitch != 0.0;
        if s.terminated || s.truncated {
            break;
        }
    }
    assert!(tilted, "a stage-4 drive stayed level");
}

#[test]
fn nan_actions_are_errors_and_bad_configs_are_rejected() {
    let mut e = env(1);
    assert!(matches!(e.step([0.1, 0.0]), Err(EnvError::NeedsReset(_))));
    e.reset(Some(0), ResetOptions::default()).unwrap();
    assert!(matches!(
        e.step([0.0, f32::NAN]),
        Err(EnvError::InvalidAction { .. })
    ));
    assert!(
        e.step([0.2, 0.0]).is_ok(),
        "the env survives a rejected action"
    );
    assert!(RockCrawlEnv::new(EnvConfig::stage(5), &asset_dir()).is_err());
    let nan = EnvConfig {
        episode_seconds: f32::NAN,
        ..EnvConfig::default()
    };
    assert!(RockCrawlEnv::new(nan, &asset_dir()).is_err());
    assert!(EnvConfig::from_toml("stage = 2\nepisode_secs = 3\n", "typo").is_err());
    let cfg = EnvConfig::from_toml("stage = 3\n[reward]\ngoal_bonus = 100.0\n", "ok").unwrap();
    assert_eq!(
        (cfg.stage, cfg.reward.goal_bonus, cfg.reward.progress_weight),
        (3, 100.0, 50.0)
    );
}

#[test]
fn vector_env_autoresets_and_is_reproducible() {
    let cfg = EnvConfig {
        episode_seconds: 0.5,
        ..EnvConfig::stage(2)
    };
    let run = || {
        let mut v = VecEnv::new(&cfg, 3, &asset_dir()).unwrap();
        let first = v.reset(Some(40)).unwrap();
        let mut trace = vec![first[0].heading_error.to_bits()];
        let mut finished = 0;
        for _ in 0..12 {
            let s = v.step(&[[0.5, 0.0], [0.3, 0.4], [0.0, 0.0]]).unwrap();
            for i in 0..3 {
                if s.terminated[i] || s.truncated[i] {
                    finished += 1;
                    let fin = s.final_obs[i]
                        .as_ref()
                        .expect("final obs of a finished episode");
                    // The returned obs is the new episode's first one, not the final one.
                    assert_ne!(fin, &s.obs[i]);
                } else {
                    assert!(s.final_obs[i].is_none());
                }
            }
            trace.extend(s.rewards.iter().map(|r| r.to_bits()));
        }
        (trace, finished)
    };
    let (a, finished) = run();
    assert!(
        finished >= 6,
        "5-step episodes over 12 steps x 3 envs: {finished}"
    );
    assert_eq!(a, run().0);
    let mut v = VecEnv::new(&cfg, 2, &asset_dir()).unwrap();
    v.reset(Some(1)).unwrap();
    assert!(matches!(
        v.step(&[[0.0, 0.0]]),
        Err(EnvError::ActionCount { .. })
    ));
}

#[test]
fn driving_off_the_map_terminates_with_the_failure_penalty() {
    let flat = vw_terrain::Heightmap::flat(62, 27, [3.1, 1.3], 0.0).unwrap();
    let mut e = RockCrawlEnv::with_terrain(EnvConfig::default(), &flat).unwrap();
    // Start 0.25 m from the +x edge facing it; the goal is behind.
    let task = Task {
        start: Pose2::new(1.3, 0.0, 0.0),
        goal: [-1.0, 0.0],
    };
    e.reset(Some(0), ResetOptions { task: Some(task) }).unwrap();
    for _ in 0..50 {
        let s = e.step([1.0, 0.0]).unwrap();
        if s.terminated {
            assert_eq!(s.info.termination, Some(Termination::OffMap));
            assert_eq!(s.info.terms.failure, -600.0);
            assert!(!s.truncated);
            return;
        }
    }
    panic!("never left the map");
}

#[test]
fn a_side_slope_beyond_the_tip_over_angle_rolls_the_vehicle() {
    // 55 degrees across the vehicle: well past its static tip-over angle.
    let slope = 55f32.to_radians().tan();
    let hill =
        vw_terrain::Heightmap::from_fn(121, 121, [3.0, 3.0], |_, y| slope * y + 3.0).unwrap();
    let cfg = EnvConfig {
        crop: vw_terrain::CropConfig::default(),
        ..EnvConfig::default()
    };
    let mut e = RockCrawlEnv::with_terrain(cfg, &hill).unwrap();
    let task = Task {
        start: Pose2::new(0.0, 0.0, 0.0),
        goal: [1.0, 0.0],
    };
    e.reset(Some(0), ResetOptions { task: Some(task) }).unwrap();
    for _ in 0..100 {
        let s = e.step([0.0, 0.0]).unwrap();
        if s.terminated {
            assert_eq!(s.info.termination, Some(Termination::RolledOver));
            assert_eq!(s.info.terms.failure, -600.0);
            return;
        }
    }
    panic!("stood on a 55-degree side slope for 10 s");
}

#[test]
fn a_missing_terrain_file_is_a_clear_error() {
    let cfg = EnvConfig {
        terrain: TerrainChoice::PresetFile {
            path: "/no/such/preset.toml".into(),
        },
        ..EnvConfig::default()
    };
    let err = RockCrawlEnv::new(cfg, &asset_dir()).unwrap_err();
    assert!(err.to_string().contains("/no/such/preset.toml"), "{err}");
    let missing_scan = "name = \"x\"\n[source]\nkind = \"scan\"\npath = \"/no/such/scan.bmp\"\n";
    let dir = std::env::temp_dir().join(format!("vw_env_missing_scan_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let preset = dir.join("p.toml");
    std::fs::write(&preset, missing_scan).unwrap();
    let cfg = EnvConfig {
        terrain: TerrainChoice::PresetFile { path: preset },
        ..EnvConfig::default()
    };
    let err = RockCrawlEnv::new(cfg, &asset_dir()).unwrap_err();
    assert!(err.to_string().contains("/no/such/scan.bmp"), "{err}");
    let _ = std::fs::remove_dir_all(dir);
}

/// An env whose fault limits a moving vehicle exceeds: wheels spinning faster than
/// 5 rad/s count as an explosion, so driving injects a physics fault.
fn faulting_config() -> EnvConfig {
    let mut cfg = EnvConfig::stage(1);
    cfg.sim.fault.max_angular_speed = 5.0;
    cfg
}

/// A fault is the simulator's failure, not a state of the task: the episode is truncated
/// (Gymnasium), the termination says `Fault`, the observation is the last valid one and
/// the step pays no reward; the vector env autoresets it with that observation final.
#[test]
fn a_physics_fault_truncates_from_the_last_valid_observation() {
    let mut e = RockCrawlEnv::new(faulting_config(), &asset_dir()).unwrap();
    let (mut obs, _) = e.reset(Some(4), ResetOptions::default()).unwrap();
    let faulted = (0..50)
        .find_map(|_| {
            let s = e.step([1.0, 0.0]).unwrap();
            if s.terminated || s.truncated {
                return Some((s, obs.clone()));
            }
            obs = s.obs;
            None
        })
        .expect("full throttle spins the wheels past the limit");
    let (s, last_valid) = faulted;
    assert!(
        matches!(s.info.termination, Some(Termination::Fault(_))),
        "{:?}",
        s.info.termination
    );
    assert!(s.truncated && !s.terminated);
    assert_eq!(s.obs, last_valid);
    assert_eq!(s.reward, 0.0);
    assert!(e.step([0.0, 0.0]).is_err(), "the episode is over");

    let mut venv = VecEnv::new(&faulting_config(), 2, &asset_dir()).unwrap();
    let mut obs = venv.reset(Some(4)).unwrap();
    for _ in 0..50 {
        let s = venv.step(&[[1.0, 0.0], [0.0, 0.0]]).unwrap();
        if s.truncated[0] {
            assert!(matches!(
                s.infos[0].termination,
                Some(Termination::Fault(_))
            ));
            assert_eq!(s.final_obs[0].as_ref(), Some(&obs[0]));
            assert!(!s.truncated[1], "the standing vehicle does not fault");
            return;
        }
        obs = s.obs;
    }
    panic!("the vector env's driving vehicle never faulted");
}
