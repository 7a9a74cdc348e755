//! `vw ros sim`: the simulated V4W on the robot's topics. Publishes `/clock` (the nodes
//! run with `use_sim_time`, which this node sets), odometry at the control rate, the
//! elevation map around the vehicle at ~5 Hz and the task's goal (latched); drives the
//! vehicle from `cmd_vel` with the robot's 50 Hz loop and 0.5 s fallback.

use std::path::Path;
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};

use super::convert::{grid_message, time};
use super::msgs::{geometry_msgs, grid_map_msgs, nav_msgs, rosgraph_msgs};
use super::ros_err;
use crate::error::{Result, RosError};
use crate::sim::{Outcome, SimBridge, SimBridgeConfig};

/// Topics, frames and pacing of the simulator node.
#[derive(Debug, Clone, PartialEq)]
pub struct SimNodeConfig {
    /// The simulated robot.
    pub bridge: SimBridgeConfig,
    /// Simulated seconds per wall second (at most; slower if the physics cannot keep
    /// up). Default 1.
    pub real_time_factor: f64,
    /// Elevation map messages per simulated second. Default 5.
    pub map_hz: f64,
    /// Stop publishing the map after this much episode time (s): the staleness test.
    pub stop_map_after_s: Option<f64>,
    /// Wall seconds to wait for the first cmd_vel before giving up. Default 60.
    pub start_timeout_s: f64,
    /// Map, odometry and goal frame. Default `odom`.
    pub frame: String,
    /// The vehicle's frame (odometry's child frame). Default `base_link`.
    pub child_frame: String,
    /// Topics (the drive node's defaults).
    pub map_topic: String,
    /// Layer name of the heights.
    pub layer: String,
    /// Odometry topic.
    pub odom_topic: String,
    /// Goal topic.
    pub goal_topic: String,
    /// Command topic.
    pub cmd_topic: String,
}

impl Default for SimNodeConfig {
    fn default() -> Self {
        Self {
            bridge: SimBridgeConfig::default(),
            real_time_factor: 1.0,
            map_hz: 5.0,
            stop_map_after_s: None,
            start_timeout_s: 60.0,
            frame: "odom".into(),
            child_frame: "base_link".into(),
            map_topic: "elevation_mapping/elevation_map_raw".into(),
            layer: "elevation".into(),
            odom_topic: "odom".into(),
            goal_topic: "move_base_simple/goal".into(),
            cmd_topic: "cmd_vel".into(),
        }
    }
}

/// How the run went.
#[derive(Debug, Clone, PartialEq)]
pub struct SimReport {
    /// How the episode ended.
    pub outcome: Outcome,
    /// Episode time (s, from the first command).
    pub episode_s: f64,
    /// Distance left to the goal (m).
    pub distance_m: f64,
    /// cmd_vel messages received.
    pub commands: usize,
    /// Episode time of the last map published, when the map was stopped.
    pub last_map_s: Option<f64>,
    /// Episode time of the first zero command after the last map, from which on every
    /// command was zero (when the map was stopped and the node stopped).
    pub stopped_s: Option<f64>,
}

impl SimReport {
    /// One JSON object.
    pub fn to_json(&self) -> String {
        let opt = |v: Option<f64>| v.map_or_else(|| "null".into(), |v| format!("{v:.3}"));
        format!(
            "{{\"outcome\": \"{}\", \"episode_s\": {:.3}, \"distance_m\": {:.3}, \
             \"commands\": {}, \"last_map_s\": {}, \"stopped_s\": {}}}",
            self.outcome.name(),
            self.episode_s,
            self.distance_m,
            self.commands,
            opt(self.last_map_s),
            opt(self.stopped_s)
        )
    }
}

/// Publishers of the node.
struct Pubs {
    clock: rosrust::Publisher<rosgraph_msgs::Clock>,
    odom: rosrust::Publisher<nav_msgs::Odometry>,
    map: rosrust::Publisher<grid_map_msgs::GridMap>,
    _goal: rosrust::Publisher<geometry_msgs::PoseStamped>,
}

fn advertise(config: &SimNodeConfig, bridge: &SimBridge) -> Result<Pubs> {
    let clock = rosrust::publish("/clock", 10).map_err(|e| ros_err("advertising /clock", e))?;
    let odom =
        rosrust::publish(&config.odom_topic, 10).map_err(|e| ros_err("advertising odometry", e))?;
    let map =
        rosrust::publish(&config.map_topic, 1).map_err(|e| ros_err("advertising the map", e))?;
    let mut goal =
        rosrust::publish(&config.goal_topic, 1).map_err(|e| ros_err("advertising the goal", e))?;
    goal.set_latching(true);
    let mut g = geometry_msgs::PoseStamped::default();
    g.header.frame_id = config.frame.clone();
    g.header.stamp = time(START_S);
    let [gx, gy] = bridge.task().goal;
    g.pose.position.x = f64::from(gx);
    g.pose.position.y = f64::from(gy);
    g.pose.orientation.w = 1.0;
    goal.send(g)
        .map_err(|e| ros_err("publishing the goal", e))?;
    Ok(Pubs {
        clock,
        odom,
        map,
        _goal: goal,
    })
}

/// ROS time at the start (s): rosrust treats time 0 as unset.
const START_S: f64 = 1.0;

fn odometry(bridge: &SimBridge, config: &SimNodeConfig, now: f64) -> Result<nav_msgs::Odometry> {
    let (_, s) = bridge.vehicle()?;
    let mut o = nav_msgs::Odometry::default();
    o.header.stamp = time(now);
    o.header.frame_id = config.frame.clone();
    o.child_frame_id = config.child_frame.clone();
    let p = &mut o.pose.pose;
    (p.position.x, p.position.y, p.position.z) = (
        f64::from(s.position[0]),
        f64::from(s.position[1]),
        f64::from(s.position[2]),
    );
    let q = s.orientation;
    (
        p.orientation.x,
        p.orientation.y,
        p.orientation.z,
        p.orientation.w,
    ) = (
        f64::from(q[0]),
        f64::from(q[1]),
        f64::from(q[2]),
        f64::from(q[3]),
    );
    // The twist is in the child frame: forward speed along the chassis x axis.
    o.twist.twist.linear.x = f64::from(s.speed);
    o.twist.twist.angular.z = f64::from(s.angular_velocity[2]);
    Ok(o)
}

/// Runs one episode of `config.bridge`'s task; returns how it went.
pub fn run(config: &SimNodeConfig, assets: &Path) -> Result<SimReport> {
    let mut bridge = SimBridge::new(config.bridge.clone(), assets)?;
    super::init("vw_sim")?;
    rosrust::param("/use_sim_time")
        .ok_or_else(|| RosError::Ros("cannot resolve /use_sim_time".into()))?
        .set(&true)
        .map_err(|e| ros_err("setting /use_sim_time", e))?;
    let pubs = advertise(config, &bridge)?;
    let commands = Arc::new(Mutex::new(Vec::<[f64; 2]>::new()));
    let sink = Arc::clone(&commands);
    let _sub = rosrust::subscribe(&config.cmd_topic, 10, move |t: geometry_msgs::Twist| {
        sink.lock()
            .unwrap_or_else(PoisonError::into_inner)
            .push([t.linear.x, t.angular.z]);
    })
    .map_err(|e| ros_err("subscribing to cmd_vel", e))?;
    // The drive node may start now: /use_sim_time is set and the topics exist.
    eprintln!(
        "vw ros sim: ready (stage {}, seed {})",
        config.bridge.stage, config.bridge.seed
    );
    let dt = 1.0 / config.bridge.control_hz;
    let map_every = (config.bridge.control_hz / config.map_hz).round().max(1.0) as usize;
    let wall = Instant::now();
    let mut history: Vec<(f64, [f64; 2])> = Vec::new();
    let (mut started, mut step, mut last_map) = (false, 0usize, None);
    let outcome = loop {
        if !rosrust::is_ok() {
            return Err(RosError::Ros("shut down before the episode ended".into()));
        }
        let now = START_S + step as f64 * dt;
        pubs.clock
            .send(rosgraph_msgs::Clock { clock: time(now) })
            .map_err(|e| ros_err("publishing /clock", e))?;
        let received: Vec<[f64; 2]> =
            std::mem::take(&mut *commands.lock().unwrap_or_else(PoisonError::into_inner));
        for c in &received {
            bridge.command(c[0], c[1])?;
            history.push((bridge.time(), *c));
        }
        started |= !received.is_empty();
        if started {
            if let Some(o) = bridge.step()? {
                break o.clone();
            }
            // The staleness run ends 2 s after the map stops: the stop has happened.
            if config
                .stop_map_after_s
                .is_some_and(|s| bridge.time() > s + 2.0)
            {
                break Outcome::Timeout;
            }
        } else if wall.elapsed().as_secs_f64() > config.start_timeout_s {
            return Err(RosError::Ros(format!(
                "no {} within {} s: is `vw ros drive` running?",
                config.cmd_topic, config.start_timeout_s
            )));
        }
        pubs.odom
            .send(odometry(&bridge, config, now)?)
            .map_err(|e| ros_err("publishing odometry", e))?;
        let map_on = config.stop_map_after_s.is_none_or(|s| bridge.time() < s);
        if step % map_every == 0 && map_on {
            let layer = bridge.map_layer()?;
            pubs.map
                .send(grid_message(&layer, &config.layer, now, &config.frame))
                .map_err(|e| ros_err("publishing the map", e))?;
            last_map = Some(bridge.time());
        }
        step += 1;
        let due = Duration::from_secs_f64(step as f64 * dt / config.real_time_factor);
        if let Some(wait) = due.checked_sub(wall.elapsed()) {
            std::thread::sleep(wait);
        }
    };
    let (v, _) = bridge.vehicle()?;
    let [gx, gy] = bridge.task().goal;
    let stopped_s = config.stop_map_after_s.and(last_map).and_then(|m| {
        let after: Vec<&(f64, [f64; 2])> = history.iter().filter(|(t, _)| *t > m).collect();
        let first_zero = after
            .iter()
            .rposition(|(_, c)| c[0] != 0.0)
            .map_or(0, |i| i + 1);
        after.get(first_zero).map(|(t, _)| *t)
    });
    Ok(SimReport {
        outcome,
        episode_s: bridge.time(),
        distance_m: (f64::from(gx) - v.position[0]).hypot(f64::from(gy) - v.position[1]),
        commands: history.len(),
        last_map_s: config.stop_map_after_s.and(last_map),
        stopped_s,
    })
}
