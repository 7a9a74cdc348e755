//! Terrain variety: a map drawn per episode, reproducible from the reset seed, one map
//! stream per vector-env member, the curriculum weight applied, bad configs refused.
#![allow(clippy::unwrap_used)] // test helpers: a failure to build the env is a test failure

use vw_env::{
    EnvConfig, MapKey, ResetOptions, RockCrawlEnv, TerrainChoice, VarietyConfig, VecEnv, check_env,
};
use vw_terrain::asset_dir;

/// Variety at `stage` on scans 19 and 3, half the episodes on generated courses.
fn config(stage: usize, generated_fraction: f32) -> EnvConfig {
    EnvConfig {
        stage,
        terrain: TerrainChoice::Variety(VarietyConfig {
            generated_fraction,
            scans: vec![19, 3],
            pool: 4,
            ..VarietyConfig::default()
        }),
        ..EnvConfig::default()
    }
}

fn bits(env: &RockCrawlEnv) -> Vec<u32> {
    env.terrain()
        .heights()
        .iter()
        .map(|h| h.to_bits())
        .collect()
}

#[test]
fn same_seed_same_map_and_task_and_the_maps_vary() {
    let mut env = RockCrawlEnv::new(config(3, 0.5), &asset_dir()).unwrap();
    check_env(&mut env, 11, 6).unwrap();
    let mut keys = std::collections::BTreeSet::new();
    let mut generated = 0;
    for seed in 0..12 {
        let (obs, info) = env.reset(Some(seed), ResetOptions::default()).unwrap();
        let (key, map) = (env.maps().unwrap().current().unwrap(), bits(&env));
        // Another seed in between, then the same seed again: the same map and task.
        env.reset(Some(seed + 100), ResetOptions::default())
            .unwrap();
        let (again, info_again) = env.reset(Some(seed), ResetOptions::default()).unwrap();
        assert_eq!(env.maps().unwrap().current(), Some(key));
        assert_eq!(bits(&env), map, "seed {seed}: another map");
        assert_eq!(info.task, info_again.task, "seed {seed}: another task");
        assert_eq!(obs, again);
        generated += usize::from(matches!(key, MapKey::Generated(_)));
        keys.insert(key);
    }
    assert!(keys.len() >= 6, "12 seeds drew only {keys:?}");
    assert!((2..=10).contains(&generated), "{generated} of 12 generated");
    assert!(env.maps().unwrap().switches() > 0);
    // A fresh env's terrain before any reset is the one reset(Some(0)) draws.
    let fresh = RockCrawlEnv::new(config(3, 0.5), &asset_dir()).unwrap();
    env.reset(Some(0), ResetOptions::default()).unwrap();
    assert_eq!(bits(&fresh), bits(&env));
}

#[test]
fn the_maps_are_blended_at_the_stage_weight_and_the_weight_can_move() {
    let mut env = RockCrawlEnv::new(config(1, 1.0), &asset_dir()).unwrap();
    let top = env.maps().unwrap().max_height();
    env.reset(Some(4), ResetOptions::default()).unwrap();
    let (low, key) = (env.terrain().max(), env.maps().unwrap().current());
    assert!(low <= 0.25 * top + 1e-4, "stage 1 map reaches {low} m");
    env.set_terrain_weight(1.0).unwrap();
    env.reset(Some(4), ResetOptions::default()).unwrap();
    assert_eq!(env.maps().unwrap().current(), key);
    let high = env.terrain().max();
    assert!(
        (high - 4.0 * low).abs() < 1e-3,
        "{high} m is not 4 x {low} m"
    );
    assert!(env.set_terrain_weight(1.5).is_err());
    let mut fixed = RockCrawlEnv::new(EnvConfig::stage(1), &asset_dir()).unwrap();
    assert!(fixed.set_terrain_weight(0.5).is_err());
}

#[test]
fn each_vector_env_member_has_its_own_deterministic_map_stream() {
    let cfg = config(4, 1.0);
    let mut a = VecEnv::new(&cfg, 3, &asset_dir()).unwrap();
    let mut b = VecEnv::new(&cfg, 3, &asset_dir()).unwrap();
    a.reset(Some(9)).unwrap();
    b.reset(Some(9)).unwrap();
    for (x, y) in a.envs().iter().zip(b.envs()) {
        assert_eq!(bits(x), bits(y), "same config and seed, another map");
    }
    // The same seed in every member: the same course index, another course.
    for env in a.envs_mut() {
        env.reset(Some(5), ResetOptions::default()).unwrap();
    }
    let envs = a.envs();
    let key = envs[0].maps().unwrap().current();
    assert!(envs.iter().all(|e| e.maps().unwrap().current() == key));
    assert_ne!(bits(&envs[0]), bits(&envs[1]));
    assert_ne!(bits(&envs[1]), bits(&envs[2]));
}

#[test]
fn variety_is_a_run_config_option_and_single_map_users_get_the_generated_course() {
    let text = "stage = 2\n[terrain]\nkind = \"variety\"\ngenerated_fraction = 0.25\npool = 8\n";
    let cfg = EnvConfig::from_toml(text, "test").unwrap();
    let TerrainChoice::Variety(v) = &cfg.terrain else {
        panic!("{:?}", cfg.terrain)
    };
    assert_eq!((v.generated_fraction, v.pool), (0.25, 8));
    assert_eq!(v.scans, [1, 2, 3, 4, 5, 6, 7, 8, 9, 19]);
    let back = EnvConfig::from_toml(&cfg.to_toml().unwrap(), "round trip").unwrap();
    assert_eq!(back, cfg);
    let course = EnvConfig::stage(2).build_terrain(&asset_dir()).unwrap();
    assert_eq!(cfg.build_terrain(&asset_dir()).unwrap(), course);
}

#[test]
fn bad_variety_configs_are_clear_errors() {
    let cases = [
        ("generated_fraction = 1.5", "generated_fraction"),
        ("generated_fraction = -0.1", "generated_fraction"),
        ("generated_fraction = nan", "generated_fraction"),
        ("scans = []", "scans"),
        ("scans = [11]", "held-out"),
        ("scans = [3, 10]", "held-out"),
        ("scans = [13]", "not a bundled"),
        ("pool = 0", "pool"),
        ("pool = 100000", "pool"),
        ("pool = -1", "invalid env config"),
        ("colour = 3", "unknown field"),
    ];
    for (line, expect) in cases {
        let text = format!("[terrain]\nkind = \"variety\"\n{line}\n");
        let err = EnvConfig::from_toml(&text, "test").unwrap_err().to_string();
        assert!(err.contains(expect), "`{line}`: {err}");
    }
    // Only generated courses: no scan needed.
    EnvConfig::from_toml(
        "[terrain]\nkind = \"variety\"\ngenerated_fraction = 1.0\nscans = []\n",
        "t",
    )
    .unwrap();
}
