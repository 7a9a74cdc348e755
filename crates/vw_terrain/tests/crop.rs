//! The local elevation crop against analytic surfaces.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::f32::consts::FRAC_PI_2;

use vw_terrain::{CropConfig, CropSampler, Heightmap, OffMap, Pose2, TerrainPreset, asset_dir};

const N: usize = 64;
const CELL: f32 = 0.02;

fn sampler() -> CropSampler {
    CropSampler::new(CropConfig::default()).unwrap()
}

/// Vehicle-frame offset of crop cell (r, c): row 0 ahead, column 0 to the left.
fn local(r: usize, c: usize) -> (f32, f32) {
    let h = (N - 1) as f32 / 2.0;
    ((h - r as f32) * CELL, (h - c as f32) * CELL)
}

#[test]
fn crop_of_a_rotated_plane_matches_the_analytic_heights() {
    // z = a x + b y + c: bilinear interpolation is exact on planes.
    let (a, b, c) = (0.3f32, -0.2f32, 0.4f32);
    let map = Heightmap::from_fn(401, 301, [4.0, 3.0], |x, y| a * x + b * y + c).unwrap();
    for &(px, py, yaw) in &[
        (0.0f32, 0.0f32, 0.0f32),
        (0.4, -0.2, 0.7),
        (-0.5, 0.1, -2.4),
    ] {
        let reference = 0.25;
        let crop = sampler()
            .sample(&map, Pose2::new(px, py, yaw), reference)
            .unwrap();
        let (s, co) = yaw.sin_cos();
        for r in 0..N {
            for col in 0..N {
                let (f, l) = local(r, col);
                let (x, y) = (px + co * f - s * l, py + s * f + co * l);
                let expect = a * x + b * y + c - reference;
                let got = crop[r * N + col];
                assert!(
                    (got - expect).abs() < 1e-4,
                    "pose ({px},{py},{yaw}) cell ({r},{col}): {got} vs {expect}"
                );
            }
        }
    }
}

#[test]
fn slope_ahead_reads_uphill_in_front_rows() {
    // Ground rising along +y; a vehicle facing +y must see it rise toward row 0.
    let map = Heightmap::from_fn(201, 201, [2.0, 2.0], |_, y| 0.5 * y).unwrap();
    let crop = sampler()
        .sample(&map, Pose2::new(0.0, 0.0, FRAC_PI_2), 0.0)
        .unwrap();
    assert!(crop[0] > crop[(N - 1) * N]);
    assert!(
        (crop[0] - crop[N - 1]).abs() < 1e-5,
        "a row across the slope is level"
    );
}

#[test]
fn heading_90_is_the_rotation_of_heading_0() {
    let map = TerrainPreset::stage(4)
        .unwrap()
        .build(&asset_dir())
        .unwrap();
    let s = sampler();
    let c0 = s.sample(&map, Pose2::new(0.2, 0.0, 0.0), 0.1).unwrap();
    let c90 = s
        .sample(&map, Pose2::new(0.2, 0.0, FRAC_PI_2), 0.1)
        .unwrap();
    // Facing +y, "ahead" is +y and "left" is -x: crop90[r][c] = crop0[N-1-c][r].
    for r in 0..N {
        for c in 0..N {
            let (a, b) = (c90[r * N + c], c0[(N - 1 - c) * N + r]);
            assert!((a - b).abs() < 2e-4, "({r},{c}): {a} vs {b}");
        }
    }
}

#[test]
fn off_map_cells_take_the_configured_value() {
    let map = Heightmap::flat(11, 11, [1.0, 1.0], 0.3).unwrap();
    let fill = CropSampler::new(CropConfig {
        off_map: OffMap::Height(-1.0),
        ..Default::default()
    })
    .unwrap();
    // At the map's right edge facing +x, the front half of the crop is off the map.
    let crop = fill.sample(&map, Pose2::new(0.5, 0.0, 0.0), 0.0).unwrap();
    assert_eq!(crop[0], -1.0);
    assert!((crop[(N - 1) * N + N / 2] - 0.3).abs() < 1e-6);
    let clamp = CropSampler::new(CropConfig {
        off_map: OffMap::Clamp,
        ..Default::default()
    })
    .unwrap();
    let crop = clamp.sample(&map, Pose2::new(0.5, 0.0, 0.0), 0.0).unwrap();
    assert!(crop.iter().all(|&v| (v - 0.3).abs() < 1e-6));
}

#[test]
fn bad_crop_inputs_are_errors() {
    let map = Heightmap::flat(11, 11, [1.0, 1.0], 0.0).unwrap();
    let s = sampler();
    assert!(s.sample(&map, Pose2::new(f32::NAN, 0.0, 0.0), 0.0).is_err());
    assert!(
        s.sample(&map, Pose2::new(0.0, 0.0, 0.0), f32::INFINITY)
            .is_err()
    );
    assert!(
        s.sample_into(&map, Pose2::default(), 0.0, &mut [0.0; 10])
            .is_err()
    );
    assert!(
        CropSampler::new(CropConfig {
            cell_size: -0.02,
            ..Default::default()
        })
        .is_err()
    );
    assert!(
        CropSampler::new(CropConfig {
            size: 1,
            ..Default::default()
        })
        .is_err()
    );
}

#[test]
fn crop_matches_a_cell_by_cell_reference_anywhere_on_and_off_the_map() {
    // The sampler finds each row's on-map run analytically and steps in fixed point;
    // a naive per-cell evaluation through `Heightmap::height_at` must agree everywhere.
    use rand::{RngExt, SeedableRng};
    let map = TerrainPreset::stage(3)
        .unwrap()
        .build(&asset_dir())
        .unwrap();
    let off = -0.7;
    let s = CropSampler::new(CropConfig {
        off_map: OffMap::Height(off),
        ..Default::default()
    })
    .unwrap();
    let clamp = CropSampler::new(CropConfig {
        off_map: OffMap::Clamp,
        ..Default::default()
    })
    .unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(42);
    let [ex, ey] = map.extent();
    let mut off_cells = 0;
    for _ in 0..100 {
        let pose = Pose2::new(
            rng.random_range(-0.6 * ex..0.6 * ex),
            rng.random_range(-0.6 * ey..0.6 * ey),
            rng.random_range(-std::f32::consts::PI..std::f32::consts::PI),
        );
        let reference = rng.random_range(0.0..0.3);
        let crop = s.sample(&map, pose, reference).unwrap();
        let clamped = clamp.sample(&map, pose, reference).unwrap();
        let (sn, cs) = pose.yaw.sin_cos();
        for r in 0..N {
            for c in 0..N {
                let (f, l) = local(r, c);
                let (x, y) = (pose.x + cs * f - sn * l, pose.y + sn * f + cs * l);
                // Cells within a hair of the edge may fall either way: skip them.
                let margin = (0.5 * ex - x.abs()).min(0.5 * ey - y.abs());
                if margin.abs() < 1e-4 {
                    continue;
                }
                let expect = map.height_at(x, y).map_or(off, |h| h) - reference;
                off_cells += usize::from(map.height_at(x, y).is_none());
                let got = crop[r * N + c];
                assert!(
                    (got - expect).abs() < 1e-3,
                    "{pose:?} ({r},{c}): {got} vs {expect}"
                );
                let expect_clamped = map.height_at_clamped(x, y) - reference;
                assert!(
                    (clamped[r * N + c] - expect_clamped).abs() < 1e-3,
                    "clamp {pose:?} ({r},{c})"
                );
            }
        }
    }
    assert!(
        off_cells > 10_000,
        "the poses must exercise off-map cells ({off_cells})"
    );
}

#[test]
fn excluded_cells_read_as_off_map() {
    // A 2 m x 2 m map at 0.3 m whose half x > 0.2 is excluded.
    let map = Heightmap::flat(201, 201, [2.0, 2.0], 0.3).unwrap();
    let valid = (0..201 * 201).map(|i| i % 201 <= 120).collect();
    let map = map.with_mask(valid).unwrap();
    let fill = CropSampler::new(CropConfig {
        off_map: OffMap::Height(-1.0),
        ..Default::default()
    })
    .unwrap();
    // Facing +x from x = 0: rows ahead farther than 0.2 m are excluded, the rest is ground.
    let crop = fill.sample(&map, Pose2::new(0.0, 0.0, 0.0), 0.0).unwrap();
    for r in 0..N {
        let (fwd, _) = local(r, N / 2);
        let v = crop[r * N + N / 2];
        if fwd > 0.21 {
            assert_eq!(v, -1.0, "row {r} ({fwd} m ahead)");
        } else if fwd < 0.19 {
            assert!((v - 0.3).abs() < 1e-6, "row {r} ({fwd} m ahead): {v}");
        }
    }
    // Clamp reads the nearest valid sample's height: the flat 0.3 m everywhere.
    let clamp = CropSampler::new(CropConfig {
        off_map: OffMap::Clamp,
        ..Default::default()
    })
    .unwrap();
    let crop = clamp.sample(&map, Pose2::new(0.0, 0.0, 0.0), 0.0).unwrap();
    assert!(crop.iter().all(|&v| (v - 0.3).abs() < 1e-6));
}
