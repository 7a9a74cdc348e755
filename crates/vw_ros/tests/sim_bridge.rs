//! The simulator bridge without roscore: its settings are checked, a `cmd_vel` drives the
//! vehicle and the robot's 0.5 s fallback stops it, time advances by the control period,
//! the published map is centred on the vehicle with the footprint NaN, and an ended
//! episode stays ended.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use vw_ros::sim::{Outcome, SimBridge, SimBridgeConfig};

fn assets() -> std::path::PathBuf {
    vw_terrain::asset_dir()
}

fn bridge(config: SimBridgeConfig) -> SimBridge {
    SimBridge::new(config, &assets()).unwrap()
}

fn seconds(b: &mut SimBridge, s: f64) {
    let steps = (s * 50.0).round() as usize;
    for _ in 0..steps {
        b.step().unwrap();
    }
}

#[test]
fn a_control_rate_below_1_hz_is_refused() {
    for hz in [0.0, 0.5, f64::NAN, f64::INFINITY] {
        let config = SimBridgeConfig {
            control_hz: hz,
            ..SimBridgeConfig::default()
        };
        let err = SimBridge::new(config, &assets()).unwrap_err().to_string();
        assert!(err.contains("control_hz"), "{hz}: {err}");
    }
}

#[test]
fn a_command_drives_and_without_a_new_one_the_robot_stops_after_the_timeout() {
    let mut b = bridge(SimBridgeConfig::default());
    let start = b.vehicle().unwrap().0.position;
    b.command(0.6, 0.0).unwrap();
    seconds(&mut b, 0.4);
    assert!((b.time() - 0.4).abs() < 1e-9, "{}", b.time());
    let driving = b.vehicle().unwrap().0;
    assert!(
        driving.speed > 0.3,
        "still inside the timeout: {}",
        driving.speed
    );
    // No command since t = 0: past 0.5 s the bridge commands a stop.
    seconds(&mut b, 1.6);
    let stopped = b.vehicle().unwrap().0;
    assert!(stopped.speed.abs() < 0.05, "{}", stopped.speed);
    let moved = (stopped.position[0] - start[0]).hypot(stopped.position[1] - start[1]);
    assert!(moved > 0.2, "it drove first: {moved}");
    // A bad command is an error and the last good one still stands.
    assert!(b.command(f64::NAN, 0.0).is_err());
}

#[test]
fn the_map_is_centred_on_the_vehicle_with_the_footprint_unobserved() {
    let with_hole = bridge(SimBridgeConfig::default());
    let full = bridge(SimBridgeConfig {
        nan_footprint: false,
        ..SimBridgeConfig::default()
    });
    let v = with_hole.vehicle().unwrap().0;
    let hole = with_hole.map_layer().unwrap().decode().unwrap();
    let filled = full.map_layer().unwrap().decode().unwrap();
    assert_eq!((hole.rows, hole.cols), (360, 360));
    let res = f64::from(hole.resolution);
    assert!((hole.centre[0] - v.position[0]).abs() <= 0.5 * res);
    assert!((hole.centre[1] - v.position[1]).abs() <= 0.5 * res);
    // The cell under the vehicle: NaN in the robot-like map, the ground in the other.
    let (i, j) = (180, 180);
    assert!(hole.values[i * 360 + j].is_nan());
    assert!(filled.values[i * 360 + j].is_finite());
    // The hole is the 0.45 m x 0.3 m footprint: about 0.135 m^2 of 0.008 m cells.
    let extra_nan = hole
        .values
        .iter()
        .zip(&filled.values)
        .filter(|(a, b)| a.is_nan() && !b.is_nan())
        .count();
    let want = 0.45 * 0.3 / (res * res);
    assert!(
        (extra_nan as f64 - want).abs() < 0.1 * want,
        "{extra_nan} cells, ~{want:.0}"
    );
    // Elsewhere both maps are the same ground.
    let same = hole
        .values
        .iter()
        .zip(&filled.values)
        .filter(|(a, _)| !a.is_nan())
        .all(|(a, b)| a == b);
    assert!(same);
}

#[test]
fn an_episode_without_commands_times_out_and_stays_ended() {
    let mut b = bridge(SimBridgeConfig {
        stage: 1,
        seed: 3,
        ..SimBridgeConfig::default()
    });
    let mut ended = None;
    for _ in 0..(16 * 50) {
        if let Some(o) = b.step().unwrap() {
            ended = Some(o.clone());
            break;
        }
    }
    assert_eq!(ended, Some(Outcome::Timeout));
    let t = b.time();
    assert_eq!(b.step().unwrap(), Some(&Outcome::Timeout));
    assert_eq!(b.time(), t, "an ended episode does not advance");
    assert_eq!(b.outcome().map(Outcome::name), Some("timeout"));
}
