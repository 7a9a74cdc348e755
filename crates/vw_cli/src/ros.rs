//! `vw ros drive` and `vw ros sim`: the policy and the simulator on the V4W's ROS 1
//! topics (docs/ROBOT.md). Built with `--features ros`; without it the commands say so.

use std::path::{Path, PathBuf};

use clap::{Args, Subcommand};

/// `vw ros` subcommands.
#[derive(Debug, Subcommand)]
pub enum RosCommand {
    /// The policy on the robot's topics: GridMap + odometry + goal -> cmd_vel.
    Drive(DriveArgs),
    /// The simulated V4W on the robot's topics: /clock, odometry, GridMap, goal; drives
    /// from cmd_vel.
    Sim(SimArgs),
}

/// Arguments of `vw ros drive`.
#[derive(Debug, Args)]
pub struct DriveArgs {
    /// Policy directory (`rl` or `rl_residual`); default `<assets>/policy`.
    #[arg(long)]
    pub policy: Option<PathBuf>,
    /// Oldest elevation map (s of ROS time) to drive on.
    #[arg(long, default_value_t = 0.6)]
    pub max_map_age: f64,
    /// Oldest odometry (s) to drive on.
    #[arg(long, default_value_t = 0.2)]
    pub max_odom_age: f64,
    /// Distance to the goal (m) at which to stop.
    #[arg(long, default_value_t = 0.3)]
    pub goal_radius: f64,
    /// NaN cells within this distance (m) of an observed cell copy the nearest one.
    #[arg(long, default_value_t = 0.3)]
    pub fill_radius: f32,
    /// Decisions per second (ROS time).
    #[arg(long, default_value_t = 10.0)]
    pub rate: f64,
    /// Elevation map topic.
    #[arg(long, default_value = "elevation_mapping/elevation_map_raw")]
    pub map_topic: String,
    /// Layer of the map with the heights.
    #[arg(long, default_value = "elevation")]
    pub layer: String,
    /// Odometry topic.
    #[arg(long, default_value = "odom")]
    pub odom_topic: String,
    /// Goal topic.
    #[arg(long, default_value = "move_base_simple/goal")]
    pub goal_topic: String,
    /// Command topic.
    #[arg(long, default_value = "cmd_vel")]
    pub cmd_topic: String,
    /// Frame of the map, odometry and goal.
    #[arg(long, default_value = "odom")]
    pub frame: String,
    /// Exit after this many wall seconds.
    #[arg(long)]
    pub max_wall_s: Option<f64>,
    /// Write latency statistics (JSON) here on exit.
    #[arg(long)]
    pub stats: Option<PathBuf>,
    /// Decide on the ticks of `vw ros sim --lockstep` (each answered) instead of at
    /// --rate: the same run gives the same commands whatever the machine's load.
    #[arg(long)]
    pub lockstep: bool,
}

/// Arguments of `vw ros sim`.
#[derive(Debug, Args)]
pub struct SimArgs {
    /// Curriculum stage (1-4).
    #[arg(long, default_value_t = 2)]
    pub stage: usize,
    /// `vw eval`'s trial index on that stage (its default seed 2024).
    #[arg(long, default_value_t = 0)]
    pub trial: usize,
    /// Simulated seconds per wall second (at most); unused with --lockstep.
    #[arg(long, default_value_t = 1.0)]
    pub rtf: f64,
    /// Advance the clock only when `vw ros drive --lockstep` has answered each decision
    /// instant (as fast as both can go) instead of pacing in wall time.
    #[arg(long)]
    pub lockstep: bool,
    /// Decision instants per simulated second with --lockstep (the drive node's rate).
    #[arg(long, default_value_t = 10.0)]
    pub decision_rate: f64,
    /// Stop publishing the map after this many seconds of the episode.
    #[arg(long)]
    pub stop_map_after: Option<f64>,
    /// Wall seconds to wait for the first cmd_vel.
    #[arg(long, default_value_t = 60.0)]
    pub start_timeout: f64,
    /// Write the result (JSON) here as well as to stdout.
    #[arg(long)]
    pub result: Option<PathBuf>,
}

/// Runs a `vw ros` command.
pub fn run(cmd: RosCommand, assets: &Path) -> anyhow::Result<()> {
    imp::run(cmd, assets)
}

#[cfg(not(feature = "ros"))]
mod imp {
    use super::{Path, RosCommand};

    pub fn run(_cmd: RosCommand, _assets: &Path) -> anyhow::Result<()> {
        anyhow::bail!(
            "this `vw` was built without ROS: build it with `cargo build --release -p vw_cli \
             --features ros` (docs/ROBOT.md)"
        )
    }
}

#[cfg(feature = "ros")]
#[path = "ros_nodes.rs"]
mod imp;
