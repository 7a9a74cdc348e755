//! The `vw terrain` commands, run as a user would.

mod common;

use std::path::Path;

use common::{stderr, vw};

#[test]
fn stages_writes_heightmaps_previews_presets_and_a_summary() {
    let dir = tempfile::tempdir().unwrap();
    let out_dir = dir.path().join("terrain");
    let out = vw(&["terrain", "stages", "--out", out_dir.to_str().unwrap()]);
    assert!(out.status.success(), "{}", stderr(&out));
    for k in 1..=4 {
        for suffix in [".png", ".bmp", ".toml", "_preview.png"] {
            let f = out_dir.join(format!("stage{k}{suffix}"));
            assert!(
                f.metadata().map(|m| m.len() > 100).unwrap_or(false),
                "{} missing",
                f.display()
            );
        }
        let preview = image::open(out_dir.join(format!("stage{k}_preview.png"))).unwrap();
        assert_eq!(preview.width(), 1000);
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("stages.json")).unwrap())
            .unwrap();
    let weights: Vec<f64> = summary
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["weight"].as_f64().unwrap())
        .collect();
    assert_eq!(weights, vec![0.25, 0.5, 0.75, 1.0]);
    // Stage k's highest point is k/4 of stage 4's.
    let max = |i: usize| summary[i]["stats"]["max"].as_f64().unwrap();
    assert!((max(1) - 0.5 * max(3)).abs() < 1e-4);
}

#[test]
fn generate_blend_and_preview_round_trip_through_files() {
    let dir = tempfile::tempdir().unwrap();
    let p = |name: &str| dir.path().join(name).to_str().unwrap().to_string();
    assert!(
        vw(&[
            "terrain",
            "generate",
            "--preset",
            "stage4",
            "--out",
            &p("s4.bmp")
        ])
        .status
        .success()
    );
    assert!(
        vw(&[
            "terrain",
            "generate",
            "--preset",
            "stage4",
            "--weight",
            "0",
            "--out",
            &p("flat.bmp")
        ])
        .status
        .success()
    );
    let out = vw(&[
        "terrain",
        "blend",
        "--start",
        &p("flat.bmp"),
        "--end",
        &p("s4.bmp"),
        "--weight",
        "0.5",
        "--out",
        &p("mid.png"),
        "--preview",
        &p("mid_preview.png"),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(Path::new(&p("mid_preview.png")).exists());
    let out = vw(&[
        "terrain",
        "preview",
        &p("mid.png"),
        "--out",
        &p("again.png"),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
}

#[test]
fn scan_reports_its_field_and_fill() {
    let dir = tempfile::tempdir().unwrap();
    let prev = dir.path().join("scan.png");
    let out = vw(&[
        "terrain",
        "scan",
        "scan_19",
        "--crop-field",
        "--preview",
        prev.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("rock field") && text.contains("no-data pixels filled"),
        "{text}"
    );
    assert!(prev.exists());
}

#[test]
fn bad_input_fails_cleanly_with_a_message() {
    let dir = tempfile::tempdir().unwrap();
    let garbage = dir.path().join("garbage.bmp");
    std::fs::write(&garbage, b"BM not really").unwrap();
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec![
                "terrain".into(),
                "preview".into(),
                "/no/such/map.bmp".into(),
                "--out".into(),
                "x.png".into(),
            ],
            "cannot access",
        ),
        (
            vec![
                "terrain".into(),
                "preview".into(),
                garbage.display().to_string(),
                "--out".into(),
                "x.png".into(),
            ],
            "cannot decode",
        ),
        (
            vec![
                "terrain".into(),
                "generate".into(),
                "--preset".into(),
                "stage9".into(),
                "--out".into(),
                "x.png".into(),
            ],
            "stage1",
        ),
        (
            vec![
                "terrain".into(),
                "generate".into(),
                "--preset".into(),
                "stage1".into(),
                "--weight".into(),
                "NaN".into(),
                "--out".into(),
                "x.png".into(),
            ],
            "weight",
        ),
        (
            vec![
                "terrain".into(),
                "preview".into(),
                garbage.display().to_string(),
                "--extent".into(),
                "-1,2".into(),
                "--out".into(),
                "x.png".into(),
            ],
            "extent",
        ),
    ];
    for (args, needle) in cases {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let out = vw(&args);
        let err = stderr(&out);
        assert!(!out.status.success(), "{args:?} should fail");
        assert!(!err.contains("panicked"), "{args:?} panicked: {err}");
        assert!(
            err.contains(needle),
            "{args:?}: expected `{needle}` in: {err}"
        );
    }
}
