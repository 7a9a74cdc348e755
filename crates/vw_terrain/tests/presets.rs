//! Built-in presets parse, build, and survive a TOML round trip.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use vw_terrain::{TerrainPreset, asset_dir};

#[test]
fn every_builtin_preset_builds_and_round_trips() {
    for name in TerrainPreset::builtin_names() {
        let preset = TerrainPreset::builtin(name).unwrap();
        assert_eq!(preset.name, name);
        let again = TerrainPreset::from_toml(&preset.to_toml().unwrap(), name).unwrap();
        assert_eq!(again, preset, "{name}");
        let map = preset.build(&asset_dir()).unwrap();
        let range = preset.height_range();
        assert!(
            map.min() >= range.min - 1e-6 && map.max() <= range.max + 1e-6,
            "{name}: {}",
            map.stats()
        );
    }
}

#[test]
fn stage_presets_share_one_course() {
    // Same seed and source: the stages differ only by weight (eq. 1).
    let stages: Vec<_> = (1..=4).map(|k| TerrainPreset::stage(k).unwrap()).collect();
    for s in &stages[1..] {
        assert_eq!((s.seed, &s.source), (stages[0].seed, &stages[0].source));
    }
}
