//! Old run configs read through `TrainConfig`: every value lands in today's place, and
//! what cannot be read the same is an error (`vw_rl::migrate` does the rewrites).

#![allow(clippy::unwrap_used)]

use vw_env::TiltBasis;
use vw_rl::{AdaptiveCurriculum, TrainConfig};

const OLD: &str = r#"
total_steps = 4096
[env.reward]
goal_bonus = 3000.0
tilt_rate_weight = 100.0
tilt_rate_basis = "metre"
steer_rate_weight = 0.0
[ppo]
tilt_input = true
[curriculum]
mode = "adaptive"
window = 20
adaptive_start = 0.5
adaptive_step = 0.1
raise_above = 0.9
lower_below = 0.4
[validation]
keep_each = true
"#;

#[test]
fn an_old_run_config_reads_with_every_value_in_its_new_place() {
    let c = TrainConfig::from_toml(OLD, "old.toml").unwrap();
    let x = &c.experimental;
    assert!(x.tilt_input && x.keep_each);
    assert_eq!(x.reward.tilt_rate_weight, 100.0);
    assert_eq!(x.reward.tilt_rate_basis, TiltBasis::Metre);
    assert_eq!(
        x.adaptive_curriculum,
        Some(AdaptiveCurriculum {
            start: 0.5,
            step: 0.1,
            raise_above: 0.9,
            lower_below: 0.4,
        })
    );
    assert_eq!((c.curriculum.window, c.total_steps), (20, 4096));
    assert_eq!(c.curriculum_name(), "adaptive");
    // Written back, it is today's layout and reads the same.
    let text = c.to_toml().unwrap();
    assert!(!text.contains("adaptive_start") && text.contains("[experimental"));
    assert_eq!(TrainConfig::from_toml(&text, "new.toml").unwrap(), c);
}

#[test]
fn a_threshold_run_drops_the_unused_adaptive_keys() {
    let old = OLD.replace("mode = \"adaptive\"", "mode = \"threshold\"");
    let c = TrainConfig::from_toml(&old, "old.toml").unwrap();
    assert_eq!(c.experimental.adaptive_curriculum, None);
    assert_eq!(c.curriculum_name(), "threshold");
}

#[test]
fn a_key_in_both_places_or_a_removed_one_in_use_is_an_error() {
    let both = format!("{OLD}[experimental]\ntilt_input = false\n");
    let e = TrainConfig::from_toml(&both, "both.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("both"), "{e}");
    let steer = OLD.replace("steer_rate_weight = 0.0", "steer_rate_weight = 2.0");
    let e = TrainConfig::from_toml(&steer, "s.toml")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("steer_rate_weight") && e.contains("removed"),
        "{e}"
    );
    for bad in ["mode = \"sideways\"", "mode = 5"] {
        let mode = OLD.replace("mode = \"adaptive\"", bad);
        let e = TrainConfig::from_toml(&mode, "m.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("curriculum.mode"), "{e}");
    }
}
