//! Fuzzing the environment's config loaders: the env config (`EnvConfig` TOML, also what
//! the Python package's `config_toml=` takes) and the vehicle model (`VehicleModel` TOML,
//! `env.vehicle_model`). Each target runs for `VW_FUZZ_SECS` (default 10) or
//! `VW_FUZZ_CASES` executions (see `vw_fuzz`); every input must load or give an error,
//! never panic.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;

use vw_env::{EnvConfig, EnvError, TerrainChoice};
use vw_fuzz::Fuzz;
use vw_sim::{Corner, SimError, VehicleModel};
use vw_terrain::CropSampler;

/// Parses and validates a config, then checks what building an environment checks next
/// without building one: the crop, the physics, the episode length, the terrain preset
/// and the vehicle. Files named in the config are not read (a fuzzed path could name
/// anything); the loaders of those files have their own targets.
fn load_env_config(bytes: &[u8]) -> Result<(), String> {
    let text = String::from_utf8_lossy(bytes);
    let mut cfg = EnvConfig::from_toml(&text, "fuzz.toml").map_err(|e| e.to_string())?;
    CropSampler::new(cfg.crop).map_err(|e| e.to_string())?;
    cfg.sim.validate().map_err(|e| e.to_string())?;
    let _ = cfg.max_steps();
    if matches!(cfg.terrain, TerrainChoice::PresetFile { .. }) {
        cfg.terrain = TerrainChoice::Generated;
    }
    cfg.terrain_preset().map_err(|e: EnvError| e.to_string())?;
    cfg.vehicle_model = None;
    cfg.vehicle().map_err(|e| e.to_string())?;
    Ok(())
}

/// Parses and validates a model, then derives what the simulator derives from it.
fn load_vehicle(bytes: &[u8]) -> Result<(), SimError> {
    let text = String::from_utf8_lossy(bytes);
    let model = VehicleModel::from_toml(&text, "fuzz.toml")?;
    let _ = (model.total_mass(), model.static_sag(), model.cg_height());
    let _ = (model.static_side_tip_angle(), model.max_steering());
    for corner in Corner::ALL {
        let _ = model.wheel_rest_position(corner);
    }
    let _ = model.to_toml()?;
    Ok(())
}

fn env_seeds() -> Vec<Vec<u8>> {
    let mut seeds = vec![EnvConfig::default().to_toml().unwrap().into_bytes()];
    let mut cfg = EnvConfig::stage(3);
    cfg.terrain = TerrainChoice::Preset {
        name: "scan_patches".into(),
    };
    cfg.terrain_seed = Some(7);
    cfg.reward.goal_bonus = 2500.0;
    seeds.push(cfg.to_toml().unwrap().into_bytes());
    seeds.push(b"stage = 2\nepisode_seconds = 10.0\n[terrain]\nkind = \"real_scan\"\n".to_vec());
    seeds.push(
        b"[terrain]\nkind = \"preset_file\"\npath = \"x.toml\"\n[sim]\ncontrol_dt = 0.1\n".to_vec(),
    );
    seeds
}

fn vehicle_seeds() -> Vec<Vec<u8>> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/vehicles/v4w.toml");
    let bundled = std::fs::read(path).unwrap();
    let roundtrip = VehicleModel::v4w().unwrap().to_toml().unwrap().into_bytes();
    vec![bundled, roundtrip]
}

#[test]
fn fuzz_env_config() {
    Fuzz::single("env_config", env_seeds())
        .seed_words()
        .run_bytes(load_env_config);
}

#[test]
fn fuzz_vehicle_model() {
    Fuzz::single("vehicle_model", vehicle_seeds())
        .seed_words()
        .run_bytes(load_vehicle);
}
