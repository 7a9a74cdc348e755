//! `vw ros sim`: the simulated V4W on the robot's topics. Publishes `/clock` (the nodes
//! run with `use_sim_time`, which this node sets), odometry at the control rate, the
//! elevation map around the vehicle at ~5 Hz and the task's goal (latched); drives the
//! vehicle from `cmd_vel` with the robot's 50 Hz loop and 0.5 s fallback. Paced in wall
//! time (`real_time_factor`), or in lockstep with the drive node (`lockstep`): then the
//! clock waits at each decision instant for the node's answer, and a run gives the same
//! commands however loaded the machine is.

use std::path::Path;
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};

use super::convert::{grid_message, time};
use super::msgs::{geometry_msgs, grid_map_msgs, nav_msgs, rosgraph_msgs, std_msgs};
use super::{LOCKSTEP_ANSWER, LOCKSTEP_TICK, ros_err};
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
    /// Wall seconds to wait for the first cmd_vel (in lockstep: for the drive node to
    /// connect) before giving up. Default 60.
    pub start_timeout_s: f64,
    /// Advance `/clock` only once the drive node (`vw ros drive --lockstep`) has answered
    /// each decision instant, as fast as both can go; `real_time_factor` is then unused.
    /// Default false: wall-time pacing, as with a real robot.
    pub lockstep: bool,
    /// Decision instants per simulated second in lockstep: the drive node's rate. Must
    /// divide `bridge.control_hz`, and `map_hz` must divide it. Default 10.
    pub decision_hz: f64,
    /// Wall seconds to wait for one lockstep answer before giving up. Default 30.
    pub answer_timeout_s: f64,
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
            lockstep: false,
            decision_hz: 10.0,
            answer_timeout_s: 30.0,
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
    goal: rosrust::Publisher<geometry_msgs::PoseStamped>,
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
        goal,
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

/// What an episode loop produced: how it ended, the commands by episode time, and the
/// episode time of the last map published.
struct Episode {
    outcome: Outcome,
    history: Vec<(f64, [f64; 2])>,
    last_map: Option<f64>,
}

/// Runs one episode of `config.bridge`'s task; returns how it went.
pub fn run(config: &SimNodeConfig, assets: &Path) -> Result<SimReport> {
    let mut bridge = SimBridge::new(config.bridge.clone(), assets)?;
    let steps = if config.lockstep {
        Some(lockstep_steps(config)?)
    } else {
        None
    };
    super::init("vw_sim")?;
    rosrust::param("/use_sim_time")
        .ok_or_else(|| RosError::Ros("cannot resolve /use_sim_time".into()))?
        .set(&true)
        .map_err(|e| ros_err("setting /use_sim_time", e))?;
    let pubs = advertise(config, &bridge)?;
    let episode = match steps {
        Some((decide_every, map_every)) => {
            run_lockstep(config, &mut bridge, &pubs, decide_every, map_every)?
        }
        None => run_real_time(config, &mut bridge, &pubs)?,
    };
    let Episode {
        outcome,
        history,
        last_map,
    } = episode;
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

/// Control steps per decision instant and per map in lockstep; an error unless both are
/// whole numbers and every map falls on a decision instant.
fn lockstep_steps(config: &SimNodeConfig) -> Result<(usize, usize)> {
    let per = |hz: f64, field: &'static str| -> Result<usize> {
        let n = config.bridge.control_hz / hz;
        if !(hz.is_finite() && hz > 0.0 && n >= 1.0 && (n - n.round()).abs() < 1e-9) {
            return Err(RosError::Invalid {
                field,
                value: hz.to_string(),
                reason: "in lockstep it must divide the control rate",
            });
        }
        Ok(n.round() as usize)
    };
    let (decide, map) = (
        per(config.decision_hz, "decision_hz")?,
        per(config.map_hz, "map_hz")?,
    );
    if map % decide != 0 {
        return Err(RosError::Invalid {
            field: "map_hz",
            value: config.map_hz.to_string(),
            reason: "in lockstep every map must fall on a decision instant",
        });
    }
    Ok((decide, map))
}

/// The wall-time paced loop: commands as they arrive on `cmd_vel`.
fn run_real_time(config: &SimNodeConfig, bridge: &mut SimBridge, pubs: &Pubs) -> Result<Episode> {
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
        let now = advance_clock(pubs, step, dt)?;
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
            if stop_map_over(config, bridge) {
                break Outcome::Timeout;
            }
        } else if wall.elapsed().as_secs_f64() > config.start_timeout_s {
            return Err(RosError::Ros(format!(
                "no {} within {} s: is `vw ros drive` running?",
                config.cmd_topic, config.start_timeout_s
            )));
        }
        send_odometry(pubs, bridge, config, now)?;
        if step % map_every == 0 && map_on(config, bridge) {
            send_map(pubs, bridge, config, now)?;
            last_map = Some(bridge.time());
        }
        step += 1;
        let due = Duration::from_secs_f64(step as f64 * dt / config.real_time_factor);
        if let Some(wait) = due.checked_sub(wall.elapsed()) {
            std::thread::sleep(wait);
        }
    };
    Ok(Episode {
        outcome,
        history,
        last_map,
    })
}

/// ROS time (s) of control step `step`, published on `/clock`; an error once ROS has shut
/// down.
fn advance_clock(pubs: &Pubs, step: usize, dt: f64) -> Result<f64> {
    if !rosrust::is_ok() {
        return Err(RosError::Ros("shut down before the episode ended".into()));
    }
    let now = START_S + step as f64 * dt;
    pubs.clock
        .send(rosgraph_msgs::Clock { clock: time(now) })
        .map_err(|e| ros_err("publishing /clock", e))?;
    Ok(now)
}

/// The staleness run ends 2 s after the map stops: the stop has happened by then.
fn stop_map_over(config: &SimNodeConfig, bridge: &SimBridge) -> bool {
    config
        .stop_map_after_s
        .is_some_and(|s| bridge.time() > s + 2.0)
}

/// Whether the map is still published (it stops after `stop_map_after_s`).
fn map_on(config: &SimNodeConfig, bridge: &SimBridge) -> bool {
    config.stop_map_after_s.is_none_or(|s| bridge.time() < s)
}

fn send_odometry(pubs: &Pubs, bridge: &SimBridge, config: &SimNodeConfig, now: f64) -> Result<()> {
    pubs.odom
        .send(odometry(bridge, config, now)?)
        .map_err(|e| ros_err("publishing odometry", e))
}

fn send_map(pubs: &Pubs, bridge: &SimBridge, config: &SimNodeConfig, now: f64) -> Result<()> {
    let layer = bridge.map_layer()?;
    pubs.map
        .send(grid_message(&layer, &config.layer, now, &config.frame))
        .map_err(|e| ros_err("publishing the map", e))
}

/// The lockstep loop: at each decision instant the clock, the map (when due), the
/// odometry and a tick go out, and the episode waits for the drive node's answer to that
/// instant before it steps on; commands on `cmd_vel` are not read.
fn run_lockstep(
    config: &SimNodeConfig,
    bridge: &mut SimBridge,
    pubs: &Pubs,
    decide_every: usize,
    map_every: usize,
) -> Result<Episode> {
    let tick = rosrust::publish::<std_msgs::Header>(LOCKSTEP_TICK, 10)
        .map_err(|e| ros_err("advertising the lockstep tick", e))?;
    let answers = Arc::new(Mutex::new(Vec::<(i64, [f64; 2])>::new()));
    let sink = Arc::clone(&answers);
    let answer_sub = rosrust::subscribe(
        LOCKSTEP_ANSWER,
        10,
        move |m: geometry_msgs::TwistStamped| {
            sink.lock().unwrap_or_else(PoisonError::into_inner).push((
                m.header.stamp.nanos(),
                [m.twist.linear.x, m.twist.angular.z],
            ));
        },
    )
    .map_err(|e| ros_err("subscribing to the lockstep answers", e))?;
    eprintln!(
        "vw ros sim: ready, lockstep (stage {}, seed {})",
        config.bridge.stage, config.bridge.seed
    );
    await_drive_node(config, pubs, &tick, &answer_sub)?;
    let dt = 1.0 / config.bridge.control_hz;
    let mut history: Vec<(f64, [f64; 2])> = Vec::new();
    let (mut step, mut maps, mut last_map) = (0usize, 0u32, None);
    let outcome = loop {
        let now = advance_clock(pubs, step, dt)?;
        if step % map_every == 0 && map_on(config, bridge) {
            send_map(pubs, bridge, config, now)?;
            (maps, last_map) = (maps + 1, Some(bridge.time()));
        }
        send_odometry(pubs, bridge, config, now)?;
        if step % decide_every == 0 {
            let mut t = std_msgs::Header::default();
            (t.seq, t.stamp, t.frame_id) = (maps, time(now), config.frame.clone());
            tick.send(t)
                .map_err(|e| ros_err("publishing the lockstep tick", e))?;
            let c = await_answer(&answers, time(now).nanos(), config.answer_timeout_s)?;
            bridge.command(c[0], c[1])?;
            history.push((bridge.time(), c));
        }
        if let Some(o) = bridge.step()? {
            break o.clone();
        }
        if stop_map_over(config, bridge) {
            break Outcome::Timeout;
        }
        step += 1;
    };
    Ok(Episode {
        outcome,
        history,
        last_map,
    })
}

/// Waits until the drive node listens to the tick, the odometry, the map and the goal
/// and publishes answers (a message sent before that would be lost).
fn await_drive_node(
    config: &SimNodeConfig,
    pubs: &Pubs,
    tick: &rosrust::Publisher<std_msgs::Header>,
    answers: &rosrust::Subscriber,
) -> Result<()> {
    let wall = Instant::now();
    while tick.subscriber_count() == 0
        || pubs.odom.subscriber_count() == 0
        || pubs.map.subscriber_count() == 0
        || pubs.goal.subscriber_count() == 0
        || answers.publisher_count() == 0
    {
        if !rosrust::is_ok() {
            return Err(RosError::Ros("shut down before the drive node came".into()));
        }
        if wall.elapsed().as_secs_f64() > config.start_timeout_s {
            return Err(RosError::Ros(format!(
                "no drive node in lockstep within {} s: is `vw ros drive --lockstep` running?",
                config.start_timeout_s
            )));
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    Ok(())
}

/// The answer stamped `stamp_ns` (earlier ones are dropped), waiting at most `timeout_s`.
fn await_answer(
    answers: &Mutex<Vec<(i64, [f64; 2])>>,
    stamp_ns: i64,
    timeout_s: f64,
) -> Result<[f64; 2]> {
    let wall = Instant::now();
    loop {
        {
            let mut got = answers.lock().unwrap_or_else(PoisonError::into_inner);
            if let Some(k) = got.iter().position(|(t, _)| *t == stamp_ns) {
                let c = got[k].1;
                got.drain(..=k);
                return Ok(c);
            }
        }
        if !rosrust::is_ok() {
            return Err(RosError::Ros(
                "shut down while waiting for an answer".into(),
            ));
        }
        if wall.elapsed().as_secs_f64() > timeout_s {
            return Err(RosError::Ros(format!(
                "the drive node did not answer the decision at {:.3} s within {timeout_s} s",
                stamp_ns as f64 * 1e-9
            )));
        }
        std::thread::sleep(Duration::from_micros(200));
    }
}
