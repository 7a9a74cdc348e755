//! The `vw swae` commands, run as a user would, on a tiny config.
#![allow(clippy::expect_used)] // test helpers: a failed setup step is a test failure

mod common;

use std::path::Path;
use std::process::Output;

use common::vw;

fn text(out: &Output) -> String {
    format!(
        "{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

/// The default config shrunk to 16 x 16 crops, two layers, a few hundred crops.
fn tiny_config(dir: &Path) -> String {
    let out = vw(&["swae", "config"]);
    assert!(out.status.success(), "{}", text(&out));
    let mut cfg = String::from_utf8_lossy(&out.stdout).into_owned();
    for (a, b) in [
        ("train_crops = 16384", "train_crops = 256"),
        ("heldout_crops = 1024", "heldout_crops = 32"),
        ("size = 64", "size = 16"),
        ("latent = 64", "latent = 8"),
        ("epochs = 10", "epochs = 2"),
        ("projections = 200", "projections = 16"),
    ] {
        assert!(cfg.contains(a), "default config lacks `{a}`");
        cfg = cfg.replace(a, b);
    }
    let start = cfg.find("channels = [").expect("channels");
    let end = start + cfg[start..].find(']').expect("]") + 1;
    cfg.replace_range(start..end, "channels = [4, 8]");
    let path = dir.join("tiny.toml");
    std::fs::write(&path, cfg).expect("write config");
    path.to_string_lossy().into_owned()
}

#[test]
fn dataset_train_eval_and_bench_run_end_to_end() {
    let dir = tempfile::tempdir().expect("tempdir");
    let config = tiny_config(dir.path());
    let data = dir.path().join("data");
    let model = dir.path().join("model");
    let (data_s, model_s) = (data.to_str().expect("utf8"), model.to_str().expect("utf8"));

    let out = vw(&["swae", "dataset", "--config", &config, "--out", data_s]);
    assert!(out.status.success(), "{}", text(&out));
    assert!(data.join("train.vwcrops").exists() && data.join("heldout.vwcrops").exists());

    let out = vw(&[
        "swae", "train", "--config", &config, "--data", data_s, "--out", model_s, "--quiet",
    ]);
    assert!(out.status.success(), "{}", text(&out));
    assert!(
        text(&out).contains("loaded 256 + 32 crops"),
        "{}",
        text(&out)
    );
    for f in [
        "config.toml",
        "encoder.toml",
        "weights.bpk",
        "train_log.csv",
        "loss.png",
        "eval.md",
        "eval.json",
        "reconstructions.png",
    ] {
        let len = model.join(f).metadata().map(|m| m.len()).unwrap_or(0);
        assert!(len > 50, "{f} missing or empty");
    }
    let log = std::fs::read_to_string(model.join("train_log.csv")).expect("log");
    assert_eq!(log.lines().count(), 3, "{log}");
    assert!(log.starts_with("epoch,steps,lr,loss"));

    let out = vw(&["swae", "eval", "--model", model_s, "--data", data_s]);
    assert!(out.status.success(), "{}", text(&out));
    assert!(text(&out).contains("| all | 32 |"), "{}", text(&out));
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(model.join("eval.json")).expect("eval.json"))
            .expect("json");
    assert!(
        report["overall"]["rmse_m"]
            .as_f64()
            .is_some_and(f64::is_finite)
    );

    let out = vw(&[
        "swae",
        "bench",
        "--model",
        model_s,
        "--batches",
        "1,4",
        "--seconds",
        "0.05",
    ]);
    assert!(out.status.success(), "{}", text(&out));
    assert!(text(&out).contains("| 4 |"), "{}", text(&out));

    // A data set that does not match the config is refused, not silently used.
    let other = config.replace("tiny.toml", "other.toml");
    let cfg = std::fs::read_to_string(&config).expect("read");
    std::fs::write(&other, cfg.replace("seed = 7", "seed = 8")).expect("write");
    let out = vw(&[
        "swae", "train", "--config", &other, "--data", data_s, "--out", model_s, "--quiet",
    ]);
    assert!(!out.status.success());
    assert!(text(&out).contains("do not match"), "{}", text(&out));

    // Crops sampled from other terrain (here: without the scans) are refused too.
    let noscan = config.replace("tiny.toml", "noscan.toml");
    std::fs::write(
        &noscan,
        cfg.replace("include_scans = true", "include_scans = false"),
    )
    .expect("write");
    let data2 = dir.path().join("data2");
    let data2_s = data2.to_str().expect("utf8");
    let out = vw(&["swae", "dataset", "--config", &noscan, "--out", data2_s]);
    assert!(out.status.success(), "{}", text(&out));
    let out = vw(&[
        "swae", "train", "--config", &config, "--data", data2_s, "--out", model_s, "--quiet",
    ]);
    assert!(!out.status.success());
    assert!(text(&out).contains("other terrain"), "{}", text(&out));

    // A corrupted checkpoint is a clear error.
    let w = model.join("weights.bpk");
    let mut bytes = std::fs::read(&w).expect("weights");
    let mid = bytes.len() / 2;
    bytes[mid] ^= 0xff;
    std::fs::write(&w, bytes).expect("write");
    let out = vw(&["swae", "eval", "--model", model_s, "--data", data_s]);
    assert!(!out.status.success());
    assert!(text(&out).contains("corrupted"), "{}", text(&out));
}
