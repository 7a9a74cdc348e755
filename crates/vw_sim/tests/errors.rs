//! Bad input gives clear errors; blow-ups give faults, never panics.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use vw_sim::{DriveCommand, SimConfig, SimError, SimFault, Simulator, V4W_TOML, VehicleModel};
use vw_terrain::{Heightmap, Pose2};

fn sim() -> Simulator {
    let map = Heightmap::with_cell_size([2.0, 2.0], 0.05, 0.0).unwrap();
    let mut sim = Simulator::new(&map, VehicleModel::v4w().unwrap(), SimConfig::default()).unwrap();
    sim.spawn(Pose2::new(0.0, 0.0, 0.0)).unwrap();
    sim
}

#[test]
fn nan_command_is_a_clear_error_and_leaves_the_sim_usable() {
    let mut sim = sim();
    let err = sim.step(DriveCommand::new(f32::NAN, 0.0)).unwrap_err();
    assert!(
        matches!(err, SimError::InvalidCommand { field: "speed", .. }),
        "{err}"
    );
    assert!(err.to_string().contains("speed"));
    let err = sim.step(DriveCommand::new(0.5, f32::INFINITY)).unwrap_err();
    assert!(err.to_string().contains("steering"), "{err}");
    assert!(DriveCommand::from_normalized(f32::NAN, 0.0, sim.model()).is_err());
    sim.step(DriveCommand::new(0.5, 0.0)).unwrap();
}

#[test]
fn out_of_range_commands_are_clipped() {
    let mut sim = sim();
    sim.set_command(DriveCommand::new(100.0, -5.0)).unwrap();
    let c = sim.command();
    assert_eq!(c.speed, sim.model().drive.max_speed_forward);
    assert_eq!(c.steering, -sim.model().max_steering());
}

#[test]
fn corrupted_model_files_give_clear_errors() {
    let dir = std::env::temp_dir().join(format!("vw_sim_errors_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let garbage = dir.join("garbage.toml");
    std::fs::write(&garbage, b"\x00\x01 not = [toml").unwrap();
    let err = VehicleModel::from_file(&garbage).unwrap_err().to_string();
    assert!(err.contains("garbage.toml"), "{err}");

    let truncated = dir.join("truncated.toml");
    std::fs::write(&truncated, &V4W_TOML[..V4W_TOML.len() / 2]).unwrap();
    let err = VehicleModel::from_file(&truncated).unwrap_err().to_string();
    assert!(err.contains("truncated.toml"), "{err}");

    let nan = dir.join("nan.toml");
    std::fs::write(&nan, V4W_TOML.replace("mass = 2.0", "mass = nan")).unwrap();
    let err = VehicleModel::from_file(&nan).unwrap_err();
    assert!(
        matches!(&err, SimError::InvalidModel { field, .. } if field == "chassis.mass"),
        "{err}"
    );

    let negative = V4W_TOML.replace("radius = 0.06", "radius = -0.06");
    let err = VehicleModel::from_toml(&negative, "neg")
        .unwrap_err()
        .to_string();
    assert!(err.contains("wheel.radius"), "{err}");

    let missing = dir.join("missing.toml");
    let err = VehicleModel::from_file(&missing).unwrap_err();
    assert!(matches!(err, SimError::Io { .. }), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn exploding_state_is_a_fault_not_a_panic() {
    let mut sim = sim();
    sim.inject_nan_for_tests();
    let err = sim.step(DriveCommand::new(0.5, 0.0)).unwrap_err();
    assert!(matches!(err, SimError::Fault(_)), "{err}");
    assert!(sim.fault().is_some());
    // The episode stays over until the next spawn...
    assert!(matches!(
        sim.step(DriveCommand::stop()),
        Err(SimError::Fault(_))
    ));
    // ...which recovers.
    sim.spawn(Pose2::new(0.0, 0.0, 0.0)).unwrap();
    assert!(sim.fault().is_none());
    sim.step(DriveCommand::new(0.5, 0.0)).unwrap();
    let f = SimFault::Quarantined {
        bodies: 1,
        time: 0.0,
    };
    assert!(f.to_string().contains("quarantined"));
}

#[test]
fn bad_config_and_spawn_are_rejected() {
    let map = Heightmap::with_cell_size([2.0, 2.0], 0.05, 0.0).unwrap();
    let m = VehicleModel::v4w().unwrap();
    let cfg = SimConfig {
        control_dt: 0.0123,
        ..SimConfig::default()
    };
    let err = Simulator::new(&map, m.clone(), cfg)
        .unwrap_err()
        .to_string();
    assert!(err.contains("control_dt"), "{err}");
    let cfg = SimConfig::default().with_physics_dt(f32::NAN);
    assert!(Simulator::new(&map, m.clone(), cfg).is_err());
    let mut sim = Simulator::new(&map, m, SimConfig::default()).unwrap();
    assert!(
        matches!(sim.step(DriveCommand::stop()), Err(SimError::NotSpawned)),
        "stepping before spawn"
    );
    assert!(matches!(sim.state(), Err(SimError::NotSpawned)));
    let err = sim
        .spawn(Pose2::new(5.0, 0.0, 0.0))
        .unwrap_err()
        .to_string();
    assert!(err.contains("off the terrain"), "{err}");
}
