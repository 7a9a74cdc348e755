//! Fuzzing the trainer's loaders: the training config (`TrainConfig` TOML), training
//! checkpoints (`vw_rl::load_checkpoint`) and policy directories
//! (`vw_policy::policy_dir::load_policy_checkpoint`, what `vw eval --policy` and
//! `vertiwheel.Policy` read). Each target runs for `VW_FUZZ_SECS` (default 10) or
//! `VW_FUZZ_CASES` executions (see `vw_fuzz`); every input must load or give an error,
//! never panic.
//!
//! A checkpoint input has four parts: `manifest.json`, `config.toml`, `model.bpk`,
//! `optim.bpk` (a missing part is a missing file). Loading checks each weight file's
//! length and FNV-1a 64 sum before parsing it, so before most loads the harness writes the
//! true sums of the mutated files into the manifest; otherwise mutated weights would never
//! get past the check.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};

use serde_json::Value;
use vw_fuzz::Fuzz;
use vw_rl::checkpoint::{CONFIG_FILE, MANIFEST_FILE, MODEL_FILE, OPTIM_FILE, RESOLVED_CONFIG_FILE};
use vw_rl::{PpoConfig, TrainConfig, Trainer, ValidationConfig, WarmStartConfig};

/// The files the loaders read (`config.toml`, the run's choices, is not read back).
const FILES: [&str; 4] = [MANIFEST_FILE, RESOLVED_CONFIG_FILE, MODEL_FILE, OPTIM_FILE];

/// One iteration of 2 envs x 16 steps with a small network: a complete checkpoint,
/// optimiser state included, in about a second.
fn tiny() -> TrainConfig {
    TrainConfig {
        total_steps: 32,
        checkpoint_every: 1,
        ppo: PpoConfig {
            num_envs: 2,
            num_steps: 16,
            num_minibatches: 2,
            update_epochs: 1,
            hidden: vec![8],
            ..PpoConfig::default()
        },
        warm_start: WarmStartConfig {
            samples: 32,
            epochs: 1,
            minibatch: 16,
            ..WarmStartConfig::default()
        },
        validation: ValidationConfig {
            every: 0,
            ..ValidationConfig::default()
        },
        ..TrainConfig::default()
    }
}

fn read_parts(dir: &Path) -> Vec<Vec<u8>> {
    FILES
        .iter()
        .map(|f| std::fs::read(dir.join(f)).unwrap_or_default())
        .collect()
}

/// A freshly trained checkpoint and the bundled policy (no optimiser state).
fn checkpoint_seeds(scratch: &Path) -> Vec<Vec<Vec<u8>>> {
    let run = scratch.join("seed-run");
    let mut trainer = Trainer::new(tiny(), &vw_terrain::asset_dir(), &run).unwrap();
    trainer.run(&mut |_| Ok(())).unwrap();
    let trained = read_parts(&run.join("checkpoint"));
    let mut bundled =
        read_parts(&vw_policy::Learner::RlResidual.bundled_dir(&vw_terrain::asset_dir()));
    bundled.truncate(3);
    vec![trained, bundled]
}

/// Writes `parts` as a checkpoint directory, fixing the manifest's sizes and sums of the
/// weight files up unless the input's hash says to leave them (one input in eight), so the
/// checks themselves are fuzzed too.
fn write_checkpoint(dir: &Path, parts: &[Vec<u8>]) {
    let mut parts = parts.to_vec();
    let keep_sums = vw_files::fnv1a64(&parts.concat()).is_multiple_of(8);
    if !keep_sums && let Ok(mut manifest) = serde_json::from_slice::<Value>(&parts[0]) {
        for (key, part) in [("model", 2), ("optim", 3)] {
            if let (Some(entry), Some(bytes)) = (manifest.get_mut(key), parts.get(part))
                && let Some(entry) = entry.as_object_mut()
            {
                entry.insert("bytes".into(), bytes.len().into());
                let sum = format!("{:016x}", vw_files::fnv1a64(bytes));
                entry.insert("fnv1a64".into(), sum.into());
            }
        }
        parts[0] = serde_json::to_vec(&manifest).unwrap();
    }
    for (i, file) in FILES.iter().enumerate() {
        let path = dir.join(file);
        match parts.get(i) {
            Some(bytes) => std::fs::write(&path, bytes).unwrap(),
            None if path.exists() => std::fs::remove_file(&path).unwrap(),
            None => {}
        }
    }
}

fn scratch_dir() -> (tempfile::TempDir, PathBuf) {
    let scratch = tempfile::tempdir().unwrap();
    let dir = scratch.path().join("checkpoint");
    std::fs::create_dir_all(&dir).unwrap();
    (scratch, dir)
}

#[test]
fn fuzz_train_checkpoint() {
    let (scratch, dir) = scratch_dir();
    let seeds = checkpoint_seeds(scratch.path());
    Fuzz::new("train_checkpoint", seeds)
        .seed_words()
        .run(|parts| {
            write_checkpoint(&dir, parts);
            vw_rl::load_checkpoint(&dir, &Default::default()).map(|_| ())
        });
}

#[test]
fn fuzz_policy_checkpoint() {
    let (scratch, dir) = scratch_dir();
    let mut seeds = checkpoint_seeds(scratch.path());
    for seed in &mut seeds {
        seed.truncate(3);
    }
    Fuzz::new("policy_checkpoint", seeds)
        .seed_words()
        .run(|parts| {
            write_checkpoint(&dir, parts);
            vw_policy::policy_dir::load_policy_checkpoint(&dir, &Default::default()).map(|_| ())
        });
}

#[test]
fn fuzz_train_config() {
    let mut seeds = vec![
        TrainConfig::default().to_toml().unwrap().into_bytes(),
        tiny().to_toml().unwrap().into_bytes(),
        tiny().to_choices_toml().unwrap().into_bytes(),
    ];
    let bundled = vw_policy::Learner::RlResidual
        .bundled_dir(&vw_terrain::asset_dir())
        .join(CONFIG_FILE);
    seeds.push(std::fs::read(bundled).unwrap());
    Fuzz::single("train_config", seeds)
        .seed_words()
        .run_bytes(|b| {
            let cfg = TrainConfig::from_toml(&String::from_utf8_lossy(b), "fuzz.toml")?;
            let _ = (
                cfg.iterations(),
                cfg.ppo.batch_size(),
                cfg.ppo.minibatch_size(),
            );
            cfg.to_toml()?;
            cfg.to_choices_toml().map(|_| ())
        });
}

/// Found by `fuzz_train_config` (a panic, integer overflow): `num_envs * num_steps`
/// overflowed while validating.
#[test]
fn regression_a_rollout_size_that_overflows_is_an_error() {
    let text = "[ppo]\nnum_envs = 4294967296\nnum_steps = 4294967296\n";
    let err = TrainConfig::from_toml(text, "fuzz.toml").unwrap_err();
    assert_eq!(
        err.to_string(),
        "invalid config `ppo.num_steps` = 4294967296: times ppo.num_envs must be at most \
         16777216 samples per rollout"
    );
}
