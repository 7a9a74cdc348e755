//! The `ros` feature's side of `vw ros`: loading the policy and starting the nodes.

use std::path::Path;
use std::sync::Arc;

use anyhow::Context;
use vw_policy::{ActionPrior, Agent, LearnedPolicy};
use vw_ros::command::SpeedRange;
use vw_ros::drive::{DriveConfig, Driver};
use vw_ros::fill::FillConfig;
use vw_ros::nodes::drive_node::{self, DriveNodeConfig};
use vw_ros::nodes::sim_node::{self, SimNodeConfig};
use vw_ros::observe::Observer;
use vw_ros::sim::SimBridgeConfig;

use super::{DriveArgs, RosCommand, SimArgs};

pub fn run(cmd: RosCommand, assets: &Path) -> anyhow::Result<()> {
    match cmd {
        RosCommand::Drive(a) => drive(&a, assets),
        RosCommand::Sim(a) => sim(&a, assets),
    }
}

fn drive(a: &DriveArgs, assets: &Path) -> anyhow::Result<()> {
    let dir = a.policy.clone().unwrap_or_else(|| assets.join("policy"));
    let agent = Agent::load(&dir, assets).with_context(|| format!("loading {}", dir.display()))?;
    let name = if agent.action_prior() == ActionPrior::None {
        "rl"
    } else {
        "rl_residual"
    };
    let env = vw_export::export::policy_env(&dir)?;
    let range = SpeedRange::of(&env.vehicle()?);
    let observer = Observer {
        crop: env.crop,
        fill: FillConfig {
            fill_radius_m: a.fill_radius,
        },
    };
    let config = DriveConfig {
        max_map_age_s: a.max_map_age,
        max_odom_age_s: a.max_odom_age,
        goal_radius_m: a.goal_radius,
    };
    let policy = Box::new(LearnedPolicy::new(Arc::new(agent), name));
    let driver = Driver::new(policy, observer, config, range);
    let node = DriveNodeConfig {
        map_topic: a.map_topic.clone(),
        layer: a.layer.clone(),
        odom_topic: a.odom_topic.clone(),
        goal_topic: a.goal_topic.clone(),
        cmd_topic: a.cmd_topic.clone(),
        frame: a.frame.clone(),
        rate_hz: a.rate,
        max_wall_s: a.max_wall_s,
        stats: a.stats.clone(),
        lockstep: a.lockstep,
    };
    let stats = drive_node::run(&node, driver)?;
    println!("{}", stats.to_json());
    Ok(())
}

fn sim(a: &SimArgs, assets: &Path) -> anyhow::Result<()> {
    let eval = vw_eval::EvalConfig::default();
    let config = SimNodeConfig {
        bridge: SimBridgeConfig {
            stage: a.stage,
            seed: eval.trial_seed(a.stage, a.trial),
            ..SimBridgeConfig::default()
        },
        real_time_factor: a.rtf,
        stop_map_after_s: a.stop_map_after,
        start_timeout_s: a.start_timeout,
        lockstep: a.lockstep,
        decision_hz: a.decision_rate,
        ..SimNodeConfig::default()
    };
    let report = sim_node::run(&config, assets)?;
    let json = report.to_json();
    println!("result: {json}");
    if let Some(path) = &a.result {
        std::fs::write(path, &json).with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}
