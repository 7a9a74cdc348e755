//! Stuck recovery: back out and try a different line when the vehicle stops moving.
//!
//! Not one of the paper's baselines. On the stage 3-4 courses most failed episodes are not
//! rollovers but a vehicle wedged against a rock for the rest of the 15 s (41 of the 43
//! timed-out episodes of the optimistic planner on 100 stage-4 tasks moved less than 1 cm
//! in their last 5 s). A real crawler's driver backs out and turns; this wrapper does that for any
//! driver, and serves as the learned agent's action prior.

use serde::{Deserialize, Serialize};
use vw_env::{Action, Observation, Policy, PolicyError};

/// When the vehicle counts as stuck, and how it backs out.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RecoveryConfig {
    /// Speed (m/s, absolute) below which the vehicle counts as stopped. Default 0.03.
    pub stopped_speed: f32,
    /// Seconds stopped before a recovery starts. Default 1.0 (a climb that stalls for
    /// less usually goes on by itself).
    pub stuck_time_s: f32,
    /// Seconds after the episode start during which a stop is not a stall (the vehicle
    /// starts at rest). Default 1.0.
    pub grace_s: f32,
    /// Seconds of reversing. Default 1.0.
    pub reverse_time_s: f32,
    /// Normalised reverse speed in `(0, 1]` (1 is the vehicle's top reverse speed).
    /// Default 0.3.
    pub reverse_speed: f32,
    /// Seconds of driving forward at full lock after reversing, before the inner driver
    /// takes over again. Default 0.8.
    pub turn_time_s: f32,
    /// Normalised forward speed while turning away. Default 0.3.
    pub turn_speed: f32,
    /// Control period (s) the times are counted in. Default 0.1 (the environment's).
    pub control_dt_s: f32,
}

impl Default for RecoveryConfig {
    fn default() -> Self {
        Self {
            stopped_speed: 0.03,
            stuck_time_s: 1.0,
            grace_s: 1.0,
            reverse_time_s: 1.0,
            reverse_speed: 0.3,
            turn_time_s: 0.8,
            turn_speed: 0.3,
            control_dt_s: 0.1,
        }
    }
}

impl RecoveryConfig {
    fn steps(&self, seconds: f32) -> u32 {
        (seconds / self.control_dt_s).round().max(0.0) as u32
    }
}

/// What the wrapper is doing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RecoveryPhase {
    /// The inner driver drives.
    Driving,
    /// Backing out, for this many more control steps.
    Reversing(u32),
    /// Driving forward at full lock, away from the old line, for this many more steps.
    Turning(u32),
}

/// Wraps a driver with [`RecoveryConfig`]'s back-out-and-turn manoeuvre. Successive
/// recoveries in one episode alternate the turning side.
#[derive(Debug, Clone)]
pub struct Recovering<P> {
    inner: P,
    config: RecoveryConfig,
    name: String,
    steps: u32,
    stopped_steps: u32,
    recoveries: u32,
    phase: RecoveryPhase,
}

impl<P: Policy> Recovering<P> {
    /// `inner` with recovery; named `<inner>_recovery` in reports.
    pub fn new(inner: P, config: RecoveryConfig) -> Self {
        let name = format!("{}_recovery", inner.name());
        Self {
            inner,
            config,
            name,
            steps: 0,
            stopped_steps: 0,
            recoveries: 0,
            phase: RecoveryPhase::Driving,
        }
    }

    /// The current phase.
    pub fn phase(&self) -> RecoveryPhase {
        self.phase
    }

    /// Recoveries started in this episode.
    pub fn recoveries(&self) -> u32 {
        self.recoveries
    }

    fn turn_side(&self) -> f32 {
        if self.recoveries % 2 == 1 { 1.0 } else { -1.0 }
    }
}

impl<P: Policy> Policy for Recovering<P> {
    fn name(&self) -> &str {
        &self.name
    }

    fn reset(&mut self) {
        self.inner.reset();
        self.steps = 0;
        self.stopped_steps = 0;
        self.recoveries = 0;
        self.phase = RecoveryPhase::Driving;
    }

    /// Fails when the inner driver does (its error is passed on unchanged).
    fn act(&mut self, obs: &Observation) -> Result<Action, PolicyError> {
        self.steps += 1;
        let c = self.config;
        // The inner driver sees every observation, so that any memory it has stays current.
        let driven = self.inner.act(obs)?;
        match self.phase {
            RecoveryPhase::Reversing(left) => {
                self.phase = if left > 1 {
                    RecoveryPhase::Reversing(left - 1)
                } else {
                    RecoveryPhase::Turning(c.steps(c.turn_time_s))
                };
                // Reversing with the wheels turned to the side opposite the coming turn
                // swings the nose toward it.
                return Ok([-c.reverse_speed, -self.turn_side()]);
            }
            RecoveryPhase::Turning(left) => {
                self.phase = if left > 1 {
                    RecoveryPhase::Turning(left - 1)
                } else {
                    RecoveryPhase::Driving
                };
                return Ok([c.turn_speed, self.turn_side()]);
            }
            RecoveryPhase::Driving => {}
        }
        let stopped = obs.speed.abs() < c.stopped_speed;
        if self.steps > c.steps(c.grace_s) && stopped {
            self.stopped_steps += 1;
        } else {
            self.stopped_steps = 0;
        }
        if self.stopped_steps >= c.steps(c.stuck_time_s).max(1) {
            self.stopped_steps = 0;
            self.recoveries += 1;
            let reverse = c.steps(c.reverse_time_s);
            if reverse > 0 {
                self.phase = RecoveryPhase::Reversing(reverse - 1);
                return Ok([-c.reverse_speed, -self.turn_side()]);
            }
            self.phase = RecoveryPhase::Turning(c.steps(c.turn_time_s));
        }
        Ok(driven)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::OptimisticPlanner;

    fn obs(speed: f32) -> Observation {
        Observation {
            heading_error: 0.0,
            speed,
            roll: 0.0,
            pitch: 0.0,
            crop: vec![],
        }
    }

    #[test]
    fn drives_like_the_inner_driver_while_moving() {
        let mut r = Recovering::new(OptimisticPlanner::default(), RecoveryConfig::default());
        assert_eq!(r.name(), "optimistic_recovery");
        for _ in 0..100 {
            assert_eq!(r.act(&obs(0.5)).unwrap(), [0.3, 0.0]);
        }
        assert_eq!(r.recoveries(), 0);
    }

    #[test]
    fn a_start_at_rest_is_not_a_stall() {
        let mut r = Recovering::new(OptimisticPlanner::default(), RecoveryConfig::default());
        for _ in 0..10 {
            assert_eq!(r.act(&obs(0.0)).unwrap(), [0.3, 0.0]);
        }
        assert_eq!(r.phase(), RecoveryPhase::Driving);
    }

    #[test]
    fn backs_out_then_turns_after_a_stall_and_alternates_sides() {
        let c = RecoveryConfig::default();
        let mut r = Recovering::new(OptimisticPlanner::default(), c);
        for _ in 0..10 {
            r.act(&obs(0.5)).unwrap();
        }
        // 10 stopped steps (1 s) pass as a stall being climbed; the 10th starts recovery.
        for _ in 0..9 {
            assert_eq!(r.act(&obs(0.0)).unwrap(), [0.3, 0.0]);
        }
        let first = r.act(&obs(0.0)).unwrap();
        assert_eq!(first, [-0.3, -1.0], "reverse, wheels opposite the turn");
        for _ in 1..10 {
            assert_eq!(r.act(&obs(-0.2)).unwrap(), [-0.3, -1.0]);
        }
        for _ in 0..8 {
            assert_eq!(r.act(&obs(0.2)).unwrap(), [0.3, 1.0], "turn left first");
        }
        assert_eq!(r.phase(), RecoveryPhase::Driving);
        assert_eq!(r.act(&obs(0.2)).unwrap(), [0.3, 0.0]);
        for _ in 0..9 {
            r.act(&obs(0.0)).unwrap();
        }
        assert_eq!(
            r.act(&obs(0.0)).unwrap(),
            [-0.3, 1.0],
            "the second recovery turns right"
        );
        assert_eq!(r.recoveries(), 2);
        r.reset();
        assert_eq!((r.recoveries(), r.phase()), (0, RecoveryPhase::Driving));
    }
}
