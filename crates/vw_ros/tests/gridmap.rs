//! GridMap decoding against a message built by hand in grid_map's layout (column-major,
//! non-zero circular-buffer start index, NaN cells), the NaN rule, and the crop the node
//! builds against the crop the simulator's sampler gives on the same ground.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use vw_ros::fill::{FillConfig, fill_nearest, to_heightmap};
use vw_ros::gridmap::GridMapLayer;
use vw_ros::observe::{Observer, VehicleState};
use vw_terrain::{CropConfig, CropSampler, Heightmap, OffMap, Pose2};

/// 3 rows (x) by 2 columns (y) of 1 m cells centred on the origin, buffer started at
/// row 1, column 1. Index (i, j) is centred at x = 1 - i, y = 0.5 - j, and holds
/// 10 x + (1 if y > 0 else 2): (0,0) 11, (0,1) 12, (1,0) 1, (1,1) 2, (2,0) -9, (2,1) -8.
/// Buffer (r, c) holds index ((r - 1) mod 3, (c - 1) mod 2), stored at data[c * 3 + r]:
/// column c = 0 is j = 1: rows r = 0, 1, 2 are i = 2, 0, 1 -> -8, 12, 2;
/// column c = 1 is j = 0 -> -9, 11, 1. Cell (1,1) (the 2) is unobserved: NaN.
fn hand_built() -> GridMapLayer {
    GridMapLayer {
        resolution: 1.0,
        length_x: 3.0,
        length_y: 2.0,
        centre: [0.0, 0.0],
        orientation: [0.0, 0.0, 0.0, 1.0],
        dims: vec![("column_index".into(), 2, 6), ("row_index".into(), 3, 3)],
        data_offset: 0,
        data: vec![-8.0, 12.0, f32::NAN, -9.0, 11.0, 1.0],
        outer_start_index: 1,
        inner_start_index: 1,
    }
}

#[test]
fn a_hand_built_message_decodes_to_grid_map_indices_and_positions() {
    let cells = hand_built().decode().unwrap();
    assert_eq!((cells.rows, cells.cols), (3, 2));
    let v = &cells.values;
    assert_eq!(
        [v[0], v[1], v[2], v[4], v[5]],
        [11.0, 12.0, 1.0, -9.0, -8.0]
    );
    assert!(v[3].is_nan());
    assert_eq!(cells.position(0, 0), [1.0, 0.5]);
    assert_eq!(cells.position(2, 1), [-1.0, -0.5]);
    // The height grid puts each value at its cell's position (the map centre at 0).
    let map = to_heightmap(&cells, -100.0).unwrap();
    assert_eq!(map.height_at(1.0, 0.5), Some(11.0));
    assert_eq!(map.height_at(1.0, -0.5), Some(12.0));
    assert_eq!(map.height_at(-1.0, 0.5), Some(-9.0));
    assert_eq!(map.height_at(0.0, -0.5), Some(-100.0));
    // Round trip through the encoder with another start index.
    let again = GridMapLayer::encode(&cells, [2, 0])
        .unwrap()
        .decode()
        .unwrap();
    assert_eq!(again.values[..3], cells.values[..3]);
}

#[test]
fn malformed_layouts_are_errors_that_say_what_is_wrong() {
    let mut m = hand_built();
    m.dims.swap(0, 1);
    assert!(m.decode().unwrap_err().to_string().contains("column_index"));
    let mut m = hand_built();
    m.data.pop();
    assert!(m.decode().unwrap_err().to_string().contains("5 values"));
    let mut m = hand_built();
    m.outer_start_index = 3;
    assert!(m.decode().unwrap_err().to_string().contains("start index"));
    let mut m = hand_built();
    let h = std::f64::consts::FRAC_1_SQRT_2;
    m.orientation = [0.0, 0.0, h, h];
    assert!(m.decode().unwrap_err().to_string().contains("axis-aligned"));
    let mut m = hand_built();
    m.resolution = 0.0;
    assert!(m.decode().is_err());
}

#[test]
fn nan_cells_copy_the_nearest_observed_cell_within_the_radius_only() {
    let mut cells = hand_built().decode().unwrap();
    fill_nearest(&mut cells, 1);
    // (1,1)'s neighbours are observed: it copies one of them.
    assert!([11.0, 12.0, 1.0, -9.0, -8.0].contains(&cells.values[3]));
    // A 1 x 9 strip observed only at one end fills 3 cells out, no further.
    let mut strip = GridMapLayer {
        resolution: 0.1,
        length_x: 0.9,
        length_y: 0.2,
        centre: [0.0, 0.0],
        orientation: [0.0, 0.0, 0.0, 1.0],
        dims: vec![("column_index".into(), 2, 18), ("row_index".into(), 9, 9)],
        data_offset: 0,
        data: vec![f32::NAN; 18],
        outer_start_index: 0,
        inner_start_index: 0,
    };
    strip.data[0] = 5.0;
    let mut cells = strip.decode().unwrap();
    fill_nearest(&mut cells, 3);
    let filled: Vec<bool> = (0..9).map(|i| cells.values[i * 2].is_finite()).collect();
    assert_eq!(
        filled,
        [true, true, true, true, false, false, false, false, false]
    );
}

/// A 360 x 360 map at 0.008 m of the plane h = 0.1 x + 0.05 y around `centre`, NaN under
/// a 0.2 m square at the vehicle.
fn plane_map(centre: [f64; 2], vehicle: [f64; 2]) -> GridMapLayer {
    let n = 360;
    let mut cells = vw_ros::gridmap::GridCells {
        rows: n,
        cols: n,
        resolution: 0.008,
        centre,
        values: vec![0.0; n * n],
    };
    for i in 0..n {
        for j in 0..n {
            let [x, y] = cells.position(i, j);
            let under = (x - vehicle[0]).abs() < 0.1 && (y - vehicle[1]).abs() < 0.1;
            cells.values[i * n + j] = if under {
                f32::NAN
            } else {
                (0.1 * x + 0.05 * y) as f32
            };
        }
    }
    GridMapLayer::encode(&cells, [77, 301]).unwrap()
}

#[test]
fn the_crop_is_heading_aligned_like_the_simulators() {
    let observer = Observer {
        crop: CropConfig::default(),
        fill: FillConfig::default(),
    };
    for yaw in [0.0f32, 1.2, -2.5] {
        let centre = [3.004, -1.996];
        let pos = [3.1, -2.05];
        let state = VehicleState {
            position: pos,
            yaw,
            tilt: [0.0, 0.0],
            speed: 0.4,
        };
        let goal = [pos[0] + 2.0, pos[1]];
        let cells = plane_map(centre, pos).decode().unwrap();
        let obs = observer.observe(cells, &state, goal).unwrap();
        assert!(
            (obs.heading_error + yaw).abs() < 1e-5,
            "{}",
            obs.heading_error
        );
        // The same plane as a simulator heightmap, sampled by the simulator's sampler.
        let plane = Heightmap::from_fn(401, 401, [8.0, 8.0], |x, y| 0.1 * x + 0.05 * y).unwrap();
        let (px, py) = (pos[0] as f32, pos[1] as f32);
        let want = CropSampler::new(CropConfig::default())
            .unwrap()
            .sample(
                &plane,
                Pose2::new(px, py, yaw),
                plane.height_at(px, py).unwrap(),
            )
            .unwrap();
        // Observed ground (cells over 0.15 m from the vehicle) is the same surface:
        // every cell differs by one offset, the reference height, which the filled
        // footprint hole puts within the plane's rise over 0.1 m of the true one.
        let diffs: Vec<f32> = (0..64 * 64)
            .filter(|k| {
                let (r, c) = ((k / 64) as f32 - 31.5, (k % 64) as f32 - 31.5);
                r.hypot(c) * 0.02 > 0.15
            })
            .map(|k| obs.crop[k] - want[k])
            .collect();
        let (lo, hi) = diffs
            .iter()
            .fold((f32::MAX, f32::MIN), |(lo, hi), &d| (lo.min(d), hi.max(d)));
        assert!(hi - lo < 1e-3, "yaw {yaw}: offsets {lo}..{hi}");
        assert!(lo.abs() < 0.016, "yaw {yaw}: reference off by {lo}");
    }
}

#[test]
fn unobserved_ground_far_from_any_observation_reads_as_a_drop() {
    let observer = Observer {
        crop: CropConfig {
            off_map: OffMap::Height(-0.5),
            ..CropConfig::default()
        },
        fill: FillConfig::default(),
    };
    let pos = [0.0, 0.0];
    let mut layer = plane_map([0.0, 0.0], pos);
    let mut cells = layer.decode().unwrap();
    // Everything more than 0.2 m ahead (+x) unobserved.
    for i in 0..cells.rows {
        for j in 0..cells.cols {
            if cells.position(i, j)[0] > 0.2 {
                cells.values[i * cells.cols + j] = f32::NAN;
            }
        }
    }
    layer = GridMapLayer::encode(&cells, [0, 0]).unwrap();
    let state = VehicleState {
        position: pos,
        yaw: 0.0,
        tilt: [0.0, 0.0],
        speed: 0.0,
    };
    let obs = observer
        .observe(layer.decode().unwrap(), &state, [2.0, 0.0])
        .unwrap();
    // Row 0 is 0.63 m ahead, more than 0.3 m from observed ground: a 0.5 m drop.
    assert!((obs.crop[32] + 0.5).abs() < 0.05, "{}", obs.crop[32]);
    // Row 20 is 0.23 m ahead, within 0.3 m of the last observed row: its height.
    let filled = obs.crop[20 * 64 + 32];
    assert!((filled - 0.02).abs() < 0.015, "{filled}");
    // The vehicle off the map is an error, not a made-up crop.
    let off = VehicleState {
        position: [5.0, 0.0],
        ..state
    };
    let err = observer
        .observe(layer.decode().unwrap(), &off, [6.0, 0.0])
        .unwrap_err();
    assert!(err.to_string().contains("off the elevation map"), "{err}");
}
