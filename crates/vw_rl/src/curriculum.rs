//! The difficulty curriculum as a small state machine: which terrain weight `w` each
//! environment drives on, and when to move.

use std::collections::VecDeque;

use serde::{Deserialize, Serialize};

use crate::config::CurriculumConfig;
use crate::experimental::AdaptiveCurriculum;

/// Terrain weights are compared and cached at this resolution.
pub fn weight_key(w: f32) -> i32 {
    (w * 1000.0).round() as i32
}

/// Where the curriculum is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CurriculumState {
    config: CurriculumConfig,
    /// The adaptive curriculum's parameters; `None`: the paper's threshold stages.
    #[serde(default)]
    adaptive: Option<AdaptiveCurriculum>,
    /// Stage weights (the paper's `w_k`), easiest first.
    stage_weights: Vec<f32>,
    /// Threshold mode: current stage, 1-based.
    stage: usize,
    /// Adaptive mode: current weight.
    weight: f32,
    /// Outcomes of the latest episodes driven at the current level (true = goal).
    recent: VecDeque<bool>,
    /// Level changes so far (part of the environments' reset seeds).
    changes: usize,
    /// Iterations spent at the current level.
    #[serde(default)]
    iterations_at_level: usize,
}

impl CurriculumState {
    /// The start: stage 1, or the adaptive curriculum's `start`.
    pub fn new(
        config: CurriculumConfig,
        adaptive: Option<AdaptiveCurriculum>,
        stage_weights: Vec<f32>,
    ) -> Self {
        let weight = adaptive.map_or(stage_weights.first().copied().unwrap_or_default(), |a| {
            a.start
        });
        Self {
            config,
            adaptive,
            stage_weights,
            stage: 1,
            weight,
            recent: VecDeque::new(),
            changes: 0,
            iterations_at_level: 0,
        }
    }

    /// The weight of the current level.
    pub fn weight(&self) -> f32 {
        match self.adaptive {
            None => self.stage_weights[self.stage - 1],
            Some(_) => self.weight,
        }
    }

    /// The current stage (threshold mode), or the hardest stage whose weight the adaptive
    /// level has reached (at least 1).
    pub fn stage(&self) -> usize {
        match self.adaptive {
            None => self.stage,
            Some(_) => self
                .stage_weights
                .iter()
                .take_while(|&&w| weight_key(w) <= weight_key(self.weight))
                .count()
                .max(1),
        }
    }

    /// Level changes so far.
    pub fn changes(&self) -> usize {
        self.changes
    }

    /// Success rate over the recent window at the current level, if any episode ended.
    pub fn success_rate(&self) -> Option<f32> {
        (!self.recent.is_empty())
            .then(|| self.recent.iter().filter(|&&s| s).count() as f32 / self.recent.len() as f32)
    }

    /// Records an episode that ended on terrain weight `w`; only the current level's count.
    pub fn record(&mut self, w: f32, success: bool) {
        if weight_key(w) != weight_key(self.weight()) {
            return;
        }
        self.recent.push_back(success);
        while self.recent.len() > self.config.window {
            self.recent.pop_front();
        }
    }

    /// Called once per iteration: moves the level if the full window calls for it (or,
    /// in threshold mode, the stage's share of the `total_iterations` is used up);
    /// returns whether it moved.
    pub fn update(&mut self, total_iterations: usize) -> bool {
        self.iterations_at_level += 1;
        let out_of_time = self.adaptive.is_none()
            && self.stage < self.stage_weights.len()
            && self
                .config
                .max_stage_fraction
                .is_some_and(|f| self.iterations_at_level as f32 >= f * total_iterations as f32);
        if out_of_time {
            self.stage += 1;
            self.recent.clear();
            self.changes += 1;
            self.iterations_at_level = 0;
            return true;
        }
        if self.recent.len() < self.config.window {
            return false;
        }
        let rate = self.success_rate().unwrap_or(0.0);
        let moved = match self.adaptive {
            None => {
                let last = self.stage_weights.len();
                if self.stage < last && rate >= self.config.thresholds[self.stage - 1] {
                    self.stage += 1;
                    true
                } else {
                    false
                }
            }
            Some(a) => {
                let lo = self.stage_weights.first().copied().unwrap_or(0.0);
                let hi = self.stage_weights.last().copied().unwrap_or(1.0);
                let next = if rate > a.raise_above {
                    (self.weight + a.step).min(hi)
                } else if rate < a.lower_below {
                    (self.weight - a.step).max(lo)
                } else {
                    self.weight
                };
                // Snap to the 1e-3 grid so stage weights are hit exactly.
                let next = weight_key(next) as f32 / 1000.0;
                let moved = weight_key(next) != weight_key(self.weight);
                self.weight = next;
                moved
            }
        };
        if moved {
            self.recent.clear();
            self.changes += 1;
            self.iterations_at_level = 0;
        }
        moved
    }

    /// Terrain weight of each of `num_envs` environments: most at the current level, the
    /// last `replay_fraction` spread evenly over the easier stages, so the assignment only
    /// changes with the level.
    pub fn env_weights(&self, num_envs: usize) -> Vec<f32> {
        let current = self.weight();
        let easier: Vec<f32> = self
            .stage_weights
            .iter()
            .copied()
            .filter(|&w| weight_key(w) < weight_key(current))
            .collect();
        let replay = if easier.is_empty() {
            0
        } else {
            ((num_envs as f32 * self.config.replay_fraction).round() as usize).min(num_envs - 1)
        };
        (0..num_envs)
            .map(|i| {
                if i < num_envs - replay {
                    current
                } else {
                    easier[(i - (num_envs - replay)) % easier.len()]
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg() -> CurriculumConfig {
        CurriculumConfig {
            window: 4,
            thresholds: vec![0.75, 0.75, 0.5],
            max_stage_fraction: None,
            replay_fraction: 0.25,
        }
    }

    const W: [f32; 4] = [0.25, 0.5, 0.75, 1.0];

    #[test]
    fn threshold_mode_promotes_only_on_a_full_window_at_the_current_stage() {
        let mut c = CurriculumState::new(cfg(), None, W.to_vec());
        for _ in 0..3 {
            c.record(0.25, true);
        }
        // Episodes on other levels do not count.
        c.record(0.5, true);
        assert!(!c.update(1000), "3 episodes do not fill a window of 4");
        c.record(0.25, false);
        // 3 of 4 = 0.75 >= 0.75.
        assert!(c.update(1000));
        assert_eq!((c.stage(), c.weight()), (2, 0.5));
        assert_eq!(
            c.success_rate(),
            None,
            "the window restarts at the new stage"
        );
        for _ in 0..4 {
            c.record(0.5, false);
        }
        assert!(!c.update(1000));
        assert_eq!(c.stage(), 2);
    }

    #[test]
    fn threshold_mode_stays_at_the_last_stage_and_replays_earlier_ones() {
        let mut c = CurriculumState::new(cfg(), None, W.to_vec());
        assert_eq!(
            c.env_weights(8),
            vec![0.25; 8],
            "nothing easier than stage 1"
        );
        for stage in 1..=4 {
            for _ in 0..4 {
                c.record(c.weight(), true);
            }
            assert_eq!(c.update(1000), stage < 4);
        }
        assert_eq!(c.stage(), 4);
        assert_eq!(
            c.env_weights(8),
            vec![1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 0.25, 0.5]
        );
    }

    #[test]
    fn threshold_mode_promotes_when_the_stage_budget_is_spent() {
        let mut c = CurriculumState::new(
            CurriculumConfig {
                max_stage_fraction: Some(0.2),
                ..cfg()
            },
            None,
            W.to_vec(),
        );
        // 20 % of 10 iterations: promoted on the second update even with no success.
        c.record(0.25, false);
        assert!(!c.update(10));
        assert!(c.update(10));
        assert_eq!(c.stage(), 2);
        for _ in 0..6 {
            c.update(10);
        }
        assert_eq!(c.stage(), 4, "and never past the last stage");
    }

    #[test]
    fn adaptive_mode_moves_the_weight_both_ways() {
        let mut c = CurriculumState::new(cfg(), Some(AdaptiveCurriculum::default()), W.to_vec());
        for _ in 0..4 {
            c.record(0.25, true);
        }
        assert!(c.update(1000));
        assert_eq!(weight_key(c.weight()), 300);
        for _ in 0..4 {
            c.record(0.3, false);
        }
        assert!(c.update(1000));
        assert_eq!(weight_key(c.weight()), 250);
        // Never below the first stage.
        for _ in 0..4 {
            c.record(0.25, false);
        }
        assert!(!c.update(1000));
        assert_eq!(weight_key(c.weight()), 250);
        // A middling rate holds.
        for s in [true, true, false, true] {
            c.record(0.25, s);
        }
        assert!(!c.update(1000));
        // Climbing all the way reaches stage 4 exactly.
        for _ in 0..40 {
            for _ in 0..4 {
                c.record(c.weight(), true);
            }
            c.update(1000);
        }
        assert_eq!((weight_key(c.weight()), c.stage()), (1000, 4));
    }
}
