//! The paper's evaluation (section 4, Table I): for each stage, the same seeded trials
//! for every approach; successes, traversal time, mean |roll| / |pitch|; reports in
//! Markdown, CSV and JSON beside the paper's numbers; trajectory plots over the terrain.

mod approach;
mod common;
mod error;
mod evaluate;
mod jitter;
mod paper;
mod report;
mod terrain_set;
mod trial;

pub use approach::{LearnedPolicyFactory, Naive, Optimistic, OptimisticRecovery, PolicyFactory};
pub use common::{CommonSuccesses, CommonTilt, PairedDifference, TiltDifference, common_successes};
pub use error::{EvalError, Result};
pub use evaluate::{
    ApproachResult, EvalConfig, EvalReport, ExpectedSuccesses, StageResult, TrialKey,
    TrialRecorder, TrialRecording, evaluate, evaluate_recorded,
};
pub use jitter::StartJitter;
pub use paper::{PAPER_BEST_REWARD, PAPER_TABLE, PaperCell, paper_cell};
pub use report::{ReportFiles, csv, markdown, write_report};
pub use terrain_set::{
    TaskLengths, TerrainCase, TerrainResult, evaluate_terrains, terrain_summary_csv,
    terrain_summary_markdown, write_terrain_reports,
};
pub use trial::{TrialObserver, TrialResult, run_observed, run_repeat, run_trial};
