//! Bad policy directories give clear errors and write nothing: a residual policy, a
//! truncated or corrupted weights file, a missing manifest, a policy trained on another
//! encoder, a config that does not parse, a graph that fails its check.

#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::path::Path;

use vw_export::{ExportError, ONNX_FILE, PARAMS_FILE, export_checked, export_policy};

/// A copy of the fixture policy in `root`, edited by `damage`.
fn damaged(root: &Path, damage: impl FnOnce(&Path)) -> std::path::PathBuf {
    let dir = root.join("policy");
    common::copy_dir(common::policy(), &dir);
    damage(&dir);
    dir
}

/// The export's error for a copy of the fixture edited by `damage`; nothing is written.
fn export_error(damage: impl FnOnce(&Path)) -> String {
    let root = tempfile::tempdir().unwrap();
    let dir = damaged(root.path(), damage);
    let out = root.path().join("out");
    let err = export_policy(&dir, &common::assets(), &out).unwrap_err();
    assert!(!out.join(ONNX_FILE).exists(), "{err}");
    err.to_string()
}

fn edit(path: &Path, f: impl FnOnce(String) -> String) {
    let text = std::fs::read_to_string(path).unwrap();
    std::fs::write(path, f(text)).unwrap();
}

#[test]
fn a_residual_policy_is_refused_with_the_reason() {
    let root = tempfile::tempdir().unwrap();
    let dir = damaged(root.path(), |d| {
        edit(&d.join("resolved_config.toml"), |t| {
            // A residual policy has the symmetric speed its prior needs.
            t.replace(
                "action_prior = \"none\"",
                "action_prior = \"optimistic_recovery\"",
            )
            .replace("speed_output = \"forward\"", "speed_output = \"symmetric\"")
        });
    });
    let err = export_policy(&dir, &common::assets(), &root.path().join("out")).unwrap_err();
    assert!(matches!(err, ExportError::StatefulPrior { .. }), "{err}");
    let text = err.to_string();
    assert!(text.contains("optimistic_recovery"), "{text}");
    assert!(text.contains("residual"), "{text}");
}

#[test]
fn a_truncated_weights_file_is_named() {
    let err = export_error(|d| {
        let p = d.join("model.bpk");
        let bytes = std::fs::read(&p).unwrap();
        std::fs::write(&p, &bytes[..bytes.len() / 2]).unwrap();
    });
    assert!(
        err.contains("model.bpk") && err.contains("truncated"),
        "{err}"
    );
}

#[test]
fn a_corrupted_weights_file_is_named() {
    let err = export_error(|d| {
        let p = d.join("model.bpk");
        let mut bytes = std::fs::read(&p).unwrap();
        let mid = bytes.len() / 2;
        bytes[mid] ^= 0x5a;
        std::fs::write(&p, &bytes).unwrap();
    });
    assert!(
        err.contains("model.bpk") && err.contains("corrupted"),
        "{err}"
    );
}

#[test]
fn a_missing_manifest_is_named() {
    let err = export_error(|d| std::fs::remove_file(d.join("manifest.json")).unwrap());
    assert!(err.contains("manifest.json"), "{err}");
}

#[test]
fn a_policy_of_another_encoder_is_refused() {
    let err = export_error(|d| {
        edit(&d.join("manifest.json"), |t| {
            let mut m: serde_json::Value = serde_json::from_str(&t).unwrap();
            m["encoder_fnv1a64"] = "0123456789abcdef".into();
            m.to_string()
        });
    });
    assert!(err.contains("0123456789abcdef"), "{err}");
}

#[test]
fn a_config_that_does_not_parse_is_named() {
    let err = export_error(|d| {
        edit(&d.join("resolved_config.toml"), |t| {
            t.replace("[ppo]", "[ppo")
        });
    });
    assert!(err.contains("resolved_config.toml"), "{err}");
}

/// A graph that fails the parity check is not written, and what an earlier export left
/// in the directory stays as it was.
#[test]
fn a_failed_check_writes_nothing_and_keeps_the_last_export() {
    let root = tempfile::tempdir().unwrap();
    let out = root.path().join("out");
    let assets = common::assets();
    export_policy(common::policy(), &assets, &out).unwrap();
    let before = (
        std::fs::read(out.join(ONNX_FILE)).unwrap(),
        std::fs::read(out.join(PARAMS_FILE)).unwrap(),
    );
    let failing = |_: &_, _: &_, _: &[_]| -> vw_export::Result<f32> {
        Err(ExportError::Mismatch {
            worst: 1.0,
            index: 0,
            tolerance: vw_export::TOLERANCE,
        })
    };
    let err = export_checked(common::policy(), &assets, &out, &failing).unwrap_err();
    assert!(matches!(err, ExportError::Mismatch { .. }), "{err}");
    let after = (
        std::fs::read(out.join(ONNX_FILE)).unwrap(),
        std::fs::read(out.join(PARAMS_FILE)).unwrap(),
    );
    assert!(before == after, "the last export was changed");
    let names: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 2, "no temporary file is left: {names:?}");

    // Into a fresh directory, a failed check creates nothing at all.
    let fresh = root.path().join("fresh");
    export_checked(common::policy(), &assets, &fresh, &failing).unwrap_err();
    assert!(!fresh.exists());
}
