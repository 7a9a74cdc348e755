//! Recordings from the command line: `vw sim drive --gif`, `vw replay --gif --no-rrd`,
//! a clear error when the rerun converter's Python is missing, and `vw train`'s
//! TensorBoard curves read back, record by record, while the run is still going.
//! (The `.rrd` contents are checked with the rerun SDK in python/tests/test_recording.py.)
#![allow(clippy::expect_used, clippy::unwrap_used)]

mod common;

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::{stderr, tiny_train_config, vw};

fn is_gif(path: &std::path::Path) -> bool {
    std::fs::read(path).is_ok_and(|b| b.starts_with(b"GIF89a"))
}

#[test]
fn sim_drive_and_replay_write_gifs() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sim");
    let run = vw(&[
        "sim",
        "drive",
        "--terrain",
        "stage1",
        "--commands",
        "straight",
        "--gif",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(run.status.success(), "{}", stderr(&run));
    assert!(is_gif(&out.join("drive.gif")));
    assert!(
        !out.join("drive.rrd").exists(),
        "no recording without --record"
    );

    let out = dir.path().join("replay");
    let run = vw(&[
        "replay",
        "--approach",
        "optimistic",
        "--stage",
        "1",
        "--trial",
        "2",
        "--gif",
        "--no-rrd",
        "--gif-stride",
        "10",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(run.status.success(), "{}", stderr(&run));
    assert!(is_gif(&out.join("stage1_optimistic_02.gif")));
}

#[test]
fn recording_without_the_converters_python_is_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let run = Command::new(env!("CARGO_BIN_EXE_vw"))
        .args([
            "replay",
            "--approach",
            "optimistic",
            "--stage",
            "1",
            "--out",
        ])
        .arg(dir.path())
        .env("VW_PYTHON", dir.path().join("no-such-python"))
        .output()
        .unwrap();
    assert!(!run.status.success());
    let err = stderr(&run);
    assert!(
        err.contains("rerun-sdk==") && err.contains("VW_PYTHON"),
        "{err}"
    );
    let run = vw(&["replay", "--approach", "teleport", "--out", "x"]);
    assert!(stderr(&run).contains("unknown approach `teleport`"));
}

fn scalars(run: &std::path::Path) -> Vec<vw_record::Scalar> {
    let Ok(entries) = std::fs::read_dir(run.join("tb")) else {
        return Vec::new();
    };
    entries
        .flatten()
        .filter(|e| {
            e.file_name()
                .to_string_lossy()
                .starts_with("events.out.tfevents.")
        })
        .flat_map(|e| vw_record::read_scalars(&e.path()).unwrap())
        .collect()
}

#[test]
fn training_curves_are_readable_while_the_run_goes_on() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("train.toml");
    // 60 iterations of 32 samples, no checkpoint until the end.
    std::fs::write(&cfg, tiny_train_config(1920, 100)).unwrap();
    let run = dir.path().join("run");
    let mut child = Command::new(env!("CARGO_BIN_EXE_vw"))
        .args(["train", "--config", cfg.to_str().unwrap(), "--out"])
        .arg(&run)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + Duration::from_secs(300);
    let mut live = Vec::new();
    while child.try_wait().unwrap().is_none() && Instant::now() < deadline {
        live = scalars(&run);
        if live.iter().map(|s| s.0).max() >= Some(64) {
            break;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    let running = child.try_wait().unwrap().is_none();
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(
        running,
        "two iterations were read back before the run ended"
    );
    let all = scalars(&run);
    let mut steps: Vec<i64> = all.iter().map(|s| s.0).collect();
    steps.dedup();
    assert_eq!(steps, (1..=60).map(|k| 32 * k).collect::<Vec<i64>>());
    for tag in [
        "charts/SPS",
        "losses/policy_loss",
        "losses/value_loss",
        "charts/learning_rate",
    ] {
        assert_eq!(all.iter().filter(|s| s.1 == tag).count(), 60, "{tag}");
    }
    // What was read mid-run is what the finished file holds.
    assert!(live.iter().all(|s| all.contains(s)));
    // The same numbers as the CSV log (4 decimals there).
    let csv = std::fs::read_to_string(run.join("train_log.csv")).unwrap();
    let last: Vec<&str> = csv.lines().last().unwrap().split(',').collect();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = header
        .iter()
        .position(|h| *h == "losses/value_loss")
        .unwrap();
    let logged: f32 = last[col].parse().unwrap();
    let tb = all.iter().rfind(|s| s.1 == "losses/value_loss").unwrap().2;
    assert_eq!(tb, logged);
}
