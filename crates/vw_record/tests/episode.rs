//! An evaluated trial recorded: one frame per control step whose chassis is the trial's
//! own path, crops the size the policy sees, reward terms that sum to the reward; the
//! episode file round-trips exactly and bad files are clear errors.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::Path;

use vw_env::{EnvConfig, RockCrawlEnv};
use vw_eval::{Optimistic, PolicyFactory, StartJitter, TrialKey, run_observed};
use vw_record::{
    BODY_NAMES, EpisodeRecord, EpisodeRecorder, read_episode, replay_gif, trial_meta, write_episode,
};

fn assets() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets")
}

/// Trial 3 of stage 1 with the optimistic planner, recorded.
fn recorded() -> (EpisodeRecord, vw_eval::TrialResult) {
    let cfg = EnvConfig {
        stage: 1,
        ..EnvConfig::default()
    };
    let terrain = cfg.build_terrain(&assets()).unwrap();
    let mut env = RockCrawlEnv::with_terrain(cfg, &terrain).unwrap();
    let key = TrialKey {
        approach: "optimistic".into(),
        stage: 1,
        index: 3,
        repeat: 0,
        seed: 77,
    };
    let mut recorder = EpisodeRecorder::new(trial_meta(&key), terrain);
    let mut policy = Optimistic::default().make();
    let result = run_observed(
        &mut env,
        policy.as_mut(),
        3,
        77,
        0,
        &StartJitter::default(),
        Some(&mut recorder),
    )
    .unwrap();
    (recorder.finish(&result).unwrap(), result)
}

#[test]
fn a_recorded_trial_is_the_trial() {
    let (record, result) = recorded();
    assert_eq!(record.frames.len(), result.path.len());
    assert_eq!(record.steps.len() + 1, record.frames.len());
    for (frame, &(x, y)) in record.frames.iter().zip(&result.path) {
        assert_eq!(frame.bodies.len(), BODY_NAMES.len());
        assert!((frame.bodies[0][0] - x).abs() <= 1e-5 && (frame.bodies[0][1] - y).abs() <= 1e-5);
        assert_eq!(frame.crop.len(), 64 * 64);
    }
    // Wheels sit about half a wheelbase from the chassis centre, not at it.
    let f = &record.frames[0];
    let d = (f.bodies[5][0] - f.bodies[0][0]).hypot(f.bodies[5][1] - f.bodies[0][1]);
    assert!(
        d > 0.1 && d < 0.3,
        "front-left wheel {d} m from the chassis"
    );
    let progress = record
        .term_names
        .iter()
        .position(|n| n == "progress")
        .unwrap();
    for s in &record.steps {
        assert!((s.terms.iter().sum::<f32>() - s.reward).abs() < 1e-3);
        assert!(s.terms[progress].is_finite());
    }
    let total: f32 = record.steps.iter().map(|s| s.reward).sum();
    assert!((total - result.episode_return).abs() < 1e-2);
    assert_eq!(record.meta.success, result.success);
    assert!(!record.meta.termination.is_empty());
}

#[test]
fn episode_files_round_trip_and_bad_ones_are_errors() {
    let (record, _) = recorded();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.vwep");
    write_episode(&record, &path).unwrap();
    let file = read_episode(&path).unwrap();
    let (spec, bodies) = file.array("bodies").unwrap();
    assert_eq!(spec.shape, vec![record.frames.len(), 9, 7]);
    assert_eq!(bodies[7 * 9], record.frames[1].bodies[0][0]);
    let (_, crops) = file.array("crops").unwrap();
    assert_eq!(crops[..64 * 64], record.frames[0].crop[..]);
    assert_eq!(file.header["termination"], record.meta.termination.as_str());
    assert_eq!(file.header["grid"]["nx"], record.terrain.nx());

    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&path, &bytes[..bytes.len() - 3]).unwrap();
    let err = read_episode(&path).unwrap_err().to_string();
    assert!(err.contains("runs past the end"), "{err}");
    std::fs::write(&path, b"PNG....").unwrap();
    let err = read_episode(&path).unwrap_err().to_string();
    assert!(err.contains("magic"), "{err}");

    let mut broken = record.clone();
    broken.frames.pop();
    let err = write_episode(&broken, &path).unwrap_err().to_string();
    assert!(err.contains("frames for"), "{err}");
}

#[test]
fn the_gif_replay_has_one_frame_per_stride() {
    let (record, _) = recorded();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("t.gif");
    replay_gif(&record, 10, &path).unwrap();
    let file = std::io::BufReader::new(std::fs::File::open(&path).unwrap());
    let decoder = image::codecs::gif::GifDecoder::new(file).unwrap();
    let frames = image::AnimationDecoder::into_frames(decoder).count();
    // Steps 0, 10, 20, ... and the last one.
    let expected = (record.frames.len() - 1).div_ceil(10) + 1;
    assert_eq!(frames, expected);
}
