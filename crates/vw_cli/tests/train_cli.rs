//! `vw train`, `--resume` and `vw eval --approach rl`, run as a user would, on a tiny
//! budget.
#![allow(clippy::expect_used, clippy::unwrap_used)] // test code: a failure is a test failure

mod common;

use common::{stderr, vw};

/// The end-to-end learner (the defaults): 3 iterations of 2 envs x 16 steps, a
/// checkpoint every 2, one validation trial per stage every 2 iterations.
const TINY: &str = r#"
total_steps = 96
checkpoint_every = 2
[ppo]
num_envs = 2
num_steps = 16
num_minibatches = 2
update_epochs = 2
[validation]
every = 2
trials = 1
"#;

#[test]
fn train_writes_log_curves_checkpoint_and_the_policy_evaluates() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("tiny.toml");
    std::fs::write(&cfg, TINY).unwrap();
    let run = dir.path().join("run");
    let run_s = run.to_str().unwrap();
    let out = vw(&["train", "--config", cfg.to_str().unwrap(), "--out", run_s]);
    assert!(out.status.success(), "{}", stderr(&out));
    for f in [
        "config.toml",
        "train_log.csv",
        "curves.png",
        "summary.json",
        "best/model.bpk",
    ] {
        assert!(run.join(f).is_file(), "{f} missing");
    }
    let log = std::fs::read_to_string(run.join("train_log.csv")).unwrap();
    assert!(log.starts_with("iteration,global_step,stage"));
    assert_eq!(log.lines().count(), 4, "header + 3 iterations:\n{log}");
    assert!(log.contains("losses/approx_kl") && log.contains("charts/SPS"));
    let png = std::fs::read(run.join("curves.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");

    // A second run into the same directory is refused; --resume of a finished run is a
    // no-op that keeps the log.
    let again = vw(&["train", "--config", cfg.to_str().unwrap(), "--out", run_s]);
    assert!(!again.status.success());
    assert!(stderr(&again).contains("--resume"), "{}", stderr(&again));
    let resumed = vw(&["train", "--out", run_s, "--resume"]);
    assert!(resumed.status.success(), "{}", stderr(&resumed));

    let policy = run.join("checkpoint");
    let eval_dir = dir.path().join("eval");
    let out = vw(&[
        "eval",
        "--approach",
        "rl,optimistic",
        "--policy",
        policy.to_str().unwrap(),
        "--trials",
        "2",
        "--stages",
        "1",
        "--out",
        eval_dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", stderr(&out));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(eval_dir.join("report.json")).unwrap())
            .unwrap();
    let results = &json["stages"][0]["results"];
    assert_eq!(results["rl"]["trials"], 2, "{json}");
    assert_eq!(results["optimistic"]["trials"], 2);
}

#[test]
fn bad_inputs_give_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let nan = dir.path().join("nan.toml");
    std::fs::write(&nan, "[ppo]\nlearning_rate = nan\n").unwrap();
    let out = vw(&[
        "train",
        "--config",
        nan.to_str().unwrap(),
        "--out",
        "unused",
    ]);
    assert!(!out.status.success());
    assert!(
        stderr(&out).contains("ppo.learning_rate"),
        "{}",
        stderr(&out)
    );
    assert!(!stderr(&out).contains("panicked"));

    let empty = dir.path().join("empty");
    let out = vw(&["train", "--out", empty.to_str().unwrap(), "--resume"]);
    assert!(!out.status.success());
    assert!(stderr(&out).contains("no checkpoint"), "{}", stderr(&out));

    let out = vw(&[
        "eval",
        "--approach",
        "rl",
        "--policy",
        empty.to_str().unwrap(),
        "--out",
        dir.path().join("e").to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    assert!(
        stderr(&out).contains("no trained policy"),
        "{}",
        stderr(&out)
    );

    // Each learned approach loads only its own kind of policy.
    let residual = vw_terrain::asset_dir().join("policy_residual");
    let out = vw(&[
        "eval",
        "--approach",
        "rl",
        "--policy",
        residual.to_str().unwrap(),
        "--out",
        dir.path().join("e").to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    assert!(
        stderr(&out).contains("`rl_residual` policy, not `rl`"),
        "{}",
        stderr(&out)
    );
    let out = vw(&["train", "--learner", "ppo", "--out", "unused"]);
    assert!(!out.status.success());
    assert!(
        stderr(&out).contains("rl or rl_residual"),
        "{}",
        stderr(&out)
    );

    // A planner-cloned warm start without a prior is neither learner: refused, and
    // nothing is written.
    let taught = dir.path().join("taught.toml");
    std::fs::write(&taught, "[warm_start]\nsamples = 32\n").unwrap();
    let taught_out = dir.path().join("taught_run");
    let out = vw(&[
        "train",
        "--config",
        taught.to_str().unwrap(),
        "--out",
        taught_out.to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    let text = stderr(&out);
    assert!(
        text.contains("taught.toml is not a learner") && text.contains("cloning the optimistic"),
        "{text}"
    );
    assert!(!taught_out.exists(), "a refused config starts no run");

    let out = vw(&["train", "--curriculum", "sideways", "--out", "unused"]);
    assert!(!out.status.success());
    assert!(
        stderr(&out).contains("threshold or adaptive"),
        "{}",
        stderr(&out)
    );
}

/// `vw upgrade` rewrites an old-layout run config once, then finds it current; the
/// checkpoint of a bundled policy (already current) is left as it is.
#[test]
fn upgrade_rewrites_an_old_run_config_once() {
    let dir = tempfile::tempdir().unwrap();
    let old = dir.path().join("old.toml");
    std::fs::write(
        &old,
        "total_steps = 4096\n[ppo]\ntilt_input = true\n[validation]\nkeep_each = true\n",
    )
    .unwrap();
    let path = old.to_str().unwrap();
    let out = vw(&["upgrade", path]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(String::from_utf8_lossy(&out.stdout).contains("rewrote"));
    let text = std::fs::read_to_string(&old).unwrap();
    assert!(
        text.contains("[experimental]") && !text.contains("[ppo]"),
        "{text}"
    );
    let again = vw(&["upgrade", path]);
    assert!(String::from_utf8_lossy(&again.stdout).contains("already in today's layout"));
    let bad = vw(&["upgrade", dir.path().join("nothing.json").to_str().unwrap()]);
    assert!(
        !bad.status.success() && stderr(&bad).contains("neither"),
        "{}",
        stderr(&bad)
    );
}

/// A current checkpoint whose `config.toml` was written when another simulator profile
/// was the default (its profile left out) gets its choices rewritten from the resolved
/// config, once; the resolved config and the model are untouched.
#[test]
fn upgrade_rewrites_choices_written_under_another_default_profile() {
    let dir = tempfile::tempdir().unwrap();
    let src = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/policy");
    for entry in std::fs::read_dir(&src).unwrap() {
        let p = entry.unwrap().path();
        std::fs::copy(&p, dir.path().join(p.file_name().unwrap())).unwrap();
    }
    let choices = dir.path().join("config.toml");
    std::fs::write(&choices, "learner = \"rl\"\n").unwrap();
    let resolved = std::fs::read(dir.path().join("resolved_config.toml")).unwrap();
    let path = dir.path().to_str().unwrap();
    let out = vw(&["upgrade", path]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(String::from_utf8_lossy(&out.stdout).contains("rewrote"));
    let text = std::fs::read_to_string(&choices).unwrap();
    assert!(text.contains("profile = \"reference\""), "{text}");
    assert_eq!(
        std::fs::read(dir.path().join("resolved_config.toml")).unwrap(),
        resolved
    );
    let again = vw(&["upgrade", path]);
    assert!(String::from_utf8_lossy(&again.stdout).contains("already in today's layout"));
}

/// `vw train config` prints a learner's defaults as a config that reads back as them;
/// an unknown learner is refused by name.
#[test]
fn train_config_prints_the_defaults_as_a_config_that_reads_back() {
    for learner in vw_policy::Learner::ALL {
        let out = vw(&["train", "config", "--learner", learner.name()]);
        assert!(out.status.success(), "{}", stderr(&out));
        let text = String::from_utf8(out.stdout).unwrap();
        let back = vw_rl::TrainConfig::from_toml(&text, "vw train config").unwrap();
        assert_eq!(back, vw_rl::TrainConfig::for_learner(learner));
        assert!(text.contains("# Discount.\ngamma = 0.99\n"), "{text}");
    }
    let out = vw(&["train", "config", "--learner", "ppo"]);
    assert!(!out.status.success());
    assert!(
        stderr(&out).contains("unknown learner `ppo`"),
        "{}",
        stderr(&out)
    );
}
