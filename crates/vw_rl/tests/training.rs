//! End-to-end training checks on a tiny budget: a smoke run writes a loadable checkpoint,
//! a resumed run continues from the saved iteration, same seed gives the same run, and
//! damaged checkpoints give clear errors.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::{Path, PathBuf};

use vw_env::{EnvConfig, ResetOptions, RockCrawlEnv};
use vw_policy::{Agent, AgentError, Learner};

/// The learners with a bundled policy.
const BUNDLED: [Learner; 2] = Learner::ALL;
use vw_rl::checkpoint::{MANIFEST_FILE, MODEL_FILE};
use vw_rl::{
    PpoConfig, RlError, TrainConfig, Trainer, ValidationConfig, WarmStartConfig, find_checkpoint,
    load_checkpoint,
};

fn assets() -> PathBuf {
    vw_terrain::asset_dir()
}

/// 3 iterations of 2 envs x 16 steps on stage 1, a checkpoint every 2; the residual
/// learner with a tiny warm start.
fn tiny(seed: u64) -> TrainConfig {
    TrainConfig {
        seed,
        total_steps: 96,
        checkpoint_every: 2,
        ppo: PpoConfig {
            num_envs: 2,
            num_steps: 16,
            num_minibatches: 2,
            update_epochs: 2,
            ..TrainConfig::for_learner(Learner::RlResidual).ppo
        },
        warm_start: WarmStartConfig {
            samples: 32,
            epochs: 2,
            minibatch: 16,
            ..WarmStartConfig::default()
        },
        validation: ValidationConfig {
            every: 0,
            ..ValidationConfig::default()
        },
        ..TrainConfig::default()
    }
}

/// [`tiny`] for the paper's end-to-end learner: no prior, no warm start.
fn tiny_rl(seed: u64) -> TrainConfig {
    let mut config = tiny(seed);
    let rl = TrainConfig::for_learner(Learner::Rl);
    config.ppo.action_prior = rl.ppo.action_prior;
    config.ppo.prior_input = rl.ppo.prior_input;
    config.ppo.speed_output = rl.ppo.speed_output;
    config.ppo.action_scale = rl.ppo.action_scale;
    config.warm_start.samples = rl.warm_start.samples;
    config
}

/// The agent's actions for two copies of the first observation of `stage`'s task `seed`.
fn twin_actions(agent: &Agent, stage: usize, seed: u64) -> Vec<vw_env::Action> {
    let mut env = RockCrawlEnv::new(EnvConfig::stage(stage), &assets()).unwrap();
    let (obs, _) = env.reset(Some(seed), ResetOptions::default()).unwrap();
    agent
        .act_batch(&[obs.clone(), obs], &mut agent.prior_bank(2))
        .unwrap()
}

fn no_hook() -> impl FnMut(&vw_rl::TrainerState) -> Result<(), vw_rl::HookError> {
    |_| Ok(())
}

#[test]
fn smoke_run_writes_a_loadable_checkpoint_and_a_policy_that_drives() {
    let dir = tempfile::tempdir().unwrap();
    let mut config = tiny(7);
    config.ppo.prior_input = true;
    let mut trainer = Trainer::new(config.clone(), &assets(), dir.path()).unwrap();
    trainer.run(&mut no_hook()).unwrap();
    let state = trainer.state();
    assert_eq!(state.iteration, 3);
    assert_eq!(state.global_step, 96);
    assert_eq!(state.log.len(), 3);
    for r in &state.log {
        assert!(
            r.policy_loss.is_finite() && r.value_loss.is_finite(),
            "{r:?}"
        );
        assert!(r.approx_kl.is_finite() && r.clipfrac >= 0.0 && r.clipfrac <= 1.0);
        assert!(r.sps > 0.0);
        // 2 epochs of the 32-sample batch at most; the KL target may stop it earlier.
        assert!(r.update_samples > 0 && r.update_samples <= 2 * 32, "{r:?}");
    }
    let ck_dir = find_checkpoint(dir.path()).unwrap();
    let ck = load_checkpoint(&ck_dir, &Default::default()).unwrap();
    assert_eq!(ck.manifest.state.iteration, 3);
    assert!(ck.optim.is_some());
    assert_eq!(ck.config, config);
    assert_eq!(ck.manifest.version, vw_rl::checkpoint::VERSION);
    // Latent, heading error, speed, then the prior's speed and steering.
    let latent = vw_swae::FrozenEncoder::load_bundled(&assets())
        .unwrap()
        .latent();
    assert_eq!(ck.manifest.obs_dim, latent + 4);

    let agent = Agent::load(&ck_dir, &assets()).unwrap();
    let a = twin_actions(&agent, 1, 3);
    assert_eq!(a.len(), 2);
    assert_eq!(a[0], a[1], "the deployed policy is deterministic");
    assert!(a[0].iter().all(|v| (-1.0..=1.0).contains(v)));
}

/// Terrain variety through the curriculum: the episodes drive on more than one map, and
/// the maps follow the curriculum's weights.
#[test]
fn variety_trains_through_the_curriculum_on_many_maps() {
    let dir = tempfile::tempdir().unwrap();
    let mut config = tiny_rl(5);
    config.env.terrain = vw_env::TerrainChoice::Variety(vw_env::VarietyConfig {
        scans: vec![19, 3],
        pool: 4,
        ..vw_env::VarietyConfig::default()
    });
    // Half-second episodes: several end in every rollout.
    config.env.episode_seconds = 0.5;
    // As a run config file has it.
    let text = config.to_toml().unwrap();
    assert!(text.contains("[env.terrain]\nkind = \"variety\""), "{text}");
    assert_eq!(TrainConfig::from_toml(&text, "run config").unwrap(), config);
    let mut trainer = Trainer::new(config, &assets(), dir.path()).unwrap();
    trainer.run(&mut no_hook()).unwrap();
    let state = trainer.state();
    assert_eq!(state.iteration, 3);
    assert!(state.episodes >= 10, "{} episodes", state.episodes);
    assert!(state.curriculum.changes() > 0, "the curriculum never moved");
    let envs = trainer.envs();
    let mut switches = 0;
    for (env, &w) in envs.vec().envs().iter().zip(envs.weights()) {
        let maps = env.maps().expect("a variety env has map streams");
        assert_eq!(maps.weight(), w);
        switches += maps.switches();
    }
    assert!(switches >= 2, "{switches} map changes over the run");
}

/// The paper's learner end to end: it trains, writes a checkpoint, loads as `rl` (and
/// only as `rl`) and drives, with the network alone between observation and action.
#[test]
fn end_to_end_smoke_run_trains_checkpoints_and_drives_as_rl() {
    let dir = tempfile::tempdir().unwrap();
    let config = tiny_rl(9);
    assert_eq!(config.learner().unwrap(), Learner::Rl);
    let mut trainer = Trainer::new(config, &assets(), dir.path()).unwrap();
    assert!(trainer.state().warm_start.is_none(), "no planner taught it");
    trainer.run(&mut no_hook()).unwrap();
    for r in &trainer.state().log {
        assert_eq!((r.mean_abs_prior, r.recovery_fraction), (0.0, 0.0), "{r:?}");
        assert!(r.mean_abs_net_output > 0.0, "{r:?}");
    }
    let ck_dir = find_checkpoint(dir.path()).unwrap();
    let ck = load_checkpoint(&ck_dir, &Default::default()).unwrap();
    let latent = vw_swae::FrozenEncoder::load_bundled(&assets())
        .unwrap()
        .latent();
    // Latent, heading error, speed: nothing else.
    assert_eq!(ck.manifest.obs_dim, latent + 2);
    let agent = Agent::load_as(&ck_dir, &assets(), Learner::Rl).unwrap();
    assert_eq!(agent.action_prior(), vw_policy::ActionPrior::None);
    let a = twin_actions(&agent, 2, 4);
    assert_eq!(a[0], a[1]);
    assert!(
        a[0].iter()
            .all(|v| v.is_finite() && (-1.0..=1.0).contains(v))
    );
    let err = Agent::load_as(&ck_dir, &assets(), Learner::RlResidual).unwrap_err();
    assert!(matches!(err, AgentError::WrongLearner { .. }), "{err}");
}

/// Residual runs log how much of the action is the network's against the prior's, and
/// how often the prior was recovering.
#[test]
fn residual_runs_log_the_network_share_against_the_prior() {
    let dir = tempfile::tempdir().unwrap();
    let mut trainer = Trainer::new(tiny(10), &assets(), dir.path()).unwrap();
    trainer.run(&mut no_hook()).unwrap();
    for r in &trainer.state().log {
        // The optimistic planner cruises at 0.3 of top speed: 0.75 in policy units.
        assert!(r.mean_abs_prior > 0.3, "{r:?}");
        assert!(r.mean_abs_net_output < r.mean_abs_prior, "{r:?}");
    }
}

/// `experimental.tilt_input`: the network takes the roll and pitch too, and the saved policy reads
/// them back as the run's config says.
#[test]
fn tilt_input_trains_and_the_checkpoint_takes_two_more_inputs() {
    let dir = tempfile::tempdir().unwrap();
    let mut config = tiny(8);
    config.experimental.tilt_input = true;
    let mut trainer = Trainer::new(config.clone(), &assets(), dir.path()).unwrap();
    trainer.run(&mut no_hook()).unwrap();
    let ck_dir = find_checkpoint(dir.path()).unwrap();
    let ck = load_checkpoint(&ck_dir, &Default::default()).unwrap();
    assert!(ck.config.experimental.tilt_input);
    let latent = vw_swae::FrozenEncoder::load_bundled(&assets())
        .unwrap()
        .latent();
    // Latent, heading error, speed, the prior's action, then roll and pitch.
    assert_eq!(ck.manifest.obs_dim, latent + 6);
    let agent = Agent::load(&ck_dir, &assets()).unwrap();
    let a = twin_actions(&agent, 3, 4);
    assert_eq!(a[0], a[1]);
    assert!(a[0].iter().all(|v| (-1.0..=1.0).contains(v)));
    // The bundled residual predates the field and reads it as false.
    let bundled = load_checkpoint(
        &Learner::RlResidual.bundled_dir(&assets()),
        &Default::default(),
    )
    .unwrap();
    assert!(!bundled.config.experimental.tilt_input);
}

/// Every network parameter and the observation statistics of a run's checkpoint (the
/// weight files themselves differ between runs: they carry fresh parameter ids).
fn params(dir: &Path) -> (Vec<f32>, Vec<f64>) {
    let ck = load_checkpoint(&dir.join("checkpoint"), &Default::default()).unwrap();
    (
        vw_swae::model::flat_parameters(&ck.model).unwrap(),
        ck.manifest.state.obs_rms.mean.clone(),
    )
}

#[test]
fn same_seed_same_run_and_resume_continues_from_the_saved_iteration() {
    let a = tempfile::tempdir().unwrap();
    let b = tempfile::tempdir().unwrap();
    for d in [&a, &b] {
        Trainer::new(tiny(11), &assets(), d.path())
            .unwrap()
            .run(&mut no_hook())
            .unwrap();
    }
    let (pa, sa) = params(a.path());
    assert!(pa.len() > 1000 && pa.iter().all(|v| v.is_finite()));
    assert_eq!(
        (pa, sa),
        params(b.path()),
        "same seed, same weights and statistics"
    );
    let other = tempfile::tempdir().unwrap();
    Trainer::new(tiny(12), &assets(), other.path())
        .unwrap()
        .run(&mut no_hook())
        .unwrap();
    assert_ne!(
        params(a.path()).0,
        params(other.path()).0,
        "another seed differs"
    );

    // A run "killed" after its iteration-2 checkpoint: stop it there by hand.
    let c = tempfile::tempdir().unwrap();
    let mut t = Trainer::new(tiny(11), &assets(), c.path()).unwrap();
    t.iterate().unwrap();
    t.iterate().unwrap();
    t.save().unwrap();
    drop(t);
    let mut resumed = Trainer::resume(&assets(), c.path()).unwrap();
    assert_eq!(resumed.state().iteration, 2);
    assert_eq!(resumed.state().global_step, 64);
    assert_eq!(resumed.state().log.len(), 2);
    resumed.run(&mut no_hook()).unwrap();
    assert_eq!(resumed.state().iteration, 3);
    assert_eq!(resumed.state().log.len(), 3);
    assert_eq!(resumed.state().log[2].iteration, 3);
    // The resumed run keeps the optimiser and statistics: its final checkpoint loads.
    assert!(load_checkpoint(&c.path().join("checkpoint"), &Default::default()).is_ok());
}

#[test]
fn corrupted_or_missing_checkpoints_give_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let mut t = Trainer::new(tiny(5), &assets(), dir.path()).unwrap();
    t.iterate().unwrap();
    t.save().unwrap();
    let ck = dir.path().join("checkpoint");

    // Flip a byte of the weights.
    let model = ck.join(MODEL_FILE);
    let mut bytes = std::fs::read(&model).unwrap();
    let mid = bytes.len() / 2;
    bytes[mid] ^= 0x5a;
    std::fs::write(&model, &bytes).unwrap();
    let err = load_checkpoint(&ck, &Default::default()).unwrap_err();
    assert!(
        matches!(err, RlError::Agent(AgentError::BadCheckpoint { .. })),
        "{err}"
    );
    assert!(err.to_string().contains("corrupted"), "{err}");

    // Truncate it.
    std::fs::write(&model, &bytes[..mid]).unwrap();
    let err = Trainer::resume(&assets(), dir.path()).unwrap_err();
    assert!(err.to_string().contains("truncated"), "{err}");

    // Garbage manifest.
    std::fs::write(ck.join(MANIFEST_FILE), "{ not json").unwrap();
    let err = Agent::load(&ck, &assets()).unwrap_err();
    assert!(matches!(err, AgentError::BadCheckpoint { .. }), "{err}");

    // Nothing to resume.
    let empty = tempfile::tempdir().unwrap();
    let err = Trainer::resume(&assets(), empty.path()).unwrap_err();
    assert!(err.to_string().contains("no checkpoint"), "{err}");
}

#[test]
fn bad_configs_are_refused_with_the_field_named() {
    let mut c = tiny(1);
    c.ppo.learning_rate = f64::NAN;
    let err = c.validate().unwrap_err().to_string();
    assert!(err.contains("ppo.learning_rate"), "{err}");
    let err = TrainConfig::from_toml("[ppo]\nnum_envz = 3\n", "test").unwrap_err();
    assert!(err.to_string().contains("num_envz"), "{err}");
    for rho in [1.0, -0.1, f32::NAN] {
        let mut c = tiny(1);
        c.ppo.noise_correlation = rho;
        let err = c.validate().unwrap_err().to_string();
        assert!(err.contains("ppo.noise_correlation"), "{err}");
    }
    let mut c = tiny(1);
    c.total_steps = 10;
    assert!(
        c.validate()
            .unwrap_err()
            .to_string()
            .contains("total_steps")
    );
}

/// Validation at the start, every 2 iterations and at the end, on one task per stage.
fn validate_every_two() -> ValidationConfig {
    ValidationConfig {
        every: 2,
        trials: 1,
        seed: 7000,
    }
}

#[test]
fn validation_keeps_the_best_policy_on_held_out_tasks() {
    let dir = tempfile::tempdir().unwrap();
    let mut config = tiny(3);
    config.validation = validate_every_two();
    let mut t = Trainer::new(config, &assets(), dir.path()).unwrap();
    t.run(&mut no_hook()).unwrap();
    let state = t.state();
    // At the start, at iteration 2 and at the end (3).
    let at: Vec<usize> = state.validations.iter().map(|v| v.iteration).collect();
    assert_eq!(at, vec![0, 2, 3]);
    assert!(state.validations.iter().all(|v| v.successes.len() == 4));
    let best = state.best_iteration.unwrap();
    let best_v = state
        .validations
        .iter()
        .find(|v| v.iteration == best)
        .unwrap();
    let total = |v: &vw_rl::Validation| v.successes.iter().sum::<usize>();
    assert!(state.validations.iter().all(|v| total(v) <= total(best_v)));
    let agent = Agent::load(&dir.path().join(vw_rl::BEST_DIR), &assets()).unwrap();
    let ck = load_checkpoint(&dir.path().join(vw_rl::BEST_DIR), &Default::default()).unwrap();
    assert!(
        ck.optim.is_none(),
        "an exported policy carries no optimiser state"
    );
    assert_eq!(ck.manifest.state.iteration, best);
    drop(agent);
    assert!(!dir.path().join(vw_rl::VALIDATED_DIR).exists());
}

#[test]
fn keep_each_exports_every_validated_policy_without_changing_the_run() {
    let run = |keep_each: bool| {
        let dir = tempfile::tempdir().unwrap();
        let mut config = tiny(3);
        config.validation = validate_every_two();
        config.experimental.keep_each = keep_each;
        let mut t = Trainer::new(config, &assets(), dir.path()).unwrap();
        t.run(&mut no_hook()).unwrap();
        let validations = t.state().validations.clone();
        (dir, validations)
    };
    let (_plain, without) = run(false);
    let (dir, with) = run(true);
    assert_eq!(
        with, without,
        "keeping checkpoints must not perturb training"
    );
    for v in &with {
        assert_eq!(v.mean_abs_roll_deg.len(), 4);
        assert_eq!(v.mean_abs_pitch_deg.len(), 4);
        assert!(
            v.mean_abs_roll_deg
                .iter()
                .chain(&v.mean_abs_pitch_deg)
                .all(|d| d.is_finite() && *d >= 0.0 && *d < 90.0)
        );
        let at = vw_rl::validated_dir(dir.path(), v.iteration);
        let ck = load_checkpoint(&at, &Default::default()).unwrap();
        assert_eq!(ck.manifest.state.iteration, v.iteration);
        assert!(ck.optim.is_none());
        Agent::load(&at, &assets()).unwrap();
    }
}

#[test]
fn untrained_residual_agent_is_the_optimistic_planner() {
    use vw_env::Policy;
    let dir = tempfile::tempdir().unwrap();
    let mut config = tiny(5);
    config.warm_start.samples = 0;
    config.ppo.action_prior = vw_policy::ActionPrior::Optimistic;
    let t = Trainer::new(config, &assets(), dir.path()).unwrap();
    t.save().unwrap();
    let agent = Agent::load(&find_checkpoint(dir.path()).unwrap(), &assets()).unwrap();
    let mut planner = vw_planners::OptimisticPlanner::default();
    let mut env = RockCrawlEnv::new(EnvConfig::stage(3), &assets()).unwrap();
    let (mut obs, _) = env.reset(Some(11), ResetOptions::default()).unwrap();
    let mut priors = agent.prior_bank(1);
    for _ in 0..40 {
        let a = agent
            .act_batch(std::slice::from_ref(&obs), &mut priors)
            .unwrap()[0];
        let b = planner.act(&obs).unwrap();
        // The actor's output layer starts at gain 0.01: a residual of about 1 % of the range.
        assert!(
            (a[0] - b[0]).abs() < 0.02 && (a[1] - b[1]).abs() < 0.05,
            "{a:?} vs {b:?}"
        );
        let step = env.step(a).unwrap();
        if step.terminated || step.truncated {
            break;
        }
        obs = step.obs;
    }
}

/// Rewrites the checkpoint in `ck_dir` as an older build wrote it: manifest `version`,
/// every key in `config.toml` (no `resolved_config.toml`, before version 4) but no `key`
/// line. Returns the old manifest text.
fn downgrade(ck_dir: &std::path::Path, version: u32, key: &str) -> String {
    let manifest_path = ck_dir.join(MANIFEST_FILE);
    let manifest = std::fs::read_to_string(&manifest_path).unwrap();
    let old_manifest = manifest.replacen(
        &format!("\"version\": {}", vw_rl::checkpoint::VERSION),
        &format!("\"version\": {version}"),
        1,
    );
    assert_ne!(old_manifest, manifest, "the manifest names its version");
    std::fs::write(&manifest_path, &old_manifest).unwrap();
    let resolved = ck_dir.join(vw_rl::checkpoint::RESOLVED_CONFIG_FILE);
    let toml = std::fs::read_to_string(&resolved).unwrap();
    std::fs::remove_file(&resolved).unwrap();
    let config_path = ck_dir.join(vw_rl::checkpoint::CONFIG_FILE);
    let old: String = toml
        .lines()
        .filter(|l| !l.starts_with(key))
        .map(|l| format!("{l}\n"))
        .collect();
    assert_ne!(old, toml, "the config names {key}");
    std::fs::write(&config_path, old).unwrap();
    old_manifest
}

/// Checkpoints written before `ppo.prior_input` (manifest version 1, no such key in the
/// config) load with the input off, so the previously bundled policies still drive; an
/// unknown version is refused by name.
#[test]
fn version_1_checkpoints_load_without_the_prior_input() {
    let dir = tempfile::tempdir().unwrap();
    let mut config = tiny(3);
    config.warm_start.samples = 0;
    config.ppo.prior_input = false;
    let t = Trainer::new(config, &assets(), dir.path()).unwrap();
    t.save().unwrap();
    let ck_dir = find_checkpoint(dir.path()).unwrap();
    let manifest_path = ck_dir.join(MANIFEST_FILE);
    let v1 = downgrade(&ck_dir, 1, "prior_input");

    let ck = load_checkpoint(&ck_dir, &Default::default()).unwrap();
    assert!(!ck.config.ppo.prior_input);
    let agent = Agent::load(&ck_dir, &assets()).unwrap();
    let mut env = RockCrawlEnv::new(EnvConfig::stage(1), &assets()).unwrap();
    let (obs, _) = env.reset(Some(3), ResetOptions::default()).unwrap();
    agent
        .act_batch(std::slice::from_ref(&obs), &mut agent.prior_bank(1))
        .unwrap();

    std::fs::write(
        &manifest_path,
        v1.replacen("\"version\": 1", "\"version\": 99", 1),
    )
    .unwrap();
    let err = load_checkpoint(&ck_dir, &Default::default()).unwrap_err();
    assert!(err.to_string().contains("version 99"), "{err}");
}

/// Checkpoints written before `ppo.speed_output` (manifest version 2, no such key) were
/// trained with the symmetric speed: they load as symmetric although the default is now
/// forward, as a run and as a policy, and drive with `a * scale`.
#[test]
fn version_2_checkpoints_load_with_the_symmetric_speed() {
    let dir = tempfile::tempdir().unwrap();
    let config = tiny_rl(4);
    assert_eq!(config.ppo.speed_output, vw_policy::SpeedOutput::Forward);
    let t = Trainer::new(config, &assets(), dir.path()).unwrap();
    t.save().unwrap();
    let ck_dir = find_checkpoint(dir.path()).unwrap();
    let mut env = RockCrawlEnv::new(EnvConfig::stage(1), &assets()).unwrap();
    let (obs, _) = env.reset(Some(4), ResetOptions::default()).unwrap();
    let act = |dir: &std::path::Path| {
        let agent = Agent::load(dir, &assets()).unwrap();
        agent
            .act_batch(std::slice::from_ref(&obs), &mut agent.prior_bank(1))
            .unwrap()[0]
    };
    let forward = act(&ck_dir);

    downgrade(&ck_dir, 2, "speed_output");

    let ck = load_checkpoint(&ck_dir, &Default::default()).unwrap();
    assert_eq!(
        ck.config.ppo.speed_output,
        vw_policy::SpeedOutput::Symmetric
    );
    let symmetric = act(&ck_dir);
    // The same network output a: forward gives (a + 1) / 2 * 0.6, symmetric a * 0.6.
    let a = symmetric[0] / 0.6;
    assert!(a.abs() < 1.0, "the untrained output is inside the box: {a}");
    assert!(
        (forward[0] - (a + 1.0) / 2.0 * 0.6).abs() < 1e-5,
        "{forward:?} {symmetric:?}"
    );
    assert_eq!(forward[1], symmetric[1]);
}

/// Each bundled policy loads under its own name (and not the other's) against the bundled
/// encoder and drives.
#[test]
fn bundled_policies_load_under_their_names_and_drive() {
    for learner in BUNDLED {
        let dir = learner.bundled_dir(&assets());
        let agent = Agent::load_as(&dir, &assets(), learner).unwrap();
        assert_eq!(agent.learner().unwrap(), learner);
        let a = twin_actions(&agent, 2, 5);
        assert_eq!(a[0], a[1]);
        assert!(
            a[0].iter()
                .all(|v| v.is_finite() && (-1.0..=1.0).contains(v))
        );
        let other = Learner::ALL.into_iter().find(|&l| l != learner).unwrap();
        assert!(Agent::load_as(&dir, &assets(), other).is_err());
    }
}

/// The labels pin their configs: `rl` is the paper's learner (no prior, no planner as
/// teacher), `rl_residual` the correction over the recovering optimistic planner; the
/// defaults are `rl`'s.
#[test]
fn learner_labels_pin_the_configs_they_load() {
    let rl = TrainConfig::for_learner(Learner::Rl);
    assert_eq!(rl, TrainConfig::default());
    assert_eq!(rl.ppo.action_prior, vw_policy::ActionPrior::None);
    assert_eq!(rl.warm_start.samples, 0);
    assert!(rl.experimental.is_off() && !rl.ppo.feeds_prior());
    assert_eq!(rl.learner().unwrap(), Learner::Rl);
    let residual = TrainConfig::for_learner(Learner::RlResidual);
    assert_eq!(
        residual.ppo.action_prior,
        vw_policy::ActionPrior::OptimisticRecovery
    );
    assert!(residual.ppo.feeds_prior() && residual.experimental.is_off());
    assert_eq!(residual.learner().unwrap(), Learner::RlResidual);
    // A run with no prior but a planner-cloned warm start is neither.
    let mut taught = rl.clone();
    taught.warm_start.samples = 64;
    assert!(taught.learner().is_err());
    // The bundled policies were trained with their label's config (the residual's
    // predates later fields, so its PPO table is compared field by field that matters).
    let bundled = |l: Learner| {
        TrainConfig::from_file(
            l.bundled_dir(&assets())
                .join(vw_rl::checkpoint::CONFIG_FILE),
        )
        .unwrap()
    };
    for learner in BUNDLED {
        let b = bundled(learner);
        let want = TrainConfig::for_learner(learner);
        assert_eq!(b.learner().unwrap(), learner);
        assert_eq!(
            (
                b.ppo.action_prior,
                b.ppo.feeds_prior(),
                b.warm_start.samples,
                b.ppo.speed_output,
                b.ppo.action_scale
            ),
            (
                want.ppo.action_prior,
                want.ppo.feeds_prior(),
                want.warm_start.samples,
                want.ppo.speed_output,
                want.ppo.action_scale
            ),
            "{learner}"
        );
    }
}

/// Training uses the paper's reward (a failure penalty of 600, not the
/// 1800 that taught PPO to trade off-map endings for timeouts), and a config saved with
/// the old penalty keeps it when read back.
#[test]
fn issue_6_training_reward_is_the_papers_and_old_configs_keep_theirs() {
    let c = TrainConfig::default();
    assert_eq!(c.env, EnvConfig::default());
    assert_eq!(c.env.reward.failure_penalty, 600.0);
    let old = TrainConfig::from_toml("[env.reward]\nfailure_penalty = 1800.0\n", "old").unwrap();
    assert_eq!(old.env.reward.failure_penalty, 1800.0);
    assert_eq!(old.env.reward.goal_bonus, c.env.reward.goal_bonus);
}
