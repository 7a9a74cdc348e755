//! A run config is its choices: `learner` and the keys that differ from that learner's
//! defaults. Written that way it reads back as the same config, whatever it sets.

#![allow(clippy::unwrap_used)]

use vw_env::TerrainChoice;
use vw_policy::Learner;
use vw_rl::{AdaptiveCurriculum, TrainConfig};
use vw_sim::{SimConfig, SimProfile};

/// The lines of `text` that are not comments or blank.
fn keys(text: &str) -> Vec<&str> {
    text.lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
        .collect()
}

fn round_trip(cfg: &TrainConfig) -> String {
    let text = cfg.to_choices_toml().unwrap();
    assert_eq!(
        &TrainConfig::from_toml(&text, "choices").unwrap(),
        cfg,
        "{text}"
    );
    text
}

#[test]
fn a_learners_defaults_are_written_as_its_name_alone() {
    for learner in Learner::ALL {
        let text = round_trip(&TrainConfig::for_learner(learner));
        assert_eq!(
            keys(&text),
            [format!("learner = \"{}\"", learner.name())],
            "{text}"
        );
    }
}

#[test]
fn only_what_differs_is_written_and_it_reads_back() {
    let mut cfg = TrainConfig::for_learner(Learner::RlResidual);
    cfg.seed = 3;
    cfg.ppo.learning_rate = 1e-4;
    cfg.ppo.hidden = vec![32, 32, 32];
    cfg.curriculum.thresholds = vec![0.9, 0.8, 0.7];
    cfg.env.reward.failure_penalty = 800.0;
    cfg.experimental.adaptive_curriculum = Some(AdaptiveCurriculum::default());
    let text = round_trip(&cfg);
    assert_eq!(
        keys(&text),
        [
            "learner = \"rl_residual\"",
            "seed = 3",
            "[env.reward]",
            "failure_penalty = 800.0",
            "[ppo]",
            "learning_rate = 0.0001",
            "hidden = [32, 32, 32]",
            "[curriculum]",
            "thresholds = [0.9, 0.8, 0.7]",
            "[experimental.adaptive_curriculum]",
            "start = 0.25",
            "step = 0.05",
            "raise_above = 0.8",
            "lower_below = 0.5",
        ],
        "{text}"
    );
}

#[test]
fn the_simulator_keys_are_written_against_their_profile() {
    let mut cfg = TrainConfig::default();
    cfg.env.sim = SimConfig::fast();
    let text = round_trip(&cfg);
    assert_eq!(
        keys(&text),
        ["learner = \"rl\"", "[env.sim]", "profile = \"fast\""],
        "{text}"
    );
    cfg.env.sim.solver_iterations = 6;
    cfg.env.sim.terrain.friction = 0.8;
    let text = round_trip(&cfg);
    assert_eq!(
        keys(&text),
        [
            "learner = \"rl\"",
            "[env.sim]",
            "profile = \"fast\"",
            "solver_iterations = 6",
            "[env.sim.terrain]",
            "friction = 0.8",
        ],
        "{text}"
    );
    // On the default profile a changed key is written without `profile`.
    let mut cfg = TrainConfig::default();
    cfg.env.sim.gravity = 9.7;
    assert_eq!(cfg.env.sim.profile, SimProfile::Converged);
    let text = round_trip(&cfg);
    assert_eq!(
        keys(&text),
        ["learner = \"rl\"", "[env.sim]", "gravity = 9.7"],
        "{text}"
    );
    // The old default is a profile like any other: named.
    cfg.env.sim = SimConfig::reference();
    let text = round_trip(&cfg);
    assert_eq!(
        keys(&text),
        ["learner = \"rl\"", "[env.sim]", "profile = \"reference\""],
        "{text}"
    );
}

#[test]
fn other_terrains_and_a_config_that_is_no_learner_read_back() {
    let mut cfg = TrainConfig::default();
    cfg.env.terrain = TerrainChoice::Preset {
        name: "stage3".into(),
    };
    round_trip(&cfg);
    cfg.env.terrain = TerrainChoice::Variety(Default::default());
    round_trip(&cfg);
    // A warm start without a prior is neither learner: no `learner` key, `rl`'s defaults.
    let mut taught = TrainConfig::default();
    taught.warm_start.samples = 64;
    let text = round_trip(&taught);
    assert!(!text.contains("learner ="), "{text}");
}

#[test]
fn a_config_that_names_another_learner_or_none_is_refused() {
    let e = TrainConfig::from_toml("learner = \"rl\"\n[ppo]\naction_prior = \"optimistic_recovery\"\nspeed_output = \"symmetric\"\n", "t.toml")
        .unwrap_err()
        .to_string();
    assert_eq!(
        e,
        "invalid config `learner` = rl: the config's [ppo] and [warm_start] keys make it rl_residual"
    );
    let e = TrainConfig::from_toml("learner = \"ppo\"\n", "t.toml")
        .unwrap_err()
        .to_string();
    assert_eq!(
        e,
        "invalid config `learner` = \"ppo\": must be rl or rl_residual"
    );
    let e = TrainConfig::from_toml("learner = 1\n", "t.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("must be a string"), "{e}");
    // Without `learner` a config starts from rl's defaults, as every earlier file does.
    let old = TrainConfig::from_toml("seed = 2\n", "t.toml").unwrap();
    assert_eq!(
        old,
        TrainConfig {
            seed: 2,
            ..TrainConfig::default()
        }
    );
}

/// An option the defaults set but the config leaves unset has no TOML spelling: writing
/// its choices is an error that names it, not a file that reads back as something else.
#[test]
fn choices_toml_cannot_say_are_an_error_naming_the_key() {
    let mut cfg = TrainConfig::default();
    cfg.ppo.target_kl = None;
    let e = cfg.to_choices_toml().unwrap_err().to_string();
    assert_eq!(
        e,
        "cannot write the run config as TOML: ppo.target_kl unset where the defaults set it: \
         TOML cannot say so"
    );
}
