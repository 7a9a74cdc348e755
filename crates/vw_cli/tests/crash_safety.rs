//! Crash safety of `vw train`: killed with SIGKILL at random moments (checkpoint writes
//! included) and resumed each time, a run ends complete, every resume continuing from the
//! last checkpoint written before its kill; a full disk while writing a checkpoint is a
//! clear error that leaves the previous checkpoint loadable; a log that cannot be written
//! stops the run with an error.
#![allow(clippy::expect_used, clippy::unwrap_used)]

mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use common::{stderr, tiny_train_config};
use vw_rl::checkpoint::CHECKPOINT_DIR;
use vw_rl::{find_checkpoint, load_checkpoint};

/// `tiny_train_config(768, EVERY)`: 24 iterations of 32 samples, a checkpoint every 2.
const ITERATIONS: usize = 24;
const EVERY: usize = 2;

fn vw() -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_vw"));
    cmd.stdout(Stdio::null()).stderr(Stdio::piped());
    cmd
}

/// SplitMix64: the kill moments are seeded, so a failure replays.
struct Rng(u64);

impl Rng {
    fn below(&mut self, n: u64) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        (z ^ (z >> 31)) % n
    }
}

/// The last complete iteration in `train_log.csv` (rewritten every iteration, so it may
/// be caught half-written: only whole lines count).
fn logged_iteration(run: &Path) -> usize {
    let text = std::fs::read_to_string(run.join("train_log.csv")).unwrap_or_default();
    text.lines()
        .skip(1)
        .filter(|l| text.contains(&format!("{l}\n")))
        .filter_map(|l| l.split(',').next()?.parse().ok())
        .max()
        .unwrap_or(0)
}

/// The iteration of the checkpoint `find_checkpoint` picks, after checking that it and
/// every other complete-looking one (`checkpoint`, `checkpoint.old`) loads.
fn checkpoint_iteration(run: &Path) -> Option<usize> {
    for name in [CHECKPOINT_DIR.to_string(), format!("{CHECKPOINT_DIR}.old")] {
        let dir = run.join(name);
        if dir.join("manifest.json").is_file() {
            let loaded = load_checkpoint(&dir, &Default::default());
            assert!(loaded.is_ok(), "{}: {:?}", dir.display(), loaded.err());
        }
    }
    let dir = find_checkpoint(run)?;
    Some(
        load_checkpoint(&dir, &Default::default())
            .unwrap()
            .manifest
            .state
            .iteration,
    )
}

/// What a kill waits for.
#[derive(Debug, Clone, Copy)]
enum Moment {
    /// `checkpoint.tmp` to appear (a checkpoint being written), after the log shows at
    /// least one more iteration than the start.
    CheckpointWrite,
    /// The log to show one more iteration, then this many more milliseconds.
    AfterIteration(u64),
    /// This many milliseconds after the start (start-up, warm start or training).
    Delay(u64),
}

/// Runs until `moment` (or the end of the run), then kills with SIGKILL. Returns the
/// highest logged iteration seen before the kill and whether the process was killed.
fn run_until(mut child: Child, run: &Path, start: usize, moment: Moment) -> (usize, bool) {
    let t0 = Instant::now();
    let mut seen = start;
    loop {
        seen = seen.max(logged_iteration(run));
        if child.try_wait().unwrap().is_some() {
            return (seen, false);
        }
        let now = match moment {
            Moment::CheckpointWrite => {
                seen > start && run.join(format!("{CHECKPOINT_DIR}.tmp")).exists()
            }
            Moment::AfterIteration(ms) => seen > start && t0.elapsed() >= Duration::from_millis(ms),
            Moment::Delay(ms) => t0.elapsed() >= Duration::from_millis(ms),
        };
        if now {
            child.kill().unwrap(); // SIGKILL
            child.wait().unwrap();
            return (seen, true);
        }
        assert!(t0.elapsed() < Duration::from_secs(120), "the run stalled");
        std::thread::sleep(Duration::from_micros(200));
    }
}

#[test]
fn killed_ten_times_and_resumed_the_run_ends_complete() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("tiny.toml");
    std::fs::write(&cfg, tiny_train_config(768, EVERY)).unwrap();
    let run = dir.path().join("run");
    let mut rng = Rng(30);
    let mut resumed_from = 0;
    let mut kills = 0;
    for attempt in 0..10 {
        let moment = match attempt % 3 {
            0 => Moment::CheckpointWrite,
            1 => Moment::AfterIteration(rng.below(150)),
            _ => Moment::Delay(rng.below(1500)),
        };
        let mut cmd = vw();
        cmd.args(["train", "--out", run.to_str().unwrap()]);
        // A kill before the first checkpoint leaves nothing to resume: start again.
        if find_checkpoint(&run).is_none() {
            cmd.args(["--config", cfg.to_str().unwrap()]);
        } else {
            cmd.arg("--resume");
        }
        let (logged, killed) = run_until(cmd.spawn().unwrap(), &run, resumed_from, moment);
        kills += usize::from(killed);
        let Some(at) = checkpoint_iteration(&run) else {
            assert!(
                logged < EVERY,
                "{logged} iterations logged but no checkpoint"
            );
            continue;
        };
        // Nothing written before the kill is lost: the checkpoint is at least the last
        // multiple of the interval the log reached, and the kill costs at most the
        // iterations since it.
        assert!(at >= resumed_from, "went back from {resumed_from} to {at}");
        assert!(
            at >= logged / EVERY * EVERY,
            "log at {logged}, checkpoint at {at}"
        );
        assert!(
            logged - at.min(logged) < EVERY,
            "lost {logged} - {at} iterations"
        );
        resumed_from = at;
        if !killed {
            break;
        }
    }
    assert!(kills >= 5, "only {kills} kills landed before the run ended");
    let out = vw()
        .args(["train", "--out", run.to_str().unwrap(), "--resume"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(checkpoint_iteration(&run), Some(ITERATIONS));
    let log = std::fs::read_to_string(run.join("train_log.csv")).unwrap();
    let iterations: Vec<usize> = log
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(iterations, (1..=ITERATIONS).collect::<Vec<_>>(), "{log}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["iterations"], ITERATIONS);
}

/// A run of 4 iterations (2 checkpoints) in `dir/run`.
fn short_run(dir: &Path) -> PathBuf {
    let cfg = dir.join("short.toml");
    std::fs::write(&cfg, tiny_train_config(128, EVERY)).unwrap();
    let run = dir.join("run");
    let out = vw()
        .args(["train", "--config", cfg.to_str().unwrap()])
        .args(["--out", run.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    run
}

/// Resumes `run` with its budget doubled (in the checkpoint's config, which a resume
/// reads), copied into a 1 MiB tmpfs filled to all but 64 KiB in a private mount namespace; the run directory is copied back out into
/// `after`. Without `unshare` or mount rights, a file size limit of 64 KiB (`ulimit -f`)
/// stands in for the full disk. Returns vw's stderr and whether it succeeded.
fn resume_on_a_full_disk(run: &Path, after: &Path) -> (String, bool) {
    let cfg = run.join(CHECKPOINT_DIR).join("resolved_config.toml");
    let text = std::fs::read_to_string(&cfg).unwrap();
    assert!(text.contains("total_steps = 128"), "{text}");
    std::fs::write(&cfg, text.replace("total_steps = 128", "total_steps = 256")).unwrap();
    let vw = env!("CARGO_BIN_EXE_vw");
    let mnt = after.with_extension("mnt");
    std::fs::create_dir_all(&mnt).unwrap();
    let (run_s, after_s, mnt_s) = (run.display(), after.display(), mnt.display());
    let full = format!(
        "mount -t tmpfs -o size=1m tmpfs {mnt_s} && cp -r {run_s} {mnt_s}/run && \
         (dd if=/dev/zero of={mnt_s}/filler bs=4k 2>/dev/null; truncate -s -64K {mnt_s}/filler) && \
         {{ {vw} train --out {mnt_s}/run --resume; rc=$?; cp -r {mnt_s}/run {after_s}; exit $rc; }}"
    );
    let out = Command::new("unshare")
        .args(["--mount", "--propagation", "private", "sh", "-c", &full])
        .stdout(Stdio::null())
        .output();
    if let Ok(out) = out
        && after.exists()
    {
        return (stderr(&out), out.status.success());
    }
    eprintln!("no private tmpfs here: a 64 KiB file size limit stands in for the full disk");
    let limited = format!(
        "cp -r {run_s} {after_s} && trap '' XFSZ && ulimit -f 128 && \
         exec {vw} train --out {after_s} --resume"
    );
    let out = Command::new("sh").args(["-c", &limited]).output().unwrap();
    (stderr(&out), out.status.success())
}

#[test]
fn a_full_disk_while_checkpointing_is_an_error_and_keeps_the_last_checkpoint() {
    let dir = tempfile::tempdir().unwrap();
    let run = short_run(dir.path());
    assert_eq!(checkpoint_iteration(&run), Some(4));
    let after = dir.path().join("after");
    let (err, ok) = resume_on_a_full_disk(&run, &after);
    assert!(!ok, "the run must fail on a full disk");
    assert!(err.contains("checkpoint.tmp"), "{err}");
    assert!(
        err.contains("No space left on device") || err.contains("File too large"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    // The previous checkpoint is intact and the run resumes from it once there is room.
    assert_eq!(checkpoint_iteration(&after), Some(4));
    let _ = std::fs::remove_dir_all(after.join(format!("{CHECKPOINT_DIR}.tmp")));
    let out = vw()
        .args(["train", "--out", after.to_str().unwrap(), "--resume"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(checkpoint_iteration(&after), Some(8));
}

#[test]
fn a_log_that_cannot_be_written_stops_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("short.toml");
    std::fs::write(&cfg, tiny_train_config(128, EVERY)).unwrap();
    let run = dir.path().join("run");
    // A directory where the log file should be: every write of it fails.
    std::fs::create_dir_all(run.join("train_log.csv")).unwrap();
    let out = vw()
        .args(["train", "--config", cfg.to_str().unwrap()])
        .args(["--out", run.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = stderr(&out);
    assert!(err.contains("after iteration 1: writing"), "{err}");
    assert!(err.contains("train_log.csv"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}
