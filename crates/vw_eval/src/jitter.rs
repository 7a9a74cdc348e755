//! Repeated runs of one task from slightly moved starts.
//!
//! On a rock course a task's outcome is chaotic: a 0.3 % change of cruise speed flips a
//! third of the stage-3 outcomes (docs/results). Running each task several times, each
//! from a start moved by no more than a real robot's placement error, turns its outcome
//! into a success probability, which a table of 25 tasks can estimate far better than a
//! single coin flip per task.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use vw_env::Task;

use crate::error::{EvalError, Result};

/// How far repeat `r > 0` of a task may move its start. Defaults: 1 cm and 1 deg, about
/// how well one places a real 1/10-scale crawler by hand.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StartJitter {
    /// Largest shift of the start in x and in y (m), drawn uniformly. Default 0.01.
    pub position_m: f32,
    /// Largest turn of the start heading (deg), drawn uniformly. Default 1.0.
    pub yaw_deg: f32,
}

impl Default for StartJitter {
    fn default() -> Self {
        Self {
            position_m: 0.01,
            yaw_deg: 1.0,
        }
    }
}

/// `POSITION_M,YAW_DEG`, e.g. `0.01,1`: the form the CLI's `--start-jitter` reads.
impl std::fmt::Display for StartJitter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{},{}", self.position_m, self.yaw_deg)
    }
}

impl StartJitter {
    /// Both bounds finite and non-negative.
    pub fn validate(&self) -> Result<()> {
        for (field, v) in [
            ("start_jitter.position_m", self.position_m),
            ("start_jitter.yaw_deg", self.yaw_deg),
        ] {
            vw_range::non_negative(field, v).map_err(|e| EvalError::InvalidConfig {
                field,
                reason: format!("{}, got {}", e.rule, e.value),
            })?;
        }
        Ok(())
    }

    /// The task of repeat `repeat` of the trial reset with `seed`: repeat 0 is the task
    /// itself, so one repeat is the paper's protocol; later repeats move its start by a
    /// draw seeded by `(seed, repeat)`, the same for every approach. The goal never moves.
    #[must_use]
    pub fn apply(&self, task: Task, seed: u64, repeat: usize) -> Task {
        if repeat == 0 {
            return task;
        }
        let mut rng =
            ChaCha8Rng::seed_from_u64(seed ^ (repeat as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15));
        let mut draw = |bound: f32| {
            if bound > 0.0 {
                rng.random_range(-bound..=bound)
            } else {
                0.0
            }
        };
        let mut start = task.start;
        start.x += draw(self.position_m);
        start.y += draw(self.position_m);
        start.yaw += draw(self.yaw_deg).to_radians();
        Task { start, ..task }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use vw_terrain::Pose2;

    fn task() -> Task {
        Task {
            start: Pose2 {
                x: -1.0,
                y: 0.2,
                yaw: 0.3,
            },
            goal: [1.0, -0.1],
        }
    }

    #[test]
    fn repeat_zero_is_the_task_and_later_repeats_stay_within_the_bounds() {
        let jitter = StartJitter::default();
        assert_eq!(jitter.apply(task(), 5, 0), task());
        let mut moved = 0;
        for r in 1..200 {
            let t = jitter.apply(task(), 5, r);
            assert_eq!(t.goal, task().goal);
            assert!((t.start.x - task().start.x).abs() <= 0.01 + 1e-6);
            assert!((t.start.y - task().start.y).abs() <= 0.01 + 1e-6);
            assert!((t.start.yaw - task().start.yaw).abs() <= 1f32.to_radians() + 1e-6);
            moved += usize::from(t != task());
            // Seeded: the same repeat of the same trial gives the same start.
            assert_eq!(t, jitter.apply(task(), 5, r));
        }
        assert_eq!(moved, 199);
        assert_ne!(jitter.apply(task(), 5, 1), jitter.apply(task(), 6, 1));
    }

    #[test]
    fn zero_bounds_leave_the_start_alone_and_bad_bounds_are_errors() {
        let none = StartJitter {
            position_m: 0.0,
            yaw_deg: 0.0,
        };
        assert_eq!(none.apply(task(), 5, 3), task());
        for bad in [f32::NAN, -0.1, f32::INFINITY] {
            let j = StartJitter {
                position_m: bad,
                ..StartJitter::default()
            };
            assert!(j.validate().is_err(), "{bad}");
        }
        assert!(StartJitter::default().validate().is_ok());
        // The CLI's `--start-jitter` default is this text.
        assert_eq!(StartJitter::default().to_string(), "0.01,1");
    }
}
