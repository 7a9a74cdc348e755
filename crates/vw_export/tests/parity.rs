//! The exported graph, run by tract, reproduces the Rust policy's actions within 1e-4 on
//! 200 observations from real episodes on all four stages, for a tiny trained policy, a
//! tiny one with the roll and pitch inputs, and the bundled `assets/policy`; the
//! observations, the graphs and the Rust actions of the first two are written for the
//! Python ONNX Runtime test (`python/tests/test_onnx_export.py`).

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::io::Write;
use std::path::PathBuf;

use vw_env::Observation;
use vw_export::{DeployParams, OnnxPolicy, TOLERANCE, export_policy};
use vw_policy::Agent;

/// Where the Python test reads the fixture: `$VW_ONNX_PARITY_DIR`, else
/// `<target>/tmp/onnx-parity`.
fn fixture_dir() -> PathBuf {
    std::env::var_os("VW_ONNX_PARITY_DIR").map_or_else(
        || PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("onnx-parity"),
        PathBuf::from,
    )
}

fn write_f32(path: &std::path::Path, values: impl Iterator<Item = f32>) {
    let mut f = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    for v in values {
        f.write_all(&v.to_le_bytes()).unwrap();
    }
    f.flush().unwrap();
}

/// observations.f32: per observation the crop, then heading error, speed, roll, pitch.
fn write_fixture(
    dir: &std::path::Path,
    obs: &[Observation],
    actions: &[[f32; 2]],
    inputs: &[String],
) {
    write_f32(
        &dir.join("observations.f32"),
        obs.iter().flat_map(|o| {
            o.crop
                .iter()
                .copied()
                .chain([o.heading_error, o.speed, o.roll, o.pitch])
        }),
    );
    write_f32(&dir.join("actions.f32"), actions.iter().flatten().copied());
    let meta = serde_json::json!({
        "observations": obs.len(),
        "crop_size": 64,
        "inputs": inputs,
        "tolerance": TOLERANCE,
    });
    std::fs::write(dir.join("fixture.json"), meta.to_string()).unwrap();
}

#[test]
fn tract_reproduces_the_rust_policy_on_200_recorded_observations() {
    let policy = common::policy();
    let out = fixture_dir();
    let report = export_policy(policy, &common::assets(), &out).unwrap();
    assert!(report.check_error <= TOLERANCE, "{report:?}");
    let params = DeployParams::read(&report.params).unwrap();
    assert_eq!(params.crop.size, 64);
    assert_eq!(params.inputs, ["crop", "heading_error", "speed"]);

    let obs = common::recorded_observations(50, 3);
    assert_eq!(obs.len(), 200);
    let agent = Agent::load(policy, &common::assets()).unwrap();
    let want = agent
        .act_batch(&obs, &mut agent.prior_bank(obs.len()))
        .unwrap();
    let runtime = OnnxPolicy::load(&report.onnx, 64, false).unwrap();
    // One batch of 200, and one observation at a time (batch 1 is what the robot runs).
    let batched = runtime.act(&obs).unwrap();
    let mut worst = 0.0f32;
    for (i, o) in obs.iter().enumerate() {
        let single = runtime.act(std::slice::from_ref(o)).unwrap()[0];
        for got in [batched[i], single] {
            for k in 0..2 {
                worst = worst.max((got[k] - want[i][k]).abs());
            }
        }
    }
    assert!(worst <= TOLERANCE, "largest difference {worst}");
    // The actions are not all alike, so agreeing on them says something.
    let spread = want
        .iter()
        .map(|a| (a[1] - want[0][1]).abs())
        .fold(0.0f32, f32::max);
    assert!(spread > 10.0 * TOLERANCE, "actions barely vary: {spread}");
    write_fixture(&out, &obs, &want, &params.inputs);
    println!(
        "tract vs Rust: largest difference {worst:e} over {} observations",
        obs.len()
    );
}

#[test]
fn a_tilt_input_policy_takes_roll_and_pitch_inputs() {
    let root = tempfile::tempdir().unwrap();
    let policy = common::train(common::tiny_config(true), root.path());
    let out = root.path().join("onnx");
    let report = export_policy(&policy, &common::assets(), &out).unwrap();
    let params = DeployParams::read(&report.params).unwrap();
    assert_eq!(
        params.inputs,
        ["crop", "heading_error", "speed", "roll", "pitch"]
    );
    let obs = common::recorded_observations(5, 7);
    let agent = Agent::load(&policy, &common::assets()).unwrap();
    let runtime = OnnxPolicy::load(&report.onnx, 64, true).unwrap();
    let err = vw_export::export::compare(&agent, &runtime, &obs).unwrap();
    assert!(err <= TOLERANCE);
    // The same graph for ONNX Runtime (the Python test feeds roll and pitch too).
    let fixture = fixture_dir().join("tilt");
    export_policy(&policy, &common::assets(), &fixture).unwrap();
    let want = agent
        .act_batch(&obs, &mut agent.prior_bank(obs.len()))
        .unwrap();
    write_fixture(&fixture, &obs, &want, &params.inputs);
    // Loaded as a graph without tilt, the input count does not fit: an error.
    let e = OnnxPolicy::load(&report.onnx, 64, false).unwrap_err();
    assert!(e.to_string().contains("5 inputs"), "{e}");
}

/// The policy users get, `assets/policy`, exports and reproduces itself like the tiny one.
#[test]
fn the_bundled_policy_exports_and_tract_reproduces_it() {
    let bundled = common::assets().join("policy");
    let out = tempfile::tempdir().unwrap();
    let report = export_policy(&bundled, &common::assets(), out.path()).unwrap();
    assert!(report.check_error <= TOLERANCE, "{report:?}");
    let obs = common::recorded_observations(10, 5);
    let agent = Agent::load(&bundled, &common::assets()).unwrap();
    let runtime = OnnxPolicy::load(&report.onnx, 64, false).unwrap();
    let worst = vw_export::export::compare(&agent, &runtime, &obs).unwrap();
    assert!(worst <= TOLERANCE, "largest difference {worst}");
    let params = DeployParams::read(&report.params).unwrap();
    let map = agent.action_map();
    assert_eq!(params.action.scale, map.gain);
    assert_eq!(params.action.offset, map.offset);
}
