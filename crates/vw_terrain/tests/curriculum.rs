//! Paper eq. 1: stage blending.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use vw_terrain::{Curriculum, Heightmap, TerrainPreset, asset_dir, blend, interpolate};

fn rugged() -> Heightmap {
    TerrainPreset::stage(4)
        .unwrap()
        .build_rugged(&asset_dir())
        .unwrap()
}

#[test]
fn blend_at_half_is_the_pixel_mean() {
    let b = rugged();
    let a =
        Heightmap::from_fn(b.nx(), b.ny(), b.extent(), |x, y| 0.1 * x + 0.05 * y + 0.2).unwrap();
    let mid = blend(&a, &b, 0.5).unwrap();
    for ((m, x), y) in mid.heights().iter().zip(a.heights()).zip(b.heights()) {
        assert!((m - 0.5 * (x + y)).abs() < 1e-6);
    }
}

#[test]
fn weight_zero_is_flat_and_one_is_the_rugged_map() {
    let r = rugged();
    let flat = interpolate(&r, 0.0).unwrap();
    assert!(flat.heights().iter().all(|&h| h == 0.0));
    assert_eq!(interpolate(&r, 1.0).unwrap(), r);
}

#[test]
fn stages_scale_the_rugged_map_by_their_weight() {
    let r = rugged();
    let curriculum = Curriculum::default();
    assert_eq!(curriculum.weights, vec![0.25, 0.5, 0.75, 1.0]);
    for stage in 1..=4 {
        let preset = TerrainPreset::stage(stage).unwrap();
        assert_eq!(preset.weight, curriculum.weight(stage).unwrap());
        let map = preset.build(&asset_dir()).unwrap();
        assert!(
            (map.max() - preset.weight * r.max()).abs() < 1e-6,
            "stage {stage}"
        );
    }
    assert!(curriculum.weight(0).is_err() && curriculum.weight(5).is_err());
}

#[test]
fn blend_rejects_mismatched_grids_and_bad_weights() {
    let a = Heightmap::flat(10, 10, [1.0, 1.0], 0.0).unwrap();
    let b = Heightmap::flat(11, 10, [1.0, 1.0], 0.0).unwrap();
    assert!(blend(&a, &b, 0.5).is_err());
    assert!(blend(&a, &a, 1.5).is_err());
    assert!(blend(&a, &a, f32::NAN).is_err());
}
