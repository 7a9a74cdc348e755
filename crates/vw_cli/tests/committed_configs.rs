//! Every config and checkpoint committed to the repository loads with today's strict
//! parsers (`deny_unknown_fields`), and the run configs among them are already in
//! today's layout (`vw upgrade` would leave them as they are).

#![allow(clippy::expect_used, clippy::unwrap_used)]

use std::path::{Path, PathBuf};

use vw_planners::PlannersConfig;
use vw_policy::Agent;
use vw_rl::checkpoint::{CONFIG_FILE, VERSION, read_manifest};
use vw_rl::migrate::upgrade_run_table;
use vw_rl::{LEARNER_KEY, TrainConfig};
use vw_sim::{SimConfig, VehicleModel};
use vw_swae::{FrozenEncoder, SwaeConfig};
use vw_terrain::{ScanSet, TerrainPreset};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Where committed configs live (everything else in the tree is code or build output).
const CONFIG_ROOTS: [&str; 4] = [
    "assets",
    "crates/vw_terrain/presets",
    "docs",
    "python/vertiwheel/assets",
];

fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            walk(&p, out);
        } else {
            out.push(p);
        }
    }
}

fn committed(name_ends: &str) -> Vec<PathBuf> {
    let mut files = Vec::new();
    for r in CONFIG_ROOTS {
        walk(&root().join(r), &mut files);
    }
    files.retain(|p| p.to_string_lossy().ends_with(name_ends));
    files
}

/// Loads a committed TOML file with the parser its place says it is for; returns the kind.
fn load(path: &Path) -> Result<&'static str, String> {
    let text = std::fs::read_to_string(path).map_err(|e| e.to_string())?;
    let table: toml::Table = toml::from_str(&text).map_err(|e| e.to_string())?;
    let name = path.file_name().unwrap().to_string_lossy();
    let parent = path.parent().unwrap();
    let e = |e: &dyn std::fmt::Display| e.to_string();
    if parent.ends_with("presets") {
        if table.contains_key("files") {
            ScanSet::from_file(path).map_err(|x| e(&x))?;
            return Ok("scan set");
        }
        TerrainPreset::from_file(path).map_err(|x| e(&x))?;
        return Ok("terrain preset");
    }
    if parent.ends_with("vehicles") {
        VehicleModel::from_file(path).map_err(|x| e(&x))?;
        return Ok("vehicle model");
    }
    if name == "encoder.toml" {
        FrozenEncoder::load(parent).map_err(|x| e(&x))?;
        return Ok("encoder");
    }
    if parent.ends_with("swae") {
        SwaeConfig::from_file(path).map_err(|x| e(&x))?;
        return Ok("swae config");
    }
    if name == "env.toml" {
        vw_env::EnvConfig::from_file(path).map_err(|x| e(&x))?;
        return Ok("env config");
    }
    if name == "sim.toml" {
        let sim: SimConfig = toml::from_str(&text).map_err(|x| e(&x))?;
        sim.validate().map_err(|x| e(&x))?;
        return Ok("simulator config");
    }
    if name == "planner.toml" {
        PlannersConfig::from_toml(&text, &path.display().to_string()).map_err(|x| e(&x))?;
        return Ok("planner config");
    }
    if ["ppo", "total_steps", LEARNER_KEY]
        .iter()
        .any(|k| table.contains_key(*k))
    {
        TrainConfig::from_toml(&text, &path.display().to_string()).map_err(|x| e(&x))?;
        let mut upgraded = table.clone();
        upgrade_run_table(&mut upgraded).map_err(|x| e(&x))?;
        if upgraded != table {
            return Err("an earlier layout: run `vw upgrade` on it".into());
        }
        return Ok("run config");
    }
    Err("no loader knows this file: add one to this test".into())
}

#[test]
fn every_committed_config_loads_in_todays_layout() {
    let files = committed(".toml");
    let mut failures = Vec::new();
    let mut kinds = std::collections::BTreeMap::<&str, usize>::new();
    for p in &files {
        match load(p) {
            Ok(kind) => *kinds.entry(kind).or_default() += 1,
            Err(e) => failures.push(format!("{}: {e}", p.display())),
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    // The bundled ones at least: both policies twice (assets/ and the wheel's copy).
    assert!(kinds["run config"] >= 4, "{kinds:?}");
    assert!(
        kinds["terrain preset"] >= 5 && kinds["planner config"] >= 1,
        "{kinds:?}"
    );
}

/// ... and in today's format, its `config.toml` (the run's choices) saying what the full
/// config it resumes from (`resolved_config.toml`) is.
#[test]
fn every_committed_checkpoint_loads_as_a_run_and_as_a_policy() {
    let manifests = committed("manifest.json");
    assert!(manifests.len() >= 4, "{manifests:?}");
    let assets = root().join("assets");
    for m in manifests {
        let dir = m.parent().unwrap();
        let (config, manifest) =
            read_manifest(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
        assert_eq!(
            manifest.version,
            VERSION,
            "{}: run `vw upgrade` on it",
            dir.display()
        );
        let choices = TrainConfig::from_file(dir.join(CONFIG_FILE)).unwrap();
        assert_eq!(choices, config, "{}", dir.display());
        let agent = Agent::load(dir, &assets).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
        assert_eq!(agent.uses_tilt(), config.experimental.tilt_input);
        assert_eq!(agent.action_prior(), config.ppo.action_prior);
    }
}
