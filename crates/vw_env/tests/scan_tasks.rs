//! Real testbed scans as terrain: every bundled scan gives tasks at every stage, the
//! tasks stay in the valid area, and the excluded area is off the map for the vehicle.
#![allow(clippy::unwrap_used)] // test helpers: a failure to build the env is a test failure

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use vw_env::{
    EnvConfig, ResetOptions, RockCrawlEnv, Task, TaskConfig, Termination, TerrainChoice,
    goal_range, sample_task,
};
use vw_terrain::{Heightmap, Pose2, ScanSet, asset_dir};

#[test]
fn every_bundled_scan_gives_25_tasks_per_stage_in_its_valid_area() {
    let set = ScanSet::testbed().unwrap();
    let cfg = TaskConfig::default();
    for path in set.paths(&asset_dir()) {
        let env = EnvConfig {
            terrain: TerrainChoice::Scan {
                path: path.clone(),
                config: set.config.clone(),
                clean: set.clean,
            },
            ..EnvConfig::default()
        };
        for stage in 1..=4 {
            let map = EnvConfig {
                stage,
                ..env.clone()
            }
            .build_terrain(&asset_dir())
            .unwrap();
            let mask = map.mask().unwrap();
            let [lo, hi] = goal_range(&map, &cfg)
                .unwrap_or_else(|e| panic!("{} stage {stage}: {e}", path.display()));
            assert!(lo >= cfg.min_goal_distance, "{}: {lo}", path.display());
            let mut rng = ChaCha8Rng::seed_from_u64(stage as u64);
            for _ in 0..25 {
                let t = sample_task(&map, &cfg, &mut rng)
                    .unwrap_or_else(|e| panic!("{} stage {stage}: {e}", path.display()));
                assert!((lo - 1e-4..=hi + 1e-4).contains(&t.distance()));
                for [x, y] in [[t.start.x, t.start.y], t.goal] {
                    assert!(
                        mask.is_valid(map.nearest_index(x, y)) && map.clearance(x, y) >= 0.15,
                        "{} stage {stage}: ({x}, {y}) excluded or too close",
                        path.display()
                    );
                }
            }
        }
    }
}

#[test]
fn driving_into_an_excluded_region_ends_the_episode_off_the_map() {
    // A flat 3 m x 2 m map whose part x > 0.5 m is excluded.
    let flat = Heightmap::flat(151, 101, [3.0, 2.0], 0.0).unwrap();
    let valid = (0..151 * 101)
        .map(|i| flat.sample_position(i % 151, i / 151)[0] <= 0.5)
        .collect();
    let map = flat.with_mask(valid).unwrap();
    let mut e = RockCrawlEnv::with_terrain(EnvConfig::default(), &map).unwrap();
    let task = Task {
        start: Pose2::new(0.2, 0.0, 0.0),
        goal: [-1.0, 0.0],
    };
    e.reset(Some(0), ResetOptions { task: Some(task) }).unwrap();
    // The crop ahead reads the off-map drop where the region begins.
    let (obs, _) = e.reset(Some(0), ResetOptions { task: Some(task) }).unwrap();
    assert!(
        obs.crop[..64].iter().all(|&v| v < -0.4),
        "{:?}",
        &obs.crop[..4]
    );
    for _ in 0..50 {
        let s = e.step([1.0, 0.0]).unwrap();
        if s.terminated {
            assert_eq!(s.info.termination, Some(Termination::OffMap));
            assert!(s.info.position[0] > 0.45, "{:?}", s.info.position);
            return;
        }
    }
    panic!("never left the valid area");
}
