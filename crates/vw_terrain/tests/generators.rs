//! Generators are pure functions of (config, seed).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use vw_terrain::{
    RockFieldConfig, Scan, ScanPatchConfig, ScanSet, asset_dir, generate_rock_field,
    generate_scan_patches,
};

fn rocks(seed: u64, cfg: &RockFieldConfig) -> Vec<u32> {
    let map = generate_rock_field(cfg, &mut ChaCha8Rng::seed_from_u64(seed)).unwrap();
    map.heights().iter().map(|h| h.to_bits()).collect()
}

#[test]
fn rock_field_same_seed_same_map_different_seed_different_map() {
    let cfg = RockFieldConfig::default();
    assert_eq!(rocks(7, &cfg), rocks(7, &cfg));
    assert_ne!(rocks(7, &cfg), rocks(8, &cfg));
}

#[test]
fn rock_field_never_exceeds_its_height_limit() {
    for (seed, max_height) in [(1u64, 0.5f32), (2, 0.2), (3, 0.05)] {
        let cfg = RockFieldConfig {
            max_height,
            rock_count: 400,
            ..Default::default()
        };
        let map = generate_rock_field(&cfg, &mut ChaCha8Rng::seed_from_u64(seed)).unwrap();
        assert!(
            map.max() <= max_height && map.min() >= 0.0,
            "seed {seed}: {}",
            map.stats()
        );
    }
}

#[test]
fn rock_field_looks_like_the_testbed() {
    // Hundreds of ~0.3 m rocks on 3.1 m x 1.3 m: most of the floor is covered, and
    // the relief is rugged rather than a plateau.
    let map = generate_rock_field(
        &RockFieldConfig::default(),
        &mut ChaCha8Rng::seed_from_u64(11),
    )
    .unwrap();
    let covered =
        map.heights().iter().filter(|&&h| h > 0.01).count() as f32 / map.heights().len() as f32;
    assert!(covered > 0.8, "coverage {covered}");
    let s = map.stats();
    assert!(s.std_dev > 0.04 && s.mean_slope_deg > 15.0, "{s}");
}

#[test]
fn scan_patches_same_seed_same_map_different_seed_different_map() {
    let set = ScanSet::testbed().unwrap();
    let field = Scan::load(asset_dir().join("terrain/testbed/scan_19.bmp"), &set.config)
        .unwrap()
        .rock_field()
        .unwrap();
    let cfg = ScanPatchConfig::default();
    let run = |seed| {
        generate_scan_patches(&cfg, &field, &mut ChaCha8Rng::seed_from_u64(seed))
            .unwrap()
            .heights()
            .iter()
            .map(|h| h.to_bits())
            .collect::<Vec<_>>()
    };
    assert_eq!(run(5), run(5));
    assert_ne!(run(5), run(6));
    let map = generate_scan_patches(&cfg, &field, &mut ChaCha8Rng::seed_from_u64(5)).unwrap();
    assert!(map.max() <= cfg.max_height);
}
