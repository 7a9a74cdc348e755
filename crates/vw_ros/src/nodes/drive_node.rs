//! `vw ros drive`: the policy on the V4W's topics. Subscribes to the elevation map
//! (grid_map_msgs/GridMap), odometry (nav_msgs/Odometry) and a goal
//! (geometry_msgs/PoseStamped), all in one frame (`odom`); publishes cmd_vel
//! (geometry_msgs/Twist, V4W convention) at a fixed rate of ROS time; stops and logs why
//! whenever an input is missing, stale or unusable, or the goal is reached.

use std::path::PathBuf;
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};

use super::convert::{goal, grid_layer, seconds, twist, vehicle};
use super::msgs::{geometry_msgs, grid_map_msgs, nav_msgs};
use super::ros_err;
use crate::drive::{Decision, Driver, Stamped, StopReason};
use crate::error::Result;
use crate::gridmap::GridMapLayer;
use crate::observe::VehicleState;

/// Topics, frame and rate of the drive node (defaults: the V4W's).
#[derive(Debug, Clone, PartialEq)]
pub struct DriveNodeConfig {
    /// Elevation map topic. Default `elevation_mapping/elevation_map_raw`.
    pub map_topic: String,
    /// Layer of the map holding heights (m). Default `elevation`.
    pub layer: String,
    /// Odometry topic. Default `odom`.
    pub odom_topic: String,
    /// Goal topic. Default `move_base_simple/goal` (RViz's 2D Nav Goal).
    pub goal_topic: String,
    /// Command topic. Default `cmd_vel`.
    pub cmd_topic: String,
    /// The frame the map, odometry and goal must be in (no tf lookup). Default `odom`.
    pub frame: String,
    /// Decisions per second of ROS time. Default 10, the policy's training rate.
    pub rate_hz: f64,
    /// Stop after this many wall seconds (`None`: until shut down).
    pub max_wall_s: Option<f64>,
    /// Where to write the latency statistics (JSON) on exit.
    pub stats: Option<PathBuf>,
}

impl Default for DriveNodeConfig {
    fn default() -> Self {
        Self {
            map_topic: "elevation_mapping/elevation_map_raw".into(),
            layer: "elevation".into(),
            odom_topic: "odom".into(),
            goal_topic: "move_base_simple/goal".into(),
            cmd_topic: "cmd_vel".into(),
            frame: "odom".into(),
            rate_hz: 10.0,
            max_wall_s: None,
            stats: None,
        }
    }
}

/// The latest of each input: a usable value, or why the last message was not.
#[derive(Debug, Default)]
struct Inputs {
    map: Option<std::result::Result<(Stamped<GridMapLayer>, Instant), String>>,
    odom: Option<std::result::Result<Stamped<VehicleState>, String>>,
    goal: Option<std::result::Result<[f64; 2], String>>,
}

fn in_frame<T>(r: Result<(T, String)>, frame: &str, what: &str) -> std::result::Result<T, String> {
    match r {
        Ok((v, f)) if f == frame => Ok(v),
        Ok((_, f)) => Err(format!(
            "the {what} is in frame `{f}`, the node works in `{frame}`"
        )),
        Err(e) => Err(format!("the {what}: {e}")),
    }
}

/// Latency of the node: from a map's arrival to the first cmd_vel computed from it, and
/// the time each decision took (wall clock, milliseconds).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DriveStats {
    /// Map arrival -> cmd_vel published, one per map that was driven on.
    pub map_to_cmd_ms: Vec<f64>,
    /// Decode, fill, crop, policy: one per decision that drove.
    pub decide_ms: Vec<f64>,
    /// Decisions that stopped the vehicle.
    pub stops: usize,
}

fn quantile(v: &[f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    s[((s.len() - 1) as f64 * q).round() as usize]
}

impl DriveStats {
    /// `{"map_to_cmd_ms": {...}, "decide_ms": {...}, "stops": n}` with count, median, p95.
    pub fn to_json(&self) -> String {
        let q = |v: &[f64]| {
            format!(
                "{{\"count\": {}, \"median\": {:.3}, \"p95\": {:.3}}}",
                v.len(),
                quantile(v, 0.5),
                quantile(v, 0.95)
            )
        };
        format!(
            "{{\"map_to_cmd_ms\": {}, \"decide_ms\": {}, \"stops\": {}}}",
            q(&self.map_to_cmd_ms),
            q(&self.decide_ms),
            self.stops
        )
    }
}

fn subscribe(
    config: &DriveNodeConfig,
    inputs: &Arc<Mutex<Inputs>>,
) -> Result<Vec<rosrust::Subscriber>> {
    let lock = |i: &Arc<Mutex<Inputs>>| -> Arc<Mutex<Inputs>> { Arc::clone(i) };
    let (m, o, g) = (lock(inputs), lock(inputs), lock(inputs));
    let (layer, f1, f2, f3) = (
        config.layer.clone(),
        config.frame.clone(),
        config.frame.clone(),
        config.frame.clone(),
    );
    let map = rosrust::subscribe(&config.map_topic, 1, move |msg: grid_map_msgs::GridMap| {
        let v = in_frame(grid_layer(&msg, &layer), &f1, "elevation map");
        m.lock().unwrap_or_else(PoisonError::into_inner).map = Some(v.map(|v| (v, Instant::now())));
    })
    .map_err(|e| ros_err("subscribing to the map", e))?;
    let odom = rosrust::subscribe(&config.odom_topic, 1, move |msg: nav_msgs::Odometry| {
        o.lock().unwrap_or_else(PoisonError::into_inner).odom =
            Some(in_frame(vehicle(&msg), &f2, "odometry"));
    })
    .map_err(|e| ros_err("subscribing to odometry", e))?;
    let goal = rosrust::subscribe(
        &config.goal_topic,
        1,
        move |msg: geometry_msgs::PoseStamped| {
            g.lock().unwrap_or_else(PoisonError::into_inner).goal =
                Some(in_frame(goal(&msg), &f3, "goal"));
        },
    )
    .map_err(|e| ros_err("subscribing to the goal", e))?;
    Ok(vec![map, odom, goal])
}

/// One tick: the decision on the inputs as they are, and the arrival time of the map
/// it used.
fn tick(driver: &mut Driver, inputs: &Mutex<Inputs>, now: f64) -> (Decision, Option<Instant>) {
    let i = inputs.lock().unwrap_or_else(PoisonError::into_inner);
    for (what, err) in [
        ("map", i.map.as_ref().and_then(|r| r.as_ref().err())),
        ("odom", i.odom.as_ref().and_then(|r| r.as_ref().err())),
        ("goal", i.goal.as_ref().and_then(|r| r.as_ref().err())),
    ] {
        if let Some(e) = err {
            let _ = what;
            return (Decision::Stop(StopReason::Unusable(e.clone())), None);
        }
    }
    let map = i.map.as_ref().and_then(|r| r.as_ref().ok());
    let odom = i.odom.as_ref().and_then(|r| r.as_ref().ok());
    let goal = i.goal.as_ref().and_then(|r| r.as_ref().ok()).copied();
    let arrival = map.map(|(_, t)| *t);
    (driver.decide(now, map.map(|(m, _)| m), odom, goal), arrival)
}

/// A key that changes when the kind of decision changes (not with a stale input's age).
fn state_key(d: &Decision) -> String {
    match d {
        Decision::Drive(_) => "drive".into(),
        Decision::Stop(StopReason::Stale { input, .. }) => format!("stale {input}"),
        Decision::Stop(StopReason::GoalReached { .. }) => "goal".into(),
        Decision::Stop(r) => r.to_string(),
    }
}

/// Runs the node until ROS shuts down or `max_wall_s` passes; returns its latencies.
pub fn run(config: &DriveNodeConfig, mut driver: Driver) -> Result<DriveStats> {
    if !(config.rate_hz.is_finite() && config.rate_hz > 0.0 && config.rate_hz <= 1000.0) {
        return Err(crate::error::RosError::Invalid {
            field: "rate_hz",
            value: config.rate_hz.to_string(),
            reason: "decisions per second must be in (0, 1000]",
        });
    }
    super::init("vw_drive")?;
    let inputs = Arc::new(Mutex::new(Inputs::default()));
    let _subs = subscribe(config, &inputs)?;
    let cmd = rosrust::publish::<geometry_msgs::Twist>(&config.cmd_topic, 1)
        .map_err(|e| ros_err("advertising cmd_vel", e))?;
    rosrust::ros_info!(
        "vw drive: policy `{}` on {} (layer `{}`), {}, {} -> {} at {} Hz",
        driver.policy_name(),
        config.map_topic,
        config.layer,
        config.odom_topic,
        config.goal_topic,
        config.cmd_topic,
        config.rate_hz
    );
    let period_s = 1.0 / config.rate_hz;
    let started = Instant::now();
    let mut next_s = seconds(rosrust::now()) + period_s;
    let mut stats = DriveStats::default();
    let mut last_key = String::new();
    let mut last_map: Option<Instant> = None;
    while rosrust::is_ok() {
        if config
            .max_wall_s
            .is_some_and(|m| started.elapsed().as_secs_f64() > m)
        {
            break;
        }
        let t0 = Instant::now();
        let (decision, arrival) = tick(&mut driver, &inputs, seconds(rosrust::now()));
        cmd.send(twist(decision.cmd_vel()))
            .map_err(|e| ros_err("publishing cmd_vel", e))?;
        match &decision {
            Decision::Drive(_) => {
                stats.decide_ms.push(t0.elapsed().as_secs_f64() * 1e3);
                if arrival.is_some() && arrival != last_map {
                    if let Some(a) = arrival {
                        stats.map_to_cmd_ms.push(a.elapsed().as_secs_f64() * 1e3);
                    }
                    last_map = arrival;
                }
            }
            Decision::Stop(_) => stats.stops += 1,
        }
        let key = state_key(&decision);
        if key != last_key {
            match &decision {
                Decision::Drive(c) => {
                    rosrust::ros_info!("driving (first command {c:?})");
                }
                Decision::Stop(r) => {
                    rosrust::ros_warn!("commanding zero: {r}");
                }
            }
            last_key = key;
        }
        sleep_until(next_s, started, config.max_wall_s);
        // A fixed cadence, as the policy was trained at; after a jump of the clock (a
        // restarted simulator) start again from now rather than catch up.
        next_s += period_s;
        let now_s = seconds(rosrust::now());
        if !(now_s - period_s..=now_s + period_s).contains(&next_s) {
            next_s = now_s + period_s;
        }
    }
    if let Some(path) = &config.stats {
        std::fs::write(path, stats.to_json())
            .map_err(|e| ros_err(&format!("writing {}", path.display()), e))?;
    }
    Ok(stats)
}

/// Sleeps until ROS time `until_s`, waking every 2 ms of wall time to check for shutdown
/// and the wall limit: under `use_sim_time` ROS time stops when the clock's publisher
/// does, and the node must still exit (and write its statistics).
fn sleep_until(until_s: f64, started: Instant, max_wall_s: Option<f64>) {
    while rosrust::is_ok()
        && seconds(rosrust::now()) < until_s
        && !max_wall_s.is_some_and(|m| started.elapsed().as_secs_f64() > m)
    {
        std::thread::sleep(Duration::from_millis(2));
    }
}
