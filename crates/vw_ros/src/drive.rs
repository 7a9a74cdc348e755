//! The node's decision at each tick, free of ROS: drive with the policy's action, or stop
//! and say why (stale or missing inputs, goal reached, input the policy cannot use).

use std::fmt;

use vw_env::Policy;

use crate::command::{SpeedRange, to_cmd_vel};
use crate::gridmap::GridMapLayer;
use crate::observe::{Observer, VehicleState};

/// Limits of the drive node. Times are ROS time (simulated with `use_sim_time`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriveConfig {
    /// Oldest elevation map (s, by its header stamp) the node drives on. Default 0.6:
    /// three periods of elevation_mapping_cupy's ~5 Hz.
    pub max_map_age_s: f64,
    /// Oldest odometry (s) the node drives on. Default 0.2 (the V4W publishes at 50 Hz).
    pub max_odom_age_s: f64,
    /// Distance to the goal (m) at which the node stops. Default 0.3, the training
    /// task's success radius.
    pub goal_radius_m: f64,
}

impl Default for DriveConfig {
    fn default() -> Self {
        Self {
            max_map_age_s: 0.6,
            max_odom_age_s: 0.2,
            goal_radius_m: 0.3,
        }
    }
}

/// A value and the ROS time (s) it describes.
#[derive(Debug, Clone, PartialEq)]
pub struct Stamped<T> {
    /// Header stamp (s).
    pub stamp: f64,
    /// The value.
    pub value: T,
}

/// Why the node commands zero.
#[derive(Debug, Clone, PartialEq)]
pub enum StopReason {
    /// No map, odometry or goal received yet.
    Waiting(&'static str),
    /// An input is older than its limit.
    Stale {
        /// Which input.
        input: &'static str,
        /// Its age (s).
        age: f64,
        /// The limit (s).
        limit: f64,
    },
    /// Within the goal radius.
    GoalReached {
        /// Distance left (m).
        distance: f64,
    },
    /// The input could not be used, or the policy failed.
    Unusable(String),
}

impl fmt::Display for StopReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Waiting(what) => write!(f, "no {what} received yet"),
            Self::Stale { input, age, limit } => {
                write!(f, "the {input} is {age:.2} s old (limit {limit:.2} s)")
            }
            Self::GoalReached { distance } => write!(f, "goal reached ({distance:.2} m away)"),
            Self::Unusable(why) => write!(f, "{why}"),
        }
    }
}

/// What to publish on `cmd_vel`.
#[derive(Debug, Clone, PartialEq)]
pub enum Decision {
    /// `linear.x` (m/s) and `angular.z` (normalised steering).
    Drive([f64; 2]),
    /// Zero, and why.
    Stop(StopReason),
}

impl Decision {
    /// `[linear.x, angular.z]` to publish.
    pub fn cmd_vel(&self) -> [f64; 2] {
        match self {
            Self::Drive(c) => *c,
            Self::Stop(_) => [0.0, 0.0],
        }
    }
}

/// The policy with its inputs' rules.
pub struct Driver {
    policy: Box<dyn Policy>,
    observer: Observer,
    config: DriveConfig,
    range: SpeedRange,
    goal: Option<[f64; 2]>,
}

impl fmt::Debug for Driver {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Driver")
            .field("policy", &self.policy.name())
            .field("config", &self.config)
            .field("goal", &self.goal)
            .finish_non_exhaustive()
    }
}

impl Driver {
    /// A driver of `policy` over maps resampled by `observer`.
    pub fn new(
        policy: Box<dyn Policy>,
        observer: Observer,
        config: DriveConfig,
        range: SpeedRange,
    ) -> Self {
        Self {
            policy,
            observer,
            config,
            range,
            goal: None,
        }
    }

    /// The policy's report name.
    pub fn policy_name(&self) -> &str {
        self.policy.name()
    }

    /// The decision at ROS time `now`. A new goal starts a new episode of the policy.
    pub fn decide(
        &mut self,
        now: f64,
        map: Option<&Stamped<GridMapLayer>>,
        odom: Option<&Stamped<VehicleState>>,
        goal: Option<[f64; 2]>,
    ) -> Decision {
        let Some(goal) = goal else {
            return Decision::Stop(StopReason::Waiting("goal"));
        };
        if self.goal != Some(goal) {
            self.goal = Some(goal);
            self.policy.reset();
        }
        let Some(odom) = odom else {
            return Decision::Stop(StopReason::Waiting("odometry"));
        };
        let Some(map) = map else {
            return Decision::Stop(StopReason::Waiting("elevation map"));
        };
        for (input, stamp, limit) in [
            ("odometry", odom.stamp, self.config.max_odom_age_s),
            ("elevation map", map.stamp, self.config.max_map_age_s),
        ] {
            let age = now - stamp;
            // A NaN age (a non-finite stamp) is stale too.
            if age.is_nan() || age > limit {
                return Decision::Stop(StopReason::Stale { input, age, limit });
            }
        }
        let s = &odom.value;
        let distance = (goal[0] - s.position[0]).hypot(goal[1] - s.position[1]);
        if distance <= self.config.goal_radius_m {
            return Decision::Stop(StopReason::GoalReached { distance });
        }
        let obs = match map
            .value
            .decode()
            .and_then(|cells| self.observer.observe(cells, s, goal))
        {
            Ok(o) => o,
            Err(e) => return Decision::Stop(StopReason::Unusable(e.to_string())),
        };
        match self.policy.act(&obs) {
            Ok(a) => Decision::Drive(to_cmd_vel(a, self.range)),
            Err(e) => Decision::Stop(StopReason::Unusable(format!(
                "the policy failed: {}",
                e.chain()
            ))),
        }
    }
}
