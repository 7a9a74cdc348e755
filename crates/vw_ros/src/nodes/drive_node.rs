//! `vw ros drive`: the policy on the V4W's topics. Subscribes to the elevation map
//! (grid_map_msgs/GridMap), odometry (nav_msgs/Odometry) and a goal
//! (geometry_msgs/PoseStamped), all in one frame (`odom`); publishes cmd_vel
//! (geometry_msgs/Twist, V4W convention) at a fixed rate of ROS time; stops and logs why
//! whenever an input is missing, stale or unusable, or the goal is reached. Decides at a
//! fixed rate of ROS time, or in lockstep with `vw ros sim --lockstep`: once per tick of
//! the simulator, when the tick's odometry and map have arrived, answering each tick.

use std::path::PathBuf;
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};

use super::convert::{goal, grid_layer, seconds, twist, vehicle};
use super::msgs::{geometry_msgs, grid_map_msgs, nav_msgs, std_msgs};
use super::{LOCKSTEP_ANSWER, LOCKSTEP_TICK, ros_err};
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
    /// Decide on the simulator's lockstep ticks (`vw ros sim --lockstep`) instead of at
    /// `rate_hz`, and answer each. Default false.
    pub lockstep: bool,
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
            lockstep: false,
        }
    }
}

/// The latest of each input: a usable value, or why the last message was not.
#[derive(Debug, Default)]
struct Inputs {
    map: Option<std::result::Result<(Stamped<GridMapLayer>, Instant), String>>,
    odom: Option<std::result::Result<Stamped<VehicleState>, String>>,
    goal: Option<std::result::Result<[f64; 2], String>>,
    /// Map messages received, usable or not (lockstep waits for the tick's count).
    maps: u32,
    /// Stamp (ns) of the last odometry message, usable or not.
    odom_stamp_ns: Option<i64>,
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
        let mut i = m.lock().unwrap_or_else(PoisonError::into_inner);
        i.map = Some(v.map(|v| (v, Instant::now())));
        i.maps += 1;
    })
    .map_err(|e| ros_err("subscribing to the map", e))?;
    let odom = rosrust::subscribe(&config.odom_topic, 1, move |msg: nav_msgs::Odometry| {
        let mut i = o.lock().unwrap_or_else(PoisonError::into_inner);
        i.odom = Some(in_frame(vehicle(&msg), &f2, "odometry"));
        i.odom_stamp_ns = Some(msg.header.stamp.nanos());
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

/// What the node has done: latencies, stops, and the last state logged.
#[derive(Default)]
struct Record {
    stats: DriveStats,
    last_key: String,
    last_map: Option<Instant>,
}

impl Record {
    /// Counts a decision taken at wall time `t0` on the map that arrived at `arrival`,
    /// and logs it when the kind of decision changed.
    fn add(&mut self, decision: &Decision, arrival: Option<Instant>, t0: Instant) {
        match decision {
            Decision::Drive(_) => {
                self.stats.decide_ms.push(t0.elapsed().as_secs_f64() * 1e3);
                if let Some(a) = arrival.filter(|_| arrival != self.last_map) {
                    self.stats
                        .map_to_cmd_ms
                        .push(a.elapsed().as_secs_f64() * 1e3);
                    self.last_map = arrival;
                }
            }
            Decision::Stop(_) => self.stats.stops += 1,
        }
        let key = state_key(decision);
        if key != self.last_key {
            match decision {
                Decision::Drive(c) => {
                    rosrust::ros_info!("driving (first command {c:?})");
                }
                Decision::Stop(r) => {
                    rosrust::ros_warn!("commanding zero: {r}");
                }
            }
            self.last_key = key;
        }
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
        "vw drive: policy `{}` on {} (layer `{}`), {}, {} -> {} {}",
        driver.policy_name(),
        config.map_topic,
        config.layer,
        config.odom_topic,
        config.goal_topic,
        config.cmd_topic,
        if config.lockstep {
            "in lockstep with the simulator".to_string()
        } else {
            format!("at {} Hz", config.rate_hz)
        }
    );
    let record = if config.lockstep {
        run_lockstep(config, &mut driver, &inputs, &cmd)?
    } else {
        run_at_rate(config, &mut driver, &inputs, &cmd)?
    };
    if let Some(path) = &config.stats {
        std::fs::write(path, record.stats.to_json())
            .map_err(|e| ros_err(&format!("writing {}", path.display()), e))?;
    }
    Ok(record.stats)
}

/// Decisions at `rate_hz` of ROS time on the inputs as they are.
fn run_at_rate(
    config: &DriveNodeConfig,
    driver: &mut Driver,
    inputs: &Mutex<Inputs>,
    cmd: &rosrust::Publisher<geometry_msgs::Twist>,
) -> Result<Record> {
    let period_s = 1.0 / config.rate_hz;
    let started = Instant::now();
    let mut next_s = seconds(rosrust::now()) + period_s;
    let mut record = Record::default();
    while rosrust::is_ok() && !past(started, config.max_wall_s) {
        let t0 = Instant::now();
        let (decision, arrival) = tick(driver, inputs, seconds(rosrust::now()));
        cmd.send(twist(decision.cmd_vel()))
            .map_err(|e| ros_err("publishing cmd_vel", e))?;
        record.add(&decision, arrival, t0);
        sleep_until(next_s, started, config.max_wall_s);
        // A fixed cadence, as the policy was trained at; after a jump of the clock (a
        // restarted simulator) start again from now rather than catch up.
        next_s += period_s;
        let now_s = seconds(rosrust::now());
        if !(now_s - period_s..=now_s + period_s).contains(&next_s) {
            next_s = now_s + period_s;
        }
    }
    Ok(record)
}

/// One decision per simulator tick, taken once the goal, the tick's odometry and its count
/// of maps have arrived, at the tick's time; each answered on the lockstep topic.
fn run_lockstep(
    config: &DriveNodeConfig,
    driver: &mut Driver,
    inputs: &Mutex<Inputs>,
    cmd: &rosrust::Publisher<geometry_msgs::Twist>,
) -> Result<Record> {
    let latest = Arc::new(Mutex::new(None::<(i64, u32)>));
    let sink = Arc::clone(&latest);
    let _tick = rosrust::subscribe(LOCKSTEP_TICK, 10, move |h: std_msgs::Header| {
        *sink.lock().unwrap_or_else(PoisonError::into_inner) = Some((h.stamp.nanos(), h.seq));
    })
    .map_err(|e| ros_err("subscribing to the lockstep tick", e))?;
    let answer = rosrust::publish::<geometry_msgs::TwistStamped>(LOCKSTEP_ANSWER, 10)
        .map_err(|e| ros_err("advertising the lockstep answers", e))?;
    let started = Instant::now();
    let mut record = Record::default();
    let mut done = None;
    while rosrust::is_ok() && !past(started, config.max_wall_s) {
        let pending = *latest.lock().unwrap_or_else(PoisonError::into_inner);
        let ready = pending.filter(|&(t, maps)| {
            let i = inputs.lock().unwrap_or_else(PoisonError::into_inner);
            done != Some(t) && i.goal.is_some() && i.odom_stamp_ns == Some(t) && i.maps >= maps
        });
        let Some((t, _)) = ready else {
            std::thread::sleep(Duration::from_micros(200));
            continue;
        };
        let t0 = Instant::now();
        let (decision, arrival) = tick(driver, inputs, t as f64 * 1e-9);
        let c = decision.cmd_vel();
        cmd.send(twist(c))
            .map_err(|e| ros_err("publishing cmd_vel", e))?;
        let mut a = geometry_msgs::TwistStamped::default();
        a.header.stamp = rosrust::Time::from_nanos(t);
        a.header.frame_id = config.frame.clone();
        a.twist = twist(c);
        answer
            .send(a)
            .map_err(|e| ros_err("publishing the lockstep answer", e))?;
        record.add(&decision, arrival, t0);
        done = Some(t);
    }
    Ok(record)
}

fn past(started: Instant, max_wall_s: Option<f64>) -> bool {
    max_wall_s.is_some_and(|m| started.elapsed().as_secs_f64() > m)
}

/// Sleeps until ROS time `until_s`, waking every 2 ms of wall time to check for shutdown
/// and the wall limit: under `use_sim_time` ROS time stops when the clock's publisher
/// does, and the node must still exit (and write its statistics).
fn sleep_until(until_s: f64, started: Instant, max_wall_s: Option<f64>) {
    while rosrust::is_ok() && seconds(rosrust::now()) < until_s && !past(started, max_wall_s) {
        std::thread::sleep(Duration::from_millis(2));
    }
}
