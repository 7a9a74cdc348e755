//! SWAE: distance, training, determinism, save/load, and bad files.
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    reason = "test helpers: a failure is a test failure"
)]

use std::path::Path;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use vw_swae::dataset::{CropDataset, build_sources};
use vw_swae::eval::{encode_raw, reconstruct};
use vw_swae::model::flat_parameters;
use vw_swae::swae_dir::{CONFIG_FILE, MANIFEST_FILE, WEIGHTS_FILE};
use vw_swae::swd::{matrix, random_projections, sliced_wasserstein};
use vw_swae::{
    Device, FrozenEncoder, SwaeConfig, SwaeError, Trainer, TrainingSummary, load_checkpoint,
    save_checkpoint, train,
};

const SIZE: usize = 16;

/// A tiny, fast config: 16 x 16 crops, two convolutions, latent 8.
fn tiny_config() -> SwaeConfig {
    let mut c = SwaeConfig {
        seed: 3,
        ..SwaeConfig::default()
    };
    c.dataset.crop.size = SIZE;
    c.dataset.train_crops = 64;
    c.dataset.heldout_crops = 16;
    c.model.latent = 8;
    c.model.channels = vec![4, 8];
    c.train.epochs = 2;
    c.train.batch_size = 16;
    c.train.projections = 16;
    c.train.learning_rate = 3e-3;
    c
}

/// Synthetic crops: a tilted plane plus one Gaussian bump per crop (metres).
fn synthetic(n: usize, seed: u64) -> CropDataset {
    synthetic_sized(n, seed, SIZE)
}

fn synthetic_sized(n: usize, seed: u64, size: usize) -> CropDataset {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut crops = Vec::with_capacity(n * size * size);
    let mut ids = Vec::with_capacity(n);
    for i in 0..n {
        let (gx, gy) = (rng.random::<f32>() - 0.5, rng.random::<f32>() - 0.5);
        let s = size as f32;
        let (bx, by) = (rng.random::<f32>() * s, rng.random::<f32>() * s);
        let amp = rng.random::<f32>() * 0.2;
        for r in 0..size {
            for c in 0..size {
                let (x, y) = (c as f32, r as f32);
                let d2 = (x - bx).powi(2) + (y - by).powi(2);
                crops.push(0.005 * (gx * x + gy * y) + amp * (-d2 / 8.0).exp());
            }
        }
        ids.push((i % 2) as u8);
    }
    CropDataset::new(size, seed, crops, ids, vec!["a".into(), "b".into()]).unwrap()
}

fn device() -> Device {
    Device::default()
}

fn trained_checkpoint(dir: &Path, config: &SwaeConfig) -> Vec<f32> {
    let set = synthetic(config.dataset.train_crops, 1);
    let t = train(config, &set, None, &device(), |_| {}).unwrap();
    save_checkpoint(dir, config, &t.model, &t.norm, TrainingSummary::default()).unwrap();
    flat_parameters(&t.model).unwrap()
}

#[test]
fn swd_of_identical_sets_is_zero_and_of_shifted_sets_larger() {
    let d = device();
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let (n, dim, l) = (128, 8, 64);
    let a: Vec<f32> = (0..n * dim)
        .map(|_| rng.random::<f32>() * 2.0 - 1.0)
        .collect();
    let theta = matrix(random_projections(&mut rng, dim, l), dim, l, &d);
    let ta = matrix(a.clone(), n, dim, &d);
    let same = sliced_wasserstein(ta.clone(), ta.clone(), theta.clone(), 2.0).into_scalar::<f32>();
    assert!(same.abs() < 1e-9, "SWD of a set with itself: {same}");

    // Row order does not matter (the distance compares distributions).
    let mut rows: Vec<Vec<f32>> = a.chunks(dim).map(<[f32]>::to_vec).collect();
    rows.reverse();
    let permuted = matrix(rows.concat(), n, dim, &d);
    let perm = sliced_wasserstein(ta.clone(), permuted, theta.clone(), 2.0).into_scalar::<f32>();
    assert!(perm.abs() < 1e-9, "SWD of a permuted copy: {perm}");

    let shifted = |s: f32| matrix(a.iter().map(|v| v + s).collect(), n, dim, &d);
    let small =
        sliced_wasserstein(ta.clone(), shifted(0.1), theta.clone(), 2.0).into_scalar::<f32>();
    let big = sliced_wasserstein(ta.clone(), shifted(1.0), theta.clone(), 2.0).into_scalar::<f32>();
    assert!(small > 1e-4, "small shift: {small}");
    assert!(
        big > 10.0 * small,
        "shift 1.0 gives {big}, shift 0.1 gives {small}"
    );
    // A shift by s*(1,..,1) projects to s * sum(theta): SW2^2 = s^2 E[(sum theta)^2] = s^2 on average.
    assert!((0.3..3.0).contains(&big), "shift 1.0: {big}");
    let p1 = sliced_wasserstein(ta, shifted(1.0), theta, 1.0).into_scalar::<f32>();
    assert!(p1 > 0.1 && p1.is_finite(), "p = 1: {p1}");
}

#[test]
fn a_few_training_steps_decrease_the_loss() {
    let mut config = tiny_config();
    config.train.swd_weight = 0.1;
    let set = synthetic(16, 5);
    let mut trainer = Trainer::new(&config, SIZE, &device()).unwrap();
    let first = trainer.step(set.crops(), 16, 1e-2).unwrap();
    let mut last = first;
    for _ in 0..30 {
        last = trainer.step(set.crops(), 16, 1e-2).unwrap();
    }
    assert!(first.loss.is_finite() && last.loss.is_finite());
    assert!(
        last.mse < 0.7 * first.mse,
        "reconstruction MSE {} -> {}",
        first.mse,
        last.mse
    );
    assert!(
        last.loss < first.loss,
        "loss {} -> {}",
        first.loss,
        last.loss
    );
}

#[test]
fn training_logs_every_epoch_and_beats_the_mean_baseline() {
    let mut config = tiny_config();
    config.train.epochs = 3;
    let set = synthetic(64, 1);
    let heldout = synthetic(16, 2);
    let mut calls = 0;
    let t = train(&config, &set, Some(&heldout), &device(), |_| calls += 1).unwrap();
    assert_eq!(t.log.len(), 3);
    assert_eq!(calls, 3 * 64 / 16);
    assert!(
        t.log
            .iter()
            .all(|r| r.heldout_rmse_m.is_some_and(f32::is_finite))
    );
    assert!(t.log[2].losses.loss < t.log[0].losses.loss);
    let line = t.log[0].csv_line();
    assert_eq!(
        line.split(',').count(),
        vw_swae::EpochRecord::CSV_HEADER.split(',').count()
    );
    let report = vw_swae::evaluate(&t.model, &config.model, &heldout, &device()).unwrap();
    assert_eq!(report.overall.crops, 16);
    assert_eq!(report.per_source.len(), 2);
    assert!(report.overall.rmse_m.is_finite() && report.overall.mean_baseline_rmse_m > 0.0);
}

#[test]
fn same_seed_gives_same_weights_and_other_seed_differs() {
    let config = tiny_config();
    let dirs: Vec<_> = (0..3).map(|_| tempfile::tempdir().unwrap()).collect();
    let a = trained_checkpoint(dirs[0].path(), &config);
    let b = trained_checkpoint(dirs[1].path(), &config);
    let mut other = config.clone();
    other.seed = 4;
    let c = trained_checkpoint(dirs[2].path(), &other);
    assert!(a.len() > 1000);
    assert!(a == b, "same seed, different weights");
    assert!(a != c, "different seeds, same weights");
    // Loaded weights are the trained ones, bit for bit.
    let ck = load_checkpoint(dirs[0].path(), &device()).unwrap();
    assert!(flat_parameters(&ck.model).unwrap() == a);
}

#[test]
fn save_load_round_trip_gives_identical_outputs() {
    let config = tiny_config();
    let set = synthetic(64, 1);
    let t = train(&config, &set, None, &device(), |_| {}).unwrap();
    let dir = tempfile::tempdir().unwrap();
    save_checkpoint(
        dir.path(),
        &config,
        &t.model,
        &t.norm,
        TrainingSummary::default(),
    )
    .unwrap();
    let ck = load_checkpoint(dir.path(), &device()).unwrap();
    assert_eq!(ck.config, config);
    assert_eq!(ck.norm(), &t.norm);
    let probe = synthetic(5, 8);
    let before = reconstruct(&t.model, &config.model, probe.crops(), SIZE, &device()).unwrap();
    let after = reconstruct(&ck.model, &config.model, probe.crops(), SIZE, &device()).unwrap();
    assert_eq!(before, after);
    let z0 = encode_raw(
        &t.model.encoder,
        &config.model,
        probe.crops(),
        SIZE,
        &device(),
    )
    .unwrap();
    let z1 = encode_raw(
        &ck.model.encoder,
        &config.model,
        probe.crops(),
        SIZE,
        &device(),
    )
    .unwrap();
    assert_eq!(z0, z1);

    // The frozen encoder standardises with the saved statistics.
    let frozen = FrozenEncoder::load(dir.path()).unwrap();
    assert_eq!(frozen.latent(), 8);
    assert_eq!(frozen.crop_len(), SIZE * SIZE);
    let z = frozen.encode_batch(probe.crops(), 5).unwrap();
    for (i, (&raw, &norm)) in z0.iter().zip(&z).enumerate() {
        let k = i % 8;
        let expect = (raw - t.norm.mean[k]) / t.norm.std[k];
        assert!(
            (expect - norm).abs() < 1e-4 * (1.0 + expect.abs()),
            "{expect} vs {norm}"
        );
    }
    // Batched and one-by-one encodings agree.
    for (i, row) in z.chunks(8).enumerate() {
        let single = frozen.encode_batch(probe.crop(i), 1).unwrap();
        for (a, b) in row.iter().zip(&single) {
            assert!((a - b).abs() < 1e-4 * (1.0 + a.abs()), "{a} vs {b}");
        }
    }
    // Over the training crops the standardised latents have mean ~0 and std ~1.
    let zt = frozen.encode_batch(set.crops(), set.len()).unwrap();
    for k in 0..8 {
        let col: Vec<f32> = zt.iter().skip(k).step_by(8).copied().collect();
        let m = col.iter().sum::<f32>() / col.len() as f32;
        let v = col.iter().map(|x| (x - m).powi(2)).sum::<f32>() / col.len() as f32;
        assert!(
            m.abs() < 1e-3 && (v.sqrt() - 1.0).abs() < 1e-2,
            "dim {k}: mean {m}, var {v}"
        );
    }
    // Bad input is an error.
    assert!(frozen.encode_batch(probe.crops(), 4).is_err());
    assert!(frozen.encode_batch(&[], 0).is_err());
    let mut nan = probe.crop(0).to_vec();
    nan[3] = f32::NAN;
    assert!(matches!(
        frozen.encode_batch(&nan, 1),
        Err(SwaeError::InvalidInput(_))
    ));
}

fn expect_bad_checkpoint(dir: &Path, needle: &str) {
    match FrozenEncoder::load(dir) {
        Err(SwaeError::BadCheckpoint { reason, .. }) => {
            assert!(
                reason.contains(needle),
                "reason `{reason}` lacks `{needle}`"
            );
        }
        other => panic!("expected BadCheckpoint ({needle}), got {other:?}"),
    }
}

#[test]
fn corrupted_truncated_or_mismatched_checkpoints_give_clear_errors() {
    let config = tiny_config();
    let good = tempfile::tempdir().unwrap();
    trained_checkpoint(good.path(), &config);
    let copy = || {
        let d = tempfile::tempdir().unwrap();
        for f in [CONFIG_FILE, MANIFEST_FILE, WEIGHTS_FILE] {
            std::fs::copy(good.path().join(f), d.path().join(f)).unwrap();
        }
        d
    };
    assert!(FrozenEncoder::load(good.path()).is_ok());

    // A flipped byte in the weights.
    let d = copy();
    let p = d.path().join(WEIGHTS_FILE);
    let mut w = std::fs::read(&p).unwrap();
    let mid = w.len() / 2;
    w[mid] ^= 0x55;
    std::fs::write(&p, &w).unwrap();
    expect_bad_checkpoint(d.path(), "corrupted");

    // Truncated weights.
    let d = copy();
    let p = d.path().join(WEIGHTS_FILE);
    let w = std::fs::read(&p).unwrap();
    std::fs::write(&p, &w[..w.len() / 3]).unwrap();
    expect_bad_checkpoint(d.path(), "truncated");

    // Garbage weights whose length and checksum the manifest agrees with.
    let d = copy();
    let garbage = vec![7u8; 300];
    std::fs::write(d.path().join(WEIGHTS_FILE), &garbage).unwrap();
    let m = std::fs::read_to_string(d.path().join(MANIFEST_FILE)).unwrap();
    let (_, manifest) = vw_swae::swae_dir::read_manifest(good.path()).unwrap();
    let m = m
        .replace(
            &format!("weights_bytes = {}", manifest.weights_bytes),
            "weights_bytes = 300",
        )
        .replace(
            &manifest.weights_fnv1a64,
            &format!("{:016x}", vw_files::fnv1a64(&garbage)),
        );
    std::fs::write(d.path().join(MANIFEST_FILE), m).unwrap();
    assert!(matches!(
        FrozenEncoder::load(d.path()),
        Err(SwaeError::BadCheckpoint { .. })
    ));

    // A config with another latent size than the manifest.
    let d = copy();
    let mut other = config.clone();
    other.model.latent = 16;
    std::fs::write(d.path().join(CONFIG_FILE), other.to_toml().unwrap()).unwrap();
    expect_bad_checkpoint(d.path(), "latent size");

    // A config whose network does not fit the weights (other channel widths).
    let d = copy();
    let mut other = config.clone();
    other.model.channels = vec![4, 6];
    std::fs::write(d.path().join(CONFIG_FILE), other.to_toml().unwrap()).unwrap();
    expect_bad_checkpoint(d.path(), "does not fit");

    // Weights of another network under a matching manifest: swap in a latent-16 checkpoint.
    let d = copy();
    let mut big = config.clone();
    big.model.latent = 16;
    let bigdir = tempfile::tempdir().unwrap();
    trained_checkpoint(bigdir.path(), &big);
    std::fs::copy(
        bigdir.path().join(WEIGHTS_FILE),
        d.path().join(WEIGHTS_FILE),
    )
    .unwrap();
    let (_, bigman) = vw_swae::swae_dir::read_manifest(bigdir.path()).unwrap();
    let m = std::fs::read_to_string(d.path().join(MANIFEST_FILE))
        .unwrap()
        .replace(
            &format!("weights_bytes = {}", manifest.weights_bytes),
            &format!("weights_bytes = {}", bigman.weights_bytes),
        )
        .replace(&manifest.weights_fnv1a64, &bigman.weights_fnv1a64);
    std::fs::write(d.path().join(MANIFEST_FILE), m).unwrap();
    expect_bad_checkpoint(d.path(), "does not fit");

    // A mangled manifest, a missing file, a NaN in the config.
    let d = copy();
    std::fs::write(d.path().join(MANIFEST_FILE), "format = 3\n[[[").unwrap();
    assert!(matches!(
        FrozenEncoder::load(d.path()),
        Err(SwaeError::BadCheckpoint { .. })
    ));
    let d = copy();
    std::fs::remove_file(d.path().join(WEIGHTS_FILE)).unwrap();
    assert!(matches!(
        FrozenEncoder::load(d.path()),
        Err(SwaeError::Io { .. })
    ));
    let d = copy();
    let text = std::fs::read_to_string(d.path().join(CONFIG_FILE)).unwrap();
    let text = text.replace("height_scale = 0.1", "height_scale = nan");
    assert!(text.contains("nan"));
    std::fs::write(d.path().join(CONFIG_FILE), text).unwrap();
    expect_bad_checkpoint(d.path(), "height_scale");
}

#[test]
fn nan_and_out_of_range_config_values_are_rejected() {
    assert!(SwaeConfig::default().validate().is_ok());
    let text = SwaeConfig::default().to_toml().unwrap();
    assert_eq!(
        SwaeConfig::from_toml(&text, "default").unwrap(),
        SwaeConfig::default()
    );
    for (field, bad) in [
        ("learning_rate = 0.005", "learning_rate = nan"),
        ("swd_weight = 1.0", "swd_weight = -1.0"),
        ("swd_power = 2.0", "swd_power = inf"),
        ("latent = 64", "latent = 0"),
        ("batch_size = 64", "batch_size = 1"),
        ("scan_fraction = 0.2", "scan_fraction = 1.5"),
        ("cell_size = 0.02", "cell_size = nan"),
    ] {
        assert!(
            text.contains(field),
            "default TOML lacks `{field}`:\n{text}"
        );
        let t = text.replace(field, bad);
        let err = SwaeConfig::from_toml(&t, "test").unwrap_err();
        assert!(
            matches!(err, SwaeError::InvalidConfig { .. }),
            "{bad}: {err}"
        );
    }
    let t = text.replace("latent = 64", "latent = 64\nlatnet = 3");
    assert!(matches!(
        SwaeConfig::from_toml(&t, "test"),
        Err(SwaeError::ConfigParse { .. })
    ));
    let mut c = SwaeConfig::default();
    c.model.channels = vec![8; 7]; // 64 is not divisible by 2^7
    assert!(c.validate().is_err());
    c.model.channels = vec![];
    assert!(c.validate().is_err());
}

#[test]
fn dataset_files_round_trip_and_reject_corruption() {
    let set = synthetic(10, 4);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("set.vwcrops");
    set.save(&path).unwrap();
    let back = CropDataset::load(&path).unwrap();
    assert_eq!(back.len(), 10);
    assert_eq!(back.size(), SIZE);
    assert_eq!(back.sources(), set.sources());
    assert_eq!(back.source_names(), set.source_names());
    assert_eq!(back.seed(), 4);
    let max_err = back
        .crops()
        .iter()
        .zip(set.crops())
        .map(|(a, b)| (a - b).abs())
        .fold(0.0f32, f32::max);
    assert!(max_err <= 0.5e-4 + 1e-7, "quantisation error {max_err}");

    let bytes = std::fs::read(&path).unwrap();
    let check = |b: &[u8], needle: &str| match CropDataset::from_bytes(b, &path) {
        Err(SwaeError::BadDataset { reason, .. }) => {
            assert!(reason.contains(needle), "`{reason}` lacks `{needle}`");
        }
        other => panic!("expected BadDataset ({needle}), got {other:?}"),
    };
    let mut flipped = bytes.clone();
    flipped[bytes.len() / 2] ^= 1;
    check(&flipped, "corrupted");
    check(&bytes[..bytes.len() - 100], "truncated");
    check(&bytes[..20], "truncated");
    check(&[], "magic");
    check(b"PNG\x89 not a crop set at all, no", "magic");
    let mut version = bytes.clone();
    version[8] = 9;
    check(&version, "version");
    let mut padded = bytes.clone();
    padded.extend_from_slice(&[0; 16]);
    check(&padded, "truncated or padded");
    assert!(matches!(
        CropDataset::load(dir.path().join("missing.vwcrops")),
        Err(SwaeError::Io { .. })
    ));
    // Heights the format cannot hold are refused when writing.
    let mut crops = set.crops().to_vec();
    crops[0] = 5.0;
    let huge = CropDataset::new(
        SIZE,
        0,
        crops,
        set.sources().to_vec(),
        set.source_names().to_vec(),
    )
    .unwrap();
    assert!(huge.to_bytes().is_err());
    // Shapes must agree.
    assert!(CropDataset::new(SIZE, 0, vec![0.0; 10], vec![0], vec!["a".into()]).is_err());
    assert!(CropDataset::new(SIZE, 0, vec![0.0; SIZE * SIZE], vec![1], vec!["a".into()]).is_err());
}

#[test]
fn terrain_crops_come_from_every_stage_and_the_scans_deterministically() {
    let mut config = SwaeConfig::default().dataset;
    // Odd side: the centre cell sits exactly on the pose.
    config.crop.size = 17;
    let (sources, n_stages) = build_sources(&config, &vw_terrain::asset_dir()).unwrap();
    assert_eq!(n_stages, 4);
    assert!(
        sources.len() > 4,
        "no scans among {} sources",
        sources.len()
    );
    let a = CropDataset::sample(&config, &sources, n_stages, 400, 11, 1).unwrap();
    let b = CropDataset::sample(&config, &sources, n_stages, 400, 11, 1).unwrap();
    let c = CropDataset::sample(&config, &sources, n_stages, 400, 11, 2).unwrap();
    assert_eq!(a, b);
    assert_ne!(a.crops(), c.crops());
    let fp = vw_swae::dataset::fingerprint(&sources);
    assert_ne!(fp, 0);
    assert_eq!(a.terrain_fingerprint(), fp);
    assert_eq!(
        vw_swae::dataset::fingerprint(&sources[..4]),
        vw_swae::dataset::fingerprint(&sources[..4])
    );
    assert_ne!(vw_swae::dataset::fingerprint(&sources[..4]), fp);
    let back = CropDataset::from_bytes(&a.to_bytes().unwrap(), Path::new("mem")).unwrap();
    assert_eq!(back.terrain_fingerprint(), fp);
    let scans = a.sources().iter().filter(|&&s| usize::from(s) >= 4).count();
    assert!(
        (40..130).contains(&scans),
        "{scans} of 400 crops from scans (expect ~80)"
    );
    for s in 0..4u8 {
        assert!(a.sources().contains(&s), "no crop from stage {}", s + 1);
    }
    // Crops are relative to the ground under the vehicle: the centre cell reads 0.
    let centre = 8 * 17 + 8;
    let max_centre = (0..a.len())
        .map(|i| a.crop(i)[centre].abs())
        .fold(0.0f32, f32::max);
    assert!(max_centre < 1e-3, "centre height {max_centre}");
    assert!(a.crops().iter().any(|h| h.abs() > 0.05), "all crops flat");
}

#[test]
fn the_bundled_encoder_loads_and_encodes() {
    let dir = vw_swae::bundled_encoder_dir(&vw_terrain::asset_dir());
    let enc = FrozenEncoder::load(&dir).unwrap();
    assert_eq!(enc.crop_size(), 64);
    assert_eq!(enc.latent(), SwaeConfig::default().model.latent);
    let (config, manifest) = vw_swae::swae_dir::read_manifest(&dir).unwrap();
    // The defaults but for the held-out scans, which it was trained before.
    let mut defaults = SwaeConfig::default();
    defaults.dataset.held_out_scans.clear();
    assert_eq!(
        config, defaults,
        "bundled encoder not trained with the defaults"
    );
    assert!(manifest.training.heldout_rmse_m.is_some());
    // Real crops: the bundled encoder standardises them to moderate values.
    let mut dc = SwaeConfig::default().dataset;
    dc.stages = vec![3];
    dc.include_scans = false;
    let (sources, n) = build_sources(&dc, &vw_terrain::asset_dir()).unwrap();
    let set = CropDataset::sample(&dc, &sources, n, 16, 5, 9).unwrap();
    let z = enc.encode_batch(set.crops(), 16).unwrap();
    assert_eq!(z.len(), 16 * enc.latent());
    assert!(z.iter().all(|v| v.is_finite() && v.abs() < 20.0));
}

#[test]
fn the_frozen_encoder_can_be_shared_across_threads() {
    fn send_sync<T: Send + Sync>() {}
    send_sync::<FrozenEncoder>();
}

#[test]
fn the_default_network_trains_deterministically_on_full_size_crops() {
    // Default 64 x 64 network, large enough for the backend's multi-threaded kernels.
    let mut config = SwaeConfig::default();
    config.train.epochs = 1;
    config.train.batch_size = 32;
    let set = synthetic_sized(96, 2, 64);
    let run = || {
        let t = train(&config, &set, None, &device(), |_| {}).unwrap();
        flat_parameters(&t.model).unwrap()
    };
    let (a, b) = (run(), run());
    assert!(a == b, "same seed, different weights at full size");
}

#[test]
fn default_data_set_leaves_the_held_out_scans_out_and_the_bundled_config_keeps_them() {
    let assets = vw_terrain::asset_dir();
    let mut config = SwaeConfig::default().dataset;
    assert_eq!(config.held_out_scans, vw_terrain::HELD_OUT_SCANS);
    config.crop.size = 9;
    config.scan_fraction = 1.0;
    let (sources, n_stages) = build_sources(&config, &assets).unwrap();
    let set = CropDataset::sample(&config, &sources, n_stages, 300, 3, 1).unwrap();
    let used: std::collections::BTreeSet<&str> = set
        .sources()
        .iter()
        .map(|&s| set.source_names()[usize::from(s)].as_str())
        .collect();
    assert_eq!(used.len(), 10, "every training scan is cropped: {used:?}");
    for name in set.source_names() {
        for n in vw_terrain::HELD_OUT_SCANS {
            assert!(
                !name.contains(&format!("scan_{n:02}")),
                "{name} is held out"
            );
        }
    }
    // The bundled encoder was trained on every scan, and its config says so.
    let bundled = SwaeConfig::from_file(assets.join("swae").join(CONFIG_FILE)).unwrap();
    assert!(bundled.dataset.held_out_scans.is_empty());
    let (all, _) = build_sources(&bundled.dataset, &assets).unwrap();
    assert_eq!(all.len(), 4 + 13);
    vw_swae::FrozenEncoder::load_bundled(&assets).unwrap();
    // A scan that is not bundled cannot be held out.
    config.held_out_scans = vec![13];
    let err = config.validate().unwrap_err().to_string();
    assert!(err.contains("held_out_scans"), "{err}");
}
