//! Recording the trials of an evaluation: one episode file per trial.

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use vw_env::{Action, Observation, ResetInfo, RockCrawlEnv, Step};
use vw_eval::{TrialKey, TrialObserver, TrialRecorder, TrialRecording, TrialResult};
use vw_terrain::Heightmap;

use crate::convert::StreamConverter;
use crate::episode::{EpisodeMeta, EpisodeRecorder, VehicleShape};
use crate::episode_file::write_episode;
use crate::error::{RecordError, Result};

/// Records every trial that `filter` accepts into `dir` as
/// `stage<k>_<approach>_<index>[_r<repeat>].vwep`, each handed as it is written to a
/// converter (if any) that makes the `.rrd` beside it.
pub struct EvalRecorder {
    dir: PathBuf,
    filter: Box<dyn Fn(&TrialKey) -> bool + Sync>,
    written: Mutex<Vec<PathBuf>>,
    converter: Option<Mutex<StreamConverter>>,
}

impl std::fmt::Debug for EvalRecorder {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("EvalRecorder")
            .field("dir", &self.dir)
            .finish()
    }
}

impl EvalRecorder {
    /// Records the trials `filter` accepts into `dir` (which must exist).
    pub fn new(dir: &Path, filter: impl Fn(&TrialKey) -> bool + Sync + 'static) -> Self {
        Self {
            dir: dir.to_path_buf(),
            filter: Box::new(filter),
            written: Mutex::new(Vec::new()),
            converter: None,
        }
    }

    /// Also converts each episode file to `.rrd` while the evaluation runs.
    pub fn with_converter(mut self, converter: StreamConverter) -> Self {
        self.converter = Some(Mutex::new(converter));
        self
    }

    /// Waits for the converter (if any), removes the episode files it converted, and
    /// returns the recordings (`.rrd`), or the episode files without a converter.
    pub fn finish(self) -> Result<Vec<PathBuf>> {
        let written = self.written();
        let Some(converter) = self.converter else {
            return Ok(written);
        };
        converter
            .into_inner()
            .map_err(|_| RecordError::Converter("converter lock poisoned".into()))?
            .finish()?;
        let mut rrds = Vec::with_capacity(written.len());
        for episode in written {
            std::fs::remove_file(&episode).map_err(crate::error::io_err(&episode))?;
            rrds.push(episode.with_extension("rrd"));
        }
        Ok(rrds)
    }

    /// The episode files written so far, sorted.
    pub fn written(&self) -> Vec<PathBuf> {
        let mut out = self.written.lock().map(|w| w.clone()).unwrap_or_default();
        out.sort();
        out
    }
}

/// The file stem of a trial's recording.
pub fn trial_stem(key: &TrialKey) -> String {
    let mut stem = format!("stage{}_{}_{:02}", key.stage, key.approach, key.index);
    if key.repeat > 0 {
        stem.push_str(&format!("_r{}", key.repeat));
    }
    stem
}

struct Recording<'a> {
    recorder: EpisodeRecorder,
    path: PathBuf,
    written: &'a Mutex<Vec<PathBuf>>,
    converter: Option<&'a Mutex<StreamConverter>>,
}

impl TrialObserver for Recording<'_> {
    fn reset(&mut self, env: &RockCrawlEnv, obs: &Observation, info: &ResetInfo) {
        self.recorder.reset(env, obs, info);
    }

    fn step(&mut self, env: &RockCrawlEnv, action: Action, step: &Step) {
        self.recorder.step(env, action, step);
    }
}

impl TrialRecording for Recording<'_> {
    fn finish(
        self: Box<Self>,
        result: &TrialResult,
    ) -> std::result::Result<(), Box<dyn std::error::Error + Send + Sync>> {
        let record = self.recorder.finish(result)?;
        write_episode(&record, &self.path)?;
        if let Some(c) = self.converter {
            let mut c = c
                .lock()
                .map_err(|_| RecordError::Converter("converter lock poisoned".into()))?;
            c.send(&self.path, &self.path.with_extension("rrd"))?;
        }
        if let Ok(mut w) = self.written.lock() {
            w.push(self.path);
        }
        Ok(())
    }
}

/// The metadata of a trial before it runs (the outcome is filled in at the end).
pub fn trial_meta(key: &TrialKey) -> EpisodeMeta {
    EpisodeMeta {
        source: "eval".into(),
        approach: key.approach.clone(),
        stage: key.stage,
        index: key.index,
        repeat: key.repeat,
        seed: key.seed,
        start: [0.0; 3],
        goal: None,
        goal_radius: 0.0,
        control_dt: 0.0,
        success: false,
        termination: String::new(),
        episode_return: 0.0,
        vehicle: VehicleShape {
            chassis_half_extents: [0.0; 3],
            wheel_radius: 0.0,
            wheel_width: 0.0,
        },
    }
}

impl TrialRecorder for EvalRecorder {
    fn start(&self, key: &TrialKey, terrain: &Heightmap) -> Option<Box<dyn TrialRecording + '_>> {
        if !(self.filter)(key) {
            return None;
        }
        Some(Box::new(Recording {
            recorder: EpisodeRecorder::new(trial_meta(key), terrain.clone()),
            path: self.dir.join(format!("{}.vwep", trial_stem(key))),
            written: &self.written,
            converter: self.converter.as_ref(),
        }))
    }
}
