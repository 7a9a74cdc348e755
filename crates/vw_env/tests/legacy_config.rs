//! Environment configs in the layout before `[experimental.reward]` still load, and the
//! extra reward terms are only taken where they can be honoured.

use vw_env::{EnvConfig, RewardShaping, RockCrawlEnv};

const OLD_PAPER: &str = "stage = 2\n[reward]\ngoal_bonus = 3000.0\ntilt_weight = 0.0\n\
    tilt_basis = \"step\"\nspeed_rate_weight = 0.0\nsteer_rate_weight = 0.0\n\
    tilt_rate_weight = 0.0\ntilt_rate_basis = \"metre\"\n";

#[test]
fn an_old_env_config_with_the_papers_reward_loads_as_today() {
    let old = EnvConfig::from_toml(OLD_PAPER, "old.toml").unwrap();
    assert_eq!(old, EnvConfig::stage(2));
    // Today's layout round-trips.
    let text = old.to_toml().unwrap();
    assert!(!text.contains("tilt_weight"), "{text}");
    assert_eq!(EnvConfig::from_toml(&text, "new.toml").unwrap(), old);
}

#[test]
fn extra_reward_terms_in_an_env_config_are_an_error_that_says_where_they_went() {
    let text = OLD_PAPER.replace("tilt_rate_weight = 0.0", "tilt_rate_weight = 2.0");
    let e = EnvConfig::from_toml(&text, "old.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("[experimental.reward]"), "{e}");
    let text = OLD_PAPER.replace("steer_rate_weight = 0.0", "steer_rate_weight = 5.0");
    let e = EnvConfig::from_toml(&text, "old.toml")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("steer_rate_weight") && e.contains("removed"),
        "{e}"
    );
    // A key no layout had is still refused.
    let e = EnvConfig::from_toml("[reward]\ntilt_wieght = 1.0\n", "typo.toml").unwrap_err();
    assert!(e.to_string().contains("tilt_wieght"), "{e}");
}

#[test]
fn reward_shaping_is_validated_when_set() {
    let assets = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets");
    let mut env = RockCrawlEnv::new(EnvConfig::stage(1), &assets).unwrap();
    let bad = RewardShaping {
        tilt_weight: -1.0,
        ..Default::default()
    };
    let e = env.set_reward_shaping(bad).unwrap_err().to_string();
    assert!(e.contains("experimental.reward.tilt_weight"), "{e}");
    assert!(env.reward_shaping().is_paper());
}
