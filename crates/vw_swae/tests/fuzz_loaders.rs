//! Fuzzing the SWAE loaders: the config (`SwaeConfig` TOML), `.vwcrops` data sets and
//! encoder checkpoints. Each target runs for `VW_FUZZ_SECS` (default 10) or
//! `VW_FUZZ_CASES` executions (see `vw_fuzz`); every input must load or give an error,
//! never panic.
//!
//! Data sets end in an FNV-1a 64 sum of everything before it, and a checkpoint's manifest
//! holds the length and sum of its weights file; both are checked before the parser runs,
//! so the harnesses write the true sums of the mutated bytes back in (for all but one
//! input in eight, which tests the checks themselves).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};

use vw_files::fnv1a64;
use vw_fuzz::Fuzz;
use vw_swae::swae_dir::{CONFIG_FILE, MANIFEST_FILE, WEIGHTS_FILE};
use vw_swae::{CropDataset, SwaeConfig};

fn bundled() -> PathBuf {
    vw_terrain::asset_dir().join("swae")
}

/// One input in eight keeps its stored sums.
fn keep_sums(parts: &[Vec<u8>]) -> bool {
    fnv1a64(&parts.concat()).is_multiple_of(8)
}

fn load_dataset(bytes: &[u8]) -> Result<(), vw_swae::SwaeError> {
    let mut bytes = bytes.to_vec();
    if bytes.len() >= 8 && !keep_sums(&[bytes.clone()]) {
        let body = bytes.len() - 8;
        let sum = fnv1a64(&bytes[..body]);
        bytes[body..].copy_from_slice(&sum.to_le_bytes());
    }
    let set = CropDataset::from_bytes(&bytes, Path::new("fuzz.vwcrops"))?;
    assert_eq!(set.crops().len(), set.len() * set.crop_len());
    for i in 0..set.len() {
        let _ = (
            set.crop(i),
            set.source_names()[usize::from(set.sources()[i])].len(),
        );
    }
    Ok(())
}

fn dataset_seeds() -> Vec<Vec<u8>> {
    let names = vec!["stage1".to_string(), "scan_19".to_string()];
    let crops: Vec<f32> = (0..3 * 16).map(|i| (i as f32 * 0.37).sin() * 0.2).collect();
    let small = CropDataset::new(4, 7, crops, vec![0, 1, 1], names.clone()).unwrap();
    let one = CropDataset::new(2, 1, vec![0.0, 0.1, -0.1, 0.5], vec![0], names).unwrap();
    vec![small.to_bytes().unwrap(), one.to_bytes().unwrap()]
}

/// Writes a checkpoint directory from `[config.toml, encoder.toml, weights.bpk]`, the
/// manifest's weights length and sum fixed up.
fn write_checkpoint(dir: &Path, parts: &[Vec<u8>]) {
    let mut parts = parts.to_vec();
    let manifest = std::str::from_utf8(parts.get(1).map_or(&[][..], Vec::as_slice))
        .ok()
        .and_then(|t| t.parse::<toml::Table>().ok());
    if let (Some(mut manifest), Some(weights)) = (manifest, parts.get(2))
        && !keep_sums(&parts)
    {
        let len = i64::try_from(weights.len()).unwrap();
        manifest.insert("weights_bytes".into(), len.into());
        let sum = format!("{:016x}", fnv1a64(weights));
        manifest.insert("weights_fnv1a64".into(), sum.into());
        parts[1] = toml::to_string(&manifest).unwrap().into_bytes();
    }
    for (i, file) in [CONFIG_FILE, MANIFEST_FILE, WEIGHTS_FILE]
        .iter()
        .enumerate()
    {
        let path = dir.join(file);
        match parts.get(i) {
            Some(bytes) => std::fs::write(&path, bytes).unwrap(),
            None if path.exists() => std::fs::remove_file(&path).unwrap(),
            None => {}
        }
    }
}

#[test]
fn fuzz_swae_config() {
    let seeds = vec![
        SwaeConfig::default().to_toml().unwrap().into_bytes(),
        std::fs::read(bundled().join(CONFIG_FILE)).unwrap(),
    ];
    Fuzz::single("swae_config", seeds)
        .seed_words()
        .run_bytes(|b| {
            let cfg = SwaeConfig::from_toml(&String::from_utf8_lossy(b), "fuzz.toml")?;
            cfg.to_toml().map(|_| ())
        });
}

#[test]
fn fuzz_crop_datasets() {
    Fuzz::single("swae_dataset", dataset_seeds())
        .dict(&[b"VWCROPS".as_slice(), b"stage1", b"scan_19"])
        .run_bytes(load_dataset);
}

#[test]
fn fuzz_swae_checkpoint() {
    let scratch = tempfile::tempdir().unwrap();
    let dir = scratch.path().join("swae");
    std::fs::create_dir_all(&dir).unwrap();
    let seed: Vec<Vec<u8>> = [CONFIG_FILE, MANIFEST_FILE, WEIGHTS_FILE]
        .iter()
        .map(|f| std::fs::read(bundled().join(f)).unwrap())
        .collect();
    Fuzz::new("swae_checkpoint", vec![seed])
        .seed_words()
        .run(|parts| {
            write_checkpoint(&dir, parts);
            vw_swae::load_checkpoint(&dir, &Default::default()).map(|_| ())
        });
}
