//! The drive node's decision logic (`Driver::decide`) without roscore: waiting for the
//! goal, odometry and map; the staleness stop; goal reached; input the policy cannot use;
//! a failing policy; a new goal starting a new episode. The policy is a probe that
//! returns a fixed action and counts its calls.

#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::sync::{Arc, Mutex};

use vw_env::{Action, Observation, Policy, PolicyError};
use vw_ros::command::SpeedRange;
use vw_ros::drive::{Decision, DriveConfig, Driver, Stamped, StopReason};
use vw_ros::fill::FillConfig;
use vw_ros::gridmap::{GridCells, GridMapLayer};
use vw_ros::observe::{Observer, VehicleState};
use vw_terrain::CropConfig;

/// What the probe policy saw.
#[derive(Debug, Default)]
struct Seen {
    resets: usize,
    acts: usize,
    last_heading_error: Option<f32>,
}

/// Returns `action` (or an error when `fail`), and records the calls.
struct Probe {
    seen: Arc<Mutex<Seen>>,
    action: Action,
    fail: bool,
}

impl Policy for Probe {
    fn name(&self) -> &str {
        "probe"
    }

    fn reset(&mut self) {
        self.seen.lock().unwrap().resets += 1;
    }

    fn act(&mut self, obs: &Observation) -> Result<Action, PolicyError> {
        let mut seen = self.seen.lock().unwrap();
        seen.acts += 1;
        seen.last_heading_error = Some(obs.heading_error);
        if self.fail {
            return Err(PolicyError::new("probe", "the network returned NaN"));
        }
        Ok(self.action)
    }
}

const RANGE: SpeedRange = SpeedRange {
    forward_m_s: 2.0,
    reverse_m_s: 1.0,
};

fn driver(fail: bool) -> (Driver, Arc<Mutex<Seen>>) {
    let seen = Arc::new(Mutex::new(Seen::default()));
    let probe = Probe {
        seen: seen.clone(),
        action: [0.5, -0.25],
        fail,
    };
    let observer = Observer {
        crop: CropConfig::default(),
        fill: FillConfig::default(),
    };
    let d = Driver::new(Box::new(probe), observer, DriveConfig::default(), RANGE);
    (d, seen)
}

/// A flat 4 m x 4 m map of 0.05 m cells centred on the origin, stamped `stamp`.
fn map(stamp: f64) -> Stamped<GridMapLayer> {
    let n = 80;
    let cells = GridCells {
        rows: n,
        cols: n,
        resolution: 0.05,
        centre: [0.0, 0.0],
        values: vec![0.0; n * n],
    };
    Stamped {
        stamp,
        value: GridMapLayer::encode(&cells, [3, 5]).unwrap(),
    }
}

/// The vehicle at `position` facing +x, stamped `stamp`.
fn odom(stamp: f64, position: [f64; 2]) -> Stamped<VehicleState> {
    Stamped {
        stamp,
        value: VehicleState {
            position,
            yaw: 0.0,
            tilt: [0.0, 0.0],
            speed: 0.4,
        },
    }
}

const GOAL: [f64; 2] = [1.5, 0.0];

#[test]
fn fresh_inputs_drive_with_the_policys_action_in_the_robots_units() {
    let (mut d, seen) = driver(false);
    let decision = d.decide(
        10.0,
        Some(&map(9.9)),
        Some(&odom(9.95, [0.0, 0.0])),
        Some(GOAL),
    );
    // Hand-computed: 0.5 of 2 m/s forward; steering passes through.
    assert_eq!(decision, Decision::Drive([1.0, -0.25]));
    assert_eq!(decision.cmd_vel(), [1.0, -0.25]);
    let seen = seen.lock().unwrap();
    assert_eq!((seen.acts, seen.resets), (1, 1));
    assert_eq!(
        seen.last_heading_error,
        Some(0.0),
        "the goal is straight ahead"
    );
}

#[test]
fn it_waits_for_the_goal_then_the_odometry_then_the_map() {
    let (mut d, seen) = driver(false);
    let (m, o) = (map(0.0), odom(0.0, [0.0, 0.0]));
    for (map, odom, goal, what) in [
        (Some(&m), Some(&o), None, "goal"),
        (Some(&m), None, Some(GOAL), "odometry"),
        (None, Some(&o), Some(GOAL), "elevation map"),
    ] {
        let decision = d.decide(0.0, map, odom, goal);
        assert_eq!(decision, Decision::Stop(StopReason::Waiting(what)));
        assert_eq!(decision.cmd_vel(), [0.0, 0.0]);
    }
    assert_eq!(seen.lock().unwrap().acts, 0, "the policy is not asked");
}

#[test]
fn a_stale_input_stops_with_its_age_and_limit() {
    let (mut d, seen) = driver(false);
    let limits = DriveConfig::default();
    // Odometry 0.25 s old (limit 0.2).
    let decision = d.decide(
        10.0,
        Some(&map(10.0)),
        Some(&odom(9.75, [0.0, 0.0])),
        Some(GOAL),
    );
    let Decision::Stop(StopReason::Stale { input, age, limit }) = decision else {
        panic!("{decision:?}");
    };
    assert_eq!(input, "odometry");
    assert!((age - 0.25).abs() < 1e-9 && limit == limits.max_odom_age_s);
    // A map 0.7 s old (limit 0.6).
    let decision = d.decide(
        10.0,
        Some(&map(9.3)),
        Some(&odom(10.0, [0.0, 0.0])),
        Some(GOAL),
    );
    assert!(
        matches!(
            decision,
            Decision::Stop(StopReason::Stale {
                input: "elevation map",
                ..
            })
        ),
        "{decision:?}"
    );
    // Exactly at the limit still drives; a NaN stamp is stale.
    let at_limit = d.decide(
        10.0,
        Some(&map(9.4)),
        Some(&odom(9.8, [0.0, 0.0])),
        Some(GOAL),
    );
    assert!(matches!(at_limit, Decision::Drive(_)), "{at_limit:?}");
    let nan = d.decide(
        10.0,
        Some(&map(f64::NAN)),
        Some(&odom(10.0, [0.0, 0.0])),
        Some(GOAL),
    );
    assert!(
        matches!(nan, Decision::Stop(StopReason::Stale { .. })),
        "{nan:?}"
    );
    assert_eq!(
        seen.lock().unwrap().acts,
        1,
        "only the fresh tick asked the policy"
    );
}

#[test]
fn within_the_goal_radius_it_stops_and_says_how_far() {
    let (mut d, seen) = driver(false);
    let decision = d.decide(
        1.0,
        Some(&map(1.0)),
        Some(&odom(1.0, [1.3, 0.1])),
        Some(GOAL),
    );
    let Decision::Stop(StopReason::GoalReached { distance }) = decision else {
        panic!("{decision:?}");
    };
    assert!((distance - 0.2f64.hypot(0.1)).abs() < 1e-9);
    // Just outside the radius (0.3 m) it drives.
    let decision = d.decide(
        1.0,
        Some(&map(1.0)),
        Some(&odom(1.0, [1.19, 0.0])),
        Some(GOAL),
    );
    assert!(matches!(decision, Decision::Drive(_)), "{decision:?}");
    assert_eq!(seen.lock().unwrap().acts, 1);
}

#[test]
fn unusable_input_and_a_failing_policy_stop_with_the_reason() {
    let (mut d, _) = driver(false);
    // The vehicle is off the map.
    let decision = d.decide(
        1.0,
        Some(&map(1.0)),
        Some(&odom(1.0, [5.0, 0.0])),
        Some([7.0, 0.0]),
    );
    let Decision::Stop(StopReason::Unusable(why)) = &decision else {
        panic!("{decision:?}");
    };
    assert!(why.contains("off the elevation map"), "{why}");
    // A layer whose data does not fit its layout.
    let mut broken = map(1.0);
    broken.value.data.pop();
    let decision = d.decide(1.0, Some(&broken), Some(&odom(1.0, [0.0, 0.0])), Some(GOAL));
    assert!(
        matches!(decision, Decision::Stop(StopReason::Unusable(_))),
        "{decision:?}"
    );
    // A map with no observed cell near the vehicle.
    let mut blind = map(1.0);
    blind.value.data.iter_mut().for_each(|v| *v = f32::NAN);
    let decision = d.decide(1.0, Some(&blind), Some(&odom(1.0, [0.0, 0.0])), Some(GOAL));
    assert!(
        matches!(decision, Decision::Stop(StopReason::Unusable(_))),
        "{decision:?}"
    );

    let (mut failing, _) = driver(true);
    let decision = failing.decide(
        1.0,
        Some(&map(1.0)),
        Some(&odom(1.0, [0.0, 0.0])),
        Some(GOAL),
    );
    let Decision::Stop(StopReason::Unusable(why)) = &decision else {
        panic!("{decision:?}");
    };
    assert!(
        why.contains("the policy failed") && why.contains("NaN"),
        "{why}"
    );
    assert_eq!(decision.cmd_vel(), [0.0, 0.0]);
}

#[test]
fn a_new_goal_starts_a_new_episode_and_the_same_goal_does_not() {
    let (mut d, seen) = driver(false);
    let (m, o) = (map(1.0), odom(1.0, [0.0, 0.0]));
    d.decide(1.0, Some(&m), Some(&o), Some(GOAL));
    d.decide(1.0, Some(&m), Some(&o), Some(GOAL));
    assert_eq!(seen.lock().unwrap().resets, 1);
    d.decide(1.0, Some(&m), Some(&o), Some([0.0, 1.5]));
    let seen = seen.lock().unwrap();
    assert_eq!((seen.resets, seen.acts), (2, 3));
    // The goal to the left: a positive heading error of 90 degrees.
    let he = seen.last_heading_error.unwrap();
    assert!((he - std::f32::consts::FRAC_PI_2).abs() < 1e-5, "{he}");
}
