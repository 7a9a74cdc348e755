//! Fuzzing the planners' config file (`vw eval --planner-config`: `[optimistic]`,
//! `[naive]`, `[recovery]`). Runs for `VW_FUZZ_SECS` (default 10) or `VW_FUZZ_CASES`
//! executions (see `vw_fuzz`). Every input must load or give an error, never panic, and a
//! config that loads must drive: finite actions in [-1, 1] on flat, rough and degenerate
//! observations.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use vw_env::{Observation, Policy};
use vw_fuzz::Fuzz;
use vw_planners::{NaivePlanner, OptimisticPlanner, PlannersConfig, Recovering};

fn observations() -> Vec<Observation> {
    let n = 64;
    let obs = |heading_error: f32, speed: f32, f: &dyn Fn(usize) -> f32| Observation {
        heading_error,
        speed,
        roll: 0.0,
        pitch: 0.0,
        crop: (0..n * n).map(f).collect(),
    };
    vec![
        obs(0.0, 0.0, &|_| 0.0),
        obs(0.4, 0.5, &|i| ((i * 37) % 11) as f32 * 0.03),
        obs(-3.1, 0.0, &|i| if i % 64 < 32 { 0.3 } else { -0.2 }),
        obs(1.0, -0.2, &|_| 1e6),
    ]
}

fn drive(policy: &mut dyn Policy, observations: &[Observation]) {
    policy.reset();
    // Enough stopped steps for recoveries to start and finish.
    for step in 0..60 {
        let obs = &observations[step % observations.len()];
        let action = policy
            .act(obs)
            .expect("a valid config drives on a valid observation");
        assert!(
            action.iter().all(|a| a.is_finite() && a.abs() <= 1.0),
            "{}: action {action:?}",
            policy.name()
        );
    }
}

fn load(bytes: &[u8], observations: &[Observation]) -> Result<(), String> {
    let text = String::from_utf8_lossy(bytes);
    let cfg = PlannersConfig::from_toml(&text, "fuzz.toml").map_err(|e| e.to_string())?;
    drive(&mut OptimisticPlanner::new(cfg.optimistic), observations);
    drive(&mut NaivePlanner::new(cfg.naive), observations);
    let inner = OptimisticPlanner::new(cfg.optimistic);
    drive(&mut Recovering::new(inner, cfg.recovery), observations);
    Ok(())
}

#[test]
fn fuzz_planner_config() {
    let defaults = toml::to_string(&PlannersConfig::default()).unwrap();
    let seeds = vec![
        defaults.into_bytes(),
        b"[naive]\nregions = 7\ngoal_weight = 0.2\n[recovery]\ncontrol_dt_s = 0.05\n".to_vec(),
        b"[optimistic]\ncruise_speed = 0.5\nsteering_gain = 3.0\n".to_vec(),
    ];
    let observations = observations();
    Fuzz::single("planner_config", seeds)
        .seed_words()
        .run_bytes(|b| load(b, &observations));
}
