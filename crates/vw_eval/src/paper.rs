//! The paper's Table I, for side-by-side reports.

use serde::Serialize;

/// One cell of the paper's Table I.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PaperCell {
    /// Successful trials out of 25.
    pub successes: u32,
    /// Mean traversal time of the successful trials (s).
    pub mean_time_s: f32,
    /// Mean |roll| (deg).
    pub mean_abs_roll_deg: f32,
    /// Mean |pitch| (deg).
    pub mean_abs_pitch_deg: f32,
}

const fn cell(successes: u32, t: f32, roll: f32, pitch: f32) -> PaperCell {
    PaperCell {
        successes,
        mean_time_s: t,
        mean_abs_roll_deg: roll,
        mean_abs_pitch_deg: pitch,
    }
}

/// Table I of the paper: `(approach, [stage 1..4])`, 25 trials per stage.
pub const PAPER_TABLE: [(&str, [PaperCell; 4]); 3] = [
    (
        "rl",
        [
            cell(25, 5.75, 1.19, 1.26),
            cell(25, 5.23, 2.59, 2.30),
            cell(20, 5.35, 3.55, 2.23),
            cell(15, 6.21, 5.58, 3.82),
        ],
    ),
    (
        "optimistic",
        [
            cell(25, 4.65, 1.36, 1.50),
            cell(25, 4.82, 2.63, 2.00),
            cell(17, 5.46, 4.32, 2.97),
            cell(10, 5.68, 7.11, 4.11),
        ],
    ),
    (
        "naive",
        [
            cell(25, 5.39, 1.31, 1.37),
            cell(25, 5.18, 2.80, 1.99),
            cell(20, 6.20, 4.90, 2.76),
            cell(12, 6.73, 5.67, 4.07),
        ],
    ),
];

/// The paper's best mean episode reward of the RL agent per stage (Table I's last row).
pub const PAPER_BEST_REWARD: [f32; 4] = [2860.9, 2415.4, 1393.3, 739.5];

/// The paper's cell for `approach` at 1-based `stage`, if it reported one.
pub fn paper_cell(approach: &str, stage: usize) -> Option<PaperCell> {
    let row = PAPER_TABLE.iter().find(|(name, _)| *name == approach)?;
    stage.checked_sub(1).and_then(|i| row.1.get(i)).copied()
}
