//! `vw sim drive`, `vw eval` and the `--json` benchmarks, run as a user would.
#![allow(clippy::expect_used, clippy::unwrap_used)] // test helpers: a failure to spawn is a test failure

use std::process::{Command, Output};

fn vw(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_vw"))
        .args(args)
        .output()
        .expect("vw runs")
}

/// `vw args` with extra environment variables.
fn vw_with_env(args: &[&str], vars: &[(&str, &str)]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_vw"))
        .args(args)
        .envs(vars.iter().copied())
        .output()
        .expect("vw runs")
}

fn ok(out: &Output) -> String {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

#[test]
fn sim_drive_writes_trajectory_plot_and_summary() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("sim");
    ok(&vw(&[
        "sim",
        "drive",
        "--terrain",
        "stage1",
        "--commands",
        "straight",
        "--out",
        out.to_str().unwrap(),
    ]));
    for f in ["trajectory.csv", "trajectory.png", "summary.json"] {
        assert!(
            out.join(f)
                .metadata()
                .map(|m| m.len() > 50)
                .unwrap_or(false),
            "{f} missing"
        );
    }
    let csv = std::fs::read_to_string(out.join("trajectory.csv")).unwrap();
    assert!(csv.lines().count() > 10, "a trajectory, not just a header");
}

#[test]
fn eval_writes_the_table_and_rejects_unknown_approaches() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("eval");
    let text = ok(&vw(&[
        "eval",
        "--approach",
        "optimistic,naive",
        "--trials",
        "2",
        "--stages",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]));
    assert!(
        text.contains("| optimistic |") && text.contains("naive (*paper*)"),
        "{text}"
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    assert_eq!(json["stages"][0]["results"]["naive"]["trials"], 2);
    assert!(out.join("plots/stage1_optimistic.png").exists());
    let bad = vw(&[
        "eval",
        "--approach",
        "teleport",
        "--trials",
        "1",
        "--stages",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("unknown approach `teleport`"));
    let bad = vw(&[
        "eval",
        "--stages",
        "7",
        "--trials",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!bad.status.success() && String::from_utf8_lossy(&bad.stderr).contains("stage"));
    // One stage-1 trial with `extra` options, which must fail: its stderr.
    let rejected = |extra: &[&str]| {
        let mut args = vec!["eval", "--trials", "1", "--stages", "1", "--out"];
        args.push(out.to_str().unwrap());
        args.extend_from_slice(extra);
        let run = vw(&args);
        assert!(!run.status.success(), "{extra:?} was accepted");
        String::from_utf8_lossy(&run.stderr).into_owned()
    };
    let stderr = rejected(&["--repeats", "0"]);
    assert!(stderr.contains("repeats"), "{stderr}");
    let stderr = rejected(&["--repeats", "2", "--start-jitter", "0.01,-1"]);
    assert!(stderr.contains("start_jitter"), "{stderr}");
    let stderr = rejected(&["--start-jitter", "0.01"]);
    assert!(stderr.contains("POSITION_M,YAW_DEG"), "{stderr}");
    // A terrain that changes every episode cannot hold a trial's task.
    let variety = dir.path().join("variety.toml");
    std::fs::write(&variety, "[terrain]\nkind = \"variety\"\n").unwrap();
    let stderr = rejected(&["--env-config", variety.to_str().unwrap()]);
    assert!(stderr.contains("training option"), "{stderr}");
}

#[test]
fn benchmarks_print_one_json_object_with_the_documented_keys() {
    let env: serde_json::Value = serde_json::from_str(&ok(&vw(&[
        "bench",
        "env",
        "--json",
        "--steps",
        "10",
        "--repeats",
        "1",
        "--envs",
        "2",
    ])))
    .unwrap();
    for key in [
        "env_steps_per_s_1env",
        "reference_env_steps_per_s_1env",
        "speedup_1env",
        "env_steps_per_s_vector",
    ] {
        assert!(env[key].as_f64().unwrap() > 0.0, "{key}");
    }
    let sim: serde_json::Value = serde_json::from_str(&ok(&vw(&[
        "bench",
        "sim",
        "--json",
        "--seconds",
        "0.2",
        "--repeats",
        "1",
        "--vehicles",
        "2",
    ])))
    .unwrap();
    for key in [
        "physics_steps_per_s",
        "real_time_factor",
        "reference_real_time_factor",
        "speedup",
        "scaling_2_cores",
    ] {
        assert!(sim[key].as_f64().unwrap() > 0.0, "{key}");
    }
}

/// `vw bench env --sim-config` times the file's settings (reported back, every key) beside
/// the reference; a file that does not parse or validate is an error naming it.
#[test]
fn bench_env_times_a_simulator_config_file_and_refuses_a_bad_one() {
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("sim.toml");
    std::fs::write(&good, "profile = \"fast\"\nsolver_iterations = 12\n").unwrap();
    let args = |path: &str| {
        vw(&[
            "bench",
            "env",
            "--json",
            "--steps",
            "5",
            "--repeats",
            "1",
            "--envs",
            "1",
            "--sim-config",
            path,
        ])
    };
    let env: serde_json::Value = serde_json::from_str(&ok(&args(good.to_str().unwrap()))).unwrap();
    assert_eq!(env["profile"].as_str(), Some("fast"));
    assert_eq!(env["sim"]["solver_iterations"].as_u64(), Some(12));
    assert_eq!(env["sim"]["physics_dt"].as_f64(), Some(0.01));
    for (text, says) in [
        ("solver_iterations = 0\n", "solver_iterations"),
        ("solver_iteration = 8\n", "solver_iteration"),
    ] {
        std::fs::write(&good, text).unwrap();
        let out = args(good.to_str().unwrap());
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            !out.status.success() && err.contains("sim.toml") && err.contains(says),
            "{err}"
        );
    }
}

/// A short `vw bench soak` (4 000 steps, every stage, random then learned actions) runs
/// the long soak's checks and reports them: no panic, memory sampled after each block.
#[test]
fn a_short_soak_runs_every_stage_with_both_actions_and_reports_its_checks() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("soak.csv");
    let report: serde_json::Value = serde_json::from_str(&ok(&vw(&[
        "bench",
        "soak",
        "--json",
        "--steps",
        "4000",
        "--envs",
        "2",
        "--sample-every",
        "250",
        "--warmup-blocks",
        "8",
        // Memory after 8 short blocks is still settling; the limit is the long soak's job.
        "--max-spread",
        "1.0",
        "--out",
        csv.to_str().unwrap(),
    ])))
    .unwrap();
    assert_eq!(report["env_steps"].as_u64(), Some(4000));
    assert_eq!(report["panics"].as_u64(), Some(0));
    let samples = report["samples"].as_array().unwrap();
    assert_eq!(samples.len(), 16);
    for (k, s) in samples.iter().enumerate() {
        assert_eq!(s["stage"].as_u64(), Some((k % 4 + 1) as u64));
        let kind = if (k / 4) % 2 == 1 {
            "learned"
        } else {
            "random"
        };
        assert_eq!(s["actions"].as_str(), Some(kind));
        assert!(s["rss_mib"].as_f64().unwrap() > 0.0);
    }
    let ends = &report["ends"];
    let total: u64 = ["goal", "rolled_over", "off_map", "fault", "timeout"]
        .iter()
        .map(|k| ends[k].as_u64().unwrap())
        .sum();
    assert!(total > 0, "episodes ended: {ends}");
    let rows = std::fs::read_to_string(&csv).unwrap().lines().count();
    assert_eq!(rows, 1 + 16, "a header and one row per block");
}

/// An error prints its message and causes; a shell's `RUST_BACKTRACE=1` adds no stack
/// trace unless `-v` or `VW_BACKTRACE=1` asks for one.
#[test]
fn errors_print_the_message_and_causes_and_a_backtrace_only_when_asked() {
    let out = tempfile::tempdir().unwrap();
    let args = [
        "eval",
        "--stages",
        "7",
        "--trials",
        "1",
        "--out",
        out.path().to_str().unwrap(),
    ];
    let plain = vw_with_env(&args, &[("RUST_BACKTRACE", "1")]);
    let text = String::from_utf8_lossy(&plain.stderr);
    assert!(!plain.status.success());
    assert!(
        text.starts_with("error: ") && text.contains("stage"),
        "{text}"
    );
    assert!(!text.to_lowercase().contains("backtrace"), "{text}");
    for (extra, vars) in [
        (Some("-v"), vec![("RUST_BACKTRACE", "1")]),
        (None, vec![("RUST_BACKTRACE", "1"), ("VW_BACKTRACE", "1")]),
    ] {
        let mut with = args.to_vec();
        with.extend(extra);
        let run = vw_with_env(&with, &vars);
        let text = String::from_utf8_lossy(&run.stderr);
        assert!(text.contains("\n\nbacktrace:\n"), "{text}");
    }
}

/// A missing preset file is named once, with its OS error once, however many layers
/// (environment, terrain, file access) carry it.
#[test]
fn an_error_says_each_cause_once() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("no_such_preset.toml");
    let config = dir.path().join("env.toml");
    std::fs::write(
        &config,
        format!(
            "[terrain]\nkind = \"preset_file\"\npath = \"{}\"\n",
            missing.display()
        ),
    )
    .unwrap();
    let out = dir.path().join("out");
    let run = vw(&[
        "eval",
        "--env-config",
        config.to_str().unwrap(),
        "--trials",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]);
    let text = String::from_utf8_lossy(&run.stderr);
    assert!(!run.status.success());
    assert_eq!(text.matches("no_such_preset.toml").count(), 1, "{text}");
    assert_eq!(
        text.matches("No such file or directory").count(),
        1,
        "{text}"
    );
}

#[test]
fn eval_terrain_reads_a_scan_path_relative_to_the_working_directory() {
    let dir = tempfile::tempdir().unwrap();
    let scan = vw_terrain::asset_dir().join("terrain/testbed/scan_19.bmp");
    std::fs::copy(scan, dir.path().join("mine.bmp")).unwrap();
    let run = |terrain: &str| {
        Command::new(env!("CARGO_BIN_EXE_vw"))
            .args(["eval", "--approach", "optimistic", "--trials", "2"])
            .args(["--stages", "1", "--terrain", terrain, "--out", "eval"])
            .current_dir(dir.path())
            .output()
            .expect("vw runs")
    };
    let text = ok(&run("mine.bmp"));
    assert!(text.contains("mine"), "{text}");
    assert!(dir.path().join("eval/mine/report.md").exists());
    // Not there relative to the working directory: the error names the path.
    let missing = run("absent.bmp");
    assert!(!missing.status.success());
    let err = String::from_utf8_lossy(&missing.stderr);
    assert!(err.contains("absent.bmp"), "{err}");
}
